//! The decision record (`operations.md` §6): what the audit chain stores of
//! every decision, as one type.
//!
//! A record is a shared envelope (identity, subject, verdict, window,
//! amended decision, model versions, author, request id) and a body per
//! kind: a quasi-static **recommendation** with its inputs and assessment,
//! an **escalation** of the dynamic check amending a recommendation, a
//! **lost-vortex** decision of the service's watch (`operations.md` §4),
//! or a dispatcher's **release** of a decision.
//!
//! A lost-vortex decision is indexed as a recommendation
//! ([`DecisionKind::Recommendation`]: status, supersession and release
//! treat it as one) while its body says `lost_vortex`. Its window starts
//! when the loss was found and has no end (`window_end` null): it lasts
//! until a newer scan of the vortex supersedes it or a dispatcher releases
//! it. The constructors here are the
//! only place records are built; serde writes and reads them, and the chain
//! hashes their RFC 8785 canonical JSON ([`DecisionRecord::canonical`]).
//!
//! The JSON form is fixed by the records already stored: every field name
//! and every `null` is part of what the chain hashes, and
//! `tests/decision_record_golden.rs` holds the canonical bytes of each kind
//! as the service wrote them before this type existed.

use crate::access::Role;
use crate::audit::radar_source::RadarSource;
use crate::ids::{LineId, RadarId, RollingStockId, SectionId, VortexId};
use crate::ops::assess::{CorridorReport, DataVersion, SectionAssessment};
use crate::ops::config::DecisionConfig;
use crate::ops::dynamic::SectionCheck;
use crate::ops::evaluate::Recommendation;
use crate::ops::lost::LostSection;
pub use crate::ops::status::DecisionKind;
use crate::ops::track::VortexTrack;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use time::OffsetDateTime;
use uuid::Uuid;

/// One decision as the audit chain keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionRecord {
    pub id: Uuid,
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    /// The section and track the decision is about.
    #[serde(flatten)]
    pub subject: Subject,
    /// What it says: a recommendation, or a release.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// When it applies (a release has no window of its own).
    #[serde(with = "time::serde::rfc3339::option")]
    pub window_start: Option<OffsetDateTime>,
    #[serde(with = "time::serde::rfc3339::option")]
    pub window_end: Option<OffsetDateTime>,
    /// The decision an escalation amends or a release ends.
    pub amends: Option<Uuid>,
    pub model: ModelVersions,
    /// Who made it.
    pub actor: Author,
    /// The HTTP request id of the submission it came from.
    pub request_id: Option<String>,
    #[serde(flatten)]
    pub body: RecordBody,
}

/// The section and vortex scan a decision is about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Subject {
    pub section_id: Option<SectionId>,
    pub line_id: Option<LineId>,
    pub radar_id: Option<RadarId>,
    pub vortex_id: Option<VortexId>,
    #[serde(with = "time::serde::rfc3339::option")]
    pub observed_at: Option<OffsetDateTime>,
}

/// What a decision says; stored as `recommendation` (STOP, RESTRICT,
/// CONTINUE or RELEASE) and `speed_kmh` (null unless RESTRICT).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(into = "StatedVerdict", try_from = "StatedVerdict")]
pub enum Verdict {
    Recommends(Recommendation),
    Releases,
}

/// The name a record gives its verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum VerdictName {
    Stop,
    Restrict,
    Continue,
    Release,
}

