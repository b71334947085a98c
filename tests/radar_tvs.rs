//! A TVS product with a detection (`support/tvs_fixture.rs`: the real KBMX
//! 2015-01-02 02:05:28 TVS product with a TVS added at the ICD 2620001
//! layout, in storm cell B4) decoded and mapped to tracks, with and without
//! the real storm-tracking product of the same scan
//! (`KBMX_SDUS34_NSTBMX_201501020205`, whose cell B4 is the row
//! `B4  227/ 70  263/ 61  219/ 59  206/ 49  189/ 42  168/ 41` and whose
//! symbology puts B4 at (−96.0, −88.5) km with forecasts at (−68.0, −85.0),
//! (−40.0, −81.25), (−12.0, −77.75), (16.0, −74.0) km: MetPy's decode of
//! it, `fixtures/nexrad/metpy/KBMX_SDUS34_NSTBMX_201501020205.json`).
#[path = "support/tvs_fixture.rs"]
mod tvs_fixture;

use geographiclib_rs::{Geodesic, InverseGeodesic};
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::radar::level3::decode;
use tornado_guard::radar::level3::product::{Packet, Point, Product, Symbol, SymbolDetail};
use tornado_guard::radar::tracks::config::RadarTrackConfig;
use tornado_guard::radar::tracks::{scan, scan_of};
use tvs_fixture::{B4, BASE, BUILT, COMPANION, Detection, b4, fixture, with_detections};

fn companion() -> Product {
    decode(&fixture(COMPANION)).unwrap()
}

/// The one track of a TVS product, mapped with `companion`.
fn only_track(p: &Product, companion: Option<&Product>, config: &RadarTrackConfig) -> VortexTrack {
    let s = scan_of(p, companion, config).unwrap();
    assert_eq!(s.tracks.len(), 1, "{s:?}");
    s.tracks.into_iter().next().unwrap()
}

/// Distance along and across the beam between a WGS84 position and the
/// point (x, y) km east/north of the radar: the inverse geodesic from the
/// radar against azimuth atan2(x, y) and range hypot(x, y).
fn off_by_m(p: &Product, lat: f64, lon: f64, x: f64, y: f64) -> (f64, f64) {
    let d = &p.description;
    let (s12, azi1, _, _): (f64, f64, f64, f64) =
        Geodesic::wgs84().inverse(d.radar_lat_deg, d.radar_lon_deg, lat, lon);
    let range_m = x.hypot(y) * 1000.0;
    let az = x.atan2(y).to_degrees().rem_euclid(360.0);
    let d_az = ((azi1.rem_euclid(360.0) - az + 180.0).rem_euclid(360.0) - 180.0).to_radians();
    (s12 - range_m, d_az * range_m)
}

/// The committed fixture is what the helper writes (so the file the docs
/// and the fuzz test use is the documented construction); with
/// `TG_WRITE_FIXTURES=1` the helper writes it.
#[test]
fn the_committed_fixture_is_what_the_helper_writes() {
    let path = format!(
        "{}/tests/fixtures/nexrad/{BUILT}",
        env!("CARGO_MANIFEST_DIR")
    );
    if std::env::var_os("TG_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, b4()).unwrap();
    }
    assert!(
        std::fs::read(&path).unwrap() == b4(),
        "{path} differs from the helper's"
    );
}

