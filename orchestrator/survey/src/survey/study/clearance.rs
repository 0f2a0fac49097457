//! The clearance sweep's derived table, `<sweep>_safe.csv`: map by map, the smallest swept value
//! that kept every run above the safety floor.

use serde::Serialize;

/// What the derived table reads of one row of the sweep (one value on one map, one planner).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct GridPoint<'a> {
    pub(super) map_rms_m: f64,
    pub(super) map_footprint_m: f64,
    pub(super) planner: &'a str,
    pub(super) value: f64,
    /// Runs (seeds) and how many went below the floor.
    pub(super) n: usize,
    pub(super) below_floor: usize,
    pub(super) min_altitude_m: f64,
    pub(super) std_mgal: f64,
}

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

/// The derived table of a crossing sweep's grid points: one entry per (map, planner), in the
/// order they first appear.
pub(super) fn safe_clearances(points: &[GridPoint]) -> Vec<SafeClearance> {
    let key = |p: &GridPoint| (p.map_rms_m, p.map_footprint_m, p.planner.to_string());
    let mut keys = Vec::new();
    for p in points {
        if !keys.contains(&key(p)) {
            keys.push(key(p));
        }
    }
    keys.into_iter()
        .filter_map(|k| {
            let mine: Vec<&GridPoint> = points.iter().filter(|p| key(p) == k).collect();
            smallest_safe(mine)
        })
        .collect()
}

/// One map's entry from its points (any order); `None` when it has none.
fn smallest_safe(mut points: Vec<&GridPoint>) -> Option<SafeClearance> {
    points.sort_by(|a, b| a.value.total_cmp(&b.value));
    let high = *points.last()?;
    let safe = |p: &&&GridPoint| p.below_floor == 0;
    // The first index from which every point is safe (points.len(): none).
    let first = points.len() - points.iter().rev().take_while(safe).count();
    let at = points.get(first);
    let bound = match first {
        0 => SafeBound::GridLowest,
        i if i == points.len() => SafeBound::NoneOnGrid,
        _ => SafeBound::Above,
    };
    let nan_or = |f: fn(&GridPoint) -> f64| at.map_or(f64::NAN, |p| f(p));
    Some(SafeClearance {
        map_rms_m: high.map_rms_m,
        map_footprint_m: high.map_footprint_m,
        planner: high.planner.to_string(),
        n: points.iter().map(|p| p.n).min().unwrap_or(0),
        map_clearance_m: at.map(|p| p.value),
        bound,
        unsafe_below_m: match bound {
            SafeBound::Above => points[first - 1].value,
            SafeBound::GridLowest | SafeBound::NoneOnGrid => f64::NAN,
        },
        min_altitude_m: nan_or(|p| p.min_altitude_m),
        std_mgal: nan_or(|p| p.std_mgal),
        grid_high_m: high.value,
        below_floor_at_grid_high: high.below_floor,
    })
}

#[cfg(test)]
mod safe_clearance_tests {
    use super::{safe_clearances, GridPoint, SafeBound};

    const GRID: [f64; 4] = [9.0, 10.0, 15.0, 20.0];

    /// Map (rms, 50 m) at `value` with `below` of 5 runs below the floor.
    fn point(rms: f64, value: f64, below: usize) -> GridPoint<'static> {
        GridPoint {
            map_rms_m: rms,
            map_footprint_m: 50.0,
            planner: "optimal",
            value,
            n: 5,
            below_floor: below,
            min_altitude_m: value - rms,
            std_mgal: value / 10.0,
        }
    }

    fn grid(rms: f64, below: [usize; 4]) -> Vec<GridPoint<'static>> {
        GRID.iter()
            .zip(below)
            .map(|(&v, b)| point(rms, v, b))
            .collect()
    }

    #[test]
    fn the_smallest_value_from_which_every_larger_one_is_safe() {
        let s = safe_clearances(&grid(3.0, [2, 1, 0, 0]));
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].map_clearance_m, Some(15.0));
        assert_eq!(s[0].bound, SafeBound::Above);
        assert_eq!(s[0].unsafe_below_m, 10.0);
        // The point at 15 m: its lowest altitude and std, not another's.
        assert_eq!((s[0].min_altitude_m, s[0].std_mgal), (12.0, 1.5));
        assert_eq!((s[0].grid_high_m, s[0].below_floor_at_grid_high), (20.0, 0));
    }

    #[test]
    fn a_safe_grid_lowest_says_the_map_may_need_less() {
        let s = safe_clearances(&grid(1.5, [0, 0, 0, 0]));
        assert_eq!(s[0].map_clearance_m, Some(9.0));
        assert_eq!(s[0].bound, SafeBound::GridLowest);
        assert!(s[0].unsafe_below_m.is_nan());
    }

    #[test]
    fn no_safe_value_on_the_grid_is_said_not_the_largest_picked() {
        let s = safe_clearances(&grid(10.0, [3, 2, 1, 1]));
        assert_eq!(s[0].map_clearance_m, None);
        assert_eq!(s[0].bound, SafeBound::NoneOnGrid);
        assert!(s[0].min_altitude_m.is_nan() && s[0].std_mgal.is_nan());
        assert_eq!((s[0].grid_high_m, s[0].below_floor_at_grid_high), (20.0, 1));
        // Only the largest value safe: that one.
        let s = safe_clearances(&grid(10.0, [1, 1, 1, 0]));
        assert_eq!(
            (s[0].map_clearance_m, s[0].bound),
            (Some(20.0), SafeBound::Above)
        );
    }

    #[test]
    fn a_safe_value_under_an_unsafe_one_does_not_count() {
        let s = safe_clearances(&grid(5.0, [1, 0, 1, 0]));
        assert_eq!(s[0].map_clearance_m, Some(20.0));
        assert_eq!(s[0].unsafe_below_m, 15.0);
    }

    #[test]
    fn maps_are_kept_apart_in_order_and_points_sorted_by_value() {
        let mut all = grid(5.0, [1, 1, 0, 0]);
        all.extend(grid(1.5, [0, 0, 0, 0]));
        all.reverse();
        let s = safe_clearances(&all);
        let got: Vec<(f64, Option<f64>)> =
            s.iter().map(|e| (e.map_rms_m, e.map_clearance_m)).collect();
        assert_eq!(got, [(1.5, Some(9.0)), (5.0, Some(15.0))]);
        assert!(safe_clearances(&[]).is_empty());
    }
}
