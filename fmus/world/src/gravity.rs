//! Gravity of buried density contrasts: sphere (paper eqs 4-5), vertical cylinder (the MEF
//! example of §II, valid off axis), rectangular prism (Nagy et al. 2000) and the 2-D body of
//! the seafloor relief (Talwani-type line integral).
//!
//! Every function returns the **vertical attraction `g_z` in m/s², positive down**: a body
//! with positive density contrast below the observer gives a positive value (a positive
//! anomaly, stronger downward pull). Coordinates are `[x, y, z]` in metres, `z` depth,
//! positive down (`docs/conventions.md`).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Newtonian constant of gravitation, m³ kg⁻¹ s⁻² (CODATA 2018).
pub const G: f64 = 6.674_30e-11;
/// One milligal in m/s².
pub const MGAL: f64 = 1e-5;

/// 8-point Gauss-Legendre nodes on [-1, 1] (positive half; the rule is symmetric).
pub const GL8_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// Weights matching [`GL8_X`].
pub const GL8_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Composite 8-point Gauss-Legendre rule with `panels` equal panels on [a, b].
pub fn gauss_legendre(f: &dyn Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let n = panels.max(1);
    let w = (b - a) / n as f64;
    let mut sum = 0.0;
    for p in 0..n {
        let mid = a + (p as f64 + 0.5) * w;
        let half = 0.5 * w;
        let mut s = 0.0;
        for i in 0..4 {
            s += GL8_W[i] * (f(mid - half * GL8_X[i]) + f(mid + half * GL8_X[i]));
        }
        sum += s * half;
    }
    sum
}

/// Panel-doubling composite Gauss-Legendre: doubles the panels until two successive results
/// agree to `rel_tol` (relative to the larger magnitude, with an absolute floor `abs_tol`)
/// or `max_panels` is reached; returns the finer estimate.
pub fn integrate(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    rel_tol: f64,
    abs_tol: f64,
    max_panels: usize,
) -> f64 {
    let mut panels = 1;
    let mut prev = gauss_legendre(f, a, b, panels);
    while panels < max_panels {
        panels *= 2;
        let next = gauss_legendre(f, a, b, panels);
        if (next - prev).abs() <= (rel_tol * next.abs().max(prev.abs())).max(abs_tol) {
            return next;
        }
        prev = next;
    }
    prev
}

/// Relative tolerance of the numerical integrals (off-axis cylinder).
pub const QUAD_REL_TOL: f64 = 1e-13;
/// Absolute floor of the numerical integrals, in the integrand's units (m for the cylinder).
const QUAD_ABS_TOL: f64 = 1e-12;
/// Upper bound on panels (each 8 points) in the adaptive integral.
const QUAD_MAX_PANELS: usize = 4096;

/// A homogeneous sphere: the paper's point-mass model (eqs 4-5) outside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sphere {
    /// Centre `[x, y, z]`, m (z depth, positive down).
    pub centre: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
    /// Density contrast Δρ, kg/m³.
    pub density_contrast: f64,
}

impl Sphere {
    /// Anomalous mass M = 4/3 π R³ Δρ, kg.
    pub fn mass(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius.powi(3) * self.density_contrast
    }

    /// Vertical attraction at `p`: the vertical component of GM/d² (eq 4, with d of eq 4),
    /// `g_z = G M (z_c − z) / d³` outside; inside the sphere the uniform-ball field
    /// `4/3 π G Δρ (z_c − z)`.
    #[inline]
    pub fn gz(&self, p: [f64; 3]) -> f64 {
        let dx = self.centre[0] - p[0];
        let dy = self.centre[1] - p[1];
        let dz = self.centre[2] - p[2];
        let d2 = dx * dx + dy * dy + dz * dz;
        let d = d2.sqrt();
        if d >= self.radius {
            G * self.mass() * dz / (d2 * d)
        } else {
            4.0 / 3.0 * PI * G * self.density_contrast * dz
        }
    }
}

/// A vertical circular cylinder, finite or extending to infinite depth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerticalCylinder {
    /// Axis position x, m.
    pub x: f64,
    /// Axis position y, m.
    pub y: f64,
    /// Radius, m (> 0).
    pub radius: f64,
    /// Depth of the top face, m.
    pub top: f64,
    /// Depth of the bottom face, m; `None` = infinite depth.
    pub bottom: Option<f64>,
    /// Density contrast Δρ, kg/m³.
    pub density_contrast: f64,
}

