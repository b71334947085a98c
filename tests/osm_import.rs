//! The OpenStreetMap import (issue 15) on the two shared extracts
//! (`tests/fixtures/osm/`, © OpenStreetMap contributors, ODbL 1.0) and on
//! synthetic curves. The expected counts are what a person reads off the
//! data: the extracts' README (34 rail ways and 13 bridges in Liechtenstein;
//! 81 ways and 11 bridges around Bad Vilbel) and the tags of the Vilbel
//! JSON, counted by hand (`usage=main`: 31 ways, 8 `bridge=yes`, `maxspeed`
//! 140 on 24, 90 on 6, none on 1).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use tornado_guard::import::osm::OsmNode;
use tornado_guard::import::osm::curvature::radii;
use tornado_guard::import::osm::document::{ImportError, ImportOptions, Imported, import};
use tornado_guard::import::osm::read::{RailWays, read_file};
use tornado_guard::import::osm::sections::{SectionError, SectionOptions, source};
use tornado_guard::ops::geo::{Enu, LatLon, LocalFrame};
use tornado_guard::ops::line::Line;
use tornado_guard::ops::line_provenance::Basis;
use tornado_guard::physics::coefficients::Structure;

fn fixture(name: &str) -> RailWays {
    read_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/osm")
            .join(name),
    )
    .unwrap()
}

fn options(line_id: &str, default_speed_kmh: Option<f64>, filters: &[&str]) -> ImportOptions {
    ImportOptions {
        filters: filters.iter().map(|f| f.parse().unwrap()).collect(),
        bbox: None,
        name: None,
        sections: SectionOptions {
            line_id: line_id.into(),
            max_section_m: 2000.0,
            default_speed_kmh,
            default_gauge_mm: None,
            rolling_stock: vec!["shinkansen-car".into()],
            source: source("test"),
        },
    }
}

fn count(line: &Line, kind: Structure) -> usize {
    line.features
        .iter()
        .filter(|s| s.properties.structure.kind == kind)
        .count()
}

/// Whether section property `pointer` is listed as derived with `basis`.
fn derived(s: &tornado_guard::ops::line::Section, pointer: &str) -> Option<Basis> {
    let p = s.properties.provenance.as_ref()?;
    p.derived
        .iter()
        .find(|d| d.pointer == pointer)
        .map(|d| d.basis)
}

/// Every section: ≤ 2000 m (to within the centimetre of rounding a cut
/// point to OSM's 7 decimals), gauge 1435 (every way is tagged so), its curve
/// estimated, a bridge's or embankment's height assumed, the ODbL named.
fn common_checks(i: &Imported) {
    for s in &i.line.features {
        assert!(s.geometry.length_m() <= 2000.0 + 0.01, "{}", s.id);
        assert_eq!(s.properties.gauge_mm, Some(1435), "{}", s.id);
        assert_eq!(derived(s, "/curves"), Some(Basis::Estimated), "{}", s.id);
        let exposed = matches!(
            s.properties.structure.kind,
            Structure::Bridge | Structure::Embankment
        );
        assert_eq!(
            derived(s, "/structure/height_m").is_some(),
            exposed,
            "{}",
            s.id
        );
        assert!(
            s.properties
                .provenance
                .as_ref()
                .unwrap()
                .source
                .contains("ODbL 1.0")
        );
    }
    i.line.validate().unwrap();
}

/// Liechtenstein: 34 rail ways, 13 bridges, one chain through the country
/// (31 ways) and three station tracks of one way each; each bridge way is its
/// own section; one way says `maxspeed=90`, the rest nothing (the default,
/// marked assumed).
#[test]
fn liechtenstein_extract() {
    let ways = fixture("liechtenstein-2013-08-03.osm.pbf");
    assert_eq!(ways.missing_nodes, 0);
    let err = import(&ways, &options("fk", None, &[])).unwrap_err();
    assert!(
        matches!(err, ImportError::Section(SectionError::NoSpeed { .. })),
        "{err}"
    );
    let i = import(&ways, &options("fk", Some(100.0), &[])).unwrap();
    assert_eq!((i.ways, i.bridge_ways), (34, 13));
    let chain_ways: Vec<usize> = i.chains.iter().map(|c| c.way_ids.len()).collect();
    assert_eq!(chain_ways, [31, 1, 1, 1]);
    assert_eq!(i.line.features.len(), 31);
    assert_eq!(count(&i.line, Structure::Bridge), 13);
    assert_eq!(count(&i.line, Structure::Flat), 18);
    let speeds: BTreeMap<String, (usize, bool)> =
        i.line.features.iter().fold(BTreeMap::new(), |mut m, s| {
            let e = m
                .entry(s.properties.line_speed_kmh.to_string())
                .or_insert((0, false));
            e.0 += 1;
            e.1 |= derived(s, "/line_speed_kmh").is_some();
            m
        });
    assert_eq!(
        speeds["90"],
        (2, false),
        "the maxspeed=90 way, cut at 2000 m"
    );
    assert_eq!(speeds["100"], (29, true));
    common_checks(&i);
    // The main chain runs from its northern end (Feldkirch) south-west.
    let first = i.line.features[0].geometry.coordinates[0];
    let last = *i.line.features[27].geometry.coordinates.last().unwrap();
    assert!(
        first[1] > last[1] && first[0] > last[0],
        "{first:?} → {last:?}"
    );
}

