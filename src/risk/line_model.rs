//! What the risk model keeps of a line: each section's polyline in one local
//! plane, its bounding box, its line speed and, per running speed, its
//! critical wind U_cr — cached per (section, rolling stock) because it
//! depends on nothing else.
//!
//! U_cr(v) is the product's own quasi-static criterion: the RTRI detailed
//! equation's wind at which D_HBN = 1 at the worst direction, for each rolling
//! stock type that runs on the section and each of its curvature cases
//! ([`crate::ops::evaluate::solver`], the code the decision rule uses), the
//! lowest governing. Since D grows with the wind, D ≥ 1 at a peak wind U
//! exactly when U ≥ U_cr. Tunnels are sheltered (U_cr = ∞).

use crate::ops::assess::Network;
use crate::ops::evaluate::policy::{curvatures, gauge_refusal, sheltered};
use crate::ops::evaluate::solver::solver;
use crate::ops::geo::{Enu, LatLon, LocalFrame};
use crate::ops::line::Section;
use std::sync::OnceLock;

/// Steps of the restricted speeds, km/h (`operations.md` §3).
pub const SPEED_STEP_KMH: f64 = 5.0;

/// One section as the risk model sees it.
#[derive(Debug)]
pub struct SectionModel {
    pub id: String,
    pub name: String,
    pub km_start: f64,
    pub km_end: f64,
    pub points: Vec<Enu>,
    /// [east_min, north_min, east_max, north_max], m.
    pub bbox: [f64; 4],
    pub length_m: f64,
    pub line_speed_kmh: f64,
    pub sheltered: bool,
    /// U_cr at 0, 5, 10, … km/h and at the line speed (last), lazily.
    critical: Vec<OnceLock<f64>>,
    /// (rolling stock, structure, curvature cases) the U_cr are computed from.
    cases: Vec<CaseKey>,
}

#[derive(Debug, Clone)]
struct CaseKey {
    vehicle: crate::physics::rolling_stock::RollingStock,
    structure: crate::physics::coefficients::Structure,
    curvature: crate::ops::evaluate::Curvature,
}

/// A line in the local plane about its first point.
#[derive(Debug)]
pub struct LineModel {
    pub origin: LatLon,
    pub frame: LocalFrame,
    pub sections: Vec<SectionModel>,
    /// Union of the sections' boxes.
    pub bbox: [f64; 4],
}

impl LineModel {
    /// The sections of every line of `network`, or what is missing for one.
    pub fn new(network: &Network) -> Result<LineModel, String> {
        let first = network
            .lines
            .iter()
            .flat_map(|l| l.line.features.iter())
            .find_map(|s| s.geometry.coordinates.first())
            .ok_or("the line has no section")?;
        let origin = LatLon {
            lat_deg: first[1],
            lon_deg: first[0],
        };
        let frame = LocalFrame::new(origin);
        let sections = network
            .lines
            .iter()
            .flat_map(|l| l.line.features.iter())
            .map(|s| section_model(s, &frame, network))
            .collect::<Result<Vec<_>, _>>()?;
        let bbox = sections.iter().fold(
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
            |b, s| {
                [
                    b[0].min(s.bbox[0]),
                    b[1].min(s.bbox[1]),
                    b[2].max(s.bbox[2]),
                    b[3].max(s.bbox[3]),
                ]
            },
        );
        Ok(LineModel {
            origin,
            frame,
            sections,
            bbox,
        })
    }

    /// The position of a point of the plane (the inverse of the frame's
    /// projection, by fixed-point iteration on it: converges to a
    /// millimetre within a few steps over tens of km).
    pub fn position(&self, p: Enu) -> LatLon {
        let (m_lat, m_lon) = crate::ops::geo::metres_per_degree(self.origin.lat_deg);
        let mut q = LatLon {
            lat_deg: self.origin.lat_deg + p.north / m_lat,
            lon_deg: self.origin.lon_deg + p.east / m_lon,
        };
        for _ in 0..6 {
            let e = self.frame.project(q);
            q.lat_deg += (p.north - e.north) / m_lat;
            q.lon_deg += (p.east - e.east) / m_lon;
        }
        q
    }
}

