//! A section's and a line's status at a time (`operations.md` §4), as the
//! service knew it at a time.
//!
//! This module gathers, from the store, the facts [`crate::ops::status`]
//! decides on: the decisions whose window covers the time, whether a newer
//! scan of their vortex supersedes them, whether they were released, and
//! which of their vortices are stale.

use crate::access::Role;
use crate::audit::{DecisionKind, StoredDecision};
use crate::ids::{LineId, RadarId, RollingStockId, SectionId, VortexId};
use crate::ops::line::Line;
use crate::ops::status::{CoveringDecision, SectionStatus, StaleTrack, governing};
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::current_status::StatusFacts;
use crate::service::error::ServiceError;
use crate::service::network::parse_master;
use crate::service::section_check::attach_checks;
use crate::store::{MasterKind, Store, now_utc_millis};
use serde::Serialize;
use std::collections::BTreeMap;
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

/// Roles that read operational status.
pub const STATUS_READERS: [Role; 3] = [Role::Operator, Role::Dispatcher, Role::Auditor];

/// The two times of a status: the time it is for, and the knowledge it
/// uses (`None`: everything stored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct When {
    pub at: OffsetDateTime,
    pub as_of: Option<OffsetDateTime>,
}

impl When {
    /// For `at` (default now), knowing what was stored by `as_of` (default
    /// everything).
    pub fn new(at: Option<OffsetDateTime>, as_of: Option<OffsetDateTime>) -> Self {
        When {
            at: at.unwrap_or_else(now_utc_millis),
            as_of,
        }
    }

    /// Whether a row stored at `t` was known.
    fn knows(&self, t: OffsetDateTime) -> bool {
        self.as_of.is_none_or(|k| t <= k)
    }
}

/// The status of every section of a line.
#[derive(Debug, Serialize, ToSchema)]
pub struct LineStatus {
    #[schema(value_type = String)]
    pub line_id: LineId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub at: OffsetDateTime,
    /// The knowledge time asked for; null: everything stored.
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
    pub sections: Vec<SectionStatus>,
}

