//! Unit tests of `ops::track_parts`: each disagreement on geometry
//! computed here by an independent closed form (great-circle destination).

use super::*;
use crate::ops::track::PathPoint;

const EARTH_M: f64 = 6_371_008.8;

/// The point `d` metres from `(lat, lon)` along the initial bearing
/// `bearing_deg` on the mean sphere (great-circle destination): an
/// independent closed form, within about 0.5 % of the ellipsoidal local
/// plane the code measures in.
fn destination((lat, lon): (f64, f64), bearing_deg: f64, d: f64) -> (f64, f64) {
    let (phi, lam, theta, delta) = (
        lat.to_radians(),
        lon.to_radians(),
        bearing_deg.to_radians(),
        d / EARTH_M,
    );
    let phi2 = (phi.sin() * delta.cos() + phi.cos() * delta.sin() * theta.cos()).asin();
    let lam2 =
        lam + (theta.sin() * delta.sin() * phi.cos()).atan2(delta.cos() - phi.sin() * phi2.sin());
    (phi2.to_degrees(), lam2.to_degrees())
}

const CENTRE: (f64, f64) = (38.9, 139.7);

/// A track at `CENTRE` moving east at 10 m/s, with path points given as
/// (seconds after the observation, position).
fn track(points: &[(i64, (f64, f64))]) -> VortexTrack {
    let mut t: VortexTrack = serde_json::from_value(serde_json::json!({
        "radar_id": "R", "vortex_id": "V", "observed_at": "2026-12-13T10:00:00Z",
        "centre": {"lat_deg": CENTRE.0, "lon_deg": CENTRE.1},
        "motion": {"speed_ms": 10.0, "heading_deg": 90.0},
        "v_max_ms": 30.0
    }))
    .unwrap();
    t.path = points
        .iter()
        .map(|&(s, (lat_deg, lon_deg))| PathPoint {
            at: t.observed_at + time::Duration::seconds(s),
            lat_deg,
            lon_deg,
        })
        .collect();
    t.validate().unwrap();
    t
}

/// r(τ) = 1000 + 500 + 3τ over a 900 s horizon.
fn corridor() -> Corridor {
    Corridor {
        horizon_s: 900.0,
        wind_radius_m: 1000.0,
        position_uncertainty_m: 500.0,
        uncertainty_growth_ms: 3.0,
    }
}

fn parts(t: &VortexTrack) -> TrackParts {
    TrackParts::of(t, &LocalFrame::new(t.centre.into()), &corridor(), true)
}

/// Where the motion puts the vortex τ s after the observation: 10τ m
/// east of the centre.
fn on_motion(tau: f64) -> (f64, f64) {
    destination(CENTRE, 90.0, 10.0 * tau)
}

/// A path along the motion agrees: one timed path, no disc.
#[test]
fn a_path_along_the_motion_agrees() {
    let t = track(&[(300, on_motion(300.0)), (600, on_motion(600.0))]);
    let p = parts(&t);
    assert!(p.agree(), "{:?}", p.disagreements);
    assert_eq!((p.paths.len(), p.discs.len()), (1, 0));
    assert_eq!(p.describe(2), "2 predicted points");
}

/// 300 s after the observation the motion allows r₀ + σ·τ = 500 + 900
/// = 1400 m: a point 2000 m north of the motion's position is
/// unreachable (at 2000 m within the sphere–ellipsoid difference); one
/// 1000 m north is not, and the path continued with its velocity
/// (10, 10/3) m/s is 3000 m off the motion at the horizon, within the
/// r₀ + σ·T_h = 3200 m allowed: the track agrees.
#[test]
fn unreachable_point() {
    let far = destination(on_motion(300.0), 0.0, 2000.0);
    let p = parts(&track(&[(300, far)]));
    let [
        TrackDisagreement::Unreachable {
            index,
            lead_time_s,
            distance_m,
            allowed_m,
        },
        ..,
    ] = p.disagreements[..]
    else {
        panic!("{:?}", p.disagreements);
    };
    assert_eq!((index, lead_time_s, allowed_m), (0, 300.0, 1400.0));
    assert!((distance_m - 2000.0).abs() < 10.0, "{distance_m}");
    assert!(
        p.issues()[0]
            .description
            .contains("300 s after the observation, more than the 1400 m")
    );
    assert_eq!(p.issues()[0].pointer.as_deref(), Some("/path/0"));
    // the union: the motion, and the path through the point
    assert_eq!((p.paths.len(), p.discs.len()), (2, 0));
    let near = destination(on_motion(300.0), 0.0, 1000.0);
    assert!(parts(&track(&[(300, near)])).agree());
}

/// The path continues beyond its last point with the last segment's
/// velocity: a point on the motion at 100 s then 200 m north at 200 s
/// heads 2 m/s north of the motion, 1600 m off at the horizon (900 s),
/// within r₀ + σ·T_h = 3200 m; 500 m north at 200 s is 4000 m off.
#[test]
fn a_path_turning_away_after_its_last_point() {
    let turn = |north: f64| {
        track(&[
            (100, on_motion(100.0)),
            (200, destination(on_motion(200.0), 0.0, north)),
        ])
    };
    assert!(parts(&turn(200.0)).agree());
    let p = parts(&turn(500.0));
    let [TrackDisagreement::AtHorizon { distance_m, .. }] = p.disagreements[..] else {
        panic!("{:?}", p.disagreements);
    };
    assert!((distance_m - 4000.0).abs() < 40.0, "{distance_m}");
}

