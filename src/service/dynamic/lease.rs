//! The lease of a live dynamic check: while the instance that registered a
//! check holds it (queued for a slot or running), a task renews the check's
//! `lease_until` to now + `dynamic_lease_s` every third of the lease. An
//! instance that is killed or cut off from the database stops renewing, and
//! once the lease has run out any instance's watch marks the check failed
//! ([`super::interrupted`]) — seconds after a kill, not after the check's
//! whole budget. The renewal is conditional on the check being live, so it
//! never revives a check another instance has ended; when it finds the
//! check ended, it tells the runner, which stops simulating at the next
//! case (its results would be refused).

use crate::service::app::Service;
use crate::store::now_utc_millis;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use time::Duration;
use uuid::Uuid;

/// Renews a check's lease until dropped.
pub(crate) struct LeaseKeeper {
    task: tokio::task::JoinHandle<()>,
    ended: Arc<AtomicBool>,
}

impl LeaseKeeper {
    /// Set once a renewal found the check ended by another instance.
    pub(crate) fn ended(&self) -> Arc<AtomicBool> {
        self.ended.clone()
    }
}

impl Drop for LeaseKeeper {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl Service {
    /// Keep renewing check `id`'s lease until the keeper is dropped or the
    /// check has ended.
    pub(crate) fn keep_lease(&self, id: Uuid) -> LeaseKeeper {
        let service = self.clone();
        let lease = service.config.dynamic_lease_s;
        let ended = Arc::new(AtomicBool::new(false));
        let flag = ended.clone();
        let task = tokio::spawn(async move {
            let mut ticks = tokio::time::interval(std::time::Duration::from_secs_f64(lease / 3.0));
            ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                ticks.tick().await;
                let until = now_utc_millis() + Duration::seconds_f64(lease);
                match service.store.renew_dynamic_check_lease(id, until).await {
                    Ok(true) => {}
                    Ok(false) => return flag.store(true, Ordering::SeqCst),
                    Err(e) => {
                        tracing::warn!(check = %id, error = %e, "dynamic check lease not renewed; retrying")
                    }
                }
            }
        });
        LeaseKeeper { task, ended }
    }
}
