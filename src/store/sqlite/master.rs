//! The SQLite side of a master-data write (`Store::put_master`): the new
//! version of a line or rolling stock under its precondition, its chain
//! entry, and which line owns each section, all on the caller's
//! transaction.

use crate::store::model::{MasterKind, MasterPut, MasterRecord, MasterWrite, StoreError};
use crate::store::shared::{check_precondition, master_entry, prepare_entry};
use crate::store::sqlite::chain;
use crate::store::sqlite::rows::SortableTime;
use sqlx::SqliteConnection;

/// Writes `write` as the next version of its document on `conn` (a write
/// transaction the caller commits), or answers `Unchanged` when its content
/// is the current version's.
pub(super) async fn put_on(
    conn: &mut SqliteConnection,
    write: &MasterWrite<'_>,
) -> Result<MasterPut, StoreError> {
    let current = chain::current_master_on(&mut *conn, write.kind, write.id).await?;
    check_precondition(current.as_ref(), write)?;
    if let Some(c) = current
        .as_ref()
        .filter(|c| c.content_hash == write.content_hash)
    {
        return Ok(MasterPut::Unchanged(c.clone()));
    }
    for section in write.section_ids {
        let owner: Option<String> = sqlx::query_scalar(
            "SELECT line_id FROM section_owner WHERE section_id = ? AND line_id <> ?",
        )
        .bind(section)
        .bind(write.id)
        .fetch_optional(&mut *conn)
        .await?;
        if let Some(owner) = owner {
            return Err(StoreError::Conflict(format!(
                "section `{section}` belongs to line `{owner}`"
            )));
        }
    }
    let record = MasterRecord {
        id: write.id.to_string(),
        version: current.as_ref().map_or(1, |c| c.version + 1),
        content_hash: write.content_hash.to_string(),
        body: write.body.to_string(),
        created_at: write.created_at,
        created_by: write.created_by,
    };
    sqlx::query(
        "INSERT INTO master_data (kind, id, version, content_hash, body, created_at, created_by) \
         VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(write.kind.as_str())
    .bind(&record.id)
    .bind(record.version)
    .bind(&record.content_hash)
    .bind(&record.body)
    .bind(SortableTime(record.created_at))
    .bind(record.created_by.to_string())
    .execute(&mut *conn)
    .await?;
    chain::append_entries(
        &mut *conn,
        vec![prepare_entry(&master_entry(write, record.version))],
    )
    .await?;
    if write.kind == MasterKind::Line {
        sqlx::query("DELETE FROM section_owner WHERE line_id = ?")
            .bind(write.id)
            .execute(&mut *conn)
            .await?;
        for section in write.section_ids {
            sqlx::query("INSERT INTO section_owner (section_id, line_id) VALUES (?, ?)")
                .bind(section)
                .bind(write.id)
                .execute(&mut *conn)
                .await?;
        }
    }
    Ok(match current {
        None => MasterPut::Created(record),
        Some(_) => MasterPut::Updated(record),
    })
}
