//! The Merkle tree against the published RFC 6962 vectors, and properties
//! of every proof up to 64 leaves.
//!
//! Vectors: the eight-leaf set of Certificate Transparency, as published in
//! `github.com/transparency-dev/merkle` (`testonly/constants.go`:
//! `LeafInputs`, `RootHashes`; `proof/verify_test.go`: `inclusionProofs`,
//! `consistencyProofs`), first in Google's `certificate-transparency`
//! `merkle_tree_test.cc`.

use super::*;
use proptest::prelude::*;

fn h(hex: &str) -> Hash {
    hex::decode(hex).unwrap().try_into().unwrap()
}

/// `LeafInputs()`.
const LEAF_INPUTS: [&str; 8] = [
    "",
    "00",
    "10",
    "2021",
    "3031",
    "40414243",
    "5051525354555657",
    "606162636465666768696a6b6c6d6e6f",
];

/// `RootHashes()`: the root of the tree of size n at index n.
const ROOTS: [&str; 9] = [
    "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
    "6e340b9cffb37a989ca544e6bb780a2c78901d3fb33738768511a30617afa01d",
    "fac54203e7cc696cf0dfcb42c92a1d9dbaf70ad9e621f4bd8d98662f00e3c125",
    "aeb6bcfe274b70a14fb067a5e5578264db0fa9b51af5e0ba159158f329e06e77",
    "d37ee418976dd95753c1c73862b9398fa2a2cf9b4ff0fdfe8b30cd95209614b7",
    "4e3bbb1f7b478dcfe71fb631631519a3bca12c9aefca1612bfce4c13a86264d4",
    "76e67dadbcdf1e10e1b74ddc608abd2f98dfb16fbce75277b5232a127f2087ef",
    "ddb89be403809e325750d3d263cd78929c2942b7942a34b77e122c9594a74c8c",
    "5dc9da79a70659a9ad559cb701ded9a2ab9d823aad2f4960cfe370eff4604328",
];

fn vector_leaves() -> Vec<Hash> {
    LEAF_INPUTS
        .iter()
        .map(|x| leaf_hash(&hex::decode(x).unwrap()))
        .collect()
}

#[test]
fn roots_of_every_size_match_the_vectors() {
    let leaves = vector_leaves();
    for (n, expected) in ROOTS.iter().enumerate() {
        assert_eq!(root(&leaves[..n]), h(expected), "size {n}");
    }
    assert_eq!(empty_root(), h(ROOTS[0]));
}

/// `inclusionProofs` (leaf numbered from 1 there, from 0 here).
#[test]
fn inclusion_proofs_match_the_vectors() {
    let cases: [(usize, usize, &[&str]); 5] = [
        (0, 1, &[]),
        (
            0,
            8,
            &[
                "96a296d224f285c67bee93c30f8a309157f0daa35dc5b87e410b78630a09cfc7",
                "5f083f0a1a33ca076a95279832580db3e0ef4584bdff1f54c8a360f50de3031e",
                "6b47aaf29ee3c2af9af889bc1fb9254dabd31177f16232dd6aab035ca39bf6e4",
            ],
        ),
        (
            5,
            8,
            &[
                "bc1a0643b12e4d2d7c77918f44e0f4f79a838b6cf9ec5b5c283e1f4d88599e6b",
                "ca854ea128ed050b41b35ffc1b87b8eb2bde461e9e3b5596ece6b9d5975a0ae0",
                "d37ee418976dd95753c1c73862b9398fa2a2cf9b4ff0fdfe8b30cd95209614b7",
            ],
        ),
        (
            2,
            3,
            &["fac54203e7cc696cf0dfcb42c92a1d9dbaf70ad9e621f4bd8d98662f00e3c125"],
        ),
        (
            1,
            5,
            &[
                "6e340b9cffb37a989ca544e6bb780a2c78901d3fb33738768511a30617afa01d",
                "5f083f0a1a33ca076a95279832580db3e0ef4584bdff1f54c8a360f50de3031e",
                "bc1a0643b12e4d2d7c77918f44e0f4f79a838b6cf9ec5b5c283e1f4d88599e6b",
            ],
        ),
    ];
    let leaves = vector_leaves();
    for (index, size, expected) in cases {
        let expected: Vec<Hash> = expected.iter().map(|x| h(x)).collect();
        let proof = inclusion_proof(&leaves[..size], index).unwrap();
        assert_eq!(proof, expected, "leaf {index} of {size}");
        let r = h(ROOTS[size]);
        verify_inclusion(&leaves[index], index as u64, size as u64, &proof, &r).unwrap();
    }
}

