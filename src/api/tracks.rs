//! Vortex tracks in, recommendations out (`operations.md` §2–5).
//!
//! `POST /v1/vortex-tracks` assesses the track against the current master
//! data, stores one decision per affected section together with the track's
//! receipt in one transaction, and only then answers. A retry of the same
//! track returns the stored answer; the same identity with another body is a
//! conflict; a failed write is a 503 with no recommendation.

use crate::access::Role;
use crate::api::audit::fill_audit_hashes;
use crate::api::auth::Caller;
use crate::api::dynamic::{CheckJob, DynamicCheckRef, StoredSection};
use crate::api::extract::ApiJson;
use crate::api::middleware::REQUEST_ID;
use crate::api::physics::blocking;
use crate::api::problem::{self, ApiError, FieldProblem, field_problems};
use crate::api::state::AppState;
use crate::audit::record_time;
use crate::canonical::{canonical_json, sha256_hex};
use crate::ops::assess::{
    CorridorReport, DataVersion, HoldingPlace, LineSnapshot, Network, SectionAssessment,
};
use crate::ops::config::DecisionConfig;
use crate::ops::line::Line;
use crate::ops::track::VortexTrack;
use crate::physics::rolling_stock::RollingStock;
use crate::store::{
    DynamicCheckRow, MasterKind, MasterRecord, Store, StoreError, TrackReceipt, now_utc_millis,
};
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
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
    pub radar_id: String,
    pub vortex_id: String,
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
    /// The dynamic check started for this track (when the track asks for
    /// it or the service runs it for every track); it may escalate sections
    /// later, never relax them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_check: Option<DynamicCheckRef>,
}

/// Load the current master data (every line, every rolling stock type).
pub async fn load_network(store: &dyn Store) -> Result<Network, ApiError> {
    let version = |r: &MasterRecord| DataVersion {
        id: r.id.clone(),
        version: r.version,
        content_hash: r.content_hash.clone(),
    };
    let mut network = Network::default();
    for r in store.list_current_master(MasterKind::Line).await? {
        let line: Line = serde_json::from_str(&r.body).map_err(|e| ApiError::internal(&e))?;
        network.lines.push(LineSnapshot {
            version: version(&r),
            line,
        });
    }
    for r in store.list_current_master(MasterKind::RollingStock).await? {
        let vehicle: RollingStock =
            serde_json::from_str(&r.body).map_err(|e| ApiError::internal(&e))?;
        network
            .rolling_stock
            .insert(r.id.clone(), (version(&r), vehicle));
    }
    Ok(network)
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
fn check_clock(
    track: &VortexTrack,
    now: OffsetDateTime,
    config: &DecisionConfig,
) -> Result<(), ApiError> {
    let skew = (track.observed_at - now).as_seconds_f64();
    if skew.abs() > config.max_clock_skew_s {
        return Err(ApiError::validation(vec![FieldProblem {
            pointer: "/observed_at".into(),
            detail: format!(
                "{:.0} s {} the server clock ({}); tracks more than {} s away are rejected",
                skew.abs(),
                if skew > 0.0 { "ahead of" } else { "behind" },
                record_time(now),
                config.max_clock_skew_s
            ),
        }]));
    }
    Ok(())
}

/// Who submitted a decision and in which request.
pub struct Submission<'a> {
    pub caller: &'a Caller,
    pub request_id: Option<String>,
    pub at: OffsetDateTime,
}

/// What every decision of one track shares.
struct TrackContext<'a> {
    track: &'a VortexTrack,
    track_hash: &'a str,
    corridor: &'a CorridorReport,
    design_wind: Option<f64>,
    config: &'a DecisionConfig,
    who: &'a Submission<'a>,
}

