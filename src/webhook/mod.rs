//! Webhook delivery (issue 16, `docs/events.md`): each instance runs a
//! worker that POSTs the event log's events to the subscriptions'
//! receivers, at least once and in event-id order per subscription.
//!
//! - **The events table is the outbox.** An event is written in the
//!   transaction of what it reports; a subscription keeps only its cursor
//!   (`delivered_through`) in the database, moved after a 2xx. An instance
//!   killed at any point delivers, after restart (or another instance
//!   does), every event after the cursor: an event whose 2xx arrived but
//!   whose cursor move did not commit is delivered again, hence
//!   at-least-once, and the receiver de-duplicates by event id.
//! - **A lease per subscription.** The worker claims due subscriptions
//!   whose lease is free or expired (one atomic UPDATE: of instances
//!   racing, one gets each), delivers to each in its own task, extends
//!   the lease with every delivered event and frees it when caught up or
//!   after a failure. The lease outlasts the request timeout, so no other
//!   instance delivers while a POST is in flight; a dead instance's lease
//!   expires.
//! - **Retries.** A failed attempt (no answer within the timeout, or not
//!   2xx) is recorded and the subscription waits base · 2^(n−1), capped,
//!   with jitter (a uniform draw in [½, 1] of that), before the same event
//!   is tried again; later events wait behind it (order). Each
//!   subscription has its own task and lease: a failing receiver delays
//!   only its own deliveries. After `--webhook-failing-after-s` of
//!   failures it is marked failing, and recovered at its next delivery,
//!   each with an event on the log that no webhook delivers ([`health`]).

mod health;
pub mod signature;

use crate::config::WebhookConfig;
use crate::service::events::EventView;
use crate::store::{DeliveryAttempt, Lease, Store, StoredEvent, Subscription, now_utc_millis};
use std::collections::HashSet;
use std::sync::Arc;
use time::OffsetDateTime;
use tokio::task::JoinSet;
use uuid::Uuid;

/// Most events read from the log at a time for one subscription.
const BATCH: i64 = 100;

/// What every delivery task of this instance shares.
struct Worker {
    store: Arc<dyn Store>,
    client: reqwest::Client,
    config: WebhookConfig,
    /// This instance's name in leases.
    owner: Uuid,
}

/// Start the delivery worker: a look for due subscriptions every tick and
/// whenever events may have been appended. Abort the handle to stop it
/// (its delivery tasks stop with it; their leases expire).
pub fn spawn(
    store: Arc<dyn Store>,
    config: WebhookConfig,
) -> anyhow::Result<tokio::task::JoinHandle<()>> {
    let client = reqwest::Client::builder()
        .timeout(config.timeout())
        .redirect(reqwest::redirect::Policy::none())
        .user_agent(concat!("tornado-guard/", env!("CARGO_PKG_VERSION")))
        .build()?;
    let worker = Arc::new(Worker {
        store,
        client,
        config,
        owner: Uuid::new_v4(),
    });
    Ok(tokio::spawn(worker.run()))
}

impl Worker {
    async fn run(self: Arc<Self>) {
        tracing::info!(owner = %self.owner, "webhook delivery worker started");
        let mut wakeups = self.store.event_wakeups();
        let mut tasks = JoinSet::new();
        let mut running = HashSet::new();
        loop {
            wakeups.borrow_and_update();
            while let Some(done) = tasks.try_join_next() {
                if let Ok(id) = done {
                    running.remove(&id);
                }
            }
            let now = now_utc_millis();
            match self.store.claim_due(now, self.lease(now)).await {
                Ok(claimed) => {
                    for sub in claimed {
                        if running.insert(sub.id.clone()) {
                            tasks.spawn(self.clone().deliver(sub));
                        }
                    }
                }
                Err(e) => tracing::error!(error = %e, "claiming webhook subscriptions failed"),
            }
            let _ = tokio::time::timeout(self.config.tick(), wakeups.changed()).await;
        }
    }

    fn lease(&self, now: OffsetDateTime) -> Lease {
        Lease {
            owner: self.owner,
            until: now + self.config.lease(),
        }
    }

    /// Deliver to `sub` until caught up, a failure, or the lease lost;
    /// the subscription's id when done.
    async fn deliver(self: Arc<Self>, mut sub: Subscription) -> String {
        if let Err(e) = self.deliver_due(&mut sub).await {
            tracing::error!(subscription = %sub.id, error = %e, "webhook delivery stopped; the lease expires");
        }
        sub.id
    }

