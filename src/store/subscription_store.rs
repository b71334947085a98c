//! The [`SubscriptionStore`] trait: webhook subscriptions, their cursors,
//! leases and delivery attempts (issue 16), a part of every
//! [`crate::store::Store`]. Work on a subscription is shared between
//! instances through its lease: an instance claims it (when due and no
//! other instance's lease holds), delivers in event-id order, and records
//! each attempt only while it still holds the lease.

use crate::store::event_model::NewEvent;
use crate::store::model::StoreError;
use crate::store::subscription_model::{DeliveryAttempt, Lease, Subscription, SubscriptionWrite};
use async_trait::async_trait;
use time::OffsetDateTime;

/// Webhook subscriptions.
#[async_trait]
pub trait SubscriptionStore: Send + Sync {
    /// Create the subscription (its cursor at the newest event id, read in
    /// the same transaction) or change its URL and filters (keeping its
    /// secret, cursor and retry state); true when created.
    async fn put_subscription(&self, write: &SubscriptionWrite) -> Result<bool, StoreError>;

    /// Every subscription, by id.
    async fn subscriptions(&self) -> Result<Vec<Subscription>, StoreError>;

    /// One subscription.
    async fn subscription(&self, id: &str) -> Result<Option<Subscription>, StoreError>;

    /// Delete a subscription and its attempts; false when there is none.
    async fn delete_subscription(&self, id: &str) -> Result<bool, StoreError>;

    /// Replace a subscription's secret; false when there is none.
    async fn rotate_secret(&self, id: &str, secret: &str) -> Result<bool, StoreError>;

    /// Claim the subscriptions due at `now` whose lease is free or expired,
    /// for `lease`; atomically, so of instances racing one gets each.
    async fn claim_due(
        &self,
        now: OffsetDateTime,
        lease: Lease,
    ) -> Result<Vec<Subscription>, StoreError>;

    /// Record an attempt under `lease`: a delivered one moves the cursor to
    /// its event and extends the lease to `lease.until`; a failed one
    /// counts the failure, sets the next attempt's time and frees the
    /// lease. False, and nothing written, when the lease is no longer held
    /// (expired and claimed by another instance, or the subscription
    /// deleted).
    ///
    /// `health`, when given, is the subscription's health event: with a
    /// failed attempt its `subscription.failing` (the caller found that
    /// deliveries have failed for the configured age), appended only if
    /// this attempt marks the subscription failing (not marked yet); with
    /// a delivered one its `subscription.recovered`, appended only if this
    /// attempt clears the mark. In the attempt's transaction, so once per
    /// failing spell.
    async fn record_attempt(
        &self,
        id: &str,
        lease: Lease,
        attempt: &DeliveryAttempt,
        health: Option<&NewEvent>,
    ) -> Result<bool, StoreError>;

    /// Move the cursor to `through` under `lease` without an attempt (no
    /// event up to it passes the filter); false when the lease is not held.
    /// Clears the failing mark; `recovered` (the subscription's
    /// `subscription.recovered`), when given, is appended in the same
    /// transaction if it was marked.
    async fn advance_cursor(
        &self,
        id: &str,
        lease: Lease,
        through: i64,
        recovered: Option<&NewEvent>,
    ) -> Result<bool, StoreError>;

    /// Free the lease (the instance has delivered everything due).
    async fn release_lease(&self, id: &str, owner: uuid::Uuid) -> Result<(), StoreError>;

    /// Up to `limit` attempts of a subscription, newest first.
    async fn delivery_attempts(
        &self,
        id: &str,
        limit: i64,
    ) -> Result<Vec<DeliveryAttempt>, StoreError>;
}
