//! The SQL of [`crate::store::subscription_store::SubscriptionStore`], one text for both
//! backends (`$N` placeholders, which SQLite reads as numbered ones too),
//! and the decoding of a subscription row from either.

use crate::ids::{LineId, SectionId};
use crate::store::event_model::{EventFilter, EventType};
use crate::store::model::StoreError;
use crate::store::subscription_model::{DeliveryAttempt, Subscription, from_unix_ms};

/// Create: `$1` id, `$2` url, `$3` line, `$4` section, `$5` types (JSON),
/// `$6` secret, `$7` now (ms); the cursor at the newest event.
pub const INSERT: &str = "INSERT INTO webhook_subscriptions \
     (id, url, line_id, section_id, types, secret, delivered_through, created_at_ms, next_attempt_ms) \
     VALUES ($1, $2, $3, $4, $5, $6, (SELECT COALESCE(MAX(id), 0) FROM events), $7, $7) \
     ON CONFLICT (id) DO NOTHING";

/// Change URL and filters: the same binds as [`INSERT`] but the secret.
pub const UPDATE: &str = "UPDATE webhook_subscriptions SET url = $2, line_id = $3, section_id = $4, \
     types = $5, next_attempt_ms = $6 WHERE id = $1";

pub const SELECT_ALL: &str = "SELECT * FROM webhook_subscriptions ORDER BY id";

pub const SELECT_ONE: &str = "SELECT * FROM webhook_subscriptions WHERE id = $1";

pub const DELETE: &str = "DELETE FROM webhook_subscriptions WHERE id = $1";

pub const ROTATE: &str = "UPDATE webhook_subscriptions SET secret = $2 WHERE id = $1";

/// Claim: `$1` now (ms), `$2` owner, `$3` lease end (ms); only
/// subscriptions with events after their cursor.
pub const CLAIM: &str = "UPDATE webhook_subscriptions SET lease_owner = $2, lease_until_ms = $3 \
     WHERE next_attempt_ms <= $1 AND (lease_owner IS NULL OR lease_until_ms <= $1) \
     AND delivered_through < (SELECT COALESCE(MAX(id), 0) FROM events) RETURNING *";

/// A delivered attempt under the lease: `$1` id, `$2` owner, `$3` event
/// id, `$4` now (ms), `$5` lease end (ms). No longer failing.
pub const DELIVERED: &str = "UPDATE webhook_subscriptions SET delivered_through = $3, attempts = 0, \
     failing_since_ms = NULL, failing_marked_ms = NULL, next_attempt_ms = $4, lease_until_ms = $5 \
     WHERE id = $1 AND lease_owner = $2 AND delivered_through < $3";

/// Mark failing, once: `$1` id, `$2` now (ms); only a subscription not
/// marked yet (run after [`FAILED`] in its transaction, which checked the
/// lease). The caller appends `subscription.failing` when it changed a row.
pub const MARK_FAILING: &str = "UPDATE webhook_subscriptions SET failing_marked_ms = $2 \
     WHERE id = $1 AND failing_marked_ms IS NULL AND failing_since_ms IS NOT NULL";

/// Clear the failing mark under the lease: `$1` id, `$2` owner; only a
/// subscription marked failing (run before [`DELIVERED`] in its
/// transaction; the caller appends `subscription.recovered` when it
/// changed a row).
pub const CLEAR_FAILING: &str = "UPDATE webhook_subscriptions SET failing_marked_ms = NULL \
     WHERE id = $1 AND lease_owner = $2 AND failing_marked_ms IS NOT NULL";

/// A failed attempt under the lease: `$1` id, `$2` owner, `$3` attempt
/// time (ms), `$4` next attempt (ms); the lease is freed.
pub const FAILED: &str = "UPDATE webhook_subscriptions SET attempts = attempts + 1, \
     failing_since_ms = COALESCE(failing_since_ms, $3), next_attempt_ms = $4, \
     lease_owner = NULL, lease_until_ms = NULL WHERE id = $1 AND lease_owner = $2";

pub const RELEASE: &str = "UPDATE webhook_subscriptions SET lease_owner = NULL, lease_until_ms = NULL \
     WHERE id = $1 AND lease_owner = $2";

