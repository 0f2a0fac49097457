use super::*;

/// A 300 m line down a 5 % slope from 2000 m, mapped every 5 m.
fn slope() -> Vec<(f64, f64)> {
    (0..=60)
        .map(|i| (5.0 * i as f64, 2000.0 + 0.25 * i as f64))
        .collect()
}

fn spec(detail_rms: f64, seeds: std::ops::Range<u64>) -> FlightSpec {
    FlightSpec {
        profile: slope(),
        detail_rms,
        speed: 1.0,
        planner_sets: vec![("planner.jerk_weight".into(), "1e7".into())],
        sensor_sets: vec![("sensors.gravimeter_sigma".into(), "1e-6".into())],
        seeds,
        system: crate::survey::runner::default_system_path(),
        load: LoadOptions::from_env(),
    }
}

fn bits(r: &FlightResult) -> Vec<String> {
    r.rows
        .iter()
        .map(|w| {
            format!(
                "{} {} {:x} {:x} {} {:x}",
                w.planner,
                w.seed,
                w.std_mgal.to_bits(),
                w.min_clearance_m.to_bits(),
                w.below_floor,
                w.inband_jerk.to_bits()
            )
        })
        .collect()
}

#[test]
fn a_flight_has_a_row_per_planner_and_seed_and_repeats_bit_for_bit() {
    let s = spec(2.0, 3..5);
    let a = fly(&s).unwrap();
    assert_eq!(a.rows.len(), PLANNERS.len() * 2);
    for (i, row) in a.rows.iter().enumerate() {
        assert_eq!(row.planner, PLANNERS[i / 2]);
        assert_eq!(row.seed, 3 + (i % 2) as u64);
        assert!(row.std_mgal.is_finite() && row.std_mgal > 0.0, "{row:?}");
        assert!(row.inband_jerk.is_finite(), "{row:?}");
        // Every planner keeps some water under it on a gentle slope.
        assert!(row.min_clearance_m > 0.0, "{row:?}");
        assert_eq!(row.below_floor, row.min_clearance_m < a.safety_floor_m);
    }
    assert_eq!(
        (a.seeds.clone(), a.sampling.as_str()),
        (vec![3, 4], "interval_mean")
    );
    assert!(a
        .overrides
        .contains(&("sensors.gravimeter_sigma".into(), "1e-6".into())));
    // The map as planned: no online offset, unless the spec asks for one.
    let offset = |extra: &[(String, String)]| {
        extra
            .iter()
            .filter(|(k, _)| k == AS_PLANNED.0)
            .map(|(_, v)| v.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(offset(&a.overrides), vec!["0".to_string()]);
    let mut online = spec(0.0, 1..2);
    online
        .planner_sets
        .push((AS_PLANNED.0.into(), "600".into()));
    assert_eq!(offset(&survey(&online).unwrap().1), vec!["600".to_string()]);
    // The seed changes the truth's detail and the noise; the same spec, the same rows.
    assert_ne!(a.rows[0].std_mgal, a.rows[1].std_mgal);
    assert_eq!(bits(&a), bits(&fly(&s).unwrap()));
}

#[test]
fn without_detail_the_truth_is_the_map_and_with_it_the_map_is_off() {
    for (rms, exact) in [(0.0, true), (3.0, false)] {
        let (sv, extra) = survey(&spec(rms, 1..2)).unwrap();
        let site = sv.scenario.site.clone().unwrap();
        let mut s = sv.spec(0, "constant_altitude", true, HEADLINE_SAMPLING, 1);
        s.extra = extra;
        s.keep_series = true;
        let series = sv.run(&s).unwrap().series.unwrap();
        assert_eq!(series.x[0], 0.0);
        assert!((series.x[series.x.len() - 1] - 300.0).abs() < 1e-6);
        let worst = series
            .x
            .iter()
            .zip(&series.seafloor)
            .map(|(&x, &d)| (d - site.depth_at(x)).abs())
            .fold(0.0, f64::max);
        if exact {
            assert!(worst < 1e-9, "{worst}");
        } else {
            assert!(worst > 0.5, "{worst}");
        }
    }
}

#[test]
fn bad_specs_are_refused_by_field() {
    let ok = spec(1.0, 1..2);
    let refused = |f: &dyn Fn(&mut FlightSpec)| {
        let mut s = ok.clone();
        f(&mut s);
        match fly(&s) {
            Err(SurveyError::Flight(e)) => e,
            other => panic!("{other:?}"),
        }
    };
    assert!(matches!(
        refused(&|s| s.profile.truncate(1)),
        FlightError::Profile(_)
    ));
    let e = refused(&|s| s.profile[0].0 = 1.0);
    assert!(e.to_string().contains("starts at x = 1"), "{e}");
    let e = refused(&|s| s.profile.swap(3, 4));
    assert!(e.to_string().contains("row 4"), "{e}");
    assert!(matches!(
        refused(&|s| s.profile[2].1 = f64::NAN),
        FlightError::Profile(_)
    ));
    assert_eq!(refused(&|s| s.speed = 0.0), FlightError::Speed(0.0));
    assert_eq!(
        refused(&|s| s.detail_rms = -1.0),
        FlightError::DetailRms(-1.0)
    );
    assert!(matches!(
        refused(&|s| s.seeds = 4..4),
        FlightError::Seeds { .. }
    ));
    assert!(matches!(
        refused(&|s| s.seeds = 1..(u64::from(u32::MAX) + 2)),
        FlightError::Seeds { .. }
    ));
    for (planner, sensor, what) in [
        ("planner.mode", "", "set by the flight"),
        ("sensors.gravimeter_sigma", "", "must start with `planner.`"),
        ("", "sensors.seed", "set by the flight"),
        ("planner.jerk_wieght", "", "no such variable"),
        ("planner.altitude_min_safe", "", "not a number"),
    ] {
        let e = refused(&|s| {
            if !planner.is_empty() {
                s.planner_sets.push((planner.into(), "x".into()));
            }
            if !sensor.is_empty() {
                s.sensor_sets.push((sensor.into(), "1".into()));
            }
        });
        assert!(
            matches!(&e, FlightError::Setting { .. }) && e.to_string().contains(what),
            "{e}"
        );
    }
}