/// The decoder reads what the helper wrote, at the ICD layout: one packet
/// 12 at (−95.0, −87.0) km, halfwords 47/48 = 1/0, the graphic attribute
/// table, the detection page before the real adaptation page (unchanged:
/// the base product's only page), and everything else of the base product.
#[test]
fn the_fixture_decodes_at_the_icd_layout() {
    let base = decode(&fixture(BASE)).unwrap();
    let p = decode(&b4()).unwrap();
    assert_eq!(p.description.product_code, 61);
    assert_eq!(p.message.blocks, 5);
    assert_eq!(p.message.length_bytes as usize, b4().len() - 30);
    assert_eq!(
        (p.description.dependent[3], p.description.dependent[4]),
        (1, 0)
    );
    assert_eq!(
        p.symbology,
        Some(vec![vec![Packet::Symbols {
            code: 12,
            symbols: vec![Symbol {
                at: Point { x: -95.0, y: -87.0 },
                detail: SymbolDetail::Position {},
            }],
        }]])
    );
    let graphic = p.graphic.as_ref().unwrap();
    let Packet::Text { text, .. } = &graphic[0][0] else {
        panic!("{graphic:?}")
    };
    assert_eq!(text.trim_end(), " TYPE STID  TVS   B4");
    let pages = p.tabular.as_ref().unwrap();
    assert_eq!(pages.len(), 2);
    assert_eq!(pages[1], base.tabular.as_ref().unwrap()[0]);
    assert_eq!(
        pages[0][1].trim_end(),
        "      Radar Id 320   Date/Time  01:02:15/02:05:28   Number of TVS/ETVS    1/  0"
    );
    assert_eq!(
        pages[0][6],
        "  TVS    B4   228/ 70    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6    "
    );
    assert!(pages[0].iter().all(|l| l.len() == 80));
    assert_eq!(
        (&p.description.volume_scan_time, &p.wmo),
        (&base.description.volume_scan_time, &base.wmo)
    );
}

/// Without the storm-tracking product: the id from the table's storm id,
/// the unknown motion (no path, `motion_unknown_up_to_ms` = 35 m/s, the
/// default maximum storm speed), no V_max; the centre within 10 m of the
/// decoded position and within the table's rounding of its AZRAN 228/70.
#[test]
fn without_the_companion_the_motion_is_unknown_and_the_id_is_the_cell() {
    let p = decode(&b4()).unwrap();
    let t = only_track(&p, None, &RadarTrackConfig::default());
    assert_eq!(t.vortex_id.as_str(), "nexrad:BMX:tvs:B4");
    assert_eq!(t.observed_at, p.description.volume_scan_time);
    assert_eq!(t.motion_unknown_up_to_ms, Some(35.0));
    assert_eq!(
        (t.motion.speed_ms, t.path.len(), t.v_max_ms),
        (0.0, 0, None)
    );
    let (along, across) = off_by_m(&p, t.centre.lat_deg, t.centre.lon_deg, -95.0, -87.0);
    assert!(
        along.abs() < 10.0 && across.abs() < 10.0,
        "{along} {across}"
    );
    let d = &p.description;
    let (s12, azi1, _, _): (f64, f64, f64, f64) = Geodesic::wgs84().inverse(
        d.radar_lat_deg,
        d.radar_lon_deg,
        t.centre.lat_deg,
        t.centre.lon_deg,
    );
    assert!((azi1.rem_euclid(360.0) - 228.0).abs() <= 0.5, "{azi1}");
    assert!((s12 / 1852.0 - 70.0).abs() <= 0.5, "{s12}");
    assert!(t.validate().is_ok());
    // `scan` (no companion at all) is the same.
    assert_eq!(scan(&p, &RadarTrackConfig::default()).unwrap().tracks, [t]);
}

/// With it: cell B4's MOVEMENT 263/61 (from 263°, 61 kt) is a heading of
/// 083° at 61 × 1852/3600 m/s; the path is the TVS moved by B4's four
/// forecast displacements at 15, 30, 45, 60 min, each point within 10 m of
/// that position; the heading to the first forecast agrees with the
/// MOVEMENT + 180° within 4° (as for the MDA circulations).
#[test]
fn with_the_companion_the_tvs_moves_with_its_cell() {
    let p = decode(&b4()).unwrap();
    let sti = companion();
    let t = only_track(&p, Some(&sti), &RadarTrackConfig::default());
    assert_eq!(t.vortex_id.as_str(), "nexrad:BMX:tvs:B4");
    assert_eq!(t.motion_unknown_up_to_ms, None);
    assert_eq!(t.motion.heading_deg, 83.0);
    assert!((t.motion.speed_ms - 61.0 * 1852.0 / 3600.0).abs() < 1e-12);
    assert_eq!(t.v_max_ms, None);
    let minutes: Vec<i64> = t
        .path
        .iter()
        .map(|q| (q.at - t.observed_at).whole_minutes())
        .collect();
    assert_eq!(minutes, [15, 30, 45, 60]);
    let cell = (-96.0, -88.5);
    let forecasts = [
        (-68.0, -85.0),
        (-40.0, -81.25),
        (-12.0, -77.75),
        (16.0, -74.0),
    ];
    for (q, f) in t.path.iter().zip(forecasts) {
        let (x, y) = (-95.0 + f.0 - cell.0, -87.0 + f.1 - cell.1);
        let (along, across) = off_by_m(&p, q.lat_deg, q.lon_deg, x, y);
        assert!(
            along.abs() < 10.0 && across.abs() < 10.0,
            "{along} {across}"
        );
    }
    let (fx, fy) = (forecasts[0].0 - cell.0, forecasts[0].1 - cell.1);
    let to_first = fx.atan2(fy).to_degrees().rem_euclid(360.0);
    assert!((to_first - t.motion.heading_deg).abs() < 4.0, "{to_first}");
    assert!(t.validate().is_ok());
}

