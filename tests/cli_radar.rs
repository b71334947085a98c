//! `tornado-guard radar decode` and `radar tracks` through the binary.
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

const LOT: &str = "tests/fixtures/nexrad/LOT_NMD_2021_06_21_04_22_17";

/// The decoded product as JSON: the values MetPy also reads (radar at
/// 41.604 N, −88.085 E, 760 ft; volume scan 04:22:17), 25 point features.
#[test]
fn decode_prints_the_product_as_json() {
    let out = run(&["radar", "decode", LOT, "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["wmo"]["awips_id"], "NMDLOT");
    assert_eq!(v["description"]["product_code"], 141);
    assert_eq!(v["description"]["radar_height_ft"], 760);
    assert_eq!(v["description"]["volume_scan_time"], "2021-06-21T04:22:17Z");
    let features = v["symbology"][0]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["code"] == 20)
        .count();
    assert_eq!(features, 25);
}

/// A damaged product fails with the block and the byte: cut short, at the
/// message length its header states (file offset 30 + 8); with its first
/// symbology layer said to be longer than the block, at that layer.
#[test]
fn a_truncated_product_names_its_block_and_byte() {
    let bytes = std::fs::read(format!("{}/{LOT}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut");
    // The message header says 8114 bytes; keep the header's length and cut
    // the file at 1000 bytes.
    std::fs::write(&cut, &bytes[..1000]).unwrap();
    let out = run(&["radar", "decode", cut.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("message header block, byte 38: truncated: the message length is 8114 bytes, the file has 970"),
        "{err}"
    );
    let mut long_layer = bytes.clone();
    // WMO header 30 + message header 18 + description 102 = symbology at
    // 150; its layer length is the u32 at 162.
    long_layer[162..166].copy_from_slice(&u32::MAX.to_be_bytes());
    std::fs::write(&cut, &long_layer).unwrap();
    let out = run(&["radar", "decode", cut.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("product symbology block, byte 166: truncated: the layer needs 4294967295 bytes, 1414 remain"),
        "{err}"
    );
}

/// `radar tracks --retime`: the scan's tracks, the latest moved to now.
#[test]
fn tracks_are_printed_retimed() {
    let before = time::OffsetDateTime::now_utc()
        .replace_nanosecond(0)
        .unwrap();
    let out = run(&["radar", "tracks", LOT, "--retime"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let tracks = v.as_array().unwrap();
    assert_eq!(tracks.len(), 25);
    let at = time::OffsetDateTime::parse(
        tracks[0]["observed_at"].as_str().unwrap(),
        &time::format_description::well_known::Rfc3339,
    )
    .unwrap();
    assert!(
        at >= before && at - before < time::Duration::minutes(5),
        "{at}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("25 track(s)"));
}
