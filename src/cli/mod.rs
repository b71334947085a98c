//! Command-line interface: one file per subcommand.
pub mod modes;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod audit;
mod common;
pub mod line;
pub mod loads;
mod migrate;
mod openapi;
pub mod radar;
pub mod retime;
pub mod risk;
pub mod rtri;
mod serve;
pub mod simulate;
mod study;
mod token;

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
    /// Run the HTTP service (applies migrations at start).
    Serve(Box<serve::ServeArgs>),
    /// Apply the database migrations and report the schema state.
    Migrate(crate::config::DatabaseArgs),
    /// Create, list and revoke API tokens.
    Token(token::TokenArgs),
    /// The audit checkpoint key, and checking a database against a kept checkpoint.
    Audit(audit::AuditArgs),
    /// Print the OpenAPI document (the committed `openapi/openapi.json`).
    Openapi,
    /// Print the physical model version.
    ModelVersion,
    /// Aerodynamic load time series of a car running through a moving vortex.
    Loads(loads::LoadsArgs),
    /// RTRI detailed equation (reconstructed): D with its terms, the critical
    /// wind speed and the worst wind direction; `rtri curve` for U_cr
    /// against running speed.
    Rtri(Box<rtri::RtriArgs>),
    /// Eigenfrequencies and mode names of a vehicle's 42-DOF model.
    Modes(modes::ModesArgs),
    /// Encounter simulation of the 42-DOF model: D_max, D_S, DAF, lift-off.
    Simulate(Box<simulate::SimulateArgs>),
    /// Parameter studies: the paper's (Figures 5–12, Table 2, verdicts on its
    /// nine findings), the worst case over all seven parameters, user grids.
    Study(study::StudyArgs),
    /// Line documents: `line import-osm` makes one from OpenStreetMap data.
    Line(line::LineArgs),
    /// Print a recorded vortex track moved to now (its path moved with it),
    /// ready for `POST /v1/vortex-tracks`.
    Retime(retime::RetimeArgs),
    /// NEXRAD Level-III radar products: `radar decode FILE --format json`.
    Radar(radar::RadarArgs),
    /// Tornado risk of a line: annual overturning probability per section,
    /// with and without the radar rule (Monte Carlo over the SPC record).
    Risk(risk::RiskArgs),
}

/// Run a parsed command line; errors are printed and mapped to exit code 1.
pub fn run(cli: Cli) -> ExitCode {
    let result: anyhow::Result<()> = match cli.command {
        Command::Serve(args) => serve::run(*args),
        Command::Migrate(args) => migrate::run(args),
        Command::Token(args) => token::run(args),
        Command::Audit(args) => audit::run(args),
        Command::Openapi => openapi::run(),
        Command::ModelVersion => {
            println!("{}", crate::physics::MODEL_VERSION);
            Ok(())
        }
        Command::Loads(args) => loads::run(&args),
        Command::Rtri(args) => rtri::run(*args),
        Command::Modes(args) => modes::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Retime(args) => retime::run(&args),
        Command::Study(args) => study::run(args),
        Command::Radar(args) => radar::run(args),
        Command::Line(args) => line::run(args),
        Command::Risk(args) => risk::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, joined by ": ", each cause only where the
/// message before it does not already end with it: an error that prints its
/// source (`numerical failure: {0}` of a `#[from]` variant) would otherwise
/// show it twice.
fn describe(e: &anyhow::Error) -> String {
    let mut s = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !s.ends_with(&c) {
            s.push_str(": ");
            s.push_str(&c);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::describe;
    use crate::physics::simulation::EncounterError;
    use crate::physics::vehicle::VehicleError;

    /// A numerical failure names its cause once; a context keeps its cause.
    #[test]
    fn errors_name_each_cause_once() {
        let runaway = EncounterError::Numerical(VehicleError::NonFinite { t: 1.5 });
        let e = anyhow::Error::new(runaway);
        assert_eq!(
            describe(&e),
            "numerical failure: non-finite state at t = 1.5 s"
        );
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io).context("reading track.json");
        assert_eq!(describe(&e), "reading track.json: no such file");
    }
}
