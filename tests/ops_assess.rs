//! The assessment of the shipped sample tracks against the shipped sample
//! line, with expectations worked out independently from `operations.md`.

use std::collections::BTreeMap;
use tornado_guard::ops::assess::{
    DataVersion, IndexedNetwork, LineSnapshot, Network, assess, assess_memoised, wind_radius,
};
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::data_issue::{DataIssueKind, apply_safety_rule};
use tornado_guard::ops::evaluate::policy::sheltered;
use tornado_guard::ops::evaluate::{Recommendation, StockRef, evaluate_section, standing_safe};
use tornado_guard::ops::line::Line;
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::vortex::VortexModel;

fn version(id: &str) -> DataVersion {
    DataVersion {
        id: id.into(),
        version: 1,
        content_hash: "test".into(),
    }
}

fn network() -> Network {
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
}

fn track(text: &str) -> VortexTrack {
    let t: VortexTrack = serde_json::from_str(text).unwrap();
    t.validate().unwrap();
    t
}

/// Distance in metres between two WGS84 points on the mean sphere
/// (haversine): an independent check of the corridor geometry, good to
/// about 0.3 % over these distances.
fn haversine(a: (f64, f64), b: (f64, f64)) -> f64 {
    let r = 6_371_008.8;
    let (p1, p2) = (a.0.to_radians(), b.0.to_radians());
    let dp = p2 - p1;
    let dl = (b.1 - a.1).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * r * h.sqrt().asin()
}

/// Rankine outside the core: V_t = V_tmax R_c / r, so V_t + V_m = w at
/// r = R_c V_tmax / (w − V_m).
#[test]
fn wind_radius_closed_form_for_rankine() {
    let (r, note) = wind_radius(VortexModel::Rankine, 40.0, 20.0, 10.0, 15.0);
    assert!((r - 40.0 * 20.0 / 5.0).abs() < 1e-6, "{r}");
    assert!(note.is_none());
    let (r, _) = wind_radius(VortexModel::Rankine, 40.0, 4.0, 10.0, 15.0);
    assert_eq!(r, 0.0, "the vortex never reaches the wind of concern");
}

/// A point `d` metres east of `p` on the mean sphere (along the parallel,
/// which over a few km differs from the rhumb line by centimetres).
fn east_of(p: (f64, f64), d: f64) -> (f64, f64) {
    (
        p.0,
        p.1 + (d / (6_371_008.8 * p.0.to_radians().cos())).to_degrees(),
    )
}

