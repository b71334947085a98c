//! `tornado-guard serve`: the HTTP service.

use crate::config::{DatabaseArgs, ServiceConfig};
use clap::Args;

#[derive(Debug, Args)]
pub struct ServeArgs {
    #[command(flatten)]
    pub service: ServiceConfig,
    #[command(flatten)]
    pub database: DatabaseArgs,
    #[command(flatten)]
    pub decisions: crate::ops::config::DecisionConfig,
    /// Load the shipped sample line and rolling stock (idempotently), create
    /// a token per role and print how to submit the sample tracks.
    #[arg(long)]
    pub demo: bool,
    /// Ingest the NEXRAD Level-III products a radar feed writes into this
    /// directory; each is moved to `done/` or `failed/` (`docs/radar.md`).
    #[arg(long, env = "TG_RADAR_SPOOL")]
    pub radar_spool: Option<std::path::PathBuf>,
    /// Retime every spooled product to now (historic products, drills).
    #[arg(long, env = "TG_RADAR_SPOOL_RETIME")]
    pub radar_spool_retime: bool,
    /// The mapping of radar products to tracks (`RadarTrackConfig`, JSON,
    /// unknown fields refused; `docs/radar.md`), used by
    /// `POST /v1/radar/nexrad-level3` and the spool; default: the defaults.
    #[arg(long, env = "TG_RADAR_CONFIG")]
    pub radar_config: Option<std::path::PathBuf>,
    /// Seconds between two passes over the spool directory.
    #[arg(long, env = "TG_RADAR_SPOOL_POLL_S", default_value_t = 1.0)]
    pub radar_spool_poll_s: f64,
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    crate::telemetry::init(args.service.log_format);
    let runtime = crate::cli::common::runtime()?;
    let grace = args.service.shutdown_grace();
    let served = runtime.block_on(async move {
        let listen = args.service.listen;
        let radar_mapping = radar_mapping(args.radar_config.as_deref())?;
        let mut state =
            crate::server::prepare(args.service, args.decisions, &args.database.database_url)
                .await?;
        tracing::info!(mapping = %serde_json::to_string(&radar_mapping)?, "radar mapping");
        state.service.radar_mapping = std::sync::Arc::new(radar_mapping);
        let listener = tokio::net::TcpListener::bind(listen).await?;
        let address = listener.local_addr()?;
        if args.demo {
            let data = crate::demo::load(state.store.as_ref()).await?;
            println!(
                "{}",
                crate::demo::instructions(&data, &format!("http://{address}"))
            );
        }
        tracing::info!(address = %address, "listening");
        let store = state.store.clone();
        let watch = crate::server::spawn_vortex_watch(state.service.clone());
        let spool = match args.radar_spool {
            Some(dir) => Some(crate::radar::spool::spawn(
                state.service.clone(),
                crate::radar::spool::Spool {
                    dir,
                    retime: args.radar_spool_retime,
                    poll: std::time::Duration::from_secs_f64(args.radar_spool_poll_s.max(0.01)),
                    id: uuid::Uuid::new_v4(),
                },
            )?),
            None => None,
        };
        let risk = crate::service::risk_runs::worker::spawn_risk_worker(state.service.clone());
        let scheduler = crate::service::status_events::spawn_status_scheduler(
            state.service.clone(),
            state.config.event_tick(),
        );
        let webhooks = crate::webhook::spawn(state.store.clone(), state.config.webhooks.clone())?;
        crate::server::serve(
            listener,
            crate::server::app(state),
            grace,
            crate::server::shutdown_signal(),
        )
        .await?;
        watch.abort();
        if let Some(spool) = spool {
            spool.abort();
        }
        scheduler.abort();
        webhooks.abort();
        risk.abort();
        store.close().await;
        Ok(())
    });
    // A simulation still running on a blocking thread (a dynamic check's
    // case, seconds to a minute) is not waited for past the grace: dropping
    // the runtime would wait for it. Its check's lease runs out and another
    // instance, or this one restarted, marks it failed (docs/decisions.md).
    runtime.shutdown_timeout(grace);
    tracing::info!("stopped");
    served
}

/// The radar mapping a `--radar-config` file gives (checked, the error
/// naming the file and the field), or the defaults.
fn radar_mapping(
    file: Option<&std::path::Path>,
) -> anyhow::Result<crate::radar::tracks::config::RadarTrackConfig> {
    use crate::radar::tracks::config::RadarTrackConfig;
    let Some(file) = file else {
        return Ok(RadarTrackConfig::default());
    };
    let bytes = std::fs::read(file)
        .map_err(|e| anyhow::anyhow!("reading the radar config {}: {e}", file.display()))?;
    RadarTrackConfig::from_json(&bytes)
        .map_err(|e| anyhow::anyhow!("the radar config {}: {e}", file.display()))
}
