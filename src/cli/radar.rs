//! `tornado-guard radar decode FILE --format json`: a NEXRAD Level-III
//! product decoded (`radar::level3`), printed as JSON.
//! `tornado-guard radar tracks FILE… [--retime]`: the vortex tracks the
//! products yield (`radar::tracks`), a JSON array whose elements are each a
//! body for `POST /v1/vortex-tracks`; `--retime` moves them to now as
//! `retime` does, all by the same amount, so that scans keep their order.
use crate::cli::retime::retime;
use crate::radar::level3;
use crate::radar::tracks::config::RadarTrackConfig;
use crate::radar::tracks::scan::Scan;
use anyhow::Context;
use std::path::PathBuf;
use time::OffsetDateTime;

#[derive(Debug, clap::Args)]
pub struct RadarArgs {
    #[command(subcommand)]
    pub command: RadarCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum RadarCommand {
    /// Decode a NEXRAD Level-III product (141 mesocyclone, 61 TVS, 58 storm
    /// tracking) and print it.
    Decode(DecodeArgs),
    /// The vortex tracks of MDA (141) and TVS (61) products, as JSON ready
    /// for `POST /v1/vortex-tracks`.
    Tracks(TracksArgs),
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    Json,
}

#[derive(Debug, clap::Args)]
pub struct DecodeArgs {
    /// The product file, as distributed (WMO/AWIPS header first or not).
    pub file: PathBuf,
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
}

#[derive(Debug, clap::Args)]
pub struct TracksArgs {
    /// Product files; one scan each.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Move the tracks to now (to the second): the latest scan becomes now,
    /// every other time moves by the same amount.
    #[arg(long)]
    pub retime: bool,
    /// The mapping's parameters (JSON, `RadarTrackConfig`; default: the
    /// defaults of `docs/radar.md`).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

pub fn run(args: RadarArgs) -> anyhow::Result<()> {
    match args.command {
        RadarCommand::Decode(a) => decode(&a),
        RadarCommand::Tracks(a) => {
            let tracks = tracks(&a, now()?)?;
            println!("{}", serde_json::to_string_pretty(&tracks)?);
            Ok(())
        }
    }
}

fn now() -> anyhow::Result<OffsetDateTime> {
    Ok(OffsetDateTime::now_utc().replace_nanosecond(0)?)
}

/// The scans of the files, in the order given: each MDA or TVS product
/// one, a storm-tracking product the companion of the MDA and TVS products
/// of its radar and volume scan (`radar::tracks::scans`).
pub fn scans(files: &[PathBuf], config: &RadarTrackConfig) -> anyhow::Result<Vec<Scan>> {
    let products = files
        .iter()
        .map(|f| level3::decode(&read(f)?).with_context(|| format!("decoding {}", f.display())))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let scans =
        crate::radar::tracks::scans(&products, config).context("mapping the products to tracks")?;
    let companions = products
        .iter()
        .filter(|p| p.description.product_code == 58)
        .count();
    if companions > 0 {
        eprintln!(
            "{companions} storm-tracking product(s): forecasts for the circulations, motion and forecasts for the TVSs of their scan"
        );
    }
    for scan in &scans {
        eprintln!(
            "{} product {} at {}: {} track(s), {} circulation(s) below the threshold",
            scan.radar_id,
            scan.product_code,
            scan.volume_scan_time
                .format(&time::format_description::well_known::Rfc3339)?,
            scan.tracks.len(),
            scan.dropped.len()
        );
    }
    Ok(scans)
}

/// Every track of the files as JSON, retimed so that the latest scan is at
/// `now` when asked.
pub fn tracks(args: &TracksArgs, now: OffsetDateTime) -> anyhow::Result<Vec<serde_json::Value>> {
    let config = match &args.config {
        Some(f) => RadarTrackConfig::from_json(&read(f)?)
            .map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?,
        None => RadarTrackConfig::default(),
    };
    let scans = scans(&args.files, &config)?;
    let latest = scans.iter().map(|s| s.volume_scan_time).max();
    let mut out = Vec::new();
    for track in scans.into_iter().flat_map(|s| s.tracks) {
        let mut value = serde_json::to_value(&track)?;
        if let (true, Some(latest)) = (args.retime, latest) {
            retime(&mut value, track.observed_at + (now - latest))?;
        }
        out.push(value);
    }
    Ok(out)
}

fn read(file: &PathBuf) -> anyhow::Result<Vec<u8>> {
    std::fs::read(file).with_context(|| format!("reading {}", file.display()))
}

fn decode(args: &DecodeArgs) -> anyhow::Result<()> {
    let bytes = read(&args.file)?;
    let product =
        level3::decode(&bytes).with_context(|| format!("decoding {}", args.file.display()))?;
    match args.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&product)?),
    }
    Ok(())
}
