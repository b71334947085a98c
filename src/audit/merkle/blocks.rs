//! The tree of an append-only chain from cached roots of its complete
//! blocks: the leaves in blocks of [`BLOCK_LEAVES`] (a power of two), the
//! root of each complete block kept, the leaves of only the blocks a root
//! or a proof descends into.
//!
//! Why this gives the RFC 9162 tree exactly: every subtree the tree's
//! recursion (MTH, PATH, SUBPROOF) reaches starts at a multiple of the
//! smallest power of two ≥ its length (the root starts at 0; a left child
//! [s, s+k) has k a power of two dividing s; a right child starts at s + k
//! with length n − k ≤ k). So a subtree longer than a block starts on a
//! block boundary and splits at a multiple of the block, and a subtree no
//! longer than a block lies inside one block: it is either that whole block
//! (its cached root) or needs that block's leaves. A root of the tree of
//! size n then costs about n / [`BLOCK_LEAVES`] node hashes plus the leaves
//! of the last, partial block; a proof, the same plus one block's leaves.
//! The tests compare every root and proof with the in-memory tree.

use super::{Hash, ProofError, Subtrees, node_hash, root, split};
use std::collections::BTreeMap;

/// Leaves per block: 1 024 (a power of two). A block's root replaces 1 023
/// node hashes; a proof reads at most two blocks' leaves (64 KiB of hashes).
pub const BLOCK_LEAVES: usize = 1024;

/// The root of the complete block `leaves` (exactly [`BLOCK_LEAVES`]).
pub fn block_root(leaves: &[Hash]) -> Hash {
    debug_assert_eq!(leaves.len(), BLOCK_LEAVES);
    root(leaves)
}

/// A tree given by the roots of its first complete blocks and the leaves of
/// some blocks (the last, partial one and those a proof descends into).
#[derive(Debug, Default)]
pub struct BlockTree {
    /// Root of block i = leaves [i·B, (i+1)·B).
    block_roots: Vec<Hash>,
    /// Leaves of block i (all of it, or the first leaves of a partial block).
    loaded: BTreeMap<usize, Vec<Hash>>,
}

impl BlockTree {
    /// A tree whose complete blocks have the roots `block_roots`.
    pub fn new(block_roots: Vec<Hash>) -> Self {
        BlockTree {
            block_roots,
            loaded: BTreeMap::new(),
        }
    }

    /// Add the leaves of block `block` (its first leaves when it is the
    /// partial last block).
    pub fn load(&mut self, block: usize, leaves: Vec<Hash>) {
        self.loaded.insert(block, leaves);
    }
}

impl Subtrees for BlockTree {
    fn range_root(&self, start: usize, len: usize) -> Result<Hash, ProofError> {
        let unavailable = ProofError::Unavailable { start, len };
        if len > BLOCK_LEAVES {
            if !start.is_multiple_of(BLOCK_LEAVES) {
                return Err(unavailable);
            }
            let k = split(len);
            let left = self.range_root(start, k)?;
            let right = self.range_root(start + k, len - k)?;
            return Ok(node_hash(&left, &right));
        }
        let block = start / BLOCK_LEAVES;
        let offset = start % BLOCK_LEAVES;
        if offset == 0
            && len == BLOCK_LEAVES
            && let Some(r) = self.block_roots.get(block)
        {
            return Ok(*r);
        }
        self.loaded
            .get(&block)
            .and_then(|leaves| leaves.get(offset..offset + len))
            .map(root)
            .ok_or(unavailable)
    }
}

#[cfg(test)]
mod tests {
    //! Expected values: the in-memory tree (`[Hash]`), itself checked
    //! against the published Certificate Transparency vectors.
    use super::*;
    use crate::audit::merkle::{
        consistency_proof, consistency_proof_in, inclusion_proof, inclusion_proof_in, leaf_hash,
        root_in,
    };

    fn leaves(n: usize) -> Vec<Hash> {
        (0..n)
            .map(|i| leaf_hash(&(i as u64).to_be_bytes()))
            .collect()
    }

    /// The block tree of `all` with the blocks holding `leaf_indices` and
    /// the partial last block loaded.
    fn block_tree(all: &[Hash], roots: &[Hash], leaf_indices: &[usize]) -> BlockTree {
        let mut tree = BlockTree::new(roots.to_vec());
        let mut blocks: Vec<usize> = leaf_indices.iter().map(|i| i / BLOCK_LEAVES).collect();
        if !all.len().is_multiple_of(BLOCK_LEAVES) {
            blocks.push(all.len() / BLOCK_LEAVES);
        }
        for b in blocks {
            let end = ((b + 1) * BLOCK_LEAVES).min(all.len());
            tree.load(b, all[b * BLOCK_LEAVES..end].to_vec());
        }
        tree
    }

    fn roots_of(all: &[Hash]) -> Vec<Hash> {
        all.chunks_exact(BLOCK_LEAVES).map(block_root).collect()
    }

    #[test]
    fn roots_and_proofs_equal_the_in_memory_tree() {
        // Sizes around the block boundaries and powers of two of blocks.
        let all = leaves(5 * BLOCK_LEAVES + 17);
        let roots = roots_of(&all);
        for n in [
            1,
            BLOCK_LEAVES - 1,
            BLOCK_LEAVES,
            BLOCK_LEAVES + 1,
            2 * BLOCK_LEAVES,
            3 * BLOCK_LEAVES + 5,
            4 * BLOCK_LEAVES,
            5 * BLOCK_LEAVES + 17,
        ] {
            let sub = &all[..n];
            let r = &roots[..n / BLOCK_LEAVES];
            for m in [0, 1, n / 3, n / 2, n - 1, BLOCK_LEAVES.min(n - 1)]
                .into_iter()
                .filter(|&m| m < n)
            {
                let tree = block_tree(sub, r, &[m]);
                assert_eq!(root_in(&tree, n).unwrap(), root(sub), "root {n}");
                assert_eq!(
                    inclusion_proof_in(&tree, n, m).unwrap(),
                    inclusion_proof(sub, m).unwrap(),
                    "inclusion {m} in {n}"
                );
                // SUBPROOF descends to the leaf just before `from`.
                let from = m + 1;
                let tree = block_tree(sub, r, &[from - 1]);
                assert_eq!(
                    consistency_proof_in(&tree, n, from).unwrap(),
                    consistency_proof(sub, from).unwrap(),
                    "consistency {from} to {n}"
                );
            }
        }
    }

    #[test]
    fn a_block_not_loaded_is_an_error_not_a_wrong_root() {
        let all = leaves(2 * BLOCK_LEAVES + 3);
        let roots = roots_of(&all);
        let tree = BlockTree::new(roots); // the partial block is missing
        assert_eq!(
            root_in(&tree, all.len()),
            Err(ProofError::Unavailable {
                start: 2 * BLOCK_LEAVES,
                len: 3
            })
        );
        assert!(inclusion_proof_in(&tree, 2 * BLOCK_LEAVES, 5).is_err());
    }
}
