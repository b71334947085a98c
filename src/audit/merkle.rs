//! The Merkle tree over the audit chain, as Certificate Transparency v2
//! defines it (RFC 9162 §2.1, the same tree as RFC 6962 §2.1), with SHA-256:
//!
//! - MTH({}) = SHA-256() (the empty string),
//! - leaf: MTH({d₀}) = SHA-256(0x00 ‖ d₀),
//! - node: MTH(D[n]) = SHA-256(0x01 ‖ MTH(D[0:k]) ‖ MTH(D[k:n])), with k the
//!   largest power of two smaller than n.
//!
//! The leaves of the audit tree are the chain entries in `seq` order; the
//! leaf data of an entry is its 32-byte chain hash (`hash` column). The tree
//! over the first n entries is the tree of size n; a signed checkpoint
//! ([`crate::audit::checkpoint`]) states n and its root.
//!
//! Inclusion proofs (the audit path, §2.1.3.1) show that an entry is leaf m
//! of the tree of size n; consistency proofs (§2.1.4.1) show that the tree of
//! size m is a prefix of the tree of size n. Their verification follows
//! §2.1.3.2 and §2.1.4.2 step by step. A proof binds its leaf to a root; the
//! root is bound to its size only by the signed checkpoint (a proof for one
//! size can compute the same root under another size), so a verifier always
//! compares against a root it got together with its size.
//!
//! Written by hand: the crates that implement RFC 6962 (`ct-merkle`, the only
//! maintained one with both proofs) build proofs over an in-memory tree of
//! leaf values or over node indices the caller must fetch, and depend on
//! `digest` 0.11 (this crate is on `sha2` 0.10). The code here is small,
//! pure and tested against the published Certificate Transparency vectors.
//! Building a root or a proof over n leaves hashes each node once: O(n)
//! hashes, recursion depth ⌈log₂ n⌉. The proofs are written over
//! [`Subtrees`], so that [`blocks`] can answer them from the cached roots of
//! complete blocks of leaves, which an append-only chain never changes.

use sha2::{Digest, Sha256};

/// A SHA-256 value: a leaf hash, a node hash or a root.
pub type Hash = [u8; 32];

/// MTH({}): the root of the empty tree, SHA-256 of the empty string.
pub fn empty_root() -> Hash {
    Sha256::digest([]).into()
}

/// The hash of a leaf: SHA-256(0x00 ‖ data).
pub fn leaf_hash(data: &[u8]) -> Hash {
    let mut h = Sha256::new();
    h.update([0x00]);
    h.update(data);
    h.finalize().into()
}

/// The hash of an interior node: SHA-256(0x01 ‖ left ‖ right).
pub fn node_hash(left: &Hash, right: &Hash) -> Hash {
    let mut h = Sha256::new();
    h.update([0x01]);
    h.update(left);
    h.update(right);
    h.finalize().into()
}

/// The largest power of two smaller than `n` (n ≥ 2).
fn split(n: usize) -> usize {
    debug_assert!(n >= 2);
    1 << (usize::BITS - 1 - (n - 1).leading_zeros())
}

/// MTH over leaves given by their leaf hashes ([`leaf_hash`] of each entry).
pub fn root(leaves: &[Hash]) -> Hash {
    match leaves.len() {
        0 => empty_root(),
        1 => leaves[0],
        n => {
            let k = split(n);
            node_hash(&root(&leaves[..k]), &root(&leaves[k..]))
        }
    }
}

/// Why a proof cannot be built or does not verify.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProofError {
    #[error("leaf index {index} is not in a tree of size {size}")]
    IndexOutOfRange { index: u64, size: u64 },
    #[error("a consistency proof goes from a smaller tree to a larger one: {from} > {to}")]
    SizesOutOfOrder { from: u64, to: u64 },
    #[error("the proof has the wrong number of hashes for these sizes")]
    WrongLength,
    #[error("the proof does not lead to the given root")]
    RootMismatch,
    #[error("the subtree of {len} leaves from leaf {start} is not available")]
    Unavailable { start: usize, len: usize },
}

