//! The world the sensors see: the seafloor profile along the track, the buried sources,
//! the normal free-water gradient and (optionally) the gravity of the seafloor relief.

use crate::gravity::{polygon_2d_gz, Prism, Sphere, VerticalCylinder};
use crate::seafloor::{Profile, SeafloorError};
use serde::{Deserialize, Serialize};

/// One buried density contrast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Source {
    /// A homogeneous sphere.
    Sphere(Sphere),
    /// A vertical circular cylinder.
    Cylinder(VerticalCylinder),
    /// A rectangular prism.
    Prism(Prism),
}

impl Source {
    /// Vertical attraction at `p`, m/s², positive down.
    #[inline]
    pub fn gz(&self, p: [f64; 3]) -> f64 {
        match self {
            Source::Sphere(s) => s.gz(p),
            Source::Cylinder(c) => c.gz(p),
            Source::Prism(b) => b.gz(p),
        }
    }
}

/// Normal-gravity option: the vertical gradient of normal gravity inside the water column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalGradient {
    /// dg/dz in water, 1/s² (default 2.2246e-6 = 0.22246 mGal/m, see docs).
    pub gradient: f64,
    /// Depth at which the gravimeter's reference value is taken, m.
    pub reference_depth: f64,
}

/// The seafloor relief as a 2-D body (infinite across track) of rock–water contrast, bounded
/// above by the profile and below by the profile's deepest point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Relief {
    /// Rock minus water density, kg/m³.
    pub density_contrast: f64,
    /// Closed polygon (x, z): the profile nodes, then the bottom corners.
    pub polygon: Vec<(f64, f64)>,
}

impl Relief {
    /// Build from a profile.
    pub fn new(profile: &Profile, density_contrast: f64) -> Relief {
        let xs = profile.xs();
        let ds = profile.depths();
        let bottom = ds.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut polygon: Vec<(f64, f64)> = xs.iter().cloned().zip(ds.iter().cloned()).collect();
        let (x0, x1) = profile.range();
        polygon.push((x1, bottom));
        polygon.push((x0, bottom));
        Relief {
            density_contrast,
            polygon,
        }
    }

    /// Vertical attraction at (x, z) of an observer above the seafloor.
    pub fn gz(&self, x: f64, z: f64) -> f64 {
        polygon_2d_gz(&self.polygon, (x, z), self.density_contrast)
    }
}

/// Gravity at a point, split into its parts (m/s², positive down).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Field {
    /// Anomaly: sources plus (if on) the relief.
    pub anomaly: f64,
    /// Normal-gravity change from the reference depth: gradient·(z − reference_depth).
    pub normal: f64,
}

impl Field {
    /// What the gravimeter sees relative to its reference value (before acceleration).
    pub fn total(&self) -> f64 {
        self.anomaly + self.normal
    }
}

/// The world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct World {
    /// The seafloor profile along the track.
    pub seafloor: Profile,
    /// The buried sources.
    pub sources: Vec<Source>,
    /// Cross-track position of the track line, m.
    pub track_y: f64,
    /// The normal gradient, if on.
    pub normal: Option<NormalGradient>,
    /// The relief's gravity, if on.
    pub relief: Option<Relief>,
}

impl World {
    /// Seafloor depth under along-track position `x`.
    pub fn seafloor_depth(&self, x: f64) -> Result<f64, SeafloorError> {
        self.seafloor.depth_at(x)
    }

    /// [`World::seafloor_depth`] for a caller that keeps the last segment found in `hint`
    /// ([`Profile::depth_near`]): the same value, found faster along a track.
    #[inline]
    pub fn seafloor_depth_near(&self, x: f64, hint: &mut usize) -> Result<f64, SeafloorError> {
        self.seafloor.depth_near(x, hint)
    }

    /// Gravity at `p = [x, y, z]`. (Always inline, with the sphere's: `p` stays in
    /// registers instead of being stored by the caller and reloaded wider here; `#[inline]`
    /// alone left it a call.)
    #[inline(always)]
    pub fn field(&self, p: [f64; 3]) -> Field {
        let mut anomaly: f64 = self.sources.iter().map(|s| s.gz(p)).sum();
        if let Some(r) = &self.relief {
            anomaly += r.gz(p[0], p[2]);
        }
        let normal = match &self.normal {
            Some(n) => n.gradient * (p[2] - n.reference_depth),
            None => 0.0,
        };
        Field { anomaly, normal }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gravity::{G, MGAL};
    use std::f64::consts::PI;

    fn flat(depth: f64) -> Profile {
        Profile::new(vec![-1e6, 1e6], vec![depth, depth]).unwrap()
    }

    #[test]
    fn normal_gradient_increases_downward_from_reference() {
        let w = World {
            seafloor: flat(2000.0),
            sources: vec![],
            track_y: 0.0,
            normal: Some(NormalGradient {
                gradient: 0.2225 * MGAL,
                reference_depth: 1000.0,
            }),
            relief: None,
        };
        let f = w.field([0.0, 0.0, 1010.0]);
        assert!((f.normal / MGAL - 2.225).abs() < 1e-12);
        assert_eq!(f.anomaly, 0.0);
    }

    #[test]
    fn relief_of_a_step_seafloor_tends_to_half_slab_values() {
        // Seafloor 100 m shallower for x > 0: far to the right the relief body (thickness
        // 100 m above the deepest level) acts as a full slab, far to the left as nothing.
        let xs = vec![-1e6, -0.5, 0.5, 1e6];
        let ds = vec![2100.0, 2100.0, 2000.0, 2000.0];
        let p = Profile::new(xs, ds).unwrap();
        let r = Relief::new(&p, 1643.0);
        let slab = 2.0 * PI * G * 1643.0 * 100.0;
        let right = r.gz(50_000.0, 1990.0);
        let left = r.gz(-50_000.0, 2090.0);
        assert!((right / slab - 1.0).abs() < 2e-3, "{}", right / slab);
        assert!(left.abs() / slab < 2e-3, "{}", left / slab);
        // Above the step the value is about half the slab.
        let mid = r.gz(0.0, 1000.0);
        assert!((mid / slab - 0.5).abs() < 0.05, "{}", mid / slab);
    }
}
