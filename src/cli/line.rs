//! `tornado-guard line import-osm FILE --line-id ID …`: a line document
//! from OpenStreetMap data (`import::osm`, `docs/lines.md`).

use crate::import::osm::document::{ImportOptions, import};
use crate::import::osm::filter::{BBox, TagFilter};
use crate::import::osm::sections::{SectionOptions, source};
use crate::import::osm::{plot, read, report};
use crate::ops::line::{ID_RULE, valid_id};
use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct LineArgs {
    #[command(subcommand)]
    pub command: LineCommand,
}

#[derive(Debug, Subcommand)]
pub enum LineCommand {
    /// A line document from OpenStreetMap data (.osm.pbf, .osm XML or
    /// Overpass API JSON), ready for `PUT /v1/lines/{id}`.
    ImportOsm(ImportOsmArgs),
}

#[derive(Debug, Args)]
pub struct ImportOsmArgs {
    /// The OpenStreetMap file.
    pub file: PathBuf,
    /// The line id (the section ids are LINE-CHAIN-NNN).
    #[arg(long)]
    pub line_id: String,
    /// The line's name; default: the ways' most common `name` tag.
    #[arg(long)]
    pub name: Option<String>,
    /// Keep only ways tagged TAG=VALUE (VALUE `*`: any); repeat for several.
    #[arg(long = "filter", value_name = "TAG=VALUE")]
    pub filters: Vec<TagFilter>,
    /// Keep only what lies within min_lon,min_lat,max_lon,max_lat (degrees).
    #[arg(long, allow_hyphen_values = true)]
    pub bbox: Option<BBox>,
    /// The longest a section may be, m.
    #[arg(long, default_value_t = 2000.0)]
    pub max_section_m: f64,
    /// The line speed of ways whose `maxspeed` gives none (recorded as assumed).
    #[arg(long)]
    pub default_speed_kmh: Option<f64>,
    /// The gauge of ways whose `gauge` gives none (recorded as assumed).
    #[arg(long)]
    pub default_gauge_mm: Option<u32>,
    /// The rolling stock types that run on the line (OpenStreetMap does not say).
    #[arg(long = "rolling-stock", value_name = "ID", num_args = 1..)]
    pub rolling_stock: Vec<String>,
    /// Write the line document here (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a table of the chains and sections (to standard error when the
    /// document goes to standard output).
    #[arg(long)]
    pub report: bool,
    /// Draw the line coloured by structure into this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub fn run(args: LineArgs) -> anyhow::Result<()> {
    match args.command {
        LineCommand::ImportOsm(a) => import_osm(a),
    }
}

/// Section ids `LINE-C-NNN` must stay within 64 characters.
const MAX_LINE_ID: usize = 52;

fn import_osm(a: ImportOsmArgs) -> anyhow::Result<()> {
    if !valid_id(&a.line_id) || a.line_id.len() > MAX_LINE_ID {
        bail!(
            "--line-id {}: {ID_RULE}, at most {MAX_LINE_ID} (the section ids add to it)",
            a.line_id
        );
    }
    if !(a.max_section_m.is_finite() && a.max_section_m >= 10.0) {
        bail!("--max-section-m must be at least 10 m");
    }
    let ways = read::read_file(&a.file)?;
    let file_name = a.file.file_name().map_or_else(
        || a.file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let options = ImportOptions {
        filters: a.filters,
        bbox: a.bbox,
        name: a.name,
        sections: SectionOptions {
            line_id: a.line_id,
            max_section_m: a.max_section_m,
            default_speed_kmh: a.default_speed_kmh,
            default_gauge_mm: a.default_gauge_mm,
            rolling_stock: a.rolling_stock,
            source: source(&file_name),
        },
    };
    let imported = import(&ways, &options)?;
    let json = serde_json::to_string_pretty(&imported.line)? + "\n";
    match &a.out {
        Some(path) => {
            std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?
        }
        None => print!("{json}"),
    }
    if a.report {
        let text = report::report(&imported);
        if a.out.is_some() {
            print!("{text}")
        } else {
            eprint!("{text}")
        }
    }
    if let Some(path) = &a.plot {
        plot::plot(&imported.line, path).map_err(anyhow::Error::msg)?;
    }
    Ok(())
}
