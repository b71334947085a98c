//! Named problems with the data a decision rests on (`operations.md` §5),
//! and the safety rule that applies to them: missing, stale, lost or
//! inconsistent data never yields CONTINUE.
//!
//! A [`DataIssue`] is a kind, the input it concerns (a JSON pointer into
//! the track) and a description in words. Every decision resting on data
//! with issues carries them (`data_issues` of the section assessment, kept
//! in the decision record) and names them among its reasons; a CONTINUE
//! becomes STOP ([`apply_safety_rule`]).

use crate::ops::evaluate::{Recommendation, SectionEvaluation};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// What is wrong with the data, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DataIssueKind {
    /// A path point the stated motion cannot reach within the corridor's
    /// position uncertainty r₀ + σ·τ (`operations.md` §2.2).
    PathUnreachable,
    /// A path point at or before the observation time.
    PathBeforeObservation,
    /// A path point at the same time as an earlier one.
    PathDuplicateTime,
    /// A path point earlier than a point listed before it.
    PathOutOfOrder,
    /// A path point after the prediction horizon T_h.
    PathBeyondHorizon,
    /// The track gives no motion (`motion_unknown_up_to_ms`): the corridor
    /// covers every motion up to that speed.
    MotionUnknown,
}

impl DataIssueKind {
    /// The words a reason starts with for issues of this kind.
    pub fn heading(self) -> &'static str {
        match self {
            DataIssueKind::PathUnreachable
            | DataIssueKind::PathBeforeObservation
            | DataIssueKind::PathDuplicateTime
            | DataIssueKind::PathOutOfOrder
            | DataIssueKind::PathBeyondHorizon => "track parts disagree",
            DataIssueKind::MotionUnknown => "motion unknown",
        }
    }
}

/// One named problem with the data a decision rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DataIssue {
    pub kind: DataIssueKind,
    /// The input concerned, as a JSON pointer into the track (`/path/2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pointer: Option<String>,
    /// What is wrong, in words, with the numbers it rests on.
    pub description: String,
}

/// The reasons naming `issues`: one per heading, "track parts disagree:
/// <description>; <description>", in the order the headings first occur.
pub fn reasons(issues: &[DataIssue]) -> Vec<String> {
    let mut headings: Vec<&str> = Vec::new();
    for issue in issues {
        if !headings.contains(&issue.kind.heading()) {
            headings.push(issue.kind.heading());
        }
    }
    headings
        .into_iter()
        .map(|heading| {
            let described: Vec<&str> = issues
                .iter()
                .filter(|i| i.kind.heading() == heading)
                .map(|i| i.description.as_str())
                .collect();
            format!("{heading}: {}", described.join("; "))
        })
        .collect()
}

/// The safety rule of `operations.md` §5 for a section evaluated on data
/// with `issues` (nothing changes without any): the issues are named first
/// among the reasons, and a CONTINUE becomes STOP; RESTRICT and STOP stay
/// as evaluated, they already restrict.
///
/// A section entirely in tunnel (`sheltered`) keeps CONTINUE: its shelter
/// does not depend on where the vortex is, how strong it is or when it
/// comes, which is all that inconsistent track data can be wrong about
/// (the same rule keeps a tunnel CONTINUE when a track has no V_max).
pub fn apply_safety_rule(
    evaluation: &mut SectionEvaluation,
    issues: &[DataIssue],
    sheltered: bool,
) {
    if issues.is_empty() {
        return;
    }
    let mut reasons = self::reasons(issues);
    if evaluation.recommendation == Recommendation::Continue {
        if sheltered {
            reasons.push(
                "CONTINUE kept: a section entirely in tunnel is sheltered wherever the vortex goes"
                    .into(),
            );
        } else {
            evaluation.recommendation = Recommendation::Stop;
            reasons.push(
                "CONTINUE became STOP: inconsistent track data never yields CONTINUE (operations.md §5)"
                    .into(),
            );
        }
    }
    reasons.append(&mut evaluation.reasons);
    evaluation.reasons = reasons;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn issue(kind: DataIssueKind, description: &str) -> DataIssue {
        DataIssue {
            kind,
            pointer: Some("/path/0".into()),
            description: description.into(),
        }
    }

    fn evaluation(recommendation: Recommendation) -> SectionEvaluation {
        SectionEvaluation {
            recommendation,
            governing_rolling_stock: Some("car".into()),
            standing_safe: true,
            reasons: vec!["as evaluated".into()],
            rolling_stock: Vec::new(),
        }
    }

    #[test]
    fn issues_are_named_under_one_heading() {
        let issues = [
            issue(DataIssueKind::PathBeyondHorizon, "a"),
            issue(DataIssueKind::PathUnreachable, "b"),
        ];
        assert_eq!(reasons(&issues), vec!["track parts disagree: a; b"]);
        assert!(reasons(&[]).is_empty());
    }

    /// CONTINUE becomes STOP, RESTRICT and STOP stay, a tunnel keeps
    /// CONTINUE; every one names the issue first.
    #[test]
    fn the_safety_rule() {
        let issues = [issue(DataIssueKind::PathOutOfOrder, "late")];
        let restrict = Recommendation::Restrict { speed_kmh: 45.0 };
        for (before, sheltered, after) in [
            (Recommendation::Continue, false, Recommendation::Stop),
            (Recommendation::Continue, true, Recommendation::Continue),
            (restrict, false, restrict),
            (Recommendation::Stop, false, Recommendation::Stop),
        ] {
            let mut e = evaluation(before);
            apply_safety_rule(&mut e, &issues, sheltered);
            assert_eq!(e.recommendation, after, "{before:?} sheltered {sheltered}");
            assert_eq!(e.reasons[0], "track parts disagree: late");
            assert_eq!(e.reasons.last().unwrap(), "as evaluated");
        }
        let mut e = evaluation(Recommendation::Continue);
        apply_safety_rule(&mut e, &[], false);
        assert_eq!(
            e,
            evaluation(Recommendation::Continue),
            "no issue, no change"
        );
    }
}
