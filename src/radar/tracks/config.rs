//! The parameters of the mapping from radar products to vortex tracks
//! (`docs/radar.md` gives each rule, its source and its default). One
//! struct, serialisable, so that it can be recorded with the decisions its
//! tracks lead to; an unknown field is refused.
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadarTrackConfig {
    /// The radar id of a track: this prefix and the radar's three-letter
    /// AWIPS site (`NMDLOT` → `nexrad:LOT`).
    pub radar_id_prefix: String,
    /// MDA circulations of a lower strength rank are not made tracks
    /// (unless TVS-flagged). Default 5: MDA ranks 1–4 are weak, shallow
    /// or low-level shear circulations and 5 and above mesocyclones, and 5
    /// is the products' own minimum display rank (halfword 30 of the shared
    /// KLOT and KBMX products).
    pub min_strength_rank: u8,
    /// Lead time of the MDA forecast position (packet 24), seconds.
    /// Default 300: the displacement to it divided by the circulation's
    /// speed is 4.8–5.2 min for all 26 circulations of the KLOT pair that
    /// have both (`tests/radar_tracks.rs`).
    pub mda_forecast_lead_s: i64,
    /// Interval of the storm-tracking forecast positions (product 58), s.
    /// Default 900: the products' adaptation page, `15 (MIN) FORECAST
    /// INTERVAL`, `4 NUMBER OF INTERVALS` (the 15/30/45/60 MIN columns).
    pub storm_forecast_interval_s: i64,
    /// The upper bound of V_max takes the measured rotational velocity
    /// times this factor: radar beams average over a vortex smaller than
    /// they are and under-read its peak wind, the more the farther it is
    /// (Wood & Brown 1997, Wea. Forecasting 12, 928–938). Default 2, an
    /// engineering margin, not a value of that paper.
    pub rotational_velocity_factor: f64,
    /// A circulation radius from the product no larger than this is used
    /// as the track's core radius (a tornado-scale core); a larger one
    /// (a mesocyclone's, MDA radii are 1–5 km) is not, and the service's
    /// default core radius applies. Default 500 m.
    pub max_tornado_core_radius_m: f64,
    /// The fastest a vortex whose motion the products do not give (a TVS
    /// without the storm-tracking product of its scan) is assumed to move,
    /// in any direction: its corridor grows by this speed on top of σ.
    /// Default 35 m/s: tornadoes translate at up to about 30 m/s (the
    /// Tri-State tornado of 1925 averaged 26–33 m/s; `docs/input-ranges.md`,
    /// `motion/speed_ms`). Not written when default, so that the mappings
    /// recorded before it existed read back unchanged.
    #[serde(skip_serializing_if = "is_default_storm_speed")]
    pub max_storm_speed_ms: f64,
    /// A TVS takes the motion and forecasts of the storm cell the TVS table
    /// names (from the storm-tracking product of its scan) only when the
    /// cell's position is at most this far from the TVS; farther, the two
    /// products disagree and the TVS keeps the unknown motion. Default
    /// 20 000 m: the TVS algorithm's own `Max Storm Association Dist`, 20.0
    /// km on the adaptation page of both shared TVS products. Not written
    /// when default, so that the mappings recorded before it existed read
    /// back unchanged.
    #[serde(skip_serializing_if = "is_default_association")]
    pub max_storm_association_m: f64,
}

const DEFAULT_MAX_STORM_SPEED_MS: f64 = 35.0;

fn is_default_storm_speed(v: &f64) -> bool {
    *v == DEFAULT_MAX_STORM_SPEED_MS
}

const DEFAULT_MAX_STORM_ASSOCIATION_M: f64 = 20_000.0;

fn is_default_association(v: &f64) -> bool {
    *v == DEFAULT_MAX_STORM_ASSOCIATION_M
}

impl Default for RadarTrackConfig {
    fn default() -> Self {
        RadarTrackConfig {
            radar_id_prefix: "nexrad:".into(),
            min_strength_rank: 5,
            mda_forecast_lead_s: 300,
            storm_forecast_interval_s: 900,
            rotational_velocity_factor: 2.0,
            max_tornado_core_radius_m: 500.0,
            max_storm_speed_ms: DEFAULT_MAX_STORM_SPEED_MS,
            max_storm_association_m: DEFAULT_MAX_STORM_ASSOCIATION_M,
        }
    }
}

