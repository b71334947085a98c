//! Running dynamic checks: admission within the instance's bounds, one
//! background task per check, its sections checked in turn on the blocking
//! pool and each result stored as soon as it is done.

use crate::ops::dynamic::{
    SectionCheck, Simulator, check_section, section_inputs, sections_to_check, vortex_of,
};
use crate::service::app::Service;
use crate::service::dynamic::{CheckJob, DynamicReport, StoredSection, save};
use crate::store::{DynamicCheckRow, DynamicCheckState, StoreError, now_utc_millis};
use std::time::Instant;

/// A check's row and report as it goes.
struct Progress {
    row: DynamicCheckRow,
    report: DynamicReport,
    /// The ids of the sections to check, soonest window first.
    ids: Vec<String>,
}

impl Progress {
    async fn save(
        &mut self,
        service: &Service,
        state: DynamicCheckState,
    ) -> Result<(), StoreError> {
        save(service.store.as_ref(), &mut self.row, state, &self.report).await
    }

    /// End the check as failed, for `reason`.
    async fn fail(&mut self, service: &Service, reason: String) -> Result<(), StoreError> {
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
            if let Err(e) = service.run_check(job).await {
                tracing::error!(check = %id, error = %e, "dynamic check could not record its state");
            }
        });
    }

    async fn run_check(&self, job: CheckJob) -> Result<(), StoreError> {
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
            return progress.save(self, DynamicCheckState::Refused).await;
        };
        let _slot = self
            .dynamic
            .slots
            .acquire()
            .await
            .expect("the runner's semaphore is never closed");
        progress.save(self, DynamicCheckState::Running).await?;
        self.check_sections(job, &mut progress).await
    }

    /// Check every section in turn on one blocking task, which hands each
    /// result over as soon as it is done, so that escalations are stored
    /// early.
    async fn check_sections(
        &self,
        job: CheckJob,
        progress: &mut Progress,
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
            return progress.save(self, DynamicCheckState::Done).await;
        };
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(SectionCheck, usize)>();
        let config = self.config.clone();
        let worker = tokio::task::spawn_blocking(move || {
            let mut sim = Simulator::new(vortex, &config);
            for input in section_inputs(&track, &network, &assessment) {
                let check = check_section(&input, &mut sim, &mut || Instant::now() < deadline);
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
            progress.save(self, DynamicCheckState::Running).await?;
        }
        if let Err(e) = worker.await {
            return progress
                .fail(self, format!("the dynamic check stopped: {e}"))
                .await;
        }
        let (id, sections) = (progress.row.id, progress.ids.len());
        let (escalations, simulations) = (
            progress.report.escalations.len(),
            progress.report.simulations,
        );
        tracing::info!(check = %id, sections, escalations, simulations, "dynamic check done");
        progress.save(self, DynamicCheckState::Done).await
    }

    /// Store the escalation of one checked section; false when the check
    /// ended failed instead (recorded).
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
            Ok(escalation) => {
                progress.report.escalations.push(escalation);
                Ok(true)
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
