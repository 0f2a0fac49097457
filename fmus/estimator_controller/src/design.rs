//! Gain design for the controller (eq 9) and the observer (eqs 14-15), and the closed-form
//! predictions the tests check. The numbers in `docs/estimator-controller.md` come from here
//! (`cargo test -p estimator-controller design_report -- --nocapture` prints them).

use crate::model::{Params, TABLE_I_BETA, TABLE_I_GAMMA};

/// Sensor rate of every sensor (§IV-A: 10 Hz), s.
pub const SENSOR_PERIOD: f64 = 0.1;
/// Depth sensor 1σ: 24 ppb of a 4000 m range (§IV-A), m.
pub const SIGMA_DEPTH: f64 = 24e-9 * 4000.0;
/// DVL velocity 1σ at rest (§IV-A: 0.2 cm/s + 0.4 % of the velocity), m/s.
pub const SIGMA_DVL_0: f64 = 2e-3;
/// DVL proportional error, fraction of |v|.
pub const SIGMA_DVL_FRACTION: f64 = 4e-3;
/// Correlation time assumed for the model-error acceleration, s: the planner's update period,
/// the time scale on which the heave speed (and with it the model error) changes.
pub const MODEL_ERROR_CORRELATION_TIME: f64 = 10.0;

/// PD gains from the linearised closed loop `z̈ − (β + C2) ż + C1 z = …`:
/// `C1 = ω_n²`, `C2 = −(2ζω_n + β)`.
pub fn controller_gains(omega_n: f64, zeta: f64, beta: f64) -> (f64, f64) {
    (omega_n * omega_n, -(2.0 * zeta * omega_n + beta))
}

/// Inputs of the observer design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Depth noise 1σ per sample, m.
    pub sigma_depth: f64,
    /// DVL noise 1σ per sample, m/s.
    pub sigma_dvl: f64,
    /// Sample period, s.
    pub h: f64,
    /// Model-error acceleration 1σ, m/s².
    pub model_error_accel: f64,
    /// Correlation time of the model error, s.
    pub correlation_time: f64,
    /// The estimator's linear drag β′, 1/s.
    pub beta_p: f64,
}

impl NoiseModel {
    /// The design point of the defaults: sensors of §IV-A at rest, model error = the 10 %
    /// buoyancy error (at hover the drag errors vanish), correlation time 10 s.
    pub fn paper(params: &Params) -> Self {
        NoiseModel {
            sigma_depth: SIGMA_DEPTH,
            sigma_dvl: SIGMA_DVL_0,
            h: SENSOR_PERIOD,
            model_error_accel: (params.gamma_p - TABLE_I_GAMMA).abs(),
            correlation_time: MODEL_ERROR_CORRELATION_TIME,
            beta_p: params.beta_p,
        }
    }
}

/// Result of the observer design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanDesign {
    /// Process-noise PSD on v̇, m²/s³ (`2σ_a²T_c`, the low-frequency PSD of a first-order
    /// Gauss-Markov acceleration error with variance σ_a² and correlation time T_c).
    pub q: f64,
    /// Depth measurement-noise PSD `σ_z² h`, m²·s.
    pub r_z: f64,
    /// DVL measurement-noise PSD `σ_v² h`, m²/s.
    pub r_v: f64,
    /// Velocity gain L2, 1/s.
    pub l2: f64,
    /// Steady-state Riccati variance of v_est, (m/s)².
    pub p_vv: f64,
    /// Bandwidth of the velocity error `a = L2 − β′`, 1/s.
    pub a_v: f64,
    /// PSD of the velocity-estimate error seen by the depth channel, m²/s.
    pub q_z: f64,
    /// Depth gain L1, 1/s.
    pub l1: f64,
    /// Steady-state Riccati variance of z_est, m².
    pub p_zz: f64,
}

