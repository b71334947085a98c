//! Signed checkpoints of the audit chain and the Merkle proofs that relate
//! them (`operations.md` §6): the head signed with the service's key, an
//! entry's inclusion in a tree of a given size, a smaller tree's consistency
//! with a larger one, and the check of a stored chain against a checkpoint
//! an auditor kept.
//!
//! The leaves are the chain entries in seq order (every row of the chain,
//! whatever its kind), read as their hash column only: building the tree
//! of size n reads n hashes and computes about 2n SHA-256 (`BENCHMARKS.md`).
//! The chain's links and records are checked by
//! [`Service::verify_chain`]; a checkpoint only needs the entries 1..=n to
//! be there, each with a well-formed hash.

use crate::access::Role;
use crate::audit::checkpoint::{Checkpoint, CheckpointSigner, VerifiedCheckpoint};
use crate::audit::merkle::{self, Hash};
use crate::service::actor::Actor;
use crate::service::app::Service;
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

fn size_of(leaves: &[Hash]) -> u64 {
    leaves.len() as u64
}

impl Service {
    /// The leaf hashes of the chain's first `up_to` entries (all of them
    /// when the chain is shorter). A missing seq or a malformed hash is a
    /// conflict naming it: no tree is built over a chain with a hole.
    async fn chain_leaves(&self, up_to: u64) -> Result<Vec<Hash>, ServiceError> {
        let rows = self
            .store
            .chain_hashes(i64::try_from(up_to).unwrap_or(i64::MAX))
            .await?;
        let mut leaves = Vec::with_capacity(rows.len());
        for (expected, (seq, hash)) in (1i64..).zip(rows) {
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
            leaves.push(merkle::leaf_hash(&bytes));
        }
        Ok(leaves)
    }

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
        let leaves = self.chain_leaves(u64::MAX).await?;
        let checkpoint = signer.sign(
            size_of(&leaves),
            &merkle::root(&leaves),
            crate::store::now_utc_millis(),
        );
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
        let leaves = self.tree_of_size(tree_size, "/tree_size").await?;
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
        let proof =
            merkle::inclusion_proof(&leaves, index as usize).map_err(ServiceError::internal)?;
        Ok(InclusionProofView {
            decision,
            seq: d.seq,
            leaf_index: index,
            tree_size,
            leaf_hash: hex::encode(leaves[index as usize]),
            chain_hash: d.hash,
            root_hash: hex::encode(merkle::root(&leaves)),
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
        let leaves = self.tree_of_size(to, "/to").await?;
        let proof =
            merkle::consistency_proof(&leaves, from as usize).map_err(ServiceError::internal)?;
        Ok(ConsistencyProofView {
            from,
            to,
            from_root: hex::encode(merkle::root(&leaves[..from as usize])),
            to_root: hex::encode(merkle::root(&leaves)),
            proof: hex_proof(&proof),
        })
    }

    /// The leaves of the tree of size `size`, or an invalid `pointer` when
    /// the chain is shorter.
    async fn tree_of_size(&self, size: u64, pointer: &str) -> Result<Vec<Hash>, ServiceError> {
        let leaves = self.chain_leaves(size).await?;
        if size_of(&leaves) < size {
            return Err(ServiceError::invalid(
                pointer,
                format!("the chain has {} entries, fewer than {size}", leaves.len()),
            ));
        }
        Ok(leaves)
    }

    /// Compare the stored chain with a checkpoint whose signature the
    /// caller has verified with the auditor's key (auditors).
    pub async fn match_checkpoint(
        &self,
        actor: &Actor,
        checkpoint: &VerifiedCheckpoint,
    ) -> Result<CheckpointMatch, ServiceError> {
        actor.require(&CHECKPOINT_READERS)?;
        let leaves = self.chain_leaves(u64::MAX).await?;
        let chain_size = size_of(&leaves);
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
