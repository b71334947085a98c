//! `tornado-guard audit`: the checkpoint key, and the auditor's check of a
//! database against a checkpoint kept earlier (`docs/audit.md`).

use crate::access::Role;
use crate::audit::checkpoint::{self, Checkpoint, CheckpointSigner, VerifiedCheckpoint};
use crate::config::{DEFAULT_CHECKPOINT_ORIGIN, DatabaseArgs};
use crate::ops::config::DecisionConfig;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::checkpoint::CheckpointMatch;
use crate::service::decisions::ChainStatus;
use crate::store;
use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use ed25519_dalek::VerifyingKey;
use std::io::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct AuditArgs {
    #[command(subcommand)]
    pub action: AuditAction,
}

#[derive(Debug, Subcommand)]
pub enum AuditAction {
    /// Generate the Ed25519 key that signs checkpoints: writes it to FILE
    /// (PKCS#8 PEM, mode 0600, never overwritten) and prints its public key
    /// for the auditors.
    Keygen {
        /// Where to write the private key.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the public key (SPKI PEM) and key id of a checkpoint key file.
    PublicKey {
        #[arg(long)]
        key_file: PathBuf,
    },
    /// Check a database against a checkpoint kept earlier: its signature
    /// with the auditor's public key, that the chain still has at least
    /// `tree_size` entries whose Merkle root is the checkpoint's, and every
    /// link. With `--server`, check the running service instead: its new
    /// signed checkpoint and the consistency proof from the kept one.
    /// Exits non-zero on any mismatch, naming it.
    Verify {
        /// The checkpoint (JSON, as `GET /v1/audit/checkpoint` returned it).
        #[arg(long)]
        checkpoint: PathBuf,
        /// The auditor's copy of the service's public key (SPKI PEM), never
        /// one taken from the checkpoint or the database.
        #[arg(long)]
        public_key: PathBuf,
        /// Base URL of a running service (`http://HOST:PORT`) to check
        /// through the API instead of opening the database.
        #[arg(long, requires = "token")]
        server: Option<String>,
        /// An auditor's bearer token for `--server`.
        #[arg(long, env = "TG_TOKEN", hide_env_values = true)]
        token: Option<String>,
        #[command(flatten)]
        database: DatabaseArgs,
    },
}

mod remote;

pub fn run(args: AuditArgs) -> anyhow::Result<()> {
    match args.action {
        AuditAction::Keygen { out } => keygen(&out),
        AuditAction::PublicKey { key_file } => {
            let signer = read_signer(&key_file)?;
            print_public_key(&signer);
            Ok(())
        }
        AuditAction::Verify {
            checkpoint,
            public_key,
            server: Some(server),
            token: Some(token),
            ..
        } => {
            let (kept, key, verified) = kept_checkpoint(&checkpoint, &public_key)?;
            remote::verify(&kept, &key, &verified, &server, &token)
        }
        AuditAction::Verify {
            checkpoint,
            public_key,
            database,
            ..
        } => verify(&checkpoint, &public_key, &database.database_url),
    }
}

fn read_text(path: &Path, what: &str) -> anyhow::Result<zeroize::Zeroizing<String>> {
    std::fs::read_to_string(path)
        .map(zeroize::Zeroizing::new)
        .with_context(|| format!("reading the {what} {}", path.display()))
}

fn read_signer(path: &Path) -> anyhow::Result<CheckpointSigner> {
    let pem = read_text(path, "checkpoint key")?;
    CheckpointSigner::from_pem(DEFAULT_CHECKPOINT_ORIGIN, &pem)
        .with_context(|| format!("the checkpoint key {}", path.display()))
}

fn print_public_key(signer: &CheckpointSigner) {
    print!("{}", checkpoint::public_key_pem(&signer.verifying_key()));
    println!("key id {}", signer.key_id());
}

fn keygen(out: &Path) -> anyhow::Result<()> {
    use rand::RngCore;
    let mut seed = zeroize::Zeroizing::new([0u8; 32]);
    rand::rng().fill_bytes(seed.as_mut());
    let pem = checkpoint::private_key_pem(&seed);
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let mut file = options.open(out).with_context(|| {
        format!(
            "creating {} (an existing file is never overwritten)",
            out.display()
        )
    })?;
    file.write_all(pem.as_bytes())?;
    file.sync_all()?;
    let signer = CheckpointSigner::from_pem(DEFAULT_CHECKPOINT_ORIGIN, &pem)?;
    eprintln!(
        "wrote the checkpoint key to {} (mode 0600); start the service with TG_CHECKPOINT_KEY_FILE={}",
        out.display(),
        out.display()
    );
    eprintln!("give the auditors this public key:");
    print_public_key(&signer);
    Ok(())
}

/// The kept checkpoint and the auditor's key, the signature verified.
fn kept_checkpoint(
    checkpoint: &Path,
    public_key: &Path,
) -> anyhow::Result<(Checkpoint, VerifyingKey, VerifiedCheckpoint)> {
    let kept: Checkpoint = crate::cli::common::read_json(checkpoint)?;
    let key = checkpoint::public_key_from_pem(&read_text(public_key, "public key")?)
        .with_context(|| format!("the public key {}", public_key.display()))?;
    let verified = match kept.verify(&key) {
        Ok(v) => v,
        Err(e) => {
            println!("signature: INVALID: {e}");
            bail!("the checkpoint's signature does not verify: {e}");
        }
    };
    println!(
        "signature: valid (key {}, origin `{}`, signed {})",
        kept.key_id,
        kept.origin,
        crate::audit::record_time(kept.timestamp)
    );
    println!(
        "checkpoint: tree_size {}, root {}",
        kept.tree_size, kept.root_hash
    );
    Ok((kept, key, verified))
}

/// The auditor's check of a database (see [`AuditAction::Verify`]).
fn verify(checkpoint: &Path, public_key: &Path, database_url: &str) -> anyhow::Result<()> {
    let (kept, _, verified) = kept_checkpoint(checkpoint, public_key)?;
    crate::cli::common::runtime()?.block_on(async move {
        let store = store::connect(database_url).await?;
        let service = Service::new(store.clone(), DecisionConfig::default());
        let auditor = Actor {
            token_id: uuid::Uuid::nil(),
            role: Role::Auditor,
            request_id: None,
        };
        let mut mismatches = Vec::new();
        match service.match_checkpoint(&auditor, &verified).await {
            Ok(CheckpointMatch::Consistent { chain_size }) => println!(
                "chain: consistent: the first {} of {chain_size} entries have the checkpoint's root",
                kept.tree_size
            ),
            Ok(CheckpointMatch::Truncated {
                chain_size,
                tree_size,
            }) => mismatches.push(format!(
                "truncated: size now {chain_size} < checkpoint's {tree_size}"
            )),
            Ok(CheckpointMatch::Rewritten {
                tree_size,
                root_hash,
            }) => mismatches.push(format!(
                "rewritten: the root of the first {tree_size} entries is {root_hash}, the checkpoint's is {}",
                kept.root_hash
            )),
            Err(e) => mismatches.push(format!("the chain cannot be checked: {e}")),
        }
        for m in &mismatches {
            println!("chain: MISMATCH: {m}");
        }
        let links = service.verify_chain(&auditor).await?;
        match (&links.status, &links.first_broken) {
            (ChainStatus::Broken, Some(b)) => {
                println!("links: BROKEN at seq {}: {}", b.seq, b.reason);
                mismatches.push(format!("link {} broken: {}", b.seq, b.reason));
            }
            _ => println!("links: intact ({} verified)", links.verified),
        }
        println!(
            "coverage: {} receipts, {} master-data versions, {} radar products checked against their entries",
            links.receipts_checked, links.master_versions_checked, links.radar_products_checked
        );
        for fault in &links.coverage_faults {
            println!("coverage: MISMATCH: {fault}");
            mismatches.push(fault.clone());
        }
        store.close().await;
        if mismatches.is_empty() {
            println!("OK: the database holds the chain the checkpoint signed");
            Ok(())
        } else {
            bail!("the database does not match the checkpoint: {}", mismatches.join("; "))
        }
    })
}
