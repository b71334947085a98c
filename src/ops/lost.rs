//! Stale and lost vortices (`operations.md` §4): when a vortex's newest
//! scan is too old, the corridor grown to the current time, and the least
//! restriction a lost vortex leaves on a section. Pure: `service::lost`
//! finds the vortices and stores the decisions.
//!
//! - **Stale** at t: the newest scan is older than `stale_after` at t.
//! - **Lost** at t: older than `lost_after` (default 2 × `stale_after`).
//! - **Grown corridor** at t, with Δ = t − observation: the union over
//!   τ ∈ [0, max(T_h, Δ)] of discs centred on the predicted path c(τ) with
//!   radius r_g(τ) = r_wind + r₀ + σ·max(τ, Δ). It holds the corridor of
//!   the last scan (r_g ≥ r and the horizon is no shorter), and the disc
//!   of radius r_wind + r₀ + σ·Δ about every point of the path up to
//!   max(T_h, Δ): unseen, the vortex may be anywhere it could have reached
//!   by t or have stalled on the way, with the uncertainty the time since
//!   its scan gives (§2.2's growth σ continued past the horizon).
//!   A track whose parts disagree (§5, [`TrackParts`]) grows the union of
//!   its parts' corridors, the union its decisions were assessed on: each
//!   timed path (the motion's extrapolation and the timed path) grown as
//!   above, and each fixed disc of a point whose time is not usable grown
//!   to radius max(r_disc, r_wind + r₀ + σ·Δ).
//! - **Least restriction**: a section keeps the restriction its last
//!   scan's decision gave (STOP and RESTRICT stay); CONTINUE, or no
//!   decision of that scan (the grown corridor reaches new sections),
//!   becomes STOP.

use crate::ops::assess::{IndexedNetwork, LineSnapshot, corridor_for, search_box};
use crate::ops::config::DecisionConfig;
use crate::ops::corridor::{Corridor, PredictedPath, closest_approach, reach};
use crate::ops::evaluate::Recommendation;
use crate::ops::geo::{Enu, LatLon, LocalFrame, point_polyline_distance};
use crate::ops::line::Section;
use crate::ops::track::VortexTrack;
use crate::ops::track_parts::TrackParts;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

/// Whether a vortex whose newest scan was observed at `newest` has been
/// unseen for more than `after_s` at `at`.
pub fn unseen_for(newest: OffsetDateTime, at: OffsetDateTime, after_s: f64) -> bool {
    (at - newest).as_seconds_f64() > after_s
}

/// The reason every lost-vortex decision gives first (§4).
pub fn lost_reason(no_scan_since: OffsetDateTime) -> String {
    let t = no_scan_since
        .format(&Rfc3339)
        .unwrap_or_else(|_| no_scan_since.to_string());
    format!("vortex lost: no scan since {t}")
}

/// The least restriction of a lost vortex's section, from the restriction
/// its last scan's decision gave there (None: no decision there).
pub fn lost_recommendation(kept: Option<Recommendation>) -> Recommendation {
    match kept {
        Some(r @ (Recommendation::Stop | Recommendation::Restrict { .. })) => r,
        Some(Recommendation::Continue) | None => Recommendation::Stop,
    }
}

/// The corridor of a track grown to Δ = `elapsed_s` after its observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrownCorridor {
    /// The corridor of the track (its horizon T_h, r_wind, r₀, σ).
    pub corridor: Corridor,
    /// Δ, s (≥ 0).
    pub elapsed_s: f64,
}

/// Where a section is relative to a grown corridor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrownReach {
    /// Least distance of the centre to the section over [0, max(T_h, Δ)], m.
    pub closest_m: f64,
    pub inside: bool,
}

impl GrownCorridor {
    /// max(T_h, Δ).
    pub fn horizon_s(&self) -> f64 {
        self.corridor.horizon_s.max(self.elapsed_s)
    }

    /// r_g(τ) = r_wind + r₀ + σ·max(τ, Δ).
    pub fn radius_at(&self, tau: f64) -> f64 {
        self.corridor.radius(tau.max(self.elapsed_s))
    }

    /// The widest disc, r_g(max(T_h, Δ)).
    pub fn max_radius(&self) -> f64 {
        self.radius_at(self.horizon_s())
    }

    /// Whether `section` meets the grown corridor. Over τ ∈ [0, Δ] the
    /// radius is the constant r_g(Δ), so the exact closest approach of the
    /// path over [0, Δ] decides; over [Δ, T_h] (when Δ < T_h) r_g is the
    /// corridor's own r(τ), which [`reach`] scans (conservatively).
    pub fn reach(&self, path: &PredictedPath, section: &[Enu]) -> GrownReach {
        let closest_m = closest_approach(path, self.horizon_s(), section);
        let early = closest_approach(path, self.elapsed_s, section) <= self.radius_at(0.0);
        let late = self.elapsed_s < self.corridor.horizon_s
            && reach(path, &self.corridor, section).is_some();
        GrownReach {
            closest_m,
            inside: early || late,
        }
    }
}

