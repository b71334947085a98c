//! Tornado risk runs over HTTP (issue 19, `docs/risk.md`): a use case that
//! records a run's inputs and queues it, one that reads its state, progress
//! and result, and a worker on every instance that claims queued runs
//! through the database (a lease: several instances on one PostgreSQL never
//! run one twice, and a dead instance's run is taken over) and computes
//! them off the async runtime with the pure [`crate::risk`] module.
//!
//! - [`settings`]: `serve --risk-…` and the SPC record, read once;
//! - [`run`]: the computation from recorded inputs (the CLI's calls);
//! - [`worker`]: claiming, the lease, progress, the result.

pub mod run;
pub mod settings;
pub mod worker;

use crate::access::Role;
use crate::ops::assess::DataVersion;
use crate::ops::config::DecisionConfig;
use crate::ops::line::Line;
use crate::physics::coefficients::FieldError;
use crate::risk::climatology::Region;
use crate::risk::estimate::RiskConfig;
use crate::risk::exposure::{Traffic, TrafficInput};
use crate::risk::params::VortexRules;
use crate::risk::rule::RadarModel;
use crate::risk::tally::RiskResult;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::data_version;
use crate::store::{RiskRunRow, RiskRunState, now_utc_millis};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use uuid::Uuid;

/// The least N of a run (fewer tornadoes give no interval worth the name).
pub const MIN_TORNADOES: u64 = 1_000;
/// The largest bound an instance may set (`--risk-max-tornadoes`), the
/// schema's maximum.
pub const MAX_TORNADOES: u64 = 1_000_000;
/// The largest seed (2⁵³ − 1: every JSON reader keeps it exact).
const MAX_SEED: u64 = (1 << 53) - 1;

/// Who may ask for a run: administrators, who keep the lines it reads; a
/// run holds a core for up to a minute, so no operational role may queue one.
const MAY_RUN: &[Role] = &[Role::Admin];
/// Who may read runs: administrators and auditors (a run's inputs are what
/// reproduces it).
const MAY_READ: &[Role] = &[Role::Admin, Role::Auditor];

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
    #[serde(default = "first_year")]
    #[schema(minimum = 1950, maximum = 2018, default = 1950)]
    pub from_year: i32,
    /// Last year of the record used, not before `from_year`.
    #[serde(default = "last_year")]
    #[schema(minimum = 1950, maximum = 2018, default = 2018)]
    pub to_year: i32,
    /// Simulated tornadoes N, at most this instance's bound
    /// (`--risk-max-tornadoes`, default 1 000 000).
    #[schema(minimum = 1000, maximum = 1000000)]
    pub tornadoes: u64,
    /// The seed: the same inputs and seed give the same result.
    #[serde(default = "one")]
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

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    Queued,
    Running,
    Done,
    Failed,
}

/// A run's state, progress and, when done, its result.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RiskRunView {
    pub id: Uuid,
    pub state: RunState,
    pub tornadoes: u64,
    /// Tornadoes simulated so far (as of the last lease renewal).
    pub tornadoes_done: u64,
    /// `tornadoes_done / tornadoes`.
    pub progress: f64,
    /// How many times an instance claimed it (more than one: taken over).
    pub attempts: i32,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: time::OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub updated_at: time::OffsetDateTime,
    pub inputs: RiskRunInputs,
    /// Per section and for the line, with 95 % intervals (state done).
    #[schema(value_type = Option<RiskResult>)]
    pub result: Option<serde_json::Value>,
    /// The per-section CSV (state done).
    pub sections_csv: Option<String>,
    /// Why it failed (state failed).
    pub error: Option<String>,
}