/// Steady-state Kalman design within the paper's structure (eq 14 corrects z only with
/// depth, eq 15 corrects v only with the DVL). The error equations then decouple:
///
/// * velocity channel `ė_v = (β′ − L2) e_v + w + L2 n_v`: scalar CARE
///   `2β′P + q − P²/R_v = 0` ⇒ `L2 = P/R_v = β′ + √(β′² + q/R_v)`;
/// * depth channel `ė_z = −L1 e_z + e_v + L1 n_z`, with e_v treated as white noise of PSD
///   `q_z = 2 P_vv / a` (its low-frequency PSD): CARE `q_z − P²/R_z = 0` ⇒ `L1 = √(q_z/R_z)`.
pub fn kalman_design(n: &NoiseModel) -> KalmanDesign {
    let q = 2.0 * n.model_error_accel.powi(2) * n.correlation_time;
    let r_z = n.sigma_depth.powi(2) * n.h;
    let r_v = n.sigma_dvl.powi(2) * n.h;
    let b = n.beta_p;
    let l2 = b + (b * b + q / r_v).sqrt();
    let p_vv = l2 * r_v;
    let a_v = l2 - b;
    let q_z = 2.0 * p_vv / a_v;
    let p_zz = (q_z * r_z).sqrt();
    let l1 = p_zz / r_z;
    KalmanDesign {
        q,
        r_z,
        r_v,
        l2,
        p_vv,
        a_v,
        q_z,
        l1,
        p_zz,
    }
}

/// Unconstrained 2-state steady-state Kalman filter for `[z, v]` (A = [[0,1],[0,β′]], both
/// states measured, process noise on v̇), solved by Newton-Kleinman iteration. Returns
/// (gain K row-major, covariance P row-major). Only used to document what the paper's
/// diagonal structure gives up.
pub fn full_kalman(n: &NoiseModel) -> ([f64; 4], [f64; 4]) {
    let d = kalman_design(n);
    let a = [0.0, 1.0, 0.0, n.beta_p];
    let (rz, rv) = (d.r_z, d.r_v);
    // Start from the (stabilising) structured design.
    let mut k = [d.l1, 0.0, 0.0, d.l2];
    let mut p = [0.0; 4];
    for _ in 0..100 {
        // Closed loop F = A − K (H = I); solve F P + P Fᵀ + Q + K R Kᵀ = 0.
        let f = [a[0] - k[0], a[1] - k[1], a[2] - k[2], a[3] - k[3]];
        let m = [
            k[0] * k[0] * rz + k[1] * k[1] * rv,
            k[0] * k[2] * rz + k[1] * k[3] * rv,
            k[2] * k[2] * rz + k[3] * k[3] * rv + d.q,
        ];
        let pn = lyap2(&f, &m);
        let kn = [pn[0] / rz, pn[1] / rv, pn[2] / rz, pn[3] / rv];
        let change: f64 = kn.iter().zip(&k).map(|(x, y)| (x - y).abs()).sum();
        k = kn;
        p = pn;
        if change < 1e-13 * kn.iter().map(|x| x.abs()).sum::<f64>() {
            break;
        }
    }
    (k, p)
}

/// Solve `F P + P Fᵀ + M = 0` for symmetric 2×2 P; `m = [m11, m12, m22]`.
fn lyap2(f: &[f64; 4], m: &[f64; 3]) -> [f64; 4] {
    let (f11, f12, f21, f22) = (f[0], f[1], f[2], f[3]);
    // Unknowns x = [p11, p12, p22]:
    // 2 f11 p11 + 2 f12 p12            = −m11
    // f21 p11 + (f11 + f22) p12 + f12 p22 = −m12
    // 2 f21 p12 + 2 f22 p22            = −m22
    let a = [
        [2.0 * f11, 2.0 * f12, 0.0],
        [f21, f11 + f22, f12],
        [0.0, 2.0 * f21, 2.0 * f22],
    ];
    let b = [-m[0], -m[1], -m[2]];
    let x = solve3(a, b);
    [x[0], x[1], x[1], x[2]]
}

fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Cramer's rule (3×3, well conditioned here).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let d = det3(&a);
    let mut x = [0.0; 3];
    for (j, xj) in x.iter_mut().enumerate() {
        let mut aj = a;
        for i in 0..3 {
            aj[i][j] = b[i];
        }
        *xj = det3(&aj) / d;
    }
    x
}

/// Prediction of the steady-state v_est error of the *implemented* filter (eq 15 integrated
/// over each sample period with the newest DVL sample held) at hover, where the truth is
/// `v̇ = βv + γ + τ` and the DVL adds white noise of 1σ `sigma_dvl`:
/// `e_{k+1} = Φ e_k + (1 − Φ)/a · (L2 n_{k+1} + δ)`, `Φ = e^{−a h}`, `a = L2 − β′`, `δ = γ′ − γ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityErrorPrediction {
    /// Stationary mean (bias from the buoyancy error), m/s.
    pub bias: f64,
    /// Stationary standard deviation from the DVL noise, m/s.
    pub noise_sd: f64,
    /// Root mean square error, m/s.
    pub rms: f64,
    /// Raw DVL RMS error divided by `rms`.
    pub improvement: f64,
}

/// See [`VelocityErrorPrediction`].
pub fn predict_velocity_error(params: &Params, sigma_dvl: f64, h: f64) -> VelocityErrorPrediction {
    let a = params.l2 - params.beta_p;
    let phi = (-a * h).exp();
    let g = (1.0 - phi) / a;
    let bias = (params.gamma_p - TABLE_I_GAMMA) / a;
    let noise_sd = g * params.l2 * sigma_dvl / (1.0 - phi * phi).sqrt();
    let rms = (bias * bias + noise_sd * noise_sd).sqrt();
    VelocityErrorPrediction {
        bias,
        noise_sd,
        rms,
        improvement: sigma_dvl / rms,
    }
}

/// Exact step response of the designed linear second-order loop (unit step, zero initial
/// state, 0 < ζ < 1): `y(t) = 1 − e^{−ζω t}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)`.
pub fn second_order_step(omega_n: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega_n * (1.0 - zeta * zeta).sqrt();
    let s = zeta / (1.0 - zeta * zeta).sqrt();
    1.0 - (-zeta * omega_n * t).exp() * ((wd * t).cos() + s * (wd * t).sin())
}

