//! Product 141 (mesocyclone detection, MDA) to vortex tracks. A
//! circulation is, in the symbology block, a packet 20 point feature (type
//! 9 MDA, 10 elevated, 11 weak, with its radius), the packet 8 text at the
//! same position giving its id, and optionally SCIT packets 23 (past
//! positions) and 24 (its forecast position); in the tabular block, the row
//! of that id (`table`). Rules and defaults: `docs/radar.md`.
use crate::ids::{RadarId, VortexId};
use crate::ops::track::{Motion, PathPoint, Position, TrackStatus, VortexTrack};
use crate::physics::plausible::V_MAX_MS;
use crate::radar::level3::product::{Packet, Point, Product, SymbolDetail};
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{
    Dropped, MappingError, azimuth_range, heading_from, knots, position,
};
use crate::radar::tracks::storms::{StormCell, moved_with};
use crate::radar::tracks::table::{MdaRow, average_motion, mda_rows};
use time::Duration;

/// A circulation as the symbology block draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Circulation {
    pub at: Point,
    pub feature_type: u16,
    pub radius_km: Option<f64>,
    pub id: String,
    pub forecast: Option<Point>,
}

/// The circulations of the symbology block, in order.
pub fn circulations(p: &Product) -> Result<Vec<Circulation>, MappingError> {
    let mut out: Vec<Circulation> = Vec::new();
    for packet in p.symbology.iter().flatten().flatten() {
        match packet {
            Packet::Symbols { code: 20, symbols } => {
                for s in symbols {
                    let SymbolDetail::PointFeature {
                        feature_type,
                        radius,
                        ..
                    } = s.detail
                    else {
                        continue;
                    };
                    out.push(Circulation {
                        at: s.at,
                        feature_type,
                        radius_km: radius,
                        id: String::new(),
                        forecast: None,
                    });
                }
            }
            Packet::Text {
                code: 8, at, text, ..
            } => {
                let c = out
                    .iter_mut()
                    .rev()
                    .find(|c| c.at == *at && c.id.is_empty())
                    .ok_or_else(|| {
                        MappingError::new(
                            p,
                            format!(
                                "circulation id `{}` at ({}, {}) km has no circulation",
                                text.trim(),
                                at.x,
                                at.y
                            ),
                        )
                    })?;
                c.id = text.trim().to_owned();
            }
            Packet::Scit { code: 24, packets } => forecast(p, &mut out, packets)?,
            _ => {}
        }
    }
    Ok(out)
}

/// A forecast (packet 24: the `%` symbol and the vector from the
/// circulation to it) belongs to the circulation its vector starts at,
/// which must be the last one drawn.
fn forecast(p: &Product, out: &mut [Circulation], packets: &[Packet]) -> Result<(), MappingError> {
    let at = packets.iter().find_map(|k| match k {
        Packet::SpecialSymbol { at, .. } => Some(*at),
        _ => None,
    });
    let from = packets.iter().find_map(|k| match k {
        Packet::LinkedVector { points, .. } => points.first().copied(),
        _ => None,
    });
    match (out.last_mut(), at, from) {
        (Some(c), Some(at), Some(from)) if from == c.at => {
            c.forecast = Some(at);
            Ok(())
        }
        _ => Err(MappingError::new(
            p,
            "a forecast (packet 24) does not start at the circulation drawn before it",
        )),
    }
}

/// A circulation the symbology block gives no id (no packet 8, as in the
/// KOKX 2011 product) takes the id of the one table row whose azimuth and
/// range (whole degrees and nautical miles) are its own, rounded; none or
/// several such rows is an error.
fn name_by_position(
    p: &Product,
    circulations: &mut [Circulation],
    rows: &[MdaRow],
) -> Result<(), MappingError> {
    for c in circulations.iter_mut().filter(|c| c.id.is_empty()) {
        let (az, m) = azimuth_range(c.at);
        let near = |r: &&MdaRow| {
            let d_az = (r.azimuth_deg - az + 180.0).rem_euclid(360.0) - 180.0;
            d_az.abs() <= 0.5 + 1e-6 && (r.range_nm - m / 1852.0).abs() <= 0.5 + 1e-6
        };
        let matches: Vec<&MdaRow> = rows.iter().filter(near).collect();
        let [row] = matches.as_slice() else {
            return Err(MappingError::new(
                p,
                format!(
                    "the circulation at ({}, {}) km has no id and {} table rows at its azimuth and range",
                    c.at.x,
                    c.at.y,
                    matches.len()
                ),
            ));
        };
        c.id = row.id.clone();
    }
    Ok(())
}

