//! Submit a vortex track (`operations.md` §2–5): assess it against the
//! current master data, store one decision per affected section together
//! with the track's receipt in one transaction, and only then answer.
//!
//! A retry of the same track returns the stored answer; the same identity
//! with another body is a conflict; a failed write is an error with no
//! recommendation. The stored answer (the receipt) is covered by the
//! track's chain entry, which the store checks whenever it reads it: a
//! receipt changed in storage is never served (`audit::entry`).

use crate::access::Role;
use crate::audit::StoredDecision;
use crate::audit::entry::TrackEntry;
use crate::audit::radar_source::RadarSource;
use crate::audit::record::{Author, DecisionRecord, TrackContext};
use crate::audit::record_time;
use crate::canonical::{canonical_json, sha256_hex};
use crate::ids::{RadarId, VortexId};
use crate::ops::assess::{CorridorReport, HoldingPlace, SectionAssessment, TrackAssessment};
use crate::ops::config::DecisionConfig;
use crate::ops::data_issue::DataIssue;
use crate::ops::track::VortexTrack;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::dynamic::{CheckJob, DynamicCheckRef, StoredSection};
use crate::service::error::ServiceError;
use crate::service::network::CachedNetwork;
use crate::service::pool::blocking;
use crate::store::{DynamicCheckRow, Store, StoreError, TrackAppend, TrackReceipt, now_utc_millis};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use time::{OffsetDateTime, UtcOffset};
use utoipa::ToSchema;
use uuid::Uuid;

/// One affected section in the answer.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SectionRecommendation {
    /// The stored decision.
    pub decision_id: Uuid,
    /// Its hash in the audit chain (filled in when answering).
    #[serde(default)]
    pub audit_hash: String,
    #[serde(flatten)]
    pub assessment: SectionAssessment,
}

/// The answer to a track.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct TrackResponse {
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub received_at: OffsetDateTime,
    /// SHA-256 of the track's canonical JSON.
    pub track_hash: String,
    /// A newer scan of this vortex was stored before this one: this scan's
    /// decisions are recorded but supersede nothing and do not count.
    pub older_than_stored_scan: bool,
    /// V_d, None when the track has no V_max (every section is then STOP).
    pub design_wind_speed_ms: Option<f64>,
    pub corridor: CorridorReport,
    pub sections: Vec<SectionRecommendation>,
    /// Sections near the corridor where a standing train would be safe.
    pub holding_places: Vec<HoldingPlace>,
    /// What is wrong with the track (its parts disagree, `operations.md`
    /// §5): every section's decision names it and none is CONTINUE unless
    /// sheltered. Absent when nothing is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub data_issues: Vec<DataIssue>,
    /// The dynamic check started for this track (when the track asks for
    /// it or the service runs it for every track); it may escalate sections
    /// later, never relax them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_check: Option<DynamicCheckRef>,
    /// The radar product the track was mapped from (a track of
    /// `POST /v1/radar/nexrad-level3` or the radar spool); absent for a
    /// track posted as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radar: Option<RadarSource>,
}

/// Who submits a track, and from what: the author and request its
/// decisions record, and the radar product it was mapped from, if any.
#[derive(Debug, Clone)]
pub struct Origin {
    pub author: Author,
    pub request_id: Option<String>,
    pub radar: Option<RadarSource>,
}

impl Origin {
    /// A caller's own submission.
    pub fn of(actor: &Actor) -> Self {
        Origin {
            author: actor.author(),
            request_id: actor.request_id.clone(),
            radar: None,
        }
    }
}

/// What submitting a track did.
#[derive(Debug, Clone)]
pub enum Submitted {
    /// Assessed and stored now.
    Created(TrackResponse),
    /// The same track was received before: its stored answer.
    Retry(TrackResponse),
}

/// A track accepted for assessment: validated, in UTC, with its canonical
/// body and hash (its identity in the receipt).
struct Received {
    track: VortexTrack,
    body: String,
    hash: String,
    at: OffsetDateTime,
}