    async fn deliver_due(&self, sub: &mut Subscription) -> Result<(), crate::store::StoreError> {
        // Never the subscriptions' own health events (`health`).
        let filter = sub.filter.for_webhooks();
        loop {
            // Read before the page: every event up to it is committed, so
            // when the page is empty the cursor may move to it.
            let newest = self.store.last_event_id().await?;
            let events = match &filter {
                Some(filter) => {
                    self.store
                        .events_after(sub.delivered_through, filter, BATCH)
                        .await?
                }
                None => Vec::new(),
            };
            if events.is_empty() {
                if newest > sub.delivered_through {
                    // Events the filter does not pass: the cursor moves over them.
                    let now = now_utc_millis();
                    let recovered = health::recovered_event(sub, newest, now);
                    self.store
                        .advance_cursor(&sub.id, self.lease(now), newest, recovered.as_ref())
                        .await?;
                }
                return self.store.release_lease(&sub.id, self.owner).await;
            }
            for event in &events {
                let (attempt, public_error) = self.post(sub, event).await;
                let now = now_utc_millis();
                let change = if attempt.delivered() {
                    health::recovered_event(sub, event.id, attempt.attempted_at)
                } else {
                    let failing_after = self.config.failing_after();
                    let (at, n) = (attempt.attempted_at, attempt.attempt);
                    health::failing_event(sub, event.id, at, n, public_error, failing_after)
                };
                if !self
                    .store
                    .record_attempt(&sub.id, self.lease(now), &attempt, change.as_ref())
                    .await?
                {
                    tracing::warn!(subscription = %sub.id, "webhook lease lost; another instance delivers");
                    return Ok(());
                }
                if let Some(change) = &change {
                    tracing::warn!(subscription = %sub.id, event_id = event.id,
                        change = change.event_type.as_str(), "webhook subscription health changed");
                }
                if !attempt.delivered() {
                    return Ok(());
                }
                sub.delivered_through = event.id;
                sub.attempts = 0;
                sub.failing_since = None;
                sub.marked_failing_at = None;
            }
        }
    }

    /// POST one event; the attempt as it is recorded, and its error
    /// without the receiver's URL (for the `subscription.failing` event,
    /// which every event reader sees: a URL may carry a token).
    async fn post(
        &self,
        sub: &Subscription,
        event: &StoredEvent,
    ) -> (DeliveryAttempt, Option<String>) {
        let started = std::time::Instant::now();
        let attempted_at = now_utc_millis();
        let result = self.send(sub, event, attempted_at).await;
        let (status_code, error, public_error) = match result {
            Ok(status) if status.is_success() => (Some(i64::from(status.as_u16())), None, None),
            Ok(status) => {
                let why = format!("the receiver answered {status}");
                (
                    Some(i64::from(status.as_u16())),
                    Some(why.clone()),
                    Some(why),
                )
            }
            Err(SendError { error, without_url }) => (None, Some(error), Some(without_url)),
        };
        let failures = sub.attempts + 1;
        let next_attempt_at = error
            .is_some()
            .then(|| attempted_at + self.jittered(self.config.retry_delay(failures)));
        if let Some(why) = &error {
            tracing::warn!(subscription = %sub.id, event_id = event.id, attempt = failures, error = %why, "webhook delivery failed");
        }
        let attempt = DeliveryAttempt {
            event_id: event.id,
            attempt: failures,
            attempted_at,
            duration_ms: started.elapsed().as_millis() as i64,
            status_code,
            error,
            next_attempt_at,
        };
        (attempt, public_error)
    }

    /// The request: the event as a page shows it, signed over the Unix
    /// second of `at` and the exact body.
    async fn send(
        &self,
        sub: &Subscription,
        event: &StoredEvent,
        at: OffsetDateTime,
    ) -> Result<reqwest::StatusCode, SendError> {
        let view = EventView::from_stored(event).map_err(|e| SendError::local(&e))?;
        let body = serde_json::to_vec(&view).map_err(|e| SendError::local(&e))?;
        let signed = signature::signature(&sub.secret, at.unix_timestamp(), &body);
        let response = self
            .client
            .post(&sub.url)
            .header(reqwest::header::CONTENT_TYPE, "application/json")
            .header(signature::EVENT_ID_HEADER, event.id.to_string())
            .header(
                signature::EVENT_TYPE_HEADER,
                event.event.event_type.as_str(),
            )
            .header(signature::SUBSCRIPTION_HEADER, &sub.id)
            .header(signature::SIGNATURE_HEADER, signed)
            .body(body)
            .send()
            .await
            .map_err(|e| SendError {
                error: error_chain(&e),
                without_url: error_chain(&e.without_url()),
            })?;
        Ok(response.status())
    }

    /// A uniform draw in [d/2, d] ("equal jitter"): instances and
    /// subscriptions retrying after one outage spread out.
    fn jittered(&self, d: std::time::Duration) -> time::Duration {
        let factor = 0.5 + rand::random::<f64>() * 0.5;
        time::Duration::seconds_f64(d.as_secs_f64() * factor)
    }
}

/// Why a request failed: as recorded in the attempt, and without the
/// receiver's URL.
struct SendError {
    error: String,
    without_url: String,
}

impl SendError {
    /// A failure before any request (the event could not be encoded).
    fn local(e: &dyn std::fmt::Display) -> Self {
        SendError {
            error: e.to_string(),
            without_url: e.to_string(),
        }
    }
}

/// An error with its sources ("error sending request: connection refused").
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}
