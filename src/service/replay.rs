//! Re-evaluation of a stored decision from its stored inputs
//! (`operations.md` §6): the same track, the same master-data versions (by
//! content hash), the same configuration, through the current code.

use crate::access::Role;
use crate::audit::record::{DecisionInputs, DecisionRecord, LostInputs, ModelVersions, RecordBody};
use crate::ops::assess::{DataVersion, IndexedNetwork, LineSnapshot, Network, assess};
use crate::ops::config::DecisionConfig;
use crate::ops::dynamic::{SectionCheck, Simulator, check_section, section_inputs, vortex_of};
use crate::ops::lost::assess_lost_section;
use crate::ops::track::VortexTrack;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::parse_master;
use crate::service::pool::blocking;
use crate::service::radar::{RadarReplay, radar_track};
use crate::store::{MasterKind, MasterRecord, Store};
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
    pub stored_model: ModelVersions,
    pub replay_model: ModelVersions,
    /// For a track mapped from a radar product: the stored product decoded
    /// again and mapped with the recorded parameters (the replayed
    /// assessment uses the track so derived). Absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radar: Option<RadarReplay>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct Difference {
    pub pointer: String,
    #[schema(value_type = Object)]
    pub stored: Value,
    #[schema(value_type = Object)]
    pub replayed: Value,
}

impl Service {
    /// Re-evaluate a recommendation, an escalation or a lost-vortex
    /// decision from its stored inputs and report whether the result is
    /// identical (auditors).
    pub async fn replay(&self, actor: &Actor, id: Uuid) -> Result<ReplayReport, ServiceError> {
        actor.require(&[Role::Auditor])?;
        let d = self
            .store
            .decision(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no decision {id}")))?;
        let record = d.read()?;
        let Some(inputs) = record.inputs() else {
            return Err(ServiceError::Conflict(format!(
                "decision {id} is a release: there is nothing to re-evaluate"
            )));
        };
        let network = stored_network(self.store.as_ref(), inputs).await?;
        let (track, radar) = match &inputs.radar {
            Some(source) => {
                let (track, radar) =
                    radar_track(self.store.as_ref(), source, &inputs.track).await?;
                (track, Some(radar))
            }
            None => (inputs.track.clone(), None),
        };
        let replayed = {
            let record = record.clone();
            blocking(move || reassess(&record, &track, network)).await??
        };
        // Compare in the canonical form the record was stored in (RFC 8785
        // writes 40.0 as 40).
        let canonical = |v: &Value| -> Result<Value, ServiceError> {
            serde_json::from_str(&crate::canonical::canonical_value(v))
                .map_err(ServiceError::internal)
        };
        let mut diffs = Vec::new();
        differences(
            "",
            &canonical(&record.assessment_json())?,
            &canonical(&replayed)?,
            &mut diffs,
        );
        Ok(ReplayReport {
            decision_id: id,
            identical: diffs.is_empty() && radar.as_ref().is_none_or(|r| r.track_reproduced),
            differences: diffs,
            stored_model: record.model,
            replay_model: ModelVersions::current(),
            radar,
        })
    }
}

/// The assessment of `record` computed again on `network`, in the shape of
/// the record's `assessment`.
fn reassess(
    record: &DecisionRecord,
    track: &VortexTrack,
    network: Network,
) -> Result<Value, ServiceError> {
    let inputs = record
        .inputs()
        .ok_or_else(|| ServiceError::Internal("a release has no inputs".into()))?;
    let section_id =
        record.subject.section_id.as_deref().ok_or_else(|| {
            ServiceError::Internal(format!("decision {} has no section", record.id))
        })?;
    let config = &inputs.config;
    if let RecordBody::LostVortex { lost, .. } = &record.body {
        return replay_lost(record, &network, lost, section_id);
    }
    let network: IndexedNetwork = network.into();
    let assessment = assess(track, &network, config);
    let section = assessment
        .sections
        .iter()
        .find(|s| s.section_id == section_id);
    Ok(match &record.body {
        RecordBody::Escalation { .. } => serde_json::json!({
            "section": section,
            "dynamic": replay_dynamic(track, &network, &assessment, config, section_id),
        }),
        _ => serde_json::json!({
            "design_wind_speed_ms": assessment.design_wind_speed_ms,
            "corridor": assessment.corridor,
            "section": section,
        }),
    })
}

/// A lost-vortex decision computed again: the section's geometry from the
/// stored line version, the last track, the time grown to and the kept
/// restriction from the stored inputs.
fn replay_lost(
    record: &DecisionRecord,
    network: &Network,
    lost: &LostInputs,
    section_id: &str,
) -> Result<Value, ServiceError> {
    let inputs = record
        .inputs()
        .ok_or_else(|| ServiceError::Internal("a lost-vortex decision has inputs".into()))?;
    let section = network
        .lines
        .iter()
        .flat_map(|l| &l.line.features)
        .find(|s| s.id == section_id)
        .ok_or_else(|| {
            ServiceError::Internal(format!(
                "decision {}: section `{section_id}` is not in its stored line version",
                record.id
            ))
        })?;
    let assessment = assess_lost_section(
        &inputs.track,
        section_id,
        &section.geometry.coordinates,
        &inputs.config,
        lost.grown_to,
        lost.kept.as_ref().map(|k| k.recommendation),
    );
    serde_json::to_value(assessment).map_err(ServiceError::internal)
}

/// The master data a decision's inputs name, loaded by content hash.
async fn stored_network(
    store: &dyn Store,
    inputs: &DecisionInputs,
) -> Result<Network, ServiceError> {
    let line_record = load_version(store, MasterKind::Line, &inputs.line).await?;
    let mut network = Network {
        lines: vec![LineSnapshot {
            version: inputs.line.clone(),
            line: parse_master(&line_record)?,
        }],
        ..Network::default()
    };
    for v in &inputs.rolling_stock {
        let r = load_version(store, MasterKind::RollingStock, v).await?;
        network
            .rolling_stock
            .insert(v.id.clone(), (v.clone(), parse_master(&r)?));
    }
    Ok(network)
}

async fn load_version(
    store: &dyn Store,
    kind: MasterKind,
    v: &DataVersion,
) -> Result<MasterRecord, ServiceError> {
    store
        .master_by_hash(kind, &v.id, &v.content_hash)
        .await?
        .ok_or_else(|| {
            ServiceError::Internal(format!(
                "stored decision record: {} `{}` version {} is missing",
                kind.as_str(),
                v.id,
                v.content_hash
            ))
        })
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
    assessment: &crate::ops::assess::TrackAssessment,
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
