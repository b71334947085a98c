//! `tornado-guard simulate` end to end: the shipped Table 2 encounter with
//! the shipped commuter car through the binary, as JSON, CSV and SVG.

use std::process::{Command, Output};
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::simulation::{EncounterSettings, simulate_encounter};

const VEHICLE: &str = "data/rolling-stock/commuter-lead-car.json";
const ENCOUNTER: &str = "data/encounters/table2.json";

fn run(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn library(series: bool) -> serde_json::Value {
    let stock =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    let encounter = serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap();
    let settings = EncounterSettings {
        step_s: Some(2e-3),
        include_series: series,
        ..Default::default()
    };
    let r = simulate_encounter(&stock, &encounter, Structure::Flat, None, &settings).unwrap();
    serde_json::to_value(r).unwrap()
}

/// The JSON summary is the library's result, key for key; the plot is an
/// SVG with text (titles, axes) and drawn curves; progress goes to stderr.
#[test]
fn json_equals_the_library_and_plot_is_drawn() {
    let svg = std::env::temp_dir().join(format!("tg-simulate-{}.svg", std::process::id()));
    let out = run(&[
        "simulate",
        "--vehicle",
        VEHICLE,
        "--encounter",
        ENCOUNTER,
        "--dt",
        "0.002",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed, library(false));
    for key in [
        "d_max",
        "d_s",
        "daf",
        "lift_off",
        "simulated_s",
        "filter",
        "model_version",
        "data_quality",
    ] {
        assert!(printed.get(key).is_some(), "{key}");
    }
    assert!(printed.get("series").is_none());
    assert!(String::from_utf8_lossy(&out.stderr).contains("100 %"));
    let text = std::fs::read_to_string(&svg).unwrap();
    std::fs::remove_file(&svg).ok();
    assert!(text.contains("<text"));
    assert!(text.contains("<polyline"));
    assert!(text.contains("wheel lift"));
}

/// CSV: a header and one row per series point, the library's series.
#[test]
fn csv_is_the_series() {
    let out = run(&[
        "simulate",
        "--vehicle",
        VEHICLE,
        "--encounter",
        ENCOUNTER,
        "--dt",
        "0.002",
        "--format",
        "csv",
        "--quiet",
    ]);
    assert!(out.stderr.is_empty());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 8 + 8 + 7);
    assert_eq!(header[0], "t_s");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let lib = library(true);
    let series = lib["series"].as_array().unwrap();
    assert_eq!(rows.len(), series.len());
    for (row, point) in rows.iter().zip(series) {
        assert_eq!(row[0], point["t_s"].as_f64().unwrap());
        assert_eq!(row[1], point["wheel_loads_n"][0].as_f64().unwrap());
    }
}