impl RadarTrackConfig {
    /// A configuration file (`serve --radar-config`, `radar tracks
    /// --config`): JSON, an unknown field refused, every field validated;
    /// the error names the field.
    pub fn from_json(bytes: &[u8]) -> Result<Self, String> {
        let config: RadarTrackConfig =
            serde_json::from_slice(bytes).map_err(|e| format!("not a RadarTrackConfig: {e}"))?;
        config.validate()?;
        Ok(config)
    }

    /// Every field in its range; the first one out, named by its pointer.
    pub fn validate(&self) -> Result<(), String> {
        let within = |v: f64, lo: f64, hi: f64| v.is_finite() && (lo..=hi).contains(&v);
        let checks = [
            (
                "/radar_id_prefix",
                self.radar_id_prefix.len() <= 64
                    && crate::ids::valid_label(&format!("{}LOT", self.radar_id_prefix)),
                "at most 64 characters, a radar id with the site after it (no control character)",
            ),
            (
                "/min_strength_rank",
                (1..=25).contains(&self.min_strength_rank),
                "an MDA strength rank, 1 to 25",
            ),
            (
                "/mda_forecast_lead_s",
                (1..=3600).contains(&self.mda_forecast_lead_s),
                "1 to 3600 s",
            ),
            (
                "/storm_forecast_interval_s",
                (60..=3600).contains(&self.storm_forecast_interval_s),
                "60 to 3600 s",
            ),
            (
                "/rotational_velocity_factor",
                within(self.rotational_velocity_factor, 1.0, 10.0),
                "1 to 10 (below 1 the bound would be under the measured wind)",
            ),
            (
                "/max_tornado_core_radius_m",
                within(self.max_tornado_core_radius_m, 0.0, 5000.0),
                "0 to 5000 m",
            ),
            (
                "/max_storm_speed_ms",
                within(self.max_storm_speed_ms, 1.0, 60.0),
                "1 to 60 m/s (the plausible translation speeds, docs/input-ranges.md)",
            ),
            (
                "/max_storm_association_m",
                within(self.max_storm_association_m, 0.0, 50_000.0),
                "0 to 50 000 m (0: a TVS never takes a storm cell's motion)",
            ),
        ];
        match checks.iter().find(|(_, ok, _)| !ok) {
            None => Ok(()),
            Some((field, _, rule)) => Err(format!("{field}: must be {rule}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults pass; a default storm speed is not written (recorded
    /// mappings stay as they were); an unknown field and each field out of
    /// range are refused, naming it.
    #[test]
    fn files_are_checked_field_by_field() {
        let default = RadarTrackConfig::default();
        default.validate().unwrap();
        let text = serde_json::to_string(&default).unwrap();
        assert!(!text.contains("max_storm_speed_ms"), "{text}");
        assert!(!text.contains("max_storm_association_m"), "{text}");
        assert_eq!(
            RadarTrackConfig::from_json(text.as_bytes()).unwrap(),
            default
        );
        let e = RadarTrackConfig::from_json(br#"{"min_rank": 3}"#).unwrap_err();
        assert!(e.contains("unknown field `min_rank`"), "{e}");
        for (json, field) in [
            (r#"{"radar_id_prefix": "a\u0001"}"#, "/radar_id_prefix"),
            (r#"{"min_strength_rank": 0}"#, "/min_strength_rank"),
            (r#"{"mda_forecast_lead_s": 0}"#, "/mda_forecast_lead_s"),
            (
                r#"{"storm_forecast_interval_s": 59}"#,
                "/storm_forecast_interval_s",
            ),
            (
                r#"{"rotational_velocity_factor": 0.5}"#,
                "/rotational_velocity_factor",
            ),
            (
                r#"{"max_tornado_core_radius_m": -1}"#,
                "/max_tornado_core_radius_m",
            ),
            (r#"{"max_storm_speed_ms": 61}"#, "/max_storm_speed_ms"),
            (
                r#"{"max_storm_association_m": 50001}"#,
                "/max_storm_association_m",
            ),
            (
                r#"{"max_storm_association_m": -1}"#,
                "/max_storm_association_m",
            ),
        ] {
            let e = RadarTrackConfig::from_json(json.as_bytes()).unwrap_err();
            assert!(e.starts_with(field), "{json}: {e}");
        }
        let slower = RadarTrackConfig::from_json(br#"{"max_storm_speed_ms": 30}"#).unwrap();
        assert!(
            serde_json::to_string(&slower)
                .unwrap()
                .contains("\"max_storm_speed_ms\":30")
        );
        let nearer = RadarTrackConfig::from_json(br#"{"max_storm_association_m": 5000}"#).unwrap();
        assert!(
            serde_json::to_string(&nearer)
                .unwrap()
                .contains("\"max_storm_association_m\":5000")
        );
    }
}
