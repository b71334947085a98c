//! A status read with everything stored, in one query (issue 20).
//!
//! The reference computation ([`crate::service::status`]) asks the store
//! about five questions per section and parses every covering record. This
//! path asks [`Store::status_rows`] once for all the sections of a line:
//! the recommendations and escalations whose window has not ended by a
//! time `from`, from the chain's own indexed columns, each with the facts
//! its status depends on — the first newer scan of its vortex, the
//! vortex's newest scan, its first release and, for an escalation, the
//! first release of the decision it amends — taken from the chain's track
//! and release entries by index, and the reasons and governing rolling
//! stock from the decision's `status_display` row. Every fact is a time, so
//! these [`StatusFacts`] decide the status at any time `at` ≥ `from` with
//! comparisons (a window starting or ending, a scan or a release taking
//! effect needs no write), and two instances on one database answer alike.
//! Until the chain grows, they stay what the store would answer: that is
//! what [`crate::service::status_cache`] keeps.
//!
//! It answers only for `as_of` = everything stored, and only when it can
//! vouch for every row: a decision without a display row carrying its
//! chain hash, or whose indexed columns lack its track identity, window or
//! recommendation, sends the read to the reference computation.
//! `tests/status_projection.rs` compares both on random histories.

use crate::audit::record::StatusDisplay;
use crate::audit::{DecisionKind, VerdictName};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::ops::evaluate::Recommendation;
use crate::ops::status::{CoveringDecision, SectionStatus, StaleTrack, governing};
use crate::service::error::ServiceError;
use crate::store::{ReleaseFact, StatusRow, Store, now_utc_millis};
use std::collections::{BTreeMap, BTreeSet};
use time::OffsetDateTime;

/// One decision's row, vouched for: its facts, and the covering decision
/// it is (neither superseded nor released: that depends on the time).
#[derive(Debug)]
struct Fact {
    row: StatusRow,
    decision: CoveringDecision,
}

/// The recommendations and escalations of some sections whose window had
/// not ended by `from`, with their facts, as the store held them when read.
#[derive(Debug)]
pub struct StatusFacts {
    from: OffsetDateTime,
    facts: Vec<Fact>,
}

impl StatusFacts {
    /// Read the facts of `sections` from `from`, in one statement; None
    /// when a row cannot be vouched for (no display row with its chain
    /// hash, or an index lacking its track identity, window or
    /// recommendation).
    pub async fn read(
        store: &dyn Store,
        sections: &[SectionId],
        from: OffsetDateTime,
    ) -> Result<Option<StatusFacts>, ServiceError> {
        let mut facts = Vec::new();
        for row in store.status_rows(sections, from).await? {
            let Some(decision) = decision_of(&row) else {
                tracing::debug!(
                    seq = row.seq,
                    "status row not vouched for: reference computation"
                );
                return Ok(None);
            };
            facts.push(Fact { row, decision });
        }
        Ok(Some(StatusFacts { from, facts }))
    }

    /// The time the facts were read from: they decide statuses at any time
    /// not before it.
    pub fn from(&self) -> OffsetDateTime {
        self.from
    }

    /// The status of each of `sections` at `at`, in the order given,
    /// without dynamic checks; None when `at` is before
    /// [`StatusFacts::from`] (a window that ended in between is not among
    /// the facts).
    pub fn statuses(
        &self,
        sections: &[SectionId],
        line_id: &LineId,
        at: OffsetDateTime,
        stale_after_s: f64,
    ) -> Option<Vec<SectionStatus>> {
        if at < self.from {
            return None;
        }
        let mut covering: BTreeMap<&str, Vec<CoveringDecision>> = BTreeMap::new();
        let mut newest: BTreeMap<(RadarId, VortexId), OffsetDateTime> = BTreeMap::new();
        for f in self.facts.iter().filter(|f| covers(&f.row, at)) {
            let c = covering_of(f, at);
            if let Some(n) = f.row.newest_scan {
                newest.insert((c.radar_id.clone(), c.vortex_id.clone()), n);
            }
            let section = f.row.index.section_id.as_ref().map_or("", |s| s.as_str());
            covering.entry(section).or_default().push(c);
        }
        let now = now_utc_millis();
        let statuses = sections.iter().map(|s| {
            let c = covering.remove(s.as_str()).unwrap_or_default();
            status_from(s, line_id, at, c, &newest, now, stale_after_s)
        });
        Some(statuses.collect())
    }
}