impl VerdictName {
    pub const ALL: [VerdictName; 4] = [
        VerdictName::Stop,
        VerdictName::Restrict,
        VerdictName::Continue,
        VerdictName::Release,
    ];

    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            VerdictName::Stop => "STOP",
            VerdictName::Restrict => "RESTRICT",
            VerdictName::Continue => "CONTINUE",
            VerdictName::Release => "RELEASE",
        }
    }

    /// The verdict a stored name denotes.
    pub fn parse(s: &str) -> Option<VerdictName> {
        VerdictName::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

/// The two stored fields of a verdict.
#[derive(Serialize, Deserialize)]
struct StatedVerdict {
    recommendation: VerdictName,
    speed_kmh: Option<f64>,
}

impl From<Verdict> for StatedVerdict {
    fn from(v: Verdict) -> Self {
        StatedVerdict {
            recommendation: v.name(),
            speed_kmh: v.speed_kmh(),
        }
    }
}

impl TryFrom<StatedVerdict> for Verdict {
    type Error = String;

    fn try_from(s: StatedVerdict) -> Result<Self, String> {
        match (s.recommendation, s.speed_kmh) {
            (VerdictName::Stop, None) => Ok(Verdict::Recommends(Recommendation::Stop)),
            (VerdictName::Continue, None) => Ok(Verdict::Recommends(Recommendation::Continue)),
            (VerdictName::Release, None) => Ok(Verdict::Releases),
            (VerdictName::Restrict, Some(speed_kmh)) => {
                Ok(Verdict::Recommends(Recommendation::Restrict { speed_kmh }))
            }
            (VerdictName::Restrict, None) => Err("RESTRICT without speed_kmh".into()),
            (name, Some(_)) => Err(format!("{} with a speed_kmh", name.as_str())),
        }
    }
}

impl Verdict {
    pub fn name(self) -> VerdictName {
        match self {
            Verdict::Recommends(Recommendation::Stop) => VerdictName::Stop,
            Verdict::Recommends(Recommendation::Restrict { .. }) => VerdictName::Restrict,
            Verdict::Recommends(Recommendation::Continue) => VerdictName::Continue,
            Verdict::Releases => VerdictName::Release,
        }
    }

    pub fn speed_kmh(self) -> Option<f64> {
        match self {
            Verdict::Recommends(r) => r.speed_kmh(),
            Verdict::Releases => None,
        }
    }

    /// The recommendation, for a recommendation or an escalation.
    pub fn recommendation(self) -> Option<Recommendation> {
        match self {
            Verdict::Recommends(r) => Some(r),
            Verdict::Releases => None,
        }
    }
}

/// The model and software versions every record carries.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ModelVersions {
    pub physics: String,
    pub criterion: String,
    pub software: String,
}

impl ModelVersions {
    /// The versions of this build.
    pub fn current() -> Self {
        ModelVersions {
            physics: crate::physics::MODEL_VERSION.into(),
            criterion: crate::physics::rtri::MODEL_NAME.into(),
            software: concat!("tornado-guard ", env!("CARGO_PKG_VERSION")).into(),
        }
    }
}

/// Who made a decision: a token's holder, the dynamic check acting on
/// behalf of the author of the decision it amends, the lost-vortex
/// watch of a service instance (the id it logs when it starts), or its
/// radar spool.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Author {
    Token {
        token_id: Uuid,
        role: Role,
    },
    DynamicCheck {
        dynamic_check: Uuid,
        on_behalf_of: Box<Author>,
    },
    LostVortexWatch {
        lost_vortex_watch: Uuid,
    },
    /// The radar spool of a service instance (`serve --radar-spool`, the id
    /// it logs when it starts): a product a radar feed wrote to the spool
    /// directory.
    RadarSpool {
        radar_spool: Uuid,
    },
}

/// What a decision of each kind keeps beyond the envelope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RecordBody {
    /// The quasi-static recommendation for a section from a vortex track.
    Recommendation {
        inputs: DecisionInputs,
        assessment: QuasiStaticAssessment,
    },
    /// A more restrictive amendment from the dynamic check.
    Escalation {
        /// The chain hash of the decision it amends.
        amended_decision_hash: String,
        dynamic_check_id: Uuid,
        /// The amended decision's inputs.
        inputs: DecisionInputs,
        assessment: DynamicAssessment,
    },
    /// The least restriction a lost vortex leaves on a section (§4).
    LostVortex {
        /// The last scan's track, hash and configuration; the section's line.
        inputs: DecisionInputs,
        lost: LostInputs,
        assessment: LostSection,
    },
    /// A dispatcher's manual release of a decision.
    Release {
        reason: String,
        /// The chain hash of the decision it ends.
        released_decision_hash: String,
    },
}

