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

use crate::api::physics::blocking;
use crate::api::problem::ApiError;
use crate::api::tracks::load_network;
use crate::ops::assess::{DataVersion, IndexedNetwork, Network};
use crate::store::{MasterKind, MasterVersion, Store};
use std::sync::{Arc, Mutex};

/// The last network loaded, with the versions it holds.
#[derive(Default)]
pub struct NetworkCache {
    cached: Mutex<Option<Cached>>,
}

struct Cached {
    versions: Vec<MasterVersion>,
    network: Arc<IndexedNetwork>,
}

impl NetworkCache {
    /// The network of the current master data: the cached one when the
    /// database's current versions are those it was parsed from, else a
    /// freshly loaded one (which then replaces it).
    pub async fn current(&self, store: &dyn Store) -> Result<Arc<IndexedNetwork>, ApiError> {
        let current = store.current_master_versions().await?;
        if let Some(network) = self.get(&current) {
            return Ok(network);
        }
        let network = load_network(store).await?;
        // Keyed on what was loaded: a write between the two queries makes
        // the next track reload rather than use data under a wrong key.
        let versions = versions_of(&network);
        let network = Arc::new(blocking(move || IndexedNetwork::new(network)).await?);
        tracing::info!(
            documents = versions.len(),
            "master data changed: network loaded and indexed"
        );
        *self.lock() = Some(Cached {
            versions,
            network: network.clone(),
        });
        Ok(network)
    }

    fn get(&self, current: &[MasterVersion]) -> Option<Arc<IndexedNetwork>> {
        self.lock()
            .as_ref()
            .filter(|c| c.versions == current)
            .map(|c| c.network.clone())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<Cached>> {
        // The guarded value is replaced whole: a panic elsewhere cannot
        // leave it half-written.
        self.cached.lock().unwrap_or_else(|e| e.into_inner())
    }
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