impl Service {
    /// The status of a section: the most restrictive active decision.
    pub async fn section_status(
        &self,
        actor: &Actor,
        section_id: &SectionId,
        when: When,
    ) -> Result<SectionStatus, ServiceError> {
        actor.require(&STATUS_READERS)?;
        let line_id = self
            .store
            .section_line(section_id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no section `{section_id}`")))?;
        if when.as_of.is_none()
            && let Some(mut one) = current_statuses(
                self.store.as_ref(),
                std::slice::from_ref(section_id),
                &line_id,
                when.at,
                self.config.stale_after_s,
            )
            .await?
            && let Some(status) = one.pop()
        {
            return Ok(status);
        }
        self.status_of(section_id, &line_id, when).await
    }

    /// The status of every section of a line, in km order: with everything
    /// stored, from facts read in one query where it can be
    /// ([`crate::service::current_status`]), kept while the chain's head is
    /// unchanged ([`crate::service::status_cache`]); as known at `as_of`,
    /// or where that cannot vouch for a decision, recomputed.
    pub async fn line_status(
        &self,
        actor: &Actor,
        line_id: &LineId,
        when: When,
    ) -> Result<LineStatus, ServiceError> {
        actor.require(&STATUS_READERS)?;
        let store = self.store.as_ref();
        if when.as_of.is_none()
            && let Some(sections) = self.current_line_sections(line_id).await
            && let Some(facts) = self
                .status_cache
                .facts(store, line_id, &sections, when.at)
                .await?
            && let Some(mut sections) =
                facts.statuses(&sections, line_id, when.at, self.config.stale_after_s)
        {
            attach_checks(store, &mut sections).await?;
            return Ok(LineStatus {
                line_id: line_id.clone(),
                at: when.at,
                as_of: None,
                sections,
            });
        }
        self.recompute_line_status(line_id, when).await
    }

    /// The status of every section of a line recomputed from the covering
    /// decisions, their releases and the newest scans, section by section:
    /// the reference the one-query read is held to
    /// (`tests/status_projection.rs`), and what `as_of` always uses.
    pub async fn line_status_recomputed(
        &self,
        actor: &Actor,
        line_id: &LineId,
        when: When,
    ) -> Result<LineStatus, ServiceError> {
        actor.require(&STATUS_READERS)?;
        self.recompute_line_status(line_id, when).await
    }

    /// The sections of the current version of a line, in km order, from the
    /// cached network; None when it has no such line or cannot be loaded
    /// (the caller then reads the line itself).
    async fn current_line_sections(&self, line_id: &LineId) -> Option<Vec<SectionId>> {
        let network = self.networks.current(self.store.as_ref()).await.ok()?;
        let line = network
            .lines
            .iter()
            .find(|l| l.version.id == line_id.as_str())?;
        Some(
            line.line
                .features
                .iter()
                .map(|s| SectionId::from(s.id.as_str()))
                .collect(),
        )
    }

    async fn recompute_line_status(
        &self,
        line_id: &LineId,
        when: When,
    ) -> Result<LineStatus, ServiceError> {
        let record = self
            .store
            .current_master(MasterKind::Line, line_id.as_str())
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no line `{line_id}`")))?;
        let line: Line = parse_master(&record)?;
        let mut sections = Vec::with_capacity(line.features.len());
        for s in &line.features {
            let section_id = SectionId::from(s.id.as_str());
            sections.push(self.status_of(&section_id, line_id, when).await?);
        }
        Ok(LineStatus {
            line_id: line_id.clone(),
            at: when.at,
            as_of: when.as_of,
            sections,
        })
    }

    pub(super) async fn status_of(
        &self,
        section_id: &SectionId,
        line_id: &LineId,
        when: When,
    ) -> Result<SectionStatus, ServiceError> {
        let store = self.store.as_ref();
        let covering = covering(store, section_id, when).await?;
        let active: Vec<&CoveringDecision> = covering.iter().filter(|d| d.is_active()).collect();
        let stale = stale_tracks(store, &active, when.as_of, self.config.stale_after_s).await?;
        let gov = governing(&covering).cloned();
        let mut status = SectionStatus {
            section_id: section_id.clone(),
            line_id: line_id.clone(),
            at: when.at,
            as_of: when.as_of,
            recommendation: gov.as_ref().map(|g| g.recommendation.name()),
            speed_kmh: gov.as_ref().and_then(|g| g.recommendation.speed_kmh()),
            governing: gov,
            covering,
            stale_tracks: stale,
            dynamic_check: None,
        };
        if when.as_of.is_none() {
            attach_checks(store, std::slice::from_mut(&mut status)).await?;
        }
        Ok(status)
    }
}

/// The status of each of `sections` (of `line_id`) at `at` with everything
/// stored, in the order given, with the dynamic check of each governing
/// decision; None when a covering decision is one this path cannot vouch
/// for (the caller computes the reference).
pub async fn current_statuses(
    store: &dyn Store,
    sections: &[SectionId],
    line_id: &LineId,
    at: OffsetDateTime,
    stale_after_s: f64,
) -> Result<Option<Vec<SectionStatus>>, ServiceError> {
    let Some(facts) = StatusFacts::read(store, sections, at).await? else {
        return Ok(None);
    };
    let Some(mut statuses) = facts.statuses(sections, line_id, at, stale_after_s) else {
        return Ok(None);
    };
    attach_checks(store, &mut statuses).await?;
    Ok(Some(statuses))
}

/// The release in force at `at` for a decision: its own, or for an
/// escalation the release of the decision it amends, made after the
/// escalation was stored (a dispatcher releasing the quasi-static decision
/// could see the escalation then; one stored later is not released by it).
fn released_by(
    releases: &BTreeMap<Uuid, StoredDecision>,
    d: &StoredDecision,
    when: When,
) -> Option<Uuid> {
    let in_force =
        |r: &&StoredDecision| r.index.created_at <= when.at && when.knows(r.index.created_at);
    if let Some(r) = releases.get(&d.index.id).filter(in_force) {
        return Some(r.index.id);
    }
    let (DecisionKind::Escalation, Some(amended)) = (d.index.kind, d.index.amends) else {
        return None;
    };
    releases
        .get(&amended)
        .filter(|r| in_force(r) && r.index.created_at >= d.index.created_at)
        .map(|r| r.index.id)
}

/// The first release of each of `decisions` (and of the decisions their
/// escalations amend), as `release_of` gives it.
async fn first_releases(
    store: &dyn Store,
    decisions: &[StoredDecision],
) -> Result<BTreeMap<Uuid, StoredDecision>, ServiceError> {
    let ids: Vec<Uuid> = decisions
        .iter()
        .flat_map(|d| std::iter::once(d.index.id).chain(d.index.amends))
        .collect();
    let mut releases = BTreeMap::new();
    for r in store.releases_of(&ids).await? {
        if let Some(amends) = r.index.amends {
            releases.entry(amends).or_insert(r);
        }
    }
    Ok(releases)
}

/// The newest scans of vortices known at `when`, asked once per vortex
/// (successive scans of one vortex cover the same sections).
struct NewestScans<'a> {
    store: &'a dyn Store,
    when: When,
    known: BTreeMap<(RadarId, VortexId), Option<OffsetDateTime>>,
}