/// `consistencyProofs`.
#[test]
fn consistency_proofs_match_the_vectors() {
    let cases: [(usize, usize, &[&str]); 5] = [
        (1, 1, &[]),
        (
            1,
            8,
            &[
                "96a296d224f285c67bee93c30f8a309157f0daa35dc5b87e410b78630a09cfc7",
                "5f083f0a1a33ca076a95279832580db3e0ef4584bdff1f54c8a360f50de3031e",
                "6b47aaf29ee3c2af9af889bc1fb9254dabd31177f16232dd6aab035ca39bf6e4",
            ],
        ),
        (
            6,
            8,
            &[
                "0ebc5d3437fbe2db158b9f126a1d118e308181031d0a949f8dededebc558ef6a",
                "ca854ea128ed050b41b35ffc1b87b8eb2bde461e9e3b5596ece6b9d5975a0ae0",
                "d37ee418976dd95753c1c73862b9398fa2a2cf9b4ff0fdfe8b30cd95209614b7",
            ],
        ),
        (
            2,
            5,
            &[
                "5f083f0a1a33ca076a95279832580db3e0ef4584bdff1f54c8a360f50de3031e",
                "bc1a0643b12e4d2d7c77918f44e0f4f79a838b6cf9ec5b5c283e1f4d88599e6b",
            ],
        ),
        (
            6,
            7,
            &[
                "0ebc5d3437fbe2db158b9f126a1d118e308181031d0a949f8dededebc558ef6a",
                "b08693ec2e721597130641e8211e7eedccb4c26413963eee6c1e2ed16ffb1a5f",
                "d37ee418976dd95753c1c73862b9398fa2a2cf9b4ff0fdfe8b30cd95209614b7",
            ],
        ),
    ];
    let leaves = vector_leaves();
    for (from, to, expected) in cases {
        let expected: Vec<Hash> = expected.iter().map(|x| h(x)).collect();
        let proof = consistency_proof(&leaves[..to], from).unwrap();
        assert_eq!(proof, expected, "{from} → {to}");
        let (r1, r2) = (h(ROOTS[from]), h(ROOTS[to]));
        verify_consistency(from as u64, to as u64, &r1, &r2, &proof).unwrap();
    }
}

/// The edge cases of `TestVerifyConsistency` and `TestVerifyInclusion`.
#[test]
fn degenerate_sizes() {
    let (r1, r2, e) = ([1u8; 32], [2u8; 32], empty_root());
    assert!(verify_consistency(0, 0, &e, &e, &[]).is_ok());
    assert!(verify_consistency(0, 5, &e, &r2, &[]).is_ok());
    assert!(verify_consistency(1, 1, &r1, &r1, &[]).is_ok());
    assert!(verify_consistency(1, 1, &r1, &r2, &[]).is_err());
    assert!(verify_consistency(1, 1, &r1, &r1, &[e]).is_err());
    assert!(verify_consistency(0, 1, &e, &r2, &[e]).is_err());
    assert!(verify_consistency(1, 0, &r1, &r2, &[]).is_err());
    assert!(verify_consistency(1, 2, &r1, &r2, &[]).is_err());
    for (index, size) in [(0, 0), (1, 0), (2, 1)] {
        assert!(verify_inclusion(&r1, index, size, &[], &e).is_err());
    }
    assert!(inclusion_proof(&[], 0).is_err());
    assert!(consistency_proof(&[r1], 2).is_err());
}

/// n distinct leaves.
fn leaves(n: usize) -> Vec<Hash> {
    (0..n as u32).map(|i| leaf_hash(&i.to_be_bytes())).collect()
}

