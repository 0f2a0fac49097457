//! Vehicle-induced gravimeter acceleration (VIGA, eq 3) and the free-water correction.
//!
//! **Frames.** Body frame x forward, y starboard, z down; navigation frame x along
//! track, z down (depth). Attitude is the ZYX (yaw–pitch–roll) Euler sequence with yaw
//! 0 along the track: pitch θ positive nose up, roll φ positive starboard down. The
//! PHINS rates are the Euler-angle rates θ̇, φ̇ (the vehicle has no roll dynamics, so
//! they equal the body rates).
//!
//! **Lever arm.** The gravimeter sits at `lever = (lever_x, lever_y, lever_z)` in the
//! body frame from the centre of motion, whose depth `z` the depth sensor measures. Its
//! depth is `z_g = z + f(θ, φ)` with `f = [R(θ, φ)·lever]_down`
//! `= −lx sin θ + ly cos θ sin φ + lz cos θ cos φ`. Differentiating twice,
//!
//! `z̈_g = z̈ + J1 θ̈ + J2 φ̈ + J̇1 θ̇ + J̇2 φ̇`  (eq 3), with
//! `J1 = ∂f/∂θ = −lx cos θ − ly sin θ sin φ − lz sin θ cos φ`,
//! `J2 = ∂f/∂φ = ly cos θ cos φ − lz cos θ sin φ`,
//! `J̇1 = f_θθ θ̇ + f_θφ φ̇`, `J̇2 = f_θφ θ̇ + f_φφ φ̇`.
//!
//! **Sign.** z is positive down and the gravimeter reads `anomaly − z̈_g` (an upward
//! acceleration raises the reading, docs/conventions.md), so `VIGA = −z̈_g` and
//! `g = g_measured − VIGA` (eq 2). Eq 3 is written for z up; with z down every term
//! changes sign, which is what `VIGA = −z̈_g` does.

use serde::{Deserialize, Serialize};

use super::error::ReduceError;
use super::stencil::Stencil;

/// Free-water vertical gradient of normal gravity, 0.22246 mGal/m in SI (s⁻²): the free-air
/// gradient 0.3086 mGal/m less 4πGρ_w (ρ_w = 1027 kg/m³; descending by dz moves a water slab
/// of thickness dz from below the instrument to above it). The SensorSuite's own constant,
/// so the two sides cannot disagree.
pub const DEFAULT_FREE_WATER_GRADIENT: f64 = drape_world::NORMAL_GRADIENT;

/// Gravimeter position in the body frame relative to the centre of motion (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LeverArm {
    /// forward (m)
    pub x: f64,
    /// starboard (m)
    pub y: f64,
    /// down (m)
    pub z: f64,
}

/// Attitude, rates and angular accelerations at one instant (rad, rad/s, rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeState {
    pub pitch: f64,
    pub roll: f64,
    pub pitch_rate: f64,
    pub roll_rate: f64,
    pub pitch_accel: f64,
    pub roll_accel: f64,
}

/// Measured attitude series (PHINS), one value per sample, same length as the depth series.
#[derive(Clone, Copy, Debug)]
pub struct AttitudeSeries<'a> {
    pub pitch: &'a [f64],
    pub pitch_rate: &'a [f64],
    pub roll: &'a [f64],
    pub roll_rate: &'a [f64],
}

/// sin and cos of pitch (θ) and roll (φ).
#[derive(Clone, Copy)]
pub(crate) struct Trig {
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
}

impl Trig {
    fn new(pitch: f64, roll: f64) -> Trig {
        let (st, ct) = pitch.sin_cos();
        let (sp, cp) = roll.sin_cos();
        Trig { st, ct, sp, cp }
    }
}

impl LeverArm {
    /// True if every component is exactly zero (then no attitude data is needed).
    pub fn is_zero(&self) -> bool {
        self.x == 0.0 && self.y == 0.0 && self.z == 0.0
    }

    /// `f(θ, φ)`: depth of the gravimeter below the centre of motion (m, positive down).
    pub fn vertical_offset(&self, pitch: f64, roll: f64) -> f64 {
        self.offset_of(Trig::new(pitch, roll))
    }

    fn offset_of(&self, Trig { st, ct, sp, cp }: Trig) -> f64 {
        -self.x * st + self.y * ct * sp + self.z * ct * cp
    }

    /// `(J1, J2) = (∂f/∂θ, ∂f/∂φ)` of eq 3 (m/rad).
    pub fn jacobian(&self, pitch: f64, roll: f64) -> (f64, f64) {
        self.jacobian_of(Trig::new(pitch, roll))
    }

