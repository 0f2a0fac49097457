//! The clearance sweep's derived table, `<sweep>_safe.csv`: map by map, the smallest swept value
//! that kept every run above the safety floor.

use serde::Serialize;

use super::rows::StudyRow;

/// How to read [`SafeClearance::map_clearance_m`] against the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SafeBound {
    /// The grid's lowest value was already safe: the map may need less.
    GridLowest,
    /// The grid value below it had a run below the floor: the need lies between the two.
    Above,
    /// The grid's largest value had a run below the floor: no value on the grid is safe.
    NoneOnGrid,
}

/// One map's row of the derived table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SafeClearance {
    pub map_rms_m: f64,
    pub map_footprint_m: f64,
    pub planner: String,
    /// Runs (seeds) per grid value, the fewest over the grid.
    pub n: usize,
    /// The smallest grid value from which on every grid value had no run below the floor
    /// (a safe value under an unsafe one does not count); `None` (empty): no such value.
    pub map_clearance_m: Option<f64>,
    pub bound: SafeBound,
    /// The grid value just below `map_clearance_m`, which had a run below the floor (NaN
    /// unless `bound` is `above`).
    pub unsafe_below_m: f64,
    /// Lowest true altitude over the runs (m) and std (mGal) at `map_clearance_m` (NaN: none).
    pub min_altitude_m: f64,
    pub std_mgal: f64,
    /// The grid's largest value and its runs below the floor.
    pub grid_high_m: f64,
    pub below_floor_at_grid_high: usize,
}

