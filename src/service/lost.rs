//! The stale-track alarm and the lost-vortex watch (`operations.md` §4) as
//! a use case: one pass at a time `now`, run every `lost_watch_period_s` by
//! the server (`crate::server::spawn_vortex_watch`) on every instance.
//!
//! A pass asks the store for the vortices whose newest scan is older than
//! `stale_after` and whose decisions of that scan are still in force (not
//! released, window not ended; a newer scan would be the newest one). Each
//! such vortex raises the stale alarm once per staleness on this instance
//! ([`crate::service::vortex_watch`]; delivery to dispatch systems is a
//! separate matter). A vortex unseen for longer than
//! `lost_after` is lost, unless its last scan said it dissipated: every
//! section inside its corridor grown to now + one period, and every section
//! of a decision of that scan, gets a lost-vortex decision
//! ([`crate::ops::lost`]): at least the restriction its decision there
//! gave, never CONTINUE, window open from now. The store writes each
//! (radar, vortex, scan, section) once whichever instance finds it, and
//! never again once a dispatcher has released it; a newer scan supersedes
//! them like any decision of the vortex.

use crate::audit::record::{
    DecisionRecord, KeptDecision, LostContext, LostInputs, RecordBody, Verdict,
};
use crate::audit::{DecisionKind, StoredDecision, record_time};
use crate::ops::assess::DataVersion;
use crate::ops::config::DecisionConfig;
use crate::ops::lost::{assess_lost_section, grown_corridor_sections, unseen_for};
use crate::ops::track::{TrackStatus, VortexTrack};
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::CachedNetwork;
use crate::service::pool::blocking;
use crate::store::UnseenVortex;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use time::{Duration, OffsetDateTime};
use uuid::Uuid;

/// What one pass found and did.
#[derive(Debug, Default)]
pub struct WatchPass {
    /// Vortices stale at the pass's time, lost ones included.
    pub stale: Vec<UnseenVortex>,
    /// Stale vortices alarmed for the first time in this pass.
    pub alarmed: Vec<UnseenVortex>,
    /// Lost vortices (not dissipated).
    pub lost: Vec<UnseenVortex>,
    /// The lost-vortex decisions this pass stored.
    pub stored: Vec<StoredDecision>,
    /// Lost vortices whose decisions could not be written, with why; the
    /// next pass tries again.
    pub failed: Vec<(UnseenVortex, String)>,
}

/// The last scan's decision for one section that a loss keeps in force.
struct Kept {
    decision: KeptDecision,
    rolling_stock: Vec<DataVersion>,
}

impl Service {
    /// One pass of the watch at `now`.
    pub async fn watch_vortices(&self, now: OffsetDateTime) -> Result<WatchPass, ServiceError> {
        let config = self.config.clone();
        let stale_since = now - Duration::seconds_f64(config.stale_after_s);
        let stale = self.store.unseen_vortices(stale_since, now).await?;
        crate::service::dynamic_events::report_stale(self.store.as_ref(), &stale).await;
        let mut pass = WatchPass {
            alarmed: self.watch.alarm(&stale, now),
            ..WatchPass::default()
        };
        for v in &stale {
            if !unseen_for(v.newest_scan, now, config.lost_after_s()) {
                continue;
            }
            match self.write_loss(v, now).await {
                Ok(None) => {}
                Ok(Some(stored)) => {
                    pass.lost.push(v.clone());
                    pass.stored.extend(stored);
                }
                Err(e) => {
                    tracing::error!(radar = %v.radar_id, vortex = %v.vortex_id, error = %e,
                        "lost vortex: its decisions could not be written; retrying next pass");
                    pass.lost.push(v.clone());
                    pass.failed.push((v.clone(), e.to_string()));
                }
            }
        }
        pass.stale = stale;
        Ok(pass)
    }

    /// Store the lost-vortex decisions of `v` at `now` not stored yet;
    /// None when its last scan said it dissipated (it is gone, not lost).
    async fn write_loss(
        &self,
        v: &UnseenVortex,
        now: OffsetDateTime,
    ) -> Result<Option<Vec<StoredDecision>>, ServiceError> {
        let store = self.store.as_ref();
        let receipt = store
            .track_receipt(&v.radar_id, &v.vortex_id, v.newest_scan)
            .await?
            .ok_or_else(|| ServiceError::Internal("the newest scan has no receipt".into()))?;
        let track: VortexTrack =
            serde_json::from_str(&receipt.body).map_err(ServiceError::internal)?;
        if track.status == TrackStatus::Dissipated {
            return Ok(None);
        }
        let decisions = store
            .scan_decisions(&v.radar_id, &v.vortex_id, v.newest_scan)
            .await?;
        let (kept, done) = kept_and_done(&decisions)?;
        let network = self.networks.current(store).await?;
        let loss = Loss {
            track,
            track_hash: receipt.body_hash,
            config: self.config.clone(),
            watch: self.watch.id,
            at: now,
        };
        let records = blocking(move || loss.records(&network, &kept, &done)).await?;
        if records.is_empty() {
            return Ok(Some(Vec::new()));
        }
        let stored = store.append_lost_decisions(&records).await?;
        self.watch.lost_decisions.inc_by(stored.len() as u64);
        if !stored.is_empty() {
            tracing::warn!(radar = %v.radar_id, vortex = %v.vortex_id,
                newest_scan = %record_time(v.newest_scan), sections = stored.len(),
                "vortex lost: sections held at least at their restriction, never CONTINUE");
        }
        Ok(Some(stored))
    }
}

