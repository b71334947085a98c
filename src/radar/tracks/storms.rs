//! Product 58 (storm tracking information, STI) as the companion of an MDA
//! product of the same radar and volume scan: its storm cells' forecast
//! positions extend the predicted path of the circulations that lie in
//! them. A storm cell is, in the symbology block, a packet 15 storm id at
//! its position, then SCIT packets 23 (past) and 24 (forecast: a vector
//! from the cell through its forecast positions, one per forecast
//! interval, fewer where the table says NO DATA).
use crate::radar::level3::product::{Packet, Point, Product, SymbolDetail};
use crate::radar::tracks::scan::MappingError;

/// One storm cell and its forecast positions, km east/north of the radar,
/// at 1, 2, … forecast intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct StormCell {
    pub id: String,
    pub at: Point,
    pub forecasts: Vec<Point>,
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
    Ok(out)
}
