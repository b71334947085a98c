//! The chain entry of a received radar product (issue 14, `docs/radar.md`):
//! what the scan found, or that it found nothing. Appended in the same
//! transaction as the stored product (`radar_products`) and its tracks
//! (their receipts, track entries and decisions), it names the product by
//! its SHA-256 with what its mapping used (product code, radar, volume scan
//! time, time shift, mapping parameters, the storm-tracking companion) and
//! the tracks it yielded with their track entries. The store checks a
//! product row against it whenever it reads one
//! ([`RadarProductEntry::check`]); a row that differs is never served.
use crate::audit::record::Author;
use crate::canonical::sha256_hex;
use crate::ids::{RadarId, VortexId};
use crate::radar::tracks::config::RadarTrackConfig;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use uuid::Uuid;

/// A stored radar product, as its chain entry vouches for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename = "radar_product")]
pub struct RadarProductEntry {
    pub id: Uuid,
    /// When the service received the product (the row's `received_at`).
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    /// SHA-256 of the product file, lowercase hex (the row's key).
    pub product_sha256: String,
    pub product_code: i16,
    pub radar_id: RadarId,
    /// The volume scan start time the product gives.
    #[serde(with = "time::serde::rfc3339")]
    pub volume_scan_time: OffsetDateTime,
    /// Seconds every time of its tracks was moved by (0: not retimed).
    pub retimed_by_s: i64,
    /// The mapping's parameters.
    pub mapping: RadarTrackConfig,
    /// The storm-tracking product (58) of the same radar and volume scan
    /// the mapping used, by SHA-256; absent: none was used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub companion_sha256: Option<String>,
    /// The tracks the product yielded, in product order (empty: the scan
    /// found nothing). None for an entry backfilled at upgrade: it attests
    /// the stored row, and its tracks are covered by their own entries.
    pub tracks: Option<Vec<ProductTrack>>,
    /// Who submitted it (None when backfilled).
    pub actor: Option<Author>,
    pub request_id: Option<String>,
    /// Appended at upgrade for a product stored before products were chain
    /// entries (see [`crate::audit::entry::TrackEntry::backfilled`]).
    pub backfilled: bool,
}

/// One track a product yielded and the chain entry of its receipt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProductTrack {
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    pub observed_at: OffsetDateTime,
    /// SHA-256 of the track's canonical JSON.
    pub track_hash: String,
    /// The id of the track's chain entry.
    pub track_entry: Uuid,
}

/// The fields of a stored product row its entry vouches for.
pub struct ProductFields<'a> {
    pub sha256: &'a str,
    pub product: &'a [u8],
    pub product_code: i16,
    pub radar_id: &'a str,
    pub volume_scan_time: OffsetDateTime,
    pub mapping_config: &'a str,
    pub retimed_by_s: i64,
    pub received_at: OffsetDateTime,
}

impl RadarProductEntry {
    /// Check a stored product row against this entry: the same key, bytes
    /// that hash to it, the same code, radar, times, shift and mapping
    /// parameters. The first difference, named.
    pub fn check(&self, r: &ProductFields<'_>) -> Result<(), String> {
        let mapping = serde_json::from_str::<RadarTrackConfig>(r.mapping_config).ok();
        let same = [
            ("sha256", self.product_sha256 == r.sha256),
            ("product", sha256_hex(r.product) == self.product_sha256),
            ("product_code", self.product_code == r.product_code),
            ("radar_id", self.radar_id.as_str() == r.radar_id),
            (
                "volume_scan_time",
                self.volume_scan_time == r.volume_scan_time,
            ),
            ("retimed_by_s", self.retimed_by_s == r.retimed_by_s),
            ("mapping_config", mapping.as_ref() == Some(&self.mapping)),
            ("received_at", self.created_at == r.received_at),
        ];
        match same.iter().find(|(_, ok)| !ok) {
            None => Ok(()),
            Some((field, _)) => Err(format!("{field} differs from its audit-chain entry")),
        }
    }

    /// The `document` column of this entry: `radar_product/<sha256>`.
    pub fn document_key(&self) -> String {
        product_key(&self.product_sha256)
    }
}

/// The `document` column of the entry of the product with this SHA-256.
pub fn product_key(sha256: &str) -> String {
    format!("radar_product/{sha256}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use time::macros::datetime;

    fn entry(bytes: &[u8]) -> RadarProductEntry {
        RadarProductEntry {
            id: Uuid::nil(),
            created_at: datetime!(2026-12-25 09:00:01 UTC),
            product_sha256: sha256_hex(bytes),
            product_code: 141,
            radar_id: "nexrad:LOT".into(),
            volume_scan_time: datetime!(2021-06-21 04:22:17 UTC),
            retimed_by_s: 7,
            mapping: RadarTrackConfig::default(),
            companion_sha256: None,
            tracks: Some(Vec::new()),
            actor: None,
            request_id: None,
            backfilled: false,
        }
    }

    /// Each field of a product row the entry vouches for, changed alone,
    /// is named; the intact row passes.
    #[test]
    fn a_product_row_differing_in_any_field_is_named() {
        let bytes = b"product".to_vec();
        let e = entry(&bytes);
        let mapping = serde_json::to_string(&RadarTrackConfig::default()).unwrap();
        let other = RadarTrackConfig {
            min_strength_rank: 4,
            ..RadarTrackConfig::default()
        };
        let other_mapping = serde_json::to_string(&other).unwrap();
        let changed_bytes = b"Product".to_vec();
        let good = || ProductFields {
            sha256: &e.product_sha256,
            product: &bytes,
            product_code: 141,
            radar_id: "nexrad:LOT",
            volume_scan_time: datetime!(2021-06-21 04:22:17 UTC),
            mapping_config: &mapping,
            retimed_by_s: 7,
            received_at: datetime!(2026-12-25 09:00:01 UTC),
        };
        e.check(&good()).unwrap();
        let t = datetime!(2026-12-25 09:00:02 UTC);
        let cases: [(&str, ProductFields<'_>); 8] = [
            (
                "sha256",
                ProductFields {
                    sha256: "00",
                    ..good()
                },
            ),
            (
                "product",
                ProductFields {
                    product: &changed_bytes,
                    ..good()
                },
            ),
            (
                "product_code",
                ProductFields {
                    product_code: 61,
                    ..good()
                },
            ),
            (
                "radar_id",
                ProductFields {
                    radar_id: "nexrad:TBW",
                    ..good()
                },
            ),
            (
                "volume_scan_time",
                ProductFields {
                    volume_scan_time: t,
                    ..good()
                },
            ),
            (
                "retimed_by_s",
                ProductFields {
                    retimed_by_s: 8,
                    ..good()
                },
            ),
            (
                "mapping_config",
                ProductFields {
                    mapping_config: &other_mapping,
                    ..good()
                },
            ),
            (
                "received_at",
                ProductFields {
                    received_at: t,
                    ..good()
                },
            ),
        ];
        for (field, fields) in cases {
            assert_eq!(
                e.check(&fields).unwrap_err(),
                format!("{field} differs from its audit-chain entry")
            );
        }
    }
}