/// An assessed track with its decisions, ready to store.
struct Decided {
    assessment: TrackAssessment,
    records: Vec<DecisionRecord>,
    response: TrackResponse,
    dynamic: Option<DynamicCheckRow>,
}

/// A received track assessed, with what storing and answering it need.
pub(crate) struct Prepared {
    received: Received,
    decided: Decided,
    network: Arc<CachedNetwork>,
}

impl Prepared {
    /// The dynamic check registered for the track, if any (to insert
    /// before its decisions are appended).
    pub(crate) fn dynamic(&self) -> Option<&DynamicCheckRow> {
        self.decided.dynamic.as_ref()
    }

    /// The decisions, the receipt and the track's chain entry, as one
    /// transaction appends them.
    pub(crate) fn append(&self, origin: &Origin) -> Result<TrackAppend, ServiceError> {
        let (received, records) = (&self.received, &self.decided.records);
        let track = &received.track;
        let response =
            serde_json::to_string(&self.decided.response).map_err(ServiceError::internal)?;
        let entry = TrackEntry {
            id: Uuid::new_v4(),
            created_at: received.at,
            radar_id: track.radar_id.clone(),
            vortex_id: track.vortex_id.clone(),
            observed_at: track.observed_at,
            track_hash: received.hash.clone(),
            response_hash: sha256_hex(&response),
            decisions: records.iter().map(|r| r.id).collect(),
            actor: Some(origin.author.clone()),
            request_id: origin.request_id.clone(),
            backfilled: false,
        };
        let receipt = TrackReceipt {
            radar_id: track.radar_id.clone(),
            vortex_id: track.vortex_id.clone(),
            observed_at: track.observed_at,
            body_hash: received.hash.clone(),
            body: received.body.clone(),
            response,
            received_at: received.at,
        };
        Ok(TrackAppend {
            records: records.clone(),
            receipt,
            entry,
        })
    }
}

impl Service {
    /// Submit one radar detection of one vortex (dispatchers).
    pub async fn submit_track(
        &self,
        actor: &Actor,
        track: VortexTrack,
    ) -> Result<Submitted, ServiceError> {
        actor.require(&[Role::Dispatcher])?;
        self.submit_from(&Origin::of(actor), track).await
    }

    /// Submit a track on behalf of `origin` (its role already checked).
    pub(crate) async fn submit_from(
        &self,
        origin: &Origin,
        track: VortexTrack,
    ) -> Result<Submitted, ServiceError> {
        let received = receive(track, &self.config)?;
        if let Some(answer) = stored_answer(self.store.as_ref(), &received).await? {
            return Ok(Submitted::Retry(answer));
        }
        let prepared = self.assess_received(origin, received).await?;
        if let Some(row) = &prepared.decided.dynamic {
            self.store.insert_dynamic_check(row).await?;
        }
        let append = prepared.append(origin)?;
        let stored = self
            .store
            .append_decisions(&append.records, Some((&append.receipt, &append.entry)))
            .await;
        match stored {
            Ok(stored) => Ok(Submitted::Created(self.finish(prepared, stored))),
            Err(e) => {
                self.not_stored(&prepared.received, prepared.decided.dynamic, e)
                    .await
            }
        }
    }

    /// Receive a track of a radar product and assess it (nothing stored):
    /// a track whose identity is stored already is a conflict, since a
    /// product's tracks are stored with it, all or nothing.
    pub(crate) async fn assess_new(
        &self,
        origin: &Origin,
        track: VortexTrack,
    ) -> Result<Prepared, ServiceError> {
        let received = receive(track, &self.config)?;
        if stored_answer(self.store.as_ref(), &received)
            .await?
            .is_some()
        {
            let t = &received.track;
            return Err(ServiceError::Conflict(format!(
                "a track of radar `{}`, vortex `{}` at {} was already received",
                t.radar_id,
                t.vortex_id,
                record_time(t.observed_at)
            )));
        }
        self.assess_received(origin, received).await
    }

    /// Assess a received track against the current network.
    async fn assess_received(
        &self,
        origin: &Origin,
        received: Received,
    ) -> Result<Prepared, ServiceError> {
        let network = self.networks.current(self.store.as_ref()).await?;
        let decided = self.decide(origin, &received, network.clone()).await?;
        Ok(Prepared {
            received,
            decided,
            network,
        })
    }

