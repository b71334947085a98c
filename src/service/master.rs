//! Master data (`operations.md` §1): lines with their sections and rolling
//! stock types. Administrators write; every role reads. Every version is
//! kept; a document is stored as RFC 8785 canonical JSON under its SHA-256,
//! and replacing one needs the hash of the version the writer read.

use crate::access::Role;
use crate::canonical::{canonical_json, sha256_hex};
use crate::ids::SectionId;
use crate::ops::line::{ID_RULE, Line, Section, valid_id};
use crate::physics::coefficients::FieldError;
use crate::physics::rolling_stock::RollingStock;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::parse_master;
use crate::store::{MasterKind, MasterPut, MasterRecord, MasterWrite, now_utc_millis};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// A stored version and its document.
#[derive(Debug, Clone)]
pub struct Versioned<T> {
    pub record: MasterRecord,
    pub document: T,
}

/// What writing a document did.
#[derive(Debug, Clone)]
pub struct Written<T> {
    /// A new document (not a new version of one).
    pub created: bool,
    pub version: Versioned<T>,
}

/// A section as it is in the current version of its line.
#[derive(Debug, Clone)]
pub struct SectionOfLine {
    /// The line version it belongs to.
    pub line: MasterRecord,
    pub section: Section,
}

impl Service {
    /// Create or replace line `id` with all its sections (administrators):
    /// validated as a whole, every rolling stock it names must be stored.
    /// `expected_hash` is the content hash of the version the writer read
    /// (None: it believes the line does not exist).
    pub async fn put_line(
        &self,
        actor: &Actor,
        id: &str,
        line: Line,
        expected_hash: Option<&str>,
    ) -> Result<Written<Line>, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        line.validate().map_err(ServiceError::Invalid)?;
        self.check_rolling_stock_exists(&line).await?;
        let section_ids: Vec<String> = line.features.iter().map(|s| s.id.clone()).collect();
        let write = Document {
            kind: MasterKind::Line,
            id,
            expected_hash,
            section_ids: &section_ids,
        };
        self.put_document(actor, write, line).await
    }

    /// Create or replace rolling stock type `id` (administrators): validated
    /// as a whole; its `id` must be `id`.
    pub async fn put_rolling_stock(
        &self,
        actor: &Actor,
        id: &str,
        vehicle: RollingStock,
        expected_hash: Option<&str>,
    ) -> Result<Written<RollingStock>, ServiceError> {
        actor.require(&[Role::Admin])?;
        check_id(id)?;
        let mut problems = vehicle.validate();
        if vehicle.id != id {
            problems.push(FieldError::new(
                "/id",
                format!("must equal the id in the path (`{id}`)"),
            ));
        }
        if !problems.is_empty() {
            return Err(ServiceError::Invalid(problems));
        }
        let write = Document {
            kind: MasterKind::RollingStock,
            id,
            expected_hash,
            section_ids: &[],
        };
        self.put_document(actor, write, vehicle).await
    }

    /// The current version of line `id` (any role).
    pub async fn line(&self, _actor: &Actor, id: &str) -> Result<Versioned<Line>, ServiceError> {
        self.current(MasterKind::Line, id).await
    }

    /// The current version of rolling stock type `id` (any role).
    pub async fn rolling_stock(
        &self,
        _actor: &Actor,
        id: &str,
    ) -> Result<Versioned<RollingStock>, ServiceError> {
        self.current(MasterKind::RollingStock, id).await
    }

    /// Every current version of a kind, by id, without the documents (any role).
    pub async fn master_versions(
        &self,
        _actor: &Actor,
        kind: MasterKind,
    ) -> Result<Vec<MasterRecord>, ServiceError> {
        Ok(self.store.list_current_master(kind).await?)
    }

    /// Section `id` in the current version of its line (any role).
    pub async fn section(
        &self,
        actor: &Actor,
        id: &SectionId,
    ) -> Result<SectionOfLine, ServiceError> {
        let missing = || ServiceError::NotFound(format!("no section `{id}`"));
        let line_id = self.store.section_line(id).await?.ok_or_else(missing)?;
        let Versioned { record, document } = self.line(actor, line_id.as_str()).await?;
        let section = document
            .features
            .into_iter()
            .find(|s| s.id == id.as_str())
            .ok_or_else(missing)?;
        Ok(SectionOfLine {
            line: record,
            section,
        })
    }

    /// Every rolling stock id a section names must be stored.
    async fn check_rolling_stock_exists(&self, line: &Line) -> Result<(), ServiceError> {
        let mut problems = Vec::new();
        for (i, section) in line.features.iter().enumerate() {
            for (j, stock) in section.properties.rolling_stock.iter().enumerate() {
                if self
                    .store
                    .current_master(MasterKind::RollingStock, stock)
                    .await?
                    .is_none()
                {
                    problems.push(FieldError::new(
                        format!("/features/{i}/properties/rolling_stock/{j}"),
                        format!("no rolling stock `{stock}` is stored; create it first"),
                    ));
                }
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(ServiceError::Invalid(problems))
        }
    }

    /// Store a validated document as a new version: canonical JSON, hash,
    /// precondition.
    async fn put_document<T: Serialize>(
        &self,
        actor: &Actor,
        write: Document<'_>,
        document: T,
    ) -> Result<Written<T>, ServiceError> {
        let body = canonical_json(&document).map_err(ServiceError::internal)?;
        let content_hash = sha256_hex(&body);
        let outcome = self
            .store
            .put_master(&MasterWrite {
                kind: write.kind,
                id: write.id,
                body: &body,
                content_hash: &content_hash,
                expected_hash: write.expected_hash,
                section_ids: write.section_ids,
                created_at: now_utc_millis(),
                created_by: actor.token_id,
            })
            .await?;
        if !matches!(outcome, MasterPut::Unchanged(_)) {
            tracing::info!(kind = write.kind.as_str(), id = write.id, version = outcome.record().version, hash = %content_hash, by = %actor.token_id, "master data stored");
        }
        Ok(Written {
            created: matches!(outcome, MasterPut::Created(_)),
            version: Versioned {
                record: outcome.record().clone(),
                document,
            },
        })
    }

    /// The current version of a document, or not found.
    async fn current<T: DeserializeOwned>(
        &self,
        kind: MasterKind,
        id: &str,
    ) -> Result<Versioned<T>, ServiceError> {
        let record = self.store.current_master(kind, id).await?.ok_or_else(|| {
            ServiceError::NotFound(format!("no {} `{id}`", kind.as_str().replace('_', " ")))
        })?;
        Ok(Versioned {
            document: parse_master(&record)?,
            record,
        })
    }
}

/// The id a document is written under must be a plain identifier.
fn check_id(id: &str) -> Result<(), ServiceError> {
    if valid_id(id) {
        Ok(())
    } else {
        Err(ServiceError::InvalidId(ID_RULE.into()))
    }
}

/// Which document a write is of, and its precondition.
struct Document<'a> {
    kind: MasterKind,
    id: &'a str,
    expected_hash: Option<&'a str>,
    /// For a line: the ids of its sections (each may belong to one line only).
    section_ids: &'a [String],
}
