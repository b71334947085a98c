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
        }
    }
}