/// `√(h² + R²) − |h|` computed without cancellation.
fn cone_term(h: f64, r: f64) -> f64 {
    if r == 0.0 {
        return 0.0;
    }
    r * r / (h.hypot(r) + h.abs())
}

impl VerticalCylinder {
    /// Vertical attraction at `p`.
    ///
    /// A vertical line element of cross-section dA at horizontal distance r, between the
    /// depths h₁ < h₂ below the observer, attracts with `G Δρ dA [1/√(h₁²+r²) − 1/√(h₂²+r²)]`
    /// (closed form, valid for any signs of h₁, h₂). Integrating over r along a ray from the
    /// observer's vertical gives `Φ(R) = [√(h₁²+R²) − |h₁|] − [√(h₂²+R²) − |h₂|]`, so the
    /// cross-section reduces to one integral over the azimuth ψ around the observer:
    /// `g_z = G Δρ ∫ [Φ(r_out(ψ)) − Φ(r_in(ψ))] dψ`, done by adaptive Gauss-Legendre.
    /// On the axis Φ is constant and this is the closed form `2πGΔρ(√(h²+a²) − h)` (§II).
    pub fn gz(&self, p: [f64; 3]) -> f64 {
        let h1 = self.top - p[2];
        let h2 = self.bottom.map(|b| b - p[2]);
        let phi = |r: f64| -> f64 {
            let upper = cone_term(h1, r);
            let lower = match h2 {
                Some(h2) => cone_term(h2, r),
                None => 0.0,
            };
            upper - lower
        };
        let a = self.radius;
        let s = (p[0] - self.x).hypot(p[1] - self.y);
        let integral = if s < a {
            // Observer's vertical inside the cross-section: r_in = 0, ψ over the full circle,
            // symmetric about ψ = 0.
            let f = |psi: f64| {
                let sp = s * psi.sin();
                phi(s * psi.cos() + (a * a - sp * sp).max(0.0).sqrt())
            };
            2.0 * integrate(&f, 0.0, PI, QUAD_REL_TOL, QUAD_ABS_TOL, QUAD_MAX_PANELS)
        } else {
            // Outside: ψ ∈ [−ψm, ψm], sin ψm = a/s. Substituting sin ψ = (a/s) sin t removes
            // the square-root singularity at the tangents: √(a² − s² sin²ψ) = a cos t and
            // dψ = (a/s) cos t / cos ψ dt.
            let k = a / s;
            let f = |t: f64| {
                let (st, ct) = t.sin_cos();
                let cpsi = (1.0 - k * k * st * st).max(0.0).sqrt();
                if cpsi == 0.0 {
                    return 0.0;
                }
                let r_mid = s * cpsi;
                let half = a * ct;
                (phi(r_mid + half) - phi((r_mid - half).max(0.0))) * k * ct / cpsi
            };
            2.0 * integrate(
                &f,
                0.0,
                PI / 2.0,
                QUAD_REL_TOL,
                QUAD_ABS_TOL,
                QUAD_MAX_PANELS,
            )
        };
        G * self.density_contrast * integral
    }

    /// Closed form on the axis: `2πGΔρ [(√(h₁²+a²) − h₁) − (√(h₂²+a²) − h₂)]` for an
    /// observer above the top (h₁ ≥ 0).
    pub fn gz_on_axis(&self, z: f64) -> f64 {
        let h1 = self.top - z;
        let lower = match self.bottom {
            Some(b) => cone_term(b - z, self.radius),
            None => 0.0,
        };
        2.0 * PI * G * self.density_contrast * (cone_term(h1, self.radius) - lower)
    }
}

/// A rectangular prism with faces parallel to the axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prism {
    /// `[x_min, x_max]`, m.
    pub x: [f64; 2],
    /// `[y_min, y_max]`, m.
    pub y: [f64; 2],
    /// `[top, bottom]` depths, m (top < bottom).
    pub z: [f64; 2],
    /// Density contrast Δρ, kg/m³.
    pub density_contrast: f64,
}

/// `ln(a + r)` with `r = √(a² + b²)`, `q = b²` (sum of the other two squared coordinates),
/// evaluated without cancellation for negative `a`.
fn log_plus_r(a: f64, q: f64, r: f64) -> f64 {
    if a >= 0.0 {
        (a + r).ln()
    } else {
        (q / (r - a)).ln()
    }
}

