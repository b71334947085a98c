//! `tornado-guard serve --demo`: load the shipped sample line and rolling
//! stock (`reference-data.md` §4, fictional and representative) into the
//! database, only when asked and idempotently, and create a token per role.

use crate::access::Role;
use crate::canonical::{canonical_json, sha256_hex};
use crate::ops::line::Line;
use crate::physics::rolling_stock::RollingStock;
use crate::store::{
    MasterKind, MasterPut, MasterWrite, Store, StoreError, new_token, now_utc_millis,
};
use uuid::Uuid;

/// The demo line's id.
pub const DEMO_LINE_ID: &str = "coastal";

const ROLLING_STOCK: [&str; 2] = [
    include_str!("../data/rolling-stock/commuter-lead-car.json"),
    include_str!("../data/rolling-stock/shinkansen-car.json"),
];
const LINE: &str = include_str!("../data/lines/coastal-line.json");

/// What loading did to one document.
#[derive(Debug, Clone, PartialEq)]
pub enum Loaded {
    Created,
    /// The same version is already stored.
    AlreadyThere,
    /// Another version is stored: left as it is (operator data wins).
    KeptOther {
        version: i64,
    },
}

/// The outcome of loading the demo data.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoData {
    pub documents: Vec<(MasterKind, String, Loaded)>,
    /// One new token per role, shown once.
    pub tokens: Vec<(Role, String)>,
}

/// Writes by the demo loader are attributed to the nil token id.
const DEMO_ACTOR: Uuid = Uuid::nil();

async fn put_once<T: serde::Serialize>(
    store: &dyn Store,
    kind: MasterKind,
    id: &str,
    document: &T,
    section_ids: &[String],
) -> Result<Loaded, StoreError> {
    let body = canonical_json(document).map_err(|e| StoreError::Internal(e.to_string()))?;
    let hash = sha256_hex(&body);
    if let Some(current) = store.current_master(kind, id).await? {
        return Ok(if current.content_hash == hash {
            Loaded::AlreadyThere
        } else {
            Loaded::KeptOther {
                version: current.version,
            }
        });
    }
    let put = store
        .put_master(&MasterWrite {
            kind,
            id,
            body: &body,
            content_hash: &hash,
            expected_hash: None,
            section_ids,
            created_at: now_utc_millis(),
            created_by: DEMO_ACTOR,
        })
        .await?;
    Ok(match put {
        MasterPut::Created(_) => Loaded::Created,
        MasterPut::Updated(r) | MasterPut::Unchanged(r) => Loaded::KeptOther { version: r.version },
    })
}

/// Load the demo data and create a token per role.
pub async fn load(store: &dyn Store) -> Result<DemoData, StoreError> {
    let mut documents = Vec::new();
    for text in ROLLING_STOCK {
        let vehicle = RollingStock::from_json(text)
            .map_err(|e| StoreError::Internal(format!("shipped rolling stock: {e}")))?;
        let outcome = put_once(store, MasterKind::RollingStock, &vehicle.id, &vehicle, &[]).await?;
        documents.push((MasterKind::RollingStock, vehicle.id.clone(), outcome));
    }
    let line: Line = serde_json::from_str(LINE)
        .map_err(|e| StoreError::Internal(format!("shipped line: {e}")))?;
    line.validate()
        .map_err(|e| StoreError::Internal(format!("shipped line: {e:?}")))?;
    let sections: Vec<String> = line.features.iter().map(|s| s.id.clone()).collect();
    let outcome = put_once(store, MasterKind::Line, DEMO_LINE_ID, &line, &sections).await?;
    documents.push((MasterKind::Line, DEMO_LINE_ID.to_string(), outcome));
    let mut tokens = Vec::new();
    for role in Role::ALL {
        let (record, token) = new_token(&format!("demo {role}"), role);
        store.insert_token(&record).await?;
        tokens.push((role, token));
    }
    Ok(DemoData { documents, tokens })
}

/// The instructions printed after loading, with the tokens.
pub fn instructions(data: &DemoData, base_url: &str) -> String {
    let mut out = String::from(
        "tornado-guard demo: the fictional sample line `coastal` and the shipped rolling stock are loaded\n",
    );
    for (kind, id, loaded) in &data.documents {
        out.push_str(&format!("  {} {id}: {loaded:?}\n", kind.as_str()));
    }
    out.push_str("Tokens (shown once):\n");
    for (role, token) in &data.tokens {
        out.push_str(&format!("  {:<10} {token}\n", role.as_str()));
    }
    let dispatcher = data
        .tokens
        .iter()
        .find(|(r, _)| *r == Role::Dispatcher)
        .map(|(_, t)| t.as_str())
        .unwrap_or("");
    let operator = data
        .tokens
        .iter()
        .find(|(r, _)| *r == Role::Operator)
        .map(|(_, t)| t.as_str())
        .unwrap_or("");
    out.push_str(&format!(
        "Submit a sample track (`retime` moves it to now; tracks more than 10 min off the server clock are rejected):\n  \
         cargo run --release -q -- retime data/tracks/crossing-bridge.json | \\\n    \
         curl -s -X POST -H 'Authorization: Bearer {dispatcher}' -H 'content-type: application/json' --data @- {base_url}/v1/vortex-tracks\n  \
         (also data/tracks/parallel.json, missing.json, dissipating.json; add \"dynamic_check\": true for the 42-DOF check,\n   \
         then poll the answer's dynamic_check.href with the operator token)\n\
         Read a section's status:\n  \
         curl -s -H 'Authorization: Bearer {operator}' {base_url}/v1/sections/CL-05/status\n"
    ));
    out
}
