//! `--plot FILE.svg`: the line in its local plane (km east and north of its
//! first point, equal scales), each section coloured by its structure, with
//! a legend and OpenStreetMap's attribution.

use crate::import::osm::ATTRIBUTION;
use crate::ops::geo::{LatLon, LocalFrame};
use crate::ops::line::Line;
use crate::physics::coefficients::Structure;
use plotters::prelude::*;
use std::collections::BTreeSet;
use std::path::Path;

/// The colour of a structure (the more exposed, the warmer).
fn colour(s: Structure) -> RGBColor {
    match s {
        Structure::Bridge => RGBColor(214, 39, 40),
        Structure::Embankment => RGBColor(255, 127, 14),
        Structure::Flat => RGBColor(44, 160, 44),
        Structure::Cutting => RGBColor(31, 119, 180),
        Structure::Tunnel => RGBColor(90, 90, 90),
    }
}

/// Each section's points in km (east, north) of the first section's first point.
fn projected(line: &Line) -> Vec<(Structure, Vec<(f64, f64)>)> {
    let Some(first) = line
        .features
        .first()
        .and_then(|s| s.geometry.coordinates.first())
    else {
        return Vec::new();
    };
    let frame = LocalFrame::new(LatLon {
        lat_deg: first[1],
        lon_deg: first[0],
    });
    line.features
        .iter()
        .map(|s| {
            let points = frame
                .project_lon_lat(&s.geometry.coordinates)
                .into_iter()
                .map(|p| (p.east / 1000.0, p.north / 1000.0))
                .collect();
            (s.properties.structure.kind, points)
        })
        .collect()
}

/// Equal-scale ranges about the points, padded, and the picture size for them.
fn frame_of(sections: &[(Structure, Vec<(f64, f64)>)]) -> ((f64, f64), (f64, f64), (u32, u32)) {
    let all = sections.iter().flat_map(|(_, p)| p.iter().copied());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let span = (x1 - x0).max(y1 - y0).max(0.1) * 0.06;
    let (x0, x1, y0, y1) = (x0 - span, x1 + span, y0 - span, y1 + span);
    let aspect = ((y1 - y0) / (x1 - x0)).clamp(0.4, 2.5);
    let plot_w = 760.0;
    let size = (plot_w as u32 + 140, (plot_w * aspect) as u32 + 130);
    ((x0, x1), (y0, y1), size)
}

/// Draw the line into `path`.
pub fn plot(line: &Line, path: &Path) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("drawing {}: {e}", path.display());
    let sections = projected(line);
    let ((x0, x1), (y0, y1), size) = frame_of(&sections);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (plot_area, foot) = root.split_vertically(size.1 - 24);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(
            format!("{}: sections by structure", line.name),
            ("sans-serif", 18),
        )
        .margin(14)
        .x_label_area_size(36)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("km east")
        .y_desc("km north")
        .draw()
        .map_err(|e| err(&e))?;
    let mut labelled = BTreeSet::new();
    // Flat track first, the structures over it, thicker and each with a dot
    // at its middle, so that a 10 m bridge shows on a 10 km line.
    let mut sections = sections;
    sections.sort_by_key(|(s, _)| *s != Structure::Flat);
    for (structure, points) in sections {
        let c = colour(structure);
        let width = if structure == Structure::Flat { 2 } else { 4 };
        let middle = points[points.len() / 2];
        let series = chart
            .draw_series(LineSeries::new(points, c.stroke_width(width)))
            .map_err(|e| err(&e))?;
        if labelled.insert(structure.as_str()) {
            series.label(structure.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
            });
        }
        if structure != Structure::Flat {
            chart
                .draw_series(std::iter::once(Circle::new(middle, 4, c.filled())))
                .map_err(|e| err(&e))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    foot.draw(&Text::new(
        format!("Map data {ATTRIBUTION} (openstreetmap.org/copyright)"),
        (14, 4),
        ("sans-serif", 13),
    ))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