/// An attempt: `$1` subscription, `$2` event, `$3` attempt, `$4` time
/// (ms), `$5` duration (ms), `$6` status, `$7` error, `$8` next attempt (ms).
pub const INSERT_ATTEMPT: &str = "INSERT INTO webhook_deliveries (subscription_id, event_id, attempt, \
     attempted_at_ms, duration_ms, status_code, error, next_attempt_ms) \
     VALUES ($1, $2, $3, $4, $5, $6, $7, $8)";

pub const SELECT_ATTEMPTS: &str = "SELECT * FROM webhook_deliveries WHERE subscription_id = $1 \
     ORDER BY id DESC LIMIT $2";

/// The stored form of a filter's types: a JSON array of names.
pub fn types_json(filter: &EventFilter) -> String {
    let names: Vec<&str> = filter.types.iter().map(|t| t.as_str()).collect();
    serde_json::Value::from(names).to_string()
}

/// A subscription from a row of either backend.
pub fn subscription_from_row<R>(row: &R) -> Result<Subscription, StoreError>
where
    R: sqlx::Row,
    for<'r> &'r str: sqlx::ColumnIndex<R>,
    for<'r> i64: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
    for<'r> String: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
{
    let names: Vec<String> = serde_json::from_str(&row.try_get::<String, _>("types")?)
        .map_err(|e| StoreError::Internal(format!("stored subscription types: {e}")))?;
    let types = names
        .iter()
        .map(|n| {
            EventType::parse(n)
                .ok_or_else(|| StoreError::Internal(format!("stored event type `{n}`")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Subscription {
        id: row.try_get("id")?,
        url: row.try_get("url")?,
        filter: EventFilter {
            line_id: row
                .try_get::<Option<String>, _>("line_id")?
                .map(LineId::from),
            section_id: row
                .try_get::<Option<String>, _>("section_id")?
                .map(SectionId::from),
            types,
        },
        secret: row.try_get("secret")?,
        delivered_through: row.try_get("delivered_through")?,
        created_at: from_unix_ms(row.try_get("created_at_ms")?),
        attempts: row.try_get("attempts")?,
        failing_since: row
            .try_get::<Option<i64>, _>("failing_since_ms")?
            .map(from_unix_ms),
        marked_failing_at: row
            .try_get::<Option<i64>, _>("failing_marked_ms")?
            .map(from_unix_ms),
        next_attempt_at: from_unix_ms(row.try_get("next_attempt_ms")?),
    })
}

/// An attempt from a row of either backend.
pub fn attempt_from_row<R>(row: &R) -> Result<DeliveryAttempt, StoreError>
where
    R: sqlx::Row,
    for<'r> &'r str: sqlx::ColumnIndex<R>,
    for<'r> i64: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
    for<'r> String: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
{
    Ok(DeliveryAttempt {
        event_id: row.try_get("event_id")?,
        attempt: row.try_get("attempt")?,
        attempted_at: from_unix_ms(row.try_get("attempted_at_ms")?),
        duration_ms: row.try_get("duration_ms")?,
        status_code: row.try_get("status_code")?,
        error: row.try_get("error")?,
        next_attempt_at: row
            .try_get::<Option<i64>, _>("next_attempt_ms")?
            .map(from_unix_ms),
    })
}

/// `impl SubscriptionStore` for a backend's store type, which has a
/// `pool`, a `write_tx()` (on SQLite `BEGIN IMMEDIATE`), an `event_tx()`
/// (a write transaction holding the lock event appends take: on SQLite
/// the same, on PostgreSQL with the chain's lock), `append_events_on(tx,
/// events)` and `events_appended()` (the wake-up after the commit): the
/// statements above are the same on both backends, so is the code running
/// them.
macro_rules! subscription_store_impl {
    ($store:ty) => {
        #[async_trait::async_trait]
        impl crate::store::subscription_store::SubscriptionStore for $store {
            async fn put_subscription(
                &self,
                w: &crate::store::subscription_model::SubscriptionWrite,
            ) -> Result<bool, crate::store::model::StoreError> {
                use crate::store::subscription_sql as sql;
                let now = crate::store::subscription_model::unix_ms(w.now);
                let (line, section) = (
                    w.filter.line_id.as_ref().map(|l| l.as_str()),
                    w.filter.section_id.as_ref().map(|s| s.as_str()),
                );
                let types = sql::types_json(&w.filter);
                let mut tx = self.write_tx().await?;
                let created = sqlx::query(sql::INSERT)
                    .bind(&w.id)
                    .bind(&w.url)
                    .bind(line)
                    .bind(section)
                    .bind(&types)
                    .bind(&w.secret)
                    .bind(now)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected()
                    == 1;
                if !created {
                    sqlx::query(sql::UPDATE)
                        .bind(&w.id)
                        .bind(&w.url)
                        .bind(line)
                        .bind(section)
                        .bind(&types)
                        .bind(now)
                        .execute(&mut *tx)
                        .await?;
                }
                tx.commit().await?;
                Ok(created)
            }

            async fn subscriptions(
                &self,
            ) -> Result<
                Vec<crate::store::subscription_model::Subscription>,
                crate::store::model::StoreError,
            > {
                use crate::store::subscription_sql as sql;
                sqlx::query(sql::SELECT_ALL)
                    .fetch_all(&self.pool)
                    .await?
                    .iter()
                    .map(sql::subscription_from_row)
                    .collect()
            }

            async fn subscription(
                &self,
                id: &str,
            ) -> Result<
                Option<crate::store::subscription_model::Subscription>,
                crate::store::model::StoreError,
            > {
                use crate::store::subscription_sql as sql;
                sqlx::query(sql::SELECT_ONE)
                    .bind(id)
                    .fetch_optional(&self.pool)
                    .await?
                    .as_ref()
                    .map(sql::subscription_from_row)
                    .transpose()
            }

            async fn delete_subscription(
                &self,
                id: &str,
            ) -> Result<bool, crate::store::model::StoreError> {
                let mut tx = self.write_tx().await?;
                let n = sqlx::query(crate::store::subscription_sql::DELETE)
                    .bind(id)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                tx.commit().await?;
                Ok(n == 1)
            }

            async fn rotate_secret(
                &self,
                id: &str,
                secret: &str,
            ) -> Result<bool, crate::store::model::StoreError> {
                let mut tx = self.write_tx().await?;
                let n = sqlx::query(crate::store::subscription_sql::ROTATE)
                    .bind(id)
                    .bind(secret)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                tx.commit().await?;
                Ok(n == 1)
            }

            async fn claim_due(
                &self,
                now: time::OffsetDateTime,
                lease: crate::store::subscription_model::Lease,
            ) -> Result<
                Vec<crate::store::subscription_model::Subscription>,
                crate::store::model::StoreError,
            > {
                use crate::store::subscription_sql as sql;
                let mut tx = self.write_tx().await?;
                let rows = sqlx::query(sql::CLAIM)
                    .bind(crate::store::subscription_model::unix_ms(now))
                    .bind(lease.owner.to_string())
                    .bind(crate::store::subscription_model::unix_ms(lease.until))
                    .fetch_all(&mut *tx)
                    .await?;
                tx.commit().await?;
                rows.iter().map(sql::subscription_from_row).collect()
            }

            async fn record_attempt(
                &self,
                id: &str,
                lease: crate::store::subscription_model::Lease,
                a: &crate::store::subscription_model::DeliveryAttempt,
                health: Option<&crate::store::event_model::NewEvent>,
            ) -> Result<bool, crate::store::model::StoreError> {
                use crate::store::subscription_model::unix_ms;
                use crate::store::subscription_sql as sql;
                let owner = lease.owner.to_string();
                let at = unix_ms(a.attempted_at);
                let next = a.next_attempt_at.map(unix_ms);
                // A transaction that may append the health event takes the
                // events' lock (on PostgreSQL the chain's) first.
                let mut tx = match health {
                    Some(_) => self.event_tx().await?,
                    None => self.write_tx().await?,
                };
                let recovered = match (next, health) {
                    (None, Some(_)) => {
                        sqlx::query(sql::CLEAR_FAILING)
                            .bind(id)
                            .bind(&owner)
                            .execute(&mut *tx)
                            .await?
                            .rows_affected()
                            == 1
                    }
                    _ => false,
                };
                let held = match next {
                    None => sqlx::query(sql::DELIVERED)
                        .bind(id)
                        .bind(&owner)
                        .bind(a.event_id)
                        .bind(at)
                        .bind(unix_ms(lease.until)),
                    Some(next) => sqlx::query(sql::FAILED)
                        .bind(id)
                        .bind(&owner)
                        .bind(at)
                        .bind(next),
                }
                .execute(&mut *tx)
                .await?
                .rows_affected()
                    == 1;
                if !held {
                    tx.rollback().await?;
                    return Ok(false);
                }
                let failing = match (next, health) {
                    (Some(_), Some(_)) => {
                        sqlx::query(sql::MARK_FAILING)
                            .bind(id)
                            .bind(at)
                            .execute(&mut *tx)
                            .await?
                            .rows_affected()
                            == 1
                    }
                    _ => false,
                };
                sqlx::query(sql::INSERT_ATTEMPT)
                    .bind(id)
                    .bind(a.event_id)
                    .bind(a.attempt)
                    .bind(at)
                    .bind(a.duration_ms)
                    .bind(a.status_code)
                    .bind(a.error.as_deref())
                    .bind(next)
                    .execute(&mut *tx)
                    .await?;
                let change = health.filter(|_| recovered || failing);
                let appended = match change {
                    Some(event) => !self
                        .append_events_on(&mut tx, std::slice::from_ref(event))
                        .await?
                        .is_empty(),
                    None => false,
                };
                tx.commit().await?;
                if appended {
                    self.events_appended();
                }
                Ok(true)
            }

            async fn advance_cursor(
                &self,
                id: &str,
                lease: crate::store::subscription_model::Lease,
                through: i64,
                recovered: Option<&crate::store::event_model::NewEvent>,
            ) -> Result<bool, crate::store::model::StoreError> {
                use crate::store::subscription_model::unix_ms;
                use crate::store::subscription_sql as sql;
                let owner = lease.owner.to_string();
                let mut tx = match recovered {
                    Some(_) => self.event_tx().await?,
                    None => self.write_tx().await?,
                };
                let was_failing = match recovered {
                    Some(_) => {
                        sqlx::query(sql::CLEAR_FAILING)
                            .bind(id)
                            .bind(&owner)
                            .execute(&mut *tx)
                            .await?
                            .rows_affected()
                            == 1
                    }
                    None => false,
                };
                let n = sqlx::query(sql::DELIVERED)
                    .bind(id)
                    .bind(&owner)
                    .bind(through)
                    .bind(unix_ms(time::OffsetDateTime::now_utc()))
                    .bind(unix_ms(lease.until))
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                if n != 1 {
                    tx.rollback().await?;
                    return Ok(false);
                }
                let appended = match recovered.filter(|_| was_failing) {
                    Some(event) => !self
                        .append_events_on(&mut tx, std::slice::from_ref(event))
                        .await?
                        .is_empty(),
                    None => false,
                };
                tx.commit().await?;
                if appended {
                    self.events_appended();
                }
                Ok(true)
            }

            async fn release_lease(
                &self,
                id: &str,
                owner: uuid::Uuid,
            ) -> Result<(), crate::store::model::StoreError> {
                let mut tx = self.write_tx().await?;
                sqlx::query(crate::store::subscription_sql::RELEASE)
                    .bind(id)
                    .bind(owner.to_string())
                    .execute(&mut *tx)
                    .await?;
                tx.commit().await?;
                Ok(())
            }

            async fn delivery_attempts(
                &self,
                id: &str,
                limit: i64,
            ) -> Result<
                Vec<crate::store::subscription_model::DeliveryAttempt>,
                crate::store::model::StoreError,
            > {
                use crate::store::subscription_sql as sql;
                sqlx::query(sql::SELECT_ATTEMPTS)
                    .bind(id)
                    .bind(limit)
                    .fetch_all(&self.pool)
                    .await?
                    .iter()
                    .map(sql::attempt_from_row)
                    .collect()
            }
        }
    };
}
pub(crate) use subscription_store_impl;