/// crossing-bridge: V_max 32 m/s → V_d = 35.2 m/s; the vortex moves due
/// east at 14 m/s toward the bridge CL-05. Independently of the service's
/// geometry: step τ by 1 s, move the centre east on the sphere, take the
/// haversine distance to the bridge (its vertices, densified to 10 m) and
/// compare with r(τ) = r_wind + 500 + 3τ. The service's window must agree to
/// a few seconds, and a bridge on this line is at least RESTRICT at V_d.
#[test]
fn crossing_bridge_affects_the_bridge() {
    let c = DecisionConfig::default();
    let t = track(include_str!("../data/tracks/crossing-bridge.json"));
    let a = assess(&t, &network().into(), &c);
    assert!((a.design_wind_speed_ms.unwrap() - 35.2).abs() < 1e-12);
    let bridge = a
        .sections
        .iter()
        .find(|s| s.section_id == "CL-05")
        .expect("the bridge is affected");
    let line: Line = serde_json::from_str(include_str!("../data/lines/coastal-line.json")).unwrap();
    let coords = &line
        .features
        .iter()
        .find(|s| s.id == "CL-05")
        .unwrap()
        .geometry
        .coordinates;
    let mut dense = Vec::new();
    for w in coords.windows(2) {
        for k in 0..10 {
            let f = k as f64 / 10.0;
            dense.push((
                w[0][1] + f * (w[1][1] - w[0][1]),
                w[0][0] + f * (w[1][0] - w[0][0]),
            ));
        }
    }
    let r_wind = a.corridor.wind_radius_m;
    let inside: Vec<f64> = (0..=900)
        .map(f64::from)
        .filter(|&tau| {
            let centre = east_of((t.centre.lat_deg, t.centre.lon_deg), 14.0 * tau);
            let d = dense
                .iter()
                .map(|q| haversine(centre, *q))
                .fold(f64::INFINITY, f64::min);
            d <= r_wind + 500.0 + 3.0 * tau
        })
        .collect();
    let (tau_in, tau_out) = (inside[0], *inside.last().unwrap());
    assert!(
        (bridge.window.tau_in_s - tau_in).abs() <= 5.0,
        "{} vs {tau_in}",
        bridge.window.tau_in_s
    );
    assert!(
        (bridge.window.tau_out_s - tau_out).abs() <= 5.0,
        "{} vs {tau_out}",
        bridge.window.tau_out_s
    );
    let start = t.observed_at + time::Duration::seconds_f64(bridge.window.tau_in_s - 120.0);
    assert!((bridge.window.start - start).whole_milliseconds().abs() <= 1);
    assert_ne!(bridge.evaluation.recommendation, Recommendation::Continue);
    // The tunnel, if reached, is sheltered.
    for s in a.sections.iter().filter(|s| s.section_id == "CL-10") {
        assert_eq!(s.evaluation.recommendation, Recommendation::Continue);
    }
    // Every affected section's closest distance is within the widest disc.
    for s in &a.sections {
        assert!(s.window.closest_m <= a.corridor.max_radius_m + 1.0);
    }
}

/// missing: 25 km west of the line moving west; the widest disc is
/// r_wind + 500 + 3 × 900 m, far less than 25 km: nothing is affected.
#[test]
fn missing_affects_nothing() {
    let a = assess(
        &track(include_str!("../data/tracks/missing.json")),
        &network().into(),
        &DecisionConfig::default(),
    );
    assert!(a.corridor.max_radius_m < 10_000.0);
    assert!(
        a.sections.is_empty(),
        "{:?}",
        a.sections.iter().map(|s| &s.section_id).collect::<Vec<_>>()
    );
}

/// parallel: about 3 km west of the line, moving north along it, with a
/// predicted path of about 6 m/s (1777 m north and 303 m east every 5 min).
/// Its stated motion, 12 m/s, disagrees with that path (at 5 min it is
/// 1.8 km from the path point, more than r₀ + σ·τ = 1.4 km), so here the
/// motion is set to the path's, 6 m/s at 10°, for the path's geometry
/// (the shipped track is assessed on the union: `parallel_disagrees`). The
/// disc r(τ) = r_wind + 500 + 3τ reaches 3 km only at τ ≈ (2500 − r_wind)/3
/// ≈ 12 min, when the vortex is about 4 km further north: the sections
/// abreast of the start (CL-11, CL-12) are not reached, the ones near km
/// 25–28 are. The design wind is the track's upper bound (33 m/s).
#[test]
fn parallel_reaches_the_sections_alongside() {
    let mut t = track(include_str!("../data/tracks/parallel.json"));
    t.motion.speed_ms = 6.0;
    let a = assess(&t, &network().into(), &DecisionConfig::default());
    assert!(a.data_issues.is_empty(), "{:?}", a.data_issues);
    assert_eq!(a.design_wind_speed_ms, Some(33.0));
    let ids: Vec<&str> = a.sections.iter().map(|s| s.section_id.as_str()).collect();
    assert!(ids.contains(&"CL-14") && ids.contains(&"CL-15"), "{ids:?}");
    assert!(
        !ids.contains(&"CL-11") && !ids.contains(&"CL-12"),
        "{ids:?}"
    );
    let first_entry = a
        .sections
        .iter()
        .map(|s| s.window.tau_in_s)
        .fold(f64::INFINITY, f64::min);
    let expected = (3000.0 - 500.0 - a.corridor.wind_radius_m) / 3.0;
    assert!(
        (first_entry - expected).abs() < 120.0,
        "{first_entry} vs about {expected}"
    );
}

