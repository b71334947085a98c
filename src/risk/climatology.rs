//! The climatology of a region of the SPC record: how many tornadoes per
//! km² and year, and the joint sample of (intensity, length, width,
//! direction) the record gives there.
//!
//! - A **region** is a state (`st`, the state of the tornado's start) or a
//!   latitude/longitude box (a tornado belongs to it when its start point is
//!   inside), over a range of years.
//! - **Rate** λ = n / (years · area). A box's area is that of its spherical
//!   zone on a sphere of radius 6 371.0088 km (the IUGG mean radius):
//!   A = R² (λ₂ − λ₁)(sin φ₂ − sin φ₁). A state's area is its total area
//!   (land and water) from the US Census Bureau's *State Area Measurements*
//!   (2010) for the states listed in [`STATE_AREAS_KM2`], or the area the
//!   caller states.
//! - The **joint sample** keeps each tornado's attributes together (a
//!   simulated tornado is one record drawn at random, [`PathSample`]), so
//!   the correlations of the record (long paths are wide and strong) are
//!   kept. Magnitude −9 (unknown) is not a class: such records keep their
//!   path and draw their intensity from the records of known magnitude
//!   (counted in [`Statistics::unknown_magnitude`]).

use crate::ops::geo::{LatLon, LocalFrame, bearing};
use crate::risk::record::TornadoRecord;
use serde::{Deserialize, Serialize};

/// Mean Earth radius (IUGG), m.
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;
/// Metres per statute mile and per yard (exact, international 1959).
pub const METRES_PER_MILE: f64 = 1609.344;
pub const METRES_PER_YARD: f64 = 0.9144;

/// Total areas (land + water), km², US Census Bureau, "State Area
/// Measurements and Internal Point Coordinates" (2010 census).
pub const STATE_AREAS_KM2: &[(&str, f64)] = &[
    ("OK", 181_037.0),
    ("KS", 213_100.0),
    ("NE", 200_330.0),
    ("TX", 695_662.0),
    ("IA", 145_746.0),
    ("AL", 135_767.0),
    ("MS", 125_438.0),
    ("FL", 170_312.0),
];

/// Which tornadoes of the record form the climatology.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// Tornadoes that started in a state; `area_km2` overrides the table.
    State {
        code: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        area_km2: Option<f64>,
    },
    /// Tornadoes that started inside a box, degrees.
    Box {
        lat_min: f64,
        lat_max: f64,
        lon_min: f64,
        lon_max: f64,
    },
}

impl Region {
    /// Whether `r` belongs to the region (by its start point or state).
    pub fn contains(&self, r: &TornadoRecord) -> bool {
        match self {
            Region::State { code, .. } => r.state.eq_ignore_ascii_case(code),
            Region::Box {
                lat_min,
                lat_max,
                lon_min,
                lon_max,
            } => {
                (*lat_min..=*lat_max).contains(&r.start_lat)
                    && (*lon_min..=*lon_max).contains(&r.start_lon)
            }
        }
    }

    /// The region's area, km², or why it is unknown.
    pub fn area_km2(&self) -> Result<f64, String> {
        match self {
            Region::State {
                area_km2: Some(a), ..
            } => Ok(*a),
            Region::State { code, .. } => STATE_AREAS_KM2
                .iter()
                .find(|(c, _)| c.eq_ignore_ascii_case(code))
                .map(|(_, a)| *a)
                .ok_or_else(|| format!("no area is known for state `{code}`: state area_km2")),
            Region::Box {
                lat_min,
                lat_max,
                lon_min,
                lon_max,
            } => {
                let d_lon = (lon_max - lon_min).to_radians();
                let band = lat_max.to_radians().sin() - lat_min.to_radians().sin();
                Ok(EARTH_RADIUS_M.powi(2) * d_lon * band / 1e6)
            }
        }
    }
}

/// One tornado of the climatology as the simulation draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// F/EF class 0–5, None when the record says −9.
    pub magnitude: Option<u8>,
    /// Whether the rating is on the EF scale (from February 2007).
    pub enhanced: bool,
    pub length_m: f64,
    pub width_m: f64,
    /// Direction of travel, degrees clockwise from north; None when the
    /// record has no end point or a zero length.
    pub heading_deg: Option<f64>,
}

/// What the region's records say.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Statistics {
    pub count: usize,
    pub first_year: i32,
    pub last_year: i32,
    pub years: i32,
    pub area_km2: f64,
    /// λ, tornadoes per km² per year.
    pub rate_per_km2_year: f64,
    /// Records by class F/EF0 … 5.
    pub by_magnitude: [usize; 6],
    /// Records with magnitude −9.
    pub unknown_magnitude: usize,
    /// Rated on the EF scale (from February 2007).
    pub enhanced: usize,
    pub zero_width: usize,
    pub zero_length: usize,
    /// Records without a usable direction (no end point, zero length).
    pub no_direction: usize,
    pub mean_length_km: f64,
    pub mean_width_m: f64,
    /// Directions of travel in 8 sectors of 45° centred on N, NE, E, …
    pub direction_sectors: [usize; 8],
}

