//! The scheduler of `section.status_changed` events (issue 16): a
//! section's status changes without any request when a window opens or
//! closes, and with one when a decision, an escalation, a newer scan or a
//! release is stored. Each pass computes, at its time, the status of every
//! section that may change ([`crate::store::EventStore::status_candidates`])
//! and reports it; the store appends an event only where it differs from
//! the status last reported, under the append lock and only for a report
//! computed from at least as much of the chain for a time at least as
//! late, so that of several instances each change is reported once
//! (`docs/events.md`). The first pass at start-up catches up: it reports
//! the current status of every section that changed while no instance ran.

use crate::ids::SectionId;
use crate::ops::status::SectionStatus;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::status::{When, current_statuses};
use crate::store::{ReportedStatus, StatusReport, now_utc_millis};
use std::time::Duration;
use time::OffsetDateTime;

impl Service {
    /// One pass at `now`: the number of `section.status_changed` events
    /// this pass appended.
    pub async fn report_status_changes(&self, now: OffsetDateTime) -> Result<usize, ServiceError> {
        let (chain_seq, sections) = self.store.status_candidates(now).await?;
        let mut appended = 0;
        for section_id in sections {
            let Some(status) = self.status_now(&section_id, now).await? else {
                continue;
            };
            let governing_from = match &status.governing {
                Some(g) => self
                    .store
                    .decision(g.decision_id)
                    .await?
                    .map(|d| d.index.created_at.max(g.window_start)),
                None => None,
            };
            let report = StatusReport {
                section_id,
                line_id: status.line_id.clone(),
                status: reported(&status),
                chain_seq,
                computed_at: now,
                governing_from,
                recorded_at: now_utc_millis(),
            };
            if self.store.report_status(&report).await?.is_some() {
                appended += 1;
            }
        }
        Ok(appended)
    }

    /// A section's status at `now` with everything stored; None for a
    /// section no line owns now.
    async fn status_now(
        &self,
        section_id: &SectionId,
        now: OffsetDateTime,
    ) -> Result<Option<SectionStatus>, ServiceError> {
        let Some(line_id) = self.store.section_line(section_id).await? else {
            return Ok(None);
        };
        let one = std::slice::from_ref(section_id);
        let fast = current_statuses(
            self.store.as_ref(),
            one,
            &line_id,
            now,
            self.config.stale_after_s,
        )
        .await?;
        match fast.and_then(|mut v| v.pop()) {
            Some(status) => Ok(Some(status)),
            None => self
                .status_of(
                    section_id,
                    &line_id,
                    When {
                        at: now,
                        as_of: None,
                    },
                )
                .await
                .map(Some),
        }
    }
}

/// What a `section.status_changed` event reports of a status.
fn reported(status: &SectionStatus) -> ReportedStatus {
    ReportedStatus {
        recommendation: status.recommendation,
        speed_kmh: status.speed_kmh,
        governing_decision_id: status.governing.as_ref().map(|g| g.decision_id),
    }
}

/// Start the scheduler on this instance: a pass at once (the catch-up),
/// then one every `tick` and one whenever events may have been appended
/// (a new decision or release changes a status at once). Abort the handle
/// to stop it.
pub fn spawn_status_scheduler(service: Service, tick: Duration) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        tracing::info!(
            tick_ms = tick.as_millis() as u64,
            "status event scheduler started"
        );
        let mut wakeups = service.store.event_wakeups();
        loop {
            wakeups.borrow_and_update();
            match service.report_status_changes(now_utc_millis()).await {
                Ok(0) => {}
                Ok(n) => tracing::info!(events = n, "section status changes reported"),
                Err(e) => {
                    tracing::error!(error = %e, "status event pass failed; retrying next tick")
                }
            }
            let _ = tokio::time::timeout(tick, wakeups.changed()).await;
        }
    })
}