/// The audit record of one section's decision.
fn decision_record(id: Uuid, section: &SectionAssessment, ctx: &TrackContext<'_>) -> Value {
    let TrackContext {
        track,
        track_hash,
        corridor,
        design_wind,
        config,
        who,
    } = ctx;
    let e = &section.evaluation;
    json!({
        "id": id.to_string(),
        "kind": "recommendation",
        "section_id": section.section_id,
        "line_id": section.line.id,
        "radar_id": track.radar_id,
        "vortex_id": track.vortex_id,
        "observed_at": record_time(track.observed_at),
        "recommendation": e.recommendation.as_str(),
        "speed_kmh": e.recommendation.speed_kmh(),
        "window_start": record_time(section.window.start),
        "window_end": record_time(section.window.end),
        "amends": null,
        "created_at": record_time(who.at),
        "inputs": {
            "track": track,
            "track_hash": track_hash,
            "line": section.line,
            "rolling_stock": section.rolling_stock,
            "config": config,
        },
        "model": model_versions(),
        "assessment": {
            "design_wind_speed_ms": design_wind,
            "corridor": corridor,
            "section": section,
        },
        "actor": {"token_id": who.caller.token_id.to_string(), "role": who.caller.role.as_str()},
        "request_id": who.request_id,
    })
}

/// The model and software versions every record carries.
pub fn model_versions() -> Value {
    json!({
        "physics": crate::physics::MODEL_VERSION,
        "criterion": crate::physics::rtri::MODEL_NAME,
        "software": concat!("tornado-guard ", env!("CARGO_PKG_VERSION")),
    })
}

fn request_id(headers: &HeaderMap) -> Option<String> {
    headers
        .get(&REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string)
}

/// Submit one radar detection of one vortex (dispatchers).
///
/// Answers with the recommendation for every affected section, each stored
/// as a decision before the answer is sent. A retry with the same (radar,
/// vortex, observation time) and body returns the stored answer (200); the
/// same identity with another body is 409.
#[utoipa::path(post, path = "/v1/vortex-tracks", tag = "decisions",
    security(("bearer" = [])),
    request_body = VortexTrack,
    responses(
        (status = 201, description = "Assessed and stored", body = TrackResponse),
        (status = 200, description = "A retry: the stored answer", body = TrackResponse),
        problem::MalformedJson,
        problem::Unauthorized,
        problem::NotDispatcher,
        problem::TrackConflict,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidTrack,
        problem::TrackNotStored,
    ))]