/// A lost vortex's geometry at one time: its local frame, the parts its
/// corridor is the union of, and the grown corridor.
struct LostGeometry {
    frame: LocalFrame,
    parts: TrackParts,
    grown: GrownCorridor,
}

impl LostGeometry {
    fn new(track: &VortexTrack, config: &DecisionConfig, grown_to: OffsetDateTime) -> Self {
        let frame = LocalFrame::new(track.centre.into());
        let design = track.design_wind_speed(config.vmax_uncertainty);
        let (corridor, _) = corridor_for(track, design, config);
        let parts = TrackParts::of(track, &frame, &corridor, config.track_parts_rule);
        let elapsed_s = (grown_to - track.observed_at).as_seconds_f64().max(0.0);
        LostGeometry {
            frame,
            parts,
            grown: GrownCorridor {
                corridor,
                elapsed_s,
            },
        }
    }

    /// The grown radius of a fixed disc of radius r_disc = r(τ_c):
    /// r_wind + r₀ + σ·max(τ_c, Δ) = max(r_disc, r_g(0)).
    fn disc_radius(&self, radius_m: f64) -> f64 {
        radius_m.max(self.grown.radius_at(0.0))
    }

    /// Where the section is relative to the union of the grown parts:
    /// inside any of them, and the least distance to any.
    fn reach(&self, coordinates: &[[f64; 2]]) -> GrownReach {
        let polyline = self.frame.project_lon_lat(coordinates);
        let timed = self
            .parts
            .paths
            .iter()
            .map(|p| self.grown.reach(p, &polyline));
        let discs = self.parts.discs.iter().map(|d| {
            let local = LocalFrame::new(d.centre).project_lon_lat(coordinates);
            let closest_m = point_polyline_distance(Enu::default(), &local);
            GrownReach {
                closest_m,
                inside: closest_m <= self.disc_radius(d.radius_m),
            }
        });
        timed.chain(discs).fold(
            GrownReach {
                closest_m: f64::INFINITY,
                inside: false,
            },
            |a, b| GrownReach {
                closest_m: a.closest_m.min(b.closest_m),
                inside: a.inside || b.inside,
            },
        )
    }
}

/// Every section of `network` inside the corridor of `track` grown to
/// `grown_to`, found through the spatial index.
pub fn grown_corridor_sections<'n>(
    track: &VortexTrack,
    network: &'n IndexedNetwork,
    config: &DecisionConfig,
    grown_to: OffsetDateTime,
) -> Vec<(&'n LineSnapshot, &'n Section)> {
    let g = LostGeometry::new(track, config, grown_to);
    let searched = Corridor {
        horizon_s: g.grown.horizon_s(),
        ..g.grown.corridor
    };
    let bounds = search_box(
        track.centre.into(),
        &g.parts.paths,
        &searched,
        g.grown.max_radius(),
    );
    let discs: Vec<LatLon> = g.parts.discs.iter().map(|d| d.centre).collect();
    let disc_reach = g.parts.discs.iter().map(|d| g.disc_radius(d.radius_m));
    let disc_reach = disc_reach.fold(0.0, f64::max);
    network
        .sections_within_or_near(&bounds, &discs, disc_reach)
        .filter(|(_, s)| g.reach(&s.geometry.coordinates).inside)
        .collect()
}

/// What a lost vortex leaves on one section: the record's assessment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LostSection {
    pub section_id: String,
    /// The observation time of the vortex's newest scan.
    #[serde(with = "time::serde::rfc3339")]
    pub no_scan_since: OffsetDateTime,
    /// The time the corridor was grown to (detection + one watch period).
    #[serde(with = "time::serde::rfc3339")]
    pub grown_to: OffsetDateTime,
    /// Δ = grown_to − no_scan_since, s.
    pub elapsed_s: f64,
    /// max(T_h, Δ), s.
    pub horizon_s: f64,
    pub wind_radius_m: f64,
    /// r_wind + r₀ + σ·Δ, m.
    pub radius_m: f64,
    /// Least distance of the predicted centre to the section over the
    /// grown horizon, m.
    pub closest_m: f64,
    /// Inside the grown corridor (a section of a decision of the last scan
    /// is assessed even when not).
    pub inside: bool,
    pub recommendation: Recommendation,
    pub reasons: Vec<String>,
}

