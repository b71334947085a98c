//! Appending an escalation to the decision chain, linked to the decision
//! it amends.

use crate::audit::record::DecisionRecord;
use crate::ops::dynamic::SectionCheck;
use crate::service::app::Service;
use crate::service::dynamic::{EscalationRef, StoredSection};
use crate::store::{StoreError, now_utc_millis};
use uuid::Uuid;

/// Appends tried before the escalation is given up (the chain serialises
/// writers; a busy moment passes).
const APPEND_ATTEMPTS: u64 = 3;

impl Service {
    /// Append the escalation of `original` by check `check_id` if the check
    /// is still live (None, nothing stored: it was ended meanwhile),
    /// retried [`APPEND_ATTEMPTS`] times.
    pub(super) async fn append_escalation(
        &self,
        check_id: Uuid,
        original: &StoredSection,
        check: &SectionCheck,
    ) -> Result<Option<EscalationRef>, StoreError> {
        let id = Uuid::new_v4();
        let record = DecisionRecord::escalation(
            id,
            &original.record,
            &original.hash,
            check_id,
            check,
            now_utc_millis(),
        )
        .ok_or_else(|| {
            StoreError::Internal(format!(
                "decision {} is not a recommendation: it cannot be escalated",
                original.record.id
            ))
        })?;
        let mut attempt = 1;
        loop {
            match self
                .store
                .append_escalation(&record, check_id, now_utc_millis())
                .await
            {
                Ok(Some(_)) => break,
                Ok(None) => return Ok(None),
                Err(e) if attempt < APPEND_ATTEMPTS => {
                    tracing::warn!(error = %e, attempt, "retrying the escalation append");
                    tokio::time::sleep(std::time::Duration::from_millis(200 * attempt)).await;
                    attempt += 1;
                }
                Err(e) => return Err(e),
            }
        }
        Ok(Some(EscalationRef::new(
            &check.section_id,
            id,
            original.record.id,
            check.recommendation,
        )))
    }
}
