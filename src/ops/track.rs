//! A vortex track: one radar detection of one vortex, as the dispatch
//! system sends it (`operations.md` §1).
//!
//! ```json
//! {"radar_id": "coast-x1", "vortex_id": "V-0042", "observed_at": "2026-12-13T10:00:00Z",
//!  "centre": {"lat_deg": 38.95, "lon_deg": 139.70},
//!  "motion": {"speed_ms": 12.0, "heading_deg": 75.0},
//!  "v_max_ms": 30.0, "v_max_upper_ms": 36.0, "core_radius_m": 40.0, "model": "burgers_rott",
//!  "path": [{"at": "2026-12-13T10:05:00Z", "lat_deg": 38.96, "lon_deg": 139.74}],
//!  "status": "active"}
//! ```
//!
//! `v_max_ms` may be missing: the service then answers STOP for every section
//! the track may reach, saying so (`operations.md` §5), instead of refusing
//! the track.

use crate::ids::{RadarId, VortexId};
use crate::ops::geo::LatLon;
use crate::physics::coefficients::FieldError;
use crate::physics::plausible::{CORE_RADIUS_M, MOTION_SPEED_MS, V_MAX_MS};
use crate::physics::vortex::VortexModel;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;

/// A WGS84 position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Position {
    #[schema(minimum = -90.0, maximum = 90.0)]
    pub lat_deg: f64,
    #[schema(minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

impl From<Position> for LatLon {
    fn from(p: Position) -> Self {
        LatLon {
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
        }
    }
}

/// The vortex's translation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Translation speed V_m.
    #[schema(minimum = 0.0, maximum = 60.0)]
    pub speed_ms: f64,
    /// Direction of travel, degrees clockwise from north.
    #[schema(minimum = 0.0, maximum = 360.0)]
    pub heading_deg: f64,
}

/// A predicted position of the vortex centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PathPoint {
    /// RFC 3339 time.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub at: OffsetDateTime,
    #[schema(minimum = -90.0, maximum = 90.0)]
    pub lat_deg: f64,
    #[schema(minimum = -180.0, maximum = 180.0)]
    pub lon_deg: f64,
}

/// Whether the vortex is still there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TrackStatus {
    #[default]
    Active,
    /// The vortex has dissipated: its decisions end at observation + hold.
    Dissipated,
}

/// One radar detection of one vortex.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct VortexTrack {
    /// The radar's label: 1 to 128 characters, not blank, no control character.
    #[schema(value_type = String, min_length = 1, max_length = 128, pattern = "^[^\\u0000-\\u001F\\u007F-\\u009F]*[^\\u0000-\\u0020\\u007F-\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000][^\\u0000-\\u001F\\u007F-\\u009F]*$")]
    pub radar_id: RadarId,
    /// Stable across the scans of one vortex; the grammar of `radar_id`.
    #[schema(value_type = String, min_length = 1, max_length = 128, pattern = "^[^\\u0000-\\u001F\\u007F-\\u009F]*[^\\u0000-\\u0020\\u007F-\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000][^\\u0000-\\u001F\\u007F-\\u009F]*$")]
    pub vortex_id: VortexId,
    /// Scan time, RFC 3339 (stored to the millisecond).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    pub centre: Position,
    pub motion: Motion,
    /// Predicted maximum wind speed V_max = max V_t + V_m. Missing: every
    /// section the track may reach is STOP, with that reason.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1.0, maximum = 150.0)]
    pub v_max_ms: Option<f64>,
    /// Upper bound of V_max; the design wind speed when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1.0, maximum = 150.0)]
    pub v_max_upper_ms: Option<f64>,
    /// Core radius estimate R_c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1.0, maximum = 5000.0)]
    pub core_radius_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<VortexModel>,
    /// Predicted path after the observation; without one the motion is
    /// extrapolated in a straight line. Points out of time order, before
    /// the observation or beyond the horizon are accepted and make the
    /// track's parts disagree (`operations.md` §5).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<PathPoint>,
    #[serde(default)]
    pub status: TrackStatus,
    /// Run the dynamic check of `operations.md` §3 for this track.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_check: Option<bool>,
    /// The motion is unknown (a radar detection that gives none): the
    /// vortex may move in any direction at up to this speed. The corridor
    /// grows by it on top of σ, r(τ) = r_wind + r₀ + (σ + u)·τ about the
    /// centre, which holds every such motion, and every decision names the
    /// missing motion and is never CONTINUE unless sheltered
    /// (`operations.md` §5). Absent: `motion` is the motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 60.0)]
    pub motion_unknown_up_to_ms: Option<f64>,
}

