//! The parts of a vortex track, its stated motion and its predicted path,
//! whether they agree, and the corridor parts a track is assessed on
//! (`operations.md` §2, §5).
//!
//! A track says twice where the vortex goes: by its motion (speed and
//! heading, extrapolated in a straight line) and, optionally, by timed path
//! points. A path point disagrees with the rest ([`TrackDisagreement`]) when
//! - it lies farther from the motion's extrapolation at its lead time τ
//!   than the corridor's own position uncertainty r₀ + σ·τ (§2.2), for
//!   0 < τ ≤ T_h (beyond the horizon the motion is not extrapolated);
//! - it is at or before the observation, at the time of an earlier point,
//!   earlier than a point listed before it, or beyond the horizon T_h.
//!
//! A track whose parts agree is assessed on its one timed path, as before:
//! the path's points, or the motion's extrapolation without any. A track
//! whose parts disagree is assessed on the union of what each part predicts
//! (§5), so never on less than the motion alone:
//! - the motion's straight extrapolation;
//! - the path through the points usable as a function of time (after the
//!   observation and later than every point before them), when there are;
//! - each other point, and each point beyond the horizon, as a fixed disc
//!   of radius r(τ) with τ clamped to [0, T_h], where the vortex may be at
//!   any lead time of the horizon (its time is not usable, so neither is a
//!   window computed from it).

use crate::ops::corridor::{Corridor, Passage, PredictedPath, disc_passage, passage, reach, union};
use crate::ops::data_issue::{DataIssue, DataIssueKind};
use crate::ops::geo::{Enu, LatLon, LocalFrame};
use crate::ops::track::VortexTrack;

/// How one path point disagrees with the rest of its track.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackDisagreement {
    /// Path point `index`, `lead_time_s` after the observation, is
    /// `distance_m` from the motion's extrapolation then, more than the
    /// `allowed_m` = r₀ + σ·τ the corridor allows for.
    Unreachable {
        index: usize,
        lead_time_s: f64,
        distance_m: f64,
        allowed_m: f64,
    },
    /// Path point `index` is at or before the observation (`lead_time_s` ≤ 0).
    BeforeObservation { index: usize, lead_time_s: f64 },
    /// Path point `index` has the time of the earlier point `earlier`.
    DuplicateTime { index: usize, earlier: usize },
    /// Path point `index` is earlier than point `earlier`, listed before it.
    OutOfOrder { index: usize, earlier: usize },
    /// Path point `index` is `lead_time_s` after the observation, beyond
    /// the horizon `horizon_s`.
    BeyondHorizon {
        index: usize,
        lead_time_s: f64,
        horizon_s: f64,
    },
    /// The timed path, continued to the horizon `horizon_s`, is
    /// `distance_m` from the motion's extrapolation there, more than
    /// `allowed_m` = r₀ + σ·T_h (a path whose points agree can still turn
    /// away after its last one).
    AtHorizon {
        horizon_s: f64,
        distance_m: f64,
        allowed_m: f64,
    },
}

impl TrackDisagreement {
    /// The path point concerned; None for the path as a whole.
    pub fn index(&self) -> Option<usize> {
        match *self {
            TrackDisagreement::Unreachable { index, .. }
            | TrackDisagreement::BeforeObservation { index, .. }
            | TrackDisagreement::DuplicateTime { index, .. }
            | TrackDisagreement::OutOfOrder { index, .. }
            | TrackDisagreement::BeyondHorizon { index, .. } => Some(index),
            TrackDisagreement::AtHorizon { .. } => None,
        }
    }

    pub fn kind(&self) -> DataIssueKind {
        match self {
            TrackDisagreement::Unreachable { .. } | TrackDisagreement::AtHorizon { .. } => {
                DataIssueKind::PathUnreachable
            }
            TrackDisagreement::BeforeObservation { .. } => DataIssueKind::PathBeforeObservation,
            TrackDisagreement::DuplicateTime { .. } => DataIssueKind::PathDuplicateTime,
            TrackDisagreement::OutOfOrder { .. } => DataIssueKind::PathOutOfOrder,
            TrackDisagreement::BeyondHorizon { .. } => DataIssueKind::PathBeyondHorizon,
        }
    }

    /// The disagreement in words, with its numbers.
    pub fn description(&self) -> String {
        match *self {
            TrackDisagreement::Unreachable {
                index,
                lead_time_s,
                distance_m,
                allowed_m,
            } => format!(
                "path point {index} is {distance_m:.0} m from where the motion puts the vortex \
                 {lead_time_s:.0} s after the observation, more than the {allowed_m:.0} m \
                 (r₀ + σ·τ) the motion can be off"
            ),
            TrackDisagreement::BeforeObservation { index, lead_time_s } => {
                if lead_time_s == 0.0 {
                    format!("path point {index} is at the observation time")
                } else {
                    format!(
                        "path point {index} is {:.0} s before the observation",
                        -lead_time_s
                    )
                }
            }
            TrackDisagreement::DuplicateTime { index, earlier } => {
                format!("path point {index} has the same time as path point {earlier}")
            }
            TrackDisagreement::OutOfOrder { index, earlier } => format!(
                "path point {index} is earlier than path point {earlier} before it (out of time order)"
            ),
            TrackDisagreement::BeyondHorizon {
                index,
                lead_time_s,
                horizon_s,
            } => format!(
                "path point {index} is {lead_time_s:.0} s after the observation, beyond the \
                 {horizon_s:.0} s horizon"
            ),
            TrackDisagreement::AtHorizon {
                horizon_s,
                distance_m,
                allowed_m,
            } => format!(
                "the path continued to the {horizon_s:.0} s horizon is {distance_m:.0} m from \
                 where the motion puts the vortex then, more than the {allowed_m:.0} m \
                 (r₀ + σ·T_h) the motion can be off"
            ),
        }
    }

