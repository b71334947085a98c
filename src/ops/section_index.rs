//! A spatial index of the network's sections (R*-tree over the bounding boxes
//! of their track segments, in degrees), so that a track's candidate
//! sections are found without scanning the network. The index only narrows
//! the search: every candidate is then checked exactly in the local metric
//! plane by [`crate::ops::corridor::passage`].

use crate::ops::geo::{LatLon, metres_per_degree};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{AABB, RTree};

/// One segment's bounding box, tagged with its section's position in the
/// index's section list.
type SegmentBox = GeomWithData<Rectangle<[f64; 2]>, usize>;

/// The sections of a network, indexed by where their track lies.
pub struct SectionIndex {
    tree: RTree<SegmentBox>,
    sections: usize,
}

impl SectionIndex {
    /// Index sections given as polylines of [lon, lat] positions; the
    /// section's index in `polylines` is what queries return.
    pub fn build<'a>(polylines: impl IntoIterator<Item = &'a [[f64; 2]]>) -> Self {
        let mut boxes = Vec::new();
        let mut sections = 0;
        for (i, line) in polylines.into_iter().enumerate() {
            sections = i + 1;
            for w in line.windows(2) {
                boxes.push(GeomWithData::new(Rectangle::from_corners(w[0], w[1]), i));
            }
        }
        Self {
            tree: RTree::bulk_load(boxes),
            sections,
        }
    }

    /// How many sections were indexed.
    pub fn len(&self) -> usize {
        self.sections
    }

    pub fn is_empty(&self) -> bool {
        self.sections == 0
    }

    /// Sections with a segment whose bounding box meets the [lon, lat] box
    /// `[min, max]`, sorted and deduplicated.
    pub fn within(&self, bounds: &[[f64; 2]; 2]) -> Vec<usize> {
        let envelope = AABB::from_corners(bounds[0], bounds[1]);
        let mut found: Vec<usize> = self
            .tree
            .locate_in_envelope_intersecting(&envelope)
            .map(|b| b.data)
            .collect();
        found.sort_unstable();
        found.dedup();
        found
    }

    /// Sections with a segment within `radius_m` of any of `points` (a
    /// conservative box test: it may return a few more, never fewer),
    /// sorted and deduplicated.
    pub fn near(&self, points: &[LatLon], radius_m: f64) -> Vec<usize> {
        let mut found: Vec<usize> = points
            .iter()
            .flat_map(|p| {
                let (m_lat, m_lon) = metres_per_degree(p.lat_deg.abs() + radius_m / 111_000.0);
                // 1 % margin over the spherical degree lengths
                let (d_lat, d_lon) = (1.01 * radius_m / m_lat, 1.01 * radius_m / m_lon);
                let envelope = AABB::from_corners(
                    [p.lon_deg - d_lon, p.lat_deg - d_lat],
                    [p.lon_deg + d_lon, p.lat_deg + d_lat],
                );
                self.tree
                    .locate_in_envelope_intersecting(&envelope)
                    .map(|b| b.data)
                    .collect::<Vec<_>>()
            })
            .collect();
        found.sort_unstable();
        found.dedup();
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_near_sections_only() {
        let a: Vec<[f64; 2]> = vec![[139.80, 38.90], [139.81, 38.90]];
        let b: Vec<[f64; 2]> = vec![[140.50, 38.90], [140.51, 38.90]];
        let index = SectionIndex::build([a.as_slice(), b.as_slice()]);
        assert_eq!(index.len(), 2);
        let p = LatLon {
            lat_deg: 38.91,
            lon_deg: 139.805,
        };
        // 0.01° of latitude ≈ 1.11 km
        assert_eq!(index.near(&[p], 2000.0), vec![0]);
        assert!(index.near(&[p], 500.0).is_empty());
        let q = LatLon {
            lat_deg: 38.90,
            lon_deg: 140.2,
        };
        // 0.39° of longitude (33.8 km) from a, 0.30° (26.0 km) from b
        assert_eq!(index.near(&[q], 30_000.0), vec![1]);
        assert_eq!(index.near(&[q], 35_000.0), vec![0, 1]);
    }
}