/// A region's climatology: its statistics and its joint sample.
#[derive(Debug, Clone)]
pub struct Climatology {
    pub region: Region,
    pub statistics: Statistics,
    pub samples: Vec<PathSample>,
}

impl Climatology {
    /// The climatology of `region` over `years` (inclusive) from `records`.
    pub fn of(
        records: &[TornadoRecord],
        region: Region,
        years: (i32, i32),
    ) -> Result<Climatology, String> {
        let area_km2 = region.area_km2()?;
        let chosen: Vec<&TornadoRecord> = records
            .iter()
            .filter(|r| (years.0..=years.1).contains(&r.year) && region.contains(r))
            .collect();
        if chosen.is_empty() {
            return Err("the region holds no tornado of the record".into());
        }
        let samples: Vec<PathSample> = chosen.iter().map(|r| sample_of(r)).collect();
        let statistics = statistics(&chosen, &samples, years, area_km2);
        Ok(Climatology {
            region,
            statistics,
            samples,
        })
    }

    /// A climatology of given samples and rate (tests, synthetic cases).
    pub fn synthetic(samples: Vec<PathSample>, rate_per_km2_year: f64) -> Climatology {
        let statistics = Statistics {
            count: samples.len(),
            first_year: 0,
            last_year: 0,
            years: 0,
            area_km2: 0.0,
            rate_per_km2_year,
            by_magnitude: [0; 6],
            unknown_magnitude: 0,
            enhanced: 0,
            zero_width: 0,
            zero_length: 0,
            no_direction: samples.iter().filter(|s| s.heading_deg.is_none()).count(),
            mean_length_km: 0.0,
            mean_width_m: 0.0,
            direction_sectors: [0; 8],
        };
        Climatology {
            region: Region::Box {
                lat_min: 0.0,
                lat_max: 0.0,
                lon_min: 0.0,
                lon_max: 0.0,
            },
            statistics,
            samples,
        }
    }
}

/// The path sample of a record: SI lengths, the heading from start to end
/// in the start point's tangent plane.
fn sample_of(r: &TornadoRecord) -> PathSample {
    let has_end = r.end_lat != 0.0 && r.end_lon != 0.0;
    let start = LatLon {
        lat_deg: r.start_lat,
        lon_deg: r.start_lon,
    };
    let heading_deg = (has_end && r.length_mi > 0.0).then(|| {
        let frame = LocalFrame::new(start);
        let end = frame.project(LatLon {
            lat_deg: r.end_lat,
            lon_deg: r.end_lon,
        });
        bearing(frame.project(start), end)
            .to_degrees()
            .rem_euclid(360.0)
    });
    PathSample {
        magnitude: u8::try_from(r.mag).ok().filter(|m| *m <= 5),
        enhanced: (r.year, r.month) >= (2007, 2),
        length_m: r.length_mi * METRES_PER_MILE,
        width_m: r.width_yd * METRES_PER_YARD,
        heading_deg: heading_deg.filter(|h| h.is_finite()),
    }
}

fn statistics(
    chosen: &[&TornadoRecord],
    samples: &[PathSample],
    years: (i32, i32),
    area_km2: f64,
) -> Statistics {
    let count = chosen.len();
    let span = years.1 - years.0 + 1;
    let mut by_magnitude = [0; 6];
    let mut direction_sectors = [0; 8];
    for s in samples {
        if let Some(m) = s.magnitude {
            by_magnitude[m as usize] += 1;
        }
        if let Some(h) = s.heading_deg {
            direction_sectors[(((h + 22.5).rem_euclid(360.0)) / 45.0) as usize % 8] += 1;
        }
    }
    let n = count as f64;
    Statistics {
        count,
        first_year: chosen.iter().map(|r| r.year).min().unwrap_or(years.0),
        last_year: chosen.iter().map(|r| r.year).max().unwrap_or(years.1),
        years: span,
        area_km2,
        rate_per_km2_year: n / (span as f64 * area_km2),
        by_magnitude,
        unknown_magnitude: samples.iter().filter(|s| s.magnitude.is_none()).count(),
        enhanced: samples.iter().filter(|s| s.enhanced).count(),
        zero_width: samples.iter().filter(|s| s.width_m <= 0.0).count(),
        zero_length: samples.iter().filter(|s| s.length_m <= 0.0).count(),
        no_direction: samples.iter().filter(|s| s.heading_deg.is_none()).count(),
        mean_length_km: samples.iter().map(|s| s.length_m).sum::<f64>() / n / 1000.0,
        mean_width_m: samples.iter().map(|s| s.width_m).sum::<f64>() / n,
        direction_sectors,
    }
}
