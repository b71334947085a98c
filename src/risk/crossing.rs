//! The geometry of one tornado against one section, in the line's plane.
//!
//! The tornado moves at V_m along a straight path from `start` over
//! `length_m` (heading clockwise from north); t = 0 at touchdown. Around
//! the path, a point of the section at distance d sees the peak wind
//! [`VortexParams::peak_wind`]`(d)`; it is in **danger** (D ≥ 1 for a train
//! there at speed v) within the reach r = [`VortexParams::reach`]`(U_cr(v))`.
//! For a section and a reach the crossing gives:
//!
//! - ℓ, the length of the section within r of the path, m;
//! - [t₀, t₁], the times the vortex centre is within r of the section, s;
//! - whether the path itself crosses the section's polyline (for the
//!   closed-form check of the estimator).
//!
//! ℓ and [t₀, t₁] are measured on samples every Δ = clamp(r/4, 2 m, 50 m)
//! along the section and along the part of the path inside the section's
//! box widened by r (hand-written: a few lines of sampling; no crate
//! computes buffered-polyline overlaps in a plane more simply).

use crate::ops::geo::{Enu, point_polyline_distance, point_segment_distance};
use crate::risk::line_model::SectionModel;
use crate::risk::params::VortexParams;

/// A tornado placed in the line's plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedTornado {
    pub vortex: VortexParams,
    pub start: Enu,
}

/// The danger a tornado brings to one section at one reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Danger {
    /// ℓ, m.
    pub exposed_m: f64,
    /// Times the centre is within the reach of the section, s after touchdown.
    pub t0_s: f64,
    pub t1_s: f64,
}

impl PlacedTornado {
    /// The end of the path.
    pub fn end(&self) -> Enu {
        self.at_distance(self.vortex.length_m)
    }

    /// The centre after travelling `s` metres.
    pub fn at_distance(&self, s: f64) -> Enu {
        let h = self.vortex.heading_deg.to_radians();
        Enu::new(
            self.start.east + s * h.sin(),
            self.start.north + s * h.cos(),
        )
    }

    /// The path's bounding box, [e_min, n_min, e_max, n_max].
    pub fn bbox(&self) -> [f64; 4] {
        let (a, b) = (self.start, self.end());
        [
            a.east.min(b.east),
            a.north.min(b.north),
            a.east.max(b.east),
            a.north.max(b.north),
        ]
    }

    /// The closest distance of the path to the section, m.
    pub fn closest(&self, section: &SectionModel) -> f64 {
        crate::ops::geo::segment_polyline_distance(self.start, self.end(), &section.points)
    }

    /// Whether the path crosses the section's polyline.
    pub fn crosses(&self, section: &SectionModel) -> bool {
        let (a, b) = (self.start, self.end());
        section
            .points
            .windows(2)
            .any(|w| segments_intersect(a, b, w[0], w[1]))
    }

    /// The danger at reach `r` to `section`, None when no point of the
    /// section is within `r` of the path.
    pub fn danger(&self, section: &SectionModel, r: f64) -> Option<Danger> {
        if r <= 0.0 || !section.near_box(self.bbox(), r) || self.closest(section) >= r {
            return None;
        }
        let step = (r / 4.0).clamp(2.0, 50.0);
        let (a, b) = (self.start, self.end());
        let mut exposed = 0.0;
        for w in section.points.windows(2) {
            let len = w[0].dist(w[1]);
            let n = (len / step).ceil().max(1.0) as usize;
            let dl = len / n as f64;
            for k in 0..n {
                let f = (k as f64 + 0.5) / n as f64;
                let p = lerp(w[0], w[1], f);
                if point_segment_distance(p, a, b) < r {
                    exposed += dl;
                }
            }
        }
        let (s0, s1) = self.clip(section.bbox, r)?;
        let n = ((s1 - s0) / step).ceil().max(1.0) as usize;
        let (mut first, mut last) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..=n {
            let s = s0 + (s1 - s0) * k as f64 / n as f64;
            if point_polyline_distance(self.at_distance(s), &section.points) < r {
                first = first.min(s);
                last = last.max(s);
            }
        }
        if !first.is_finite() {
            // the closest approach lies between samples: one sample's width
            let s = 0.5 * (s0 + s1);
            (first, last) = (s, s);
        }
        let v = self.vortex.v_m_ms;
        Some(Danger {
            exposed_m: exposed.max(step.min(section.length_m)),
            t0_s: (first - step).max(0.0) / v,
            t1_s: (last + step).min(self.vortex.length_m) / v,
        })
    }

    /// The distances along the path [s₀, s₁] inside `bbox` widened by `r`
    /// (Liang–Barsky clipping), None when the path misses it.
    fn clip(&self, bbox: [f64; 4], r: f64) -> Option<(f64, f64)> {
        let h = self.vortex.heading_deg.to_radians();
        let (dx, dy) = (h.sin(), h.cos());
        let (mut s0, mut s1) = (0.0_f64, self.vortex.length_m);
        for (d, p, lo, hi) in [
            (dx, self.start.east, bbox[0] - r, bbox[2] + r),
            (dy, self.start.north, bbox[1] - r, bbox[3] + r),
        ] {
            if d.abs() < 1e-12 {
                if p < lo || p > hi {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo - p) / d, (hi - p) / d);
            s0 = s0.max(a.min(b));
            s1 = s1.min(a.max(b));
        }
        (s0 <= s1).then_some((s0, s1))
    }
}

fn lerp(a: Enu, b: Enu, f: f64) -> Enu {
    Enu::new(
        a.east + f * (b.east - a.east),
        a.north + f * (b.north - a.north),
    )
}

/// Twice the signed area of (a, b, c).
fn orient(a: Enu, b: Enu, c: Enu) -> f64 {
    (b.east - a.east) * (c.north - a.north) - (b.north - a.north) * (c.east - a.east)
}

/// Whether segments a–b and c–d intersect (proper crossings and touching).
pub fn segments_intersect(a: Enu, b: Enu, c: Enu, d: Enu) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    o1 * o2 <= 0.0 && o3 * o4 <= 0.0 && (o1 != 0.0 || o2 != 0.0 || o3 != 0.0 || o4 != 0.0)
}
