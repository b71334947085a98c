//! Append-only tables refuse every statement that would change or remove a
//! stored row, on both backends, whoever runs it (issue 13, storage and
//! integrity). The statements run on a plain connection of the test's own,
//! as a tester with database access would, not through the service: on
//! SQLite that connection has `recursive_triggers` off, SQLite's default.
//!
//! Each statement is a template over a table: a new append-only table is
//! one line of [`APPEND_ONLY`]. The same templates run on a table the
//! service changes in place ([`MUTABLE`]) and succeed there, which shows
//! that each is valid SQL that changes rows when nothing refuses it.

mod common;

use tornado_guard::audit::entry::TrackEntry;

use common::{TestDb, decision_record, raw_execute};
use tornado_guard::audit::StoredDecision;
use tornado_guard::audit::product_entry::RadarProductEntry;
use tornado_guard::store::{
    self, DynamicCheckState, MasterKind, MasterRecord, MasterWrite, ProductAppend, RadarProductRow,
    Store, StoreError, TrackReceipt, now_utc_millis,
};

/// A table, its primary key, and a text column a tamperer would change.
struct Table {
    name: &'static str,
    key: &'static str,
    column: &'static str,
}

/// Every table whose rows are never changed or removed.
const APPEND_ONLY: &[Table] = &[
    Table {
        name: "decisions",
        key: "seq",
        column: "record",
    },
    Table {
        name: "vortex_tracks",
        key: "radar_id, vortex_id, observed_at",
        column: "response",
    },
    Table {
        name: "master_data",
        key: "kind, id, version",
        column: "body",
    },
    Table {
        name: "radar_products",
        key: "sha256",
        column: "mapping_config",
    },
];

/// A table the service updates in place (the control).
const MUTABLE: Table = Table {
    name: "dynamic_checks",
    key: "id",
    column: "report",
};

/// Which backends a statement form exists on.
#[derive(Clone, Copy, PartialEq)]
enum On {
    Both,
    Sqlite,
    Postgres,
}

/// Every way we know to change or remove a row; `{t}` is the table, `{k}`
/// its primary key, `{c}` the column. Statements that remove rows come
/// last, so that the control table still has rows for the others.
const BYPASSES: &[(On, &str)] = &[
    (On::Both, "UPDATE {t} SET {c} = 'tampered'"),
    (
        On::Both,
        "INSERT INTO {t} SELECT * FROM {t} WHERE true ON CONFLICT ({k}) DO UPDATE SET {c} = 'tampered'",
    ),
    // REPLACE deletes the conflicting row without firing DELETE triggers
    // (recursive_triggers is off on this connection).
    (
        On::Sqlite,
        "CREATE TEMP TABLE copy AS SELECT * FROM {t}; UPDATE copy SET {c} = 'tampered'; \
         INSERT OR REPLACE INTO {t} SELECT * FROM copy",
    ),
    (
        On::Sqlite,
        "CREATE TEMP TABLE copy AS SELECT * FROM {t}; UPDATE copy SET {c} = 'tampered'; \
         REPLACE INTO {t} SELECT * FROM copy",
    ),
    (
        On::Sqlite,
        "PRAGMA recursive_triggers = ON; CREATE TEMP TABLE copy AS SELECT * FROM {t}; \
         UPDATE copy SET {c} = 'tampered'; REPLACE INTO {t} SELECT * FROM copy",
    ),
    (On::Sqlite, "UPDATE OR REPLACE {t} SET {c} = 'tampered'"),
    (On::Sqlite, "UPDATE OR IGNORE {t} SET {c} = 'tampered'"),
    (
        On::Postgres,
        "MERGE INTO {t} USING (SELECT 1) AS source ON true WHEN MATCHED THEN UPDATE SET {c} = 'tampered'",
    ),
    (
        On::Postgres,
        "MERGE INTO {t} USING (SELECT 1) AS source ON true WHEN MATCHED THEN DELETE",
    ),
    (On::Sqlite, "DELETE FROM {t}"),
    (On::Postgres, "DELETE FROM {t}"),
    (On::Postgres, "TRUNCATE {t}"),
    (On::Postgres, "TRUNCATE {t} CASCADE"),
];

