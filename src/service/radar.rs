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
use crate::audit::radar_source::RadarSource;
use crate::canonical::sha256_hex;
use crate::ids::RadarId;
use crate::ops::track::VortexTrack;
use crate::radar::level3;
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{Dropped, Scan};
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::submit::{Origin, Submitted, TrackResponse};
use crate::store::{RadarProductRow, StoreError, now_utc_millis};
use serde::Serialize;
use time::{Duration, OffsetDateTime};
use utoipa::ToSchema;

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
        if let Some(row) = self.store.radar_product(&sha256).await? {
            return Ok(Ingested::Repeat(self.answer_stored(origin, row).await?));
        }
        let scan = map(&product, &self.radar_mapping).map_err(|e| ServiceError::invalid("", e))?;
        let shift = if retime {
            retime_shift(scan.volume_scan_time, now_utc_millis())
        } else {
            0
        };
        let tracks = moved(&scan.tracks, shift);
        for (i, t) in tracks.iter().enumerate() {
            self.admissible(t)
                .map_err(|e| under(e, &format!("/tracks/{i}")))?;
        }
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
        match self.store.insert_radar_product(&row).await {
            Ok(()) => {}
            // The same product stored concurrently: answered as a repeat.
            Err(StoreError::Conflict(_)) => {
                let row = self
                    .store
                    .radar_product(&row.sha256)
                    .await?
                    .ok_or_else(|| {
                        ServiceError::Internal("a conflicting radar product is not stored".into())
                    })?;
                return Ok(Ingested::Repeat(self.answer_stored(origin, row).await?));
            }
            Err(e) => return Err(e.into()),
        }
        tracing::info!(product = %row.sha256, radar = %row.radar_id, tracks = tracks.len(), "radar product stored");
        let answers = self.submit_tracks(&origin, &row, tracks, false).await?;
        Ok(Ingested::Created(response(&row, &scan, answers)))
    }

    /// The answer to a stored product: its tracks derived again from the
    /// stored bytes, parameters and shift, each answered from storage, or
    /// submitted now if it was not stored.
    async fn answer_stored(
        &self,
        origin: Origin,
        row: RadarProductRow,
    ) -> Result<ProductResponse, ServiceError> {
        let scan = stored_scan(&row)?;
        let tracks = moved(&scan.tracks, row.retimed_by_s);
        let answers = self.submit_tracks(&origin, &row, tracks, true).await?;
        Ok(response(&row, &scan, answers))
    }

    /// Submit each track with the product as its source; with `stored_first`
    /// a track received before is answered from storage whatever the clock.
    async fn submit_tracks(
        &self,
        origin: &Origin,
        row: &RadarProductRow,
        tracks: Vec<VortexTrack>,
        stored_first: bool,
    ) -> Result<Vec<TrackResponse>, ServiceError> {
        let origin = Origin {
            radar: Some(source(row)?),
            ..origin.clone()
        };
        let mut answers = Vec::with_capacity(tracks.len());
        for (i, track) in tracks.into_iter().enumerate() {
            if stored_first && let Some(answer) = self.stored_track_answer(track.clone()).await? {
                answers.push(answer);
                continue;
            }
            let answer = match self.submit_from(&origin, track).await {
                Ok(Submitted::Created(a) | Submitted::Retry(a)) => a,
                Err(e) => return Err(under(e, &format!("/tracks/{i}"))),
            };
            answers.push(answer);
        }
        Ok(answers)
    }

    /// A track the submission would take: valid, and near the clock.
    fn admissible(&self, track: &VortexTrack) -> Result<(), ServiceError> {
        track.validate().map_err(ServiceError::Invalid)?;
        crate::service::submit::check_clock(track, now_utc_millis(), &self.config)
    }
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
    let row = store
        .radar_product(&source.product_sha256)
        .await?
        .ok_or_else(|| {
            ServiceError::Internal(format!(
                "the radar product {} a decision records is not stored",
                source.product_sha256
            ))
        })?;
    let scan = map(&row.product, &source.mapping)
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

/// Decode a product and map it to its scan; the error says where the
/// product is wrong (block and byte offset) or which blocks disagree.
pub fn map(product: &[u8], config: &RadarTrackConfig) -> Result<Scan, String> {
    let decoded = level3::decode(product).map_err(|e| format!("not a readable product: {e}"))?;
    crate::radar::tracks::scan(&decoded, config).map_err(|e| format!("cannot be mapped: {e}"))
}

/// The scan of a stored product, mapped with its stored parameters; a
/// stored product that no longer decodes or maps is an internal error.
pub fn stored_scan(row: &RadarProductRow) -> Result<Scan, ServiceError> {
    let config: RadarTrackConfig = serde_json::from_str(&row.mapping_config)
        .map_err(|e| ServiceError::Internal(format!("radar product {}: {e}", row.sha256)))?;
    map(&row.product, &config)
        .map_err(|e| ServiceError::Internal(format!("stored radar product {}: {e}", row.sha256)))
}

/// The source every decision of the product's tracks records.
fn source(row: &RadarProductRow) -> Result<RadarSource, ServiceError> {
    Ok(RadarSource {
        product_sha256: row.sha256.clone(),
        product_code: row.product_code,
        volume_scan_time: row.volume_scan_time,
        retimed_by_s: row.retimed_by_s,
        mapping: serde_json::from_str(&row.mapping_config).map_err(ServiceError::internal)?,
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
        let scan = map(&std::fs::read(path).unwrap(), &RadarTrackConfig::default()).unwrap();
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
