//! Risk against the radar's detection probability and lead time: the same
//! tornadoes (same seed: common random numbers, so the curves differ by the
//! rule only, not by sampling noise) run once per (p, lead time).

use crate::ops::assess::IndexedNetwork;
use crate::ops::config::DecisionConfig;
use crate::risk::climatology::Climatology;
use crate::risk::estimate::{RiskConfig, Run};
use crate::risk::line_model::LineModel;
use crate::risk::plot::SweepPoint;
use crate::risk::rule::RadarModel;

/// The line's annual probabilities for every (p, lead) of the grid, with
/// the other radar values of `config.radar` (or their defaults);
/// `progress(done)` counts tornadoes over all runs.
pub fn sweep(
    config: &RiskConfig,
    line: &LineModel,
    climatology: &Climatology,
    network: &IndexedNetwork,
    decision: &DecisionConfig,
    grid: (&[f64], &[f64]),
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<SweepPoint>, String> {
    let base = config.radar.unwrap_or_default();
    let mut out = Vec::new();
    for &lead in grid.1 {
        for &p in grid.0 {
            let c = RiskConfig {
                radar: Some(RadarModel {
                    detection_probability: p,
                    lead_time_s: lead,
                    ..base
                }),
                worst_kept: 0,
                ..config.clone()
            };
            let run = Run::new(&c, line, climatology, network, decision)?;
            let result = run.result(&run.sums(progress));
            out.push(SweepPoint {
                detection_probability: p,
                lead_time_s: lead,
                with_rule: result.line_overturn_with_rule.probability,
                without_rule: result.line_overturn.probability,
                stop_train_minutes_per_year: result.stop_train_minutes_per_year,
            });
        }
    }
    Ok(out)
}
