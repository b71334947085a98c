//! NEXRAD Level-III detections to vortex tracks (`docs/radar.md`: every
//! rule, its source and its default; the parameters are
//! [`config::RadarTrackConfig`]). Depends on the decoder (`radar::level3`)
//! and on the track type (`ops::track`); the decoder knows nothing of it.
//!
//! - Product 141 (MDA): each circulation at or above the strength-rank
//!   threshold, or TVS-flagged, is a track (`mda`).
//! - Product 61 (TVS): each TVS or ETVS is a track (`tvs`), named by the
//!   storm cell its table gives.
//! - An empty product is a scan that found nothing: no tracks, no error.
//! - Product 58 (storm tracking) carries storm cells, not vortices: alone
//!   it is refused; given with the MDA product of the same radar and volume
//!   scan ([`scans`]), its forecasts extend the paths of the circulations
//!   in its cells, and its cells' motion and forecasts are those of the
//!   TVSs in them (`storms`).
pub mod config;
mod mda;
pub mod scan;
mod storms;
mod table;
mod tvs;
mod tvs_table;

use crate::radar::level3::product::Product;
use config::RadarTrackConfig;
use scan::{MappingError, Scan, radar_id};
use storms::{StormCell, storm_cells};

/// The scan one product describes, with its tracks.
pub fn scan(p: &Product, config: &RadarTrackConfig) -> Result<Scan, MappingError> {
    scan_with(p, config, &[])
}

/// The scans of several products: each MDA and TVS product is one, its
/// circulations or TVSs taking the forecasts (a TVS also the motion) of
/// the storm cells of
/// the storm-tracking product of the same radar (site and position) and
/// volume scan, when one is given. Storm-tracking products are only such
/// companions: alone they yield no scan.
pub fn scans(products: &[Product], config: &RadarTrackConfig) -> Result<Vec<Scan>, MappingError> {
    let mut out = Vec::new();
    for p in products.iter().filter(|p| p.description.product_code != 58) {
        let companion = products
            .iter()
            .find(|s| s.description.product_code == 58 && same_scan(p, s, config));
        let storms = match companion {
            Some(s) => storm_cells(s)?,
            None => Vec::new(),
        };
        out.push(scan_with(p, config, &storms)?);
    }
    Ok(out)
}

/// The scan of one product as the service maps it: an MDA or TVS product
/// with the storm cells of `companion`, the storm-tracking product of the
/// same radar and volume scan, when there is one; a storm-tracking product
/// is a scan with no tracks once its cells read (it serves only as the
/// companion of the MDA and TVS products of its scan).
pub fn scan_of(
    p: &Product,
    companion: Option<&Product>,
    config: &RadarTrackConfig,
) -> Result<Scan, MappingError> {
    if p.description.product_code == 58 {
        storm_cells(p)?;
        return Ok(Scan {
            radar_id: radar_id(p, &config.radar_id_prefix)?,
            product_code: 58,
            volume_scan_time: p.description.volume_scan_time,
            tracks: Vec::new(),
            dropped: Vec::new(),
        });
    }
    let storms = match companion {
        Some(s) if s.description.product_code == 58 && same_scan(p, s, config) => storm_cells(s)?,
        Some(_) => {
            return Err(MappingError::new(
                p,
                "the companion is not the storm-tracking product (58) of the same radar and volume scan",
            ));
        }
        None => Vec::new(),
    };
    scan_with(p, config, &storms)
}

fn same_scan(a: &Product, b: &Product, config: &RadarTrackConfig) -> bool {
    let (da, db) = (&a.description, &b.description);
    radar_id(a, &config.radar_id_prefix).ok() == radar_id(b, &config.radar_id_prefix).ok()
        && da.volume_scan_time == db.volume_scan_time
        && (da.radar_lat_deg, da.radar_lon_deg) == (db.radar_lat_deg, db.radar_lon_deg)
}

fn scan_with(
    p: &Product,
    config: &RadarTrackConfig,
    storms: &[StormCell],
) -> Result<Scan, MappingError> {
    let radar = radar_id(p, &config.radar_id_prefix)?;
    let (tracks, dropped) = match p.description.product_code {
        141 => mda::tracks(p, &radar, config, storms)?,
        61 => (tvs::tracks(p, &radar, config, storms)?, Vec::new()),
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
