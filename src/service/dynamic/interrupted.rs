//! Dynamic checks interrupted by a stopped instance (issue 13,
//! "Fail-safe"): a check is registered with a deadline (registration +
//! `dynamic_budget_s`) and its runner ends it by then, so a check still
//! queued or running [`INTERRUPTED_GRACE_S`] after its deadline was
//! abandoned — its instance was killed or lost its database. Any instance
//! (each runs this in its periodic watch, the first pass at start) marks it
//! `failed` with the reason "failed: interrupted …" in its report, keeping
//! what it had checked and listing the sections it had not reached: their
//! quasi-static decisions stand without the dynamic check. The claim is a
//! conditional update in the database, so of instances racing, one writes.
//!
//! Such a check is not resumed: its job (the network and the assessment it
//! ran against) lived in the stopped instance's memory, and re-running it
//! would repeat escalations already stored.

use crate::audit::record_time;
use crate::service::app::Service;
use crate::service::dynamic::{DynamicReport, report_json};
use crate::service::error::ServiceError;
use crate::store::DynamicCheckState;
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
        for mut row in store.overdue_dynamic_checks(before).await? {
            let mut report: DynamicReport =
                serde_json::from_str(&row.report).map_err(ServiceError::internal)?;
            report.error = Some(format!(
                "failed: interrupted: still {} {INTERRUPTED_GRACE_S} s after its deadline {} \
                 (the instance running it stopped); the quasi-static decisions of the {} unchecked \
                 sections stand without the dynamic check",
                row.state.as_str(),
                record_time(row.deadline),
                report.unchecked.len()
            ));
            let seen = row.updated_at;
            row.state = DynamicCheckState::Failed;
            row.updated_at = now;
            row.report = report_json(&report);
            if store.claim_dynamic_check(&row, seen).await? {
                tracing::warn!(check = %row.id, radar = %row.radar_id, vortex = %row.vortex_id,
                    "dynamic check interrupted: marked failed");
                claimed.push(row.id);
            }
        }
        Ok(claimed)
    }
}
