//! The radar product a decision's track was mapped from (issue 14,
//! `docs/radar.md`): part of the decision's inputs, so that the audit chain
//! holds the product's SHA-256 (a changed stored product no longer hashes
//! to it) and a replay can decode the stored product again, map it with
//! the same parameters and find the same track.
use crate::radar::tracks::config::RadarTrackConfig;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;

/// Where a track came from: one NEXRAD Level-III product.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RadarSource {
    /// SHA-256 of the product file as received (lowercase hex), the key of
    /// the stored product.
    pub product_sha256: String,
    /// The product code (141 MDA, 61 TVS).
    pub product_code: i16,
    /// The product's volume scan start time, as the radar gives it.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub volume_scan_time: OffsetDateTime,
    /// Seconds every time of the product's tracks was moved by before
    /// submission (a retimed historic product); 0: not moved. The track
    /// the radar gave is the recorded track with its times moved back.
    pub retimed_by_s: i64,
    /// The mapping's parameters.
    #[schema(value_type = Object)]
    pub mapping: RadarTrackConfig,
    /// SHA-256 of the storm-tracking product (58) of the same radar and
    /// volume scan whose storm cells the mapping used (the 15–60 min
    /// forecast path; for a TVS also its cell's motion); absent: none was
    /// used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub companion_sha256: Option<String>,
}
