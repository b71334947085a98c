//! Product 61 (tornado vortex signature) to vortex tracks. Every TVS and
//! elevated TVS the symbology block draws (packets 12 and 26, or packet 20
//! point features of types 5–8) becomes a track: a TVS detection is never
//! dropped. The product gives no wind speed a track could use and no
//! motion for the detection, so the track has no V_max (every section it
//! may reach is STOP, `operations.md` §5) and its motion is unknown: motion
//! zero with `motion_unknown_up_to_ms` = the configured maximum storm speed,
//! so that its corridor covers every motion up to it and no section it
//! might reach within the horizon is CONTINUE. Its id is the radar, `tvs`
//! and its azimuth and range (degrees, km, rounded), which is not stable
//! across scans (`docs/radar.md`, open points).
use crate::ids::{RadarId, VortexId};
use crate::ops::track::{Motion, Position, TrackStatus, VortexTrack};
use crate::radar::level3::product::{Packet, Point, Product, SymbolDetail};
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{MappingError, azimuth_range, position};

/// Positions of the TVS and ETVS symbols.
fn detections(p: &Product) -> Vec<Point> {
    let mut out = Vec::new();
    for packet in p.symbology.iter().flatten().flatten() {
        if let Packet::Symbols { code, symbols } = packet {
            for s in symbols {
                let tvs = match s.detail {
                    SymbolDetail::PointFeature { feature_type, .. } => {
                        (5..=8).contains(&feature_type)
                    }
                    _ => matches!(code, 12 | 26),
                };
                if tvs {
                    out.push(s.at);
                }
            }
        }
    }
    out
}

/// The tracks of a TVS product. The count drawn must be the count the
/// product states (halfwords 47, 48: TVS and ETVS).
pub fn tracks(
    p: &Product,
    radar: &RadarId,
    config: &RadarTrackConfig,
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
    Ok(found
        .into_iter()
        .map(|at| {
            let (az, s) = azimuth_range(at);
            let (lat_deg, lon_deg) = position(p, at);
            VortexTrack {
                radar_id: radar.clone(),
                vortex_id: VortexId::from(format!("{radar}:tvs:{az:.0}-{:.0}", s / 1000.0)),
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
            }
        })
        .collect())
}
