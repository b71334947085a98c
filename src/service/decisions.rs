//! Stored decisions: one in full, a filtered page, and the walk of the
//! whole hash chain (`operations.md` §6).

use crate::access::Role;
use crate::audit::record::StatusDisplay;
use crate::audit::{
    ChainEntry, GENESIS_HASH, StoredDecision, StoredEntry, VerdictName, verify_links,
};
use crate::ids::{ID_RULE, LABEL_RULE, valid_id, valid_label};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::physics::coefficients::FieldError;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::store::{CoverageCheck, DecisionFilter};
use serde::Serialize;
use std::collections::BTreeMap;
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

/// Roles that read stored decisions.
pub const DECISION_READERS: [Role; 3] = [Role::Auditor, Role::Operator, Role::Dispatcher];

/// Links read per database round trip while verifying.
const VERIFY_PAGE: i64 = 1000;

/// Largest page of the decision list.
pub const MAX_PAGE: i64 = 500;

/// A stored decision with its place in the chain.
#[derive(Debug, Serialize, ToSchema)]
pub struct DecisionView {
    pub seq: i64,
    pub hash: String,
    pub prev_hash: String,
    /// The full record: inputs, data versions, configuration, model and
    /// software version, intermediate values, results, actor, request id.
    #[schema(value_type = Object)]
    pub record: Box<serde_json::value::RawValue>,
}

impl DecisionView {
    /// The view of a stored decision: its stored canonical text, served
    /// byte for byte as the chain hashed it (RFC 8785 writes 70.0 as 70),
    /// once it has been read as a decision record (a stored text the type
    /// would write otherwise is an error, not served). The text is not
    /// parsed a second time: it goes out as it is stored.
    pub fn from_stored(d: &StoredDecision) -> Result<Self, ServiceError> {
        d.read()?;
        Ok(DecisionView {
            seq: d.seq,
            hash: d.hash.clone(),
            prev_hash: d.prev_hash.clone(),
            record: serde_json::value::RawValue::from_string(d.record.clone())
                .map_err(ServiceError::internal)?,
        })
    }
}

/// Which decisions to list, as asked: every given filter must match.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionQuery {
    pub section: Option<SectionId>,
    pub line: Option<LineId>,
    pub radar: Option<RadarId>,
    pub vortex: Option<VortexId>,
    /// STOP, RESTRICT, CONTINUE or RELEASE.
    pub recommendation: Option<String>,
    /// Created at or after.
    pub from: Option<OffsetDateTime>,
    /// Created before.
    pub to: Option<OffsetDateTime>,
    /// Decisions after this chain position (a page's `next_cursor`).
    pub cursor: Option<i64>,
    /// Page size, 1 to [`MAX_PAGE`]; default [`DEFAULT_PAGE`].
    pub limit: Option<i64>,
}

/// Page size when the query names none.
pub const DEFAULT_PAGE: i64 = 100;

impl DecisionQuery {
    /// The store filter, or every invalid field (pointers relative to the
    /// query).
    fn filter(&self) -> Result<DecisionFilter, ServiceError> {
        let mut problems = Vec::new();
        if !(1..=MAX_PAGE).contains(&self.limit()) {
            problems.push(FieldError::new(
                "/limit",
                format!("must be 1 to {MAX_PAGE}"),
            ));
        }
        let recommendation = match self.recommendation.as_deref().map(VerdictName::parse) {
            Some(None) => {
                problems.push(FieldError::new(
                    "/recommendation",
                    "must be STOP, RESTRICT, CONTINUE or RELEASE",
                ));
                None
            }
            Some(name) => name,
            None => None,
        };
        let ids = [
            ("/section", self.section.as_ref().map(|id| id.as_str())),
            ("/line", self.line.as_ref().map(|id| id.as_str())),
        ];
        for (pointer, id) in ids {
            if id.is_some_and(|id| !valid_id(id)) {
                problems.push(FieldError::new(pointer, ID_RULE));
            }
        }
        let labels = [
            ("/radar", self.radar.as_ref().map(|id| id.as_str())),
            ("/vortex", self.vortex.as_ref().map(|id| id.as_str())),
        ];
        for (pointer, label) in labels {
            if label.is_some_and(|label| !valid_label(label)) {
                problems.push(FieldError::new(pointer, LABEL_RULE));
            }
        }
        if !problems.is_empty() {
            return Err(ServiceError::Invalid(problems));
        }
        Ok(DecisionFilter {
            section_id: self.section.clone(),
            line_id: self.line.clone(),
            radar_id: self.radar.clone(),
            vortex_id: self.vortex.clone(),
            recommendation,
            from: self.from,
            to: self.to,
        })
    }

    fn limit(&self) -> i64 {
        self.limit.unwrap_or(DEFAULT_PAGE)
    }
}

/// A page of decisions.
#[derive(Debug, Serialize, ToSchema)]
pub struct DecisionPage {
    pub decisions: Vec<DecisionView>,
    /// Pass as `cursor` for the next page; null on the last page.
    pub next_cursor: Option<i64>,
}

/// Result of walking the whole chain.
#[derive(Debug, Serialize, ToSchema)]
pub struct ChainVerification {
    /// `intact` or `broken`.
    pub status: ChainStatus,
    /// Links checked and found intact.
    pub verified: i64,
    /// Hash of the last intact link (the genesis hash for an empty chain).
    pub last_hash: String,
    /// The first broken link, if any.
    pub first_broken: Option<BrokenLinkView>,
    /// Stored track receipts checked against their chain entries.
    pub receipts_checked: u64,
    /// Stored master-data versions checked against their chain entries.
    pub master_versions_checked: u64,
    /// Stored radar products checked against their chain entries.
    pub radar_products_checked: u64,
    /// Each receipt, master-data version or radar product that differs
    /// from its chain entry or has none (or an entry whose row is gone),
    /// named; the status is then `broken`. At most [`MAX_FAULTS`] are
    /// listed.
    pub coverage_faults: Vec<String>,
}