/// The derived table of a crossing sweep's `rows`: one entry per (map, planner), in the order
/// they first appear. Rows without a map or a `below_floor` count are left out.
pub(super) fn safe_clearances(rows: &[StudyRow]) -> Vec<SafeClearance> {
    type Key<'a> = (f64, f64, &'a str);
    let mut keys: Vec<Key> = Vec::new();
    for r in rows {
        if let (Some(rms), Some(fp), Some(_)) = (r.map_rms_m, r.map_footprint_m, r.below_floor) {
            let k = (rms, fp, r.planner.as_str());
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    keys.into_iter()
        .filter_map(|(rms, fp, planner)| {
            let mine: Vec<&StudyRow> = rows
                .iter()
                .filter(|r| {
                    r.map_rms_m == Some(rms)
                        && r.map_footprint_m == Some(fp)
                        && r.planner == planner
                        && r.below_floor.is_some()
                })
                .collect();
            smallest_safe(rms, fp, planner, mine)
        })
        .collect()
}

/// One map's entry from its rows (any order); `None` when it has no rows.
fn smallest_safe(
    rms: f64,
    footprint: f64,
    planner: &str,
    mut rows: Vec<&StudyRow>,
) -> Option<SafeClearance> {
    rows.sort_by(|a, b| a.value.total_cmp(&b.value));
    let high = *rows.last()?;
    let safe = |r: &&&StudyRow| r.below_floor == Some(0);
    // The first index from which every row is safe (rows.len(): none).
    let first = rows.len() - rows.iter().rev().take_while(safe).count();
    let at = rows.get(first);
    let bound = match first {
        0 => SafeBound::GridLowest,
        i if i == rows.len() => SafeBound::NoneOnGrid,
        _ => SafeBound::Above,
    };
    let nan_or = |f: fn(&StudyRow) -> f64| at.map_or(f64::NAN, |r| f(r));
    Some(SafeClearance {
        map_rms_m: rms,
        map_footprint_m: footprint,
        planner: planner.to_string(),
        n: rows.iter().map(|r| r.n).min().unwrap_or(0),
        map_clearance_m: at.map(|r| r.value),
        bound,
        unsafe_below_m: match bound {
            SafeBound::Above => rows[first - 1].value,
            SafeBound::GridLowest | SafeBound::NoneOnGrid => f64::NAN,
        },
        min_altitude_m: nan_or(|r| r.min_altitude_m),
        std_mgal: nan_or(|r| r.std_mgal),
        grid_high_m: high.value,
        below_floor_at_grid_high: high.below_floor.unwrap_or(0),
    })
}

#[cfg(test)]
mod safe_clearance_tests {
    use super::{safe_clearances, SafeBound, StudyRow};
    use crate::survey::study::SweepKind;

    const GRID: [f64; 4] = [9.0, 10.0, 15.0, 20.0];

    /// A row of map (rms, 50 m) at `value` with `below` of 5 runs below the floor.
    fn row(rms: f64, value: f64, below: usize) -> StudyRow {
        let nan = f64::NAN;
        StudyRow {
            sweep: SweepKind::MapClearance,
            parameter: "map_clearance".into(),
            value,
            planner: "optimal".into(),
            n: 5,
            std_mgal: value / 10.0,
            std_ci_low: nan,
            std_ci_high: nan,
            excess_mgal: nan,
            inband_jerk_rms: nan,
            predicted_mgal: nan,
            min_altitude_m: value - rms,
            seafloor_rms_slope: nan,
            delay_hat_ms: nan,
            delay_hat_ci_low_ms: nan,
            delay_hat_ci_high_ms: nan,
            delay_hat_min_ms: nan,
            delay_hat_max_ms: nan,
            expected_delay_ms: nan,
            compensated_std_mgal: nan,
            compensated_ci_low: nan,
            compensated_ci_high: nan,
            below_floor: Some(below),
            map_rms_m: Some(rms),
            map_footprint_m: Some(50.0),
        }
    }

    fn rows(rms: f64, below: [usize; 4]) -> Vec<StudyRow> {
        GRID.iter()
            .zip(below)
            .map(|(&v, b)| row(rms, v, b))
            .collect()
    }

    #[test]
    fn the_smallest_value_from_which_every_larger_one_is_safe() {
        let s = safe_clearances(&rows(3.0, [2, 1, 0, 0]));
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].map_clearance_m, Some(15.0));
        assert_eq!(s[0].bound, SafeBound::Above);
        assert_eq!(s[0].unsafe_below_m, 10.0);
        // The row at 15 m: its lowest altitude and std, not another's.
        assert_eq!((s[0].min_altitude_m, s[0].std_mgal), (12.0, 1.5));
        assert_eq!((s[0].grid_high_m, s[0].below_floor_at_grid_high), (20.0, 0));
    }

    #[test]
    fn a_safe_grid_lowest_says_the_map_may_need_less() {
        let s = safe_clearances(&rows(1.5, [0, 0, 0, 0]));
        assert_eq!(s[0].map_clearance_m, Some(9.0));
        assert_eq!(s[0].bound, SafeBound::GridLowest);
        assert!(s[0].unsafe_below_m.is_nan());
    }

    #[test]
    fn no_safe_value_on_the_grid_is_said_not_the_largest_picked() {
        let s = safe_clearances(&rows(10.0, [3, 2, 1, 1]));
        assert_eq!(s[0].map_clearance_m, None);
        assert_eq!(s[0].bound, SafeBound::NoneOnGrid);
        assert!(s[0].min_altitude_m.is_nan() && s[0].std_mgal.is_nan());
        assert_eq!((s[0].grid_high_m, s[0].below_floor_at_grid_high), (20.0, 1));
        // Only the largest value safe: that one.
        let s = safe_clearances(&rows(10.0, [1, 1, 1, 0]));
        assert_eq!(
            (s[0].map_clearance_m, s[0].bound),
            (Some(20.0), SafeBound::Above)
        );
    }

    #[test]
    fn a_safe_value_under_an_unsafe_one_does_not_count() {
        let s = safe_clearances(&rows(5.0, [1, 0, 1, 0]));
        assert_eq!(s[0].map_clearance_m, Some(20.0));
        assert_eq!(s[0].unsafe_below_m, 15.0);
    }

    #[test]
    fn maps_are_kept_apart_in_order_and_rows_sorted_by_value() {
        let mut all = rows(5.0, [1, 1, 0, 0]);
        all.extend(rows(1.5, [0, 0, 0, 0]));
        all.reverse();
        let s = safe_clearances(&all);
        let got: Vec<(f64, Option<f64>)> =
            s.iter().map(|e| (e.map_rms_m, e.map_clearance_m)).collect();
        assert_eq!(got, [(1.5, Some(9.0)), (5.0, Some(15.0))]);
        // Rows without a below-floor count (another sweep's) make no entry.
        let mut other = row(3.0, 9.0, 0);
        other.below_floor = None;
        assert!(safe_clearances(&[other]).is_empty());
    }
}
