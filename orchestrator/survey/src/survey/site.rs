//! A surveyed line instead of the synthetic world: the map along a real line is the Planner's
//! prior map, and the map plus seeded von Kármán detail (what the map does not resolve) is the
//! SensorSuite's truth. A scenario with a [`Site`] flies from x = 0 to the line's length; the
//! default scenarios have none and run as before.

use std::path::Path;

use drape_world::description::{SeafloorDetail, SeafloorSpec, WorldDescription};
use serde::{Deserialize, Serialize};

use super::error::SurveyError;

/// Grid step of the truth's detail, m (the synthetic seafloor's).
pub const DETAIL_DX: f64 = 1.0;

/// The map of a line and the detail its truth adds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    /// (x along the line, depth positive down) of the map, m; x strictly increasing, covering
    /// [0, the line's length].
    pub map: Vec<(f64, f64)>,
    /// rms of the seeded detail added to the map for the truth, m (0: the map is the truth).
    pub detail_rms: f64,
}

impl Site {
    /// Finite rows, x strictly increasing, covering [0, `length`]; detail rms finite, ≥ 0.
    pub fn validate(&self, length: f64) -> Result<(), SurveyError> {
        let bad = |m: String| Err(SurveyError::Scenario(format!("site map: {m}")));
        if self.map.len() < 2 {
            return bad(format!("{} rows, need at least 2", self.map.len()));
        }
        for (i, &(x, d)) in self.map.iter().enumerate() {
            if !(x.is_finite() && d.is_finite()) {
                return bad(format!("row {i} ({x}, {d}) is not finite"));
            }
            if i > 0 && x <= self.map[i - 1].0 {
                return bad(format!("row {i}: x = {x} does not increase"));
            }
        }
        let (first, last) = (self.map[0].0, self.map[self.map.len() - 1].0);
        if first > 0.0 || last < length {
            return bad(format!(
                "covers x in [{first}, {last}] m, the line needs [0, {length}] m"
            ));
        }
        if !(self.detail_rms.is_finite() && self.detail_rms >= 0.0) {
            return Err(SurveyError::Scenario(format!(
                "site detail_rms = {}: must be finite and >= 0",
                self.detail_rms
            )));
        }
        Ok(())
    }

    /// The map over [`lo`, `hi`]: its rows, held flat beyond its ends (the Planner holds the
    /// end value too; the SensorSuite needs a seafloor under every position).
    pub fn rows(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        let mut rows = Vec::with_capacity(self.map.len() + 2);
        let (first, last) = (self.map[0], self.map[self.map.len() - 1]);
        if lo < first.0 {
            rows.push((lo, first.1));
        }
        rows.extend(self.map.iter().copied());
        if hi > last.0 {
            rows.push((hi, last.1));
        }
        rows
    }

    /// Depth of the map at `x` (linear; the end value beyond the ends).
    pub fn depth_at(&self, x: f64) -> f64 {
        let m = &self.map;
        let i = m.partition_point(|r| r.0 <= x).clamp(1, m.len() - 1);
        let ((x0, d0), (x1, d1)) = (m[i - 1], m[i]);
        let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        d0 + (d1 - d0) * t
    }

    /// The SensorSuite's world: the map's CSV `truth_file` (see [`Site::rows`]) plus detail of
    /// `length` and `hurst` at this site's rms, seeded by the run's seed; no sources (the
    /// survey's std is of the reduced gravity's error).
    pub fn world(&self, truth_file: &Path, length: f64, hurst: f64) -> WorldDescription {
        let detail = (self.detail_rms > 0.0).then_some(SeafloorDetail {
            rms_height: self.detail_rms,
            length,
            hurst,
            dx: DETAIL_DX,
        });
        WorldDescription {
            seafloor: SeafloorSpec::Csv {
                file: truth_file.display().to_string(),
                detail,
            },
            sources: Vec::new(),
        }
    }
}
