//! The analytic noise floor of the reduction for a stationary vehicle (docs/post-processing.md).
//!
//! White noise of variance σ² sampled at fs has the flat two-sided spectrum σ² over
//! `w ∈ (−π, π]` (rad/sample). A linear, time-invariant chain with frequency response
//! T(w) leaves the variance `σ² · (1/π) ∫₀^π |T(w)|² dw`. The zero-phase filter's
//! response is `|B(w)|²` (single-pass magnitude squared), so it enters as `|B|⁴`:
//!
//! * depth noise σ_z: `T = (H₂(w) − Γ)·|B|²`, H₂ the stencil's second-derivative response
//!   (`(2 cos w − 2)/Δt²` for eq 6, `(−2 cos 2w + 32 cos w − 30)/(12Δt²)` for eq 7) and Γ the
//!   free-water gradient (depth noise also enters the free-water correction; Γ ≪ |H₂| in band);
//! * gravimeter noise σ_g: `T = |B|²`;
//! * PHINS rate noise σ_r (pitch and roll rates, independent): `T = J·D₁(w)·|B|²`, with
//!   D₁ the first-derivative stencil used for θ̈ and φ̈ and J = J1 or J2 of eq 3 at the
//!   vehicle's attitude (zero without a lever arm).
//!
//! Neglected (each < 1e-4 mGal at the paper's sensor values): attitude-angle noise in the
//! free-water term and in J1, J2, and the quadratic rate terms J̇ θ̇.

use serde::{Deserialize, Serialize};

use super::butter::Butterworth;
use super::error::ReduceError;
use super::stencil::Stencil;
use super::viga::{LeverArm, DEFAULT_FREE_WATER_GRADIENT};

/// 1 mGal in m/s².
pub const MGAL: f64 = 1e-5;

/// Inputs of [`noise_floor`]. SI units (m, m/s², rad, rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NoiseFloorSpec {
    pub stencil: Stencil,
    pub sample_rate_hz: f64,
    pub cutoff_hz: f64,
    pub order: usize,
    /// Depth-sensor white noise σ_z (m). Paper: 24 ppb of 4000 m = 0.096 mm.
    pub depth_sigma: f64,
    /// Gravimeter white noise σ_g (m/s²). Paper: 0.1 mGal.
    pub gravimeter_sigma: f64,
    /// PHINS pitch- and roll-rate white noise (rad/s). Paper: 0.001 °/s.
    pub rate_sigma: f64,
    /// Free-water gradient used in the reduction (s⁻²).
    pub free_water_gradient: f64,
    pub lever: LeverArm,
    /// Attitude of the stationary vehicle (rad), where J1, J2 are evaluated.
    pub pitch: f64,
    pub roll: f64,
}

impl Default for NoiseFloorSpec {
    /// The paper's sensors (§IV-A) at 10 Hz, 5th-order filter at 0.1 Hz (10 m at 1 m/s),
    /// 3-point stencil, no lever arm, pitch at θ_eq = −6°.
    fn default() -> Self {
        Self {
            stencil: Stencil::ThreePoint,
            sample_rate_hz: 10.0,
            cutoff_hz: 0.1,
            order: super::butter::DEFAULT_ORDER,
            depth_sigma: 24e-9 * 4000.0,
            gravimeter_sigma: 0.1 * MGAL,
            rate_sigma: 0.001_f64.to_radians(),
            free_water_gradient: DEFAULT_FREE_WATER_GRADIENT,
            lever: LeverArm::default(),
            pitch: (-6.0_f64).to_radians(),
            roll: 0.0,
        }
    }
}

/// Standard deviations (m/s²) of the recovered anomaly from each white-noise source, and
/// their root-sum-square (the sources are independent).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseFloor {
    pub depth: f64,
    pub gravimeter: f64,
    pub attitude_rate: f64,
    pub total: f64,
}

/// The analytic noise floor of the reduction (see the module docs).
pub fn noise_floor(spec: &NoiseFloorSpec) -> Result<NoiseFloor, ReduceError> {
    for (name, v) in [
        ("depth_sigma", spec.depth_sigma),
        ("gravimeter_sigma", spec.gravimeter_sigma),
        ("rate_sigma", spec.rate_sigma),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ReduceError::InvalidParameter {
                name,
                value: v,
                reason: "a noise standard deviation must be finite and non-negative",
            });
        }
    }
    if !spec.free_water_gradient.is_finite() {
        return Err(ReduceError::InvalidParameter {
            name: "free_water_gradient",
            value: spec.free_water_gradient,
            reason: "must be finite",
        });
    }
    let filter = Butterworth::lowpass(spec.order, spec.cutoff_hz, spec.sample_rate_hz)?;
    let dt = 1.0 / spec.sample_rate_hz;
    let st = spec.stencil;
    let gamma = spec.free_water_gradient;
    let b4 = |w: f64| filter.magnitude_at(w).powi(4);
    let depth_gain = simpson(|w| (st.second_derivative_response(w, dt) - gamma).powi(2) * b4(w));
    let grav_gain = simpson(b4);
    let rate_gain = simpson(|w| st.first_derivative_response(w, dt).powi(2) * b4(w));
    let (j1, j2) = spec.lever.jacobian(spec.pitch, spec.roll);
    let depth = spec.depth_sigma * depth_gain.sqrt();
    let gravimeter = spec.gravimeter_sigma * grav_gain.sqrt();
    let attitude_rate = spec.rate_sigma * (rate_gain * (j1 * j1 + j2 * j2)).sqrt();
    let total = (depth * depth + gravimeter * gravimeter + attitude_rate * attitude_rate).sqrt();
    Ok(NoiseFloor {
        depth,
        gravimeter,
        attitude_rate,
        total,
    })
}