/// The cases where the companion is not used, each keeping the safe
/// unknown motion: a storm id the companion does not have (X9), a new cell
/// without MOVEMENT (E4, `NEW` in the table, at its position (36.5,
/// −5.75) km), B4's id on a TVS 156 km from B4 (farther than the 20 km
/// association distance), and B4 itself with the distance set to 0.
#[test]
fn a_cell_missing_new_or_far_leaves_the_motion_unknown() {
    let sti = companion();
    let at = |storm_id, i, j| Detection {
        storm_id,
        i,
        j,
        ..B4
    };
    let cases = [
        (at("X9", B4.i, B4.j), RadarTrackConfig::default()),
        (at("E4", 146, -23), RadarTrackConfig::default()),
        (at("B4", 146, -23), RadarTrackConfig::default()),
        (
            B4,
            RadarTrackConfig {
                max_storm_association_m: 0.0,
                ..RadarTrackConfig::default()
            },
        ),
    ];
    for (d, config) in cases {
        let p = decode(&with_detections(&fixture(BASE), &[d])).unwrap();
        let t = only_track(&p, Some(&sti), &config);
        assert_eq!(
            t.vortex_id.as_str(),
            format!("nexrad:BMX:tvs:{}", d.storm_id)
        );
        assert_eq!(t.motion_unknown_up_to_ms, Some(35.0), "{d:?}");
        assert!(t.path.is_empty(), "{d:?}");
    }
}

/// Two detections in one cell: the TVS (listed first) has the cell's id,
/// the ETVS `.2`; both move with B4. Their ids are unique within the scan.
#[test]
fn a_second_detection_of_a_cell_is_suffixed() {
    let etvs = Detection {
        elevated: true,
        i: -392,
        j: -360,
        ..B4
    };
    let p = decode(&with_detections(&fixture(BASE), &[etvs, B4])).unwrap();
    assert_eq!(
        (p.description.dependent[3], p.description.dependent[4]),
        (1, 1)
    );
    let s = scan_of(&p, Some(&companion()), &RadarTrackConfig::default()).unwrap();
    let ids: Vec<&str> = s.tracks.iter().map(|t| t.vortex_id.as_str()).collect();
    assert_eq!(ids, ["nexrad:BMX:tvs:B4.2", "nexrad:BMX:tvs:B4"]);
    assert!(s.tracks.iter().all(|t| t.motion.heading_deg == 83.0));
}

/// The blocks disagree, and nothing is guessed: a table row no symbol is
/// at (the symbol moved 5 km), or a row that does not read, refuses the
/// product naming it.
#[test]
fn a_table_that_disagrees_with_the_symbols_refuses_the_product() {
    let mut moved = decode(&b4()).unwrap();
    if let Some(Packet::Symbols { symbols, .. }) =
        moved.symbology.as_mut().and_then(|s| s[0].first_mut())
    {
        symbols[0].at.x += 5.0;
    }
    let e = scan(&moved, &RadarTrackConfig::default()).unwrap_err();
    assert!(e.reason.contains("storm B4 at 228/70 is not drawn"), "{e}");
    let mut broken = decode(&b4()).unwrap();
    broken.tabular.as_mut().unwrap()[0][6].replace_range(9..11, "B-");
    let e = scan(&broken, &RadarTrackConfig::default()).unwrap_err();
    assert!(e.reason.contains("does not read"), "{e}");
}
