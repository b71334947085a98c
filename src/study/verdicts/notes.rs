//! The facts of the data that bear on a verdict: wheel lift (D_max
//! saturated), failed simulations by kind, when run-aways happen, where a
//! curve has no D, and the RTRI equation's margin over the dynamics.

use crate::physics::simulation::{SETTLE_HOLD_S, SETTLE_RAMP_S};
use crate::study::grid::Parameter;
use crate::study::row::Row;
use crate::study::verdicts::data::{CurveData, FigureData, MODEL_NAMES, StudyData};

/// Notes on the data of a figure: lift-off (D_max saturated at 1) and
/// failed simulations, grouped by reason.
pub fn data_notes(rows: &[&Row]) -> Vec<String> {
    let mut notes = Vec::new();
    let lifted = rows.iter().filter(|r| r.lifted()).count();
    if lifted > 0 {
        notes.push(format!(
            "{lifted} of {} simulations lifted a wheel: D_max = 1 there (saturated), so D_max \
             cannot rise further and DAF = 1/D_S understates the amplification",
            rows.len()
        ));
    }
    let mut failures: Vec<(FailureKind, usize)> = Vec::new();
    for r in rows.iter().filter(|r| !r.is_ok()) {
        let kind = FailureKind::of(r.status.as_str());
        match failures.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => failures.push((kind, 1)),
        }
    }
    for (kind, n) in failures {
        notes.push(format!(
            "{n} of {} simulations gave no D: {}",
            rows.len(),
            kind.describe()
        ));
    }
    notes.extend(runaway_timing(rows));
    notes
}

/// When the run-aways happen in their runs: the simulated time from the
/// start of the run, τ = settle + t + X₀/V_r (t from the pass's closest
/// approach; the pass starts at −X₀/V_r). A narrow range of τ over
/// encounters whose closest approach falls at different τ points at the
/// vehicle model diverging by itself, not at the vortex.
fn runaway_timing(rows: &[&Row]) -> Option<String> {
    let settle = SETTLE_RAMP_S + SETTLE_HOLD_S;
    let taus: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| FailureKind::of(r.status.as_str()) == FailureKind::Runaway)
        .filter_map(|r| {
            let t: f64 = r
                .status
                .as_str()
                .split("runaway at t = ")
                .nth(1)?
                .split(' ')
                .next()?
                .parse()
                .ok()?;
            let start = r.window_x0_m? / r.relative_speed_ms?;
            Some((settle + start + t, settle + start))
        })
        .collect();
    let lo = taus.iter().map(|t| t.0).reduce(f64::min)?;
    let hi = taus.iter().map(|t| t.0).reduce(f64::max)?;
    let (a_lo, a_hi) = taus
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), t| {
            (l.min(t.1), h.max(t.1))
        });
    Some(format!(
        "the {} run-aways happen {lo:.1}–{hi:.1} s of simulated time after the start of their \
         runs (settle included), while their closest approaches fall {a_lo:.1}–{a_hi:.1} s after it",
        taus.len()
    ))
}

/// What kind of failure a row's status message names, for grouping
/// (a message carries numbers: time, value).
#[derive(Debug, Clone, PartialEq)]
enum FailureKind {
    /// The 42-DOF model ran away (`runaway` in the message).
    Runaway,
    /// The run exceeds the simulation's limits (`at most` in the message).
    Limit,
    /// Any other message, as it is.
    Other(String),
}

impl FailureKind {
    fn of(status: &str) -> FailureKind {
        if status.contains("runaway") {
            FailureKind::Runaway
        } else if status.contains("at most") {
            FailureKind::Limit
        } else {
            FailureKind::Other(status.to_string())
        }
    }

    /// The kind in words, without the numbers of its messages.
    fn describe(&self) -> String {
        match self {
            FailureKind::Runaway => {
                "the 42-DOF model ran away: a body rotation exceeded the model's range of 0.6 rad \
                 (the car overturned or the integration diverged; the simulation gives no D for it)"
                    .into()
            }
            FailureKind::Limit => {
                "the run exceeds the simulation's limit on simulated time or steps (long windows \
                 of a slow encounter)"
                    .into()
            }
            FailureKind::Other(message) => message.clone(),
        }
    }
}

/// The notes of a figure: [`data_notes`], then per curve where it has no D.
fn figure_notes(f: &FigureData) -> Vec<String> {
    let mut notes = data_notes(&f.rows().collect::<Vec<_>>());
    for c in &f.curves {
        let missing: Vec<String> = c
            .rows
            .iter()
            .filter(|r| r.d_max.is_none())
            .map(|r| {
                if c.varied == Parameter::Model {
                    MODEL_NAMES[crate::study::grid::model_index(r.model)].to_string()
                } else {
                    format!("{}", r.point().get(c.varied))
                }
            })
            .collect();
        if !missing.is_empty() {
            notes.push(format!(
                "{}: no D at {} = {} (checks of this curve use the other {} points)",
                c.label,
                c.varied.label(),
                missing.join(", "),
                c.rows.len() - missing.len()
            ));
        }
    }
    notes
}

/// The notes of figure `id` of the study; none for a missing figure.
pub fn study_notes(d: &StudyData, id: &str) -> Vec<String> {
    d.figure(id).map(figure_notes).unwrap_or_default()
}

/// Why D_HBN does or does not cover D_max: the RTRI equation's margin over
/// the steady dynamic response, D_HBN/D_S, against the amplification DAF.
pub(super) fn margin_notes(c: &CurveData) -> Vec<String> {
    c.rows
        .iter()
        .filter_map(|r| {
            let (m, s, h, daf) = (r.d_max?, r.d_s?, r.d_hbn?, r.daf?);
            (h <= m).then(|| {
                format!(
                    "at {} km/h the RTRI equation's margin over the steady dynamic response, \
                     D_HBN/D_S = {h:.3}/{s:.3} = {:.3}, is smaller than the vortex's \
                     amplification DAF = {daf:.3}{}",
                    r.train_speed_kmh,
                    h / s,
                    if r.lifted() {
                        " (D_max = 1: a wheel lifts, so the true amplification is larger still)"
                    } else {
                        ""
                    }
                )
            })
        })
        .collect()
}
