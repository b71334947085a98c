//! Stored NEXRAD Level-III products (`radar_products`, append-only, both
//! backends): the raw bytes by SHA-256 and what their mapping to tracks
//! used. A product is stored with its chain entry ([`RadarProductEntry`])
//! and its tracks (receipts, track entries, decisions) in one transaction;
//! every read checks the row against its entry (SHA-256(bytes) included)
//! and refuses ([`StoreError::Integrity`]) a row that differs or has none.

use crate::audit::entry::TrackEntry;
use crate::audit::product_entry::{ProductFields, RadarProductEntry, product_key};
use crate::audit::{ChainEntry, DecisionRecord, StoredDecision, StoredEntry};
use crate::canonical::sha256_hex;
use crate::ids::RadarId;
use crate::store::model::{CoverageCheck, StoreError, TrackReceipt};
use crate::store::shared::{PreparedEntry, decisions_of, prepare_decisions, prepare_entry};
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

/// One track of a product, ready to store: its decisions, its receipt and
/// its track entry (as `Store::append_decisions` takes them).
#[derive(Debug, Clone)]
pub struct TrackAppend {
    pub records: Vec<DecisionRecord>,
    pub receipt: TrackReceipt,
    pub entry: TrackEntry,
}

/// A product with its chain entry and its tracks, stored all or nothing.
#[derive(Debug, Clone)]
pub struct ProductAppend {
    pub row: RadarProductRow,
    pub entry: RadarProductEntry,
    pub tracks: Vec<TrackAppend>,
}

/// The store's part for radar products; every [`crate::store::Store`] is one.
#[async_trait]
pub trait RadarProducts: Send + Sync {
    /// Store a product not stored yet, its tracks' receipts and, in chain
    /// order, each track's decisions and track entry, then the product's
    /// entry, in one transaction serialised against every other append.
    /// A product stored already (same SHA-256) or a track identity stored
    /// already is a [`StoreError::Conflict`] and stores nothing. The
    /// stored decisions of each track, in order.
    async fn append_radar_product(
        &self,
        product: &ProductAppend,
    ) -> Result<Vec<Vec<StoredDecision>>, StoreError>;

    /// The product with this SHA-256, checked against its chain entry, and
    /// the entry.
    async fn radar_product(
        &self,
        sha256: &str,
    ) -> Result<Option<(RadarProductRow, RadarProductEntry)>, StoreError>;

    /// The first received product of code `product_code` of this radar and
    /// volume scan (the radar's time, not a retimed one), checked against
    /// its chain entry.
    async fn radar_product_of_scan(
        &self,
        radar_id: &RadarId,
        volume_scan_time: OffsetDateTime,
        product_code: i16,
    ) -> Result<Option<RadarProductRow>, StoreError>;

    /// Check every stored product against its chain entry, and every
    /// product entry against its stored row.
    async fn check_radar_products(&self) -> Result<CoverageCheck, StoreError>;
}

/// The entries of a product append in chain order: each track's decisions
/// then its track entry, the product's entry last (it names them all).
pub(super) fn prepare_product(p: &ProductAppend) -> Vec<PreparedEntry> {
    let mut prepared = Vec::new();
    for t in &p.tracks {
        prepared.extend(prepare_decisions(&t.records));
        prepared.push(prepare_entry(&ChainEntry::Track(t.entry.clone())));
    }
    prepared.push(prepare_entry(&ChainEntry::RadarProduct(p.entry.clone())));
    prepared
}

/// The stored decisions of each track of `p`, from the appended entries.
pub(super) fn track_decisions(
    p: &ProductAppend,
    stored: Vec<StoredEntry>,
) -> Result<Vec<Vec<StoredDecision>>, StoreError> {
    let mut rest = stored.into_iter();
    let mut out = Vec::with_capacity(p.tracks.len());
    for t in &p.tracks {
        let n = t.records.len();
        out.push(decisions_of(rest.by_ref().take(n + 1).collect(), n)?);
    }
    Ok(out)
}

/// A stored row as read, refused unless its bytes hash to the key asked
/// for and it is what its chain entry says.
pub(super) fn verified(
    asked: &str,
    row: Option<RadarProductRow>,
    entry: Option<&StoredEntry>,
) -> Result<Option<(RadarProductRow, RadarProductEntry)>, StoreError> {
    let Some(r) = row else { return Ok(None) };
    let fault =
        |what: String| StoreError::Integrity(format!("radar product {asked}: {what}; not served"));
    if r.sha256 != asked || sha256_hex(&r.product) != asked {
        return Err(fault("the stored bytes do not hash to it".into()));
    }
    let entry = checked(&r, entry).map_err(fault)?;
    Ok(Some((r, entry)))
}