impl RiskRunRequest {
    /// Every bound the schema states, and the rules that relate fields or
    /// depend on this instance's bound.
    fn check(&self, max_tornadoes: u64) -> Result<(), ServiceError> {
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

impl Service {
    /// Record and queue a risk run (administrators): the line, its rolling
    /// stock and the record are read and the run prepared (so that what
    /// cannot run is refused now, naming the field); the computation is
    /// left to the worker that claims it.
    pub async fn submit_risk_run(
        &self,
        actor: &Actor,
        request: RiskRunRequest,
    ) -> Result<RiskRunView, ServiceError> {
        actor.require(MAY_RUN)?;
        request.check(self.risk.settings.risk_max_tornadoes)?;
        let record = self.risk.record().await?;
        let line = self.line(actor, &request.line_id).await?;
        let mut stock = Vec::new();
        for id in rolling_stock_ids(&line.document) {
            stock.push(self.rolling_stock(actor, &id).await?);
        }
        let inputs = RiskRunInputs {
            config: request.risk_config(),
            decisions: (*self.config).clone(),
            record: RecordVersion {
                file: self.risk.settings.risk_record.display().to_string(),
                sha256: record.sha256.clone(),
            },
            line: data_version(&line.record),
            rolling_stock: stock.iter().map(|v| data_version(&v.record)).collect(),
            product_version: env!("CARGO_PKG_VERSION").into(),
            request,
        };
        let checked = inputs.clone();
        let documents = stock.into_iter().map(|v| v.document).collect();
        crate::service::pool::blocking(move || {
            run::with_run(&checked, &record.records, line.document, documents, |_| ())
        })
        .await?
        .map_err(|e| ServiceError::Invalid(vec![e]))?;
        let now = now_utc_millis();
        let row = RiskRunRow {
            id: Uuid::new_v4(),
            state: RiskRunState::Queued,
            inputs: crate::canonical::canonical_json(&inputs).map_err(ServiceError::internal)?,
            tornadoes: i64::try_from(inputs.request.tornadoes).map_err(ServiceError::internal)?,
            tornadoes_done: 0,
            owner: None,
            lease_until: None,
            attempts: 0,
            result: None,
            sections_csv: None,
            error: None,
            created_by: actor.token_id,
            created_at: now,
            updated_at: now,
        };
        self.store.insert_risk_run(&row).await?;
        self.risk.wake.notify_one();
        tracing::info!(run = %row.id, tornadoes = row.tornadoes, "risk run queued");
        view_of(row)
    }

    /// A run's state, progress and result (administrators, auditors).
    pub async fn risk_run(&self, actor: &Actor, id: Uuid) -> Result<RiskRunView, ServiceError> {
        actor.require(MAY_READ)?;
        view_of(self.stored_run(id).await?)
    }

    /// A done run's per-section CSV (administrators, auditors); a run not
    /// done yet is a conflict.
    pub async fn risk_run_csv(&self, actor: &Actor, id: Uuid) -> Result<String, ServiceError> {
        actor.require(MAY_READ)?;
        let row = self.stored_run(id).await?;
        row.sections_csv.ok_or_else(|| {
            ServiceError::Conflict(format!(
                "risk run {id} is {}: its CSV exists once it is done",
                row.state.as_str()
            ))
        })
    }

    async fn stored_run(&self, id: Uuid) -> Result<RiskRunRow, ServiceError> {
        self.store
            .risk_run(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no risk run {id}")))
    }
}

/// The rolling stock types a line names, each once, sorted.
fn rolling_stock_ids(line: &Line) -> Vec<String> {
    let ids: std::collections::BTreeSet<&String> = line
        .features
        .iter()
        .flat_map(|s| s.properties.rolling_stock.iter())
        .collect();
    ids.into_iter().cloned().collect()
}

/// The answer of a stored run.
fn view_of(row: RiskRunRow) -> Result<RiskRunView, ServiceError> {
    let inputs: RiskRunInputs = serde_json::from_str(&row.inputs)
        .map_err(|e| ServiceError::Internal(format!("risk run {}: inputs: {e}", row.id)))?;
    let result = row
        .result
        .as_deref()
        .map(serde_json::from_str)
        .transpose()
        .map_err(|e| ServiceError::Internal(format!("risk run {}: result: {e}", row.id)))?;
    let tornadoes = u64::try_from(row.tornadoes).unwrap_or(0);
    let done = u64::try_from(row.tornadoes_done).unwrap_or(0);
    Ok(RiskRunView {
        id: row.id,
        state: match row.state {
            RiskRunState::Queued => RunState::Queued,
            RiskRunState::Running => RunState::Running,
            RiskRunState::Done => RunState::Done,
            RiskRunState::Failed => RunState::Failed,
        },
        tornadoes,
        tornadoes_done: done,
        progress: done as f64 / tornadoes.max(1) as f64,
        attempts: row.attempts,
        created_at: row.created_at,
        updated_at: row.updated_at,
        inputs,
        result,
        sections_csv: row
            .sections_csv
            .as_ref()
            .map(|_| format!("/v1/risk/runs/{}/sections.csv", row.id)),
        error: row.error,
    })
}
