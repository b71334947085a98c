//! Stored NEXRAD Level-III products (`radar_products`, append-only, both
//! backends): the raw bytes by SHA-256 and what their mapping to tracks
//! used. Every read checks SHA-256(bytes) against the key it was asked for
//! and refuses ([`StoreError::Integrity`]) a row that differs; the hash
//! itself is in the audit chain through the decision records and the track
//! answers of the product's tracks (`docs/radar.md`).

use crate::canonical::sha256_hex;
use crate::ids::RadarId;
use crate::store::model::StoreError;
use async_trait::async_trait;
use time::OffsetDateTime;

/// One received product.
#[derive(Debug, Clone, PartialEq)]
pub struct RadarProductRow {
    /// SHA-256 of `product`, lowercase hex.
    pub sha256: String,
    /// The file as received.
    pub product: Vec<u8>,
    pub product_code: i16,
    pub radar_id: RadarId,
    pub volume_scan_time: OffsetDateTime,
    /// The `RadarTrackConfig` of the mapping, as JSON.
    pub mapping_config: String,
    /// Seconds every time of the product's tracks was moved by (0: not retimed).
    pub retimed_by_s: i64,
    pub received_at: OffsetDateTime,
}

/// The store's part for radar products; every [`crate::store::Store`] is one.
#[async_trait]
pub trait RadarProducts: Send + Sync {
    /// Store a product not stored yet; a product stored already (same
    /// SHA-256) is a [`StoreError::Conflict`] and leaves the row as it was.
    async fn insert_radar_product(&self, row: &RadarProductRow) -> Result<(), StoreError>;

    /// The product with this SHA-256, its bytes checked against the hash.
    async fn radar_product(&self, sha256: &str) -> Result<Option<RadarProductRow>, StoreError>;
}

/// A stored row as read, refused unless its bytes hash to the key asked for.
pub(super) fn verified(
    asked: &str,
    row: Option<RadarProductRow>,
) -> Result<Option<RadarProductRow>, StoreError> {
    match row {
        Some(r) if r.sha256 != asked || sha256_hex(&r.product) != asked => {
            Err(StoreError::Integrity(format!(
                "radar product {asked}: the stored bytes do not hash to it; not served"
            )))
        }
        other => Ok(other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(bytes: &[u8]) -> RadarProductRow {
        RadarProductRow {
            sha256: sha256_hex(bytes),
            product: bytes.to_vec(),
            product_code: 141,
            radar_id: RadarId::from("nexrad:LOT"),
            volume_scan_time: OffsetDateTime::UNIX_EPOCH,
            mapping_config: "{}".into(),
            retimed_by_s: 0,
            received_at: OffsetDateTime::UNIX_EPOCH,
        }
    }

    /// A row whose bytes were changed after storing is refused; an intact
    /// one and a missing one are served as they are.
    #[test]
    fn changed_bytes_are_refused() {
        let intact = row(b"product");
        let key = intact.sha256.clone();
        assert_eq!(
            verified(&key, Some(intact.clone())).unwrap(),
            Some(intact.clone())
        );
        assert_eq!(verified(&key, None).unwrap(), None);
        let mut changed = intact;
        changed.product[0] ^= 1;
        let e = verified(&key, Some(changed)).unwrap_err();
        assert!(matches!(e, StoreError::Integrity(_)), "{e}");
    }
}