impl NewestScans<'_> {
    async fn of(
        &mut self,
        radar: &RadarId,
        vortex: &VortexId,
    ) -> Result<Option<OffsetDateTime>, ServiceError> {
        let key = (radar.clone(), vortex.clone());
        if let Some(newest) = self.known.get(&key) {
            return Ok(*newest);
        }
        let newest = self
            .store
            .newest_scan(radar, vortex, Some(self.when.at), self.when.as_of)
            .await?;
        self.known.insert(key, newest);
        Ok(newest)
    }
}

/// The covering decisions of a section at `when.at` known by `when.as_of`,
/// with supersession and release.
async fn covering(
    store: &dyn Store,
    section_id: &SectionId,
    when: When,
) -> Result<Vec<CoveringDecision>, ServiceError> {
    let mut decisions = store
        .section_decisions_covering(section_id, when.at)
        .await?;
    decisions.retain(|d| when.knows(d.index.created_at));
    let releases = first_releases(store, &decisions).await?;
    let mut scans = NewestScans {
        store,
        when,
        known: BTreeMap::new(),
    };
    let mut out = Vec::with_capacity(decisions.len());
    for d in &decisions {
        let mut covering = covering_decision(d)?;
        covering.superseded = scans
            .of(&covering.radar_id, &covering.vortex_id)
            .await?
            .is_some_and(|n| n > covering.observed_at);
        covering.released_by = released_by(&releases, d, when);
        out.push(covering);
    }
    Ok(out)
}

/// A stored recommendation or escalation as a covering decision (neither
/// superseded nor released yet: the caller finds out).
fn covering_decision(d: &StoredDecision) -> Result<CoveringDecision, ServiceError> {
    let record = d.read()?;
    let missing = || {
        ServiceError::Internal(format!(
            "decision {} lacks its track identity, window or recommendation",
            d.index.id
        ))
    };
    let subject = &record.subject;
    Ok(CoveringDecision {
        decision_id: record.id,
        kind: record.kind(),
        amends: record.amends,
        recommendation: record.verdict.recommendation().ok_or_else(missing)?,
        radar_id: subject.radar_id.clone().ok_or_else(missing)?,
        vortex_id: subject.vortex_id.clone().ok_or_else(missing)?,
        observed_at: subject.observed_at.ok_or_else(missing)?,
        window_start: record.window_start.ok_or_else(missing)?,
        window_end: record.window_end,
        governing_rolling_stock: record
            .section_assessment()
            .and_then(|s| s.evaluation.governing_rolling_stock.as_deref())
            .map(RollingStockId::from),
        reasons: record.reasons().to_vec(),
        superseded: false,
        released_by: None,
    })
}

/// Vortices of active decisions whose newest scan known by `as_of` is
/// older than `stale_after_s` at `as_of` (default: all scans, now).
async fn stale_tracks(
    store: &dyn Store,
    active: &[&CoveringDecision],
    as_of: Option<OffsetDateTime>,
    stale_after_s: f64,
) -> Result<Vec<StaleTrack>, ServiceError> {
    let now = as_of.unwrap_or_else(now_utc_millis);
    let vortices: std::collections::BTreeSet<(&RadarId, &VortexId)> =
        active.iter().map(|d| (&d.radar_id, &d.vortex_id)).collect();
    let mut out = Vec::new();
    for (radar_id, vortex_id) in vortices {
        if let Some(newest) = store.newest_scan(radar_id, vortex_id, None, as_of).await? {
            let age_s = (now - newest).as_seconds_f64();
            if age_s > stale_after_s {
                out.push(StaleTrack {
                    radar_id: radar_id.clone(),
                    vortex_id: vortex_id.clone(),
                    newest_scan_at: newest,
                    age_s,
                });
            }
        }
    }
    Ok(out)
}
