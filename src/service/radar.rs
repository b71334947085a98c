//! Ingest one NEXRAD Level-III product (issue 14, `docs/radar.md`): decode
//! it (`radar::level3`), map it to vortex tracks (`radar::tracks`, with the
//! service's [`RadarTrackConfig`]), store the raw product, then submit
//! every track as `POST /v1/vortex-tracks` would, each decision recording
//! the product ([`RadarSource`]: its SHA-256, the mapping's parameters,
//! the time shift).
//!
//! - A product that does not decode or map, or a track of it that is
//!   invalid or too far from the clock, is refused before anything is
//!   stored: the error names the block and byte offset, or the track.
//! - The product is stored before its tracks are submitted. A product
//!   received again (same SHA-256) is answered from what is stored: the
//!   stored bytes decoded again and mapped with the stored parameters and
//!   shift give the same tracks, whose stored answers are returned; a
//!   track not stored yet (the first ingest stopped between the product
//!   and its tracks) is submitted now. So a repeat is harmless and
//!   completes an interrupted ingest.
//! - An empty product (a scan that found nothing) is stored and answered
//!   with no tracks.
//! - Retime (historic products, drills): every time of every track is
//!   moved by the whole seconds from the product's volume scan time to
//!   now; the shift is stored with the product and recorded.

use crate::access::Role;
use crate::audit::product_entry::{ProductTrack, RadarProductEntry};
use crate::audit::radar_source::RadarSource;
use crate::canonical::sha256_hex;
use crate::ids::RadarId;
use crate::ops::track::VortexTrack;
use crate::radar::level3;
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{Dropped, Scan, radar_id};
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::submit::{Origin, Prepared, Submitted, TrackResponse};
use crate::store::{ProductAppend, RadarProductRow, Store, StoreError, now_utc_millis};
use serde::Serialize;
use time::{Duration, OffsetDateTime};
use utoipa::ToSchema;
use uuid::Uuid;

/// The answer to a product: its identity and every track's answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ProductResponse {
    /// SHA-256 of the product file (lowercase hex): its identity.
    pub product_sha256: String,
    /// 141 (mesocyclone detection) or 61 (tornado vortex signature).
    pub product_code: i16,
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    /// The volume scan start time the product gives.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub volume_scan_time: OffsetDateTime,
    /// When the service first received the product.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub received_at: OffsetDateTime,
    /// Seconds every track time was moved by (`retime=true`); 0: not moved.
    pub retimed_by_s: i64,
    /// The answer to each track of the product, in product order (none:
    /// the scan found nothing).
    pub tracks: Vec<TrackResponse>,
    /// MDA circulations below the strength-rank threshold, not made tracks.
    pub dropped: Vec<Dropped>,
}

/// What ingesting a product did.
#[derive(Debug, Clone)]
pub enum Ingested {
    /// Stored now, its tracks assessed.
    Created(ProductResponse),
    /// Received before: the stored answers.
    Repeat(ProductResponse),
}

impl Ingested {
    pub fn response(&self) -> &ProductResponse {
        match self {
            Ingested::Created(r) | Ingested::Repeat(r) => r,
        }
    }
}

impl Service {
    /// Ingest a product posted by a dispatcher.
    pub async fn ingest_radar_product(
        &self,
        actor: &Actor,
        product: Vec<u8>,
        retime: bool,
    ) -> Result<Ingested, ServiceError> {
        actor.require(&[Role::Dispatcher])?;
        self.ingest(Origin::of(actor), product, retime).await
    }