/// Whether the row's window covers `at`: started by then, not yet ended.
fn covers(row: &StatusRow, at: OffsetDateTime) -> bool {
    let i = &row.index;
    i.window_start.is_some_and(|s| s <= at) && i.window_end.is_none_or(|e| e > at)
}

/// The covering decision a row is, neither superseded nor released; None
/// when it lacks a fact (its section, track identity, window or
/// recommendation) or a display row with its chain hash.
fn decision_of(row: &StatusRow) -> Option<CoveringDecision> {
    let i = &row.index;
    let display = StatusDisplay::from_json(row.display.as_deref()?)?;
    i.section_id.as_ref()?;
    Some(CoveringDecision {
        decision_id: i.id,
        kind: i.kind,
        amends: i.amends,
        recommendation: recommendation(i.recommendation, i.speed_kmh)?,
        radar_id: i.radar_id.clone()?,
        vortex_id: i.vortex_id.clone()?,
        observed_at: i.observed_at?,
        window_start: i.window_start?,
        window_end: i.window_end,
        governing_rolling_stock: display.governing_rolling_stock,
        reasons: display.reasons,
        superseded: false,
        released_by: None,
    })
}

/// A section's status from its covering decisions (in chain order).
fn status_from(
    section_id: &SectionId,
    line_id: &LineId,
    at: OffsetDateTime,
    covering: Vec<CoveringDecision>,
    newest: &BTreeMap<(RadarId, VortexId), OffsetDateTime>,
    now: OffsetDateTime,
    stale_after_s: f64,
) -> SectionStatus {
    let vortices: BTreeSet<(&RadarId, &VortexId)> = covering
        .iter()
        .filter(|d| d.is_active())
        .map(|d| (&d.radar_id, &d.vortex_id))
        .collect();
    let stale_tracks = vortices
        .into_iter()
        .filter_map(|(radar_id, vortex_id)| {
            let newest_scan_at = *newest.get(&(radar_id.clone(), vortex_id.clone()))?;
            let age_s = (now - newest_scan_at).as_seconds_f64();
            (age_s > stale_after_s).then(|| StaleTrack {
                radar_id: radar_id.clone(),
                vortex_id: vortex_id.clone(),
                newest_scan_at,
                age_s,
            })
        })
        .collect();
    let gov = governing(&covering).cloned();
    SectionStatus {
        section_id: section_id.clone(),
        line_id: line_id.clone(),
        at,
        as_of: None,
        recommendation: gov.as_ref().map(|g| g.recommendation.name()),
        speed_kmh: gov.as_ref().and_then(|g| g.recommendation.speed_kmh()),
        governing: gov,
        covering,
        stale_tracks,
        dynamic_check: None,
    }
}

/// A vouched-for row as a covering decision at `at`: superseded when a
/// newer scan was observed by `at`, released by its own first release made
/// by `at` or, for an escalation, by the first release of the decision it
/// amends made by `at` and after the escalation was stored (as
/// [`crate::service::status`] decides).
fn covering_of(fact: &Fact, at: OffsetDateTime) -> CoveringDecision {
    let (row, i) = (&fact.row, &fact.row.index);
    let in_force = |r: &ReleaseFact| r.created_at <= at;
    let released_by = match (row.release.filter(in_force), i.kind) {
        (Some(own), _) => Some(own.id),
        (None, DecisionKind::Escalation) => row
            .amended_release
            .filter(|r| in_force(r) && r.created_at >= i.created_at)
            .map(|r| r.id),
        (None, _) => None,
    };
    CoveringDecision {
        superseded: row.superseded_from.is_some_and(|s| s <= at),
        released_by,
        ..fact.decision.clone()
    }
}

/// The recommendation an index states (a RESTRICT with its speed).
fn recommendation(name: VerdictName, speed_kmh: Option<f64>) -> Option<Recommendation> {
    match name {
        VerdictName::Stop => Some(Recommendation::Stop),
        VerdictName::Continue => Some(Recommendation::Continue),
        VerdictName::Restrict => Some(Recommendation::Restrict {
            speed_kmh: speed_kmh?,
        }),
        VerdictName::Release => None,
    }
}