/// Every inclusion and consistency proof of every tree up to 64 leaves
/// verifies against the roots computed directly, and has the RFC's length
/// bound (⌈log₂ n⌉ hashes for an inclusion proof).
#[test]
fn every_proof_up_to_64_leaves_verifies() {
    let all = leaves(64);
    let roots: Vec<Hash> = (0..=64).map(|n| root(&all[..n])).collect();
    for n in 1..=64usize {
        let depth = usize::BITS - (n - 1).leading_zeros();
        for m in 0..n {
            let proof = inclusion_proof(&all[..n], m).unwrap();
            assert!(proof.len() <= depth as usize);
            verify_inclusion(&all[m], m as u64, n as u64, &proof, &roots[n]).unwrap();
        }
        for m in 0..=n {
            let proof = consistency_proof(&all[..n], m).unwrap();
            verify_consistency(m as u64, n as u64, &roots[m], &roots[n], &proof)
                .unwrap_or_else(|e| panic!("{m} → {n}: {e}"));
        }
    }
}

proptest! {
    /// Flipping any bit of any proof hash, or of the leaf, makes an
    /// inclusion proof fail; so does another index or another size (with
    /// that size's own root).
    #[test]
    fn a_changed_inclusion_proof_fails(
        n in 1usize..=64, m_seed in 0usize..64, bit in 0usize..256,
        other_seed in 0usize..64, other_size in 1usize..=64,
    ) {
        let all = leaves(n);
        let m = m_seed % n;
        let r = root(&all);
        let proof = inclusion_proof(&all, m).unwrap();
        for i in 0..proof.len() {
            let mut p = proof.clone();
            p[i][bit / 8] ^= 1 << (bit % 8);
            prop_assert!(verify_inclusion(&all[m], m as u64, n as u64, &p, &r).is_err());
        }
        let mut leaf = all[m];
        leaf[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(verify_inclusion(&leaf, m as u64, n as u64, &proof, &r).is_err());
        let other = other_seed % n;
        if other != m {
            prop_assert!(verify_inclusion(&all[m], other as u64, n as u64, &proof, &r).is_err());
        }
        if other_size != n {
            let r_other = root(&leaves(other_size));
            prop_assert!(
                verify_inclusion(&all[m], m as u64, other_size as u64, &proof, &r_other).is_err()
            );
        }
        if !proof.is_empty() {
            prop_assert!(
                verify_inclusion(&all[m], m as u64, n as u64, &proof[1..], &r).is_err()
            );
        }
        let mut longer = proof.clone();
        longer.push(r);
        prop_assert!(verify_inclusion(&all[m], m as u64, n as u64, &longer, &r).is_err());
    }

    /// Flipping any bit of any proof hash or of either root makes a
    /// (non-trivial) consistency proof fail; so do other sizes (with their
    /// own roots), and a prefix that is not one (a changed old leaf).
    #[test]
    fn a_changed_consistency_proof_fails(
        n in 2usize..=64, m_seed in 1usize..64, bit in 0usize..256,
        other_from in 1usize..=64, other_to in 1usize..=64, changed in 0usize..64,
    ) {
        let all = leaves(n);
        let m = 1 + m_seed % (n - 1);
        let (r1, r2) = (root(&all[..m]), root(&all));
        let proof = consistency_proof(&all, m).unwrap();
        let flip = |mut x: Hash| { x[bit / 8] ^= 1 << (bit % 8); x };
        for i in 0..proof.len() {
            let mut p = proof.clone();
            p[i] = flip(p[i]);
            prop_assert!(verify_consistency(m as u64, n as u64, &r1, &r2, &p).is_err());
        }
        prop_assert!(verify_consistency(m as u64, n as u64, &flip(r1), &r2, &proof).is_err());
        prop_assert!(verify_consistency(m as u64, n as u64, &r1, &flip(r2), &proof).is_err());
        let big = leaves(64);
        if other_from != m && other_from < n {
            let r = root(&big[..other_from]);
            prop_assert!(verify_consistency(other_from as u64, n as u64, &r, &r2, &proof).is_err());
        }
        if other_to != n && other_to > m {
            let r = root(&big[..other_to]);
            prop_assert!(verify_consistency(m as u64, other_to as u64, &r1, &r, &proof).is_err());
        }
        // The old tree rewritten: one of its leaves changed, the new tree's
        // root recomputed over the rewritten leaves.
        let mut rewritten = all.clone();
        rewritten[changed % m] = flip(rewritten[changed % m]);
        let forged = consistency_proof(&rewritten, m).unwrap();
        prop_assert!(
            verify_consistency(m as u64, n as u64, &r1, &root(&rewritten), &forged).is_err()
        );
    }
}
