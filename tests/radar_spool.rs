//! The radar spool (`serve --radar-spool DIR`) with the real binary, SIGKILLed
//! and restarted between files, on both backends. Products: the KLOT MDA
//! pair of `tests/fixtures/nexrad/` (US NWS data, `SOURCES.md`), retimed.
//!
//! 1. `A` written as `A.part` and renamed (as a feed does): ingested, moved
//!    to `done/`; its 25 tracks (`docs/radar.md`) are 25 track entries.
//! 2. SIGKILL. While the service is down: `A` again under another name
//!    (what a crash between storing and moving leaves: the file still in
//!    the spool), `B` (the 04:27:31 scan, 31 tracks), a cut product `C`,
//!    a dot-file still being written.
//! 3. Restart: `A` again is moved to `done/` with nothing stored twice
//!    (by its SHA-256), `B` ingested, `C` in `failed/` with its reason,
//!    the dot-file untouched.

mod common;

use common::child::Child;
use common::{TestApp, TestDb, stored_decisions};
use std::path::Path;
use std::time::{Duration, Instant};
use tornado_guard::audit::{ChainEntry, StoredEntry};
use tornado_guard::canonical::sha256_hex;
use tornado_guard::store;

on_both_backends!(the_spool_survives_a_kill_between_files);

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/tests/fixtures/nexrad/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn start(db: &TestDb, spool: &Path) -> Child {
    let dir = spool.to_str().unwrap();
    Child::start(
        db.url(),
        &[
            ("TG_RADAR_SPOOL", dir),
            ("TG_RADAR_SPOOL_RETIME", "true"),
            ("TG_RADAR_SPOOL_POLL_S", "0.2"),
        ],
    )
}

/// Wait up to 120 s for every path to exist (the debug binary assesses 56
/// tracks on the sample line, with their dynamic checks, on a shared machine).
/// On a timeout, the child's log so far is in the failure message.
fn wait_for(child: &Child, paths: &[&Path]) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !paths.iter().all(|p| p.exists()) {
        if Instant::now() >= deadline {
            let log: Vec<String> = child.log.try_iter().map(|l| l.to_string()).collect();
            panic!(
                "waiting for {paths:?}; the service logged:\n{}",
                log.join("\n")
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn track_entries(entries: &[StoredEntry]) -> usize {
    entries
        .iter()
        .filter(|e| matches!(e.read(), Ok(ChainEntry::Track(_))))
        .count()
}

/// The decisions whose record names product `sha`.
async fn decisions_of(store: &dyn store::Store, sha: &str) -> usize {
    stored_decisions(store, 0, 100_000)
        .await
        .iter()
        .filter(|d| d.record.contains(sha))
        .count()
}

async fn the_spool_survives_a_kill_between_files(db: &TestDb) {
    // The schema, and a line for the tracks to meet (the shipped sample).
    let mut app = TestApp::spawn(db).await;
    common::load_sample_data(&app).await;
    app.shutdown().await;
    let dir = tempfile::tempdir().unwrap();
    let spool = dir.path();
    let (a, b) = (
        fixture("LOT_NMD_2021_06_21_04_22_17"),
        fixture("LOT_NMD_2021_06_21_04_27_31"),
    );

    let mut child = start(db, spool);
    std::fs::write(spool.join("A.part"), &a).unwrap();
    std::fs::rename(spool.join("A.part"), spool.join("A")).unwrap();
    wait_for(&child, &[&spool.join("done/A")]);
    child.kill();

    let store = store::connect(db.url()).await.unwrap();
    let after_a = store.entries_after(0, 100_000).await.unwrap();
    assert_eq!(track_entries(&after_a), 25);
    let a_decisions = decisions_of(store.as_ref(), &sha256_hex(&a)).await;

    // A retimed product's times move to the second it is ingested: B (the
    // next scan of the same circulations) must come at least a second after
    // A, or its tracks would claim A's identities (same vortex, same time).
    std::thread::sleep(Duration::from_millis(1100));
    std::fs::write(spool.join("A-again"), &a).unwrap();
    std::fs::write(spool.join("B"), &b).unwrap();
    std::fs::write(spool.join("C"), &b[..1000]).unwrap();
    std::fs::write(spool.join(".D"), &b[..10]).unwrap();
    let mut child = start(db, spool);
    wait_for(
        &child,
        &[
            &spool.join("done/A-again"),
            &spool.join("done/B"),
            &spool.join("failed/C"),
            &spool.join("failed/C.reason"),
        ],
    );
    child.kill();

    let entries = store.entries_after(0, 100_000).await.unwrap();
    assert_eq!(track_entries(&entries), 25 + 31);
    assert_eq!(
        decisions_of(store.as_ref(), &sha256_hex(&a)).await,
        a_decisions,
        "the repeat of A stored nothing"
    );
    assert!(
        store
            .radar_product(&sha256_hex(&b))
            .await
            .unwrap()
            .is_some()
    );
    let reason = std::fs::read_to_string(spool.join("failed/C.reason")).unwrap();
    assert!(reason.contains("message header block, byte 38"), "{reason}");
    assert!(spool.join(".D").exists(), "a dot-file is not read");
    assert_eq!(std::fs::read(spool.join("done/A-again")).unwrap(), a);
}
