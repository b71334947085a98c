//! `tornado-guard token`: create, list and revoke API tokens.

use crate::access::Role;
use crate::config::DatabaseArgs;
use crate::store::{self, new_token, now_utc_millis};
use clap::{Args, Subcommand};
use uuid::Uuid;

#[derive(Debug, Args)]
pub struct TokenArgs {
    #[command(subcommand)]
    pub action: TokenAction,
    #[command(flatten)]
    pub database: DatabaseArgs,
}

#[derive(Debug, Subcommand)]
pub enum TokenAction {
    /// Create a token; it is printed once, as the last word of the output.
    Create {
        #[arg(long, value_enum)]
        role: Role,
        /// A label saying who or what holds the token.
        #[arg(long)]
        name: String,
    },
    /// List tokens (never the tokens themselves).
    List,
    /// Revoke a token by id.
    Revoke { id: Uuid },
}

pub fn run(args: TokenArgs) -> anyhow::Result<()> {
    crate::cli::common::runtime()?.block_on(async move {
        let store = store::connect(&args.database.database_url).await?;
        store.migrate().await?;
        let outcome = match args.action {
            TokenAction::Create { role, name } => {
                anyhow::ensure!(!name.trim().is_empty(), "--name must not be empty");
                let (record, token) = new_token(name.trim(), role);
                store.insert_token(&record).await?;
                println!("created token {} for `{}` with role {role}; store it now, it is shown only once:", record.id, record.name);
                println!("{token}");
                Ok(())
            }
            TokenAction::List => {
                for t in store.list_tokens().await? {
                    let revoked = t.revoked_at.map_or(String::new(), |at| format!(" revoked {at}"));
                    println!("{} {:<10} {} created {}{revoked}", t.id, t.role.as_str(), t.name, t.created_at);
                }
                Ok(())
            }
            TokenAction::Revoke { id } => {
                anyhow::ensure!(store.revoke_token(id, now_utc_millis()).await?, "no unrevoked token {id}");
                println!("revoked {id}");
                Ok(())
            }
        };
        store.close().await;
        outcome
    })
}