/// Statements for one table only: a REPLACE that meets the stored row on
/// another unique key than the primary key (a decision's id and hash,
/// under a new seq).
const TABLE_BYPASSES: &[(On, &str, &str)] = &[(
    On::Sqlite,
    "decisions",
    "CREATE TEMP TABLE copy AS SELECT * FROM decisions; \
     UPDATE copy SET seq = seq + 1000, record = 'tampered'; \
     INSERT OR REPLACE INTO decisions SELECT * FROM copy",
)];

fn statements(db: &TestDb, table: &Table) -> Vec<String> {
    let backend = match db {
        TestDb::Sqlite { .. } => On::Sqlite,
        TestDb::Postgres { .. } => On::Postgres,
    };
    let fill = |sql: &str| {
        sql.replace("{t}", table.name)
            .replace("{k}", table.key)
            .replace("{c}", table.column)
    };
    let general = BYPASSES
        .iter()
        .filter(|(on, _)| *on == On::Both || *on == backend)
        .map(|(_, sql)| fill(sql));
    let specific = TABLE_BYPASSES
        .iter()
        .filter(|(on, name, _)| *on == backend && *name == table.name)
        .map(|(_, _, sql)| sql.to_string());
    // The removals stay last.
    let (removals, changes): (Vec<String>, Vec<String>) = general
        .chain(specific)
        .partition(|sql| sql.starts_with("DELETE") || sql.starts_with("TRUNCATE"));
    changes.into_iter().chain(removals).collect()
}

/// What the store holds of the guarded tables, through the store's API.
#[derive(Debug, PartialEq)]
struct Stored {
    decisions: Vec<StoredDecision>,
    receipt: Option<TrackReceipt>,
    master: Vec<MasterRecord>,
    first_version: Option<MasterRecord>,
    radar_product: Option<(RadarProductRow, RadarProductEntry)>,
}

async fn stored(s: &dyn Store, receipt: &TrackReceipt, first_hash: &str) -> Stored {
    Stored {
        decisions: common::stored_decisions(s, 0, 1000).await,
        receipt: s
            .track_receipt(&receipt.radar_id, &receipt.vortex_id, receipt.observed_at)
            .await
            .unwrap(),
        master: s.list_current_master(MasterKind::Line).await.unwrap(),
        first_version: s
            .master_by_hash(MasterKind::Line, "L", first_hash)
            .await
            .unwrap(),
        radar_product: s.radar_product(&radar_product().row.sha256).await.unwrap(),
    }
}

/// A stored radar product with its chain entry and no tracks (the bytes
/// need not decode: the table is about storage).
fn radar_product() -> ProductAppend {
    let bytes = b"SDUS33 KLOT 210422".to_vec();
    let row = RadarProductRow {
        sha256: tornado_guard::canonical::sha256_hex(&bytes),
        product: bytes,
        product_code: 141,
        radar_id: "nexrad:LOT".into(),
        volume_scan_time: time::macros::datetime!(2026-12-13 10:00 UTC),
        mapping_config: "{}".into(),
        retimed_by_s: 0,
        received_at: time::macros::datetime!(2026-12-13 10:00:05 UTC),
    };
    let entry = RadarProductEntry {
        id: uuid::Uuid::new_v4(),
        created_at: row.received_at,
        product_sha256: row.sha256.clone(),
        product_code: row.product_code,
        radar_id: row.radar_id.clone(),
        volume_scan_time: row.volume_scan_time,
        retimed_by_s: 0,
        mapping: Default::default(),
        companion_sha256: None,
        tracks: Some(Vec::new()),
        actor: None,
        request_id: None,
        backfilled: false,
    };
    ProductAppend {
        row,
        entry,
        tracks: Vec::new(),
    }
}

fn receipt() -> (TrackReceipt, TrackEntry) {
    common::receipt_with_entry(
        time::macros::datetime!(2026-12-13 10:00 UTC),
        now_utc_millis(),
    )
}

/// Store two versions of line `L` (bodies `{"n":1}`, `{"n":2}`); the first's hash.
async fn two_versions(s: &dyn Store) -> String {
    let mut previous: Option<String> = None;
    let mut first = None;
    for n in 1..=2 {
        let body = format!("{{\"n\":{n}}}");
        let hash = tornado_guard::canonical::sha256_hex(&body);
        s.put_master(&MasterWrite {
            kind: MasterKind::Line,
            id: "L",
            body: &body,
            content_hash: &hash,
            expected_hash: previous.as_deref(),
            section_ids: &[],
            created_at: now_utc_millis(),
            created_by: uuid::Uuid::new_v4(),
        })
        .await
        .unwrap();
        first.get_or_insert_with(|| hash.clone());
        previous = Some(hash);
    }
    first.unwrap()
}

