//! Signed checkpoints of the audit chain on both backends (`operations.md`
//! §6): the service signs its head, its proofs verify with the pure RFC 9162
//! verifier, and a chain truncated or rewritten with recomputed hashes by
//! someone with full write access — which `/v1/audit/verify` still calls
//! intact — is found against a checkpoint kept before, by the proofs and by
//! `tornado-guard audit verify`.

mod common;

use common::{TestApp, TestDb, assert_declared, decision_record, raw_execute};
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use tornado_guard::access::Role;
use tornado_guard::audit::checkpoint::{
    self, Checkpoint, CheckpointSigner, VerifiedCheckpoint, public_key_pem,
};
use tornado_guard::audit::merkle::{self, Hash};
use tornado_guard::audit::{VerdictName, link_hash, link_hash_canonical};
use tornado_guard::config::ServiceConfig;

on_both_backends!(
    proofs_verify_with_the_pure_verifier,
    bad_proof_queries_name_the_parameter,
    truncation_is_detected,
    rewriting_is_detected,
    proofs_over_cached_blocks_equal_the_whole_tree
);

/// The test's signing key (a fixed seed: the test is about the chain).
fn key_pem() -> String {
    checkpoint::private_key_pem(&[42u8; 32]).to_string()
}

fn public_key() -> ed25519_dalek::VerifyingKey {
    CheckpointSigner::from_pem("x", &key_pem())
        .unwrap()
        .verifying_key()
}

async fn spawn_signing(db: &TestDb) -> TestApp {
    let config = ServiceConfig {
        checkpoint_key: Some(key_pem()),
        ..ServiceConfig::default()
    };
    TestApp::spawn_with(db, config, |r| r).await
}

async fn append(app: &TestApp, n: usize) {
    let records: Vec<_> = (0..n)
        .map(|i| decision_record(&format!("S{i}"), "STOP"))
        .collect();
    app.store.append_decisions(&records, None).await.unwrap();
}

async fn get_json(app: &TestApp, token: &str, path: &str) -> (u16, Value) {
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap())
}

async fn take_checkpoint(app: &TestApp, auditor: &str) -> Checkpoint {
    let (status, body) = get_json(app, auditor, "/v1/audit/checkpoint").await;
    assert_eq!(status, 200, "{body}");
    serde_json::from_value(body).unwrap()
}

fn hash(hex: &Value) -> Hash {
    hex::decode(hex.as_str().unwrap())
        .unwrap()
        .try_into()
        .unwrap()
}

fn hashes(list: &Value) -> Vec<Hash> {
    list.as_array().unwrap().iter().map(hash).collect()
}

/// Up to `n` chain entries after `after`, as the decisions they are (these
/// tests append decisions only).
async fn decisions_after(
    app: &TestApp,
    after: i64,
    n: i64,
) -> Vec<tornado_guard::audit::StoredDecision> {
    let entries = app.store.entries_after(after, n).await.unwrap();
    entries
        .into_iter()
        .map(|e| e.into_decision().expect("a decision"))
        .collect()
}

/// The Merkle root of the stored chain's first `n` entries, computed here
/// from the rows the store returns (independently of the service).
async fn stored_root(app: &TestApp, n: usize) -> Hash {
    let rows = decisions_after(app, 0, n as i64).await;
    let leaves: Vec<Hash> = rows
        .iter()
        .map(|d| merkle::leaf_hash(&hex::decode(&d.hash).unwrap()))
        .collect();
    merkle::root(&leaves)
}