/// dissipating: windows end no later than observation + hold.
#[test]
fn dissipating_windows_end_after_the_hold() {
    let c = DecisionConfig::default();
    let t = track(include_str!("../data/tracks/dissipating.json"));
    let a = assess(&t, &network().into(), &c);
    assert!(!a.sections.is_empty());
    for s in &a.sections {
        assert!(s.window.end <= t.observed_at + time::Duration::seconds_f64(c.hold_s));
    }
}

/// operations.md §5: without V_max every reached section is STOP, saying why.
#[test]
fn no_vmax_stops_every_reached_section() {
    let mut t = track(include_str!("../data/tracks/crossing-bridge.json"));
    t.v_max_ms = None;
    let a = assess(&t, &network().into(), &DecisionConfig::default());
    assert!(!a.sections.is_empty());
    for s in &a.sections {
        if s.section_id == "CL-10" {
            continue; // the tunnel is sheltered whatever the wind
        }
        assert_eq!(
            s.evaluation.recommendation,
            Recommendation::Stop,
            "{}",
            s.section_id
        );
        assert!(s.evaluation.reasons.iter().any(|r| r.contains("v_max_ms")));
    }
}

/// The coastal line moved `north_deg` north, its sections renamed with
/// `suffix`.
fn moved_copy(line: &LineSnapshot, suffix: &str, north_deg: f64) -> LineSnapshot {
    let mut copy = line.clone();
    copy.version = version(&format!("coastal{suffix}"));
    for s in &mut copy.line.features {
        s.id = format!("{}{suffix}", s.id);
        for p in &mut s.geometry.coordinates {
            p[1] += north_deg;
        }
    }
    copy
}

/// The sample network with a twin of the coastal line 300 m further north:
/// every RTRI case of a track occurs at least twice. With `variant`, also
/// a copy 600 m north whose sections differ from the original's in one
/// attribute each (line speed, structure or curve), in turn.
fn twinned_network(variant: bool) -> IndexedNetwork {
    let mut network = network();
    let original = network.lines[0].clone();
    network.lines.push(moved_copy(&original, "-twin", 0.0027));
    if variant {
        let mut v = moved_copy(&original, "-variant", 0.0054);
        for (i, s) in v.line.features.iter_mut().enumerate() {
            let p = &mut s.properties;
            match i % 3 {
                0 => p.line_speed_kmh -= 15.0,
                1 if p.structure.kind == Structure::Flat => p.structure.kind = Structure::Cutting,
                _ => p.curves.iter_mut().for_each(|c| c.cant_m *= 0.5),
            }
        }
        network.lines.push(v);
    }
    network.into()
}

/// The stock a section names, as `assess` resolves it.
fn stock_of<'n>(
    network: &'n Network,
    section: &'n tornado_guard::ops::line::Section,
) -> Vec<StockRef<'n>> {
    section
        .properties
        .rolling_stock
        .iter()
        .map(|id| (id.as_str(), network.rolling_stock.get(id).map(|(_, v)| v)))
        .collect()
}

fn find_section<'a>(network: &'a Network, id: &str) -> &'a tornado_guard::ops::line::Section {
    network
        .lines
        .iter()
        .flat_map(|l| &l.line.features)
        .find(|s| s.id == id)
        .expect("section in the network")
}

/// The shipped parallel track's motion (12 m/s) disagrees with its path
/// (about 6 m/s, see above): assessed on the union, it has every section
/// of the path and names the disagreement, a path point unreachable.
#[test]
fn parallel_disagrees() {
    let network: IndexedNetwork = network().into();
    let shipped = track(include_str!("../data/tracks/parallel.json"));
    let a = assess(&shipped, &network, &DecisionConfig::default());
    assert_eq!(a.data_issues[0].kind, DataIssueKind::PathUnreachable);
    assert_eq!(a.data_issues[0].pointer.as_deref(), Some("/path/0"));
    let ids: Vec<&str> = a.sections.iter().map(|s| s.section_id.as_str()).collect();
    assert!(ids.contains(&"CL-14") && ids.contains(&"CL-15"), "{ids:?}");
    assert!(
        a.sections
            .iter()
            .all(|s| s.evaluation.recommendation != Recommendation::Continue)
    );
}

