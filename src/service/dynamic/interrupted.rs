//! Dynamic checks interrupted by a stopped instance (issue 13,
//! "Fail-safe"). A check was abandoned — its instance was killed or lost
//! its database — when it is still queued or running and either its lease
//! ran out (the instance holding it renews it every third of
//! `dynamic_lease_s`, [`super::lease`]) or it is [`INTERRUPTED_GRACE_S`]
//! past its deadline (registration + `dynamic_budget_s`, by which its
//! runner ends it; this also ends a check stored before leases, and a
//! runner that renews its lease but makes no progress). Any instance (each
//! runs this in its periodic watch, the first pass at start) marks it
//! `failed` with the reason "failed: interrupted …" in its report, keeping
//! what it had checked and listing the sections it had not reached: their
//! quasi-static decisions stand without the dynamic check. The claim is a
//! conditional update in the database (still live, unchanged since read),
//! so of instances racing one writes, and a runner still storing progress
//! or renewing its lease wins over it; once claimed, "failed" is final and
//! a late runner's results are refused by the store. The claim appends the
//! check's `dynamic_check.finished` event (state `failed`, the reason in
//! `error`, the shape the runner's end has) in its own transaction: the
//! instance whose claim is stored writes it, once.
//!
//! Such a check is not resumed: its job (the network and the assessment it
//! ran against) lived in the stopped instance's memory, and re-running it
//! would repeat escalations already stored.

use crate::audit::record_time;
use crate::service::app::Service;
use crate::service::dynamic::{DynamicReport, counts, report_json};
use crate::service::dynamic_events::step_event;
use crate::service::error::ServiceError;
use crate::store::{DynamicCheckRow, DynamicCheckState};
use time::{Duration, OffsetDateTime};
use uuid::Uuid;

/// How long past its deadline a check must still be unfinished to count
/// as interrupted, s (its own runner stops at the deadline; this leaves it
/// time to store its last state).
pub const INTERRUPTED_GRACE_S: i64 = 60;

impl Service {
    /// Mark every check interrupted by `now` failed; the ones this call
    /// claimed.
    pub async fn fail_interrupted_checks(
        &self,
        now: OffsetDateTime,
    ) -> Result<Vec<Uuid>, ServiceError> {
        let store = self.store.as_ref();
        let before = now - Duration::seconds(INTERRUPTED_GRACE_S);
        let mut claimed = Vec::new();
        for seen in store.overdue_dynamic_checks(before, now).await? {
            let mut report: DynamicReport =
                serde_json::from_str(&seen.report).map_err(ServiceError::internal)?;
            report.error = Some(format!(
                "failed: interrupted: still {} {} (the instance running it stopped); the quasi-static \
                 decisions of the {} unchecked sections stand without the dynamic check",
                seen.state.as_str(),
                why_abandoned(&seen, before),
                report.unchecked.len()
            ));
            let row = DynamicCheckRow {
                state: DynamicCheckState::Failed,
                updated_at: now,
                report: report_json(&report),
                ..seen.clone()
            };
            // Its end, as the runner would have written it: in the claim's
            // transaction, so only by the instance whose claim is stored.
            let finished = step_event(&row, counts(&report));
            if store
                .claim_dynamic_check(&row, &seen, Some(&finished))
                .await?
            {
                tracing::warn!(check = %row.id, radar = %row.radar_id, vortex = %row.vortex_id,
                    unchecked = report.unchecked.len(), "dynamic check interrupted: marked failed");
                claimed.push(row.id);
            }
        }
        Ok(claimed)
    }
}

/// Why `row` (overdue by the deadline `before` or by its lease) counts as
/// abandoned.
fn why_abandoned(row: &DynamicCheckRow, before: OffsetDateTime) -> String {
    match row.lease_until {
        Some(lease) if row.deadline >= before => format!(
            "after its lease ran out at {} (no instance renewed it)",
            record_time(lease)
        ),
        _ => format!(
            "{INTERRUPTED_GRACE_S} s after its deadline {}",
            record_time(row.deadline)
        ),
    }
}
