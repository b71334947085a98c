//! Running dynamic checks: admission within the instance's bounds, one
//! background task per check (holding its lease), its sections checked in
//! turn on the blocking pool and each result stored as soon as it is done.
//! A store that refuses a result (the check was marked failed meanwhile)
//! ends the task: the blocking worker stops at its next section.

use crate::ops::dynamic::{
    SectionCheck, Simulator, check_section, section_inputs, sections_to_check, vortex_of,
};
use crate::service::app::Service;
use crate::service::dynamic::{CheckJob, DynamicReport, StoredSection, save};
use crate::store::{DynamicCheckRow, DynamicCheckState, StoreError, now_utc_millis};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A check's row and report as it goes.
struct Progress {
    row: DynamicCheckRow,
    report: DynamicReport,
    /// The ids of the sections to check, soonest window first.
    ids: Vec<String>,
}

impl Progress {
    /// Store the state and report; false when refused (the check was
    /// ended meanwhile).
    async fn save(
        &mut self,
        service: &Service,
        state: DynamicCheckState,
    ) -> Result<bool, StoreError> {
        save(service.store.as_ref(), &mut self.row, state, &self.report).await
    }

    /// End the check as failed, for `reason`.
    async fn fail(&mut self, service: &Service, reason: String) -> Result<bool, StoreError> {
        self.report.error = Some(reason);
        self.save(service, DynamicCheckState::Failed).await
    }
}

impl Service {
    /// Start `job` in the background.
    pub(crate) fn spawn_check(&self, job: CheckJob) {
        let service = self.clone();
        tokio::spawn(async move {
            let id = job.row.id;
            let lease = service.keep_lease(id);
            if let Err(e) = service.run_check(job, lease.ended()).await {
                tracing::error!(check = %id, error = %e, "dynamic check could not record its state");
            }
        });
    }

    /// Run `job`; `ended` is set when another instance ended the check.
    async fn run_check(&self, job: CheckJob, ended: Arc<AtomicBool>) -> Result<(), StoreError> {
        // The sections' ids only: their inputs (headings along the path) are
        // computed by the blocking worker.
        let ids: Vec<String> = sections_to_check(&job.network, &job.assessment)
            .iter()
            .map(|(s, _)| s.section_id.clone())
            .collect();
        let mut progress = Progress {
            report: DynamicReport {
                sections_total: ids.len(),
                unchecked: ids.clone(),
                ..DynamicReport::default()
            },
            row: job.row.clone(),
            ids,
        };
        let Some(_admission) = self.dynamic.admit() else {
            progress.report.error = Some(format!(
                "refused: {} dynamic checks are already running or waiting; the quasi-static decisions stand",
                self.dynamic.capacity
            ));
            tracing::warn!(check = %progress.row.id, "dynamic check refused: runner full");
            return progress
                .save(self, DynamicCheckState::Refused)
                .await
                .map(drop);
        };
        let _slot = self
            .dynamic
            .slots
            .acquire()
            .await
            .expect("the runner's semaphore is never closed");
        if !progress.save(self, DynamicCheckState::Running).await? {
            return Ok(());
        }
        self.check_sections(job, &mut progress, ended).await
    }

    /// Check every section in turn on one blocking task, which hands each
    /// result over as soon as it is done, so that escalations are stored
    /// early.
    async fn check_sections(
        &self,
        job: CheckJob,
        progress: &mut Progress,
        ended: Arc<AtomicBool>,
    ) -> Result<(), StoreError> {
        let CheckJob {
            track,
            network,
            assessment,
            stored,
            ..
        } = job;
        let left = (progress.row.deadline - now_utc_millis())
            .as_seconds_f64()
            .max(0.0);
        let deadline = Instant::now() + std::time::Duration::from_secs_f64(left);
        let Some(vortex) = vortex_of(&track, &assessment) else {
            return progress.save(self, DynamicCheckState::Done).await.map(drop);
        };
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(SectionCheck, usize)>();
        let config = self.config.clone();
        let worker = tokio::task::spawn_blocking(move || {
            let mut sim = Simulator::new(vortex, &config);
            for input in section_inputs(&track, &network, &assessment) {
                let mut keep_going = || !ended.load(Ordering::SeqCst) && Instant::now() < deadline;
                let check = check_section(&input, &mut sim, &mut keep_going);
                if tx.send((check, sim.simulations)).is_err() {
                    return;
                }
            }
        });
        while let Some((check, simulations)) = rx.recv().await {
            progress.report.simulations = simulations;
            if check.escalated && !self.escalate(progress, &stored, &check).await? {
                return Ok(());
            }
            progress.report.sections.push(check);
            let done = progress.report.sections.len();
            progress.report.unchecked = progress.ids[done..].to_vec();
            if !progress.save(self, DynamicCheckState::Running).await? {
                return Ok(());
            }
        }
        if let Err(e) = worker.await {
            let reason = format!("the dynamic check stopped: {e}");
            return progress.fail(self, reason).await.map(drop);
        }
        let (id, sections) = (progress.row.id, progress.ids.len());
        let (escalations, simulations) = (
            progress.report.escalations.len(),
            progress.report.simulations,
        );
        tracing::info!(check = %id, sections, escalations, simulations, "dynamic check done");
        progress.save(self, DynamicCheckState::Done).await.map(drop)
    }

    /// Store the escalation of one checked section; false when the check
    /// ended failed instead (recorded), or had been ended already (the
    /// escalation refused and logged).
    async fn escalate(
        &self,
        progress: &mut Progress,
        stored: &[StoredSection],
        check: &SectionCheck,
    ) -> Result<bool, StoreError> {
        let section_id = &check.section_id;
        let original = stored.iter().find(|s| {
            s.record
                .subject
                .section_id
                .as_ref()
                .is_some_and(|id| id == section_id.as_str())
        });
        let Some(original) = original else {
            progress
                .fail(self, format!("no stored decision for section {section_id}"))
                .await?;
            return Ok(false);
        };
        match self
            .append_escalation(progress.row.id, original, check)
            .await
        {
            Ok(Some(escalation)) => {
                progress.report.escalations.push(escalation);
                Ok(true)
            }
            Ok(None) => {
                tracing::error!(check = %progress.row.id, section = %section_id,
                    recommendation = ?check.recommendation,
                    "late escalation refused: the check was marked failed meanwhile; not stored, the section keeps its decisions");
                Ok(false)
            }
            Err(e) => {
                tracing::error!(check = %progress.row.id, section = %section_id, error = %e, "escalation could not be stored");
                progress.report.sections.push(check.clone());
                let reason = format!(
                    "the escalation of section {section_id} could not be stored ({e}); its status does not show it"
                );
                progress.fail(self, reason).await?;
                Ok(false)
            }
        }
    }
}