/// The lost-vortex assessment of one section (GeoJSON `coordinates`) of
/// `track`, grown to `grown_to`, whose last decision there gave `kept`.
pub fn assess_lost_section(
    track: &VortexTrack,
    section_id: &str,
    coordinates: &[[f64; 2]],
    config: &DecisionConfig,
    grown_to: OffsetDateTime,
    kept: Option<Recommendation>,
) -> LostSection {
    let g = LostGeometry::new(track, config, grown_to);
    let r = g.reach(coordinates);
    let recommendation = lost_recommendation(kept);
    let radius_m = g.grown.radius_at(0.0);
    let mut reasons = vec![lost_reason(track.observed_at)];
    reasons.push(match kept {
        Some(Recommendation::Continue) => {
            "its last scan's decision here was CONTINUE: a lost vortex's section is never CONTINUE"
                .to_string()
        }
        Some(k) => format!(
            "its last scan's decision here ({}) stands at least",
            k.as_str()
        ),
        None => format!(
            "no decision of its last scan here: reached by the corridor grown for {:.0} s (radius {radius_m:.0} m)",
            g.grown.elapsed_s
        ),
    });
    LostSection {
        section_id: section_id.to_string(),
        no_scan_since: track.observed_at,
        grown_to,
        elapsed_s: g.grown.elapsed_s,
        horizon_s: g.grown.horizon_s(),
        wind_radius_m: g.grown.corridor.wind_radius_m,
        radius_m,
        closest_m: r.closest_m,
        inside: r.inside,
        recommendation,
        reasons,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::corridor::passage;
    use std::f64::consts::FRAC_PI_2;

    /// r_wind = 200 m, r₀ = 500 m, σ = 3 m/s, T_h = 60 s (r(T_h) = 880 m).
    fn corridor() -> Corridor {
        Corridor {
            horizon_s: 60.0,
            wind_radius_m: 200.0,
            position_uncertainty_m: 500.0,
            uncertainty_growth_ms: 3.0,
        }
    }

    fn grown(elapsed_s: f64) -> GrownCorridor {
        GrownCorridor {
            corridor: corridor(),
            elapsed_s,
        }
    }

    /// A vortex standing at the origin; a point section 2000 m east. The
    /// disc r_wind + r₀ + σ·Δ = 700 + 3Δ reaches it at Δ = 1300/3 =
    /// 433.3 s: outside at 433 s (1999 m), inside at 434 s (2002 m).
    #[test]
    fn a_standing_vortex_reaches_a_section_at_the_closed_form_time() {
        let path = PredictedPath::straight(Enu::new(0.0, 0.0), 0.0, 0.0);
        let section = [Enu::new(2000.0, 0.0), Enu::new(2000.0, 0.0)];
        assert_eq!(grown(433.0).radius_at(0.0), 1999.0);
        assert_eq!(grown(434.0).radius_at(0.0), 2002.0);
        assert!(!grown(433.0).reach(&path, &section).inside);
        let r = grown(434.0).reach(&path, &section);
        assert!(r.inside);
        assert_eq!(r.closest_m, 2000.0);
        // within the horizon, nothing reaches it: the last scan's corridor missed it
        assert!(passage(&path, &corridor(), &section).is_none());
    }

    /// A vortex moving east at 10 m/s; the section (6000, 2400) is beyond
    /// the 60 s horizon. At Δ = 500 s the path's nearest point so far is
    /// (5000, 0), √(1000² + 2400²) = 2600 m > 700 + 1500 = 2200 m: outside;
    /// at Δ = 600 s the centre may be at (6000, 0), 2400 m < 2500 m: inside.
    #[test]
    fn beyond_the_horizon_the_path_and_the_disc_go_on() {
        let path = PredictedPath::straight(Enu::new(0.0, 0.0), 10.0, FRAC_PI_2);
        let section = [Enu::new(6000.0, 2400.0), Enu::new(6000.0, 2400.0)];
        assert!(!grown(500.0).reach(&path, &section).inside);
        let r = grown(600.0).reach(&path, &section);
        assert!(r.inside);
        assert!((r.closest_m - 2400.0).abs() < 1e-9);
        assert_eq!(grown(600.0).horizon_s(), 600.0);
        assert_eq!(grown(30.0).horizon_s(), 60.0);
    }

    #[test]
    fn a_lost_vortex_never_leaves_continue() {
        use Recommendation::*;
        assert_eq!(lost_recommendation(Some(Continue)), Stop);
        assert_eq!(lost_recommendation(None), Stop);
        assert_eq!(lost_recommendation(Some(Stop)), Stop);
        let r = Restrict { speed_kmh: 45.0 };
        assert_eq!(lost_recommendation(Some(r)), r);
    }

    #[test]
    fn the_reason_names_the_last_scan() {
        let t = time::macros::datetime!(2026-12-18 10:00:05 UTC);
        assert_eq!(
            lost_reason(t),
            "vortex lost: no scan since 2026-12-18T10:00:05Z"
        );
        let later = t + time::Duration::seconds(361);
        assert!(unseen_for(t, later, 360.0));
        assert!(!unseen_for(t, later, 361.0));
    }

    proptest::proptest! {
        /// Within the horizon the grown corridor holds the last scan's:
        /// every section [`passage`] finds, the grown corridor holds.
        #[test]
        fn the_grown_corridor_holds_the_last_scans(
            (x, y) in (-5000.0..5000.0f64, -5000.0..5000.0f64),
            speed in 0.0..30.0f64,
            heading in 0.0..std::f64::consts::TAU,
            elapsed in 0.0..59.0f64,
        ) {
            let path = PredictedPath::straight(Enu::new(0.0, 0.0), speed, heading);
            let section = [Enu::new(x, y), Enu::new(x + 50.0, y + 80.0)];
            if passage(&path, &corridor(), &section).is_some() {
                proptest::prop_assert!(grown(elapsed).reach(&path, &section).inside);
            }
        }
    }
}