    fn jacobian_of(&self, Trig { st, ct, sp, cp }: Trig) -> (f64, f64) {
        let j1 = -self.x * ct - self.y * st * sp - self.z * st * cp;
        let j2 = self.y * ct * cp - self.z * ct * sp;
        (j1, j2)
    }

    /// Second partial derivatives `(f_θθ, f_θφ, f_φφ)` (m/rad²).
    pub fn hessian(&self, pitch: f64, roll: f64) -> (f64, f64, f64) {
        self.hessian_of(Trig::new(pitch, roll))
    }

    fn hessian_of(&self, Trig { st, ct, sp, cp }: Trig) -> (f64, f64, f64) {
        let ftt = self.x * st - self.y * ct * sp - self.z * ct * cp;
        let ftp = -self.y * st * cp + self.z * st * sp;
        let fpp = -self.y * ct * sp - self.z * ct * cp;
        (ftt, ftp, fpp)
    }

    /// The lever-arm part of the gravimeter's vertical acceleration (m/s², positive down):
    /// `J1 θ̈ + J2 φ̈ + J̇1 θ̇ + J̇2 φ̇` (eq 3 without z̈).
    pub fn vertical_acceleration(&self, a: &AttitudeState) -> f64 {
        // One sin_cos pair for both (the same values `jacobian` and `hessian` compute).
        self.acceleration_of(Trig::new(a.pitch, a.roll), a)
    }

    fn acceleration_of(&self, trig: Trig, a: &AttitudeState) -> f64 {
        let (j1, j2) = self.jacobian_of(trig);
        let (ftt, ftp, fpp) = self.hessian_of(trig);
        let j1_dot = ftt * a.pitch_rate + ftp * a.roll_rate;
        let j2_dot = ftp * a.pitch_rate + fpp * a.roll_rate;
        j1 * a.pitch_accel + j2 * a.roll_accel + j1_dot * a.pitch_rate + j2_dot * a.roll_rate
    }
}

/// The free-water correction: the normal-gravity change with the gravimeter's depth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FreeWater {
    /// Vertical gradient of normal gravity in water (s⁻², i.e. (m/s²)/m); gravity grows downward.
    pub gradient: f64,
    /// Depth (m, positive down) at which the correction is zero; default 0 = the sea surface.
    pub reference_depth: f64,
}

impl Default for FreeWater {
    fn default() -> Self {
        Self {
            gradient: DEFAULT_FREE_WATER_GRADIENT,
            reference_depth: 0.0,
        }
    }
}

impl FreeWater {
    /// No correction (gradient 0).
    pub const OFF: FreeWater = FreeWater {
        gradient: 0.0,
        reference_depth: 0.0,
    };

    /// What the normal gradient adds to the reading at gravimeter depth `z_g` (m/s²);
    /// subtract it from the reading.
    pub fn correction(&self, gravimeter_depth: f64) -> f64 {
        self.gradient * (gravimeter_depth - self.reference_depth)
    }
}

/// VIGA (eq 3, `= −z̈_g`) on the stencil's interior: value `j` belongs to input sample
/// `j + stencil.half_width()`. `z̈` is the stencil's second derivative of `depth`; θ̈ and φ̈
/// are the same-order first derivatives of the measured rates. With `attitude = None` the
/// lever-arm terms are omitted, which is an error unless `lever` is zero.
pub fn viga(
    stencil: Stencil,
    depth: &[f64],
    attitude: Option<&AttitudeSeries<'_>>,
    lever: &LeverArm,
    dt: f64,
) -> Result<Vec<f64>, ReduceError> {
    Ok(viga_and_offsets(stencil, depth, attitude, lever, dt, None)?.0)
}

/// [`Trig`] of every row of an attitude series (one sin_cos pair a row): the reductions of
/// one record with two stencils share it.
pub(crate) fn trig_table(att: &AttitudeSeries<'_>) -> Vec<Trig> {
    att.pitch
        .iter()
        .zip(att.roll)
        .map(|(&pitch, &roll)| Trig::new(pitch, roll))
        .collect()
}

