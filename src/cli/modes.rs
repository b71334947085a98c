//! `tornado-guard modes --vehicle FILE.json`: undamped eigenfrequencies of
//! the 42-DOF model of a rolling stock type (standing, linearised about the
//! gravity equilibrium), each named by its dominant motion.
use crate::physics::rolling_stock::RollingStock;
use crate::physics::vehicle::{Vehicle, modes};
use anyhow::Context;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct ModesArgs {
    /// Rolling stock JSON file (`data/rolling-stock/*.json` format).
    #[arg(long)]
    pub vehicle: PathBuf,
}

/// The eigen-analysis as printable lines.
pub fn report(stock: &RollingStock) -> anyhow::Result<Vec<String>> {
    let vehicle = Vehicle::from_rolling_stock(stock)?;
    let eq = vehicle.static_equilibrium()?;
    let analysis = modes::analyse(&vehicle, &eq);
    let mut lines = vec![format!(
        "{} ({}): 42-DOF model, standing, undamped, linearised about the gravity equilibrium",
        stock.id, stock.data_quality
    )];
    lines.extend(
        analysis
            .modes
            .iter()
            .enumerate()
            .map(|(n, m)| format!("{:>3}  {:>9.3} Hz  {}", n + 1, m.frequency_hz, m.name)),
    );
    Ok(lines)
}

pub fn run(args: &ModesArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.vehicle)
        .with_context(|| format!("reading {}", args.vehicle.display()))?;
    let stock: RollingStock = serde_json::from_str(&text)
        .with_context(|| format!("parsing {}", args.vehicle.display()))?;
    for line in report(&stock)? {
        println!("{line}");
    }
    Ok(())
}
