//! NEXRAD Level-III detections to vortex tracks (`docs/radar.md`: every
//! rule, its source and its default; the parameters are
//! [`config::RadarTrackConfig`]). Depends on the decoder (`radar::level3`)
//! and on the track type (`ops::track`); the decoder knows nothing of it.
//!
//! - Product 141 (MDA): each circulation at or above the strength-rank
//!   threshold, or TVS-flagged, is a track (`mda`).
//! - Product 61 (TVS): each TVS or ETVS is a track (`tvs`).
//! - An empty product is a scan that found nothing: no tracks, no error.
//! - Product 58 (storm tracking) carries storm cells, not vortices: it is
//!   refused here (joining its forecasts to the circulations of the same
//!   scan is an open point of `docs/radar.md`).
pub mod config;
mod mda;
pub mod scan;
mod table;
mod tvs;

use crate::radar::level3::product::Product;
use config::RadarTrackConfig;
use scan::{MappingError, Scan, radar_id};

/// The scan one product describes, with its tracks.
pub fn scan(p: &Product, config: &RadarTrackConfig) -> Result<Scan, MappingError> {
    let radar = radar_id(p, &config.radar_id_prefix)?;
    let (tracks, dropped) = match p.description.product_code {
        141 => mda::tracks(p, &radar, config)?,
        61 => (tvs::tracks(p, &radar)?, Vec::new()),
        58 => {
            return Err(MappingError::new(
                p,
                "storm tracking information describes storm cells, not vortices; give the MDA (141) or TVS (61) product",
            ));
        }
        other => {
            return Err(MappingError::new(
                p,
                format!("product {other} carries no vortices (141 MDA and 61 TVS do)"),
            ));
        }
    };
    Ok(Scan {
        radar_id: radar,
        product_code: p.description.product_code,
        volume_scan_time: p.description.volume_scan_time,
        tracks,
        dropped,
    })
}