/// Where the roots of a tree's subtrees come from: all the leaves in memory
/// (`[Hash]`, O(n) a root), or cached roots of complete blocks
/// ([`blocks::BlockTree`], O(n / block) a root).
pub trait Subtrees {
    /// MTH of the `len` ≥ 1 leaves from leaf `start`. Every range the
    /// functions below ask for is a subtree of the RFC's tree: `start` is a
    /// multiple of the smallest power of two ≥ `len`.
    fn range_root(&self, start: usize, len: usize) -> Result<Hash, ProofError>;
}

impl Subtrees for [Hash] {
    fn range_root(&self, start: usize, len: usize) -> Result<Hash, ProofError> {
        start
            .checked_add(len)
            .and_then(|end| self.get(start..end))
            .map(root)
            .ok_or(ProofError::Unavailable { start, len })
    }
}

/// The inclusion proof of leaf `index` in the tree over `leaves`:
/// PATH(m, D[n]) of RFC 9162 §2.1.3.1, the deepest sibling first.
pub fn inclusion_proof(leaves: &[Hash], index: usize) -> Result<Vec<Hash>, ProofError> {
    inclusion_proof_in(leaves, leaves.len(), index)
}

/// The inclusion proof of leaf `index` in the tree of size `size` whose
/// subtree roots `tree` gives.
pub fn inclusion_proof_in<S: Subtrees + ?Sized>(
    tree: &S,
    size: usize,
    index: usize,
) -> Result<Vec<Hash>, ProofError> {
    if index >= size {
        return Err(ProofError::IndexOutOfRange {
            index: index as u64,
            size: size as u64,
        });
    }
    let mut proof = Vec::new();
    path(tree, index, 0, size, &mut proof)?;
    Ok(proof)
}

/// PATH(m, D[start:start+n]), appended to `out`.
fn path<S: Subtrees + ?Sized>(
    tree: &S,
    m: usize,
    start: usize,
    n: usize,
    out: &mut Vec<Hash>,
) -> Result<(), ProofError> {
    if n <= 1 {
        return Ok(());
    }
    let k = split(n);
    if m < k {
        path(tree, m, start, k, out)?;
        out.push(tree.range_root(start + k, n - k)?);
    } else {
        path(tree, m - k, start + k, n - k, out)?;
        out.push(tree.range_root(start, k)?);
    }
    Ok(())
}

/// The consistency proof from the tree of size `from` to the tree over
/// `leaves`: PROOF(m, D[n]) of RFC 9162 §2.1.4.1 (empty when m = 0 or m = n).
pub fn consistency_proof(leaves: &[Hash], from: usize) -> Result<Vec<Hash>, ProofError> {
    consistency_proof_in(leaves, leaves.len(), from)
}

/// The consistency proof from the tree of size `from` to the tree of size
/// `to` whose subtree roots `tree` gives.
pub fn consistency_proof_in<S: Subtrees + ?Sized>(
    tree: &S,
    to: usize,
    from: usize,
) -> Result<Vec<Hash>, ProofError> {
    if from > to {
        return Err(ProofError::SizesOutOfOrder {
            from: from as u64,
            to: to as u64,
        });
    }
    let mut proof = Vec::new();
    if from > 0 {
        subproof(tree, from, 0, to, true, &mut proof)?;
    }
    Ok(proof)
}

/// SUBPROOF(m, D[start:start+n], b), appended to `out`.
fn subproof<S: Subtrees + ?Sized>(
    tree: &S,
    m: usize,
    start: usize,
    n: usize,
    whole: bool,
    out: &mut Vec<Hash>,
) -> Result<(), ProofError> {
    if m == n {
        if !whole {
            out.push(tree.range_root(start, n)?);
        }
        return Ok(());
    }
    let k = split(n);
    if m <= k {
        subproof(tree, m, start, k, whole, out)?;
        out.push(tree.range_root(start + k, n - k)?);
    } else {
        subproof(tree, m - k, start + k, n - k, false, out)?;
        out.push(tree.range_root(start, k)?);
    }
    Ok(())
}