fn finite_in(v: f64, lo: f64, hi: f64) -> bool {
    v.is_finite() && (lo..=hi).contains(&v)
}

fn check_position(errors: &mut Vec<FieldError>, at: &str, lat: f64, lon: f64) {
    if !finite_in(lat, -90.0, 90.0) {
        errors.push(FieldError::new(
            format!("{at}/lat_deg"),
            "must be in [-90, 90]",
        ));
    }
    if !finite_in(lon, -180.0, 180.0) {
        errors.push(FieldError::new(
            format!("{at}/lon_deg"),
            "must be in [-180, 180]",
        ));
    }
}

pub use crate::ids::{LABEL_RULE, valid_label};

fn check_label(errors: &mut Vec<FieldError>, at: &str, v: &str) {
    if !valid_label(v) {
        errors.push(FieldError::new(at, LABEL_RULE));
    }
}

impl VortexTrack {
    /// Check every field; all problems are returned with their pointers.
    /// (Clock skew against the server is checked by the decision layer.)
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut errors = Vec::new();
        check_label(&mut errors, "/radar_id", self.radar_id.as_str());
        check_label(&mut errors, "/vortex_id", self.vortex_id.as_str());
        if !self.observed_at.nanosecond().is_multiple_of(1_000_000) {
            errors.push(FieldError::new(
                "/observed_at",
                "give at most millisecond precision (the identity of a scan is kept to the millisecond)",
            ));
        }
        check_position(
            &mut errors,
            "/centre",
            self.centre.lat_deg,
            self.centre.lon_deg,
        );
        if !MOTION_SPEED_MS.contains(self.motion.speed_ms) {
            errors.push(FieldError::new(
                "/motion/speed_ms",
                MOTION_SPEED_MS.message(),
            ));
        }
        if !finite_in(self.motion.heading_deg, 0.0, 360.0) {
            errors.push(FieldError::new(
                "/motion/heading_deg",
                "must be in [0, 360] degrees",
            ));
        }
        if let Some(u) = self.motion_unknown_up_to_ms
            && !MOTION_SPEED_MS.contains(u)
        {
            errors.push(FieldError::new(
                "/motion_unknown_up_to_ms",
                MOTION_SPEED_MS.message(),
            ));
        }
        self.validate_wind(&mut errors);
        self.validate_path(&mut errors);
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    fn validate_wind(&self, errors: &mut Vec<FieldError>) {
        if let Some(v) = self.v_max_ms
            && !V_MAX_MS.contains(v)
        {
            errors.push(FieldError::new("/v_max_ms", V_MAX_MS.message()));
        }
        if let Some(u) = self.v_max_upper_ms {
            if !V_MAX_MS.contains(u) {
                errors.push(FieldError::new("/v_max_upper_ms", V_MAX_MS.message()));
            } else if self.v_max_ms.is_some_and(|v| u < v) {
                errors.push(FieldError::new(
                    "/v_max_upper_ms",
                    "must not be below v_max_ms",
                ));
            }
        }
        if let Some(r) = self.core_radius_m
            && !CORE_RADIUS_M.contains(r)
        {
            errors.push(FieldError::new("/core_radius_m", CORE_RADIUS_M.message()));
        }
        if let Some(v) = self.v_max_ms
            && self.motion.speed_ms > v
        {
            errors.push(FieldError::new(
                "/motion/speed_ms",
                "exceeds v_max_ms, which includes the translation (V_max = max V_t + V_m)",
            ));
        }
    }

