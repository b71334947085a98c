//! What the subcommands share: a runtime for those that talk to a
//! database, reading JSON inputs, reporting field errors, and drawing
//! stacked time-series panels as SVG (plotters).

use anyhow::{Context, anyhow};
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

use crate::physics::coefficients::FieldError;

/// A multi-threaded tokio runtime for the commands that talk to a database.
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?)
}

/// Read and parse a JSON file, naming it in errors.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Every field error, one per line, with its JSON pointer.
pub fn field_errors(errors: Vec<FieldError>) -> anyhow::Error {
    let lines: Vec<String> = errors.iter().map(|e| format!("  {e}")).collect();
    anyhow!("invalid input:\n{}", lines.join("\n"))
}

/// One panel: several named curves over t, in one unit.
pub struct Panel {
    pub title: String,
    pub x_label: &'static str,
    pub y_label: &'static str,
    /// (legend name, colour, values at each t); non-finite values are skipped.
    pub curves: Vec<(String, RGBColor, Vec<f64>)>,
    pub stroke_width: u32,
}

/// A padded range of the finite values of the given series (±1 around a
/// constant, −1..1 when there is none).
fn value_range<'a>(values: impl Iterator<Item = &'a [f64]>) -> Range<f64> {
    let (lo, hi) = values
        .flat_map(|v| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return -1.0..1.0;
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (lo - pad)..(hi + pad)
}

fn plot_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing the plot: {e}")
}

/// Draw `panels` stacked over the shared time axis `t` into an SVG file.
pub fn plot_panels(
    path: &Path,
    size: (u32, u32),
    t: &[f64],
    panels: &[Panel],
) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    for (area, panel) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        draw_panel(area, t, panel)?;
    }
    root.present().map_err(plot_error)?;
    Ok(())
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    t: &[f64],
    panel: &Panel,
) -> anyhow::Result<()> {
    let t_range = value_range(std::iter::once(t));
    let y_range = value_range(panel.curves.iter().map(|(_, _, v)| v.as_slice()));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(t_range, y_range)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label)
        .y_desc(panel.y_label)
        .draw()
        .map_err(plot_error)?;
    for (name, colour, values) in &panel.curves {
        let points = t
            .iter()
            .copied()
            .zip(values.iter().copied())
            .filter(|(_, y)| y.is_finite());
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(
                points,
                colour.stroke_width(panel.stroke_width),
            ))
            .map_err(plot_error)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}
