//! What a way's tags say about its structure, speed and gauge
//! (OpenStreetMap wiki: `bridge`, `tunnel`, `embankment`, `cutting`,
//! `maxspeed`, `gauge` on `railway=rail`).

use crate::import::osm::OsmWay;
use crate::physics::coefficients::Structure;

/// A tag that is present and not `no` (`bridge=viaduct`, `tunnel=yes`, …).
fn set(way: &OsmWay, key: &str) -> bool {
    way.tag(key).is_some_and(|v| v != "no")
}

/// The structure class of a way: of the structures it is tagged with, the
/// most exposed to the wind (bridge > embankment > flat > cutting > tunnel,
/// the order of the coefficient sets' side-force factors 1.6, 1.4, 1, 0.6
/// and sheltered in `reference-data.md` §3). A way tagged both bridge and
/// embankment is a bridge; one tagged both tunnel and bridge is a bridge
/// (never sheltered on a contradiction); untagged is flat.
pub fn structure(way: &OsmWay) -> Structure {
    if set(way, "bridge") {
        Structure::Bridge
    } else if set(way, "embankment") {
        Structure::Embankment
    } else if set(way, "tunnel") && !set(way, "cutting") {
        Structure::Tunnel
    } else if set(way, "cutting") {
        Structure::Cutting
    } else {
        Structure::Flat
    }
}

/// What a way's `maxspeed` says.
#[derive(Debug, Clone, PartialEq)]
pub enum Speed {
    /// A speed, km/h.
    Kmh(f64),
    /// No usable value: absent, `none`, `signals` or a text that is not a
    /// speed (kept, to be named where the default replaces it).
    Unknown(Option<String>),
}

/// 1 mph in km/h (international mile, 1609.344 m).
const KMH_PER_MPH: f64 = 1.609_344;

/// `maxspeed` (or the higher of `maxspeed:forward` / `:backward` where the
/// way has no plain one): `140` km/h, `60 mph`, several values separated by
/// `;` (the highest governs: the line speed is the highest permitted);
/// `none` and `signals` (no fixed limit) are [`Speed::Unknown`].
pub fn speed(way: &OsmWay) -> Speed {
    let values: Vec<&str> = match way.tag("maxspeed") {
        Some(v) => vec![v],
        None => ["maxspeed:forward", "maxspeed:backward"]
            .iter()
            .filter_map(|k| way.tag(k))
            .collect(),
    };
    if values.is_empty() {
        return Speed::Unknown(None);
    }
    let parsed: Option<Vec<f64>> = values
        .iter()
        .flat_map(|v| v.split(';'))
        .map(parse_speed)
        .collect();
    match parsed {
        Some(speeds) if !speeds.is_empty() => Speed::Kmh(speeds.into_iter().fold(0.0, f64::max)),
        _ => Speed::Unknown(Some(values.join(";"))),
    }
}

/// `140`, `140 km/h`, `60 mph` → km/h; anything else (`none`, `signals`) → None.
fn parse_speed(text: &str) -> Option<f64> {
    let t = text.trim();
    let (number, factor) = if let Some(n) = t.strip_suffix("mph") {
        (n.trim(), KMH_PER_MPH)
    } else if let Some(n) = t.strip_suffix("km/h") {
        (n.trim(), 1.0)
    } else {
        (t, 1.0)
    };
    number
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .map(|v| v * factor)
}

/// What a way's `gauge` says.
#[derive(Debug, Clone, PartialEq)]
pub enum Gauge {
    /// One gauge, mm.
    Mm(u32),
    /// Several (`1435;1000`, dual gauge): the first is used (OSM lists the
    /// way's gauges, the first conventionally the main one), so a type of
    /// any other is refused on it: too strict, never too lenient.
    First { mm: u32, tag: String },
    /// No usable value: absent or not a number (kept, to be named).
    Unknown(Option<String>),
}

/// The `gauge` tag.
pub fn gauge(way: &OsmWay) -> Gauge {
    let Some(tag) = way.tag("gauge") else {
        return Gauge::Unknown(None);
    };
    let parsed: Option<Vec<u32>> = tag.split(';').map(|g| g.trim().parse().ok()).collect();
    match parsed.as_deref() {
        Some([mm]) => Gauge::Mm(*mm),
        Some([mm, ..]) => Gauge::First {
            mm: *mm,
            tag: tag.into(),
        },
        _ => Gauge::Unknown(Some(tag.into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn way(tags: &[(&str, &str)]) -> OsmWay {
        OsmWay {
            id: 1,
            tags: tags
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            nodes: vec![],
        }
    }

    /// The more exposed structure wins; `no` is no tag.
    #[test]
    fn structure_takes_the_more_exposed() {
        for (tags, expected) in [
            (vec![], Structure::Flat),
            (vec![("bridge", "yes")], Structure::Bridge),
            (vec![("bridge", "viaduct")], Structure::Bridge),
            (vec![("bridge", "no")], Structure::Flat),
            (
                vec![("bridge", "yes"), ("embankment", "yes")],
                Structure::Bridge,
            ),
            (vec![("embankment", "yes")], Structure::Embankment),
            (vec![("cutting", "yes")], Structure::Cutting),
            (vec![("tunnel", "yes")], Structure::Tunnel),
            (
                vec![("tunnel", "yes"), ("bridge", "yes")],
                Structure::Bridge,
            ),
            (
                vec![("tunnel", "yes"), ("cutting", "yes")],
                Structure::Cutting,
            ),
        ] {
            assert_eq!(structure(&way(&tags)), expected, "{tags:?}");
        }
    }

    /// 60 mph is 96.56 km/h (× 1.609344); the highest of several values.
    #[test]
    fn speeds_in_kmh_and_mph() {
        assert_eq!(speed(&way(&[("maxspeed", "140")])), Speed::Kmh(140.0));
        assert_eq!(speed(&way(&[("maxspeed", "80 km/h")])), Speed::Kmh(80.0));
        let Speed::Kmh(v) = speed(&way(&[("maxspeed", "60 mph")])) else {
            panic!()
        };
        assert!((v - 96.560_64).abs() < 1e-9);
        assert_eq!(speed(&way(&[("maxspeed", "100;80")])), Speed::Kmh(100.0));
        assert_eq!(
            speed(&way(&[
                ("maxspeed:forward", "90"),
                ("maxspeed:backward", "120")
            ])),
            Speed::Kmh(120.0)
        );
        assert_eq!(speed(&way(&[])), Speed::Unknown(None));
        for text in ["none", "signals", "fast", "-5"] {
            assert_eq!(
                speed(&way(&[("maxspeed", text)])),
                Speed::Unknown(Some(text.into()))
            );
        }
    }

    #[test]
    fn gauges() {
        assert_eq!(gauge(&way(&[("gauge", "1435")])), Gauge::Mm(1435));
        assert_eq!(
            gauge(&way(&[("gauge", "1435;1000")])),
            Gauge::First {
                mm: 1435,
                tag: "1435;1000".into()
            }
        );
        assert_eq!(gauge(&way(&[])), Gauge::Unknown(None));
        assert_eq!(
            gauge(&way(&[("gauge", "standard")])),
            Gauge::Unknown(Some("standard".into()))
        );
    }
}
