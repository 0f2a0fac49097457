//! SI units with their FMI 2.0 base-unit exponents and display units.
//!
//! Only the units a table uses are written into its UnitDefinitions.

use std::f64::consts::PI;

/// A display unit: `display = factor * value + offset` (FMI 2.0 §2.2.2).
#[derive(Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// An SI unit as exponents of the SI base units (plus rad, which FMI lists as a base unit).
#[derive(Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    /// Display units, the first being the default one shown to users.
    pub display: &'static [DisplayUnit],
}

impl Unit {
    pub const fn new(name: &'static str) -> Unit {
        Unit {
            name,
            kg: 0,
            m: 0,
            s: 0,
            rad: 0,
            display: &[],
        }
    }
    pub const fn kg(mut self, e: i32) -> Unit {
        self.kg = e;
        self
    }
    pub const fn m(mut self, e: i32) -> Unit {
        self.m = e;
        self
    }
    pub const fn s(mut self, e: i32) -> Unit {
        self.s = e;
        self
    }
    pub const fn rad(mut self, e: i32) -> Unit {
        self.rad = e;
        self
    }
    pub const fn display(mut self, d: &'static [DisplayUnit]) -> Unit {
        self.display = d;
        self
    }
    /// The default display unit's name, if any.
    pub fn default_display(&self) -> Option<&'static str> {
        self.display.first().map(|d| d.name)
    }
}

const RAD_TO_DEG: f64 = 180.0 / PI;

/// 1 mGal = 1e-5 m/s², so display = 1e5 · value.
pub const MGAL: DisplayUnit = DisplayUnit {
    name: "mGal",
    factor: 1e5,
    offset: 0.0,
};

pub const M: Unit = Unit::new("m").m(1);
pub const S: Unit = Unit::new("s").s(1);
pub const HZ: Unit = Unit::new("Hz").s(-1);
pub const M_PER_S: Unit = Unit::new("m/s").m(1).s(-1);
/// Acceleration; gravity variables use it with display unit mGal.
pub const M_PER_S2: Unit = Unit::new("m/s2").m(1).s(-2).display(&[MGAL]);
pub const M_PER_S3: Unit = Unit::new("m/s3").m(1).s(-3);
pub const RAD: Unit = Unit::new("rad").rad(1).display(&[DisplayUnit {
    name: "deg",
    factor: RAD_TO_DEG,
    offset: 0.0,
}]);
pub const RAD_PER_S: Unit = Unit::new("rad/s").rad(1).s(-1).display(&[DisplayUnit {
    name: "deg/s",
    factor: RAD_TO_DEG,
    offset: 0.0,
}]);
pub const RAD_PER_S2: Unit = Unit::new("rad/s2").rad(1).s(-2).display(&[DisplayUnit {
    name: "deg/s2",
    factor: RAD_TO_DEG,
    offset: 0.0,
}]);
/// Pitch per heave acceleration (Table I k3): (rad/s²)/(m/s²).
pub const RAD_PER_M: Unit = Unit::new("rad/m").rad(1).m(-1).display(&[DisplayUnit {
    name: "deg/m",
    factor: RAD_TO_DEG,
    offset: 0.0,
}]);
/// Pitch acceleration per heave velocity (Table I k4): (rad/s²)/(m/s).
pub const RAD_PER_M_S: Unit = Unit::new("rad/(m.s)")
    .rad(1)
    .m(-1)
    .s(-1)
    .display(&[DisplayUnit {
        name: "deg/(m.s)",
        factor: RAD_TO_DEG,
        offset: 0.0,
    }]);
pub const PER_M: Unit = Unit::new("1/m").m(-1);
pub const PER_S: Unit = Unit::new("1/s").s(-1);
pub const PER_S2: Unit = Unit::new("1/s2").s(-2);
pub const KG_PER_M3: Unit = Unit::new("kg/m3").kg(1).m(-3);
/// Gravity gradient, with display unit mGal/m.
pub const PER_S2_GRADIENT: Unit = Unit::new("(m/s2)/m").s(-2).display(&[DisplayUnit {
    name: "mGal/m",
    factor: 1e5,
    offset: 0.0,
}]);
/// Squared acceleration (noise power), with display unit mGal².
pub const M2_PER_S4: Unit = Unit::new("m2/s4").m(2).s(-4).display(&[DisplayUnit {
    name: "mGal2",
    factor: 1e10,
    offset: 0.0,
}]);