    /// Path positions must be valid coordinates. Path times are not
    /// refused: a point out of time order, before the observation or beyond
    /// the horizon makes the track's parts disagree, and such a track is
    /// assessed on the union of its parts (`operations.md` §5,
    /// `ops::track_parts`) rather than rejected.
    fn validate_path(&self, errors: &mut Vec<FieldError>) {
        for (i, p) in self.path.iter().enumerate() {
            check_position(errors, &format!("/path/{i}"), p.lat_deg, p.lon_deg);
        }
    }

    /// The design wind speed V_d (`operations.md` §2.4): the upper bound if
    /// given, else V_max × (1 + uncertainty); None without V_max.
    pub fn design_wind_speed(&self, vmax_uncertainty: f64) -> Option<f64> {
        self.v_max_upper_ms
            .or(self.v_max_ms.map(|v| v * (1.0 + vmax_uncertainty)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track() -> VortexTrack {
        serde_json::from_value(serde_json::json!({
            "radar_id": "R", "vortex_id": "V", "observed_at": "2026-12-13T10:00:00Z",
            "centre": {"lat_deg": 38.9, "lon_deg": 139.7},
            "motion": {"speed_ms": 12.0, "heading_deg": 75.0},
            "v_max_ms": 30.0
        }))
        .unwrap()
    }

    #[test]
    fn a_plain_track_validates_with_defaults() {
        let t = track();
        t.validate().unwrap();
        assert_eq!(t.status, TrackStatus::Active);
        assert!(t.path.is_empty());
    }

    /// Path times are not refused (`operations.md` §5 assesses such a
    /// track on the union of its parts); path coordinates are.
    #[test]
    fn path_times_are_accepted_coordinates_are_not() {
        let mut t = track();
        let point = |s: i64, lon_deg: f64| PathPoint {
            at: t.observed_at + time::Duration::seconds(s),
            lat_deg: 38.9,
            lon_deg,
        };
        t.path = vec![
            point(300, 139.7),
            point(300, 139.7),
            point(-60, 139.7),
            point(3_155_760_000, 139.7),
        ];
        t.validate().unwrap();
        t.path.push(point(600, f64::NAN));
        let errors = t.validate().unwrap_err();
        assert_eq!(errors.len(), 1);
        assert_eq!(errors[0].pointer, "/path/4/lon_deg");
    }

    #[test]
    fn design_wind_speed_of_operations_md_2_4() {
        let mut t = track();
        assert!((t.design_wind_speed(0.10).unwrap() - 33.0).abs() < 1e-12);
        t.v_max_upper_ms = Some(36.0);
        assert_eq!(t.design_wind_speed(0.10), Some(36.0));
        t.v_max_ms = None;
        t.v_max_upper_ms = None;
        assert_eq!(t.design_wind_speed(0.10), None);
    }

    #[test]
    fn every_bad_field_is_named() {
        let mut t = track();
        t.centre.lat_deg = 91.0;
        t.motion.speed_ms = 40.0;
        t.v_max_upper_ms = Some(20.0);
        t.core_radius_m = Some(0.0);
        t.path = vec![PathPoint {
            at: t.observed_at,
            lat_deg: 38.9,
            lon_deg: 181.0,
        }];
        let pointers: Vec<String> = t
            .validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.pointer)
            .collect();
        for p in [
            "/centre/lat_deg",
            "/motion/speed_ms",
            "/v_max_upper_ms",
            "/core_radius_m",
            "/path/0/lon_deg",
        ] {
            assert!(
                pointers.contains(&p.to_string()),
                "{p} missing from {pointers:?}"
            );
        }
    }
}
