//! The `tornado-guard` command: parse the command line, set up logging, run.
use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = tornado_guard::cli::Cli::parse();
    tornado_guard::cli::run(cli)
}