    /// The answer to a stored track (its decisions' chain hashes filled
    /// in), its dynamic check started.
    pub(crate) fn finish(&self, prepared: Prepared, stored: Vec<StoredDecision>) -> TrackResponse {
        let Prepared {
            received,
            decided,
            network,
        } = prepared;
        let Decided {
            assessment,
            records,
            mut response,
            dynamic,
        } = decided;
        for (s, d) in response.sections.iter_mut().zip(&stored) {
            s.audit_hash = d.hash.clone();
        }
        tracing::info!(radar = %received.track.radar_id, vortex = %received.track.vortex_id, sections = stored.len(), "track assessed and stored");
        if let Some(row) = dynamic {
            let stored = records
                .into_iter()
                .zip(stored)
                .map(|(record, d)| StoredSection {
                    record,
                    hash: d.hash,
                })
                .collect();
            self.spawn_check(CheckJob {
                row,
                track: received.track,
                network,
                assessment,
                stored,
            });
        }
        response
    }

    /// Assess a received track and build its decisions and answer.
    async fn decide(
        &self,
        origin: &Origin,
        received: &Received,
        network: Arc<CachedNetwork>,
    ) -> Result<Decided, ServiceError> {
        let track = &received.track;
        let older = self
            .store
            .newest_scan(&track.radar_id, &track.vortex_id, None, None)
            .await?
            .is_some_and(|newest| newest > track.observed_at);
        let assessment = {
            let (config, track) = (self.config.clone(), track.clone());
            blocking(move || network.assess(&track, &config)).await?
        };
        let dynamic = (track.dynamic_check == Some(true) || self.config.dynamic_check)
            .then(|| crate::service::dynamic::register(track, &self.config, received.at));
        let ctx = TrackContext {
            track,
            track_hash: &received.hash,
            design_wind_speed_ms: assessment.design_wind_speed_ms,
            corridor: &assessment.corridor,
            config: &self.config,
            author: &origin.author,
            request_id: origin.request_id.as_deref(),
            at: received.at,
            radar: origin.radar.as_ref(),
        };
        let records: Vec<DecisionRecord> = assessment
            .sections
            .iter()
            .map(|s| DecisionRecord::recommendation(Uuid::new_v4(), s, &ctx))
            .collect();
        let mut response = answer(received, older, &assessment, &records, dynamic.as_ref());
        response.radar = origin.radar.clone();
        Ok(Decided {
            assessment,
            records,
            response,
            dynamic,
        })
    }

    /// A registered dynamic check whose decisions were not stored: failed.
    pub(crate) async fn abandon_check(&self, mut row: DynamicCheckRow, cause: &StoreError) {
        let reason = format!("the track's decisions were not stored ({cause}): nothing to check");
        if let Err(e) = crate::service::dynamic::fail(self.store.as_ref(), &mut row, reason).await {
            tracing::warn!(check = %row.id, error = %e, "could not mark the dynamic check failed");
        }
    }

    /// The decisions were not stored: the registered check is abandoned,
    /// and a concurrent identical retry that won the race is answered as a
    /// retry.
    async fn not_stored(
        &self,
        received: &Received,
        dynamic: Option<DynamicCheckRow>,
        cause: StoreError,
    ) -> Result<Submitted, ServiceError> {
        if let Some(row) = dynamic {
            self.abandon_check(row, &cause).await;
        }
        match cause {
            StoreError::Conflict(_) => stored_answer(self.store.as_ref(), received)
                .await?
                .map(Submitted::Retry)
                .ok_or_else(|| {
                    ServiceError::Conflict(
                        "a track with this identity was stored concurrently".into(),
                    )
                }),
            e => Err(e.into()),
        }
    }
}

/// Validate a track, normalise its times to UTC and check it against the
/// server clock; its canonical body and hash.
fn receive(track: VortexTrack, config: &DecisionConfig) -> Result<Received, ServiceError> {
    track.validate().map_err(ServiceError::Invalid)?;
    let track = to_utc(track);
    let at = now_utc_millis();
    check_clock(&track, at, config)?;
    let body = canonical_json(&track).map_err(ServiceError::internal)?;
    let hash = sha256_hex(&body);
    Ok(Received {
        track,
        body,
        hash,
        at,
    })
}