    /// Ingest a product on behalf of `origin` (its role already checked).
    pub(crate) async fn ingest(
        &self,
        origin: Origin,
        product: Vec<u8>,
        retime: bool,
    ) -> Result<Ingested, ServiceError> {
        let sha256 = sha256_hex(&product);
        if let Some((row, entry)) = self.store.radar_product(&sha256).await? {
            return Ok(Ingested::Repeat(
                self.answer_stored(origin, row, entry).await?,
            ));
        }
        let decoded = decode(&product).map_err(|e| ServiceError::invalid("", e))?;
        let companion = self.companion_of(&decoded).await?;
        let scan = map_decoded(&decoded, companion.as_ref(), &self.radar_mapping)
            .map_err(|e| ServiceError::invalid("", e))?;
        let shift = if retime {
            retime_shift(scan.volume_scan_time, now_utc_millis())
        } else {
            0
        };
        let row = RadarProductRow {
            sha256,
            product,
            product_code: scan.product_code,
            radar_id: scan.radar_id.clone(),
            volume_scan_time: scan.volume_scan_time,
            mapping_config: serde_json::to_string(self.radar_mapping.as_ref())
                .map_err(ServiceError::internal)?,
            retimed_by_s: shift,
            received_at: now_utc_millis(),
        };
        let origin = Origin {
            radar: Some(source(&row, companion.as_ref().map(|c| c.sha256.clone()))?),
            ..origin
        };
        let mut prepared = Vec::with_capacity(scan.tracks.len());
        for (i, track) in moved(&scan.tracks, shift).into_iter().enumerate() {
            let p = self.assess_new(&origin, track).await;
            prepared.push(p.map_err(|e| under(e, &format!("/tracks/{i}")))?);
        }
        let append = product_append(&origin, row, &prepared)?;
        match self.store_product(&append, &prepared).await {
            Ok(stored) => {
                tracing::info!(product = %append.row.sha256, radar = %append.row.radar_id, tracks = prepared.len(), "radar product stored");
                let answers = prepared
                    .into_iter()
                    .zip(stored)
                    .map(|(p, s)| self.finish(p, s))
                    .collect();
                Ok(Ingested::Created(response(&append.row, &scan, answers)))
            }
            // The same product stored concurrently: answered as a repeat.
            Err(StoreError::Conflict(why)) => {
                match self.store.radar_product(&append.row.sha256).await? {
                    Some((row, entry)) => Ok(Ingested::Repeat(
                        self.answer_stored(origin, row, entry).await?,
                    )),
                    None => Err(ServiceError::Conflict(format!(
                        "a track of this product was stored concurrently: {why}"
                    ))),
                }
            }
            Err(e) => Err(e.into()),
        }
    }

    /// Store a product with its tracks in one transaction, their dynamic
    /// checks registered before and abandoned if it fails.
    async fn store_product(
        &self,
        append: &ProductAppend,
        prepared: &[Prepared],
    ) -> Result<Vec<Vec<crate::audit::StoredDecision>>, StoreError> {
        let checks: Vec<_> = prepared
            .iter()
            .filter_map(|p| p.dynamic().cloned())
            .collect();
        for row in &checks {
            self.store.insert_dynamic_check(row).await?;
        }
        let stored = self.store.append_radar_product(append).await;
        if let Err(e) = &stored {
            for row in checks {
                self.abandon_check(row, e).await;
            }
        }
        stored
    }

    /// The stored storm-tracking product (58) of the radar and volume scan
    /// of an MDA or TVS product, if one was received (the first received).
    async fn companion_of(
        &self,
        p: &level3::product::Product,
    ) -> Result<Option<Companion>, ServiceError> {
        if !matches!(p.description.product_code, 141 | 61) {
            return Ok(None);
        }
        let Ok(radar) = radar_id(p, &self.radar_mapping.radar_id_prefix) else {
            return Ok(None);
        };
        let row = self
            .store
            .radar_product_of_scan(&radar, p.description.volume_scan_time, 58)
            .await?;
        row.map(|r| Companion::of(&r.sha256, &r.product))
            .transpose()
    }

