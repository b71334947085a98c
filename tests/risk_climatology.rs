//! The climatology of a region matches counts computed directly from the
//! file, and the rules of `risk::params` give the vortex they state.
//!
//! Expected counts: `python3 tests/fixtures/spc/count_region.py DBF OK`
//! (a dBase reader of its own, in Python, on the .dbf unzipped from the
//! fixture) printed {'count': 3843, 'by_magnitude': [1607, 1254, 687, 193,
//! 51, 8], 'unknown': 43, 'zero_width': 46, 'mean_width_m':
//! 127.36523653395786}; for KS {'count': 4234, 'by_magnitude': [2511, 1044,
//! 451, 185, 37, 6], 'unknown': 0, 'zero_width': 20}.

use std::sync::OnceLock;
use tornado_guard::risk::climatology::{Climatology, PathSample, Region};
use tornado_guard::risk::params::{MS_PER_MPH, VortexRules};
use tornado_guard::risk::record::{TornadoRecord, read_zip};

fn records() -> &'static [TornadoRecord] {
    static RECORDS: OnceLock<Vec<TornadoRecord>> = OnceLock::new();
    RECORDS.get_or_init(|| {
        let bytes = std::fs::read("tests/fixtures/spc/1950-2018-torn-aspath.zip").unwrap();
        read_zip(&bytes).unwrap()
    })
}

fn state(code: &str) -> Climatology {
    let region = Region::State {
        code: code.into(),
        area_km2: None,
    };
    Climatology::of(records(), region, (1950, 2018)).unwrap()
}

#[test]
fn the_whole_record_is_read() {
    // the data README: 63 645 tornado paths 1950–2018
    assert_eq!(records().len(), 63_645);
    assert_eq!(records().iter().map(|r| r.year).min(), Some(1950));
    assert_eq!(records().iter().map(|r| r.year).max(), Some(2018));
}

#[test]
fn oklahoma_matches_the_direct_count() {
    let s = state("OK").statistics;
    assert_eq!(s.count, 3843);
    assert_eq!(s.by_magnitude, [1607, 1254, 687, 193, 51, 8]);
    assert_eq!(s.unknown_magnitude, 43);
    assert_eq!(s.zero_width, 46);
    assert!((s.mean_width_m - 127.36523653395786).abs() < 1e-9);
    // λ = n / (69 years · 181 037 km², the Census area)
    assert_eq!(s.years, 69);
    assert!((s.rate_per_km2_year - 3843.0 / (69.0 * 181_037.0)).abs() < 1e-15);
    assert_eq!(
        s.direction_sectors.iter().sum::<usize>() + s.no_direction,
        s.count
    );
}

#[test]
fn kansas_matches_the_direct_count() {
    let s = state("KS").statistics;
    assert_eq!(s.count, 4234);
    assert_eq!(s.by_magnitude, [2511, 1044, 451, 185, 37, 6]);
    assert_eq!(s.unknown_magnitude, 0);
    assert_eq!(s.zero_width, 20);
}

/// A box selects by start point: the Moore tornado of 2013-05-20 (EF5,
/// start 35.284 N −97.628, data README) is in a small box about it.
#[test]
fn a_box_selects_by_start_point() {
    let region = Region::Box {
        lat_min: 35.2,
        lat_max: 35.35,
        lon_min: -97.7,
        lon_max: -97.55,
    };
    let c = Climatology::of(records(), region.clone(), (2013, 2013)).unwrap();
    assert!(
        c.samples
            .iter()
            .any(|s| s.magnitude == Some(5) && s.enhanced)
    );
    let direct = records()
        .iter()
        .filter(|r| {
            r.year == 2013
                && (35.2..=35.35).contains(&r.start_lat)
                && (-97.7..=-97.55).contains(&r.start_lon)
        })
        .count();
    assert_eq!(c.statistics.count, direct);
    // the zone's area: R² Δλ (sin φ₂ − sin φ₁)
    let r = 6_371_008.8_f64;
    let a = r
        * r
        * 0.15_f64.to_radians()
        * (35.35_f64.to_radians().sin() - 35.2_f64.to_radians().sin())
        / 1e6;
    assert!((region.area_km2().unwrap() - a).abs() < 1e-9);
}

/// V_max from the EF3 range 136–165 mph (NOAA/NWS), R_c from the width so
/// that the wind falls to 29 m/s at the half width.
#[test]
fn rules_give_the_stated_vortex() {
    let rules = VortexRules::default();
    let sample = PathSample {
        magnitude: Some(3),
        enhanced: true,
        length_m: 10_000.0,
        width_m: 400.0,
        heading_deg: Some(60.0),
    };
    let v = rules.vortex(&sample, 3, 60.0, 0.5);
    assert!((v.v_max_ms - 150.5 * MS_PER_MPH).abs() < 1e-12);
    assert_eq!(v.v_m_ms, 15.0);
    assert!(
        (v.peak_wind(200.0) - 29.0).abs() < 1e-6,
        "{}",
        v.peak_wind(200.0)
    );
    assert!((v.peak_wind(0.0) - v.v_max_ms).abs() < 1e-12);
    assert!(v.core_radius_m < 200.0);
}