pub async fn submit_track(
    caller: Caller,
    State(state): State<AppState>,
    headers: HeaderMap,
    ApiJson(track): ApiJson<VortexTrack>,
) -> Result<(StatusCode, HeaderMap, Json<TrackResponse>), ApiError> {
    caller.require(&[Role::Dispatcher])?;
    track
        .validate()
        .map_err(|e| ApiError::validation(field_problems(e)))?;
    let track = to_utc(track);
    let now = now_utc_millis();
    let config = state.decisions.clone();
    check_clock(&track, now, &config)?;
    let body = canonical_json(&track).map_err(|e| ApiError::internal(&e))?;
    let track_hash = sha256_hex(&body);
    if let Some(answer) = stored_answer(state.store.as_ref(), &track, &track_hash).await? {
        return Ok(answer);
    }
    let older = state
        .store
        .newest_scan(&track.radar_id, &track.vortex_id, None, None)
        .await?
        .is_some_and(|newest| newest > track.observed_at);
    let network = state.networks.current(state.store.as_ref()).await?;
    let (track, assessment) = {
        let (config, network) = (config.clone(), network.clone());
        blocking(move || {
            let a = network.assess(&track, &config);
            (track, a)
        })
        .await?
    };
    let dynamic = (track.dynamic_check == Some(true) || config.dynamic_check)
        .then(|| crate::api::dynamic::register(&track, config.dynamic_budget_s, now));
    let who = Submission {
        caller: &caller,
        request_id: request_id(&headers),
        at: now,
    };
    let ids: Vec<Uuid> = assessment.sections.iter().map(|_| Uuid::new_v4()).collect();
    let ctx = TrackContext {
        track: &track,
        track_hash: &track_hash,
        corridor: &assessment.corridor,
        design_wind: assessment.design_wind_speed_ms,
        config: &config,
        who: &who,
    };
    let records: Vec<Value> = assessment
        .sections
        .iter()
        .zip(&ids)
        .map(|(s, id)| decision_record(*id, s, &ctx))
        .collect();
    let mut response = TrackResponse {
        radar_id: track.radar_id.clone(),
        vortex_id: track.vortex_id.clone(),
        observed_at: track.observed_at,
        received_at: now,
        track_hash: track_hash.clone(),
        older_than_stored_scan: older,
        design_wind_speed_ms: assessment.design_wind_speed_ms,
        corridor: assessment.corridor.clone(),
        sections: assessment
            .sections
            .iter()
            .zip(&ids)
            .map(|(s, id)| SectionRecommendation {
                decision_id: *id,
                audit_hash: String::new(),
                assessment: s.clone(),
            })
            .collect(),
        holding_places: assessment.holding_places.clone(),
        dynamic_check: dynamic.as_ref().map(crate::api::dynamic::reference),
    };
    if let Some(row) = &dynamic {
        state.store.put_dynamic_check(row).await?;
    }
    let receipt = TrackReceipt {
        radar_id: track.radar_id.clone(),
        vortex_id: track.vortex_id.clone(),
        observed_at: track.observed_at,
        body_hash: track_hash.clone(),
        body,
        response: serde_json::to_string(&response).map_err(|e| ApiError::internal(&e))?,
        received_at: now,
    };
    let stored = match state.store.append_decisions(&records, Some(&receipt)).await {
        Ok(stored) => stored,
        Err(e) => {
            abandon_check(state.store.as_ref(), dynamic, &e).await;
            return match e {
                // A concurrent identical retry won the race: answer as a retry.
                StoreError::Conflict(_) => stored_answer(state.store.as_ref(), &track, &track_hash)
                    .await?
                    .ok_or_else(|| {
                        ApiError::conflict("a track with this identity was stored concurrently")
                    }),
                e => Err(e.into()),
            };
        }
    };
    for (s, d) in response.sections.iter_mut().zip(&stored) {
        s.audit_hash = d.hash.clone();
    }
    tracing::info!(radar = %track.radar_id, vortex = %track.vortex_id, sections = stored.len(), "track assessed and stored");
    if let Some(row) = dynamic {
        let stored = response
            .sections
            .iter()
            .zip(records)
            .map(|(s, record)| StoredSection {
                section_id: s.assessment.section_id.clone(),
                decision_id: s.decision_id,
                record,
                hash: s.audit_hash.clone(),
            })
            .collect();
        crate::api::dynamic::spawn(
            state.clone(),
            CheckJob {
                row,
                track: track.clone(),
                network,
                assessment,
                stored,
            },
        );
    }
    Ok((StatusCode::CREATED, HeaderMap::new(), Json(response)))
}

/// A registered check whose decisions were not stored will never run.
async fn abandon_check(store: &dyn Store, row: Option<DynamicCheckRow>, cause: &StoreError) {
    let Some(mut row) = row else { return };
    let reason = format!("the track's decisions were not stored ({cause}): nothing to check");
    if let Err(e) = crate::api::dynamic::fail(store, &mut row, reason).await {
        tracing::warn!(check = %row.id, error = %e, "could not mark the dynamic check failed");
    }
}

/// The stored answer for a retry, or 409 when the body differs.
async fn stored_answer(
    store: &dyn Store,
    track: &VortexTrack,
    track_hash: &str,
) -> Result<Option<(StatusCode, HeaderMap, Json<TrackResponse>)>, ApiError> {
    let Some(receipt) = store
        .track_receipt(&track.radar_id, &track.vortex_id, track.observed_at)
        .await?
    else {
        return Ok(None);
    };
    if receipt.body_hash != track_hash {
        return Err(ApiError::conflict(format!(
            "a different track was already received for radar `{}`, vortex `{}` at {}",
            track.radar_id,
            track.vortex_id,
            record_time(track.observed_at)
        )));
    }
    let mut response: TrackResponse =
        serde_json::from_str(&receipt.response).map_err(|e| ApiError::internal(&e))?;
    fill_audit_hashes(
        store,
        response
            .sections
            .iter_mut()
            .map(|s| (s.decision_id, &mut s.audit_hash)),
    )
    .await?;
    let mut headers = HeaderMap::new();
    headers.insert("idempotent-replay", HeaderValue::from_static("true"));
    Ok(Some((StatusCode::OK, headers, Json(response))))
}
