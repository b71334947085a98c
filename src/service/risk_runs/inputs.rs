//! What a risk run is asked for with and what it records: the request
//! (every bound its schema states is checked here too), the full
//! configuration it makes, and the versions of what it reads.

use crate::ops::assess::DataVersion;
use crate::ops::config::DecisionConfig;
use crate::physics::coefficients::FieldError;
use crate::risk::climatology::Region;
use crate::risk::estimate::RiskConfig;
use crate::risk::exposure::{Traffic, TrafficInput};
use crate::risk::params::VortexRules;
use crate::risk::rule::RadarModel;
use crate::service::error::ServiceError;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The least N of a run (fewer tornadoes give no interval worth the name).
pub const MIN_TORNADOES: u64 = 1_000;
/// The largest bound an instance may set (`--risk-max-tornadoes`), the
/// schema's maximum.
pub const MAX_TORNADOES: u64 = 1_000_000;
/// The largest seed (2⁵³ − 1: every JSON reader keeps it exact).
const MAX_SEED: u64 = (1 << 53) - 1;

fn first_year() -> i32 {
    1950
}
fn last_year() -> i32 {
    2018
}
fn one() -> u64 {
    1
}
fn translation_speed() -> f64 {
    VortexRules::default().translation_speed_ms
}

/// The traffic of every section of the line (per-section traffic: the CLI's `--config`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TrafficRequest {
    /// Trains per hour in each direction (Poisson streams).
    #[schema(minimum = 0, maximum = 60, default = 4)]
    pub trains_per_hour: f64,
    #[schema(minimum = 10, maximum = 2000, default = 200)]
    pub train_length_m: f64,
}

impl Default for TrafficRequest {
    fn default() -> Self {
        let t = Traffic::default();
        TrafficRequest {
            trains_per_hour: t.trains_per_hour[0],
            train_length_m: t.train_length_m,
        }
    }
}

/// A box of latitudes and longitudes, degrees (`lat_min < lat_max`,
/// `lon_min < lon_max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxRegion {
    #[schema(minimum = -90, maximum = 90)]
    pub lat_min: f64,
    #[schema(minimum = -90, maximum = 90)]
    pub lat_max: f64,
    #[schema(minimum = -180, maximum = 180)]
    pub lon_min: f64,
    #[schema(minimum = -180, maximum = 180)]
    pub lon_max: f64,
}

/// The region of the record: exactly one of `state` (the tornadoes that
/// started in it) and `bbox` (those that started inside it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RegionRequest {
    /// A state's two-letter code in the record (e.g. `OK`); its area is the
    /// US Census Bureau's unless `area_km2` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<String>,
    /// The state's area, km² (only with `state`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0, maximum = 10000000)]
    pub area_km2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bbox: Option<BoxRegion>,
}

impl RegionRequest {
    /// The climatology's region, or the fields that contradict each other.
    pub fn region(&self) -> Result<Region, FieldError> {
        match (&self.state, self.area_km2, self.bbox) {
            (Some(code), area_km2, None) => Ok(Region::State {
                code: code.clone(),
                area_km2,
            }),
            (None, None, Some(b)) => Ok(Region::Box {
                lat_min: b.lat_min,
                lat_max: b.lat_max,
                lon_min: b.lon_min,
                lon_max: b.lon_max,
            }),
            (None, Some(_), Some(_)) => Err(FieldError::new(
                "/region/area_km2",
                "give area_km2 only with state",
            )),
            _ => Err(FieldError::new(
                "/region",
                "give exactly one of state and bbox",
            )),
        }
    }
}

/// A risk run asked for (`POST /v1/risk/runs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RiskRunRequest {
    /// A stored line; its current version and its rolling stock's are recorded.
    #[schema(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub line_id: String,
    /// The climatology's region of the SPC record.
    pub region: RegionRequest,
    /// First year of the record used (the record holds 1950–2018).
    #[serde(
        default = "first_year",
        deserialize_with = "crate::physics::input::integral"
    )]
    #[schema(minimum = 1950, maximum = 2018, default = 1950)]
    pub from_year: i32,
    /// Last year of the record used, not before `from_year`.
    #[serde(
        default = "last_year",
        deserialize_with = "crate::physics::input::integral"
    )]
    #[schema(minimum = 1950, maximum = 2018, default = 2018)]
    pub to_year: i32,
    /// Simulated tornadoes N, at most this instance's bound
    /// (`--risk-max-tornadoes`, default 1 000 000).
    #[serde(deserialize_with = "crate::physics::input::integral")]
    #[schema(minimum = 1000, maximum = 1000000)]
    pub tornadoes: u64,
    /// The seed: the same inputs and seed give the same result.
    #[serde(default = "one", deserialize_with = "crate::physics::input::integral")]
    #[schema(minimum = 0, maximum = 9007199254740991_u64, default = 1)]
    pub seed: u64,
    #[serde(default)]
    pub traffic: TrafficRequest,
    /// The vortex's translation speed V_m, m/s (the record has none).
    #[serde(default = "translation_speed")]
    #[schema(minimum = 1, maximum = 50, default = 15)]
    pub translation_speed_ms: f64,
    /// The radar rule (`{}`: its defaults); absent or null: no rule, the
    /// residual is the risk.
    #[serde(default)]
    pub radar: Option<RadarModel>,
}

