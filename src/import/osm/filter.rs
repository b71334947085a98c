//! Which ways make the line: `railway=rail`, every `TAG=VALUE` filter the
//! caller gives, and within a bounding box.

use crate::import::osm::{OsmNode, OsmWay};

/// A `TAG=VALUE` filter: the way must have tag `key` equal to `value`
/// (`value` `*`: any value).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TagFilter {
    pub key: String,
    pub value: String,
}

impl std::str::FromStr for TagFilter {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once('=') {
            Some((k, v)) if !k.is_empty() && !v.is_empty() => Ok(TagFilter {
                key: k.into(),
                value: v.into(),
            }),
            _ => Err(format!("`{s}` is not TAG=VALUE")),
        }
    }
}

/// A box in WGS84 degrees: `min_lon,min_lat,max_lon,max_lat` (west,
/// south, east, north, as OpenStreetMap's own bbox parameter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BBox {
    pub min_lon: f64,
    pub min_lat: f64,
    pub max_lon: f64,
    pub max_lat: f64,
}

impl std::str::FromStr for BBox {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("`{s}` is not four numbers min_lon,min_lat,max_lon,max_lat"))?;
        let [min_lon, min_lat, max_lon, max_lat] = v[..] else {
            return Err(format!(
                "`{s}` is not four numbers min_lon,min_lat,max_lon,max_lat"
            ));
        };
        let ok = (-180.0..=180.0).contains(&min_lon)
            && (-180.0..=180.0).contains(&max_lon)
            && (-90.0..=90.0).contains(&min_lat)
            && (-90.0..=90.0).contains(&max_lat)
            && min_lon < max_lon
            && min_lat < max_lat;
        if !ok {
            return Err(format!(
                "`{s}`: need -180 ≤ min_lon < max_lon ≤ 180 and -90 ≤ min_lat < max_lat ≤ 90"
            ));
        }
        Ok(BBox {
            min_lon,
            min_lat,
            max_lon,
            max_lat,
        })
    }
}

impl BBox {
    fn contains(&self, n: &OsmNode) -> bool {
        (self.min_lon..=self.max_lon).contains(&n.lon)
            && (self.min_lat..=self.max_lat).contains(&n.lat)
    }
}

/// The ways of the line: tagged `railway=rail` and every filter; with a
/// box, each way clipped to the runs of its consecutive nodes inside it
/// (each of at least two nodes: a way leaving the box and coming back gives
/// two pieces, never a jump across the outside).
pub fn select(ways: &[OsmWay], filters: &[TagFilter], bbox: Option<BBox>) -> Vec<OsmWay> {
    let wanted = |w: &OsmWay| {
        w.tag("railway") == Some("rail")
            && filters.iter().all(|f| {
                w.tag(&f.key)
                    .is_some_and(|v| f.value == "*" || v == f.value)
            })
    };
    let mut out = Vec::new();
    for w in ways.iter().filter(|w| wanted(w)) {
        let Some(b) = bbox else {
            out.push(w.clone());
            continue;
        };
        for run in w.nodes.split(|n| !b.contains(n)) {
            if run.len() >= 2 {
                out.push(OsmWay {
                    id: w.id,
                    tags: w.tags.clone(),
                    nodes: run.to_vec(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn way(id: i64, tags: &[(&str, &str)], lons: &[f64]) -> OsmWay {
        OsmWay {
            id,
            tags: tags
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            nodes: lons
                .iter()
                .enumerate()
                .map(|(i, &lon)| OsmNode {
                    id: id * 100 + i as i64,
                    lat: 47.0,
                    lon,
                })
                .collect(),
        }
    }

    #[test]
    fn rail_ways_matching_every_filter() {
        let ways = vec![
            way(1, &[("railway", "rail"), ("usage", "main")], &[9.0, 9.1]),
            way(
                2,
                &[("railway", "rail"), ("service", "siding")],
                &[9.0, 9.1],
            ),
            way(3, &[("railway", "tram")], &[9.0, 9.1]),
        ];
        let ids = |v: Vec<OsmWay>| v.iter().map(|w| w.id).collect::<Vec<_>>();
        assert_eq!(ids(select(&ways, &[], None)), [1, 2]);
        let main: TagFilter = "usage=main".parse().unwrap();
        assert_eq!(ids(select(&ways, &[main], None)), [1]);
        let any: TagFilter = "service=*".parse().unwrap();
        assert_eq!(ids(select(&ways, &[any], None)), [2]);
        assert!("usage".parse::<TagFilter>().is_err());
    }

    /// A way that leaves the box and comes back is two pieces.
    #[test]
    fn the_box_clips_ways_into_runs() {
        let ways = vec![way(1, &[("railway", "rail")], &[9.0, 9.1, 9.5, 9.2, 9.3])];
        let b: BBox = "8.9,46.9,9.4,47.1".parse().unwrap();
        let got = select(&ways, &[], Some(b));
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].nodes.len(), 2);
        assert_eq!(got[1].nodes.len(), 2);
        assert!("9.4,46.9,8.9,47.1".parse::<BBox>().is_err());
        assert!("1,2,3".parse::<BBox>().is_err());
    }
}
