//! The Merkle tree of the audit chain as checkpoints and proofs read it:
//! the roots of the chain's complete blocks of [`BLOCK_LEAVES`] entries,
//! kept by this instance once read (an append-only chain never changes
//! them), and the entries of the blocks a root or a proof descends into,
//! read from the store on each call ([`crate::audit::merkle::blocks`]).
//!
//! The first checkpoint after start reads the whole chain once; each later
//! call reads the entries appended since, the last cached entry again (a
//! truncation below it is a conflict, never a smaller tree), and at most two
//! blocks of entries, whose roots are compared with the cached ones (an
//! entry changed since it was read is a conflict). Every instance keeps its
//! own cache, derived only from the shared chain. The auditor's check of a
//! stored chain against a kept checkpoint does not use it: it reads every
//! entry ([`Service::match_checkpoint`]).

use crate::audit::merkle::blocks::{BLOCK_LEAVES, BlockTree, block_root};
use crate::audit::merkle::{Hash, Subtrees, leaf_hash};
use crate::service::app::Service;
use crate::service::block_cache::CachedBlocks;
use crate::service::error::ServiceError;
use std::collections::BTreeSet;

/// The tree of the chain's first `size` entries, with the blocks a call
/// asked for loaded.
pub(super) struct ChainTree {
    pub size: u64,
    pub tree: BlockTree,
}

impl ChainTree {
    /// The leaf hash of entry `index` + 1 (a loaded block's).
    pub fn leaf(&self, index: u64) -> Result<Hash, ServiceError> {
        self.tree
            .range_root(index as usize, 1)
            .map_err(ServiceError::internal)
    }
}

/// The Merkle leaves of chain entries given by their chain hashes.
pub(super) fn leaves_of(entries: &[Hash]) -> Vec<Hash> {
    entries.iter().map(|e| leaf_hash(e)).collect()
}

fn seq(n: u64) -> i64 {
    i64::try_from(n).unwrap_or(i64::MAX)
}

impl Service {
    /// The chain hashes of the entries with `after` < seq ≤ `up_to` (fewer
    /// when the chain is shorter). A missing seq or a malformed hash is a
    /// conflict naming it: no tree is built over a chain with a hole.
    pub(super) async fn chain_entries(
        &self,
        after: u64,
        up_to: u64,
    ) -> Result<Vec<Hash>, ServiceError> {
        let rows = self.store.chain_hashes(seq(after), seq(up_to)).await?;
        let mut entries = Vec::with_capacity(rows.len());
        for (expected, (seq, hash)) in (seq(after) + 1..).zip(rows) {
            if seq != expected {
                return Err(ServiceError::Conflict(format!(
                    "the audit chain has a gap: entry {expected} is missing (next is {seq})"
                )));
            }
            let bytes: Hash = hex::decode(&hash)
                .ok()
                .and_then(|b| b.try_into().ok())
                .ok_or_else(|| {
                    ServiceError::Conflict(format!(
                        "the audit chain's entry {seq} has a malformed hash"
                    ))
                })?;
            entries.push(bytes);
        }
        Ok(entries)
    }

    /// The tree of the chain's first `up_to` entries (all of them when the
    /// chain is shorter), with the blocks holding `leaf_indices` loaded.
    pub(super) async fn chain_tree(
        &self,
        up_to: u64,
        leaf_indices: &[u64],
    ) -> Result<ChainTree, ServiceError> {
        let (size, roots) = {
            let mut cache = self.chain_blocks.lock().await;
            let size = if up_to <= cache.covered() {
                up_to
            } else {
                self.extend_blocks(&mut cache, up_to).await?
            };
            (size, cache.roots[..size as usize / BLOCK_LEAVES].to_vec())
        };
        let mut blocks: BTreeSet<u64> = leaf_indices
            .iter()
            .filter(|&&i| i < size)
            .map(|i| i / BLOCK_LEAVES as u64)
            .collect();
        if !size.is_multiple_of(BLOCK_LEAVES as u64) {
            blocks.insert(size / BLOCK_LEAVES as u64);
        }
        let mut tree = BlockTree::new(roots);
        for block in blocks {
            let leaves = self.block_leaves(block, size, &tree).await?;
            tree.load(block as usize, leaves);
        }
        Ok(ChainTree { size, tree })
    }

    /// Cache the roots of the complete blocks up to entry `up_to`; the
    /// chain's size up to `up_to`.
    async fn extend_blocks(
        &self,
        cache: &mut CachedBlocks,
        up_to: u64,
    ) -> Result<u64, ServiceError> {
        let covered = cache.covered();
        let mut entries = self.chain_entries(covered.saturating_sub(1), up_to).await?;
        if let Some(last) = cache.last_entry {
            if entries.first() != Some(&last) {
                return Err(ServiceError::Conflict(format!(
                    "the audit chain's entry {covered} is missing or changed since this \
                     instance read it"
                )));
            }
            entries.remove(0);
        }
        let leaves = leaves_of(&entries);
        let complete = leaves.len() / BLOCK_LEAVES;
        cache
            .roots
            .extend(leaves.chunks_exact(BLOCK_LEAVES).map(block_root));
        if complete > 0 {
            cache.last_entry = Some(entries[complete * BLOCK_LEAVES - 1]);
        }
        Ok(covered + leaves.len() as u64)
    }

    /// The leaves of block `block` of the tree of size `size`, read again;
    /// a complete block must still have its cached root.
    async fn block_leaves(
        &self,
        block: u64,
        size: u64,
        tree: &BlockTree,
    ) -> Result<Vec<Hash>, ServiceError> {
        let first = block * BLOCK_LEAVES as u64;
        let end = (first + BLOCK_LEAVES as u64).min(size);
        let leaves = leaves_of(&self.chain_entries(first, end).await?);
        let changed = || {
            ServiceError::Conflict(format!(
                "the audit chain's entries {}..={end} are missing or changed since this \
                 instance read them",
                first + 1
            ))
        };
        if leaves.len() as u64 != end - first {
            return Err(changed());
        }
        if leaves.len() == BLOCK_LEAVES {
            let cached = tree.range_root(first as usize, BLOCK_LEAVES);
            if cached.ok() != Some(block_root(&leaves)) {
                return Err(changed());
            }
        }
        Ok(leaves)
    }
}
