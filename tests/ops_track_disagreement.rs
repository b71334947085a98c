//! Tracks whose parts disagree (`operations.md` §5) against the shipped
//! sample line.

use std::collections::BTreeMap;
use tornado_guard::ops::assess::{
    DataVersion, IndexedNetwork, LineSnapshot, Network, TrackAssessment, assess,
};
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::data_issue::DataIssueKind;
use tornado_guard::ops::evaluate::Recommendation;
use tornado_guard::ops::line::Line;
use tornado_guard::ops::track::{PathPoint, VortexTrack};
use tornado_guard::physics::rolling_stock::RollingStock;

fn version(id: &str) -> DataVersion {
    DataVersion {
        id: id.into(),
        version: 1,
        content_hash: "test".into(),
    }
}

fn network() -> IndexedNetwork {
    let line: Line = serde_json::from_str(include_str!("../data/lines/coastal-line.json")).unwrap();
    let mut rolling_stock = BTreeMap::new();
    for text in [
        include_str!("../data/rolling-stock/commuter-lead-car.json"),
        include_str!("../data/rolling-stock/shinkansen-car.json"),
    ] {
        let v = RollingStock::from_json(text).unwrap();
        rolling_stock.insert(v.id.clone(), (version(&v.id), v));
    }
    Network {
        lines: vec![LineSnapshot {
            version: version("coastal"),
            line,
        }],
        rolling_stock,
    }
    .into()
}

fn crossing() -> VortexTrack {
    serde_json::from_str(include_str!("../data/tracks/crossing-bridge.json")).unwrap()
}

fn ids(a: &TrackAssessment) -> Vec<&str> {
    a.sections.iter().map(|s| s.section_id.as_str()).collect()
}

/// The outside tester's case, and why it had no section: the crossing
/// track (east at 14 m/s across the bridge) with one path point an hour
/// ahead at (39.000797, 139.837113), a vertex of CL-18, 27 km NNE. The path used to replace
/// the motion, and c(τ) interpolated toward a point 3600 s away moves only
/// 900/3600 of the way within the horizon: at τ = 900 s the centre is a
/// quarter of the way to CL-18, about 6.5 km west of the line, farther than
/// r(T_h) = 4.4 km from every section; the horizon cut off the point's own
/// position, and the motion was not looked at. (The search box was built
/// from the same path, so it was not the cause.) Now the motion's sections
/// are all there, the ones around the point too, each naming the
/// disagreement, none CONTINUE.
#[test]
fn the_testers_track_is_assessed_on_the_union() {
    let network = network();
    let config = DecisionConfig::default();
    let motion_only = assess(&crossing(), &network, &config);
    assert!(motion_only.data_issues.is_empty());
    let mut t = crossing();
    t.path = vec![PathPoint {
        at: t.observed_at + time::Duration::hours(1),
        lat_deg: 39.000797,
        lon_deg: 139.837113,
    }];
    t.validate().unwrap();
    // What the path alone gives (the old rule, as records written before it
    // replay): nothing.
    let old = DecisionConfig {
        track_parts_rule: false,
        ..DecisionConfig::default()
    };
    assert!(assess(&t, &network, &old).sections.is_empty());

    let a = assess(&t, &network, &config);
    let found = ids(&a);
    for id in ids(&motion_only) {
        assert!(
            found.contains(&id),
            "{id} of the motion missing from {found:?}"
        );
    }
    // r(T_h) = r_wind + 500 + 2700 m about the point: CL-17 to CL-19 lie
    // within 2.3 km of it (their ends, data/lines/coastal-line.json).
    for id in ["CL-17", "CL-18", "CL-19"] {
        assert!(
            found.contains(&id),
            "{id} near the path point missing from {found:?}"
        );
    }
    assert_eq!(
        a.data_issues.iter().map(|i| i.kind).collect::<Vec<_>>(),
        [
            DataIssueKind::PathBeyondHorizon,
            DataIssueKind::PathUnreachable
        ]
    );
    for s in &a.sections {
        assert_ne!(
            s.evaluation.recommendation,
            Recommendation::Continue,
            "{}",
            s.section_id
        );
        assert_eq!(s.data_issues, a.data_issues);
        assert!(s.evaluation.reasons[0].starts_with("track parts disagree: "));
    }
    // A section the motion reaches keeps at least its motion-only window;
    // RESTRICT and STOP stay as assessed, CONTINUE becomes STOP.
    for m in &motion_only.sections {
        let u = a
            .sections
            .iter()
            .find(|s| s.section_id == m.section_id)
            .unwrap();
        assert!(u.window.start <= m.window.start && u.window.end >= m.window.end);
        let expected = match m.evaluation.recommendation {
            Recommendation::Continue => Recommendation::Stop,
            r => r,
        };
        assert_eq!(u.evaluation.recommendation, expected, "{}", m.section_id);
    }
}

