//! The worker of risk runs, one per instance: it claims a run through the
//! database (queued, or running with its lease run out), keeps renewing
//! the lease with the progress every third of `--risk-lease-s`, computes
//! the run on its own thread pool (`--risk-threads`, off the async runtime)
//! and stores the result, each write conditional on still holding the
//! lease. An instance killed mid-run stops renewing; once the lease has
//! run out another instance's worker claims the run and computes it again
//! from its recorded inputs (the same result: it is deterministic). After
//! [`MAX_ATTEMPTS`] claims a run is failed rather than retried forever.

use crate::ops::line::Line;
use crate::physics::rolling_stock::RollingStock;
use crate::risk::report::sections_csv;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::parse_master;
use crate::service::risk_runs::inputs::RiskRunInputs;
use crate::service::risk_runs::run;
use crate::store::{MasterKind, RiskRunEnd, RiskRunRow, now_utc_millis};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use time::Duration;

/// Claims of one run before it is failed (each a computation that no
/// instance finished: killed, or cut off from the database).
pub const MAX_ATTEMPTS: i32 = 3;

/// Start the worker of `service`'s instance; abort the handle to stop it.
pub fn spawn_risk_worker(service: Service) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        let owner = format!("risk-worker-{}", uuid::Uuid::new_v4());
        let settings = &service.risk.settings;
        let pool = match rayon::ThreadPoolBuilder::new()
            .num_threads(settings.risk_threads)
            .thread_name(|i| format!("risk-{i}"))
            .build()
        {
            Ok(pool) => Arc::new(pool),
            Err(e) => return tracing::error!(error = %e, "risk worker not started"),
        };
        let poll = std::time::Duration::from_secs_f64(settings.risk_poll_s);
        tracing::info!(%owner, threads = settings.risk_threads, "risk worker started");
        loop {
            match service.run_next_risk(&owner, &pool).await {
                Ok(true) => continue,
                Ok(false) => {}
                Err(e) => tracing::warn!(error = %e, "risk worker: no run claimed; retrying"),
            }
            tokio::select! {
                () = tokio::time::sleep(poll) => {}
                () = service.risk.wake.notified() => {}
            }
        }
    })
}

impl Service {
    /// Claim one run and carry it to its end; false when there was none.
    pub async fn run_next_risk(
        &self,
        owner: &str,
        pool: &Arc<rayon::ThreadPool>,
    ) -> Result<bool, ServiceError> {
        let lease = Duration::seconds_f64(self.risk.settings.risk_lease_s);
        let now = now_utc_millis();
        let Some(row) = self.store.claim_risk_run(owner, now, now + lease).await? else {
            return Ok(false);
        };
        tracing::info!(run = %row.id, attempt = row.attempts, %owner, "risk run claimed");
        let end = match self.compute_claimed(&row, owner, pool).await {
            Ok(end) => end,
            Err(e) => RiskRunEnd::Failed {
                error: e.to_string(),
            },
        };
        let kept = self
            .store
            .finish_risk_run(row.id, owner, &end, now_utc_millis())
            .await?;
        match (kept, &end) {
            (false, _) => {
                tracing::warn!(run = %row.id, "risk run taken over meanwhile; result dropped")
            }
            (true, RiskRunEnd::Done { .. }) => tracing::info!(run = %row.id, "risk run done"),
            (true, RiskRunEnd::Failed { error }) => {
                tracing::warn!(run = %row.id, %error, "risk run failed")
            }
        }
        Ok(true)
    }

    /// The end of claimed run `row`: its result, or why it cannot run.
    async fn compute_claimed(
        &self,
        row: &RiskRunRow,
        owner: &str,
        pool: &Arc<rayon::ThreadPool>,
    ) -> Result<RiskRunEnd, ServiceError> {
        if row.attempts > MAX_ATTEMPTS {
            return Ok(RiskRunEnd::Failed {
                error: format!(
                    "claimed {} times and never finished (instances killed or cut off)",
                    row.attempts - 1
                ),
            });
        }
        let inputs: RiskRunInputs = serde_json::from_str(&row.inputs)
            .map_err(|e| ServiceError::Internal(format!("the recorded inputs: {e}")))?;
        let record = self.risk.record().await?;
        if record.sha256 != inputs.record.sha256 {
            return Err(ServiceError::Conflict(format!(
                "this instance's SPC record has SHA-256 {}, the run was asked for over {}",
                record.sha256, inputs.record.sha256
            )));
        }
        let (line, stock) = self.recorded_documents(&inputs).await?;
        let done = Arc::new(AtomicU64::new(0));
        let _lease = self.keep_risk_lease(row.id, owner.to_owned(), done.clone());
        let (tx, rx) = tokio::sync::oneshot::channel();
        pool.spawn(move || {
            let progress = |n: u64| {
                done.fetch_add(n, Ordering::Relaxed);
            };
            let _ = tx.send(run::compute(
                &inputs,
                &record.records,
                line,
                stock,
                &progress,
            ));
        });
        let result = rx
            .await
            .map_err(|e| ServiceError::Internal(format!("the risk computation stopped: {e}")))?
            .map_err(|e| ServiceError::Invalid(vec![e]))?;
        Ok(RiskRunEnd::Done {
            sections_csv: sections_csv(&result).map_err(ServiceError::internal)?,
            result: serde_json::to_string(&result).map_err(ServiceError::internal)?,
        })
    }

    /// The line and rolling stock versions the run recorded, by their
    /// content hashes (not the current ones: a later edit changes nothing);
    /// the store checks each body against its chain entry.
    async fn recorded_documents(
        &self,
        inputs: &RiskRunInputs,
    ) -> Result<(Line, Vec<RollingStock>), ServiceError> {
        let by_hash = |kind: MasterKind, v: &crate::ops::assess::DataVersion| {
            let (id, hash) = (v.id.clone(), v.content_hash.clone());
            async move {
                let r = self.store.master_by_hash(kind, &id, &hash).await?;
                r.ok_or_else(|| {
                    ServiceError::Internal(format!("{id} version {hash} is not stored"))
                })
            }
        };
        let line = parse_master(&by_hash(MasterKind::Line, &inputs.line).await?)?;
        let mut stock = Vec::new();
        for v in &inputs.rolling_stock {
            stock.push(parse_master(&by_hash(MasterKind::RollingStock, v).await?)?);
        }
        Ok((line, stock))
    }

    /// Renew run `id`'s lease with its progress every third of the lease
    /// until the guard is dropped.
    fn keep_risk_lease(&self, id: uuid::Uuid, owner: String, done: Arc<AtomicU64>) -> AbortOnDrop {
        let service = self.clone();
        let lease = service.risk.settings.risk_lease_s;
        AbortOnDrop(tokio::spawn(async move {
            let mut ticks = tokio::time::interval(std::time::Duration::from_secs_f64(lease / 3.0));
            ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                ticks.tick().await;
                let until = now_utc_millis() + Duration::seconds_f64(lease);
                let n = i64::try_from(done.load(Ordering::Relaxed)).unwrap_or(i64::MAX);
                match service.store.renew_risk_run(id, &owner, n, until).await {
                    Ok(true) => {}
                    Ok(false) => return tracing::warn!(run = %id, "risk run lease lost"),
                    Err(e) => {
                        tracing::warn!(run = %id, error = %e, "risk run lease not renewed; retrying")
                    }
                }
            }
        }))
    }
}

/// Aborts its task when dropped.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}