#[test]
fn points_before_the_observation() {
    let p = parts(&track(&[(-60, CENTRE), (0, CENTRE)]));
    assert_eq!(
        p.disagreements,
        vec![
            TrackDisagreement::BeforeObservation {
                index: 0,
                lead_time_s: -60.0
            },
            TrackDisagreement::BeforeObservation {
                index: 1,
                lead_time_s: 0.0
            },
        ]
    );
    assert_eq!(
        p.issues()[0].description,
        "path point 0 is 60 s before the observation"
    );
    // neither is usable in time: the motion and a disc of r(0) for each
    assert_eq!(p.paths, vec![motion_path(&track(&[]))]);
    assert_eq!(p.discs.len(), 2);
    assert!(p.discs.iter().all(|d| d.radius_m == 1500.0));
}

#[test]
fn duplicate_and_out_of_order_times() {
    let (a, b) = (on_motion(300.0), on_motion(200.0));
    let p = parts(&track(&[(300, a), (300, a), (200, b)]));
    assert_eq!(
        p.disagreements,
        vec![
            TrackDisagreement::DuplicateTime {
                index: 1,
                earlier: 0
            },
            TrackDisagreement::OutOfOrder {
                index: 2,
                earlier: 0
            },
        ]
    );
    // the timed path follows point 0; points 1 and 2 are discs of
    // r(300) = 2400 m and r(200) = 2100 m
    assert_eq!(p.paths.len(), 2);
    let radii: Vec<(usize, f64)> = p.discs.iter().map(|d| (d.index, d.radius_m)).collect();
    assert_eq!(radii, vec![(1, 2400.0), (2, 2100.0)]);
}

/// An hour ahead and 100 years ahead: beyond the horizon, each a disc
/// of the widest radius r(T_h) = 1000 + 500 + 2700 = 4200 m; the timed
/// path toward them barely leaves the centre, far from the motion at
/// the horizon (9 km east).
#[test]
fn points_beyond_the_horizon() {
    let hundred_years = 100 * 36_525 * 864;
    for s in [3600, hundred_years] {
        let p = parts(&track(&[(s, destination(CENTRE, 0.0, 20_000.0))]));
        assert_eq!(
            p.disagreements[0],
            TrackDisagreement::BeyondHorizon {
                index: 0,
                lead_time_s: s as f64,
                horizon_s: 900.0
            }
        );
        assert!(matches!(
            p.disagreements[1],
            TrackDisagreement::AtHorizon { .. }
        ));
        assert_eq!(p.paths.len(), 2);
        assert_eq!(p.discs.len(), 1);
        assert_eq!(p.discs[0].radius_m, 4200.0);
        assert!(p.describe(1).contains("1 of them as fixed discs"));
    }
}

/// Without the rule (records written before it) nothing is checked.
#[test]
fn without_the_rule_the_path_is_followed_as_given() {
    let t = track(&[(3600, destination(CENTRE, 0.0, 20_000.0))]);
    let p = TrackParts::of(&t, &LocalFrame::new(t.centre.into()), &corridor(), false);
    assert!(p.agree());
    assert_eq!(
        p.paths,
        vec![timed_path(&t, &LocalFrame::new(t.centre.into()))]
    );
}

proptest::proptest! {
    /// Whatever the path, a section the motion's corridor reaches is in
    /// the union corridor of a track whose parts disagree, with a
    /// window that holds the motion's; one the track's timed path
    /// reaches is always in it.
    #[test]
    fn the_union_holds_the_motion_and_the_path(
        speed in 0.0..40.0f64,
        heading in 0.0..360.0f64,
        points in proptest::collection::vec(
            (-600i64..4000, 0.0..360.0f64, 0.0..15_000.0f64), 0..4),
        (bearing, distance, length) in (0.0..360.0f64, 0.0..15_000.0f64, 10.0..3000.0f64),
    ) {
        let mut t = track(&points
            .iter()
            .map(|&(s, b, d)| (s, destination(CENTRE, b, d)))
            .collect::<Vec<_>>());
        t.motion.speed_ms = speed;
        t.motion.heading_deg = heading;
        let start = destination(CENTRE, bearing, distance);
        let end = destination(start, bearing + 90.0, length);
        let section = [[start.1, start.0], [end.1, end.0]];
        let frame = LocalFrame::new(t.centre.into());
        let c = corridor();
        let p = TrackParts::of(&t, &frame, &c, true);
        let union = p.passage(&c, &frame, &section);
        let polyline = frame.project_lon_lat(&section);
        let mut parts = vec![timed_path(&t, &frame)];
        if !p.agree() {
            parts.push(motion_path(&t));
        }
        for path in parts {
            if let Some(alone) = passage(&path, &c, &polyline) {
                let u = union.expect("the union holds every part");
                proptest::prop_assert!(u.tau_in_s <= alone.tau_in_s);
                proptest::prop_assert!(u.tau_out_s >= alone.tau_out_s);
                proptest::prop_assert!(u.closest_m <= alone.closest_m);
            }
        }
    }
}
