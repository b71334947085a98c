//! `tornado-guard retime FILE [--at T]`: a recorded vortex track moved in
//! time, for demos and drills with the shipped sample tracks. `observed_at`
//! becomes now (to the second) or `--at`, and every predicted path time
//! moves by the same amount, so the track keeps its shape; the result is
//! printed as the JSON `POST /v1/vortex-tracks` accepts. The service
//! refuses tracks far from its clock, so a recorded track needs this.
use anyhow::{Context, bail};
use serde_json::Value;
use std::path::PathBuf;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

#[derive(Debug, clap::Args)]
pub struct RetimeArgs {
    /// Vortex track JSON file (`data/tracks/*.json` format).
    pub file: PathBuf,
    /// The new observation time, RFC 3339 (default: now, to the second).
    #[arg(long)]
    pub at: Option<String>,
}

pub fn run(args: &RetimeArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.file)
        .with_context(|| format!("reading {}", args.file.display()))?;
    let mut track: Value = serde_json::from_str(&text)
        .with_context(|| format!("{} is not JSON", args.file.display()))?;
    let at = match &args.at {
        Some(t) => OffsetDateTime::parse(t, &Rfc3339).context("--at must be an RFC 3339 time")?,
        None => OffsetDateTime::now_utc().replace_nanosecond(0)?,
    };
    retime(&mut track, at)?;
    println!("{}", serde_json::to_string_pretty(&track)?);
    Ok(())
}

/// Set the track's `observed_at` to `at` and move every `path[i].at` by the
/// same amount.
pub fn retime(track: &mut Value, at: OffsetDateTime) -> anyhow::Result<()> {
    let observed = time_field(track, "/observed_at")?;
    let shift = at - observed;
    track["observed_at"] = format(at)?;
    if let Some(points) = track.get_mut("path").and_then(Value::as_array_mut) {
        for (i, point) in points.iter_mut().enumerate() {
            let t = time_field(point, "/at").with_context(|| format!("path[{i}]"))?;
            point["at"] = format(t + shift)?;
        }
    }
    Ok(())
}

fn time_field(value: &Value, pointer: &str) -> anyhow::Result<OffsetDateTime> {
    let Some(text) = value.pointer(pointer).and_then(Value::as_str) else {
        bail!("no RFC 3339 time at {pointer}");
    };
    OffsetDateTime::parse(text, &Rfc3339).with_context(|| format!("{pointer}: `{text}`"))
}

fn format(t: OffsetDateTime) -> anyhow::Result<Value> {
    Ok(Value::String(
        t.to_offset(time::UtcOffset::UTC).format(&Rfc3339)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::track::VortexTrack;
    use time::Duration;
    use time::macros::datetime;

    /// Path point `i`'s lead time over the observation.
    fn lead_time(track: &Value, i: usize) -> anyhow::Result<Duration> {
        Ok(time_field(&track["path"][i], "/at")? - time_field(track, "/observed_at")?)
    }

    /// Every shipped sample track, moved to another day, keeps its path's
    /// lead times and is a valid track there.
    #[test]
    fn sample_tracks_keep_their_shape() {
        for name in ["crossing-bridge", "parallel", "missing", "dissipating"] {
            let path = format!("{}/data/tracks/{name}.json", env!("CARGO_MANIFEST_DIR"));
            let original: Value =
                serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
            let mut moved = original.clone();
            let at = datetime!(2027-03-01 06:30:15 UTC);
            retime(&mut moved, at).unwrap();
            assert_eq!(moved["observed_at"], "2027-03-01T06:30:15Z", "{name}");
            let points = original["path"].as_array().map_or(0, Vec::len);
            for i in 0..points {
                assert_eq!(
                    lead_time(&moved, i).unwrap(),
                    lead_time(&original, i).unwrap()
                );
            }
            let track: VortexTrack = serde_json::from_value(moved).unwrap();
            assert!(track.validate().is_ok(), "{name}");
        }
    }

    #[test]
    fn a_track_without_a_time_is_refused() {
        let mut track = serde_json::json!({"radar_id": "r"});
        let e = retime(&mut track, datetime!(2027-03-01 06:30:15 UTC)).unwrap_err();
        assert!(e.to_string().contains("/observed_at"), "{e}");
    }
}
