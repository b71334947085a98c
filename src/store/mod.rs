//! Storage: one [`Store`] trait, one implementation per backend.
//!
//! SQLite (embedded default, one service instance) and PostgreSQL (production,
//! several instances behind a load balancer) are chosen by the URL scheme.
//! Each backend keeps its own SQL and its own migration folder
//! (`migrations/sqlite/`, `migrations/postgres/`), which hold the same versions.

//!
//! - [`model`]: what the store keeps and returns (tokens, master data,
//!   receipts, dynamic checks, errors).
//! - [`contract`]: the [`Store`] trait.
//! - [`radar`]: stored NEXRAD products ([`RadarProducts`], a part of every store).
//! - [`risk_runs`]: tornado risk runs, claimed by one instance ([`RiskRuns`], a part of every store).
//! - [`event_model`], [`event_store`]: the event log (issue 16) and its
//!   [`EventStore`] trait, part of every store; `entry_events`: the
//!   events of appended chain entries.
//! - [`subscription_model`], [`subscription_store`]: webhook
//!   subscriptions, their cursors, leases and delivery attempts (issue 16),
//!   the [`SubscriptionStore`] trait, part of every store;
//!   `subscription_sql`: its statements, one text for both backends.
//! - `shared`: what both dialects compute the same way (chain links,
//!   preconditions, stored names).

pub mod contract;
mod entry_events;
pub mod event_model;
pub mod event_store;
pub mod model;
mod postgres;
pub mod radar;
pub mod risk_runs;
mod shared;
mod sqlite;
pub mod subscription_model;
mod subscription_sql;
pub mod subscription_store;

pub use contract::Store;
pub use event_model::*;
pub use event_store::EventStore;
pub use model::*;
pub use postgres::PostgresStore;
pub use radar::{ProductAppend, RadarProductRow, RadarProducts, TrackAppend};
pub use risk_runs::{RiskRunEnd, RiskRunRow, RiskRunState, RiskRuns};
pub use sqlite::SqliteStore;
pub use subscription_model::*;
pub use subscription_store::SubscriptionStore;

use std::sync::Arc;

/// Open the store a database URL names (`sqlite:…` or `postgres:…`).
pub async fn connect(database_url: &str) -> Result<Arc<dyn Store>, StoreError> {
    match scheme(database_url) {
        Some("sqlite") => Ok(Arc::new(SqliteStore::connect(database_url).await?)),
        Some("postgres" | "postgresql") => {
            Ok(Arc::new(PostgresStore::connect(database_url).await?))
        }
        _ => Err(StoreError::Internal(format!(
            "unsupported database URL scheme in `{}`: use sqlite:PATH or postgres://…",
            redact_url(database_url)
        ))),
    }
}

fn scheme(url: &str) -> Option<&str> {
    url.split_once(':').map(|(s, _)| s)
}

/// A database URL with its password replaced by `***`, for logs.
pub fn redact_url(database_url: &str) -> String {
    match url::Url::parse(database_url) {
        Ok(mut u) if u.password().is_some() => {
            let _ = u.set_password(Some("***"));
            u.to_string()
        }
        _ => database_url.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn redacts_passwords_only() {
        assert_eq!(
            redact_url("postgres://u:secret@h:5432/db"),
            "postgres://u:***@h:5432/db"
        );
        assert_eq!(redact_url("sqlite:./x.db"), "sqlite:./x.db");
        assert_eq!(redact_url("postgres://u@h/db"), "postgres://u@h/db");
    }

    #[test]
    fn migration_state_pending_and_unknown() {
        let s = MigrationState {
            known: vec![1, 2, 3],
            applied: vec![1, 4],
        };
        assert_eq!(s.pending(), vec![2, 3]);
        assert_eq!(s.unknown(), vec![4]);
        assert!(!s.is_current());
    }
}