async fn proofs_verify_with_the_pure_verifier(db: &TestDb) {
    let app = spawn_signing(db).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 5).await;
    let first = take_checkpoint(&app, &auditor).await;
    assert_declared("GET", "/v1/audit/checkpoint", 200, Some("application/json"));
    let first_v = first.verify(&public_key()).unwrap();
    assert_eq!(first_v.tree_size(), 5);
    assert_eq!(*first_v.root(), stored_root(&app, 5).await);

    append(&app, 3).await;
    let second = take_checkpoint(&app, &auditor).await;
    let second_v = second.verify(&public_key()).unwrap();
    assert_eq!(second_v.tree_size(), 8);

    // Consistency of the kept checkpoint with the new one.
    let (status, c) = get_json(&app, &auditor, "/v1/audit/proof/consistency?from=5&to=8").await;
    assert_eq!(status, 200, "{c}");
    assert_declared(
        "GET",
        "/v1/audit/proof/consistency",
        200,
        Some("application/json"),
    );
    assert_eq!(hash(&c["from_root"]), *first_v.root());
    merkle::verify_consistency(5, 8, first_v.root(), second_v.root(), &hashes(&c["proof"]))
        .unwrap();

    // Inclusion of the second decision in both trees.
    let d = &decisions_after(&app, 1, 1).await[0];
    let leaf = merkle::leaf_hash(&hex::decode(&d.hash).unwrap());
    for v in [&first_v, &second_v] {
        let path = format!(
            "/v1/audit/proof/inclusion?decision={}&tree_size={}",
            d.index.id,
            v.tree_size()
        );
        let (status, p) = get_json(&app, &auditor, &path).await;
        assert_eq!(status, 200, "{p}");
        assert_eq!(
            (p["seq"].as_i64(), p["leaf_index"].as_u64()),
            (Some(2), Some(1))
        );
        assert_eq!(hash(&p["leaf_hash"]), leaf);
        merkle::verify_inclusion(&leaf, 1, v.tree_size(), &hashes(&p["proof"]), v.root()).unwrap();
    }
    assert_declared(
        "GET",
        "/v1/audit/proof/inclusion",
        200,
        Some("application/json"),
    );

    // Auditors only; without a key the checkpoint is 503, proofs still work.
    let operator = app.token(Role::Operator).await;
    for path in [
        "/v1/audit/checkpoint",
        "/v1/audit/proof/consistency?from=1&to=2",
    ] {
        assert_eq!(get_json(&app, &operator, path).await.0, 403, "{path}");
    }
    let unsigned = TestApp::spawn(db).await;
    let auditor = unsigned.token(Role::Auditor).await;
    let (status, problem) = get_json(&unsigned, &auditor, "/v1/audit/checkpoint").await;
    assert_eq!(status, 503);
    assert!(
        problem["type"]
            .as_str()
            .unwrap()
            .ends_with("/not-configured"),
        "{problem}"
    );
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("TG_CHECKPOINT_KEY_FILE")
    );
    assert_declared(
        "GET",
        "/v1/audit/checkpoint",
        503,
        Some("application/problem+json"),
    );
    let (status, _) = get_json(
        &unsigned,
        &auditor,
        "/v1/audit/proof/consistency?from=5&to=8",
    )
    .await;
    assert_eq!(status, 200);
}

/// Checkpoints and proofs over more than one block of 1 024 entries
/// (`service::chain_tree`): the cached roots give the root computed here
/// from every stored row, every proof verifies with the pure verifier
/// against the signed roots, and an entry lost or changed under a cached
/// block is a conflict, never a proof.
async fn proofs_over_cached_blocks_equal_the_whole_tree(db: &TestDb) {
    let app = spawn_signing(db).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 1500).await;
    let first = take_checkpoint(&app, &auditor).await;
    let first_v = first.verify(&public_key()).unwrap();
    assert_eq!(first_v.tree_size(), 1500);
    assert_eq!(*first_v.root(), stored_root(&app, 1500).await);
    append(&app, 1100).await;
    let second = take_checkpoint(&app, &auditor).await;
    let second_v = second.verify(&public_key()).unwrap();
    assert_eq!(second_v.tree_size(), 2600);
    assert_eq!(*second_v.root(), stored_root(&app, 2600).await);

    for from in [1, 1000, 1024, 1025, 1500, 2048, 2600] {
        let path = format!("/v1/audit/proof/consistency?from={from}&to=2600");
        let (status, c) = get_json(&app, &auditor, &path).await;
        assert_eq!(status, 200, "{c}");
        assert_eq!(
            hash(&c["from_root"]),
            stored_root(&app, from).await,
            "{from}"
        );
        let proof = hashes(&c["proof"]);
        merkle::verify_consistency(
            from as u64,
            2600,
            &hash(&c["from_root"]),
            second_v.root(),
            &proof,
        )
        .unwrap();
    }
    let rows = decisions_after(&app, 0, 2600).await;
    for (index, v) in [
        (0, &second_v),
        (1023, &second_v),
        (1024, &first_v),
        (2599, &second_v),
    ] {
        let d = &rows[index];
        let path = format!(
            "/v1/audit/proof/inclusion?decision={}&tree_size={}",
            d.index.id,
            v.tree_size()
        );
        let (status, p) = get_json(&app, &auditor, &path).await;
        assert_eq!(status, 200, "{p}");
        let leaf = merkle::leaf_hash(&hex::decode(&d.hash).unwrap());
        assert_eq!(hash(&p["leaf_hash"]), leaf);
        let proof = hashes(&p["proof"]);
        merkle::verify_inclusion(&leaf, index as u64, v.tree_size(), &proof, v.root()).unwrap();
    }

    // An entry of the first block changed in place: its block is a conflict.
    let lift = match db {
        TestDb::Sqlite { .. } => "DROP TRIGGER decisions_no_update",
        TestDb::Postgres { .. } => "ALTER TABLE decisions DISABLE TRIGGER decisions_append_only",
    };
    raw_execute(db, lift).await.unwrap();
    let sql = format!(
        "UPDATE decisions SET hash = '{}' WHERE seq = 7",
        "ab".repeat(32)
    );
    assert_eq!(raw_execute(db, &sql).await.unwrap(), 1);
    let path = format!(
        "/v1/audit/proof/inclusion?decision={}&tree_size=2600",
        rows[9].index.id
    );
    let (status, problem) = get_json(&app, &auditor, &path).await;
    assert_eq!(status, 409, "{problem}");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("entries 1..=1024"),
        "{problem}"
    );
    // Entries deleted below the cached blocks: the head is a conflict too.
    if let TestDb::Sqlite { .. } = db {
        raw_execute(db, "DROP TRIGGER decisions_no_delete")
            .await
            .unwrap();
    }
    raw_execute(db, "DELETE FROM decisions WHERE seq > 1000")
        .await
        .unwrap();
    let (status, problem) = get_json(&app, &auditor, "/v1/audit/checkpoint").await;
    assert_eq!(status, 409, "{problem}");
    assert!(
        problem["detail"].as_str().unwrap().contains("entry 2048"),
        "{problem}"
    );
}

