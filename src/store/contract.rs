//! The [`Store`] trait: everything the service keeps, whatever the backend.

use crate::audit::entry::TrackEntry;
use crate::audit::{DecisionRecord, StoredEntry};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::store::model::*;
use async_trait::async_trait;
use time::OffsetDateTime;
use uuid::Uuid;

/// Everything the service keeps.
#[async_trait]
pub trait Store:
    crate::store::radar::RadarProducts
    + crate::store::event_store::EventStore
    + crate::store::subscription_store::SubscriptionStore
    + crate::store::risk_runs::RiskRuns
    + Send
    + Sync
    + 'static
{
    /// Which backend this is.
    fn backend(&self) -> Backend;

    /// A round trip to the database.
    async fn ping(&self) -> Result<(), StoreError>;

    /// Commit a small write in its own transaction (this store's row in
    /// `store_heartbeat`): Ok only when the database accepts and commits
    /// writes now. Readiness uses it, since a database can answer reads
    /// while every write fails (a read-only file or server, a full disk).
    async fn write_probe(&self) -> Result<(), StoreError>;

    /// Apply the shipped migrations that are not yet applied, then bring
    /// receipts and master-data versions stored before they were chain
    /// entries under the chain.
    async fn migrate(&self) -> Result<(), StoreError>;

    /// Which migrations are shipped and which applied.
    async fn migration_state(&self) -> Result<MigrationState, StoreError>;

    /// Store a new token record.
    async fn insert_token(&self, token: &TokenRecord) -> Result<(), StoreError>;

    /// The token with this hash, revoked or not.
    async fn token_by_hash(&self, token_hash: &str) -> Result<Option<TokenRecord>, StoreError>;

    /// All tokens, oldest first.
    async fn list_tokens(&self) -> Result<Vec<TokenRecord>, StoreError>;

    /// Revoke a token; false when there is no such unrevoked token.
    async fn revoke_token(&self, id: Uuid, at: OffsetDateTime) -> Result<bool, StoreError>;

    /// Store a new version of a master-data document, atomically with its
    /// precondition check, its chain entry and (for a line) its section
    /// ownership.
    async fn put_master(&self, write: &MasterWrite<'_>) -> Result<MasterPut, StoreError>;

    /// The current version of a document. Every read of a master-data
    /// body checks it against its chain entry ([`StoreError::Integrity`]
    /// when it differs or has none).
    async fn current_master(
        &self,
        kind: MasterKind,
        id: &str,
    ) -> Result<Option<MasterRecord>, StoreError>;

    /// A version of a document by its content hash.
    async fn master_by_hash(
        &self,
        kind: MasterKind,
        id: &str,
        content_hash: &str,
    ) -> Result<Option<MasterRecord>, StoreError>;

    /// The current version of every document of a kind, by id.
    async fn list_current_master(&self, kind: MasterKind) -> Result<Vec<MasterRecord>, StoreError>;

    /// The current version of every document of every kind, without the
    /// bodies, sorted by kind, then id: one small query, to tell whether a
    /// network parsed earlier is still the current master data.
    async fn current_master_versions(&self) -> Result<Vec<MasterVersion>, StoreError>;

    /// The line that owns a section now.
    async fn section_line(&self, section_id: &SectionId) -> Result<Option<LineId>, StoreError>;

    /// Append decision records to the audit chain, in order, and (for a
    /// track) its receipt and its track entry after them, in one
    /// transaction serialised against every other append. All or nothing.
    /// The stored decisions (not the track entry).
    async fn append_decisions(
        &self,
        records: &[DecisionRecord],
        track: Option<(&TrackReceipt, &TrackEntry)>,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Append lost-vortex decisions, each keyed by its subject's (radar,
    /// vortex, observation time, section): in one transaction serialised
    /// against every other append, the records whose key is stored already
    /// are skipped and the others appended with their keys (idempotent
    /// across instances). The appended ones, in order.
    async fn append_lost_decisions(
        &self,
        records: &[DecisionRecord],
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Vortices whose newest scan was observed before `seen_before` and
    /// that have a recommendation or escalation of that scan, not
    /// released, whose window ends after `at` or never; by radar, vortex.
    async fn unseen_vortices(
        &self,
        seen_before: OffsetDateTime,
        at: OffsetDateTime,
    ) -> Result<Vec<UnseenVortex>, StoreError>;

    /// Every decision about one scan (its recommendations, escalations,
    /// lost-vortex decisions and their releases), in chain order.
    async fn scan_decisions(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// The stored receipt of a track identity, checked against its chain
    /// entry ([`StoreError::Integrity`] when it differs or has none).
    async fn track_receipt(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Option<TrackReceipt>, StoreError>;

    /// Check up to `limit` stored receipts after `after` (in identity
    /// order) against their track entries.
    async fn check_receipts(
        &self,
        after: Option<&ReceiptKey>,
        limit: i64,
    ) -> Result<CoverageCheck, StoreError>;

    /// Check every stored master-data version against its chain entry, and
    /// every master-data entry against its stored version.
    async fn check_master_versions(&self) -> Result<CoverageCheck, StoreError>;

    /// A decision by id (None for an id of another kind of entry).
    async fn decision(&self, id: Uuid) -> Result<Option<crate::audit::StoredDecision>, StoreError>;

    /// Up to `limit` chain entries of every kind with seq > `after`, in
    /// chain order.
    async fn entries_after(&self, after: i64, limit: i64) -> Result<Vec<StoredEntry>, StoreError>;

    /// The `(seq, hash)` of every chain entry with `after` < seq ≤ `up_to`,
    /// in chain order: the hash column only, for the Merkle tree of the
    /// chain ([`crate::audit::merkle`]).
    async fn chain_hashes(&self, after: i64, up_to: i64) -> Result<Vec<(i64, String)>, StoreError>;

    /// The newest observation time among a vortex's track entries, observed at or
    /// before `observed_by` and received at or before `received_by` (None:
    /// no bound).
    async fn newest_scan(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_by: Option<OffsetDateTime>,
        received_by: Option<OffsetDateTime>,
    ) -> Result<Option<OffsetDateTime>, StoreError>;

    /// Recommendations and escalations for a section whose window covers `at`
    /// (window_start ≤ at < window_end, or no window_end: a lost vortex's),
    /// in chain order.
    async fn section_decisions_covering(
        &self,
        section_id: &SectionId,
        at: OffsetDateTime,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// The recommendations and escalations of any of `sections` whose
    /// window has not ended by `from` (started or not: they decide the
    /// status at any time from `from` on), each with the first newer and
    /// the newest track entry of its vortex, its first release, the first
    /// release of the decision it amends (an escalation) and its status
    /// display row: in one statement over the chain's indexed columns, in
    /// chain order (docs/storage.md, "Status reads").
    async fn status_rows(
        &self,
        sections: &[SectionId],
        from: OffsetDateTime,
    ) -> Result<Vec<StatusRow>, StoreError>;

    /// The seq of the chain's newest entry (0 for an empty chain): every
    /// append of a track, decision, escalation or release changes it.
    async fn chain_head(&self) -> Result<i64, StoreError>;

    /// The `status_display` rows `(seq, hash, display)` with `after` < seq
    /// ≤ `up_to`, in seq order (chain verification checks them).
    async fn status_displays(
        &self,
        after: i64,
        up_to: i64,
    ) -> Result<Vec<(i64, String, String)>, StoreError>;

    /// The release of a decision, if any.
    async fn release_of(
        &self,
        decision_id: Uuid,
    ) -> Result<Option<crate::audit::StoredDecision>, StoreError>;

    /// The releases of any of `decision_ids`, in chain order (so the first
    /// for a decision is what [`Store::release_of`] returns).
    async fn releases_of(
        &self,
        decision_ids: &[Uuid],
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Up to `limit` decisions matching `filter` with seq > `after`, in chain order.
    async fn list_decisions(
        &self,
        filter: &DecisionFilter,
        after: i64,
        limit: i64,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Insert a newly registered dynamic check (an id stored already is an
    /// error: a check is never replaced).
    async fn insert_dynamic_check(&self, row: &DynamicCheckRow) -> Result<(), StoreError>;

    /// Store `row`'s state, update time and report (not its lease) only if the
    /// stored check is still in state `from` (compare-and-set; `from` must
    /// be allowed to become `row.state`, [`DynamicCheckState::may_become`]):
    /// whether it was stored. False, with nothing written, when the check
    /// was ended meanwhile (marked failed as interrupted by an instance).
    /// `event` (the step's `dynamic_check.*` event), when given, is
    /// appended in the same transaction, so only with the stored step.
    async fn advance_dynamic_check(
        &self,
        row: &DynamicCheckRow,
        from: DynamicCheckState,
        event: Option<&crate::store::event_model::NewEvent>,
    ) -> Result<bool, StoreError>;

    /// Set the lease of a check still queued or running to `until`:
    /// whether it still is (false: ended, the lease is not renewed).
    async fn renew_dynamic_check_lease(
        &self,
        id: Uuid,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError>;

    /// A dynamic check by id.
    async fn dynamic_check(&self, id: Uuid) -> Result<Option<DynamicCheckRow>, StoreError>;

    /// The newest dynamic check registered for the track of `radar_id`,
    /// `vortex_id` observed at `observed_at` (index `dynamic_checks_by_track`).
    async fn dynamic_check_of_track(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Option<DynamicCheckRow>, StoreError>;

    /// Dynamic checks still queued or running whose deadline is before
    /// `deadline_before` or whose lease ran out before `lease_before`
    /// (abandoned, e.g. by an instance that stopped).
    async fn overdue_dynamic_checks(
        &self,
        deadline_before: OffsetDateTime,
        lease_before: OffsetDateTime,
    ) -> Result<Vec<DynamicCheckRow>, StoreError>;

    /// Store `row`'s state, update time and report only if the stored
    /// check is still queued or running and unchanged (update time and
    /// lease) since it was read as `seen`: whether this caller claimed it
    /// (of instances racing, one does; a runner still renewing its lease
    /// or storing progress wins over the claim). `event` (the check's
    /// `dynamic_check.finished`), when given, is appended in the same
    /// transaction, so only by the caller whose claim is stored: once.
    async fn claim_dynamic_check(
        &self,
        row: &DynamicCheckRow,
        seen: &DynamicCheckRow,
        event: Option<&crate::store::event_model::NewEvent>,
    ) -> Result<bool, StoreError>;

    /// Append the escalation `record` found by check `check_id`, in one
    /// transaction serialised against every other append with a
    /// compare-and-set that the check is still queued or running (which
    /// also sets its update time to `at`, so that a claim that read it
    /// before fails). None, and nothing written, when the check has ended:
    /// a late result of a check marked failed is refused.
    async fn append_escalation(
        &self,
        record: &crate::audit::DecisionRecord,
        check_id: Uuid,
        at: OffsetDateTime,
    ) -> Result<Option<crate::audit::StoredDecision>, StoreError>;

    /// Close the pool; later calls fail as unavailable.
    async fn close(&self);
}