/// Everything a recommendation was computed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionInputs {
    /// The track as received, times in UTC.
    pub track: VortexTrack,
    /// SHA-256 of the track's canonical JSON.
    pub track_hash: String,
    pub line: DataVersion,
    pub rolling_stock: Vec<DataVersion>,
    pub config: DecisionConfig,
    /// The radar product the track was mapped from; absent for a track
    /// submitted as JSON (and in every record stored before products were).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radar: Option<RadarSource>,
}

/// What a lost-vortex decision was computed from beyond its track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LostInputs {
    /// The time the corridor was grown to (found + one watch period).
    #[serde(with = "time::serde::rfc3339")]
    pub grown_to: OffsetDateTime,
    /// The last scan's decision for the section whose restriction stands
    /// (None: that scan had no decision there).
    pub kept: Option<KeptDecision>,
}

/// The decision of the last scan a lost-vortex decision keeps in force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeptDecision {
    pub decision_id: Uuid,
    /// Its chain hash.
    pub decision_hash: String,
    pub recommendation: Recommendation,
}

/// What every lost-vortex decision of one loss shares.
pub struct LostContext<'a> {
    pub track: &'a VortexTrack,
    pub track_hash: &'a str,
    pub config: &'a DecisionConfig,
    /// The watch that found the loss.
    pub watch: Uuid,
    /// When it found it: the decision's creation and window start.
    pub at: OffsetDateTime,
}

/// A recommendation's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuasiStaticAssessment {
    /// V_d, None when the track has no V_max.
    pub design_wind_speed_ms: Option<f64>,
    pub corridor: CorridorReport,
    pub section: SectionAssessment,
}

/// An escalation's results: the amended section assessment and the check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicAssessment {
    pub section: SectionAssessment,
    pub dynamic: SectionCheck,
}

/// What every recommendation of one track shares.
pub struct TrackContext<'a> {
    pub track: &'a VortexTrack,
    pub track_hash: &'a str,
    pub design_wind_speed_ms: Option<f64>,
    pub corridor: &'a CorridorReport,
    pub config: &'a DecisionConfig,
    pub author: &'a Author,
    pub request_id: Option<&'a str>,
    pub at: OffsetDateTime,
    /// The radar product the track was mapped from, if it was.
    pub radar: Option<&'a RadarSource>,
}

/// Why a stored record cannot be read as a [`DecisionRecord`].
#[derive(Debug, thiserror::Error)]
#[error("decision record: {0}")]
pub struct RecordError(pub String);

impl DecisionRecord {
    /// The recommendation for one assessed section of a track.
    pub fn recommendation(id: Uuid, section: &SectionAssessment, ctx: &TrackContext<'_>) -> Self {
        let track = ctx.track;
        DecisionRecord {
            id,
            created_at: ctx.at,
            subject: Subject {
                section_id: Some(SectionId::from(section.section_id.as_str())),
                line_id: Some(LineId::from(section.line.id.as_str())),
                radar_id: Some(track.radar_id.clone()),
                vortex_id: Some(track.vortex_id.clone()),
                observed_at: Some(track.observed_at),
            },
            verdict: Verdict::Recommends(section.evaluation.recommendation),
            window_start: Some(section.window.start),
            window_end: Some(section.window.end),
            amends: None,
            model: ModelVersions::current(),
            actor: ctx.author.clone(),
            request_id: ctx.request_id.map(str::to_string),
            body: RecordBody::Recommendation {
                inputs: DecisionInputs {
                    track: track.clone(),
                    track_hash: ctx.track_hash.to_string(),
                    line: section.line.clone(),
                    rolling_stock: section.rolling_stock.clone(),
                    config: ctx.config.clone(),
                    radar: ctx.radar.cloned(),
                },
                assessment: QuasiStaticAssessment {
                    design_wind_speed_ms: ctx.design_wind_speed_ms,
                    corridor: ctx.corridor.clone(),
                    section: section.clone(),
                },
            },
        }
    }