/// [`viga`] and the gravimeter's vertical offset `f(θ, φ)` on the same interior samples,
/// from one sin_cos pair per sample (the same bits as [`LeverArm::vertical_offset`]), or
/// from `trig`, the [`trig_table`] of `attitude` when the caller holds it.
pub(crate) fn viga_and_offsets(
    stencil: Stencil,
    depth: &[f64],
    attitude: Option<&AttitudeSeries<'_>>,
    lever: &LeverArm,
    dt: f64,
    trig: Option<&[Trig]>,
) -> Result<(Vec<f64>, Vec<f64>), ReduceError> {
    let z_ddot = stencil.second_derivative(depth, dt)?;
    let h = stencil.half_width();
    let Some(att) = attitude.filter(|_| !lever.is_zero()) else {
        if !lever.is_zero() {
            return Err(ReduceError::MissingAttitude);
        }
        let offsets = (0..z_ddot.len())
            .map(|j| match attitude {
                Some(a) => lever.vertical_offset(a.pitch[j + h], a.roll[j + h]),
                None => lever.vertical_offset(0.0, 0.0),
            })
            .collect();
        return Ok((z_ddot.into_iter().map(|a| -a).collect(), offsets));
    };
    for (name, s) in [
        ("pitch", att.pitch),
        ("pitch_rate", att.pitch_rate),
        ("roll", att.roll),
        ("roll_rate", att.roll_rate),
    ] {
        if s.len() != depth.len() {
            return Err(ReduceError::LengthMismatch {
                name: name.to_string(),
                len: s.len(),
                expected: depth.len(),
            });
        }
    }
    let pitch_accel = stencil.first_derivative(att.pitch_rate, dt)?;
    let roll_accel = stencil.first_derivative(att.roll_rate, dt)?;
    let mut offsets = Vec::with_capacity(z_ddot.len());
    let viga = z_ddot
        .iter()
        .enumerate()
        .map(|(j, zdd)| {
            let i = j + h;
            let a = AttitudeState {
                pitch: att.pitch[i],
                roll: att.roll[i],
                pitch_rate: att.pitch_rate[i],
                roll_rate: att.roll_rate[i],
                pitch_accel: pitch_accel[j],
                roll_accel: roll_accel[j],
            };
            let trig = match trig {
                Some(t) => t[i],
                None => Trig::new(a.pitch, a.roll),
            };
            offsets.push(lever.offset_of(trig));
            -(zdd + lever.acceleration_of(trig, &a))
        })
        .collect();
    Ok((viga, offsets))
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEVER: LeverArm = LeverArm {
        x: 1.3,
        y: -0.4,
        z: 0.6,
    };

    /// A prescribed smooth motion: z(t), θ(t), φ(t) with their derivatives.
    struct Motion;
    impl Motion {
        fn z(t: f64) -> (f64, f64, f64) {
            let w = 0.05;
            (
                2000.0 + 3.0 * (w * t).sin(),
                3.0 * w * (w * t).cos(),
                -3.0 * w * w * (w * t).sin(),
            )
        }
        fn angle(t: f64, a0: f64, a: f64, w: f64, p: f64) -> (f64, f64, f64) {
            (
                a0 + a * (w * t + p).sin(),
                a * w * (w * t + p).cos(),
                -a * w * w * (w * t + p).sin(),
            )
        }
        fn pitch(t: f64) -> (f64, f64, f64) {
            Self::angle(t, -0.1047, 0.15, 0.7, 0.2)
        }
        fn roll(t: f64) -> (f64, f64, f64) {
            Self::angle(t, 0.0, 0.1, 1.1, 1.0)
        }
        fn gravimeter_depth(t: f64) -> f64 {
            Self::z(t).0 + LEVER.vertical_offset(Self::pitch(t).0, Self::roll(t).0)
        }
    }

    #[test]
    fn offset_matches_rotation_matrix_geometry() {
        // Nose up by 90°: a forward lever arm points straight up (z_g = z − lx).
        let l = LeverArm {
            x: 2.0,
            y: 0.0,
            z: 0.0,
        };
        assert!((l.vertical_offset(std::f64::consts::FRAC_PI_2, 0.0) + 2.0).abs() < 1e-12);
        // Starboard down by 90°: a starboard lever arm points straight down.
        let l = LeverArm {
            x: 0.0,
            y: 2.0,
            z: 0.0,
        };
        assert!((l.vertical_offset(0.0, std::f64::consts::FRAC_PI_2) - 2.0).abs() < 1e-12);
        // Level: a downward lever arm is just lz below.
        assert!((LEVER.vertical_offset(0.0, 0.0) - LEVER.z).abs() < 1e-12);
        // Rotation preserves length: |offset| ≤ |lever|.
        let norm = (LEVER.x.powi(2) + LEVER.y.powi(2) + LEVER.z.powi(2)).sqrt();
        for k in 0..50 {
            let (th, ph) = (0.13 * k as f64, -0.29 * k as f64);
            assert!(LEVER.vertical_offset(th, ph).abs() <= norm + 1e-12);
        }
    }

    #[test]
    fn lever_acceleration_is_second_derivative_of_offset() {
        // Exact rates and accelerations in; compare with a fine numerical d²f/dt².
        let h = 1e-3;
        for k in 0..20 {
            let t = 0.37 * k as f64;
            let (p, pd, pdd) = Motion::pitch(t);
            let (r, rd, rdd) = Motion::roll(t);
            let a = AttitudeState {
                pitch: p,
                roll: r,
                pitch_rate: pd,
                roll_rate: rd,
                pitch_accel: pdd,
                roll_accel: rdd,
            };
            let f = |t: f64| LEVER.vertical_offset(Motion::pitch(t).0, Motion::roll(t).0);
            let num = (-f(t + 2.0 * h) + 16.0 * f(t + h) - 30.0 * f(t) + 16.0 * f(t - h)
                - f(t - 2.0 * h))
                / (12.0 * h * h);
            let ana = LEVER.vertical_acceleration(&a);
            assert!((num - ana).abs() < 1e-6, "t={t}: {num} vs {ana}");
        }
    }

    #[test]
    fn viga_is_minus_gravimeter_acceleration_for_prescribed_motion() {
        let dt = 0.01;
        let n = 3000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let depth: Vec<f64> = t.iter().map(|&t| Motion::z(t).0).collect();
        let pitch: Vec<f64> = t.iter().map(|&t| Motion::pitch(t).0).collect();
        let pitch_rate: Vec<f64> = t.iter().map(|&t| Motion::pitch(t).1).collect();
        let roll: Vec<f64> = t.iter().map(|&t| Motion::roll(t).0).collect();
        let roll_rate: Vec<f64> = t.iter().map(|&t| Motion::roll(t).1).collect();
        let att = AttitudeSeries {
            pitch: &pitch,
            pitch_rate: &pitch_rate,
            roll: &roll,
            roll_rate: &roll_rate,
        };
        let stencil = Stencil::FivePoint;
        let v = viga(stencil, &depth, Some(&att), &LEVER, dt).unwrap();
        let h = stencil.half_width();
        assert_eq!(v.len(), n - 2 * h);
        let mut max_err: f64 = 0.0;
        let mut max_lever: f64 = 0.0;
        for (j, vj) in v.iter().enumerate() {
            let ti = t[j + h];
            let e = 1e-3;
            let g = Motion::gravimeter_depth;
            let zg_ddot = (-g(ti + 2.0 * e) + 16.0 * g(ti + e) - 30.0 * g(ti) + 16.0 * g(ti - e)
                - g(ti - 2.0 * e))
                / (12.0 * e * e);
            max_err = max_err.max((vj + zg_ddot).abs());
            max_lever = max_lever.max((zg_ddot - Motion::z(ti).2).abs());
        }
        // the lever-arm part is large here (≈0.2 m/s²) and is recovered to ~1e-6 m/s²
        assert!(max_lever > 0.05, "test motion too gentle: {max_lever}");
        assert!(max_err < 1e-5, "VIGA error {max_err} m/s²");
        // without the lever-arm terms the error is the whole lever-arm part
        let v0 = viga(stencil, &depth, None, &LeverArm::default(), dt).unwrap();
        let diff = v
            .iter()
            .zip(&v0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!((diff - max_lever).abs() < 1e-4 * max_lever.max(1.0));
    }

    #[test]
    fn missing_attitude_with_lever_arm_is_an_error() {
        let depth = vec![1.0; 10];
        assert!(matches!(
            viga(Stencil::ThreePoint, &depth, None, &LEVER, 0.1),
            Err(ReduceError::MissingAttitude)
        ));
        let short = vec![0.0; 9];
        let att = AttitudeSeries {
            pitch: &depth,
            pitch_rate: &short,
            roll: &depth,
            roll_rate: &depth,
        };
        assert!(matches!(
            viga(Stencil::ThreePoint, &depth, Some(&att), &LEVER, 0.1),
            Err(ReduceError::LengthMismatch { ref name, len: 9, expected: 10 }) if name == "pitch_rate"
        ));
    }

    #[test]
    fn free_water_sign_and_reference() {
        let fw = FreeWater::default();
        assert_eq!(fw.correction(0.0), 0.0);
        // 100 m deeper: gravity is 22.246 mGal stronger
        assert!((fw.correction(100.0) - 100.0 * DEFAULT_FREE_WATER_GRADIENT).abs() < 1e-15);
        assert!((DEFAULT_FREE_WATER_GRADIENT - 2.22464e-6).abs() < 1e-12);
        let fw = FreeWater {
            reference_depth: 2000.0,
            ..FreeWater::default()
        };
        assert!((fw.correction(1990.0) + 10.0 * DEFAULT_FREE_WATER_GRADIENT).abs() < 1e-15);
        assert_eq!(FreeWater::OFF.correction(1234.0), 0.0);
    }
}