/// The SPC record a run read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RecordVersion {
    /// The file the instance was configured with.
    pub file: String,
    /// SHA-256 of the file, lowercase hex.
    pub sha256: String,
}

/// Everything a run takes, recorded: with the same line and rolling stock
/// documents, `tornado-guard risk run --config CONFIG --decisions DECISIONS`
/// over the region and years of `request` gives the same result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RiskRunInputs {
    pub request: RiskRunRequest,
    /// The full `risk::estimate::RiskConfig` the request makes (`risk run --config`).
    #[schema(value_type = Object)]
    pub config: RiskConfig,
    /// The `DecisionConfig` of the rule's `ops::assess` (`risk run --decisions`).
    #[schema(value_type = Object)]
    pub decisions: DecisionConfig,
    pub record: RecordVersion,
    pub line: DataVersion,
    pub rolling_stock: Vec<DataVersion>,
    /// The product version that ran it.
    pub product_version: String,
}

impl RiskRunRequest {
    /// Every bound the schema states, and the rules that relate fields or
    /// depend on this instance's bound.
    pub(super) fn check(&self, max_tornadoes: u64) -> Result<(), ServiceError> {
        let mut errors = Vec::new();
        let mut within = |pointer: &str, v: f64, (lo, hi): (f64, f64)| {
            if !(lo..=hi).contains(&v) {
                errors.push(FieldError::new(
                    pointer,
                    format!("must be within [{lo}, {hi}]"),
                ));
            }
        };
        let years = (first_year().into(), last_year().into());
        within("/from_year", self.from_year.into(), years);
        within("/to_year", self.to_year.into(), years);
        let n = (MIN_TORNADOES as f64, MAX_TORNADOES as f64);
        within("/tornadoes", self.tornadoes as f64, n);
        within("/seed", self.seed as f64, (0.0, MAX_SEED as f64));
        within(
            "/traffic/trains_per_hour",
            self.traffic.trains_per_hour,
            (0.0, 60.0),
        );
        within(
            "/traffic/train_length_m",
            self.traffic.train_length_m,
            (10.0, 2000.0),
        );
        within(
            "/translation_speed_ms",
            self.translation_speed_ms,
            (1.0, 50.0),
        );
        if let Some(r) = &self.radar {
            within(
                "/radar/detection_probability",
                r.detection_probability,
                (0.0, 1.0),
            );
            within(
                "/radar/position_error_m",
                r.position_error_m,
                (0.0, 20_000.0),
            );
            within("/radar/lead_time_s", r.lead_time_s, (0.0, 3600.0));
            within("/radar/reaction_s", r.reaction_s, (0.0, 1800.0));
        }
        if let Some(a) = self.region.area_km2
            && !(a > 0.0 && a <= 1e7)
        {
            errors.push(FieldError::new(
                "/region/area_km2",
                "must be within (0, 10000000]",
            ));
        }
        if let Some(b) = self.region.bbox {
            let mut within = |pointer: &str, v: f64, hi: f64| {
                if !(-hi..=hi).contains(&v) {
                    errors.push(FieldError::new(
                        pointer,
                        format!("must be within [-{hi}, {hi}]"),
                    ));
                }
            };
            within("/region/bbox/lat_min", b.lat_min, 90.0);
            within("/region/bbox/lat_max", b.lat_max, 90.0);
            within("/region/bbox/lon_min", b.lon_min, 180.0);
            within("/region/bbox/lon_max", b.lon_max, 180.0);
            if b.lat_max <= b.lat_min {
                errors.push(FieldError::new(
                    "/region/bbox/lat_max",
                    "must be greater than lat_min",
                ));
            }
            if b.lon_max <= b.lon_min {
                errors.push(FieldError::new(
                    "/region/bbox/lon_max",
                    "must be greater than lon_min",
                ));
            }
        }
        if let Err(e) = self.region.region() {
            errors.push(e);
        }
        if errors.is_empty() && self.to_year < self.from_year {
            errors.push(FieldError::new("/to_year", "must not be before from_year"));
        }
        if errors.is_empty() && self.tornadoes > max_tornadoes {
            errors.push(FieldError::new(
                "/tornadoes",
                format!("exceeds this instance's bound of {max_tornadoes} (--risk-max-tornadoes)"),
            ));
        }
        match errors.is_empty() {
            true => Ok(()),
            false => Err(ServiceError::Invalid(errors)),
        }
    }

    /// The full configuration of the estimator this request makes.
    pub fn risk_config(&self) -> RiskConfig {
        let d = RiskConfig::default();
        RiskConfig {
            tornadoes: self.tornadoes,
            seed: self.seed,
            rules: VortexRules {
                translation_speed_ms: self.translation_speed_ms,
                ..d.rules
            },
            traffic: TrafficInput {
                default: Traffic {
                    trains_per_hour: [self.traffic.trains_per_hour; 2],
                    train_length_m: self.traffic.train_length_m,
                },
                ..d.traffic
            },
            radar: self.radar,
            ..d
        }
    }
}
