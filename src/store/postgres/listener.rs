//! Wake-ups of event readers on PostgreSQL: the inserting transaction
//! runs `pg_notify('tg_events')`, which PostgreSQL delivers at commit to
//! every listening session. Each store listens (on its own connection, not
//! one of the pool's, started with the first subscriber) and bumps its
//! in-process counter; a lost connection is re-established, and since a
//! wake-up only says "read the table", a missed one delays a reader until
//! its next heartbeat but loses nothing.

use super::events::CHANNEL;
use crate::store::entry_events::Wakeups;
use std::sync::{Arc, OnceLock};

/// This store's `LISTEN` session, started by the first subscriber.
pub(super) struct Listener {
    url: String,
    wakeups: Arc<Wakeups>,
    task: OnceLock<tokio::task::JoinHandle<()>>,
}

impl Listener {
    pub(super) fn new(url: &str) -> Self {
        Listener {
            url: url.to_string(),
            wakeups: Arc::default(),
            task: OnceLock::new(),
        }
    }

    pub(super) fn subscribe(&self) -> tokio::sync::watch::Receiver<u64> {
        let rx = self.wakeups.subscribe();
        self.task
            .get_or_init(|| tokio::spawn(listen(self.url.clone(), self.wakeups.clone())));
        rx
    }

    pub(super) fn stop(&self) {
        if let Some(task) = self.task.get() {
            task.abort();
        }
    }
}

/// Listen on [`CHANNEL`] and bump `wakeups` on every notification, and
/// after every reconnection (notifications sent meanwhile are lost).
async fn listen(url: String, wakeups: Arc<Wakeups>) {
    loop {
        let mut listener = match sqlx::postgres::PgListener::connect(&url).await {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!(error = %e, "event listener cannot connect; retrying in 1 s");
                tokio::time::sleep(std::time::Duration::from_secs(1)).await;
                continue;
            }
        };
        if let Err(e) = listener.listen(CHANNEL).await {
            tracing::warn!(error = %e, "LISTEN failed; retrying in 1 s");
            tokio::time::sleep(std::time::Duration::from_secs(1)).await;
            continue;
        }
        wakeups.bump();
        while let Ok(Some(_)) = listener.try_recv().await {
            wakeups.bump();
        }
        tracing::warn!("event listener lost its connection; reconnecting");
        wakeups.bump();
    }
}
