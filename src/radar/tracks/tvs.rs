//! Product 61 (tornado vortex signature) to vortex tracks. Every TVS and
//! elevated TVS the symbology block draws (packets 12 and 26, or packet 20
//! point features of types 5–8) becomes a track: a TVS detection is never
//! dropped. The product gives no wind speed a track could use, so the
//! track has no V_max (every section it may reach is STOP,
//! `operations.md` §5). Rules and defaults: `docs/radar.md`.
//!
//! - Id: the TVS table (`tvs_table`) names the storm cell of each
//!   detection: `RADAR:tvs:<storm id>`, stable across volume scans because
//!   SCIT keeps a cell's id; a second or third detection of one cell adds
//!   `.2`, `.3` in the table's order. A product without table rows keeps
//!   the id by azimuth and range (degrees, km, rounded; not stable).
//! - Motion: that cell's MOVEMENT and forecasts in the storm-tracking
//!   product (58) of the same scan, when given and consistent (the cell is
//!   there, has a plausible motion, and lies within the association
//!   distance of the TVS). Otherwise the motion is unknown: motion zero
//!   with `motion_unknown_up_to_ms` = the configured maximum storm speed,
//!   so that the corridor covers every motion up to it and no section the
//!   vortex might reach within the horizon is CONTINUE.
use crate::ids::{RadarId, VortexId};
use crate::ops::track::{Motion, Position, TrackStatus, VortexTrack};
use crate::physics::plausible::MOTION_SPEED_MS;
use crate::radar::level3::product::{Packet, Point, Product, SymbolDetail};
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{MappingError, azimuth_range, heading_from, knots, position};
use crate::radar::tracks::storms::{StormCell, moved_with};
use crate::radar::tracks::tvs_table::{TvsRow, tvs_rows};

/// A TVS or ETVS as the symbology block draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Detection {
    at: Point,
    elevated: bool,
}

/// The TVS and ETVS symbols, in order.
fn detections(p: &Product) -> Vec<Detection> {
    let mut out = Vec::new();
    for packet in p.symbology.iter().flatten().flatten() {
        if let Packet::Symbols { code, symbols } = packet {
            for s in symbols {
                let elevated = match s.detail {
                    SymbolDetail::PointFeature { feature_type, .. } => match feature_type {
                        5 | 7 => Some(false),
                        6 | 8 => Some(true),
                        _ => None,
                    },
                    _ => match code {
                        12 => Some(false),
                        26 => Some(true),
                        _ => None,
                    },
                };
                if let Some(elevated) = elevated {
                    out.push(Detection { at: s.at, elevated });
                }
            }
        }
    }
    out
}

/// The table rows a detection may be: of its kind, within 1° and 1 nm of
/// its position (the table rounds to whole degrees and nautical miles, the
/// symbology to 1/4 km).
fn is_row_of(d: &Detection, r: &TvsRow) -> bool {
    let (az, m) = azimuth_range(d.at);
    let d_az = (r.azimuth_deg - az + 180.0).rem_euclid(360.0) - 180.0;
    r.elevated == d.elevated && d_az.abs() <= 1.0 && (r.range_nm - m / 1852.0).abs() <= 1.0
}