async fn bad_proof_queries_name_the_parameter(db: &TestDb) {
    let app = spawn_signing(db).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 3).await;
    let id = decisions_after(&app, 2, 1).await[0].index.id;
    let cases = [
        ("consistency?from=0&to=2".to_string(), vec!["/query/from"]),
        (
            "consistency?from=x&to=-1".into(),
            vec!["/query/from", "/query/to"],
        ),
        ("consistency?to=2".into(), vec!["/query/from"]),
        ("consistency?from=2&to=1".into(), vec!["/query/to"]),
        ("consistency?from=1&to=4".into(), vec!["/query/to"]),
        (
            format!("inclusion?decision={id}&tree_size=2"),
            vec!["/query/tree_size"],
        ),
        (
            format!("inclusion?decision={id}&tree_size=0"),
            vec!["/query/tree_size"],
        ),
        (
            format!("inclusion?decision={id}&tree_size=9"),
            vec!["/query/tree_size"],
        ),
        (
            "inclusion?decision=nope&tree_size=3".into(),
            vec!["/query/decision"],
        ),
    ];
    for (query, pointers) in cases {
        let r = app
            .get(&format!("/v1/audit/proof/{query}"))
            .bearer_auth(&auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422, "{query}");
        assert_eq!(
            r.headers()["content-type"],
            "application/problem+json",
            "{query}"
        );
        let body: Value = r.json().await.unwrap();
        let named: Vec<&str> = body["errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["pointer"].as_str().unwrap())
            .collect();
        assert_eq!(named, pointers, "{query}: {body}");
    }
    assert_declared(
        "GET",
        "/v1/audit/proof/inclusion",
        422,
        Some("application/problem+json"),
    );
    let unknown = uuid::Uuid::new_v4();
    let path = format!("/v1/audit/proof/inclusion?decision={unknown}&tree_size=3");
    assert_eq!(get_json(&app, &auditor, &path).await.0, 404);
}

/// `tornado-guard audit verify` on files holding `checkpoint` and `key`,
/// against the database of `db`.
fn cli_verify(
    db: &TestDb,
    dir: &Path,
    checkpoint: &Checkpoint,
    key: &ed25519_dalek::VerifyingKey,
) -> (bool, String) {
    cli_verify_with(dir, checkpoint, key, &["--database-url", db.url()])
}

/// The same against a running service, through the API (`--server`).
async fn cli_verify_remote(
    app: &TestApp,
    auditor: &str,
    dir: &Path,
    checkpoint: &Checkpoint,
) -> (bool, String) {
    let (dir, checkpoint, server, auditor) = (
        dir.to_path_buf(),
        checkpoint.clone(),
        app.url(""),
        auditor.to_string(),
    );
    // The command blocks; the server answers it on this test's runtime.
    tokio::task::spawn_blocking(move || {
        let args = ["--server", server.as_str(), "--token", auditor.as_str()];
        cli_verify_with(&dir, &checkpoint, &public_key(), &args)
    })
    .await
    .unwrap()
}

