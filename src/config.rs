//! Service configuration: command-line flags, each also settable by an
//! environment variable. The effective configuration is logged at start-up
//! with secrets redacted.

use clap::{Args, ValueEnum};
use serde::Serialize;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Default database: a SQLite file in the working directory, created if missing.
pub const DEFAULT_DATABASE_URL: &str = "sqlite:tornado-guard.db";

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line, for log collectors.
    Json,
}

/// Where the data lives.
#[derive(Debug, Clone, Args)]
pub struct DatabaseArgs {
    /// `sqlite:PATH` (one instance) or `postgres://USER@HOST/DB` (several instances).
    #[arg(long, env = "DATABASE_URL", default_value = DEFAULT_DATABASE_URL, global = true)]
    pub database_url: String,
}

/// Configuration of the HTTP service.
#[derive(Clone, Args, Serialize)]
pub struct ServiceConfig {
    /// Address to listen on.
    #[arg(long, env = "TG_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Log format.
    #[arg(long, env = "TG_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Largest accepted request body, bytes.
    #[arg(long, env = "TG_BODY_LIMIT_BYTES", default_value_t = 1024 * 1024)]
    pub body_limit_bytes: usize,
    /// A request still running after this many seconds is answered 503.
    #[arg(long, env = "TG_REQUEST_TIMEOUT_S", default_value_t = 30.0)]
    pub request_timeout_s: f64,
    /// Seconds in-flight requests get to finish after SIGTERM or SIGINT.
    #[arg(long, env = "TG_SHUTDOWN_GRACE_S", default_value_t = 30.0)]
    pub shutdown_grace_s: f64,
    /// The Ed25519 key that signs audit checkpoints: a PKCS#8 PEM file
    /// (`tornado-guard audit keygen`), read once at start. Without it (or
    /// `TG_CHECKPOINT_KEY`), `GET /v1/audit/checkpoint` answers 503.
    #[arg(
        long,
        env = "TG_CHECKPOINT_KEY_FILE",
        conflicts_with = "checkpoint_key"
    )]
    pub checkpoint_key_file: Option<PathBuf>,
    /// The checkpoint key's PKCS#8 PEM text itself, for deployments that
    /// pass secrets in the environment; never logged.
    #[arg(long, env = "TG_CHECKPOINT_KEY", hide_env_values = true)]
    #[serde(skip)]
    pub checkpoint_key: Option<String>,
    /// The origin (log id) that signed checkpoints name.
    #[arg(long, env = "TG_CHECKPOINT_ORIGIN", default_value = DEFAULT_CHECKPOINT_ORIGIN)]
    pub checkpoint_origin: String,
    /// Period of the section-status scheduler's passes, ms (a window
    /// opening is reported within one tick; `docs/events.md`).
    #[arg(long, env = "TG_EVENT_TICK_MS", default_value_t = 1000)]
    pub event_tick_ms: u64,
    /// Heartbeat period of the event stream, seconds.
    #[arg(long, env = "TG_EVENT_HEARTBEAT_S", default_value_t = 15.0)]
    pub event_heartbeat_s: f64,
    /// Risk runs (`POST /v1/risk/runs`, `docs/risk.md`).
    #[command(flatten)]
    pub risk: crate::service::risk_runs::settings::RiskRunSettings,
}

/// The origin of checkpoints when none is configured.
pub const DEFAULT_CHECKPOINT_ORIGIN: &str = "tornado-guard";

impl std::fmt::Debug for ServiceConfig {
    /// Every field but the checkpoint key's text.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServiceConfig")
            .field("listen", &self.listen)
            .field("log_format", &self.log_format)
            .field("body_limit_bytes", &self.body_limit_bytes)
            .field("request_timeout_s", &self.request_timeout_s)
            .field("shutdown_grace_s", &self.shutdown_grace_s)
            .field("checkpoint_key_file", &self.checkpoint_key_file)
            .field(
                "checkpoint_key",
                &self.checkpoint_key.as_ref().map(|_| "***"),
            )
            .field("checkpoint_origin", &self.checkpoint_origin)
            .field("event_tick_ms", &self.event_tick_ms)
            .field("event_heartbeat_s", &self.event_heartbeat_s)
            .field("risk", &self.risk)
            .finish()
    }
}

impl ServiceConfig {
    /// Check values that clap cannot.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be a finite number > 0, got {v}"))
            }
        };
        positive("--request-timeout-s", self.request_timeout_s)?;
        positive("--shutdown-grace-s", self.shutdown_grace_s)?;
        positive("--event-heartbeat-s", self.event_heartbeat_s)?;
        if self.event_tick_ms == 0 {
            return Err("--event-tick-ms must be > 0".into());
        }
        if self.body_limit_bytes == 0 {
            return Err("--body-limit-bytes must be > 0".into());
        }
        self.risk.validate()
    }

    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.request_timeout_s)
    }

    pub fn event_tick(&self) -> Duration {
        Duration::from_millis(self.event_tick_ms)
    }

    pub fn event_heartbeat(&self) -> Duration {
        Duration::from_secs_f64(self.event_heartbeat_s)
    }

    pub fn shutdown_grace(&self) -> Duration {
        Duration::from_secs_f64(self.shutdown_grace_s)
    }
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            listen: SocketAddr::from(([127, 0, 0, 1], 8080)),
            log_format: LogFormat::Text,
            body_limit_bytes: 1024 * 1024,
            request_timeout_s: 30.0,
            shutdown_grace_s: 30.0,
            checkpoint_key_file: None,
            checkpoint_key: None,
            checkpoint_origin: DEFAULT_CHECKPOINT_ORIGIN.into(),
            event_tick_ms: 1000,
            event_heartbeat_s: 15.0,
            risk: Default::default(),
        }
    }
}
