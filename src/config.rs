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
    /// Map tiles under the console's lines: an XYZ tile URL template with
    /// `{z}`, `{x}` and `{y}` (Web Mercator "slippy map" tiles, e.g.
    /// `https://tiles.example.org/{z}/{x}/{y}.png`). The console's CSP then
    /// admits images from that origin only. Without it the map is the lines
    /// alone (`docs/console.md`).
    #[arg(long, env = "TG_CONSOLE_TILE_URL")]
    pub console_tile_url: Option<String>,
    #[command(flatten)]
    pub webhooks: WebhookConfig,
    /// Risk runs (`POST /v1/risk/runs`, `docs/risk.md`).
    #[command(flatten)]
    pub risk: crate::service::risk_runs::settings::RiskRunSettings,
}

/// How webhook deliveries run (`crate::webhook`, `docs/events.md`).
#[derive(Debug, Clone, Args, Serialize)]
pub struct WebhookConfig {
    /// Period of the delivery worker's look for due subscriptions, ms (it
    /// also looks whenever events may have been appended).
    #[arg(long, env = "TG_WEBHOOK_TICK_MS", default_value_t = 1000)]
    pub webhook_tick_ms: u64,
    /// A receiver that has not answered after this many seconds has failed.
    #[arg(long, env = "TG_WEBHOOK_TIMEOUT_S", default_value_t = 10.0)]
    pub webhook_timeout_s: f64,
    /// How long an instance's lease on a subscription holds without being
    /// renewed, seconds; more than the timeout, so that no other instance
    /// can take over while a POST is in flight.
    #[arg(long, env = "TG_WEBHOOK_LEASE_S", default_value_t = 30.0)]
    pub webhook_lease_s: f64,
    /// The first retry's delay, ms; each next one doubles, up to the cap.
    #[arg(long, env = "TG_WEBHOOK_RETRY_BASE_MS", default_value_t = 1000)]
    pub webhook_retry_base_ms: u64,
    /// The cap of the retry delay, seconds.
    #[arg(long, env = "TG_WEBHOOK_RETRY_MAX_S", default_value_t = 300.0)]
    pub webhook_retry_max_s: f64,
    /// A subscription whose deliveries have failed for this many seconds
    /// is marked failing (a `subscription.failing` event); retries go on
    /// at the cap, and the next delivery marks it recovered.
    #[arg(long, env = "TG_WEBHOOK_FAILING_AFTER_S", default_value_t = 3600.0)]
    pub webhook_failing_after_s: f64,
}

impl WebhookConfig {
    fn validate(&self) -> Result<(), String> {
        if self.webhook_tick_ms == 0 || self.webhook_retry_base_ms == 0 {
            return Err("--webhook-tick-ms and --webhook-retry-base-ms must be > 0".into());
        }
        let finite = [
            self.webhook_timeout_s,
            self.webhook_lease_s,
            self.webhook_retry_max_s,
            self.webhook_failing_after_s,
        ];
        if !finite.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err("--webhook-timeout-s, --webhook-lease-s, --webhook-retry-max-s and --webhook-failing-after-s must be finite numbers > 0".into());
        }
        if self.webhook_lease_s <= self.webhook_timeout_s {
            return Err("--webhook-lease-s must exceed --webhook-timeout-s".into());
        }
        Ok(())
    }

    pub fn tick(&self) -> Duration {
        Duration::from_millis(self.webhook_tick_ms)
    }

    pub fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.webhook_timeout_s)
    }

    pub fn lease(&self) -> Duration {
        Duration::from_secs_f64(self.webhook_lease_s)
    }

    /// How long deliveries fail before the subscription is marked failing.
    pub fn failing_after(&self) -> Duration {
        Duration::try_from_secs_f64(self.webhook_failing_after_s).unwrap_or(Duration::MAX)
    }

    /// The delay before attempt `n + 1` after `n` consecutive failures
    /// (n ≥ 1), before jitter: base · 2^(n−1), at most the cap.
    pub fn retry_delay(&self, failures: i64) -> Duration {
        let base = Duration::from_millis(self.webhook_retry_base_ms);
        let cap = Duration::from_secs_f64(self.webhook_retry_max_s);
        let doublings = u32::try_from(failures.saturating_sub(1))
            .unwrap_or(u32::MAX)
            .min(31);
        base.saturating_mul(1 << doublings).min(cap)
    }
}