fn cli_verify_with(
    dir: &Path,
    checkpoint: &Checkpoint,
    key: &ed25519_dalek::VerifyingKey,
    args: &[&str],
) -> (bool, String) {
    let (c, k) = (dir.join("checkpoint.json"), dir.join("service.pub"));
    std::fs::write(&c, serde_json::to_string_pretty(checkpoint).unwrap()).unwrap();
    std::fs::write(&k, public_key_pem(key)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .args(["audit", "verify", "--checkpoint"])
        .arg(&c)
        .arg("--public-key")
        .arg(&k)
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

async fn chain_status(app: &TestApp, auditor: &str) -> Value {
    get_json(app, auditor, "/v1/audit/verify").await.1
}

async fn truncation_is_detected(db: &TestDb) {
    let app = spawn_signing(db).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 5).await;
    let kept = take_checkpoint(&app, &auditor).await;
    let dir = tempfile::tempdir().unwrap();
    let (ok, out) = cli_verify(db, dir.path(), &kept, &public_key());
    assert!(ok, "{out}");
    assert!(
        out.contains("chain: consistent") && out.contains("links: intact (5 verified)"),
        "{out}"
    );
    append(&app, 1).await;
    let (ok, out) = cli_verify_remote(&app, &auditor, dir.path(), &kept).await;
    assert!(ok, "{out}");
    assert!(
        out.contains("the server's tree of 6 entries extends the checkpoint's 5"),
        "{out}"
    );
    // Another key than the service's: refused before the database is read.
    let other = CheckpointSigner::from_pem("x", &checkpoint::private_key_pem(&[7u8; 32])).unwrap();
    let (ok, out) = cli_verify(db, dir.path(), &kept, &other.verifying_key());
    assert!(!ok && out.contains("signature: INVALID"), "{out}");

    // An attacker with full access lifts the protection, deletes the last two.
    let lift = match db {
        TestDb::Sqlite { .. } => "DROP TRIGGER decisions_no_delete",
        TestDb::Postgres { .. } => "ALTER TABLE decisions DISABLE TRIGGER decisions_append_only",
    };
    raw_execute(db, lift).await.unwrap();
    assert_eq!(
        raw_execute(db, "DELETE FROM decisions WHERE seq > 3")
            .await
            .unwrap(),
        3
    );

    let links = chain_status(&app, &auditor).await;
    assert_eq!(
        (links["status"].as_str(), links["verified"].as_i64()),
        (Some("intact"), Some(3))
    );
    // The new head is smaller than the kept one, and no proof reaches it.
    let now = take_checkpoint(&app, &auditor).await;
    assert_eq!(now.verify(&public_key()).unwrap().tree_size(), 3);
    let (status, _) = get_json(&app, &auditor, "/v1/audit/proof/consistency?from=5&to=5").await;
    assert_eq!(status, 422);
    let (ok, out) = cli_verify(db, dir.path(), &kept, &public_key());
    assert!(!ok, "{out}");
    assert!(
        out.contains("truncated: size now 3 < checkpoint's 5"),
        "{out}"
    );
    assert!(out.contains("links: intact (3 verified)"), "{out}");
    let (ok, out) = cli_verify_remote(&app, &auditor, dir.path(), &kept).await;
    assert!(!ok, "{out}");
    assert!(
        out.contains("truncated: size now 3 < checkpoint's 5"),
        "{out}"
    );
}

/// Rewrite the chain from `seq` on: that entry's verdict becomes CONTINUE,
/// and every hash and prev_hash from there on is recomputed with the
/// crate's own `link_hash`, so that every link holds again.
async fn rewrite_from(app: &TestApp, db: &TestDb, seq: i64) {
    // The derived status display rows carry their entry's hash: the
    // attacker keeps them in step too (docs/storage.md, "Status reads").
    let lift = match db {
        TestDb::Sqlite { .. } => "DROP TRIGGER status_display_no_update",
        TestDb::Postgres { .. } => {
            "ALTER TABLE status_display DISABLE TRIGGER status_display_append_only"
        }
    };
    raw_execute(db, lift).await.unwrap();
    let rows = decisions_after(app, seq - 1, 1000).await;
    let mut prev = rows[0].prev_hash.clone();
    for (i, d) in rows.iter().enumerate() {
        let (text, hash, recommendation) = if i == 0 {
            let mut record = d.read().unwrap();
            record.verdict = tornado_guard::audit::record::Verdict::Recommends(
                tornado_guard::ops::evaluate::Recommendation::Continue,
            );
            let h = link_hash(d.seq, &prev, &record);
            (record.canonical(), h, VerdictName::Continue.as_str())
        } else {
            let h = link_hash_canonical(d.seq, &prev, &d.record);
            (d.record.clone(), h, d.index.recommendation.as_str())
        };
        let sql = format!(
            "UPDATE decisions SET record = '{}', recommendation = '{recommendation}', \
             prev_hash = '{prev}', hash = '{hash}' WHERE seq = {}",
            text.replace('\'', "''"),
            d.seq
        );
        assert_eq!(raw_execute(db, &sql).await.unwrap(), 1);
        let sql = format!(
            "UPDATE status_display SET hash = '{hash}' WHERE seq = {}",
            d.seq
        );
        raw_execute(db, &sql).await.unwrap();
        prev = hash;
    }
}

async fn rewriting_is_detected(db: &TestDb) {
    let app = spawn_signing(db).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 4).await;
    let kept = take_checkpoint(&app, &auditor).await;
    let kept_v: VerifiedCheckpoint = kept.verify(&public_key()).unwrap();
    let target = decisions_after(&app, 1, 1).await[0].clone();

    let lift = match db {
        TestDb::Sqlite { .. } => "DROP TRIGGER decisions_no_update",
        TestDb::Postgres { .. } => "ALTER TABLE decisions DISABLE TRIGGER decisions_append_only",
    };
    raw_execute(db, lift).await.unwrap();
    rewrite_from(&app, db, 2).await;
    append(&app, 1).await;

    // Every link holds: link verification alone calls the chain intact.
    let links = chain_status(&app, &auditor).await;
    assert_eq!(
        (links["status"].as_str(), links["verified"].as_i64()),
        (Some("intact"), Some(5))
    );
    let d = &decisions_after(&app, 1, 1).await[0];
    assert_eq!(d.index.recommendation, VerdictName::Continue);

    // The tree of the kept size no longer has the kept root.
    let (status, c) = get_json(&app, &auditor, "/v1/audit/proof/consistency?from=4&to=5").await;
    assert_eq!(status, 200);
    assert_ne!(hash(&c["from_root"]), *kept_v.root());
    let to_root = hash(&c["to_root"]);
    let proof = hashes(&c["proof"]);
    assert!(merkle::verify_consistency(4, 5, kept_v.root(), &to_root, &proof).is_err());
    // The rewritten entry's proof does not lead to the kept root.
    let path = format!(
        "/v1/audit/proof/inclusion?decision={}&tree_size=4",
        target.index.id
    );
    let (status, p) = get_json(&app, &auditor, &path).await;
    assert_eq!(status, 200);
    let leaf = hash(&p["leaf_hash"]);
    assert!(merkle::verify_inclusion(&leaf, 1, 4, &hashes(&p["proof"]), kept_v.root()).is_err());
    let original = merkle::leaf_hash(&hex::decode(&target.hash).unwrap());
    assert_ne!(leaf, original);

    let dir = tempfile::tempdir().unwrap();
    let (ok, out) = cli_verify(db, dir.path(), &kept, &public_key());
    assert!(!ok, "{out}");
    assert!(
        out.contains("rewritten: the root of the first 4 entries is"),
        "{out}"
    );
    assert!(out.contains("links: intact (5 verified)"), "{out}");
    let (ok, out) = cli_verify_remote(&app, &auditor, dir.path(), &kept).await;
    assert!(!ok, "{out}");
    assert!(
        out.contains("rewritten: the server's root of the first 4 entries is"),
        "{out}"
    );
}

/// `audit keygen` writes a 0600 key file and prints its public key; the
/// service started on that file signs checkpoints the printed key verifies.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keygen_writes_a_private_file_the_service_signs_with() {
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("checkpoint.pem");
    let keygen = || {
        Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
            .args(["audit", "keygen", "--out"])
            .arg(&key)
            .output()
            .unwrap()
    };
    let out = keygen();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&key).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
    }
    let printed = String::from_utf8(out.stdout).unwrap();
    let public = checkpoint::public_key_from_pem(printed.split("key id").next().unwrap()).unwrap();
    assert!(
        !keygen().status.success(),
        "an existing key file is never overwritten"
    );

    let db = TestDb::sqlite();
    let config = ServiceConfig {
        checkpoint_key_file: Some(key),
        ..ServiceConfig::default()
    };
    let app = TestApp::spawn_with(&db, config, |r| r).await;
    let auditor = app.token(Role::Auditor).await;
    append(&app, 2).await;
    let c = take_checkpoint(&app, &auditor).await;
    assert!(printed.contains(&c.key_id));
    assert_eq!(c.verify(&public).unwrap().tree_size(), 2);
}
