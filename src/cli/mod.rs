//! Command-line interface: one file per subcommand.
pub mod modes;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(
    name = "tornado-guard",
    version,
    about = "Tornado overturning guard for railway operation"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the physical model version.
    ModelVersion,
    /// Eigenfrequencies and mode names of a vehicle's 42-DOF model.
    Modes(modes::ModesArgs),
}

/// Run a parsed command line; errors are printed and mapped to exit code 1.
pub fn run(cli: Cli) -> ExitCode {
    let result: anyhow::Result<()> = match cli.command {
        Command::ModelVersion => {
            println!("{}", crate::physics::MODEL_VERSION);
            Ok(())
        }
        Command::Modes(args) => modes::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