/// The storm id of each detection, from the table: every detection must
/// have rows whose storm id is one and the same, and every row a
/// detection; else the blocks disagree. None for all when the product has
/// no rows. Also the index of the detection's first row, for the order.
fn storm_ids(
    p: &Product,
    found: &[Detection],
) -> Result<Vec<Option<(usize, String)>>, MappingError> {
    let pages = p.tabular.as_deref().unwrap_or(&[]);
    let rows = tvs_rows(pages).map_err(|e| MappingError::new(p, e))?;
    if rows.is_empty() {
        return Ok(vec![None; found.len()]);
    }
    if let Some(r) = rows.iter().find(|r| !found.iter().any(|d| is_row_of(d, r))) {
        return Err(MappingError::new(
            p,
            format!(
                "TVS table row of storm {} at {}/{} is not drawn in the symbology block",
                r.storm_id, r.azimuth_deg, r.range_nm
            ),
        ));
    }
    let mut out = Vec::with_capacity(found.len());
    for d in found {
        let mine: Vec<(usize, &TvsRow)> = rows
            .iter()
            .enumerate()
            .filter(|(_, r)| is_row_of(d, r))
            .collect();
        match mine.as_slice() {
            [(first, r), rest @ ..] if rest.iter().all(|(_, o)| o.storm_id == r.storm_id) => {
                out.push(Some((*first, r.storm_id.clone())));
            }
            _ => {
                return Err(MappingError::new(
                    p,
                    format!(
                        "the TVS at ({}, {}) km has {} table rows of {} storm cells at its azimuth and range",
                        d.at.x,
                        d.at.y,
                        mine.len(),
                        mine.iter()
                            .map(|(_, r)| &r.storm_id)
                            .collect::<std::collections::BTreeSet<_>>()
                            .len()
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// Each detection's vortex id: by storm cell, a cell's second and later
/// detections (in table order) suffixed `.2`, `.3`, …; by azimuth and
/// range without a table.
fn vortex_ids(
    radar: &RadarId,
    found: &[Detection],
    ids: &[Option<(usize, String)>],
) -> Vec<VortexId> {
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by_key(|&i| ids[i].as_ref().map(|(row, _)| *row));
    let mut out = vec![String::new(); found.len()];
    let mut seen: Vec<&str> = Vec::new();
    for i in order {
        out[i] = match &ids[i] {
            Some((_, storm)) => {
                let n = seen.iter().filter(|s| **s == storm).count();
                seen.push(storm);
                match n {
                    0 => format!("{radar}:tvs:{storm}"),
                    n => format!("{radar}:tvs:{storm}.{}", n + 1),
                }
            }
            None => {
                let (az, s) = azimuth_range(found[i].at);
                format!("{radar}:tvs:{az:.0}-{:.0}", s / 1000.0)
            }
        };
    }
    out.into_iter().map(VortexId::from).collect()
}

/// The storm cell whose motion a detection takes: the one its table row
/// names, with a MOVEMENT of a plausible speed, within the association
/// distance.
fn cell_of<'a>(
    d: &Detection,
    storm: Option<&str>,
    storms: &'a [StormCell],
    config: &RadarTrackConfig,
) -> Option<(&'a StormCell, Motion)> {
    let cell = storms.iter().find(|c| Some(c.id.as_str()) == storm)?;
    let (from, speed_kt) = cell.movement?;
    let motion = Motion {
        speed_ms: knots(speed_kt),
        heading_deg: heading_from(from),
    };
    let apart_m = (d.at.x - cell.at.x).hypot(d.at.y - cell.at.y) * 1000.0;
    let plausible = MOTION_SPEED_MS.contains(motion.speed_ms) && from.is_finite();
    (plausible && apart_m <= config.max_storm_association_m).then_some((cell, motion))
}

/// The tracks of a TVS product, with the storm cells of the storm-tracking
/// product of its scan (none: every motion unknown). The count drawn must
/// be the count the product states (halfwords 47, 48: TVS and ETVS).
pub fn tracks(
    p: &Product,
    radar: &RadarId,
    config: &RadarTrackConfig,
    storms: &[StormCell],
) -> Result<Vec<VortexTrack>, MappingError> {
    let found = detections(p);
    let stated = i64::from(p.description.dependent[3]) + i64::from(p.description.dependent[4]);
    if i64::try_from(found.len()).ok() != Some(stated) {
        return Err(MappingError::new(
            p,
            format!(
                "{} TVS/ETVS drawn, the product states {stated}",
                found.len()
            ),
        ));
    }
    let ids = storm_ids(p, &found)?;
    let vortex_ids = vortex_ids(radar, &found, &ids);
    let mut out = Vec::with_capacity(found.len());
    for ((d, id), vortex_id) in found.iter().zip(&ids).zip(vortex_ids) {
        let storm = id.as_ref().map(|(_, s)| s.as_str());
        let (lat_deg, lon_deg) = position(p, d.at);
        let mut track = VortexTrack {
            radar_id: radar.clone(),
            vortex_id,
            observed_at: p.description.volume_scan_time,
            centre: Position { lat_deg, lon_deg },
            motion: Motion {
                speed_ms: 0.0,
                heading_deg: 0.0,
            },
            v_max_ms: None,
            v_max_upper_ms: None,
            core_radius_m: None,
            model: None,
            path: Vec::new(),
            status: TrackStatus::Active,
            dynamic_check: None,
            motion_unknown_up_to_ms: Some(config.max_storm_speed_ms),
        };
        if let Some((cell, motion)) = cell_of(d, storm, storms, config) {
            let known = VortexTrack {
                motion,
                path: moved_with(p, config, d.at, cell),
                motion_unknown_up_to_ms: None,
                ..track.clone()
            };
            // A cell whose forecasts would make an invalid track (a damaged
            // companion) leaves the motion unknown: the TVS is never dropped.
            if known.validate().is_ok() {
                track = known;
            }
        }
        out.push(track);
    }
    Ok(out)
}
