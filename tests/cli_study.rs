//! `tornado-guard study sweep` end to end through the binary: a small grid
//! (two encounters with a small, fast vortex: short windows), its CSV
//! and SVG; two runs give identical CSVs; an interrupted CSV is resumed to
//! the same bytes, simulating only the missing rows; the CSV rows are the
//! library's simulation of the same points.

use std::path::Path;
use std::process::{Command, Output};
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::study::grid::GridSpec;
use tornado_guard::study::resume::read_rows;
use tornado_guard::study::run::{RunSettings, Runner};

/// R_c = 10 m at 120 km/h: the shortest windows of the paper's ranges.
const SPEC: &str = r#"{
  "name": "small",
  "base": {"model": "burgers_rott", "core_radius_m": 10, "v_max_ms": 30, "c_t": 0.4,
           "train_speed_kmh": 120, "psi_deg": 70, "y_over_rc": 0.5},
  "axes": [{"parameter": "psi_deg", "values": [30, 90]}]
}"#;

fn study(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("study")
        .args(args)
        .output()
        .unwrap()
}

fn sweep(spec: &Path, out: &Path) -> Output {
    let o = study(&[
        "sweep",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn sweep_is_deterministic_resumable_and_the_librarys() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.json");
    std::fs::write(&spec, SPEC).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));

    let first = sweep(&spec, &a);
    let csv_a = std::fs::read(a.join("small.csv")).unwrap();
    let svg = std::fs::read_to_string(a.join("small.svg")).unwrap();
    assert!(svg.contains("<polyline") && svg.contains("DAF"));
    assert!(String::from_utf8_lossy(&first.stdout).starts_with("largest D_max"));
    assert!(String::from_utf8_lossy(&first.stderr).contains("2 simulated in this run"));

    sweep(&spec, &b);
    assert_eq!(
        std::fs::read(b.join("small.csv")).unwrap(),
        csv_a,
        "two runs differ"
    );

    // interrupted after the first row, in the middle of the second
    let text = String::from_utf8(csv_a.clone()).unwrap();
    let keep: usize = text
        .split_inclusive('\n')
        .take(2)
        .map(str::len)
        .sum::<usize>()
        + 15;
    std::fs::write(b.join("small.csv"), &csv_a[..keep]).unwrap();
    let resumed = sweep(&spec, &b);
    assert!(String::from_utf8_lossy(&resumed.stderr).contains("1 simulated in this run"));
    assert_eq!(
        std::fs::read(b.join("small.csv")).unwrap(),
        csv_a,
        "resume differs"
    );

    // the rows are the library's simulation of the spec's points
    let rows = read_rows(&a.join("small.csv")).unwrap();
    let points = serde_json::from_str::<GridSpec>(SPEC)
        .unwrap()
        .points()
        .unwrap();
    assert_eq!(rows.iter().map(|r| r.point()).collect::<Vec<_>>(), points);
    let stock: RollingStock =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    let runner = Runner::new(stock, Structure::Flat, RunSettings::default()).unwrap();
    assert_eq!(rows[0], runner.simulate(&points[0]));
    assert!(rows.iter().all(|r| r.is_ok()), "{rows:?}");
}

/// A bad spec is refused with every field named; nothing is written.
#[test]
fn bad_spec_names_its_fields() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.json");
    std::fs::write(
        &spec,
        r#"{"name": "x", "axes": [{"parameter": "c_t", "from": 0, "to": 1, "step": 0.3}]}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = study(&[
        "sweep",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/axes/0"));
    assert!(!out.exists());
}
