//! A dispatcher ends a decision early, with a reason (`operations.md` §4).
//! The release is itself a decision in the audit chain.

use crate::access::Role;
use crate::audit::DecisionKind;
use crate::audit::record::DecisionRecord;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::decisions::DecisionView;
use crate::service::error::ServiceError;
use crate::store::now_utc_millis;
use uuid::Uuid;

/// Longest release reason, in characters.
pub const MAX_REASON_CHARS: usize = 1000;

impl Service {
    /// Release decision `id` (dispatchers). The reason is trimmed and must
    /// be 1 to [`MAX_REASON_CHARS`] characters (pointer `/reason`).
    pub async fn release(
        &self,
        actor: &Actor,
        id: Uuid,
        reason: &str,
    ) -> Result<DecisionView, ServiceError> {
        actor.require(&[Role::Dispatcher])?;
        // The length is of the text as sent (what the contract's `maxLength`
        // counts); the reason is kept without its surrounding white space.
        let too_long = reason.chars().count() > MAX_REASON_CHARS;
        let reason = reason.trim();
        if reason.is_empty() || too_long {
            return Err(ServiceError::invalid(
                "/reason",
                format!("must be 1 to {MAX_REASON_CHARS} characters"),
            ));
        }
        let target = self
            .store
            .decision(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no decision {id}")))?;
        if target.index.kind == DecisionKind::Release {
            return Err(ServiceError::Conflict(
                "a release cannot be released".into(),
            ));
        }
        if let Some(r) = self.store.release_of(id).await? {
            return Err(ServiceError::Conflict(format!(
                "decision {id} was already released by {}",
                r.index.id
            )));
        }
        let record = DecisionRecord::release(
            Uuid::new_v4(),
            &target.read()?,
            &target.hash,
            reason,
            actor.author(),
            actor.request_id.as_deref(),
            now_utc_millis(),
        );
        let stored = self.store.append_decisions(&[record], None).await?;
        tracing::info!(released = %id, by = %actor.token_id, "decision released");
        DecisionView::from_stored(&stored[0])
    }
}