/// Bad Vilbel: 81 ways, 11 bridges; the main line alone (`usage=main`): 31
/// ways, 8 bridges, its two tracks as two chains, the speeds as tagged and
/// the one way without maxspeed at the default.
#[test]
fn vilbel_extract() {
    let ways = fixture("vilbel_overpass.json");
    let all = import(&ways, &options("vil", Some(40.0), &[])).unwrap();
    assert_eq!((all.ways, all.bridge_ways), (81, 11));
    common_checks(&all);
    let main = import(&ways, &options("vil", Some(140.0), &["usage=main"])).unwrap();
    assert_eq!((main.ways, main.bridge_ways), (31, 8));
    assert_eq!(main.chains.len(), 2);
    assert_eq!(
        main.chains.iter().map(|c| c.way_ids.len()).sum::<usize>(),
        31
    );
    assert_eq!(main.line.name, "Main-Weser-Bahn");
    assert_eq!(count(&main.line, Structure::Bridge), 8);
    let tagged: BTreeSet<String> = main
        .line
        .features
        .iter()
        .filter(|s| derived(s, "/line_speed_kmh").is_none())
        .map(|s| s.properties.line_speed_kmh.to_string())
        .collect();
    assert_eq!(
        tagged,
        BTreeSet::from(["140".to_string(), "90".to_string()])
    );
    let assumed: Vec<&str> = main
        .line
        .features
        .iter()
        .filter(|s| derived(s, "/line_speed_kmh") == Some(Basis::Assumed))
        .map(|s| s.properties.provenance.as_ref().unwrap().source_ids[0].as_str())
        .collect();
    assert_eq!(assumed.len(), 1, "{assumed:?}");
    common_checks(&main);
}

/// The WGS84 position whose local-plane coordinates about `origin` are `p`
/// (Newton on `LocalFrame::project`), at OpenStreetMap's 7 decimals.
fn unproject(frame: &LocalFrame, origin: LatLon, p: Enu) -> [f64; 2] {
    let (m_per_deg_lat, m_per_deg_lon) = (111_200.0, 111_200.0 * origin.lat_deg.to_radians().cos());
    let mut q = LatLon {
        lat_deg: origin.lat_deg + p.north / m_per_deg_lat,
        lon_deg: origin.lon_deg + p.east / m_per_deg_lon,
    };
    for _ in 0..5 {
        let got = frame.project(q);
        q.lat_deg += (p.north - got.north) / m_per_deg_lat;
        q.lon_deg += (p.east - got.east) / m_per_deg_lon;
    }
    let r7 = |v: f64| (v * 1e7).round() / 1e7;
    [r7(q.lon_deg), r7(q.lat_deg)]
}

/// 400 m straight east, an arc of radius `r` turning left (`sign` 1) or
/// right (−1) over 600 m, 400 m straight on; nodes every `spacing` m.
fn track(r: f64, sign: f64, spacing: f64) -> Vec<[f64; 2]> {
    let origin = LatLon {
        lat_deg: 47.0,
        lon_deg: 9.5,
    };
    let frame = LocalFrame::new(origin);
    let arc = 600.0;
    let end_angle = arc / r;
    let mut out = Vec::new();
    let mut s = 0.0;
    while s <= 1400.0 + 1e-9 {
        let p = if s <= 400.0 {
            Enu::new(s, 0.0)
        } else if s <= 400.0 + arc {
            let a = (s - 400.0) / r;
            Enu::new(400.0 + r * a.sin(), sign * r * (1.0 - a.cos()))
        } else {
            let d = s - 400.0 - arc;
            Enu::new(
                400.0 + r * end_angle.sin() + d * end_angle.cos(),
                sign * (r * (1.0 - end_angle.cos()) + d * end_angle.sin()),
            )
        };
        out.push(unproject(&frame, origin, p));
        s += spacing;
    }
    out
}

