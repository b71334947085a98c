//! The radar spool (`serve --radar-spool DIR`): a directory a radar data
//! feed writes NEXRAD Level-III products into, each file ingested once
//! (`service::radar`) and then moved to `DIR/done/`, or to `DIR/failed/`
//! with a `NAME.reason` file beside it saying why.
//!
//! - Partial files: a file whose name starts with `.` or ends in `.tmp`
//!   or `.part` is not read. A feed writes under such a name and renames
//!   the file when it is complete (rename is atomic within a file system),
//!   as LDM's `pqact FILE -close` into a temporary name or `rsync`'s
//!   dot-files do. A file written in place under its final name may be
//!   read half-written: it then fails to decode and is moved to `failed/`.
//! - Once each, across restarts: a file leaves the spool directory only
//!   after its product and tracks are stored. A crash (or SIGKILL) between
//!   storing and moving leaves it there; the next pass ingests it again,
//!   which, by the product's SHA-256, stores nothing new and answers from
//!   storage (`service::radar`), then moves it. A file still there at
//!   start is simply ingested.
//! - A database that is unavailable leaves the file in place for the next
//!   pass; any other refusal (the product does not decode or map, a track
//!   is invalid or too far from the clock, a conflict) is final: `failed/`.
//!
//! Files are taken in name order, one pass every poll period.
use crate::audit::record::Author;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::radar::Ingested;
use crate::service::submit::Origin;
use crate::store::StoreError;
use std::path::{Path, PathBuf};
use std::time::Duration;
use uuid::Uuid;

/// A spool directory and how to ingest from it.
#[derive(Debug, Clone)]
pub struct Spool {
    pub dir: PathBuf,
    /// Retime every product to now (historic products, drills).
    pub retime: bool,
    pub poll: Duration,
    /// This instance's spool id: the author of the decisions it causes.
    pub id: Uuid,
}

/// What became of one file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Ingested (newly, or again after an interrupted move): in `done/`.
    Done { repeat: bool, tracks: usize },
    /// Refused: in `failed/`, with the reason beside it.
    Failed(String),
    /// Not now (the database is unavailable): left in place.
    Later(String),
}

impl Spool {
    /// Create `done/` and `failed/` if they are missing.
    pub fn prepare(&self) -> std::io::Result<()> {
        std::fs::create_dir_all(self.dir.join("done"))?;
        std::fs::create_dir_all(self.dir.join("failed"))
    }

    /// The files ready to ingest, in name order.
    pub fn ready(&self) -> std::io::Result<Vec<PathBuf>> {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&self.dir)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let partial =
                name.starts_with('.') || name.ends_with(".tmp") || name.ends_with(".part");
            if !partial && entry.file_type()?.is_file() {
                files.push(entry.path());
            }
        }
        files.sort();
        Ok(files)
    }

    /// One pass: every ready file ingested and moved, storm-tracking
    /// products first; what became of each.
    pub async fn pass(&self, service: &Service) -> std::io::Result<Vec<(PathBuf, Outcome)>> {
        let mut out = Vec::new();
        for file in companions_first(self.ready()?) {
            let outcome = self.ingest(service, &file).await?;
            out.push((file, outcome));
        }
        Ok(out)
    }

    async fn ingest(&self, service: &Service, file: &Path) -> std::io::Result<Outcome> {
        let name = file
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let bytes = tokio::fs::read(file).await?;
        let origin = Origin {
            author: Author::RadarSpool {
                radar_spool: self.id,
            },
            request_id: Some(format!("radar-spool:{name}")),
            radar: None,
        };
        let outcome = match service.ingest(origin, bytes, self.retime).await {
            Ok(ingested) => Outcome::Done {
                repeat: matches!(ingested, Ingested::Repeat(_)),
                tracks: ingested.response().tracks.len(),
            },
            Err(ServiceError::Store(e @ StoreError::Unavailable(_))) => {
                Outcome::Later(e.to_string())
            }
            Err(e) => Outcome::Failed(e.to_string()),
        };
        match &outcome {
            Outcome::Done { repeat, tracks } => {
                move_to(file, &self.dir.join("done"), &name)?;
                tracing::info!(file = %name, repeat, tracks, "radar spool: product ingested");
            }
            Outcome::Failed(reason) => {
                let target = move_to(file, &self.dir.join("failed"), &name)?;
                let mut reason_file = target.into_os_string();
                reason_file.push(".reason");
                std::fs::write(reason_file, format!("{reason}\n"))?;
                tracing::warn!(file = %name, reason, "radar spool: product refused");
            }
            Outcome::Later(reason) => {
                tracing::warn!(file = %name, reason, "radar spool: left for the next pass");
            }
        }
        Ok(outcome)
    }
}