fn section_model(
    s: &Section,
    frame: &LocalFrame,
    network: &Network,
) -> Result<SectionModel, String> {
    let points = frame.project_lon_lat(&s.geometry.coordinates);
    let bbox = points.iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p.east),
                b[1].min(p.north),
                b[2].max(p.east),
                b[3].max(p.north),
            ]
        },
    );
    let length_m = points.windows(2).map(|w| w[0].dist(w[1])).sum();
    let props = &s.properties;
    let mut cases = Vec::new();
    for id in &props.rolling_stock {
        let (_, vehicle) = network
            .rolling_stock
            .get(id)
            .ok_or_else(|| format!("section {}: rolling stock `{id}` is not given", s.id))?;
        if let Some(reason) = gauge_refusal(props, vehicle) {
            return Err(format!("section {}: {reason}", s.id));
        }
        for curvature in curvatures(props) {
            cases.push(CaseKey {
                vehicle: vehicle.clone(),
                structure: props.structure.kind,
                curvature,
            });
        }
    }
    if cases.is_empty() && !sheltered(props) {
        return Err(format!("section {}: no rolling stock runs on it", s.id));
    }
    let steps = (props.line_speed_kmh / SPEED_STEP_KMH).floor() as usize + 2;
    Ok(SectionModel {
        id: s.id.clone(),
        name: props.name.clone(),
        km_start: props.km_start,
        km_end: props.km_end,
        points,
        bbox,
        length_m,
        line_speed_kmh: props.line_speed_kmh,
        sheltered: sheltered(props),
        critical: (0..steps).map(|_| OnceLock::new()).collect(),
        cases,
    })
}

impl SectionModel {
    /// U_cr at the line speed, m/s.
    pub fn critical_at_line_speed(&self) -> f64 {
        self.critical_at(self.line_speed_kmh)
    }

    /// U_cr at `kmh` (the line speed or a 5 km/h step below it), m/s: the
    /// lowest over the section's rolling stock and curvature cases; ∞ in a
    /// tunnel, 0 where a case cannot be evaluated (fail-safe: it overturns
    /// at any wind), ∞ where no wind up to the search range reaches D = 1.
    pub fn critical_at(&self, kmh: f64) -> f64 {
        let slot = if kmh >= self.line_speed_kmh {
            self.critical.len() - 1
        } else {
            ((kmh / SPEED_STEP_KMH).round() as usize).min(self.critical.len() - 2)
        };
        *self.critical[slot].get_or_init(|| {
            if self.sheltered {
                return f64::INFINITY;
            }
            self.cases
                .iter()
                .map(
                    |c| match solver(&c.vehicle, c.structure, c.curvature, 0.0, 1.0) {
                        Ok(mut s) => s.critical_wind(kmh).unwrap_or(f64::INFINITY),
                        Err(_) => 0.0,
                    },
                )
                .fold(f64::INFINITY, f64::min)
        })
    }

    /// Whether the box widened by `margin` meets the box `b`.
    pub fn near_box(&self, b: [f64; 4], margin: f64) -> bool {
        self.bbox[0] - margin <= b[2]
            && b[0] <= self.bbox[2] + margin
            && self.bbox[1] - margin <= b[3]
            && b[1] <= self.bbox[3] + margin
    }
}

/// A network of one line and its rolling stock, for planning runs (no
/// stored versions: each document is version 1 with an empty hash).
pub fn network_of(
    line: crate::ops::line::Line,
    stock: Vec<crate::physics::rolling_stock::RollingStock>,
) -> Network {
    use crate::ops::assess::{DataVersion, LineSnapshot};
    let version = |id: &str| DataVersion {
        id: id.to_owned(),
        version: 1,
        content_hash: String::new(),
    };
    Network {
        lines: vec![LineSnapshot {
            version: version(&line.name),
            line,
        }],
        rolling_stock: stock
            .into_iter()
            .map(|v| (v.id.clone(), (version(&v.id), v)))
            .collect(),
    }
}