/// The product entry of `row`, checked against it.
fn checked(
    row: &RadarProductRow,
    entry: Option<&StoredEntry>,
) -> Result<RadarProductEntry, String> {
    let entry = entry.ok_or("no audit-chain entry")?;
    let e = match entry.read() {
        Ok(ChainEntry::RadarProduct(e)) => e,
        Ok(_) => {
            return Err(format!(
                "chain entry {} is not a radar-product entry",
                entry.seq
            ));
        }
        Err(e) => return Err(format!("chain entry {}: {e}", entry.seq)),
    };
    e.check(&fields(row))?;
    Ok(e)
}

fn fields(r: &RadarProductRow) -> ProductFields<'_> {
    ProductFields {
        sha256: &r.sha256,
        product: &r.product,
        product_code: r.product_code,
        radar_id: r.radar_id.as_str(),
        volume_scan_time: r.volume_scan_time,
        mapping_config: &r.mapping_config,
        retimed_by_s: r.retimed_by_s,
        received_at: r.received_at,
    }
}

/// Every stored product against its entry (by `document` key) and every
/// product entry against its row: each one missing or differing, named.
pub(super) fn check_products(
    rows: Vec<RadarProductRow>,
    entries: Vec<StoredEntry>,
) -> CoverageCheck {
    let mut by_key: std::collections::HashMap<String, StoredEntry> = entries
        .into_iter()
        .filter_map(|e| e.index.document.clone().map(|k| (k, e)))
        .collect();
    let mut faults = Vec::new();
    for r in &rows {
        let entry = by_key.remove(&product_key(&r.sha256));
        if let Err(e) = checked(r, entry.as_ref()) {
            faults.push(format!("radar product {}: {e}", r.sha256));
        }
    }
    for (key, e) in by_key {
        faults.push(format!(
            "chain entry {} ({key}): its radar product is not stored",
            e.seq
        ));
    }
    faults.sort();
    CoverageCheck {
        checked: rows.len() as u64,
        last: None,
        faults,
    }
}

/// The entry of a product stored before products were chain entries: it
/// attests the row as found now; its tracks, received then, are covered by
/// their own track entries.
pub(super) fn backfilled_entry(r: &RadarProductRow) -> Result<ChainEntry, StoreError> {
    Ok(ChainEntry::RadarProduct(RadarProductEntry {
        id: uuid::Uuid::new_v4(),
        created_at: r.received_at,
        product_sha256: r.sha256.clone(),
        product_code: r.product_code,
        radar_id: r.radar_id.clone(),
        volume_scan_time: r.volume_scan_time,
        retimed_by_s: r.retimed_by_s,
        mapping: serde_json::from_str(&r.mapping_config).map_err(|e| {
            StoreError::Integrity(format!("radar product {}: mapping_config: {e}", r.sha256))
        })?,
        companion_sha256: None,
        tracks: None,
        actor: None,
        request_id: None,
        backfilled: true,
    }))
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

    fn stored_entry(r: &RadarProductRow) -> StoredEntry {
        let entry = backfilled_entry(r).unwrap();
        crate::store::shared::link_entries(vec![prepare_entry(&entry)], None).remove(0)
    }

    /// An intact row with its entry is served, a missing one is none; a
    /// row whose bytes were changed after storing, one without an entry and
    /// one its entry does not describe are refused.
    #[test]
    fn rows_are_served_only_as_their_entry_says() {
        let intact = row(b"product");
        let key = intact.sha256.clone();
        let entry = stored_entry(&intact);
        let (served, _) = verified(&key, Some(intact.clone()), Some(&entry))
            .unwrap()
            .unwrap();
        assert_eq!(served, intact);
        assert!(verified(&key, None, None).unwrap().is_none());
        let mut changed = intact.clone();
        changed.product[0] ^= 1;
        let shifted = RadarProductRow {
            retimed_by_s: 1,
            ..intact.clone()
        };
        for (r, e, why) in [
            (changed, Some(&entry), "do not hash"),
            (intact.clone(), None, "no audit-chain entry"),
            (shifted, Some(&entry), "retimed_by_s differs"),
        ] {
            let err = verified(&key, Some(r), e).unwrap_err();
            assert!(
                matches!(&err, StoreError::Integrity(m) if m.contains(why)),
                "{err}"
            );
        }
        let check = check_products(vec![intact], Vec::new());
        assert_eq!(check.faults.len(), 1, "{:?}", check.faults);
    }
}