/// Memoised RTRI cases change nothing: every section's evaluation within
/// one assessment equals, to the bit (compared as JSON text, where −0 and
/// 0 differ and every digit shows), the evaluation of that section alone;
/// every holding place passes the standing check alone.
#[test]
fn memoised_evaluations_equal_fresh_ones_bit_for_bit() {
    let network = twinned_network(true);
    let c = DecisionConfig::default();
    for text in [
        include_str!("../data/tracks/crossing-bridge.json"),
        include_str!("../data/tracks/parallel.json"),
    ] {
        let t = track(text);
        let (a, _) = assess_memoised(&t, &network, &c, Default::default());
        assert!(
            a.sections
                .iter()
                .any(|s| s.section_id.ends_with("-variant"))
        );
        for s in &a.sections {
            let section = find_section(&network, &s.section_id);
            let mut alone = evaluate_section(
                &section.properties,
                &stock_of(&network, section),
                a.design_wind_speed_ms,
                &c,
            );
            // parallel.json's path disagrees with its motion (operations.md §5)
            apply_safety_rule(&mut alone, &s.data_issues, sheltered(&section.properties));
            assert_eq!(s.evaluation, alone, "{}", s.section_id);
            assert_eq!(
                serde_json::to_string(&s.evaluation).unwrap(),
                serde_json::to_string(&alone).unwrap()
            );
        }
        for h in &a.holding_places {
            let section = find_section(&network, &h.section_id);
            assert!(standing_safe(
                &section.properties,
                &stock_of(&network, section),
                a.design_wind_speed_ms.unwrap(),
                &c
            ));
        }
    }
}

/// Sections that share their attributes share their RTRI cases.
#[test]
fn equal_sections_share_their_cases() {
    let sample: IndexedNetwork = network().into();
    let network = twinned_network(false);
    let c = DecisionConfig::default();
    let t = track(include_str!("../data/tracks/crossing-bridge.json"));
    let (a, memo) = assess_memoised(&t, &network, &c, Default::default());
    let twins = a
        .sections
        .iter()
        .filter(|s| s.section_id.ends_with("-twin"))
        .count();
    assert!(twins > 0 && twins < a.sections.len(), "both lines reached");
    // Without sharing, each twin would add at least one remembered case.
    let (_, single) = assess_memoised(&t, &sample, &c, Default::default());
    assert!(
        memo.len() < single.len() + twins,
        "{} {}",
        memo.len(),
        single.len()
    );
}

/// A track at the same V_d assessed with the results of an earlier one
/// gets exactly the answer it gets from scratch.
#[test]
fn results_carried_between_tracks_change_nothing() {
    let network = twinned_network(true);
    let c = DecisionConfig::default();
    let first = track(include_str!("../data/tracks/crossing-bridge.json"));
    let mut second = first.clone();
    second.vortex_id = "V-0009".into();
    second.centre.lat_deg += 0.01;
    second.motion.heading_deg = 60.0;
    assert_eq!(
        first.design_wind_speed(c.vmax_uncertainty),
        second.design_wind_speed(c.vmax_uncertainty)
    );
    let (_, memo) = assess_memoised(&first, &network, &c, Default::default());
    let (carried, _) = assess_memoised(&second, &network, &c, memo);
    let fresh = assess(&second, &network, &c);
    assert!(!fresh.sections.is_empty());
    assert_eq!(carried, fresh);
    assert_eq!(
        serde_json::to_string(&carried).unwrap(),
        serde_json::to_string(&fresh).unwrap()
    );
}