    /// The answer to a stored product: its tracks derived again from the
    /// stored bytes, parameters, companion and shift, each answered from
    /// storage. They must be the tracks its chain entry names. A product
    /// stored before products were chain entries (its entry backfilled,
    /// naming no tracks) may have been interrupted between the product and
    /// its tracks: a track not stored is submitted now.
    async fn answer_stored(
        &self,
        origin: Origin,
        row: RadarProductRow,
        entry: RadarProductEntry,
    ) -> Result<ProductResponse, ServiceError> {
        let companion = self
            .stored_companion(entry.companion_sha256.as_deref())
            .await?;
        let scan = stored_scan(&row, companion.as_ref())?;
        let origin = Origin {
            radar: Some(source(&row, entry.companion_sha256.clone())?),
            ..origin
        };
        let mut answers = Vec::with_capacity(scan.tracks.len());
        for (i, track) in moved(&scan.tracks, row.retimed_by_s)
            .into_iter()
            .enumerate()
        {
            let answer = match (
                self.stored_track_answer(track.clone()).await?,
                &entry.tracks,
            ) {
                (Some(a), _) => a,
                (None, None) => match self.submit_from(&origin, track).await {
                    Ok(Submitted::Created(a) | Submitted::Retry(a)) => a,
                    Err(e) => return Err(under(e, &format!("/tracks/{i}"))),
                },
                (None, Some(_)) => {
                    return Err(ServiceError::Store(StoreError::Integrity(format!(
                        "radar product {}: track `{}` of its chain entry is not stored",
                        row.sha256, track.vortex_id
                    ))));
                }
            };
            answers.push(answer);
        }
        if let Some(named) = &entry.tracks
            && !same_tracks(named, &answers)
        {
            return Err(ServiceError::Store(StoreError::Integrity(format!(
                "radar product {}: the tracks derived from it are not those its chain entry names",
                row.sha256
            ))));
        }
        Ok(response(&row, &scan, answers))
    }

    /// The companion a stored product's entry names, read and checked.
    async fn stored_companion(
        &self,
        sha256: Option<&str>,
    ) -> Result<Option<Companion>, ServiceError> {
        let Some(sha256) = sha256 else {
            return Ok(None);
        };
        stored_companion(self.store.as_ref(), sha256)
            .await
            .map(Some)
    }
}

/// A storm-tracking product used as the companion of an MDA or TVS
/// product: its SHA-256 and its decoded form.
pub struct Companion {
    pub sha256: String,
    pub product: level3::product::Product,
}

impl Companion {
    fn of(sha256: &str, bytes: &[u8]) -> Result<Self, ServiceError> {
        let product = decode(bytes)
            .map_err(|e| ServiceError::Internal(format!("stored radar product {sha256}: {e}")))?;
        Ok(Companion {
            sha256: sha256.to_owned(),
            product,
        })
    }
}

/// The stored product `sha256` as a companion (an internal error when it
/// is not stored: a recorded companion is always stored with its entry).
async fn stored_companion(store: &dyn Store, sha256: &str) -> Result<Companion, ServiceError> {
    let (row, _) = store.radar_product(sha256).await?.ok_or_else(|| {
        ServiceError::Internal(format!(
            "the companion radar product {sha256} is not stored"
        ))
    })?;
    Companion::of(&row.sha256, &row.product)
}

/// Whether the answers are the tracks an entry names, in order.
fn same_tracks(named: &[ProductTrack], answers: &[TrackResponse]) -> bool {
    named.len() == answers.len()
        && named.iter().zip(answers).all(|(n, a)| {
            n.vortex_id == a.vortex_id
                && n.observed_at == a.observed_at
                && n.track_hash == a.track_hash
        })
}