/// Of a scan's decisions: the most restrictive unreleased recommendation
/// or escalation per section, and the sections with a lost-vortex decision.
fn kept_and_done(
    decisions: &[StoredDecision],
) -> Result<(BTreeMap<String, Kept>, BTreeSet<String>), ServiceError> {
    let released: BTreeSet<Uuid> = decisions
        .iter()
        .filter(|d| d.index.kind == DecisionKind::Release)
        .filter_map(|d| d.index.amends)
        .collect();
    let mut kept: BTreeMap<String, Kept> = BTreeMap::new();
    let mut done = BTreeSet::new();
    for d in decisions {
        let record = d.read()?;
        let (Some(section), Verdict::Recommends(r)) = (&record.subject.section_id, record.verdict)
        else {
            continue;
        };
        let released = released.contains(&record.id)
            || (record.kind() == DecisionKind::Escalation
                && record.amends.is_some_and(|a| released.contains(&a)));
        match &record.body {
            RecordBody::LostVortex { .. } => {
                done.insert(section.to_string());
            }
            RecordBody::Recommendation { inputs, .. } | RecordBody::Escalation { inputs, .. }
                if !released =>
            {
                let stricter = kept.get(section.as_str()).is_none_or(|k| {
                    r.severity_cmp(&k.decision.recommendation) == std::cmp::Ordering::Greater
                });
                if stricter {
                    let decision = KeptDecision {
                        decision_id: record.id,
                        decision_hash: d.hash.clone(),
                        recommendation: r,
                    };
                    let rolling_stock = inputs.rolling_stock.clone();
                    kept.insert(
                        section.to_string(),
                        Kept {
                            decision,
                            rolling_stock,
                        },
                    );
                }
            }
            _ => {}
        }
    }
    Ok((kept, done))
}

/// One loss being written: the last scan's track and what the records share.
struct Loss {
    track: VortexTrack,
    track_hash: String,
    config: Arc<DecisionConfig>,
    watch: Uuid,
    at: OffsetDateTime,
}

impl Loss {
    /// The decisions for every section inside the grown corridor or kept
    /// from the last scan, except those in `done`. A kept section no longer
    /// in the current master data keeps its last scan's decision only.
    fn records(
        &self,
        network: &CachedNetwork,
        kept: &BTreeMap<String, Kept>,
        done: &BTreeSet<String>,
    ) -> Vec<DecisionRecord> {
        let config = self.config.as_ref();
        let grown_to = self.at + Duration::seconds_f64(config.lost_watch_period_s);
        let indexed = network.indexed();
        let mut targets: BTreeMap<&str, (&DataVersion, &[[f64; 2]])> = BTreeMap::new();
        for (line, s) in grown_corridor_sections(&self.track, indexed, config, grown_to) {
            targets.insert(&s.id, (&line.version, &s.geometry.coordinates));
        }
        for line in &indexed.lines {
            for s in &line.line.features {
                if kept.contains_key(&s.id) {
                    targets.insert(&s.id, (&line.version, &s.geometry.coordinates));
                }
            }
        }
        let ctx = LostContext {
            track: &self.track,
            track_hash: &self.track_hash,
            config,
            watch: self.watch,
            at: self.at,
        };
        targets
            .into_iter()
            .filter(|(id, _)| !done.contains(*id))
            .map(|(id, (line, coordinates))| {
                let k = kept.get(id);
                let assessment = assess_lost_section(
                    &self.track,
                    id,
                    coordinates,
                    config,
                    grown_to,
                    k.map(|k| k.decision.recommendation),
                );
                let lost = LostInputs {
                    grown_to,
                    kept: k.map(|k| k.decision.clone()),
                };
                let stock = k.map(|k| k.rolling_stock.clone()).unwrap_or_default();
                DecisionRecord::lost_vortex(Uuid::new_v4(), line, stock, lost, assessment, &ctx)
            })
            .collect()
    }
}
