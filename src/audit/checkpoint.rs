//! Signed checkpoints of the audit chain (`operations.md` §6): the size and
//! Merkle root ([`crate::audit::merkle`]) of the chain's tree, signed with an
//! Ed25519 key (RFC 8032, `ed25519-dalek`) that lives outside the database.
//! An auditor who keeps a checkpoint and trusts the public key detects a
//! chain truncated below its size or rewritten within it, whatever was
//! done to the database: the root over the first `tree_size` entries can no
//! longer be recomputed, and no one without the key can sign a new one.
//!
//! The signature covers these bytes (UTF-8, each line ending in `\n`), in
//! the manner of a C2SP `tlog-checkpoint` note body:
//!
//! ```text
//! tornado-guard checkpoint v1
//! origin <origin>
//! tree_size <decimal>
//! root_hash <64 lowercase hex>
//! timestamp <RFC 3339, UTC>
//! key_id <64 lowercase hex>
//! ```
//!
//! The key id is SHA-256 of the public key's DER `SubjectPublicKeyInfo`,
//! as RFC 6962 §3.2 names a log by its key. Keys are PKCS#8 PEM (private)
//! and SPKI PEM (public), as `openssl genpkey -algorithm ed25519` writes
//! them. Nothing here reads files: the caller brings the PEM text.

use crate::audit::merkle::Hash;
use ed25519_dalek::pkcs8::spki::der::pem::LineEnding;
use ed25519_dalek::pkcs8::{DecodePrivateKey, DecodePublicKey, EncodePrivateKey, EncodePublicKey};
use ed25519_dalek::{Signature, Signer, SigningKey, VerifyingKey};
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;

/// The first line of the signed bytes: what they are, and their version.
const HEADER: &str = "tornado-guard checkpoint v1";

/// A signed statement of the chain's head.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Which log this is (the service's `checkpoint_origin`).
    pub origin: String,
    /// Number of chain entries the tree covers: the entries with seq 1..=tree_size.
    #[schema(minimum = 0)]
    pub tree_size: u64,
    /// RFC 9162 Merkle root of those entries (leaf data: each entry's chain hash), hex.
    #[schema(pattern = "^[0-9a-f]{64}$")]
    pub root_hash: String,
    /// When the checkpoint was signed (RFC 3339, UTC).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub timestamp: OffsetDateTime,
    /// SHA-256 of the signing key's DER SubjectPublicKeyInfo, hex.
    #[schema(pattern = "^[0-9a-f]{64}$")]
    pub key_id: String,
    /// Ed25519 signature of the checkpoint's signed bytes (see the audit docs), hex.
    #[schema(pattern = "^[0-9a-f]{128}$")]
    pub signature: String,
}

/// Why a key or a checkpoint is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckpointError {
    #[error("not an Ed25519 private key in PKCS#8 PEM: {0}")]
    PrivateKey(String),
    #[error("not an Ed25519 public key in SPKI PEM: {0}")]
    PublicKey(String),
    #[error("the origin must be 1 to 200 printable characters, without control characters")]
    Origin,
    #[error("`{field}` is not {expected}")]
    Malformed {
        field: &'static str,
        expected: &'static str,
    },
    #[error("the checkpoint names key {checkpoint}, but the given public key is {given}")]
    OtherKey { checkpoint: String, given: String },
    #[error("the signature does not verify with the given public key")]
    BadSignature,
}

/// What a checkpoint states once its signature has been verified: the only
/// way to get one is [`Checkpoint::verify`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VerifiedCheckpoint {
    tree_size: u64,
    root: Hash,
}

impl VerifiedCheckpoint {
    /// The number of chain entries the signed tree covers.
    pub fn tree_size(&self) -> u64 {
        self.tree_size
    }

    /// The signed Merkle root of those entries.
    pub fn root(&self) -> &Hash {
        &self.root
    }
}

/// The key id of a public key: SHA-256 of its DER SubjectPublicKeyInfo, hex.
pub fn key_id(key: &VerifyingKey) -> String {
    let der = key
        .to_public_key_der()
        .expect("an Ed25519 public key encodes as DER");
    crate::canonical::sha256_hex(der.as_bytes())
}

/// A public key from its SPKI PEM text.
pub fn public_key_from_pem(pem: &str) -> Result<VerifyingKey, CheckpointError> {
    VerifyingKey::from_public_key_pem(pem.trim())
        .map_err(|e| CheckpointError::PublicKey(e.to_string()))
}

/// The SPKI PEM text of a public key.
pub fn public_key_pem(key: &VerifyingKey) -> String {
    key.to_public_key_pem(LineEnding::LF)
        .expect("an Ed25519 public key encodes as PEM")
}

