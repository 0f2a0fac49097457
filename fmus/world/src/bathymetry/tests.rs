//! Unit tests of the line parser and the ESRI ASCII reader; the format round trips are in
//! tests/bathymetry.rs.

use super::*;

#[test]
fn line_parses_and_refuses() {
    let l: Line = " 1,2 : 4, 6".parse().unwrap();
    assert_eq!(
        l,
        Line {
            start: [1.0, 2.0],
            end: [4.0, 6.0]
        }
    );
    assert_eq!(l.length(), 5.0);
    for bad in [
        "1,2",
        "1,2:3",
        "1,x:3,4",
        "1,2:1,2",
        "nan,0:1,1",
        "inf,0:1,1",
    ] {
        let e = bad.parse::<Line>().unwrap_err();
        assert!(matches!(e, BathyError::BadLine { .. }), "{bad}: {e}");
    }
}

#[test]
fn sense_parses() {
    assert_eq!(
        "Depth".parse::<VerticalSense>().unwrap(),
        VerticalSense::Depth
    );
    assert_eq!(
        "elevation".parse::<VerticalSense>().unwrap(),
        VerticalSense::Elevation
    );
    assert_eq!(
        "auto".parse::<VerticalSense>().unwrap(),
        VerticalSense::Auto
    );
    assert!("up".parse::<VerticalSense>().is_err());
}