/// The most coverage faults a verification lists.
pub const MAX_FAULTS: usize = 100;

/// Whether every link of the chain holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ChainStatus {
    Intact,
    Broken,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct BrokenLinkView {
    pub seq: i64,
    pub reason: String,
}

impl Service {
    /// One decision, in full (auditors, operators and dispatchers).
    pub async fn decision(&self, actor: &Actor, id: Uuid) -> Result<DecisionView, ServiceError> {
        actor.require(&DECISION_READERS)?;
        let d = self
            .store
            .decision(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no decision {id}")))?;
        DecisionView::from_stored(&d)
    }

    /// Stored decisions in chain order, filtered (auditors, operators,
    /// dispatchers).
    pub async fn list_decisions(
        &self,
        actor: &Actor,
        query: &DecisionQuery,
    ) -> Result<DecisionPage, ServiceError> {
        actor.require(&DECISION_READERS)?;
        let filter = query.filter()?;
        let limit = query.limit();
        let rows = self
            .store
            .list_decisions(&filter, query.cursor.unwrap_or(0), limit + 1)
            .await?;
        let more = rows.len() as i64 > limit;
        let page: Vec<&StoredDecision> = rows.iter().take(limit as usize).collect();
        let next_cursor = if more {
            page.last().map(|d| d.seq)
        } else {
            None
        };
        Ok(DecisionPage {
            decisions: page
                .into_iter()
                .map(DecisionView::from_stored)
                .collect::<Result<_, _>>()?,
            next_cursor,
        })
    }

    /// Walk the hash chain from the first entry and report the first
    /// broken link, then check every stored receipt and master-data
    /// version against its chain entry (auditors).
    pub async fn verify_chain(&self, actor: &Actor) -> Result<ChainVerification, ServiceError> {
        actor.require(&[Role::Auditor])?;
        let mut last = (0i64, GENESIS_HASH.to_string());
        let mut first_broken = None;
        let mut display_faults = Vec::new();
        loop {
            let page = self.store.entries_after(last.0, VERIFY_PAGE).await?;
            if page.is_empty() {
                break;
            }
            display_faults.extend(self.check_displays(&page).await?);
            if let Err(broken) = verify_links(&mut last, &page) {
                tracing::error!(seq = broken.seq, reason = %broken.reason, "audit chain broken");
                first_broken = Some(BrokenLinkView {
                    seq: broken.seq,
                    reason: broken.reason,
                });
                break;
            }
        }
        let (receipts, masters) = self.check_coverage().await?;
        let products = self.store.check_radar_products().await?;
        let mut coverage_faults = masters.faults;
        coverage_faults.extend(receipts.faults);
        coverage_faults.extend(products.faults);
        coverage_faults.extend(display_faults);
        coverage_faults.truncate(MAX_FAULTS);
        for fault in &coverage_faults {
            tracing::error!(fault = %fault, "stored data differs from the audit chain");
        }
        let intact = first_broken.is_none() && coverage_faults.is_empty();
        Ok(ChainVerification {
            status: if intact {
                ChainStatus::Intact
            } else {
                ChainStatus::Broken
            },
            verified: last.0,
            last_hash: last.1,
            first_broken,
            receipts_checked: receipts.checked,
            master_versions_checked: masters.checked,
            radar_products_checked: products.checked,
            coverage_faults,
        })
    }

    /// The status display rows of a page of chain entries checked against
    /// the entries: one for each recommendation and escalation, carrying
    /// its hash and what its record shows, and none for another entry
    /// (docs/storage.md, "Status reads"); the faults, named.
    async fn check_displays(&self, page: &[StoredEntry]) -> Result<Vec<String>, ServiceError> {
        let (Some(first), Some(last)) = (page.first(), page.last()) else {
            return Ok(Vec::new());
        };
        let stored: BTreeMap<i64, (String, String)> = self
            .store
            .status_displays(first.seq - 1, last.seq)
            .await?
            .into_iter()
            .map(|(seq, hash, display)| (seq, (hash, display)))
            .collect();
        let mut faults = Vec::new();
        for e in page {
            let expected = match e.read() {
                Ok(ChainEntry::Decision(r)) => r.status_display(),
                _ => None,
            };
            let fault = match (expected, stored.get(&e.seq)) {
                (None, None) => continue,
                (Some(x), Some((hash, d)))
                    if *hash == e.hash && StatusDisplay::from_json(d).as_ref() == Some(&x) =>
                {
                    continue;
                }
                (Some(_), None) => "missing",
                (_, Some(_)) => "differs from its chain entry",
            };
            faults.push(format!(
                "status display row of chain entry {}: {fault}",
                e.seq
            ));
        }
        Ok(faults)
    }

    /// Check every receipt (page by page) and every master-data version
    /// against its chain entry.
    async fn check_coverage(&self) -> Result<(CoverageCheck, CoverageCheck), ServiceError> {
        let masters = self.store.check_master_versions().await?;
        let mut receipts = CoverageCheck::default();
        let mut after = None;
        loop {
            let page = self
                .store
                .check_receipts(after.as_ref(), VERIFY_PAGE)
                .await?;
            receipts.checked += page.checked;
            receipts.faults.extend(page.faults);
            if page.last.is_none() || receipts.faults.len() >= MAX_FAULTS {
                break;
            }
            after = page.last;
        }
        Ok((receipts, masters))
    }
}