    /// The escalation of `amended` (a recommendation stored with chain hash
    /// `amended_hash`) by the dynamic check `check_id`: the amended
    /// decision's subject, window, inputs and request, the dynamic result,
    /// and a link to what it amends. None when `amended` is not a
    /// recommendation.
    pub fn escalation(
        id: Uuid,
        amended: &DecisionRecord,
        amended_hash: &str,
        check_id: Uuid,
        check: &SectionCheck,
        at: OffsetDateTime,
    ) -> Option<Self> {
        let RecordBody::Recommendation { inputs, assessment } = &amended.body else {
            return None;
        };
        Some(DecisionRecord {
            id,
            created_at: at,
            subject: amended.subject.clone(),
            verdict: Verdict::Recommends(check.recommendation),
            window_start: amended.window_start,
            window_end: amended.window_end,
            amends: Some(amended.id),
            model: ModelVersions::current(),
            actor: Author::DynamicCheck {
                dynamic_check: check_id,
                on_behalf_of: Box::new(amended.actor.clone()),
            },
            request_id: amended.request_id.clone(),
            body: RecordBody::Escalation {
                amended_decision_hash: amended_hash.to_string(),
                dynamic_check_id: check_id,
                inputs: inputs.clone(),
                assessment: DynamicAssessment {
                    section: assessment.section.clone(),
                    dynamic: check.clone(),
                },
            },
        })
    }

    /// The lost-vortex decision for one section (of line version `line`)
    /// of the loss `ctx`: verdict and reasons from `assessment`, window
    /// open from `ctx.at`.
    pub fn lost_vortex(
        id: Uuid,
        line: &DataVersion,
        rolling_stock: Vec<DataVersion>,
        lost: LostInputs,
        assessment: LostSection,
        ctx: &LostContext<'_>,
    ) -> Self {
        let track = ctx.track;
        DecisionRecord {
            id,
            created_at: ctx.at,
            subject: Subject {
                section_id: Some(SectionId::from(assessment.section_id.as_str())),
                line_id: Some(LineId::from(line.id.as_str())),
                radar_id: Some(track.radar_id.clone()),
                vortex_id: Some(track.vortex_id.clone()),
                observed_at: Some(track.observed_at),
            },
            verdict: Verdict::Recommends(assessment.recommendation),
            window_start: Some(ctx.at),
            window_end: None,
            amends: None,
            model: ModelVersions::current(),
            actor: Author::LostVortexWatch {
                lost_vortex_watch: ctx.watch,
            },
            request_id: None,
            body: RecordBody::LostVortex {
                inputs: DecisionInputs {
                    track: track.clone(),
                    track_hash: ctx.track_hash.to_string(),
                    line: line.clone(),
                    rolling_stock,
                    config: ctx.config.clone(),
                    radar: None,
                },
                lost,
                assessment,
            },
        }
    }

    /// The release of `released` (stored with chain hash `released_hash`).
    pub fn release(
        id: Uuid,
        released: &DecisionRecord,
        released_hash: &str,
        reason: &str,
        author: Author,
        request_id: Option<&str>,
        at: OffsetDateTime,
    ) -> Self {
        DecisionRecord {
            id,
            created_at: at,
            subject: released.subject.clone(),
            verdict: Verdict::Releases,
            window_start: None,
            window_end: None,
            amends: Some(released.id),
            model: ModelVersions::current(),
            actor: author,
            request_id: request_id.map(str::to_string),
            body: RecordBody::Release {
                reason: reason.to_string(),
                released_decision_hash: released_hash.to_string(),
            },
        }
    }

    pub fn kind(&self) -> DecisionKind {
        match self.body {
            RecordBody::Recommendation { .. } | RecordBody::LostVortex { .. } => {
                DecisionKind::Recommendation
            }
            RecordBody::Escalation { .. } => DecisionKind::Escalation,
            RecordBody::Release { .. } => DecisionKind::Release,
        }
    }

