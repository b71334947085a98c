//! Signed checkpoints of the audit chain and the Merkle proofs that relate
//! them (`operations.md` §6): the head signed with the service's key, an
//! entry's inclusion in a tree of a given size, a smaller tree's consistency
//! with a larger one, and the check of a stored chain against a checkpoint
//! an auditor kept.
//!
//! The leaves are the chain entries in seq order (every row of the chain,
//! whatever its kind), read as their hash column only. Checkpoints and
//! proofs use the cached roots of complete blocks
//! ([`crate::service::chain_tree`]): after the first, a call reads the new
//! entries and at most two blocks, and hashes about n / 1 024 nodes
//! (`BENCHMARKS.md`, "Audit checkpoints"); matching a kept checkpoint reads
//! and hashes every entry.
//! The chain's links and records are checked by
//! [`Service::verify_chain`]; a checkpoint only needs the entries 1..=n to
//! be there, each with a well-formed hash.

use crate::access::Role;
use crate::audit::checkpoint::{Checkpoint, CheckpointSigner, VerifiedCheckpoint};
use crate::audit::merkle::{self, Hash};
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::chain_tree::{ChainTree, leaves_of};
use crate::service::error::ServiceError;
use serde::Serialize;
use utoipa::ToSchema;
use uuid::Uuid;

/// Who reads checkpoints and proofs: those who verify the chain (§7).
pub const CHECKPOINT_READERS: [Role; 1] = [Role::Auditor];

/// An entry's inclusion in the tree of a given size (RFC 9162 §2.1.3).
#[derive(Debug, Serialize, ToSchema)]
pub struct InclusionProofView {
    pub decision: Uuid,
    /// The entry's place in the chain; its leaf index is seq − 1.
    pub seq: i64,
    pub leaf_index: u64,
    pub tree_size: u64,
    /// The entry's chain hash: the leaf's data, hex.
    pub chain_hash: String,
    /// SHA-256(0x00 ‖ chain hash bytes), hex.
    pub leaf_hash: String,
    /// Root of the tree of size `tree_size`, hex.
    pub root_hash: String,
    /// The audit path, deepest sibling first, hex.
    pub proof: Vec<String>,
}

/// The tree of size `from` is a prefix of the tree of size `to` (RFC 9162 §2.1.4).
#[derive(Debug, Serialize, ToSchema)]
pub struct ConsistencyProofView {
    pub from: u64,
    pub to: u64,
    /// Root of the tree of size `from`, hex: compare with a kept checkpoint.
    pub from_root: String,
    /// Root of the tree of size `to`, hex.
    pub to_root: String,
    /// The consistency path, hex.
    pub proof: Vec<String>,
}

/// How the stored chain compares with a verified checkpoint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CheckpointMatch {
    /// The first `tree_size` entries have the checkpoint's root.
    Consistent { chain_size: u64 },
    /// The chain has fewer entries than the checkpoint covers.
    Truncated { chain_size: u64, tree_size: u64 },
    /// The first `tree_size` entries have another root.
    Rewritten { tree_size: u64, root_hash: String },
}

fn hex_proof(proof: &[Hash]) -> Vec<String> {
    proof.iter().map(hex::encode).collect()
}

impl Service {
    /// The signer, or why there is none.
    fn signer(&self) -> Result<&CheckpointSigner, ServiceError> {
        self.checkpoints.as_deref().ok_or_else(|| {
            ServiceError::NotConfigured(
                "checkpoint signing is not configured: start the service with \
                 TG_CHECKPOINT_KEY_FILE (see docs/audit.md)"
                    .into(),
            )
        })
    }

    /// A signed checkpoint of the chain's head (auditors).
    pub async fn checkpoint(&self, actor: &Actor) -> Result<Checkpoint, ServiceError> {
        actor.require(&CHECKPOINT_READERS)?;
        let signer = self.signer()?;
        let chain = self.chain_tree(u64::MAX, &[]).await?;
        let root =
            merkle::root_in(&chain.tree, chain.size as usize).map_err(ServiceError::internal)?;
        let checkpoint = signer.sign(chain.size, &root, crate::store::now_utc_millis());
        tracing::info!(
            tree_size = checkpoint.tree_size,
            root_hash = %checkpoint.root_hash,
            "audit checkpoint signed"
        );
        Ok(checkpoint)
    }

