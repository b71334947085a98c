//! The settings of an instance's risk runs (`serve --risk-…`) and what it
//! keeps for them: the SPC record, read once, and the worker's wake-up.

use crate::canonical::sha256_hex;
use crate::risk::record::{TornadoRecord, read_zip};
use crate::service::error::ServiceError;
use crate::service::risk_runs::inputs::{MAX_TORNADOES, MIN_TORNADOES};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

/// The record shipped with the product (NOAA SPC, `tests/fixtures/spc/SOURCES.md`).
pub const DEFAULT_RECORD: &str = "tests/fixtures/spc/1950-2018-torn-aspath.zip";

/// How this instance runs risk runs.
#[derive(Debug, Clone, clap::Args, Serialize)]
pub struct RiskRunSettings {
    /// The SPC tornado record (1950-2018-torn-aspath.zip) risk runs read;
    /// its SHA-256 is recorded with every run.
    #[arg(long, env = "TG_RISK_RECORD", default_value = DEFAULT_RECORD)]
    pub risk_record: PathBuf,
    /// Largest number of simulated tornadoes of one run (a larger one is 422).
    #[arg(long, env = "TG_RISK_MAX_TORNADOES", default_value_t = 1_000_000)]
    pub risk_max_tornadoes: u64,
    /// Threads of this instance's risk run (one run at a time); results do
    /// not depend on it. Keep it below the cores so decisions keep one.
    #[arg(long, env = "TG_RISK_THREADS", default_value_t = 1)]
    pub risk_threads: usize,
    /// Lease of a claimed run, s; renewed every third of it. A run whose
    /// instance stops renewing is taken over by another once it runs out.
    #[arg(long, env = "TG_RISK_LEASE_S", default_value_t = 30.0)]
    pub risk_lease_s: f64,
    /// Seconds between two looks for a run to claim.
    #[arg(long, env = "TG_RISK_POLL_S", default_value_t = 2.0)]
    pub risk_poll_s: f64,
}

impl Default for RiskRunSettings {
    fn default() -> Self {
        RiskRunSettings {
            risk_record: PathBuf::from(DEFAULT_RECORD),
            risk_max_tornadoes: 1_000_000,
            risk_threads: 1,
            risk_lease_s: 30.0,
            risk_poll_s: 2.0,
        }
    }
}

impl RiskRunSettings {
    /// Check values that clap cannot.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("--risk-lease-s", self.risk_lease_s),
            ("--risk-poll-s", self.risk_poll_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a finite number > 0, got {v}"));
            }
        }
        if self.risk_threads == 0 {
            return Err("--risk-threads must be > 0".into());
        }
        if !(MIN_TORNADOES..=MAX_TORNADOES).contains(&self.risk_max_tornadoes) {
            return Err(format!(
                "--risk-max-tornadoes must be within [{}, {}]",
                MIN_TORNADOES, MAX_TORNADOES
            ));
        }
        Ok(())
    }
}

/// The SPC record as read, with the SHA-256 of its file.
pub struct LoadedRecord {
    pub sha256: String,
    pub records: Vec<TornadoRecord>,
}

/// What an instance keeps for its risk runs.
pub struct RiskRunner {
    pub settings: RiskRunSettings,
    record: tokio::sync::OnceCell<Arc<LoadedRecord>>,
    /// Wakes this instance's worker when a run is asked for here.
    pub(super) wake: tokio::sync::Notify,
}

impl RiskRunner {
    pub fn new(settings: RiskRunSettings) -> Self {
        RiskRunner {
            settings,
            record: tokio::sync::OnceCell::new(),
            wake: tokio::sync::Notify::new(),
        }
    }

    /// The record, read and parsed at the first use (on the blocking pool);
    /// a record that cannot be read is `NotConfigured` (and read again next time).
    pub(super) async fn record(&self) -> Result<Arc<LoadedRecord>, ServiceError> {
        let path = self.settings.risk_record.clone();
        self.record
            .get_or_try_init(|| async move {
                crate::service::pool::blocking(move || read_record(&path))
                    .await?
                    .map(Arc::new)
            })
            .await
            .cloned()
    }
}

fn read_record(path: &std::path::Path) -> Result<LoadedRecord, ServiceError> {
    let unreadable = |e: String| {
        ServiceError::NotConfigured(format!(
            "the SPC tornado record `{}` (--risk-record) cannot be read: {e}",
            path.display()
        ))
    };
    let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
    let records = read_zip(&bytes).map_err(|e| unreadable(e.to_string()))?;
    Ok(LoadedRecord {
        sha256: sha256_hex(&bytes),
        records,
    })
}