    /// The inputs of a recommendation, an escalation or a lost-vortex decision.
    pub fn inputs(&self) -> Option<&DecisionInputs> {
        match &self.body {
            RecordBody::Recommendation { inputs, .. }
            | RecordBody::Escalation { inputs, .. }
            | RecordBody::LostVortex { inputs, .. } => Some(inputs),
            RecordBody::Release { .. } => None,
        }
    }

    /// The section assessment a recommendation or an escalation rests on.
    pub fn section_assessment(&self) -> Option<&SectionAssessment> {
        match &self.body {
            RecordBody::Recommendation { assessment, .. } => Some(&assessment.section),
            RecordBody::Escalation { assessment, .. } => Some(&assessment.section),
            RecordBody::LostVortex { .. } | RecordBody::Release { .. } => None,
        }
    }

    /// The reasons of the recommendation in force: the dynamic check's for
    /// an escalation, the watch's for a lost vortex, the evaluation's for a
    /// recommendation.
    pub fn reasons(&self) -> &[String] {
        match &self.body {
            RecordBody::Recommendation { assessment, .. } => &assessment.section.evaluation.reasons,
            RecordBody::Escalation { assessment, .. } => &assessment.dynamic.reasons,
            RecordBody::LostVortex { assessment, .. } => &assessment.reasons,
            RecordBody::Release { .. } => &[],
        }
    }

    /// What a status shows of this recommendation or escalation besides
    /// its indexed columns; None for a release.
    pub fn status_display(&self) -> Option<StatusDisplay> {
        (self.kind() != DecisionKind::Release).then(|| StatusDisplay {
            governing_rolling_stock: self
                .section_assessment()
                .and_then(|s| s.evaluation.governing_rolling_stock.as_deref())
                .map(RollingStockId::from),
            reasons: self.reasons().to_vec(),
        })
    }

    /// The record's `assessment` as JSON (what a replay compares).
    pub fn assessment_json(&self) -> Value {
        match &self.body {
            RecordBody::Recommendation { assessment, .. } => to_value(assessment),
            RecordBody::Escalation { assessment, .. } => to_value(assessment),
            RecordBody::LostVortex { assessment, .. } => to_value(assessment),
            RecordBody::Release { .. } => Value::Null,
        }
    }

    /// The record as a JSON value.
    pub fn to_json(&self) -> Value {
        to_value(self)
    }

    /// The RFC 8785 canonical JSON the chain hashes.
    pub fn canonical(&self) -> String {
        crate::canonical::canonical_value(&self.to_json())
    }

    /// Read a stored record. It must be exactly what this type writes: a
    /// record with a field this type does not know, or with a value it
    /// would write otherwise, is refused rather than read in part.
    pub fn from_stored(canonical: &str) -> Result<Self, RecordError> {
        let record: DecisionRecord =
            serde_json::from_str(canonical).map_err(|e| RecordError(e.to_string()))?;
        if record.canonical() != canonical {
            return Err(RecordError(
                "the stored text is not the canonical form of a decision record".into(),
            ));
        }
        Ok(record)
    }
}

/// Serialise a record part; its types serialise infallibly (string keys,
/// finite numbers from validated inputs).
fn to_value<T: Serialize>(value: &T) -> Value {
    serde_json::to_value(value).expect("decision records serialise")
}

/// What a section's status shows of a recommendation or escalation besides
/// the indexed columns of its chain entry: the governing rolling stock and
/// the reasons. The store keeps it beside the entry (`status_display`,
/// with the entry's hash) so that a status read need not parse the record
/// (docs/storage.md, "Status reads").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatusDisplay {
    pub governing_rolling_stock: Option<RollingStockId>,
    pub reasons: Vec<String>,
}

impl StatusDisplay {
    /// The stored form.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a status display serialises")
    }

    /// A stored form read back (None: not one).
    pub fn from_json(text: &str) -> Option<Self> {
        serde_json::from_str(text).ok()
    }
}
