//! The `--report` table: chains, then every section with its structure,
//! length, speed, gauge and curve, an asterisk on each assumed or estimated
//! value, then the totals per structure.

use crate::import::osm::ATTRIBUTION;
use crate::import::osm::document::Imported;
use crate::ops::line::SectionProperties;
use std::collections::BTreeMap;
use std::fmt::Write;

/// `*` when the section's `pointer` value was assumed or estimated.
fn mark(p: &SectionProperties, pointer: &str) -> &'static str {
    let derived = p
        .provenance
        .as_ref()
        .is_some_and(|v| v.derived.iter().any(|d| d.pointer == pointer));
    if derived { "*" } else { "" }
}

/// The report as text.
pub fn report(imported: &Imported) -> String {
    let line = &imported.line;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} — imported from OpenStreetMap ({ATTRIBUTION})",
        line.name
    );
    let _ = writeln!(
        out,
        "rail ways {} (bridges {}), chains {}, sections {}, node references without a position {}",
        imported.ways,
        imported.bridge_ways,
        imported.chains.len(),
        line.features.len(),
        imported.missing_nodes
    );
    for (i, c) in imported.chains.iter().enumerate() {
        let _ = writeln!(
            out,
            "chain {}: {:.3} km over {} ways",
            i + 1,
            c.length_m / 1000.0,
            c.way_ids.len()
        );
    }
    let _ = writeln!(
        out,
        "\n{:<14} {:>9} {:>9} {:>8}  {:<11} {:>7} {:>6} {:>8} {:>7}",
        "section",
        "km start",
        "km end",
        "length m",
        "structure",
        "km/h",
        "gauge",
        "radius m",
        "cant m"
    );
    let mut totals: BTreeMap<String, (usize, f64)> = BTreeMap::new();
    for s in &line.features {
        let p = &s.properties;
        let length_m = s.geometry.length_m();
        let (radius, cant) = p
            .curves
            .first()
            .map_or(("—".to_string(), "—".to_string()), |c| {
                (format!("{:.0}", c.radius_m), format!("{:.3}", c.cant_m))
            });
        let _ = writeln!(
            out,
            "{:<14} {:>9.3} {:>9.3} {:>8.0}  {:<11} {:>6}{:<1} {:>5}{:<1} {:>7}{:<1} {:>7}",
            s.id,
            p.km_start,
            p.km_end,
            length_m,
            format!("{}{}", p.structure.kind, mark(p, "/structure/height_m")),
            p.line_speed_kmh,
            mark(p, "/line_speed_kmh"),
            p.gauge_mm.map_or("—".into(), |g| g.to_string()),
            mark(p, "/gauge_mm"),
            radius,
            mark(p, "/curves"),
            cant
        );
        let t = totals.entry(p.structure.kind.to_string()).or_default();
        t.0 += 1;
        t.1 += length_m;
    }
    let _ = writeln!(
        out,
        "\n* assumed or estimated (the section's provenance says how); structure* = its height is assumed"
    );
    for (kind, (n, m)) in totals {
        let _ = writeln!(out, "{kind:<11} {n:>4} sections {:>9.3} km", m / 1000.0);
    }
    out
}
