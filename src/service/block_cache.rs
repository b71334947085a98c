//! The roots of the audit chain's complete blocks of [`BLOCK_LEAVES`]
//! entries that this instance has read (`service::chain_tree` reads and
//! extends them; `audit::merkle::blocks` says why they suffice).

use crate::audit::merkle::Hash;
use crate::audit::merkle::blocks::BLOCK_LEAVES;
use tokio::sync::Mutex;

/// The roots of the chain's complete blocks this instance has read.
#[derive(Debug, Default)]
pub struct ChainBlocks {
    inner: Mutex<CachedBlocks>,
}

impl ChainBlocks {
    /// The cached blocks, for one call at a time.
    pub(super) async fn lock(&self) -> tokio::sync::MutexGuard<'_, CachedBlocks> {
        self.inner.lock().await
    }
}

#[derive(Debug, Default)]
pub(super) struct CachedBlocks {
    /// Root of block i: the leaves of the entries i·B + 1 ..= (i+1)·B.
    pub(super) roots: Vec<Hash>,
    /// The chain hash of the last entry of the last cached block.
    pub(super) last_entry: Option<Hash>,
}

impl CachedBlocks {
    /// The entries the cached blocks cover: 1 ..= covered.
    pub(super) fn covered(&self) -> u64 {
        (self.roots.len() * BLOCK_LEAVES) as u64
    }
}