/// Overshoot of the second-order design, `e^{−πζ/√(1−ζ²)}` (fraction of the step).
pub fn second_order_overshoot(zeta: f64) -> f64 {
    (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
}

/// Convenience: the table-I β the default C2 is designed against.
pub const DESIGN_BETA: f64 = TABLE_I_BETA;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{
        DEFAULT_C1, DEFAULT_C2, DEFAULT_L1, DEFAULT_L2, DESIGN_OMEGA_N, DESIGN_ZETA,
    };

    #[test]
    fn controller_defaults_are_the_design() {
        let (c1, c2) = controller_gains(DESIGN_OMEGA_N, DESIGN_ZETA, DESIGN_BETA);
        assert_eq!(c1, DEFAULT_C1);
        assert_eq!(c2, DEFAULT_C2);
        // Sign check (z down, eq 10 with +τ): C1 > 0, C2 < 0.
        assert!(c1 > 0.0 && c2 < 0.0, "c1 {c1} c2 {c2}");
    }

    #[test]
    fn observer_defaults_are_the_kalman_design() {
        let p = Params::default();
        let d = kalman_design(&NoiseModel::paper(&p));
        // Riccati residuals of both scalar CAREs vanish.
        let res_v = 2.0 * p.beta_p * d.p_vv + d.q - d.p_vv * d.p_vv / d.r_v;
        assert!(res_v.abs() < 1e-12 * d.q, "v CARE residual {res_v}");
        let res_z = d.q_z - d.p_zz * d.p_zz / d.r_z;
        assert!(res_z.abs() < 1e-12 * d.q_z, "z CARE residual {res_z}");
        // Defaults are the design rounded to 4 significant digits.
        assert!(((d.l1 - DEFAULT_L1) / d.l1).abs() < 5e-4, "L1 {}", d.l1);
        assert!(((d.l2 - DEFAULT_L2) / d.l2).abs() < 5e-4, "L2 {}", d.l2);
    }

    #[test]
    fn full_kalman_solves_the_riccati_equation() {
        let p = Params::default();
        let n = NoiseModel::paper(&p);
        let d = kalman_design(&n);
        let (k, pm) = full_kalman(&n);
        // A P + P Aᵀ + Q − P R⁻¹ P = 0 with A = [[0,1],[0,β′]].
        let a = [0.0, 1.0, 0.0, p.beta_p];
        let mul = |x: &[f64; 4], y: &[f64; 4]| {
            [
                x[0] * y[0] + x[1] * y[2],
                x[0] * y[1] + x[1] * y[3],
                x[2] * y[0] + x[3] * y[2],
                x[2] * y[1] + x[3] * y[3],
            ]
        };
        let at = [a[0], a[2], a[1], a[3]];
        let rinv = [1.0 / d.r_z, 0.0, 0.0, 1.0 / d.r_v];
        let ap = mul(&a, &pm);
        let pa = mul(&pm, &at);
        let prp = mul(&mul(&pm, &rinv), &pm);
        let q = [0.0, 0.0, 0.0, d.q];
        for i in 0..4 {
            let r = ap[i] + pa[i] + q[i] - prp[i];
            assert!(r.abs() < 1e-9 * d.q, "residual[{i}] = {r}");
        }
        // The optimum cannot be worse than the structured filter in velocity.
        assert!(pm[3] <= d.p_vv * (1.0 + 1e-12));
        assert!(k[3] > 0.0 && k[0] > 0.0);
    }

    #[test]
    fn implemented_filter_prediction_approaches_continuous_limit() {
        // For a h → 0 the discrete prediction tends to the continuous L²R/(2a).
        let p = Params::default();
        let pr = predict_velocity_error(&p, SIGMA_DVL_0, 1e-6);
        let a = p.l2 - p.beta_p;
        let cont = (p.l2 * p.l2 * SIGMA_DVL_0 * SIGMA_DVL_0 * 1e-6 / (2.0 * a)).sqrt();
        assert!(((pr.noise_sd - cont) / cont).abs() < 1e-5);
    }

    #[test]
    fn design_report() {
        let p = Params::default();
        let n = NoiseModel::paper(&p);
        let d = kalman_design(&n);
        let (k, pm) = full_kalman(&n);
        let pr = predict_velocity_error(&p, SIGMA_DVL_0, SENSOR_PERIOD);
        println!("C1 = {:.6} 1/s^2, C2 = {:.6} 1/s", DEFAULT_C1, DEFAULT_C2);
        println!(
            "noise: sigma_z = {:.3e} m, sigma_v = {:.3e} m/s, h = {}",
            n.sigma_depth, n.sigma_dvl, n.h
        );
        println!(
            "q = {:.4e} m^2/s^3, R_z = {:.4e} m^2 s, R_v = {:.4e} m^2/s",
            d.q, d.r_z, d.r_v
        );
        println!(
            "L2 = {:.6} 1/s, P_vv = {:.4e} (sd {:.4e} m/s), a = {:.6} 1/s",
            d.l2,
            d.p_vv,
            d.p_vv.sqrt(),
            d.a_v
        );
        println!(
            "q_z = {:.4e}, L1 = {:.6} 1/s, P_zz = {:.4e} (sd {:.4e} m)",
            d.q_z,
            d.l1,
            d.p_zz,
            d.p_zz.sqrt()
        );
        println!(
            "full KF: K = {k:?}, P = {pm:?}, sd_v = {:.4e}",
            pm[3].sqrt()
        );
        println!(
            "implemented (h = 0.1 s, held sample): bias {:.4e}, noise sd {:.4e}, rms {:.4e}, improvement x{:.4}",
            pr.bias, pr.noise_sd, pr.rms, pr.improvement
        );
        assert!(pr.improvement > 1.0);
    }
}