impl Prism {
    /// Vertical attraction at `p`, Nagy, Papp & Benedek (2000), eq for g_z:
    /// `g_z = −GΔρ ΣΣΣ (−1)^{i+j+k} [ξ ln(η + r) + η ln(ξ + r) − ζ arctan(ξη/(ζr))]`
    /// over the eight corners in observer-relative coordinates (ξ, η, ζ), ζ positive down.
    /// The (0·ln 0) and (0·arctan) limits are taken as 0 (Nagy et al. 2000, §3).
    pub fn gz(&self, p: [f64; 3]) -> f64 {
        let mut sum = 0.0;
        for (i, &xc) in self.x.iter().enumerate() {
            for (j, &yc) in self.y.iter().enumerate() {
                for (k, &zc) in self.z.iter().enumerate() {
                    let xi = xc - p[0];
                    let eta = yc - p[1];
                    let zeta = zc - p[2];
                    let r = (xi * xi + eta * eta + zeta * zeta).sqrt();
                    let mut f = 0.0;
                    if xi != 0.0 {
                        f += xi * log_plus_r(eta, xi * xi + zeta * zeta, r);
                    }
                    if eta != 0.0 {
                        f += eta * log_plus_r(xi, eta * eta + zeta * zeta, r);
                    }
                    if zeta != 0.0 && r > 0.0 {
                        f -= zeta * (xi * eta / (zeta * r)).atan();
                    }
                    let sign = if (i + j + k) % 2 == 0 { 1.0 } else { -1.0 };
                    sum += sign * f;
                }
            }
        }
        // Corner sign convention: the (max, max, max) corner (i = j = k = 1) enters with −1.
        G * self.density_contrast * sum
    }

    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        (self.x[1] - self.x[0]) * (self.y[1] - self.y[0]) * (self.z[1] - self.z[0])
    }
}

/// Vertical attraction of a 2-D body (infinite along y) bounded by the closed polygon
/// `vertices` (x, z), at an observer (x, z) **outside** the polygon.
///
/// From Green's theorem, `g_z = 2GΔρ ∬ ζ/(ξ²+ζ²) dξ dζ = −2GΔρ ∮ ζ dφ` with
/// φ = atan2(ξ, ζ) (single valued on the loop because the observer is outside). Along a
/// straight edge with foot of perpendicular N = (N_ξ, N_ζ) from the observer,
/// `∫ ζ dφ = N_ζ Δφ − N_ξ ln(r₂/r₁)` (the edge form of Talwani et al. 1959).
/// The result does not depend on the orientation of the polygon.
pub fn polygon_2d_gz(vertices: &[(f64, f64)], observer: (f64, f64), density_contrast: f64) -> f64 {
    let n = vertices.len();
    if n < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    let mut area2 = 0.0;
    // Per-vertex angle and log-radius, each computed once and shared by the two edges that
    // meet at the vertex.
    let polar = |(x, z): (f64, f64)| {
        let (px, pz) = (x - observer.0, z - observer.1);
        let r = px.hypot(pz);
        (
            px,
            pz,
            px.atan2(pz),
            if r > 0.0 { r.ln() } else { f64::NEG_INFINITY },
        )
    };
    let mut a = polar(vertices[0]);
    for i in 0..n {
        let (xa, za) = vertices[i];
        let (xb, zb) = vertices[(i + 1) % n];
        area2 += xa * zb - xb * za;
        let b = polar((xb, zb));
        let (x1, z1, phi1, lr1) = a;
        let (x2, z2, phi2, lr2) = b;
        a = b;
        let (dx, dz) = (x2 - x1, z2 - z1);
        let len2 = dx * dx + dz * dz;
        if len2 == 0.0 || !lr1.is_finite() || !lr2.is_finite() {
            continue;
        }
        // Foot of the perpendicular from the origin onto the edge's line.
        let t = -(x1 * dx + z1 * dz) / len2;
        let (nx, nz) = (x1 + t * dx, z1 + t * dz);
        let mut dphi = phi2 - phi1;
        if dphi > PI {
            dphi -= 2.0 * PI;
        } else if dphi <= -PI {
            dphi += 2.0 * PI;
        }
        sum += nz * dphi - nx * (lr2 - lr1);
    }
    // Orientation: the line integral above is for the loop traversed with positive area in
    // the (x, z) frame; flip for the other orientation so the caller need not care.
    let orient = if area2 >= 0.0 { 1.0 } else { -1.0 };
    -2.0 * G * density_contrast * sum * orient
}

