//! The per-instance state of the stale-track alarm and lost-vortex watch
//! (`operations.md` §4; the pass itself is [`crate::service::lost`]): the
//! watch's id, the alarms raised, and its counters (served in `/metrics`).
//!
//! The alarm is raised once per vortex per staleness on each instance: a
//! `tracing` warning and the `stale_alarms` counter. It is kept in this
//! instance's memory because it writes nothing; the decisions of a loss
//! are made idempotent by the database, never here.

use crate::audit::record_time;
use crate::ids::{RadarId, VortexId};
use crate::store::UnseenVortex;
use prometheus_client::metrics::counter::Counter;
use std::collections::BTreeSet;
use std::sync::{Mutex, PoisonError};
use time::OffsetDateTime;
use uuid::Uuid;

/// The watch's state on one instance.
#[derive(Debug)]
pub struct VortexWatch {
    /// The author id of this instance's lost-vortex decisions.
    pub id: Uuid,
    /// (radar, vortex, newest scan) of every stale track alarmed and still stale.
    alarmed: Mutex<BTreeSet<(RadarId, VortexId, OffsetDateTime)>>,
    /// Stale-track alarms raised.
    pub stale_alarms: Counter,
    /// Lost-vortex decisions this instance stored.
    pub lost_decisions: Counter,
}

impl Default for VortexWatch {
    fn default() -> Self {
        VortexWatch {
            id: Uuid::new_v4(),
            alarmed: Mutex::default(),
            stale_alarms: Counter::default(),
            lost_decisions: Counter::default(),
        }
    }
}

impl VortexWatch {
    /// Raise the alarm for each of the vortices `stale` at `now` not
    /// alarmed in its current staleness (the same newest scan), and forget
    /// those no longer stale; the ones alarmed now.
    pub fn alarm(&self, stale: &[UnseenVortex], now: OffsetDateTime) -> Vec<UnseenVortex> {
        let key = |v: &UnseenVortex| (v.radar_id.clone(), v.vortex_id.clone(), v.newest_scan);
        let current: BTreeSet<_> = stale.iter().map(key).collect();
        let mut alarmed = self.alarmed.lock().unwrap_or_else(PoisonError::into_inner);
        alarmed.retain(|k| current.contains(k));
        let mut raised = Vec::new();
        for v in stale {
            if alarmed.insert(key(v)) {
                let age_s = (now - v.newest_scan).as_seconds_f64();
                tracing::warn!(radar = %v.radar_id, vortex = %v.vortex_id,
                    newest_scan = %record_time(v.newest_scan), age_s,
                    "stale track: no scan of a vortex with decisions in force");
                self.stale_alarms.inc();
                raised.push(v.clone());
            }
        }
        raised
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use time::macros::datetime;

    fn v(vortex: &str, newest: OffsetDateTime) -> UnseenVortex {
        UnseenVortex {
            radar_id: "R".into(),
            vortex_id: vortex.into(),
            newest_scan: newest,
        }
    }

    /// Once per vortex per staleness: again while stale, nothing; after a
    /// newer scan (a new staleness) or a gap in staleness, again.
    #[test]
    fn the_alarm_is_raised_once_per_staleness() {
        let w = VortexWatch::default();
        let (t0, t1) = (
            datetime!(2026-12-18 10:00 UTC),
            datetime!(2026-12-18 10:05 UTC),
        );
        let now = datetime!(2026-12-18 10:10 UTC);
        assert_eq!(w.alarm(&[v("A", t0), v("B", t0)], now).len(), 2);
        assert!(w.alarm(&[v("A", t0), v("B", t0)], now).is_empty());
        assert_eq!(w.alarm(&[v("A", t1)], now), vec![v("A", t1)]);
        assert_eq!(w.alarm(&[v("B", t0)], now), vec![v("B", t0)]);
        assert_eq!(w.stale_alarms.get(), 4);
    }
}