/// Normalise times to UTC (the stored identity of a scan).
fn to_utc(mut track: VortexTrack) -> VortexTrack {
    track.observed_at = track.observed_at.to_offset(UtcOffset::UTC);
    for p in &mut track.path {
        p.at = p.at.to_offset(UtcOffset::UTC);
    }
    track
}

/// `operations.md` §5: a track far from the server clock is rejected.
pub(crate) fn check_clock(
    track: &VortexTrack,
    now: OffsetDateTime,
    config: &DecisionConfig,
) -> Result<(), ServiceError> {
    let skew = (track.observed_at - now).as_seconds_f64();
    if skew.abs() > config.max_clock_skew_s {
        return Err(ServiceError::invalid(
            "/observed_at",
            format!(
                "{:.0} s {} the server clock ({}); tracks more than {} s away are rejected",
                skew.abs(),
                if skew > 0.0 { "ahead of" } else { "behind" },
                record_time(now),
                config.max_clock_skew_s
            ),
        ));
    }
    Ok(())
}

/// The answer to a track, before its decisions are stored (their chain
/// hashes are filled in after).
fn answer(
    received: &Received,
    older: bool,
    assessment: &TrackAssessment,
    records: &[DecisionRecord],
    dynamic: Option<&DynamicCheckRow>,
) -> TrackResponse {
    let track = &received.track;
    TrackResponse {
        radar_id: track.radar_id.clone(),
        vortex_id: track.vortex_id.clone(),
        observed_at: track.observed_at,
        received_at: received.at,
        track_hash: received.hash.clone(),
        older_than_stored_scan: older,
        design_wind_speed_ms: assessment.design_wind_speed_ms,
        corridor: assessment.corridor.clone(),
        sections: assessment
            .sections
            .iter()
            .zip(records)
            .map(|(s, r)| SectionRecommendation {
                decision_id: r.id,
                audit_hash: String::new(),
                assessment: s.clone(),
            })
            .collect(),
        holding_places: assessment.holding_places.clone(),
        data_issues: assessment.data_issues.clone(),
        dynamic_check: dynamic.map(crate::service::dynamic::reference),
        radar: None,
    }
}

impl Service {
    /// The stored answer to `track` if it was received before (a conflict
    /// when a different track has its identity), whatever the clock says
    /// now: a product received again is answered from storage.
    pub(crate) async fn stored_track_answer(
        &self,
        track: VortexTrack,
    ) -> Result<Option<TrackResponse>, ServiceError> {
        let track = to_utc(track);
        let body = canonical_json(&track).map_err(ServiceError::internal)?;
        let received = Received {
            hash: sha256_hex(&body),
            body,
            track,
            at: now_utc_millis(),
        };
        stored_answer(self.store.as_ref(), &received).await
    }
}

/// The stored answer for a retry, or a conflict when the body differs.
async fn stored_answer(
    store: &dyn Store,
    received: &Received,
) -> Result<Option<TrackResponse>, ServiceError> {
    let track = &received.track;
    let Some(receipt) = store
        .track_receipt(&track.radar_id, &track.vortex_id, track.observed_at)
        .await?
    else {
        return Ok(None);
    };
    if receipt.body_hash != received.hash {
        return Err(ServiceError::Conflict(format!(
            "a different track was already received for radar `{}`, vortex `{}` at {}",
            track.radar_id,
            track.vortex_id,
            record_time(track.observed_at)
        )));
    }
    let mut response: TrackResponse =
        serde_json::from_str(&receipt.response).map_err(ServiceError::internal)?;
    for s in &mut response.sections {
        let d = store.decision(s.decision_id).await?.ok_or_else(|| {
            ServiceError::Internal(format!(
                "decision {} of a stored answer is missing",
                s.decision_id
            ))
        })?;
        s.audit_hash = d.hash;
    }
    Ok(Some(response))
}