/// Sign and unit sanity: mGal helper.
pub fn to_mgal(g: f64) -> f64 {
    g / MGAL
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_15() {
        let f = |x: f64| 16.0 * x.powi(15) + 3.0 * x.powi(14) - x.powi(7) + 2.0;
        let exact = |x: f64| x.powi(16) + 0.2 * x.powi(15) - x.powi(8) / 8.0 + 2.0 * x;
        let v = gauss_legendre(&f, -0.3, 1.1, 1);
        assert!(rel(v, exact(1.1) - exact(-0.3)) < 1e-13, "{v}");
    }

    #[test]
    fn sphere_matches_gm_over_d2_on_top_and_vertical_component_off_top() {
        let s = Sphere {
            centre: [100.0, -20.0, 2776.0],
            radius: 500.0,
            density_contrast: -600.0,
        };
        let gm = G * s.mass();
        // Directly above: eq 4's GM/d² with d = 776 m.
        let top = s.gz([100.0, -20.0, 2000.0]);
        assert!(rel(top, gm / 776.0f64.powi(2)) < 1e-9, "{top}");
        // Off the vertical: the vertical component GM dz/d³.
        let p = [400.0, 30.0, 1950.0];
        let (dx, dy, dz): (f64, f64, f64) = (100.0 - 400.0, -20.0 - 30.0, 2776.0 - 1950.0);
        let d = (dx * dx + dy * dy + dz * dz).sqrt();
        assert!(rel(s.gz(p), gm / (d * d) * dz / d) < 1e-9);
        // Negative density contrast gives a negative anomaly.
        assert!(top < 0.0);
    }

    #[test]
    fn sphere_field_is_continuous_at_its_surface() {
        let s = Sphere {
            centre: [0.0, 0.0, 1000.0],
            radius: 300.0,
            density_contrast: 500.0,
        };
        let out = s.gz([0.0, 0.0, 700.0 - 1e-9]);
        let inn = s.gz([0.0, 0.0, 700.0 + 1e-9]);
        assert!(rel(inn, out) < 1e-9, "{inn} {out}");
    }

    #[test]
    fn cylinder_on_axis_matches_paper_mef_closed_form() {
        // §II: a = 50 m, altitude 20 m, infinite depth, 600 kg/m³ → 0.852 mGal.
        let c = VerticalCylinder {
            x: 10.0,
            y: 5.0,
            radius: 50.0,
            top: 2000.0,
            bottom: None,
            density_contrast: 600.0,
        };
        let closed = 2.0 * PI * G * 600.0 * ((20.0f64.powi(2) + 50.0f64.powi(2)).sqrt() - 20.0);
        let numeric = c.gz([10.0, 5.0, 1980.0]);
        assert!(rel(numeric, closed) < 1e-9, "{numeric} vs {closed}");
        assert!(rel(c.gz_on_axis(1980.0), closed) < 1e-12);
        assert!(
            (to_mgal(closed) - 0.852).abs() < 5e-4,
            "{}",
            to_mgal(closed)
        );
    }

    /// Independent reference: brute-force Gauss-Legendre over the disc in the cylinder's own
    /// polar coordinates (ρ, φ) with the closed-form vertical line element.
    fn cylinder_brute(c: &VerticalCylinder, p: [f64; 3], panels: usize) -> f64 {
        let h1 = c.top - p[2];
        let line = |r2: f64| {
            let upper = 1.0 / (h1 * h1 + r2).sqrt();
            let lower = match c.bottom {
                Some(b) => 1.0 / ((b - p[2]).powi(2) + r2).sqrt(),
                None => 0.0,
            };
            upper - lower
        };
        let outer = |rho: f64| {
            let inner = |ph: f64| {
                let qx = c.x + rho * ph.cos() - p[0];
                let qy = c.y + rho * ph.sin() - p[1];
                line(qx * qx + qy * qy)
            };
            rho * gauss_legendre(&inner, 0.0, 2.0 * PI, panels)
        };
        G * c.density_contrast * gauss_legendre(&outer, 0.0, c.radius, panels)
    }

    #[test]
    fn cylinder_off_axis_agrees_with_independent_quadrature() {
        let c = VerticalCylinder {
            x: 0.0,
            y: 0.0,
            radius: 50.0,
            top: 100.0,
            bottom: Some(400.0),
            density_contrast: -350.0,
        };
        for p in [
            [30.0, 10.0, 60.0],  // inside the cross-section
            [80.0, -40.0, 70.0], // outside
            [200.0, 150.0, 0.0], // far
            [50.0, 0.0, 80.0],   // above the rim
        ] {
            let a = c.gz(p);
            // The brute-force reference converges as its panels grow.
            let b1 = cylinder_brute(&c, p, 16);
            let b2 = cylinder_brute(&c, p, 64);
            assert!(rel(b2, b1) < 1e-6, "reference not converged at {p:?}");
            assert!(rel(a, b2) < 1e-8, "{p:?}: {a} vs {b2}");
        }
    }

    #[test]
    fn cylinder_integral_is_converged() {
        // The adaptive result does not move when the tolerance is tightened by re-running
        // with a much finer fixed rule.
        let c = VerticalCylinder {
            x: 0.0,
            y: 0.0,
            radius: 50.0,
            top: 20.0,
            bottom: None,
            density_contrast: 600.0,
        };
        for s in [0.0, 25.0, 49.0, 50.0, 51.0, 120.0] {
            let p = [s, 0.0, 0.0];
            let a = c.gz(p);
            let fine = cylinder_brute(&c, p, 256);
            assert!(rel(a, fine) < 1e-7, "s {s}: {a} vs {fine}");
        }
    }

    #[test]
    fn finite_cylinder_tends_to_infinite_one() {
        let inf = VerticalCylinder {
            x: 0.0,
            y: 0.0,
            radius: 50.0,
            top: 20.0,
            bottom: None,
            density_contrast: 600.0,
        };
        let p = [70.0, 10.0, 0.0];
        let gi = inf.gz(p);
        let mut last_err = f64::INFINITY;
        for depth in [1e3, 1e4, 1e5, 1e6] {
            let fin = VerticalCylinder {
                bottom: Some(depth),
                ..inf.clone()
            };
            let err = rel(fin.gz(p), gi);
            assert!(err < last_err, "not decreasing at bottom {depth}");
            last_err = err;
        }
        assert!(last_err < 1e-4, "{last_err}");
    }

    #[test]
    fn distant_cylinder_tends_to_point_mass() {
        let c = VerticalCylinder {
            x: 0.0,
            y: 0.0,
            radius: 10.0,
            top: 990.0,
            bottom: Some(1010.0),
            density_contrast: 100.0,
        };
        let m = PI * 100.0 * 20.0 * 100.0;
        let point = |p: [f64; 3]| {
            let d2 = p[0] * p[0] + p[1] * p[1] + (1000.0 - p[2]).powi(2);
            G * m * (1000.0 - p[2]) / (d2 * d2.sqrt())
        };
        let p = [300.0, 400.0, 0.0];
        assert!(rel(c.gz(p), point(p)) < 1e-4);
    }

    fn prism_brute(pr: &Prism, p: [f64; 3], panels: usize) -> f64 {
        let fx = |x: f64| {
            let fy = |y: f64| {
                let fz = |z: f64| {
                    let (dx, dy, dz) = (x - p[0], y - p[1], z - p[2]);
                    let r2 = dx * dx + dy * dy + dz * dz;
                    dz / (r2 * r2.sqrt())
                };
                gauss_legendre(&fz, pr.z[0], pr.z[1], panels)
            };
            gauss_legendre(&fy, pr.y[0], pr.y[1], panels)
        };
        G * pr.density_contrast * gauss_legendre(&fx, pr.x[0], pr.x[1], panels)
    }

    #[test]
    fn prism_agrees_with_volume_quadrature() {
        let pr = Prism {
            x: [-50.0, 80.0],
            y: [-30.0, 40.0],
            z: [200.0, 300.0],
            density_contrast: 400.0,
        };
        for p in [[0.0, 0.0, 0.0], [150.0, -60.0, 100.0], [-50.0, 40.0, 150.0]] {
            let b1 = prism_brute(&pr, p, 4);
            let b2 = prism_brute(&pr, p, 8);
            assert!(rel(b2, b1) < 1e-8, "reference not converged");
            let a = pr.gz(p);
            assert!(rel(a, b2) < 1e-9, "{p:?}: {a} vs {b2}");
            assert!(a > 0.0);
        }
    }

    #[test]
    fn distant_prism_tends_to_point_mass() {
        let pr = Prism {
            x: [-10.0, 10.0],
            y: [-10.0, 10.0],
            z: [990.0, 1010.0],
            density_contrast: 300.0,
        };
        let m = pr.volume() * 300.0;
        let mut last = f64::INFINITY;
        // A cube's quadrupole vanishes: the error falls like (size/d)^4.
        for h in [50.0, 200.0, 800.0] {
            let p = [0.0, 0.0, 1000.0 - h];
            let err = rel(pr.gz(p), G * m / (h * h));
            assert!(err < last);
            last = err;
        }
        assert!(last < 1e-6, "{last}");
    }

    #[test]
    fn wide_prism_tends_to_bouguer_slab() {
        let t = 10.0;
        let pr = Prism {
            x: [-1e6, 1e6],
            y: [-1e6, 1e6],
            z: [100.0, 100.0 + t],
            density_contrast: 1000.0,
        };
        let slab = 2.0 * PI * G * 1000.0 * t;
        assert!(rel(pr.gz([0.0, 0.0, 0.0]), slab) < 1e-4);
    }

    #[test]
    fn polygon_2d_matches_bouguer_slab_and_line_mass() {
        // A very wide 2-D slab of thickness t: 2πGΔρt, for either orientation.
        let t = 25.0;
        let slab = vec![
            (-1e7, 100.0),
            (1e7, 100.0),
            (1e7, 100.0 + t),
            (-1e7, 100.0 + t),
        ];
        let expect = 2.0 * PI * G * 1800.0 * t;
        let g = polygon_2d_gz(&slab, (3.0, 0.0), 1800.0);
        assert!(rel(g, expect) < 1e-5, "{g} vs {expect}");
        let mut rev = slab.clone();
        rev.reverse();
        assert!(rel(polygon_2d_gz(&rev, (3.0, 0.0), 1800.0), expect) < 1e-5);
        // A small square far away: a 2-D line mass, g_z = 2Gλ ζ / d².
        let sq = vec![
            (999.0, 499.0),
            (1001.0, 499.0),
            (1001.0, 501.0),
            (999.0, 501.0),
        ];
        let lambda = 4.0 * 1800.0;
        let (dx, dz): (f64, f64) = (1000.0, 500.0);
        let line = 2.0 * G * lambda * dz / (dx * dx + dz * dz);
        assert!(rel(polygon_2d_gz(&sq, (0.0, 0.0), 1800.0), line) < 1e-5);
    }

    #[test]
    fn polygon_2d_agrees_with_area_quadrature() {
        // A triangle beside and partly above the observer's depth.
        let tri = vec![(10.0, -5.0), (60.0, 40.0), (-20.0, 30.0)];
        let obs = (0.0, -10.0);
        // Reference: integrate 2Gρ ζ/(ξ²+ζ²) over the triangle by scanning z.
        let rho = 1000.0;
        let edge_x = |z: f64| -> (f64, f64) {
            // x range of the triangle at depth z
            let mut xs = vec![];
            for i in 0..3 {
                let (xa, za) = tri[i];
                let (xb, zb) = tri[(i + 1) % 3];
                if (z - za) * (z - zb) <= 0.0 && za != zb {
                    xs.push(xa + (z - za) / (zb - za) * (xb - xa));
                }
            }
            let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let fz = |z: f64| {
            let (lo, hi) = edge_x(z);
            let zeta = z - obs.1;
            // closed form in x: ∫ ζ/(ξ²+ζ²) dξ = atan(ξ/ζ)
            ((hi - obs.0) / zeta).atan() - ((lo - obs.0) / zeta).atan()
        };
        let zs = [-5.0, 30.0, 40.0];
        let reference = 2.0
            * G
            * rho
            * (gauss_legendre(&fz, zs[0], zs[1], 64) + gauss_legendre(&fz, zs[1], zs[2], 64));
        let g = polygon_2d_gz(&tri, obs, rho);
        assert!(rel(g, reference) < 1e-9, "{g} vs {reference}");
    }
}
