//! The master data as tracks are assessed against it, parsed and indexed
//! once and reused while it is current.
//!
//! Several service instances may share one PostgreSQL database and an
//! administrator may change a line through any of them, so the cache is
//! checked against the database on every use: one small query for the
//! current (kind, id, version, content hash) of every document, without the
//! bodies. When that differs from the versions the cached network was
//! parsed from, the network is loaded and indexed again. A decision thus
//! always cites the versions it was computed with.
//!
//! With the network, the cache keeps the RTRI results of earlier tracks,
//! per design wind speed (successive scans of a vortex often repeat their
//! V_max): a result depends only on the rolling stock, the section's
//! attributes, V_d and the configuration, so a track at a V_d seen before
//! reuses them and gets the same answer, bit for bit. They go with the
//! network when the master data changes.

use crate::ops::assess::{
    DataVersion, IndexedNetwork, LineSnapshot, Network, TrackAssessment, assess_memoised,
};
use crate::ops::config::DecisionConfig;
use crate::ops::evaluate::EvaluationMemo;
use crate::ops::line::Line;
use crate::ops::track::VortexTrack;
use crate::physics::rolling_stock::RollingStock;
use crate::service::error::ServiceError;
use crate::service::pool::blocking;
use crate::store::{MasterKind, MasterRecord, MasterVersion, Store};
use std::collections::HashMap;
use std::ops::Deref;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

/// Design wind speeds whose results are kept per network (each a few
/// hundred cases, a few hundred kB).
const DESIGN_WINDS_KEPT: usize = 32;

/// The last network loaded, with the versions it holds.
#[derive(Default)]
pub struct NetworkCache {
    cached: Mutex<Option<Cached>>,
}

struct Cached {
    versions: Vec<MasterVersion>,
    network: Arc<CachedNetwork>,
}

/// A network snapshot, indexed, with the RTRI results computed on it.
pub struct CachedNetwork {
    network: IndexedNetwork,
    /// By the bits of V_d (None: no V_max), with the configuration they
    /// were computed under.
    memos: Mutex<HashMap<Option<u64>, (DecisionConfig, EvaluationMemo)>>,
}

impl CachedNetwork {
    fn new(network: IndexedNetwork) -> Self {
        CachedNetwork {
            network,
            memos: Mutex::default(),
        }
    }

    /// The indexed network.
    pub fn indexed(&self) -> &IndexedNetwork {
        &self.network
    }

    /// Assess `track` with the results of earlier tracks at the same V_d
    /// under the same configuration; the same answer as
    /// [`crate::ops::assess::assess`].
    pub fn assess(&self, track: &VortexTrack, config: &DecisionConfig) -> TrackAssessment {
        let key = track
            .design_wind_speed(config.vmax_uncertainty)
            .map(f64::to_bits);
        let memo = self.take_memo(key, config);
        let (assessment, memo) = assess_memoised(track, &self.network, config, memo);
        let mut memos = lock(&self.memos);
        if memos.len() >= DESIGN_WINDS_KEPT
            && let Some(evict) = memos.keys().next().copied()
        {
            memos.remove(&evict);
        }
        memos.insert(key, (config.clone(), memo));
        assessment
    }

    /// The results for `key` under `config`, taken out while in use (a
    /// concurrent track at the same V_d starts afresh).
    fn take_memo(&self, key: Option<u64>, config: &DecisionConfig) -> EvaluationMemo {
        match lock(&self.memos).remove(&key) {
            Some((computed_under, memo)) if computed_under == *config => memo,
            _ => EvaluationMemo::default(),
        }
    }
}

impl Deref for CachedNetwork {
    type Target = IndexedNetwork;

    fn deref(&self) -> &IndexedNetwork {
        &self.network
    }
}

/// Lock a mutex whose value is only ever replaced whole: a panic elsewhere
/// cannot leave it half-written.
fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

impl NetworkCache {
    /// The network of the current master data: the cached one when the
    /// database's current versions are those it was parsed from, else a
    /// freshly loaded one (which then replaces it).
    pub async fn current(&self, store: &dyn Store) -> Result<Arc<CachedNetwork>, ServiceError> {
        let current = store.current_master_versions().await?;
        if let Some(network) = self.get(&current) {
            return Ok(network);
        }
        let network = load_network(store).await?;
        // Keyed on what was loaded: a write between the two queries makes
        // the next track reload rather than use data under a wrong key.
        let versions = versions_of(&network);
        let network = blocking(move || CachedNetwork::new(IndexedNetwork::new(network))).await?;
        let network = Arc::new(network);
        tracing::info!(
            documents = versions.len(),
            "master data changed: network loaded and indexed"
        );
        *lock(&self.cached) = Some(Cached {
            versions,
            network: network.clone(),
        });
        Ok(network)
    }

    fn get(&self, current: &[MasterVersion]) -> Option<Arc<CachedNetwork>> {
        lock(&self.cached)
            .as_ref()
            .filter(|c| c.versions == current)
            .map(|c| c.network.clone())
    }
}

/// Load the current master data (every line, every rolling stock type).
pub async fn load_network(store: &dyn Store) -> Result<Network, ServiceError> {
    let mut network = Network::default();
    for r in store.list_current_master(MasterKind::Line).await? {
        network.lines.push(LineSnapshot {
            version: data_version(&r),
            line: parse_master::<Line>(&r)?,
        });
    }
    for r in store.list_current_master(MasterKind::RollingStock).await? {
        let vehicle = parse_master::<RollingStock>(&r)?;
        network
            .rolling_stock
            .insert(r.id.clone(), (data_version(&r), vehicle));
    }
    Ok(network)
}

/// The version a decision cites of a stored document.
pub fn data_version(r: &MasterRecord) -> DataVersion {
    DataVersion {
        id: r.id.clone(),
        version: r.version,
        content_hash: r.content_hash.clone(),
    }
}

/// Parse a stored master-data body (it was validated when stored).
pub fn parse_master<T: serde::de::DeserializeOwned>(r: &MasterRecord) -> Result<T, ServiceError> {
    serde_json::from_str(&r.body).map_err(|e| {
        ServiceError::Internal(format!(
            "stored master data `{}` version {} does not parse: {e}",
            r.id, r.version
        ))
    })
}

/// The versions a network holds, sorted as the store returns them.
fn versions_of(network: &Network) -> Vec<MasterVersion> {
    let version = |kind, v: &DataVersion| MasterVersion {
        kind,
        id: v.id.clone(),
        version: v.version,
        content_hash: v.content_hash.clone(),
    };
    let mut versions: Vec<MasterVersion> = network
        .lines
        .iter()
        .map(|l| version(MasterKind::Line, &l.version))
        .chain(
            network
                .rolling_stock
                .values()
                .map(|(v, _)| version(MasterKind::RollingStock, v)),
        )
        .collect();
    versions.sort();
    versions
}
