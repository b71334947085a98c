//! Where the dynamic check of a section's governing decision stands
//! (issues 13 and 17): running, failed, incomplete or complete for that
//! section, with the check's id and the reason.
//!
//! A check is registered per track (radar, vortex, observation time), the
//! track whose quasi-static decisions it may amend; the governing decision
//! of a section, a recommendation or an escalation, names that track. The
//! state is read from the check's row (`dynamic_checks`) and its report,
//! the same way on the one-query read and the reference computation. The
//! rows change as the check runs and keep no history, so a status as known
//! at an earlier time (`as_of`) shows no check: its state then is not known.

use crate::ids::{RadarId, VortexId};
use crate::ops::status::{CheckState, GoverningCheck, SectionStatus};
use crate::service::dynamic::DynamicReport;
use crate::service::error::ServiceError;
use crate::store::{DynamicCheckRow, DynamicCheckState, Store};
use std::collections::BTreeMap;
use time::OffsetDateTime;

/// The track a check is registered for.
type Track = (RadarId, VortexId, OffsetDateTime);

/// Set `dynamic_check` of each of `statuses` (computed with everything
/// stored) from the check of its governing decision's track, each check
/// read once.
pub async fn attach_checks(
    store: &dyn Store,
    statuses: &mut [SectionStatus],
) -> Result<(), ServiceError> {
    let mut checks: BTreeMap<Track, Option<(DynamicCheckRow, DynamicReport)>> = BTreeMap::new();
    for status in statuses.iter_mut() {
        let Some(g) = &status.governing else { continue };
        let track = (g.radar_id.clone(), g.vortex_id.clone(), g.observed_at);
        if !checks.contains_key(&track) {
            let row = store
                .dynamic_check_of_track(&track.0, &track.1, track.2)
                .await?;
            let read = row.map(|r| report_of(&r).map(|report| (r, report)));
            checks.insert(track.clone(), read.transpose()?);
        }
        status.dynamic_check = checks[&track]
            .as_ref()
            .map(|(row, report)| section_check(row, report, status.section_id.as_str()));
    }
    Ok(())
}

fn report_of(row: &DynamicCheckRow) -> Result<DynamicReport, ServiceError> {
    serde_json::from_str(&row.report).map_err(ServiceError::internal)
}

/// The check `row` (with its `report`) as it stands for `section_id`: the
/// section's own result once it has one (complete, or incomplete with its
/// reasons); otherwise running while the check is queued or running,
/// failed with the check's error when it failed or was refused, incomplete
/// when it ended without reaching the section, and not needed when the
/// section was not one to check (STOP already, or in a tunnel).
pub fn section_check(
    row: &DynamicCheckRow,
    report: &DynamicReport,
    section_id: &str,
) -> GoverningCheck {
    let own = report.sections.iter().find(|s| s.section_id == section_id);
    let unchecked = report.unchecked.iter().any(|s| s == section_id);
    let (state, reason) = match (own, row.state) {
        (Some(s), _) if s.complete => (CheckState::Complete, None),
        (Some(s), _) => (CheckState::Incomplete, Some(s.reasons.join("; "))),
        (None, DynamicCheckState::Queued | DynamicCheckState::Running) => {
            (CheckState::Running, None)
        }
        (None, DynamicCheckState::Failed | DynamicCheckState::Refused) => {
            (CheckState::Failed, report.error.clone())
        }
        (None, DynamicCheckState::Done) if unchecked => (
            CheckState::Incomplete,
            Some("not reached: the check ended before this section".into()),
        ),
        (None, DynamicCheckState::Done) => (CheckState::NotNeeded, None),
    };
    GoverningCheck {
        check_id: row.id,
        state,
        reason,
    }
}