impl Default for WebhookConfig {
    fn default() -> Self {
        Self {
            webhook_tick_ms: 1000,
            webhook_timeout_s: 10.0,
            webhook_lease_s: 30.0,
            webhook_retry_base_ms: 1000,
            webhook_retry_max_s: 300.0,
            webhook_failing_after_s: 3600.0,
        }
    }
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
            .field("webhooks", &self.webhooks)
            .field("console_tile_url", &self.console_tile_url)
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
        self.webhooks.validate()?;
        self.console_tile_origin()?;
        self.risk.validate()
    }

    /// The origin (`scheme://host[:port]`) of the console's tile server,
    /// None when none is configured; an error when the template is not an
    /// http(s) URL with `{z}`, `{x}` and `{y}`.
    pub fn console_tile_origin(&self) -> Result<Option<String>, String> {
        let Some(template) = &self.console_tile_url else {
            return Ok(None);
        };
        let bad = |why: &str| Err(format!("--console-tile-url {template:?}: {why}"));
        if let Some(p) = ["{z}", "{x}", "{y}"]
            .iter()
            .find(|p| !template.contains(**p))
        {
            return bad(&format!("has no {p}"));
        }
        if template
            .chars()
            .any(|c| c.is_whitespace() || c.is_control())
        {
            return bad("has white space");
        }
        let example = template
            .replace("{z}", "0")
            .replace("{x}", "0")
            .replace("{y}", "0");
        match url::Url::parse(&example) {
            Ok(u) if matches!(u.scheme(), "http" | "https") && u.host_str().is_some() => {
                Ok(Some(u.origin().ascii_serialization()))
            }
            Ok(_) => bad("is not an http(s) URL with a host"),
            Err(e) => bad(&e.to_string()),
        }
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
            webhooks: WebhookConfig::default(),
            console_tile_url: None,
            risk: Default::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiles(url: &str) -> Result<Option<String>, String> {
        ServiceConfig {
            console_tile_url: Some(url.into()),
            ..ServiceConfig::default()
        }
        .console_tile_origin()
    }

    #[test]
    fn a_tile_url_names_its_origin_or_is_refused() {
        assert_eq!(ServiceConfig::default().console_tile_origin(), Ok(None));
        assert_eq!(
            tiles("https://tiles.example.org/{z}/{x}/{y}.png?key=a&s=b"),
            Ok(Some("https://tiles.example.org".into()))
        );
        assert_eq!(
            tiles("http://127.0.0.1:9000/t/{z}/{x}/{y}"),
            Ok(Some("http://127.0.0.1:9000".into()))
        );
        for bad in [
            "https://tiles.example.org/{z}/{x}.png",
            "ftp://tiles.example.org/{z}/{x}/{y}.png",
            "data:,{z}{x}{y}",
            "https://tiles.example.org/{z}/{x}/{y}.png 'unsafe-inline'",
            "/{z}/{x}/{y}.png",
        ] {
            assert!(tiles(bad).is_err(), "{bad}");
        }
    }

    /// base · 2^(n−1) with the defaults (1 s, cap 300 s): 1, 2, 4, …, 256, then 300.
    #[test]
    fn retry_delay_doubles_up_to_the_cap() {
        let c = WebhookConfig::default();
        let secs: Vec<u64> = (1..=11).map(|n| c.retry_delay(n).as_secs()).collect();
        assert_eq!(secs, [1, 2, 4, 8, 16, 32, 64, 128, 256, 300, 300]);
        assert_eq!(c.retry_delay(i64::MAX), Duration::from_secs(300));
    }
}