/// A new key from 32 random bytes, as PKCS#8 PEM (wiped when dropped).
pub fn private_key_pem(seed: &[u8; 32]) -> zeroize::Zeroizing<String> {
    SigningKey::from_bytes(seed)
        .to_pkcs8_pem(LineEnding::LF)
        .expect("an Ed25519 key encodes as PKCS#8 PEM")
}

fn valid_origin(origin: &str) -> bool {
    (1..=200).contains(&origin.chars().count()) && !origin.chars().any(char::is_control)
}

/// The bytes a checkpoint's signature covers (module doc).
fn signed_bytes(
    origin: &str,
    tree_size: u64,
    root: &Hash,
    timestamp: &str,
    key_id: &str,
) -> Vec<u8> {
    format!(
        "{HEADER}\norigin {origin}\ntree_size {tree_size}\nroot_hash {}\ntimestamp {timestamp}\nkey_id {key_id}\n",
        hex::encode(root)
    )
    .into_bytes()
}

/// Decode exactly `N` bytes of lowercase hex.
fn lower_hex<const N: usize>(
    text: &str,
    field: &'static str,
    expected: &'static str,
) -> Result<[u8; N], CheckpointError> {
    let malformed = || CheckpointError::Malformed { field, expected };
    if text.bytes().any(|b| b.is_ascii_uppercase()) {
        return Err(malformed());
    }
    hex::decode(text)
        .ok()
        .and_then(|bytes| bytes.try_into().ok())
        .ok_or_else(malformed)
}

/// Signs checkpoints for one origin with one key.
pub struct CheckpointSigner {
    origin: String,
    key: SigningKey,
    key_id: String,
}

impl std::fmt::Debug for CheckpointSigner {
    /// Never the key.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CheckpointSigner")
            .field("origin", &self.origin)
            .field("key_id", &self.key_id)
            .finish_non_exhaustive()
    }
}

impl CheckpointSigner {
    /// A signer from the PKCS#8 PEM text of an Ed25519 key.
    pub fn from_pem(origin: &str, pem: &str) -> Result<Self, CheckpointError> {
        if !valid_origin(origin) {
            return Err(CheckpointError::Origin);
        }
        let key = SigningKey::from_pkcs8_pem(pem.trim())
            .map_err(|e| CheckpointError::PrivateKey(e.to_string()))?;
        Ok(CheckpointSigner {
            origin: origin.to_string(),
            key_id: key_id(&key.verifying_key()),
            key,
        })
    }

    pub fn key_id(&self) -> &str {
        &self.key_id
    }

    pub fn verifying_key(&self) -> VerifyingKey {
        self.key.verifying_key()
    }

    /// The checkpoint of the tree of size `tree_size` with root `root`, at `timestamp`.
    pub fn sign(&self, tree_size: u64, root: &Hash, timestamp: OffsetDateTime) -> Checkpoint {
        let timestamp = timestamp.to_offset(time::UtcOffset::UTC);
        let at = crate::audit::record_time(timestamp);
        let bytes = signed_bytes(&self.origin, tree_size, root, &at, &self.key_id);
        Checkpoint {
            origin: self.origin.clone(),
            tree_size,
            root_hash: hex::encode(root),
            timestamp,
            key_id: self.key_id.clone(),
            signature: hex::encode(self.key.sign(&bytes).to_bytes()),
        }
    }
}

