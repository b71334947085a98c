//! `tornado-guard radar decode FILE --format json`: a NEXRAD Level-III
//! product decoded (`radar::level3`), printed as JSON.
use crate::radar::level3;
use anyhow::Context;
use std::path::PathBuf;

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

pub fn run(args: RadarArgs) -> anyhow::Result<()> {
    match args.command {
        RadarCommand::Decode(a) => decode(&a),
    }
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
