//! What each sweep of the study varies, and the names it goes by.

use serde::Serialize;

/// What a sweep varies. Every use matches on it exhaustively, so a new sweep cannot fall into
/// another's handling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SweepKind {
    /// `sensors.gravimeter_delay` with a zero-offset gravimeter (eq 8's excess noise).
    TimingOffset,
    /// The seafloor's rms height.
    Roughness,
    /// The controller's natural frequency (C1, C2 from ω_n, ζ = 0.7).
    Bandwidth,
    /// A factor on both observer gains L1, L2.
    EstimatorGains,
    /// The smoothed planner's t_f = update period.
    SmoothingTime,
    /// `sensors.gravimeter_delay` with the default gravimeter, the delay estimated.
    ResponseDelay,
    /// The prior map's depth-error rms (the planners that fly on the map only).
    PriorMapRms,
    /// The prior map's multibeam footprint (the planners that fly on the map only).
    PriorMapFootprint,
    /// The optimal planner's `map_clearance`, on each of several prior maps.
    MapClearance,
}

impl SweepKind {
    /// Every sweep, in the study's order.
    pub const ALL: [SweepKind; 9] = [
        SweepKind::TimingOffset,
        SweepKind::Roughness,
        SweepKind::Bandwidth,
        SweepKind::EstimatorGains,
        SweepKind::SmoothingTime,
        SweepKind::ResponseDelay,
        SweepKind::PriorMapRms,
        SweepKind::PriorMapFootprint,
        SweepKind::MapClearance,
    ];

    /// The name on the command line and in file names.
    pub const fn name(self) -> &'static str {
        match self {
            SweepKind::TimingOffset => "timing_offset",
            SweepKind::Roughness => "roughness",
            SweepKind::Bandwidth => "bandwidth",
            SweepKind::EstimatorGains => "estimator_gains",
            SweepKind::SmoothingTime => "smoothing_time",
            SweepKind::ResponseDelay => "response_delay",
            SweepKind::PriorMapRms => "prior_map_rms",
            SweepKind::PriorMapFootprint => "prior_map_footprint",
            SweepKind::MapClearance => "map_clearance",
        }
    }

    /// The sweep varies a timing offset against a zero-offset gravimeter: its excess noise is
    /// compared with eq 8's prediction (d · rms in-band jerk).
    pub const fn predicts_excess(self) -> bool {
        match self {
            SweepKind::TimingOffset => true,
            SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime
            | SweepKind::ResponseDelay
            | SweepKind::PriorMapRms
            | SweepKind::PriorMapFootprint
            | SweepKind::MapClearance => false,
        }
    }

    /// The sweep varies the gravimeter's delay and reports the delay estimated from the data.
    pub const fn estimates_delay(self) -> bool {
        match self {
            SweepKind::ResponseDelay => true,
            SweepKind::TimingOffset
            | SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime
            | SweepKind::PriorMapRms
            | SweepKind::PriorMapFootprint
            | SweepKind::MapClearance => false,
        }
    }

    /// The sweep varies the prior map: its rows count the runs below the safety floor.
    pub const fn varies_prior_map(self) -> bool {
        match self {
            SweepKind::PriorMapRms | SweepKind::PriorMapFootprint | SweepKind::MapClearance => true,
            SweepKind::TimingOffset
            | SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime
            | SweepKind::ResponseDelay => false,
        }
    }

    /// The sweep runs each value on several prior maps: its rows carry the map's quality, and
    /// a derived table the smallest value that kept every run above the floor, map by map.
    pub const fn crosses_maps(self) -> bool {
        match self {
            SweepKind::MapClearance => true,
            SweepKind::TimingOffset
            | SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime
            | SweepKind::ResponseDelay
            | SweepKind::PriorMapRms
            | SweepKind::PriorMapFootprint => false,
        }
    }

    /// The sweep named `name`, if any.
    pub fn from_name(name: &str) -> Option<SweepKind> {
        SweepKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The sweeps' names, in order.
pub const SWEEPS: [&str; 9] = [
    SweepKind::TimingOffset.name(),
    SweepKind::Roughness.name(),
    SweepKind::Bandwidth.name(),
    SweepKind::EstimatorGains.name(),
    SweepKind::SmoothingTime.name(),
    SweepKind::ResponseDelay.name(),
    SweepKind::PriorMapRms.name(),
    SweepKind::PriorMapFootprint.name(),
    SweepKind::MapClearance.name(),
];

impl Serialize for SweepKind {
    /// As its [`SweepKind::name`] (the `sweep` column of a sweep's CSV).
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod sweep_kind_tests {
    use super::{SweepKind, SWEEPS};

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        assert_eq!(SWEEPS.len(), SweepKind::ALL.len());
        for (k, name) in SweepKind::ALL.into_iter().zip(SWEEPS) {
            assert_eq!(k.name(), name);
            assert_eq!(SweepKind::from_name(name), Some(k));
        }
        assert_eq!(SweepKind::from_name("estimator_gain"), None);
        // Exactly one sweep each is compared with eq 8 and estimates the delay.
        let count = |f: fn(SweepKind) -> bool| SweepKind::ALL.into_iter().filter(|&k| f(k)).count();
        assert_eq!(count(SweepKind::predicts_excess), 1);
        assert_eq!(count(SweepKind::estimates_delay), 1);
        assert_eq!(count(SweepKind::varies_prior_map), 3);
        assert_eq!(count(SweepKind::crosses_maps), 1);
        assert!(SweepKind::ALL
            .into_iter()
            .filter(|&k| k.crosses_maps())
            .all(SweepKind::varies_prior_map));
    }
}
