//! `tornado-guard migrate`: apply the migrations and print the schema state.

use crate::config::DatabaseArgs;
use crate::store::{self, redact_url};

pub fn run(args: DatabaseArgs) -> anyhow::Result<()> {
    crate::cli::common::runtime()?.block_on(async move {
        let store = store::connect(&args.database_url).await?;
        store.migrate().await?;
        let state = store.migration_state().await?;
        println!(
            "{}: {} migration(s) applied, latest {}",
            redact_url(&args.database_url),
            state.applied.len(),
            state
                .applied
                .last()
                .map_or("none".to_string(), |v| v.to_string())
        );
        store.close().await;
        Ok(())
    })
}