    /// The disagreement as a data issue of the decisions it concerns.
    pub fn issue(&self) -> DataIssue {
        DataIssue {
            kind: self.kind(),
            pointer: Some(match self.index() {
                Some(i) => format!("/path/{i}"),
                None => "/path".into(),
            }),
            description: self.description(),
        }
    }
}

/// A path point whose time is not usable, as a fixed disc of the corridor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointDisc {
    /// The path point.
    pub index: usize,
    pub centre: LatLon,
    /// r(τ) with τ clamped to [0, T_h], m.
    pub radius_m: f64,
    /// Whether the timed path follows the point too (a point beyond the
    /// horizon in time order is both).
    pub in_timed_path: bool,
}

/// What a track's corridor is the union of.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackParts {
    /// Timed predictions of the centre in the local plane about the
    /// observed centre, each a corridor of `operations.md` §2.2.
    pub paths: Vec<PredictedPath>,
    /// Points whose time is not usable, each a disc for the whole horizon.
    pub discs: Vec<PointDisc>,
    pub disagreements: Vec<TrackDisagreement>,
}

impl TrackParts {
    /// The parts of `track` (validated) in `frame` (about its centre), for
    /// the corridor `corridor`. Without `rule` (a record written before the
    /// rule: `track_parts_rule` of the decision configuration) nothing is
    /// checked: the one timed path, as such records were decided.
    pub fn of(track: &VortexTrack, frame: &LocalFrame, corridor: &Corridor, rule: bool) -> Self {
        let taus = lead_times(track);
        let usable = usable(&taus);
        let disagreements = if rule {
            disagreements(track, frame, corridor, &taus)
        } else {
            Vec::new()
        };
        let timed = timed_path(track, frame);
        if disagreements.is_empty() {
            return TrackParts {
                paths: vec![timed],
                discs: Vec::new(),
                disagreements,
            };
        }
        let mut paths = vec![motion_path(track)];
        if usable.contains(&true) {
            paths.push(timed);
        }
        let horizon = corridor.horizon_s;
        let discs = track
            .path
            .iter()
            .enumerate()
            .filter(|&(i, _)| !usable[i] || taus[i] > horizon)
            .map(|(i, p)| PointDisc {
                index: i,
                centre: LatLon {
                    lat_deg: p.lat_deg,
                    lon_deg: p.lon_deg,
                },
                radius_m: corridor.radius(taus[i].clamp(0.0, horizon)),
                in_timed_path: usable[i],
            })
            .collect();
        TrackParts {
            paths,
            discs,
            disagreements,
        }
    }

    /// Whether the parts agree (the corridor is then the one timed path).
    pub fn agree(&self) -> bool {
        self.disagreements.is_empty()
    }

    /// The disagreements as data issues.
    pub fn issues(&self) -> Vec<DataIssue> {
        self.disagreements
            .iter()
            .map(TrackDisagreement::issue)
            .collect()
    }

    /// What the corridor follows, in words, for a track of `points` path points.
    pub fn describe(&self, points: usize) -> String {
        let timed = points - self.discs.iter().filter(|d| !d.in_timed_path).count();
        match (points, self.agree()) {
            (0, _) => "straight extrapolation of the motion".into(),
            (n, true) => format!("{n} predicted points"),
            (n, false) => format!(
                "the track's parts disagree: the union of the motion's straight extrapolation, \
                 the timed path through {timed} of the {n} predicted points and {} of them as \
                 fixed discs",
                self.discs.len()
            ),
        }
    }

    /// When `section` ([lon, lat] positions) is inside the union corridor:
    /// [`passage`] on each timed path in `frame` (about the observed
    /// centre), [`disc_passage`] on each disc in the disc's own plane, and
    /// their [`union`].
    pub fn passage(
        &self,
        corridor: &Corridor,
        frame: &LocalFrame,
        section: &[[f64; 2]],
    ) -> Option<Passage> {
        let polyline = frame.project_lon_lat(section);
        let timed = self.paths.iter().map(|p| passage(p, corridor, &polyline));
        self.discs
            .iter()
            .map(|d| {
                let local = LocalFrame::new(d.centre).project_lon_lat(section);
                disc_passage(corridor.horizon_s, d.radius_m, &local)
            })
            .chain(timed)
            .fold(None, union)
    }

