//! Re-evaluation of a stored decision from its stored inputs
//! (`operations.md` §6): the same track, the same master-data versions (by
//! content hash), the same configuration, through the current code.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::api::tracks::model_versions;
use crate::audit::DecisionKind;
use crate::ops::assess::{
    DataVersion, IndexedNetwork, LineSnapshot, Network, TrackAssessment, assess,
};
use crate::ops::config::DecisionConfig;
use crate::ops::dynamic::{SectionCheck, Simulator, check_section, section_inputs, vortex_of};
use crate::ops::track::VortexTrack;
use crate::store::MasterKind;
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;
use uuid::Uuid;

/// What the replay found.
#[derive(Debug, Serialize, ToSchema)]
pub struct ReplayReport {
    pub decision_id: Uuid,
    /// True when the re-evaluated assessment equals the stored one exactly.
    pub identical: bool,
    /// JSON pointers (within the record's `assessment`) of every value that differs.
    pub differences: Vec<Difference>,
    /// The model and software version of the stored decision and of this replay.
    #[schema(value_type = Object)]
    pub stored_model: Value,
    #[schema(value_type = Object)]
    pub replay_model: Value,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct Difference {
    pub pointer: String,
    #[schema(value_type = Object)]
    pub stored: Value,
    #[schema(value_type = Object)]
    pub replayed: Value,
}

fn corrupt(what: &str) -> ApiError {
    ApiError::internal(&format!("stored decision record: {what}"))
}

fn field<T: serde::de::DeserializeOwned>(record: &Value, pointer: &str) -> Result<T, ApiError> {
    serde_json::from_value(
        record
            .pointer(pointer)
            .cloned()
            .ok_or_else(|| corrupt(pointer))?,
    )
    .map_err(|e| corrupt(&format!("{pointer}: {e}")))
}

/// The master data a record names, loaded by content hash.
async fn stored_network(state: &AppState, record: &Value) -> Result<Network, ApiError> {
    let line_version: DataVersion = field(record, "/inputs/line")?;
    let stock_versions: Vec<DataVersion> = field(record, "/inputs/rolling_stock")?;
    let load = |kind: MasterKind, v: &DataVersion| {
        let store = state.store.clone();
        let v = v.clone();
        async move {
            store
                .master_by_hash(kind, &v.id, &v.content_hash)
                .await?
                .ok_or_else(|| {
                    corrupt(&format!(
                        "{} `{}` version {} is missing",
                        kind.as_str(),
                        v.id,
                        v.content_hash
                    ))
                })
        }
    };
    let line_record = load(MasterKind::Line, &line_version).await?;
    let mut network = Network {
        lines: vec![LineSnapshot {
            version: line_version,
            line: serde_json::from_str(&line_record.body).map_err(|e| ApiError::internal(&e))?,
        }],
        ..Network::default()
    };
    for v in stock_versions {
        let r = load(MasterKind::RollingStock, &v).await?;
        let vehicle = serde_json::from_str(&r.body).map_err(|e| ApiError::internal(&e))?;
        network.rolling_stock.insert(v.id.clone(), (v, vehicle));
    }
    Ok(network)
}

/// Every JSON pointer at which two values differ.
fn differences(pointer: &str, stored: &Value, replayed: &Value, out: &mut Vec<Difference>) {
    match (stored, replayed) {
        (Value::Object(a), Value::Object(b)) => {
            let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for k in keys {
                let null = Value::Null;
                differences(
                    &format!("{pointer}/{k}"),
                    a.get(k).unwrap_or(&null),
                    b.get(k).unwrap_or(&null),
                    out,
                );
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                differences(&format!("{pointer}/{i}"), x, y, out);
            }
        }
        (a, b) if a != b => out.push(Difference {
            pointer: pointer.to_string(),
            stored: a.clone(),
            replayed: b.clone(),
        }),
        _ => {}
    }
}

/// The dynamic check of one section, re-run from scratch (no time budget).
fn replay_dynamic(
    track: &VortexTrack,
    network: &Network,
    assessment: &TrackAssessment,
    config: &DecisionConfig,
    section_id: &str,
) -> Option<SectionCheck> {
    let vortex = vortex_of(track, assessment)?;
    let inputs = section_inputs(track, network, assessment);
    let input = inputs.iter().find(|s| s.section_id == section_id)?;
    Some(check_section(
        input,
        &mut Simulator::new(vortex, config),
        &mut || true,
    ))
}

/// Re-evaluate a recommendation or an escalation from its stored inputs and report whether
/// the result is identical (auditors).
#[utoipa::path(post, path = "/v1/decisions/{id}/replay", tag = "audit",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The decision to replay")),
    responses(
        (status = 200, description = "The replay", body = ReplayReport),
        problem::NotADecisionId,
        problem::Unauthorized,
        problem::NotAuditor,
        problem::NoSuchDecision,
        problem::ReplayOfRelease,
        problem::DbUnavailable,
    ))]
pub async fn replay(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Json<ReplayReport>, ApiError> {
    caller.require(&[Role::Auditor])?;
    let d = state
        .store
        .decision(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no decision {id}")))?;
    if d.index.kind == DecisionKind::Release {
        return Err(ApiError::conflict(format!(
            "decision {id} is a release: there is nothing to re-evaluate"
        )));
    }
    let escalation = d.index.kind == DecisionKind::Escalation;
    let record: Value = serde_json::from_str(&d.record).map_err(|e| ApiError::internal(&e))?;
    let track: VortexTrack = field(&record, "/inputs/track")?;
    let config: DecisionConfig = field(&record, "/inputs/config")?;
    let section_id = d
        .index
        .section_id
        .clone()
        .ok_or_else(|| corrupt("no section_id"))?;
    let network = stored_network(&state, &record).await?;
    let replayed = crate::api::physics::blocking(move || {
        let network: IndexedNetwork = network.into();
        let assessment = assess(&track, &network, &config);
        let section = assessment
            .sections
            .iter()
            .find(|s| s.section_id == section_id);
        if escalation {
            serde_json::json!({
                "section": section,
                "dynamic": replay_dynamic(&track, &network, &assessment, &config, &section_id),
            })
        } else {
            serde_json::json!({
                "design_wind_speed_ms": assessment.design_wind_speed_ms,
                "corridor": assessment.corridor,
                "section": section,
            })
        }
    })
    .await?;
    // Compare in the canonical form the record was stored in (RFC 8785
    // writes 40.0 as 40).
    let replayed: Value = crate::canonical::canonical_json(&replayed)
        .and_then(|text| serde_json::from_str(&text))
        .map_err(|e| ApiError::internal(&e))?;
    let mut diffs = Vec::new();
    differences("", &record["assessment"], &replayed, &mut diffs);
    Ok(Json(ReplayReport {
        decision_id: id,
        identical: diffs.is_empty(),
        differences: diffs,
        stored_model: record["model"].clone(),
        replay_model: model_versions(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn differences_name_every_changed_value() {
        let a = json!({"x": 1, "y": {"z": [1, 2, 3]}, "w": "same"});
        let b = json!({"x": 1, "y": {"z": [1, 5, 3]}, "w": "same", "v": true});
        let mut out = Vec::new();
        differences("", &a, &b, &mut out);
        let pointers: Vec<&str> = out.iter().map(|d| d.pointer.as_str()).collect();
        assert_eq!(pointers, vec!["/v", "/y/z/1"]);
        let mut none = Vec::new();
        differences("", &a, &a, &mut none);
        assert!(none.is_empty());
    }
}