    /// The inclusion proof of a decision in the tree of size `tree_size`
    /// (auditors).
    pub async fn inclusion_proof(
        &self,
        actor: &Actor,
        decision: Uuid,
        tree_size: u64,
    ) -> Result<InclusionProofView, ServiceError> {
        actor.require(&CHECKPOINT_READERS)?;
        if tree_size == 0 {
            return Err(ServiceError::invalid("/tree_size", "must be at least 1"));
        }
        let d = self
            .store
            .decision(decision)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no decision {decision}")))?;
        let index = u64::try_from(d.seq - 1).map_err(ServiceError::internal)?;
        if index >= tree_size {
            return Err(ServiceError::invalid(
                "/tree_size",
                format!(
                    "decision {decision} is entry {}: not in a tree of size {tree_size}",
                    d.seq
                ),
            ));
        }
        let chain = self.tree_of_size(tree_size, &[index], "/tree_size").await?;
        let size = tree_size as usize;
        let proof = merkle::inclusion_proof_in(&chain.tree, size, index as usize)
            .map_err(ServiceError::internal)?;
        let root = merkle::root_in(&chain.tree, size).map_err(ServiceError::internal)?;
        Ok(InclusionProofView {
            decision,
            seq: d.seq,
            leaf_index: index,
            tree_size,
            leaf_hash: hex::encode(chain.leaf(index)?),
            chain_hash: d.hash,
            root_hash: hex::encode(root),
            proof: hex_proof(&proof),
        })
    }

    /// The consistency proof from the tree of size `from` to the tree of
    /// size `to` (auditors).
    pub async fn consistency_proof(
        &self,
        actor: &Actor,
        from: u64,
        to: u64,
    ) -> Result<ConsistencyProofView, ServiceError> {
        actor.require(&CHECKPOINT_READERS)?;
        if from == 0 {
            return Err(ServiceError::invalid("/from", "must be at least 1"));
        }
        if from > to {
            return Err(ServiceError::invalid(
                "/to",
                format!("must be at least `from` ({from})"),
            ));
        }
        let chain = self.tree_of_size(to, &[from - 1], "/to").await?;
        let proof = merkle::consistency_proof_in(&chain.tree, to as usize, from as usize)
            .map_err(ServiceError::internal)?;
        let root = |size: u64| {
            merkle::root_in(&chain.tree, size as usize)
                .map(hex::encode)
                .map_err(ServiceError::internal)
        };
        Ok(ConsistencyProofView {
            from,
            to,
            from_root: root(from)?,
            to_root: root(to)?,
            proof: hex_proof(&proof),
        })
    }

    /// The tree of size `size` with the blocks of `leaf_indices` loaded, or
    /// an invalid `pointer` when the chain is shorter.
    async fn tree_of_size(
        &self,
        size: u64,
        leaf_indices: &[u64],
        pointer: &str,
    ) -> Result<ChainTree, ServiceError> {
        let chain = self.chain_tree(size, leaf_indices).await?;
        if chain.size < size {
            return Err(ServiceError::invalid(
                pointer,
                format!("the chain has {} entries, fewer than {size}", chain.size),
            ));
        }
        Ok(chain)
    }

    /// Compare the stored chain with a checkpoint whose signature the
    /// caller has verified with the auditor's key (auditors).
    pub async fn match_checkpoint(
        &self,
        actor: &Actor,
        checkpoint: &VerifiedCheckpoint,
    ) -> Result<CheckpointMatch, ServiceError> {
        actor.require(&CHECKPOINT_READERS)?;
        let leaves = leaves_of(&self.chain_entries(0, u64::MAX).await?);
        let chain_size = leaves.len() as u64;
        let tree_size = checkpoint.tree_size();
        if chain_size < tree_size {
            return Ok(CheckpointMatch::Truncated {
                chain_size,
                tree_size,
            });
        }
        let root = merkle::root(&leaves[..tree_size as usize]);
        if root != *checkpoint.root() {
            return Ok(CheckpointMatch::Rewritten {
                tree_size,
                root_hash: hex::encode(root),
            });
        }
        Ok(CheckpointMatch::Consistent { chain_size })
    }
}