impl Checkpoint {
    /// Check the signature with the auditor's public key `key` (never a key
    /// the checkpoint or the database names), and return what it states.
    pub fn verify(&self, key: &VerifyingKey) -> Result<VerifiedCheckpoint, CheckpointError> {
        if !valid_origin(&self.origin) {
            return Err(CheckpointError::Origin);
        }
        let root: Hash = lower_hex(&self.root_hash, "root_hash", "64 lowercase hex digits")?;
        lower_hex::<32>(&self.key_id, "key_id", "64 lowercase hex digits")?;
        let signature: [u8; 64] =
            lower_hex(&self.signature, "signature", "128 lowercase hex digits")?;
        let given = key_id(key);
        if given != self.key_id {
            return Err(CheckpointError::OtherKey {
                checkpoint: self.key_id.clone(),
                given,
            });
        }
        let at = crate::audit::record_time(self.timestamp.to_offset(time::UtcOffset::UTC));
        let bytes = signed_bytes(&self.origin, self.tree_size, &root, &at, &self.key_id);
        key.verify_strict(&bytes, &Signature::from_bytes(&signature))
            .map_err(|_| CheckpointError::BadSignature)?;
        Ok(VerifiedCheckpoint {
            tree_size: self.tree_size,
            root,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// RFC 8032 §7.1, TEST 1: the secret key and its public key.
    const RFC8032_SECRET: &str = "9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60";
    const RFC8032_PUBLIC: &str = "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a";

    fn signer() -> CheckpointSigner {
        let seed: [u8; 32] = hex::decode(RFC8032_SECRET).unwrap().try_into().unwrap();
        CheckpointSigner::from_pem("tornado-guard test", &private_key_pem(&seed)).unwrap()
    }

    fn at() -> OffsetDateTime {
        time::macros::datetime!(2026-12-18 10:00:00.250 UTC)
    }

    #[test]
    fn a_pem_key_round_trips_to_the_rfc_8032_public_key() {
        let s = signer();
        assert_eq!(hex::encode(s.verifying_key().to_bytes()), RFC8032_PUBLIC);
        let public = public_key_from_pem(&public_key_pem(&s.verifying_key())).unwrap();
        assert_eq!(public, s.verifying_key());
        // The key id is SHA-256 of the 44-byte DER SPKI: the 12-byte
        // prefix of RFC 8410 §4 (30 2a 30 05 06 03 2b 65 70 03 21 00), then the key.
        let der = format!("302a300506032b6570032100{RFC8032_PUBLIC}");
        assert_eq!(
            s.key_id(),
            crate::canonical::sha256_hex(hex::decode(der).unwrap())
        );
    }

    #[test]
    fn a_signed_checkpoint_verifies_and_states_its_root() {
        let s = signer();
        let c = s.sign(7, &[7u8; 32], at());
        let v = c.verify(&s.verifying_key()).unwrap();
        assert_eq!(
            v,
            VerifiedCheckpoint {
                tree_size: 7,
                root: [7u8; 32]
            }
        );
        // Through JSON, as the auditor keeps it.
        let text = serde_json::to_string(&c).unwrap();
        let back: Checkpoint = serde_json::from_str(&text).unwrap();
        assert_eq!(back.verify(&s.verifying_key()).unwrap(), v);
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&text).unwrap()["timestamp"],
            json!("2026-12-18T10:00:00.25Z")
        );
    }

    /// Each signed field, changed, makes the signature fail.
    #[test]
    fn every_signed_field_is_covered() {
        let s = signer();
        let c = s.sign(7, &[7u8; 32], at());
        let key = s.verifying_key();
        let changes: [fn(&mut Checkpoint); 4] = [
            |c| c.origin.push('x'),
            |c| c.tree_size += 1,
            |c| c.root_hash = hex::encode([8u8; 32]),
            |c| c.timestamp += time::Duration::milliseconds(1),
        ];
        for change in changes {
            let mut changed = c.clone();
            change(&mut changed);
            assert_eq!(changed.verify(&key), Err(CheckpointError::BadSignature));
        }
        let mut flipped = c.clone();
        flipped.signature.replace_range(
            0..1,
            if c.signature.starts_with('0') {
                "1"
            } else {
                "0"
            },
        );
        assert_eq!(flipped.verify(&key), Err(CheckpointError::BadSignature));
    }

    #[test]
    fn another_key_is_refused() {
        let c = signer().sign(1, &[1u8; 32], at());
        let other = CheckpointSigner::from_pem("x", &private_key_pem(&[9u8; 32])).unwrap();
        assert!(matches!(
            c.verify(&other.verifying_key()),
            Err(CheckpointError::OtherKey { .. })
        ));
        // Claiming the other key's id does not help: the signature is checked.
        let mut claimed = c.clone();
        claimed.key_id = other.key_id().to_string();
        assert_eq!(
            claimed.verify(&other.verifying_key()),
            Err(CheckpointError::BadSignature)
        );
    }

    #[test]
    fn malformed_fields_and_keys_are_named() {
        let s = signer();
        let mut c = s.sign(1, &[0xab; 32], at());
        c.root_hash = c.root_hash.to_uppercase();
        assert!(matches!(
            c.verify(&s.verifying_key()),
            Err(CheckpointError::Malformed {
                field: "root_hash",
                ..
            })
        ));
        assert_eq!(
            CheckpointSigner::from_pem("a\nb", &private_key_pem(&[1u8; 32])).unwrap_err(),
            CheckpointError::Origin
        );
        assert!(matches!(
            CheckpointSigner::from_pem("a", "not a key"),
            Err(CheckpointError::PrivateKey(_))
        ));
        assert!(matches!(
            public_key_from_pem(&private_key_pem(&[1u8; 32])),
            Err(CheckpointError::PublicKey(_))
        ));
    }
}