/// The tunnel keeps CONTINUE ("sheltered") and names the disagreement: a
/// point out of time order at the tunnel CL-10 (38.8479, 139.8284, its
/// midpoint) makes a disc of r(τ) there. Point 0 is on the motion: 14 m/s ×
/// 600 s = 8400 m east, 0.0968° of longitude at 86.78 km per degree
/// (111.32 km × cos 38.775°).
#[test]
fn a_tunnel_in_a_disagreeing_track_stays_sheltered() {
    let mut t = crossing();
    let point = |s: i64, lat_deg: f64, lon_deg: f64| PathPoint {
        at: t.observed_at + time::Duration::seconds(s),
        lat_deg,
        lon_deg,
    };
    t.path = vec![point(600, 38.775, 139.8258), point(300, 38.8479, 139.8284)];
    let a = assess(&t, &network(), &DecisionConfig::default());
    let tunnel = a
        .sections
        .iter()
        .find(|s| s.section_id == "CL-10")
        .expect("CL-10 in the disc");
    assert_eq!(tunnel.evaluation.recommendation, Recommendation::Continue);
    assert!(
        tunnel.evaluation.reasons[0].starts_with("track parts disagree: path point 1 is earlier")
    );
    assert!(
        tunnel
            .evaluation
            .reasons
            .iter()
            .any(|r| r.contains("sheltered"))
    );
    assert!(
        a.sections
            .iter()
            .filter(|s| s.section_id != "CL-10")
            .all(|s| s.evaluation.recommendation != Recommendation::Continue)
    );
}

/// The lost-vortex watch grows the corridor the decisions were assessed on
/// (`operations.md` §4, §5): for the tester's track above (one point an
/// hour ahead at a vertex of CL-18, 27 km NNE), lost at `lost_after`
/// (360 s), the grown corridor holds every section the union assessment
/// found (the disc about the point, grown to max(r_disc, r_g(Δ)), holds
/// CL-17 to CL-19), where the path alone — what the watch grew before, and
/// still grows for a record decided without the rule — reaches none of
/// them: within Δ and T_h its centre is still 6.5 km west of the line.
#[test]
fn a_lost_track_whose_parts_disagree_grows_the_union() {
    use tornado_guard::ops::lost::grown_corridor_sections;
    let network = network();
    let config = DecisionConfig::default();
    let mut t = crossing();
    t.path = vec![PathPoint {
        at: t.observed_at + time::Duration::hours(1),
        lat_deg: 39.000797,
        lon_deg: 139.837113,
    }];
    t.validate().unwrap();
    let lost_at = t.observed_at + time::Duration::seconds_f64(config.lost_after_s() + 10.0);
    let grown = |config: &DecisionConfig| -> Vec<String> {
        grown_corridor_sections(&t, &network, config, lost_at)
            .into_iter()
            .map(|(_, s)| s.id.to_string())
            .collect()
    };
    let union = grown(&config);
    for s in &assess(&t, &network, &config).sections {
        assert!(
            union.contains(&s.section_id),
            "{} not grown: {union:?}",
            s.section_id
        );
    }
    for id in ["CL-17", "CL-18", "CL-19"] {
        assert!(
            union.contains(&id.to_string()),
            "{id} missing from {union:?}"
        );
    }
    let old = DecisionConfig {
        track_parts_rule: false,
        ..DecisionConfig::default()
    };
    let path_only = grown(&old);
    for id in ["CL-17", "CL-18", "CL-19"] {
        assert!(
            !path_only.contains(&id.to_string()),
            "{id} in {path_only:?}"
        );
    }
}
