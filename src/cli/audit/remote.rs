//! `tornado-guard audit verify --server URL`: the auditor's check of a
//! running service against a kept checkpoint, through the API. Nothing the
//! server answers is trusted: its new checkpoint is verified with the
//! auditor's key, and its consistency proof with the pure RFC 9162 verifier
//! ([`crate::audit::merkle::verify_consistency`]) from the kept root to the
//! new signed root. A man in the middle can refuse to answer, never make a
//! truncated or rewritten chain pass; the token, though, crosses plain HTTP
//! unless a TLS proxy fronts the service.

use crate::audit::checkpoint::{Checkpoint, VerifiedCheckpoint};
use crate::audit::merkle::{self, Hash};
use anyhow::{Context, bail};
use ed25519_dalek::VerifyingKey;
use serde::de::DeserializeOwned;

/// The remote check of `kept`, whose signature the caller verified with
/// the auditor's `key` (see the module doc).
pub fn verify(
    kept: &Checkpoint,
    key: &VerifyingKey,
    verified: &VerifiedCheckpoint,
    server: &str,
    token: &str,
) -> anyhow::Result<()> {
    let server = server.trim_end_matches('/').to_string();
    crate::cli::common::runtime()?.block_on(async move {
        let client = Client {
            http: reqwest::Client::new(),
            server,
            token: token.to_string(),
        };
        let head: Checkpoint = client.get("/v1/audit/checkpoint").await?;
        let head_v = match head.verify(key) {
            Ok(v) => v,
            Err(e) => {
                println!("server checkpoint: INVALID: {e}");
                bail!("the server's checkpoint does not verify with the given key: {e}");
            }
        };
        println!(
            "server checkpoint: valid, tree_size {}, root {}, signed {}",
            head.tree_size,
            head.root_hash,
            crate::audit::record_time(head.timestamp)
        );
        match consistency(&client, kept, verified, &head_v).await? {
            None => {
                println!(
                    "chain: consistent: the server's tree of {} entries extends the checkpoint's {}",
                    head.tree_size, kept.tree_size
                );
                println!("OK: the server's chain extends the chain the checkpoint signed");
                Ok(())
            }
            Some(mismatch) => {
                println!("chain: MISMATCH: {mismatch}");
                bail!("the server's chain does not match the checkpoint: {mismatch}")
            }
        }
    })
}

/// None when the head's tree extends the kept one, else the mismatch.
async fn consistency(
    client: &Client,
    kept: &Checkpoint,
    kept_v: &VerifiedCheckpoint,
    head: &VerifiedCheckpoint,
) -> anyhow::Result<Option<String>> {
    let (from, to) = (kept_v.tree_size(), head.tree_size());
    if to < from {
        return Ok(Some(format!(
            "truncated: size now {to} < checkpoint's {from}"
        )));
    }
    if from == 0 {
        return Ok(None);
    }
    let proof: serde_json::Value = client
        .get(&format!("/v1/audit/proof/consistency?from={from}&to={to}"))
        .await?;
    let from_root = proof["from_root"].as_str().unwrap_or_default();
    if from_root != kept.root_hash {
        return Ok(Some(format!(
            "rewritten: the server's root of the first {from} entries is {from_root}, the checkpoint's is {}",
            kept.root_hash
        )));
    }
    let path = proof["proof"]
        .as_array()
        .context("the consistency proof has no `proof` list")?
        .iter()
        .map(|h| {
            h.as_str()
                .and_then(|h| hex::decode(h).ok())
                .and_then(|b| Hash::try_from(b).ok())
                .context("a consistency proof hash is not 32 bytes of hex")
        })
        .collect::<anyhow::Result<Vec<Hash>>>()?;
    Ok(
        merkle::verify_consistency(from, to, kept_v.root(), head.root(), &path)
            .err()
            .map(|e| format!("rewritten: the consistency proof {from} → {to} fails: {e}")),
    )
}

struct Client {
    http: reqwest::Client,
    server: String,
    token: String,
}

impl Client {
    /// GET a JSON answer; any other status is an error naming it.
    async fn get<T: DeserializeOwned>(&self, path: &str) -> anyhow::Result<T> {
        let url = format!("{}{path}", self.server);
        let r = self
            .http
            .get(&url)
            .bearer_auth(&self.token)
            .send()
            .await
            .with_context(|| format!("GET {url}"))?;
        let status = r.status();
        if !status.is_success() {
            let body = r.text().await.unwrap_or_default();
            bail!("GET {url}: {status}: {body}");
        }
        r.json()
            .await
            .with_context(|| format!("GET {url}: the answer"))
    }
}