/// The product row, its chain entry and each track's append.
fn product_append(
    origin: &Origin,
    row: RadarProductRow,
    prepared: &[Prepared],
) -> Result<ProductAppend, ServiceError> {
    let tracks = prepared
        .iter()
        .map(|p| p.append(origin))
        .collect::<Result<Vec<_>, _>>()?;
    let source = origin
        .radar
        .as_ref()
        .ok_or_else(|| ServiceError::Internal("a radar product without its source".into()))?;
    let entry = RadarProductEntry {
        id: Uuid::new_v4(),
        created_at: row.received_at,
        product_sha256: row.sha256.clone(),
        product_code: row.product_code,
        radar_id: row.radar_id.clone(),
        volume_scan_time: row.volume_scan_time,
        retimed_by_s: row.retimed_by_s,
        mapping: source.mapping.clone(),
        companion_sha256: source.companion_sha256.clone(),
        tracks: Some(
            tracks
                .iter()
                .map(|t| ProductTrack {
                    vortex_id: t.receipt.vortex_id.clone(),
                    observed_at: t.receipt.observed_at,
                    track_hash: t.receipt.body_hash.clone(),
                    track_entry: t.entry.id,
                })
                .collect(),
        ),
        actor: Some(origin.author.clone()),
        request_id: origin.request_id.clone(),
        backfilled: false,
    };
    Ok(ProductAppend { row, entry, tracks })
}

/// What a replay found of a decision's radar product.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RadarReplay {
    /// The product's SHA-256 the decision records; the stored bytes hash
    /// to it (a product that does not is refused, not replayed).
    pub product_sha256: String,
    /// The track derived again (stored product, recorded parameters and
    /// shift) is the recorded track exactly (the same canonical SHA-256).
    pub track_reproduced: bool,
    /// SHA-256 of the canonical JSON of the track derived again.
    pub derived_track_hash: String,
}

/// The track of vortex `recorded.vortex_id` derived again from the stored
/// product `source` names, mapped with the recorded parameters and moved
/// by the recorded shift; and whether it is the recorded track.
pub async fn radar_track(
    store: &dyn crate::store::Store,
    source: &RadarSource,
    recorded: &VortexTrack,
) -> Result<(VortexTrack, RadarReplay), ServiceError> {
    let (row, _) = store
        .radar_product(&source.product_sha256)
        .await?
        .ok_or_else(|| {
            ServiceError::Internal(format!(
                "the radar product {} a decision records is not stored",
                source.product_sha256
            ))
        })?;
    let companion = match &source.companion_sha256 {
        Some(sha256) => Some(stored_companion(store, sha256).await?),
        None => None,
    };
    let scan = map(&row.product, companion.as_ref(), &source.mapping)
        .map_err(|e| ServiceError::Internal(format!("stored radar product {}: {e}", row.sha256)))?;
    let track = moved(&scan.tracks, source.retimed_by_s)
        .into_iter()
        .find(|t| t.vortex_id == recorded.vortex_id)
        .ok_or_else(|| {
            ServiceError::Internal(format!(
                "the stored radar product {} has no track of vortex `{}`",
                row.sha256, recorded.vortex_id
            ))
        })?;
    let hash = |t: &VortexTrack| {
        crate::canonical::canonical_json(t)
            .map(|body| sha256_hex(&body))
            .map_err(ServiceError::internal)
    };
    let derived_track_hash = hash(&track)?;
    let replay = RadarReplay {
        product_sha256: row.sha256,
        track_reproduced: derived_track_hash == hash(recorded)?,
        derived_track_hash,
    };
    Ok((track, replay))
}

/// Decode a product; the error says where it is wrong (block and byte
/// offset).
pub fn decode(product: &[u8]) -> Result<level3::product::Product, String> {
    level3::decode(product).map_err(|e| format!("not a readable product: {e}"))
}

/// Map a decoded product to its scan, with its companion's storm cells;
/// the error says which blocks disagree.
fn map_decoded(
    p: &level3::product::Product,
    companion: Option<&Companion>,
    config: &RadarTrackConfig,
) -> Result<Scan, String> {
    crate::radar::tracks::scan_of(p, companion.map(|c| &c.product), config)
        .map_err(|e| format!("cannot be mapped: {e}"))
}

