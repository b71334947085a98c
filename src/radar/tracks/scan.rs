//! What the mapping yields from one product: the scan (radar, volume time,
//! product) with its tracks and the circulations it left out, and its
//! errors. Also the shared geometry: a product position to WGS84.
use crate::ids::RadarId;
use crate::ops::track::VortexTrack;
use crate::radar::level3::product::{Point, Product};
use geographiclib_rs::{DirectGeodesic, Geodesic};
use serde::Serialize;
use time::OffsetDateTime;

/// One volume scan's detections as vortex tracks. No tracks: the scan
/// found nothing (an empty product is not an error).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scan {
    pub radar_id: RadarId,
    pub product_code: i16,
    #[serde(with = "time::serde::rfc3339")]
    pub volume_scan_time: OffsetDateTime,
    pub tracks: Vec<VortexTrack>,
    /// Circulations below the strength-rank threshold, not made tracks.
    pub dropped: Vec<Dropped>,
}

/// A circulation the threshold left out, and why.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct Dropped {
    pub circulation_id: String,
    pub strength_rank: u8,
    pub reason: String,
}

/// A product that cannot be mapped: not a vortex product, or its blocks
/// disagree. Never a scan that found nothing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("product {product_code}: {reason}")]
pub struct MappingError {
    pub product_code: i16,
    pub reason: String,
}

impl MappingError {
    pub fn new(p: &Product, reason: impl Into<String>) -> Self {
        MappingError {
            product_code: p.description.product_code,
            reason: reason.into(),
        }
    }
}

/// The radar id: `prefix` and the AWIPS site (the last three characters of
/// the AWIPS id, `NMDLOT` → `LOT`).
pub fn radar_id(p: &Product, prefix: &str) -> Result<RadarId, MappingError> {
    let awips = p.wmo.as_ref().map(|w| w.awips_id.as_str()).unwrap_or("");
    let site = awips
        .get(3..)
        .filter(|s| s.len() == 3 && s.bytes().all(|b| b.is_ascii_alphanumeric()));
    match site {
        Some(site) => Ok(RadarId::from(format!("{prefix}{site}"))),
        None => Err(MappingError::new(
            p,
            format!("no radar site: the AWIPS id `{awips}` is not NNNxxx"),
        )),
    }
}

/// Azimuth (degrees clockwise from north) and ground distance (m) of a
/// symbology position, km east and north of the radar.
pub fn azimuth_range(at: Point) -> (f64, f64) {
    let az = at.x.atan2(at.y).to_degrees().rem_euclid(360.0);
    (az, at.x.hypot(at.y) * 1000.0)
}

/// The WGS84 position of a symbology point: the geodesic from the radar
/// along its azimuth for its distance (Karney's algorithm,
/// `geographiclib-rs`).
pub fn position(p: &Product, at: Point) -> (f64, f64) {
    let (az, s) = azimuth_range(at);
    let d = &p.description;
    Geodesic::wgs84().direct(d.radar_lat_deg, d.radar_lon_deg, az, s)
}

/// Knots to m/s (1 kt = 1852/3600 m/s exactly).
pub fn knots(v: f64) -> f64 {
    v * 1852.0 / 3600.0
}

/// The direction of travel of a motion the product gives as the direction
/// it comes from (NEXRAD convention: MDA MOTION, STI MOVEMENT, the average
/// storm motion).
pub fn heading_from(from_deg: f64) -> f64 {
    (from_deg + 180.0).rem_euclid(360.0)
}