/// Move `file` into `dir` as `name`, or `name.N` (N = 1, 2, …) when a file
/// of that name is there already (a feed may reuse names); the new path.
/// The files of a pass in the order they are ingested: the storm-tracking
/// products (58) first, so that the MDA and TVS products of their scan are
/// mapped with them (`docs/radar.md`, companion), then the others; each
/// group in name order.
fn companions_first(files: Vec<PathBuf>) -> Vec<PathBuf> {
    let (first, rest): (Vec<_>, Vec<_>) = files.into_iter().partition(|f| storm_tracking(f));
    first.into_iter().chain(rest).collect()
}

/// Whether a file reads as a storm-tracking product (one that does not
/// read is not, and fails in its turn).
fn storm_tracking(file: &Path) -> bool {
    std::fs::read(file)
        .ok()
        .and_then(|b| crate::radar::level3::decode(&b).ok())
        .is_some_and(|p| p.description.product_code == 58)
}

fn move_to(file: &Path, dir: &Path, name: &str) -> std::io::Result<PathBuf> {
    let mut target = dir.join(name);
    let mut n = 1;
    while target.exists() {
        target = dir.join(format!("{name}.{n}"));
        n += 1;
    }
    std::fs::rename(file, &target)?;
    Ok(target)
}

/// Run the spool on this instance: a pass every poll period, the first
/// at once; a pass that fails (the directory unreadable) is logged and
/// tried again next period.
pub fn spawn(service: Service, spool: Spool) -> std::io::Result<tokio::task::JoinHandle<()>> {
    spool.prepare()?;
    Ok(tokio::spawn(async move {
        tracing::info!(radar_spool = %spool.id, dir = %spool.dir.display(), retime = spool.retime, "radar spool started");
        let mut ticks = tokio::time::interval(spool.poll);
        ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            ticks.tick().await;
            if let Err(e) = spool.pass(&service).await {
                tracing::error!(error = %e, "radar spool pass failed; retrying next period");
            }
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dot, `.tmp` and `.part` files and directories are not ready; the
    /// rest are, in name order.
    #[test]
    fn partial_files_are_not_ready() {
        let dir = tempfile::tempdir().unwrap();
        let spool = Spool {
            dir: dir.path().to_path_buf(),
            retime: false,
            poll: Duration::from_secs(1),
            id: Uuid::nil(),
        };
        spool.prepare().unwrap();
        for name in ["b", "a", ".c", "d.tmp", "e.part"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        let ready: Vec<String> = spool
            .ready()
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(ready, ["a", "b"]);
    }

    /// A name already in the target directory gets a numbered suffix.
    #[test]
    fn a_reused_name_is_kept_apart() {
        let dir = tempfile::tempdir().unwrap();
        for i in 0..3 {
            let f = dir.path().join("in");
            std::fs::write(&f, [i]).unwrap();
            let done = dir.path().join("done");
            std::fs::create_dir_all(&done).unwrap();
            move_to(&f, &done, "p").unwrap();
        }
        for (name, byte) in [("p", 0u8), ("p.1", 1), ("p.2", 2)] {
            assert_eq!(
                std::fs::read(dir.path().join("done").join(name)).unwrap(),
                [byte]
            );
        }
    }
}