/// Synthetic arcs of R = 300…3000 m at node spacings of 10–50 m (what
/// mappers use on curves), positions rounded to OSM's 7 decimals: the
/// radius at mid-arc is R within 2 %, signed by the turn; on the straight
/// lead-in, 300 m before the arc, none.
#[test]
fn circle_fit_finds_the_radius_of_an_arc() {
    for r in [300.0, 500.0, 1000.0, 2000.0, 3000.0] {
        for spacing in [10.0, 25.0, 50.0] {
            for sign in [1.0, -1.0] {
                let points = track(r, sign, spacing);
                let got = radii(&points);
                let mid = ((400.0 + 300.0) / spacing) as usize;
                let fitted = got[mid].unwrap_or_else(|| panic!("R {r}, {spacing} m: no curve"));
                assert!(
                    (fitted / (sign * r) - 1.0).abs() < 0.02,
                    "R {r} m, spacing {spacing} m, sign {sign}: fitted {fitted}"
                );
                assert_eq!(
                    got[(100.0 / spacing) as usize],
                    None,
                    "R {r}, {spacing} m: straight lead-in"
                );
            }
        }
    }
}

/// Straight track, nodes every 10–500 m: no curve anywhere, and the section
/// made of it has no curve piece.
#[test]
fn straight_track_has_no_curve() {
    for spacing in [10.0, 50.0, 500.0] {
        let origin = LatLon {
            lat_deg: 47.0,
            lon_deg: 9.5,
        };
        let frame = LocalFrame::new(origin);
        let points: Vec<[f64; 2]> = (0..=(3000.0 / spacing) as usize)
            .map(|i| {
                unproject(
                    &frame,
                    origin,
                    Enu::new(0.6 * i as f64 * spacing, 0.8 * i as f64 * spacing),
                )
            })
            .collect();
        assert!(radii(&points).iter().all(Option::is_none), "{spacing} m");
        let way = tornado_guard::import::osm::OsmWay {
            id: 1,
            tags: [("railway", "rail"), ("maxspeed", "120"), ("gauge", "1435")]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            nodes: points
                .iter()
                .enumerate()
                .map(|(i, p)| OsmNode {
                    id: i as i64 + 1,
                    lat: p[1],
                    lon: p[0],
                })
                .collect(),
        };
        let i = import(
            &RailWays {
                ways: vec![way],
                missing_nodes: 0,
            },
            &options("st", None, &[]),
        )
        .unwrap();
        assert_eq!(
            i.line.features.len(),
            2,
            "3000 m in sections of at most 2000 m"
        );
        assert!(
            i.line
                .features
                .iter()
                .all(|s| s.properties.curves.is_empty())
        );
    }
}

/// The command writes the document the library makes, the report and an
/// SVG with the legend and the attribution; a missing default speed is an
/// error that names the way and the flag.
#[test]
fn the_command_writes_document_report_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let (out, svg) = (dir.path().join("fk.json"), dir.path().join("fk.svg"));
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/osm/liechtenstein-2013-08-03.osm.pbf");
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
            .args(["line", "import-osm"])
            .arg(&file)
            .args(["--line-id", "fk", "--rolling-stock", "shinkansen-car"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[
        "--default-speed-kmh",
        "100",
        "--report",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = String::from_utf8(o.stdout).unwrap();
    assert!(
        report.contains("rail ways 34 (bridges 13), chains 4, sections 31"),
        "{report}"
    );
    let written: Line = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let mut o2 = options("fk", Some(100.0), &[]);
    o2.sections.source = source("liechtenstein-2013-08-03.osm.pbf");
    let made = import(&fixture("liechtenstein-2013-08-03.osm.pbf"), &o2).unwrap();
    assert_eq!(written.features, made.line.features);
    let picture = std::fs::read_to_string(&svg).unwrap();
    for text in ["bridge", "flat", "OpenStreetMap contributors, ODbL 1.0"] {
        assert!(picture.contains(text), "{text}");
    }
    let o = run(&[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no maxspeed tag; give --default-speed-kmh"),
        "{err}"
    );
}
