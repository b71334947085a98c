//! Product 58 (storm tracking information, STI) as the companion of an MDA
//! product of the same radar and volume scan: its storm cells' forecast
//! positions extend the predicted path of the circulations that lie in
//! them. A storm cell is, in the symbology block, a packet 15 storm id at
//! its position, then SCIT packets 23 (past) and 24 (forecast: a vector
//! from the cell through its forecast positions, one per forecast
//! interval, fewer where the table says NO DATA); in the tabular block,
//! the row of that id, whose MOVEMENT is the cell's motion:
//!
//! ```text
//!  STORM    CURRENT POSITION              FORECAST POSITIONS               ERROR
//!   ID     AZRAN     MOVEMENT    15 MIN    30 MIN    45 MIN    60 MIN    FCST/MEAN
//!         (DEG/NM)  (DEG/KTS)   (DEG/NM)  (DEG/NM)  (DEG/NM)  (DEG/NM)     (NM)
//!   B4     227/ 70   263/ 61     219/ 59   206/ 49   189/ 42   168/ 41    1.0/ 1.0
//!   E4      99/ 20     NEW       NO DATA   NO DATA   NO DATA   NO DATA    0.0/ 0.0
//! ```
//!
//! (KBMX 2015-01-02 02:05:28). A row is recognised by its first two fields
//! (an id with a letter, an az/range); its third is the MOVEMENT, the
//! direction the cell comes from and its speed (deg/kt), or `NEW` (a cell
//! first seen this scan, no motion); anything else is an error.
use crate::ops::track::PathPoint;
use crate::radar::level3::product::{Packet, Point, Product, SymbolDetail};
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::{MappingError, position};
use crate::radar::tracks::table::{fields, pair};
use time::Duration;

/// One storm cell, its forecast positions, km east/north of the radar, at
/// 1, 2, … forecast intervals, and its MOVEMENT (from-direction degrees,
/// knots; None for a new cell or a cell without a row).
#[derive(Debug, Clone, PartialEq)]
pub struct StormCell {
    pub id: String,
    pub at: Point,
    pub forecasts: Vec<Point>,
    pub movement: Movement,
}

/// A MOVEMENT: from-direction degrees, knots.
type Movement = Option<(f64, f64)>;

/// The MOVEMENT of each storm row of the tabular pages, by id.
fn movements(p: &Product) -> Result<Vec<(String, Movement)>, MappingError> {
    let mut out = Vec::new();
    for line in p.tabular.iter().flatten().flatten() {
        let f = fields(line);
        let is_row = f.len() >= 3
            && (1..=4).contains(&f[0].len())
            && f[0].bytes().all(|b| b.is_ascii_alphanumeric())
            && f[0].bytes().any(|b| b.is_ascii_alphabetic())
            && pair(&f[1]).is_some();
        if !is_row {
            continue;
        }
        let movement = match (f[2].as_str(), pair(&f[2])) {
            ("NEW", _) => None,
            (_, Some(m)) => Some(m),
            (_, None) => {
                return Err(MappingError::new(
                    p,
                    format!("storm table row `{}` does not read", line.trim()),
                ));
            }
        };
        out.push((f[0].clone(), movement));
    }
    Ok(out)
}

/// The path of a vortex at `at` that moves with `cell`: the cell's
/// displacement to each of its forecast positions added to the vortex's
/// position, at the forecast intervals after the volume scan time.
pub fn moved_with(
    p: &Product,
    config: &RadarTrackConfig,
    at: Point,
    cell: &StormCell,
) -> Vec<PathPoint> {
    let t0 = p.description.volume_scan_time;
    cell.forecasts
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let (lat_deg, lon_deg) = position(
                p,
                Point {
                    x: at.x + (f.x - cell.at.x),
                    y: at.y + (f.y - cell.at.y),
                },
            );
            let steps = i64::try_from(k + 1).unwrap_or(i64::MAX);
            PathPoint {
                // Saturating: an interval beyond the calendar is a point
                // beyond the horizon (operations.md §5), not a panic.
                at: t0.saturating_add(Duration::seconds(
                    config.storm_forecast_interval_s.saturating_mul(steps),
                )),
                lat_deg,
                lon_deg,
            }
        })
        .collect()
}

/// The storm cells of a storm-tracking product, in order.
pub fn storm_cells(p: &Product) -> Result<Vec<StormCell>, MappingError> {
    let mut out: Vec<StormCell> = Vec::new();
    for packet in p.symbology.iter().flatten().flatten() {
        match packet {
            Packet::Symbols { code: 15, symbols } => {
                for s in symbols {
                    if let SymbolDetail::StormId { storm_id } = &s.detail {
                        out.push(StormCell {
                            id: storm_id.trim().to_owned(),
                            at: s.at,
                            forecasts: Vec::new(),
                            movement: None,
                        });
                    }
                }
            }
            Packet::Scit { code: 24, packets } => {
                let points = packets.iter().find_map(|k| match k {
                    Packet::LinkedVector { points, .. } => Some(points),
                    _ => None,
                });
                match (out.last_mut(), points) {
                    (Some(cell), Some(points)) if points.first() == Some(&cell.at) => {
                        cell.forecasts = points[1..].to_vec();
                    }
                    _ => {
                        return Err(MappingError::new(
                            p,
                            "a storm forecast (packet 24) does not start at the storm cell drawn before it",
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    let moves = movements(p)?;
    for cell in &mut out {
        cell.movement = moves
            .iter()
            .find(|(id, _)| *id == cell.id)
            .and_then(|(_, m)| *m);
    }
    Ok(out)
}