    /// The closest approach to `section` if it comes inside the union of
    /// the parts, each widened by `widen_m` ([`reach`] on the timed paths).
    pub fn reach(
        &self,
        corridor: &Corridor,
        widen_m: f64,
        frame: &LocalFrame,
        section: &[[f64; 2]],
    ) -> Option<f64> {
        let polyline = frame.project_lon_lat(section);
        let wider = Corridor {
            position_uncertainty_m: corridor.position_uncertainty_m + widen_m,
            ..*corridor
        };
        let timed = self.paths.iter().map(|p| reach(p, &wider, &polyline));
        self.discs
            .iter()
            .map(|d| {
                let local = LocalFrame::new(d.centre).project_lon_lat(section);
                disc_passage(corridor.horizon_s, d.radius_m + widen_m, &local).map(|p| p.closest_m)
            })
            .chain(timed)
            .fold(None, |a, b| match (a, b) {
                (Some(a), Some(b)) => Some(f64::min(a, b)),
                (a, b) => a.or(b),
            })
    }
}

/// τ of each path point, s after the observation.
fn lead_times(track: &VortexTrack) -> Vec<f64> {
    track
        .path
        .iter()
        .map(|p| (p.at - track.observed_at).as_seconds_f64())
        .collect()
}

/// Whether each point can be followed as a function of time: after the
/// observation and later than every point before it.
fn usable(taus: &[f64]) -> Vec<bool> {
    let mut latest = 0.0_f64;
    taus.iter()
        .map(|&tau| {
            let ok = tau > latest;
            latest = latest.max(tau);
            ok
        })
        .collect()
}

/// The motion's straight extrapolation from the observed centre.
pub fn motion_path(track: &VortexTrack) -> PredictedPath {
    PredictedPath::straight(
        Enu::default(),
        track.motion.speed_ms,
        track.motion.heading_deg.to_radians(),
    )
}

/// The track's timed path in `frame` (about its centre): through the
/// observed centre and the path points usable as a function of time (the
/// motion's extrapolation without any), continued beyond the last point
/// with the last segment's velocity (the motion's after a single point).
pub fn timed_path(track: &VortexTrack, frame: &LocalFrame) -> PredictedPath {
    let taus = lead_times(track);
    let usable = usable(&taus);
    if !usable.contains(&true) {
        return motion_path(track);
    }
    let mut points = vec![(0.0, Enu::default())];
    points.extend(
        track
            .path
            .iter()
            .zip(&taus)
            .zip(&usable)
            .filter(|&(_, &ok)| ok)
            .map(|((p, &tau), _)| {
                let at = LatLon {
                    lat_deg: p.lat_deg,
                    lon_deg: p.lon_deg,
                };
                (tau, frame.project(at))
            }),
    );
    let (speed, heading) = (track.motion.speed_ms, track.motion.heading_deg.to_radians());
    PredictedPath::through(
        points,
        Enu::new(speed * heading.sin(), speed * heading.cos()),
    )
}

/// Every disagreement of the track's path with its motion and with itself,
/// in path order.
fn disagreements(
    track: &VortexTrack,
    frame: &LocalFrame,
    corridor: &Corridor,
    taus: &[f64],
) -> Vec<TrackDisagreement> {
    let motion = motion_path(track);
    let horizon = corridor.horizon_s;
    let mut found = Vec::new();
    let mut latest: Option<usize> = None;
    for (index, (p, &tau)) in track.path.iter().zip(taus).enumerate() {
        let earlier = taus[..index].iter().position(|&t| t == tau);
        if tau <= 0.0 {
            found.push(TrackDisagreement::BeforeObservation {
                index,
                lead_time_s: tau,
            });
        } else if let Some(earlier) = earlier {
            found.push(TrackDisagreement::DuplicateTime { index, earlier });
        } else if let Some(l) = latest.filter(|&l| taus[l] > tau) {
            found.push(TrackDisagreement::OutOfOrder { index, earlier: l });
        }
        if tau > horizon {
            found.push(TrackDisagreement::BeyondHorizon {
                index,
                lead_time_s: tau,
                horizon_s: horizon,
            });
        } else if tau > 0.0 {
            let at = frame.project(LatLon {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
            });
            let distance_m = at.dist(motion.at(tau));
            let allowed_m = corridor.position_uncertainty_m + corridor.uncertainty_growth_ms * tau;
            if distance_m > allowed_m {
                found.push(TrackDisagreement::Unreachable {
                    index,
                    lead_time_s: tau,
                    distance_m,
                    allowed_m,
                });
            }
        }
        if latest.is_none_or(|l| tau > taus[l]) {
            latest = Some(index);
        }
    }
    if !track.path.is_empty() {
        let distance_m = timed_path(track, frame)
            .at(horizon)
            .dist(motion.at(horizon));
        let allowed_m = corridor.position_uncertainty_m + corridor.uncertainty_growth_ms * horizon;
        if distance_m > allowed_m {
            found.push(TrackDisagreement::AtHorizon {
                horizon_s: horizon,
                distance_m,
                allowed_m,
            });
        }
    }
    found
}

#[cfg(test)]
mod tests;