on_both_backends!(
    append_only_tables_refuse_every_bypass,
    a_stored_key_is_a_conflict_not_a_replacement
);

async fn append_only_tables_refuse_every_bypass(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let (r, entry) = receipt();
    let records = [
        decision_record("S1", "STOP"),
        decision_record("S2", "CONTINUE"),
    ];
    s.append_decisions(&records, Some((&r, &entry)))
        .await
        .unwrap();
    let first_hash = two_versions(s.as_ref()).await;
    s.append_radar_product(&radar_product()).await.unwrap();
    let now = now_utc_millis();
    s.insert_dynamic_check(&store::DynamicCheckRow {
        id: uuid::Uuid::new_v4(),
        radar_id: "R1".into(),
        vortex_id: "V1".into(),
        observed_at: r.observed_at,
        state: DynamicCheckState::Queued,
        created_at: now,
        updated_at: now,
        deadline: now + time::Duration::seconds(600),
        lease_until: None,
        report: "{}".into(),
    })
    .await
    .unwrap();
    let before = stored(s.as_ref(), &r, &first_hash).await;
    assert_eq!(before.decisions.len(), 2);
    assert_eq!(before.master.len(), 1);
    assert!(before.receipt.is_some() && before.first_version.is_some());
    assert!(before.radar_product.is_some());

    for table in APPEND_ONLY {
        for sql in statements(db, table) {
            match raw_execute(db, &sql).await {
                Ok(n) => panic!("`{sql}` was accepted ({n} rows)"),
                // PostgreSQL checks a TRUNCATE of `decisions` against the
                // foreign key from `lost_vortex_sections` before any trigger.
                Err(e) => assert!(
                    e.to_string().contains("append-only")
                        || (sql.starts_with("TRUNCATE") && e.to_string().contains("foreign key")),
                    "`{sql}`: {e}"
                ),
            }
        }
    }
    assert_eq!(stored(s.as_ref(), &r, &first_hash).await, before);

    // The control: the same statements run on a table changed in place.
    let control = statements(db, &MUTABLE);
    assert!(control.len() >= 3);
    for sql in control {
        raw_execute(db, &sql)
            .await
            .unwrap_or_else(|e| panic!("`{sql}` is not valid on {}: {e}", MUTABLE.name));
    }
}

/// The service's own insert of a receipt or decision already stored (a
/// concurrent retry of the same track) is a conflict it answers from the
/// stored receipt, as before the schema refused replacing inserts; nothing
/// is written.
async fn a_stored_key_is_a_conflict_not_a_replacement(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let (r, entry) = receipt();
    s.append_decisions(&[decision_record("S1", "STOP")], Some((&r, &entry)))
        .await
        .unwrap();
    let again = s
        .append_decisions(&[decision_record("S1", "CONTINUE")], Some((&r, &entry)))
        .await;
    assert!(matches!(again, Err(StoreError::Conflict(_))), "{again:?}");
    let d = common::stored_decisions(s.as_ref(), 0, 1000).await;
    assert_eq!(d.len(), 1);
    // The same decision id again (a new receipt): a conflict too.
    let (mut other, mut other_entry) = receipt();
    other.vortex_id = "V2".into();
    other_entry.vortex_id = "V2".into();
    let mut dup = decision_record("S1", "CONTINUE");
    dup.id = d[0].index.id;
    let again = s
        .append_decisions(&[dup], Some((&other, &other_entry)))
        .await;
    assert!(matches!(again, Err(StoreError::Conflict(_))), "{again:?}");
    assert_eq!(common::stored_decisions(s.as_ref(), 0, 1000).await, d);
    // A radar product stored again (a new entry id): a conflict, and the
    // chain keeps the one entry of the first.
    let product = radar_product();
    s.append_radar_product(&product).await.unwrap();
    let chain = s.entries_after(0, 1000).await.unwrap().len();
    let again = s.append_radar_product(&radar_product()).await;
    assert!(matches!(again, Err(StoreError::Conflict(_))), "{again:?}");
    assert_eq!(s.entries_after(0, 1000).await.unwrap().len(), chain);
}
