//! `tornado-guard loads` end to end: the shipped encounters through the
//! binary, as JSON, CSV and SVG.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

/// JSON: a `series` of rows with a sample at t = 0 exactly; the loads there
/// equal the library's (one function serves the CLI and the API).
#[test]
fn json_series_has_t_zero() {
    let out = run(&[
        "loads",
        "--encounter",
        "data/encounters/basic.json",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["series"].as_array().unwrap();
    let zero = rows
        .iter()
        .find(|r| r["t_s"] == 0.0)
        .expect("a sample at t = 0");
    let encounter = serde_json::from_str(include_str!("../data/encounters/basic.json")).unwrap();
    let set = serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap();
    let lib = tornado_guard::physics::load_series::load_series(&encounter, &set, 0.01).unwrap();
    let printed = String::from_utf8(out.stdout.clone()).unwrap();
    assert!(
        printed.trim_end() == serde_json::to_string(&lib).unwrap(),
        "CLI and library differ"
    );
    assert!(zero["f_s_n"].as_f64().unwrap().is_finite());
    assert_eq!(
        v["coefficients_id"], "commuter-lead-car-flat",
        "the default set"
    );
}

/// CSV: the header of the issue and one line per sample; `--coefficients`
/// and `--dt` are honoured.
#[test]
fn csv_and_options() {
    let out = run(&[
        "loads",
        "--encounter",
        "data/encounters/table2.json",
        "--coefficients",
        "data/coefficients/commuter-lead-car-bridge.json",
        "--dt",
        "0.5",
        "--format",
        "csv",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,f_s_n,f_l_n,m_r_nm,m_y_nm,m_z_nm,f_s_star,v_a_front_ms,psi_a_front_deg,\
         v_a_centre_ms,psi_a_centre_deg,v_a_rear_ms,psi_a_rear_deg"
    );
    let times: Vec<f64> = lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.contains(&0.0));
    assert!(times.windows(2).all(|w| (w[1] - w[0] - 0.5).abs() < 1e-9));
}

/// `--plot` writes an SVG whose labels are <text> elements (no font files).
#[test]
fn svg_plot() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("loads.svg");
    let out = run(&[
        "loads",
        "--encounter",
        "data/encounters/table2.json",
        "--format",
        "json",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for label in [
        "Dimensionless side force F_S*",
        "Forces",
        "Moments",
        "M_Z",
        "t [s]",
    ] {
        assert!(text.contains(label), "no text {label:?}");
    }
    assert!(text.matches("<text").count() > 20);
    assert!(text.matches("<polyline").count() >= 6, "six curves");
}

/// An invalid encounter fails with every problem and its JSON pointer.
#[test]
fn invalid_encounter_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.json");
    std::fs::write(
        &path,
        r#"{"model": "rankine", "core_radius_m": -5, "v_max_ms": 30, "c_t": 2,
            "train_speed_kmh": 100, "psi_deg": 0, "y_m": 0}"#,
    )
    .unwrap();
    let out = run(&[
        "loads",
        "--encounter",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/core_radius_m") && err.contains("/c_t"),
        "{err}"
    );
}