/// MTH of the tree of size `size` whose subtree roots `tree` gives.
pub fn root_in<S: Subtrees + ?Sized>(tree: &S, size: usize) -> Result<Hash, ProofError> {
    if size == 0 {
        return Ok(empty_root());
    }
    tree.range_root(0, size)
}

/// Verify that `leaf` (a leaf hash) is leaf `index` of the tree of size
/// `size` whose root is `root` (RFC 9162 §2.1.3.2).
pub fn verify_inclusion(
    leaf: &Hash,
    index: u64,
    size: u64,
    proof: &[Hash],
    root: &Hash,
) -> Result<(), ProofError> {
    if index >= size {
        return Err(ProofError::IndexOutOfRange { index, size });
    }
    let (mut f, mut s) = (index, size - 1);
    let mut r = *leaf;
    for p in proof {
        if s == 0 {
            return Err(ProofError::WrongLength);
        }
        if f & 1 == 1 || f == s {
            r = node_hash(p, &r);
            while f & 1 == 0 && f != 0 {
                f >>= 1;
                s >>= 1;
            }
        } else {
            r = node_hash(&r, p);
        }
        f >>= 1;
        s >>= 1;
    }
    if s != 0 {
        return Err(ProofError::WrongLength);
    }
    if r != *root {
        return Err(ProofError::RootMismatch);
    }
    Ok(())
}

/// Verify that the tree of size `from` with root `from_root` is a prefix of
/// the tree of size `to` with root `to_root` (RFC 9162 §2.1.4.2; the cases
/// the RFC leaves to the caller: from = to needs an empty proof and equal
/// roots, from = 0 an empty proof and the empty tree's root).
pub fn verify_consistency(
    from: u64,
    to: u64,
    from_root: &Hash,
    to_root: &Hash,
    proof: &[Hash],
) -> Result<(), ProofError> {
    if from > to {
        return Err(ProofError::SizesOutOfOrder { from, to });
    }
    if from == 0 || from == to {
        if !proof.is_empty() {
            return Err(ProofError::WrongLength);
        }
        let expected = if from == 0 { empty_root() } else { *to_root };
        return if *from_root == expected {
            Ok(())
        } else {
            Err(ProofError::RootMismatch)
        };
    }
    // Step 1: an empty proof fails. Step 2: a power-of-two `from` is a
    // complete subtree whose root starts the path.
    if proof.is_empty() {
        return Err(ProofError::WrongLength);
    }
    let mut path: Vec<Hash> = Vec::with_capacity(proof.len() + 1);
    if from.is_power_of_two() {
        path.push(*from_root);
    }
    path.extend_from_slice(proof);
    let Some((first, rest)) = path.split_first() else {
        return Err(ProofError::WrongLength);
    };
    // Steps 3 and 4.
    let (mut f, mut s) = (from - 1, to - 1);
    while f & 1 == 1 {
        f >>= 1;
        s >>= 1;
    }
    // Steps 5 and 6.
    let (mut fr, mut sr) = (*first, *first);
    for c in rest {
        if s == 0 {
            return Err(ProofError::WrongLength);
        }
        if f & 1 == 1 || f == s {
            fr = node_hash(c, &fr);
            sr = node_hash(c, &sr);
            while f & 1 == 0 && f != 0 {
                f >>= 1;
                s >>= 1;
            }
        } else {
            sr = node_hash(&sr, c);
        }
        f >>= 1;
        s >>= 1;
    }
    // Step 7.
    if s != 0 {
        return Err(ProofError::WrongLength);
    }
    if fr != *from_root || sr != *to_root {
        return Err(ProofError::RootMismatch);
    }
    Ok(())
}

pub mod blocks;

#[cfg(test)]
mod tests;