/// Decode a product and map it to its scan (with its companion).
pub fn map(
    product: &[u8],
    companion: Option<&Companion>,
    config: &RadarTrackConfig,
) -> Result<Scan, String> {
    map_decoded(&decode(product)?, companion, config)
}

/// The scan of a stored product, mapped with its stored parameters (and
/// the companion its entry names); a stored product that no longer decodes
/// or maps is an internal error.
pub fn stored_scan(
    row: &RadarProductRow,
    companion: Option<&Companion>,
) -> Result<Scan, ServiceError> {
    let config: RadarTrackConfig = serde_json::from_str(&row.mapping_config)
        .map_err(|e| ServiceError::Internal(format!("radar product {}: {e}", row.sha256)))?;
    map(&row.product, companion, &config)
        .map_err(|e| ServiceError::Internal(format!("stored radar product {}: {e}", row.sha256)))
}

/// The source every decision of the product's tracks records.
fn source(
    row: &RadarProductRow,
    companion_sha256: Option<String>,
) -> Result<RadarSource, ServiceError> {
    Ok(RadarSource {
        product_sha256: row.sha256.clone(),
        product_code: row.product_code,
        volume_scan_time: row.volume_scan_time,
        retimed_by_s: row.retimed_by_s,
        mapping: serde_json::from_str(&row.mapping_config).map_err(ServiceError::internal)?,
        companion_sha256,
    })
}

/// Whole seconds from the volume scan time to now.
fn retime_shift(volume_scan_time: OffsetDateTime, now: OffsetDateTime) -> i64 {
    (now - volume_scan_time).whole_seconds()
}

/// The tracks with every time moved by `shift_s` seconds.
pub fn moved(tracks: &[VortexTrack], shift_s: i64) -> Vec<VortexTrack> {
    let shift = Duration::seconds(shift_s);
    tracks
        .iter()
        .cloned()
        .map(|mut t| {
            t.observed_at += shift;
            for p in &mut t.path {
                p.at += shift;
            }
            t
        })
        .collect()
}

/// An invalid-input error's pointers under `prefix` (the track's place in
/// the product's answer); any other error as it is.
fn under(e: ServiceError, prefix: &str) -> ServiceError {
    match e {
        ServiceError::Invalid(errors) => {
            ServiceError::Invalid(errors.into_iter().map(|f| f.under(prefix)).collect())
        }
        other => other,
    }
}

fn response(row: &RadarProductRow, scan: &Scan, tracks: Vec<TrackResponse>) -> ProductResponse {
    ProductResponse {
        product_sha256: row.sha256.clone(),
        product_code: row.product_code,
        radar_id: row.radar_id.clone(),
        volume_scan_time: row.volume_scan_time,
        received_at: row.received_at,
        retimed_by_s: row.retimed_by_s,
        tracks,
        dropped: scan.dropped.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use time::macros::datetime;

    /// The shift is whole seconds, and moving by it puts the scan at now
    /// to the second with every path lead time kept (the KLOT 04:22:17
    /// product, `tests/fixtures/nexrad/`).
    #[test]
    fn retimed_tracks_keep_their_lead_times() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/nexrad/LOT_NMD_2021_06_21_04_22_17"
        );
        let scan = map(
            &std::fs::read(path).unwrap(),
            None,
            &RadarTrackConfig::default(),
        )
        .unwrap();
        let now = datetime!(2026-12-20 10:00:00.750 UTC);
        let shift = retime_shift(scan.volume_scan_time, now);
        let tracks = moved(&scan.tracks, shift);
        assert_eq!(tracks.len(), 25);
        for (a, b) in scan.tracks.iter().zip(&tracks) {
            assert_eq!(b.observed_at, datetime!(2026-12-20 10:00:00 UTC));
            for (p, q) in a.path.iter().zip(&b.path) {
                assert_eq!(q.at - b.observed_at, p.at - a.observed_at);
            }
        }
    }
}
