//! The survey line: two map points, and its text form "X0,Y0:X1,Y1".

use super::error::BathyError;
use std::str::FromStr;

/// A straight survey line from `start` to `end`, projected metres (x east, y north).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Start point [x, y], m.
    pub start: [f64; 2],
    /// End point [x, y], m.
    pub end: [f64; 2],
}

impl Line {
    /// Length of the line, m.
    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }

    /// The map point at fraction `t` (0 = start, 1 = end) of the line.
    pub fn point_at(&self, t: f64) -> [f64; 2] {
        [
            self.start[0] + (self.end[0] - self.start[0]) * t,
            self.start[1] + (self.end[1] - self.start[1]) * t,
        ]
    }
}

impl FromStr for Line {
    type Err = BathyError;

    /// "X0,Y0:X1,Y1" (spaces allowed around the numbers).
    fn from_str(text: &str) -> Result<Self, BathyError> {
        let bad = |what: &str| BathyError::BadLine {
            text: text.to_string(),
            what: what.to_string(),
        };
        let (a, b) = text
            .split_once(':')
            .ok_or_else(|| bad("no ':' between the two points"))?;
        let point = |p: &str| -> Result<[f64; 2], BathyError> {
            let (x, y) = p
                .split_once(',')
                .ok_or_else(|| bad("a point without ','"))?;
            let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            match (num(x), num(y)) {
                (Some(x), Some(y)) => Ok([x, y]),
                _ => Err(bad(&format!("{:?} is not two finite numbers", p.trim()))),
            }
        };
        let line = Line {
            start: point(a)?,
            end: point(b)?,
        };
        if line.length() > 0.0 {
            Ok(line)
        } else {
            Err(bad("start and end are the same point"))
        }
    }
}