/// The tracks of an MDA product and the circulations the threshold left
/// out.
pub fn tracks(
    p: &Product,
    radar: &RadarId,
    config: &RadarTrackConfig,
    storms: &[StormCell],
) -> Result<(Vec<VortexTrack>, Vec<Dropped>), MappingError> {
    let pages = p.tabular.as_deref().unwrap_or(&[]);
    let rows = mda_rows(pages).map_err(|e| MappingError::new(p, e))?;
    let mut circulations = circulations(p)?;
    name_by_position(p, &mut circulations, &rows)?;
    if let Some(r) = rows
        .iter()
        .find(|r| !circulations.iter().any(|c| c.id == r.id))
    {
        return Err(MappingError::new(
            p,
            format!(
                "circulation {} of the table is not in the symbology block",
                r.id
            ),
        ));
    }
    let average = average_motion(pages);
    let (mut tracks, mut dropped) = (Vec::new(), Vec::new());
    for c in &circulations {
        let row = rows.iter().find(|r| r.id == c.id);
        if let Some(r) = row.filter(|r| r.strength_rank < config.min_strength_rank && !r.tvs) {
            dropped.push(Dropped {
                circulation_id: c.id.clone(),
                strength_rank: r.strength_rank,
                reason: format!(
                    "strength rank {} below {}, no TVS",
                    r.strength_rank, config.min_strength_rank
                ),
            });
            continue;
        }
        let storm = row.and_then(|r| storms.iter().find(|s| s.id == r.storm_id));
        tracks.push(track(p, (radar, config), c, row, average, storm)?);
    }
    Ok((tracks, dropped))
}

/// The circulation's motion: its own, else the product's average storm
/// motion; both given as the direction of origin, in knots.
fn motion(
    p: &Product,
    c: &Circulation,
    row: Option<&MdaRow>,
    average: Option<(f64, f64)>,
) -> Result<Motion, MappingError> {
    let (from, speed_kt) = row.and_then(|r| r.motion).or(average).ok_or_else(|| {
        MappingError::new(
            p,
            format!(
                "circulation {} has no motion and the product no average motion",
                c.id
            ),
        )
    })?;
    Ok(Motion {
        speed_ms: knots(speed_kt),
        heading_deg: heading_from(from),
    })
}

/// V_max = V_t + V_m with V_t the larger of the low-level and the maximum
/// rotational velocity; its upper bound with V_t times the sampling factor,
/// at most the plausible maximum. None without a row or a rotation.
fn wind(
    row: Option<&MdaRow>,
    motion: &Motion,
    config: &RadarTrackConfig,
) -> (Option<f64>, Option<f64>) {
    let Some(v_t) = row
        .map(|r| knots(r.low_level_rv_kt.max(r.max_rv_kt)))
        .filter(|v| *v > 0.0)
    else {
        return (None, None);
    };
    let v_max = v_t + motion.speed_ms;
    // min then max, not clamp: a V_max above the plausible maximum must
    // reach validation (and be refused there), not panic here.
    let upper = (config.rotational_velocity_factor * v_t + motion.speed_ms)
        .min(V_MAX_MS.max)
        .max(v_max);
    (Some(v_max), Some(upper))
}

/// The predicted path: the MDA forecast position, then the circulation
/// moved as its storm cell's forecasts move it (`storms::moved_with`).
fn path(
    p: &Product,
    config: &RadarTrackConfig,
    c: &Circulation,
    storm: Option<&StormCell>,
) -> Vec<PathPoint> {
    let mut out: Vec<PathPoint> = c
        .forecast
        .map(|f| {
            let (lat_deg, lon_deg) = position(p, f);
            PathPoint {
                // Saturating: a configured lead beyond the calendar is a
                // path point beyond the horizon (operations.md §5), not a
                // panic.
                at: p
                    .description
                    .volume_scan_time
                    .saturating_add(Duration::seconds(config.mda_forecast_lead_s)),
                lat_deg,
                lon_deg,
            }
        })
        .into_iter()
        .collect();
    if let Some(s) = storm {
        out.extend(moved_with(p, config, c.at, s));
    }
    out
}

fn track(
    p: &Product,
    (radar, config): (&RadarId, &RadarTrackConfig),
    c: &Circulation,
    row: Option<&MdaRow>,
    average: Option<(f64, f64)>,
    storm: Option<&StormCell>,
) -> Result<VortexTrack, MappingError> {
    let observed_at = p.description.volume_scan_time;
    let motion = motion(p, c, row, average)?;
    let (v_max_ms, v_max_upper_ms) = wind(row, &motion, config);
    let (lat_deg, lon_deg) = position(p, c.at);
    let core_radius_m = c
        .radius_km
        .map(|r| r * 1000.0)
        .filter(|r| *r > 0.0 && *r <= config.max_tornado_core_radius_m);
    let track = VortexTrack {
        radar_id: radar.clone(),
        vortex_id: VortexId::from(format!("{radar}:mda:{}", c.id)),
        observed_at,
        centre: Position { lat_deg, lon_deg },
        motion,
        v_max_ms,
        v_max_upper_ms,
        core_radius_m,
        model: None,
        path: path(p, config, c, storm),
        status: TrackStatus::Active,
        dynamic_check: None,
        motion_unknown_up_to_ms: None,
    };
    track.validate().map_err(|errors| {
        let what: Vec<String> = errors
            .iter()
            .map(|e| format!("{} {}", e.pointer, e.message))
            .collect();
        MappingError::new(
            p,
            format!(
                "circulation {} makes an invalid track: {}",
                c.id,
                what.join("; ")
            ),
        )
    })?;
    Ok(track)
}
