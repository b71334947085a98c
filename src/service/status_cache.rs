//! The status facts of recently read lines, kept while they are provably
//! current (issue 20).
//!
//! A line status with everything stored is decided from
//! [`StatusFacts`]: rows of the audit chain and of `status_display`, both
//! append-only and written in the transaction that appends each entry.
//! While the chain's newest entry (its head, one indexed read) is the one
//! seen when the facts were read, nothing they hold can have changed, and
//! they decide the status at any time from their read time on exactly as a
//! fresh read would ([`crate::service::current_status`]). Each request
//! reads the head first; a different head (a track, decision, escalation
//! or release stored by any instance) or an earlier `at` reads the facts
//! again. The cache is a copy: the database decides currency, so several
//! instances on one PostgreSQL answer alike. What is not in the chain is
//! read on every request: the line's sections (the network cache, checked
//! against the current master-data versions) and the dynamic checks.

use crate::ids::{LineId, SectionId};
use crate::service::current_status::StatusFacts;
use crate::service::error::ServiceError;
use crate::store::Store;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
use time::OffsetDateTime;

/// Lines whose facts are kept (a network has tens of lines; past this the
/// cache starts over).
const LINES_KEPT: usize = 256;

/// The facts of one line, read when the chain's head was `head`.
struct Kept {
    head: i64,
    sections: Vec<SectionId>,
    facts: Arc<StatusFacts>,
}

/// Status facts per line, each valid for its chain head.
#[derive(Default)]
pub struct StatusCache {
    lines: Mutex<HashMap<LineId, Kept>>,
}

impl StatusCache {
    /// The facts of `sections` (the current sections of `line_id`) that
    /// decide the status at `at`: the kept ones when they were read at the
    /// current chain head for these sections from no later than `at`, else
    /// read now (from `at`, or from now when `at` is later, so that reads
    /// at now and in the future share them). None when a row cannot be
    /// vouched for (the caller computes the reference).
    pub async fn facts(
        &self,
        store: &dyn Store,
        line_id: &LineId,
        sections: &[SectionId],
        at: OffsetDateTime,
    ) -> Result<Option<Arc<StatusFacts>>, ServiceError> {
        let head = store.chain_head().await?;
        if let Some(kept) = self.kept(line_id, sections, head, at) {
            return Ok(Some(kept));
        }
        let from = at.min(crate::store::now_utc_millis());
        let Some(facts) = StatusFacts::read(store, sections, from).await? else {
            return Ok(None);
        };
        let facts = Arc::new(facts);
        let mut lines = self.lines.lock().unwrap_or_else(PoisonError::into_inner);
        if lines.len() >= LINES_KEPT && !lines.contains_key(line_id) {
            lines.clear();
        }
        let kept = Kept {
            head,
            sections: sections.to_vec(),
            facts: facts.clone(),
        };
        lines.insert(line_id.clone(), kept);
        Ok(Some(facts))
    }

    fn kept(
        &self,
        line_id: &LineId,
        sections: &[SectionId],
        head: i64,
        at: OffsetDateTime,
    ) -> Option<Arc<StatusFacts>> {
        let lines = self.lines.lock().unwrap_or_else(PoisonError::into_inner);
        lines
            .get(line_id)
            .filter(|k| k.head == head && k.sections == sections && k.facts.from() <= at)
            .map(|k| k.facts.clone())
    }
}