/// `(1/π) ∫₀^π g(w) dw` by composite Simpson on 2^16 intervals (the integrands are smooth;
/// the pass band 0 … 2π fc/fs holds ~1300 nodes at fc/fs = 0.01).
pub(crate) fn simpson(g: impl Fn(f64) -> f64) -> f64 {
    let n = 1 << 16;
    let h = std::f64::consts::PI / n as f64;
    let mut s = g(0.0) + g(std::f64::consts::PI);
    for k in 1..n {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        s += w * g(k as f64 * h);
    }
    s * h / 3.0 / std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_through_an_ideal_brickwall_limit() {
        // With a very high order the filter tends to a brick wall: gravimeter gain → 2fc/fs.
        let spec = NoiseFloorSpec {
            order: 20,
            depth_sigma: 0.0,
            ..NoiseFloorSpec::default()
        };
        let f = noise_floor(&spec).unwrap();
        let brick = spec.gravimeter_sigma * (2.0 * spec.cutoff_hz / spec.sample_rate_hz).sqrt();
        assert!(
            (f.gravimeter / brick - 1.0).abs() < 0.02,
            "{} vs {brick}",
            f.gravimeter
        );
        assert_eq!(f.depth, 0.0);
    }

    #[test]
    fn depth_floor_matches_the_analog_closed_form() {
        // For fc ≪ fs the stencil is ≈ −ω² and the digital filter ≈ the analog
        // 1/(1+(f/fc)^10): σ² = σ_z²·2Δt·(2π)⁴ fc⁵ ∫₀^∞ x⁴/(1+x¹⁰)² dx = σ_z²·2Δt·(2π)⁴ fc⁵·π/20.
        for stencil in Stencil::ALL {
            let spec = NoiseFloorSpec {
                stencil,
                cutoff_hz: 0.02,
                gravimeter_sigma: 0.0,
                free_water_gradient: 0.0,
                ..NoiseFloorSpec::default()
            };
            let f = noise_floor(&spec).unwrap();
            let dt = 1.0 / spec.sample_rate_hz;
            let tau = 2.0 * std::f64::consts::PI;
            let closed = spec.depth_sigma
                * (2.0 * dt * tau.powi(4) * spec.cutoff_hz.powi(5) * std::f64::consts::PI / 20.0)
                    .sqrt();
            assert!(
                (f.depth / closed - 1.0).abs() < 2e-3,
                "{stencil:?}: {} vs {closed}",
                f.depth
            );
            assert_eq!(f.gravimeter, 0.0);
            assert_eq!(f.total, f.depth);
        }
    }

    #[test]
    fn rate_term_scales_with_lever_arm_and_vanishes_without_it() {
        let base = NoiseFloorSpec::default();
        assert_eq!(noise_floor(&base).unwrap().attitude_rate, 0.0);
        let one = NoiseFloorSpec {
            lever: LeverArm {
                x: 1.0,
                y: 0.0,
                z: 0.0,
            },
            ..base
        };
        let two = NoiseFloorSpec {
            lever: LeverArm {
                x: 2.0,
                y: 0.0,
                z: 0.0,
            },
            ..base
        };
        let a1 = noise_floor(&one).unwrap().attitude_rate;
        let a2 = noise_floor(&two).unwrap().attitude_rate;
        assert!(a1 > 0.0);
        assert!((a2 / a1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn bad_spec_is_an_error() {
        let spec = NoiseFloorSpec {
            depth_sigma: -1.0,
            ..NoiseFloorSpec::default()
        };
        assert!(matches!(
            noise_floor(&spec),
            Err(ReduceError::InvalidParameter {
                name: "depth_sigma",
                ..
            })
        ));
        let spec = NoiseFloorSpec {
            cutoff_hz: 6.0,
            ..NoiseFloorSpec::default()
        };
        assert!(matches!(
            noise_floor(&spec),
            Err(ReduceError::CutoffOutOfRange { .. })
        ));
    }
}
