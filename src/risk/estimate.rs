//! The Monte Carlo estimator: N tornadoes of a climatology placed at random
//! over a box about the line ([`crate::risk::sample`]), each evaluated on
//! every section it comes near ([`crate::risk::crossing`],
//! [`crate::risk::exposure`]), without and with the radar rule
//! ([`crate::risk::rule`]); sums per chunk added in index order
//! ([`crate::risk::tally`]).
//!
//! The box is the line's bounding box widened by `margin_m` (default: the
//! longest path of the climatology + the horizon times (V_m + σ) + r₀ +
//! 5 km), so that no tornado starting outside it can reach the line or a
//! corridor of the rule reach it. λ_box = λ · area.

use crate::ops::assess::IndexedNetwork;
use crate::ops::config::DecisionConfig;
use crate::ops::geo::Enu;
use crate::risk::climatology::Climatology;
use crate::risk::crossing::PlacedTornado;
use crate::risk::exposure::TrafficInput;
use crate::risk::line_model::LineModel;
use crate::risk::params::VortexRules;
use crate::risk::rule::{RadarModel, Rule, SectionDecision};
use crate::risk::sample::{Draw, Sampler};
use crate::risk::tally::{
    Estimate, RiskResult, SectionRisk, SectionSums, Sums, WorstCrossing, keep_worst,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Tornadoes per chunk (the unit of parallel work and of the ordered sum).
pub const CHUNK: u64 = 2048;

/// Everything a run takes besides the line and the climatology.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RiskConfig {
    pub tornadoes: u64,
    pub seed: u64,
    pub rules: VortexRules,
    pub traffic: TrafficInput,
    /// The radar rule; None: no rule (the residual equals the risk).
    pub radar: Option<RadarModel>,
    /// Box margin beyond the line, m (default: see the module doc).
    pub margin_m: Option<f64>,
    /// Crossings kept for the dynamic sample.
    pub worst_kept: usize,
}

impl Default for RiskConfig {
    fn default() -> Self {
        RiskConfig {
            tornadoes: 100_000,
            seed: 1,
            rules: VortexRules::default(),
            traffic: TrafficInput::default(),
            radar: Some(RadarModel::default()),
            margin_m: None,
            worst_kept: 5,
        }
    }
}

/// The prepared run: line, climatology, rule.
pub struct Run<'a> {
    pub config: &'a RiskConfig,
    pub line: &'a LineModel,
    pub sampler: Sampler<'a>,
    rule: Option<Rule<'a>>,
}

impl<'a> Run<'a> {
    /// Prepare a run, or say why it cannot be.
    pub fn new(
        config: &'a RiskConfig,
        line: &'a LineModel,
        climatology: &'a Climatology,
        network: &'a IndexedNetwork,
        decision: &'a DecisionConfig,
    ) -> Result<Self, String> {
        let rules = &config.rules;
        let longest = climatology
            .samples
            .iter()
            .map(|s| s.length_m.max(rules.min_length_m))
            .fold(0.0, f64::max);
        let margin = config.margin_m.unwrap_or(
            longest
                + decision.horizon_s
                    * (rules.translation_speed_ms + decision.uncertainty_growth_ms)
                + decision.position_uncertainty_m
                + 5000.0,
        );
        let b = line.bbox;
        let bbox = [b[0] - margin, b[1] - margin, b[2] + margin, b[3] + margin];
        Ok(Run {
            config,
            line,
            sampler: Sampler::new(climatology, rules, bbox)?,
            rule: config.radar.map(|r| Rule::new(r, decision, network)),
        })
    }

    /// λ_box: tornadoes per year starting in the box.
    pub fn lambda(&self) -> f64 {
        self.sampler.climatology.statistics.rate_per_km2_year * self.sampler.area_m2() / 1e6
    }

    /// The sums over every tornado, `progress(done)` after each chunk.
    pub fn sums(&self, progress: &(dyn Fn(u64) + Sync)) -> Sums {
        let n = self.config.tornadoes;
        let chunks = n.div_ceil(CHUNK);
        let parts: Vec<Sums> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                let mut sums = Sums::new(self.line.sections.len());
                for i in range.clone() {
                    self.tornado(i, &mut sums);
                }
                sums.tornadoes = range.end - range.start;
                progress(sums.tornadoes);
                sums
            })
            .collect();
        let mut total = Sums::new(self.line.sections.len());
        for p in &parts {
            total.add(p, self.config.worst_kept);
        }
        total
    }

    /// Add tornado `i` to `sums`.
    fn tornado(&self, i: u64, sums: &mut Sums) {
        let draw = self.sampler.draw(self.config.seed, i);
        let t = draw.tornado;
        let (mut line_keep, mut line_keep_rule) = (1.0, 1.0);
        let mut hits: Vec<(usize, crate::risk::crossing::Danger, f64)> = Vec::new();
        for (k, s) in self.line.sections.iter().enumerate() {
            let u_cr = s.critical_at_line_speed();
            let reach = t.vortex.reach(u_cr);
            if !s.near_box(t.bbox(), reach.max(1.0)) {
                continue;
            }
            let sum = &mut sums.sections[k];
            if t.crosses(s) {
                sum.crossings += 1.0;
            }
            let Some(danger) = t.danger(s, reach) else {
                continue;
            };
            let p = self
                .config
                .traffic
                .of(&s.id)
                .hit_probability(&danger, s.line_speed_kmh);
            sum.dangers += 1.0;
            sum.p += p;
            sum.p2 += p * p;
            line_keep *= 1.0 - p;
            hits.push((k, danger, p));
            let closest = t.closest(s);
            let peak = t.vortex.peak_wind(closest);
            sums.worst.push(WorstCrossing {
                index: i,
                section: k,
                margin_ms: peak - u_cr,
                peak_wind_ms: peak,
                closest_m: closest,
                tornado: t,
            });
        }
        keep_worst(&mut sums.worst, self.config.worst_kept);
        let decisions = self.decisions(&draw, &hits, sums);
        for (k, danger, p) in &hits {
            let s = &self.line.sections[*k];
            let residual = match (&self.rule, decisions.get(&s.id)) {
                (Some(rule), Some(d))
                    if d.protects(danger.t0_s, danger.t1_s, rule.radar.reaction_s) =>
                {
                    self.protected_residual(&t, *k, d)
                }
                _ => *p,
            };
            let sum = &mut sums.sections[*k];
            sum.r += residual;
            sum.r2 += residual * residual;
            line_keep_rule *= 1.0 - residual;
        }
        let (lp, lr) = (1.0 - line_keep, 1.0 - line_keep_rule);
        sums.line_p += lp;
        sums.line_p2 += lp * lp;
        sums.line_r += lr;
        sums.line_r2 += lr * lr;
    }

    /// P(overturned) of a train on section `k` protected by `d`: 0 under a
    /// STOP, the danger at U_cr(v_r) at v_r under a RESTRICT.
    fn protected_residual(&self, t: &PlacedTornado, k: usize, d: &SectionDecision) -> f64 {
        let s = &self.line.sections[k];
        let Some(v_r) = d.recommendation.speed_kmh() else {
            return 0.0;
        };
        let reach = t.vortex.reach(s.critical_at(v_r));
        t.danger(s, reach)
            .map(|danger| self.config.traffic.of(&s.id).hit_probability(&danger, v_r))
            .unwrap_or(0.0)
    }

    /// The rule's decisions for a detected tornado that may reach the line
    /// (empty otherwise), with their costs and false alarms added to `sums`.
    fn decisions(
        &self,
        draw: &Draw,
        hits: &[(usize, crate::risk::crossing::Danger, f64)],
        sums: &mut Sums,
    ) -> HashMap<String, SectionDecision> {
        let Some(rule) = &self.rule else {
            return HashMap::new();
        };
        if draw.detection_u >= rule.radar.detection_probability {
            return HashMap::new();
        }
        sums.detected += 1;
        let t = draw.tornado;
        let first = hits
            .iter()
            .map(|(_, d, _)| d.t0_s)
            .fold(f64::INFINITY, f64::min);
        let first = if first.is_finite() {
            first
        } else {
            self.closest_time(&t)
        };
        let t_det = (first - rule.radar.lead_time_s).max(0.0).floor();
        let at = t.at_distance(t_det * t.vortex.v_m_ms);
        if !rule.may_reach(self.line, &t, at) {
            return HashMap::new();
        }
        sums.assessed += 1;
        let sigma = rule.radar.position_error_m;
        let seen = Enu::new(
            at.east + sigma * draw.error[0],
            at.north + sigma * draw.error[1],
        );
        let decisions = rule.decide(self.line, &t, t_det, seen);
        for (k, s) in self.line.sections.iter().enumerate() {
            let Some(d) = decisions.get(&s.id) else {
                continue;
            };
            if d.recommendation == crate::ops::evaluate::Recommendation::Continue {
                continue;
            }
            let (stop, restrict) =
                d.cost(&self.config.traffic.of(&s.id), s.length_m, s.line_speed_kmh);
            let sum = &mut sums.sections[k];
            sum.stop_minutes += stop;
            sum.restrict_minutes += restrict;
            sum.alarms += 1.0;
            if !hits.iter().any(|(h, _, _)| *h == k) {
                sum.false_alarms += 1.0;
            }
        }
        decisions
    }

    /// Time of the path's closest approach to the line's points, s.
    fn closest_time(&self, t: &PlacedTornado) -> f64 {
        let h = t.vortex.heading_deg.to_radians();
        let (dx, dy) = (h.sin(), h.cos());
        let mut best = (f64::INFINITY, 0.0);
        for p in self.line.sections.iter().flat_map(|s| s.points.iter()) {
            let along = ((p.east - t.start.east) * dx + (p.north - t.start.north) * dy)
                .clamp(0.0, t.vortex.length_m);
            let d = t.at_distance(along).dist(*p);
            if d < best.0 {
                best = (d, along);
            }
        }
        best.1 / t.vortex.v_m_ms
    }

    /// The result of the sums of a whole run.
    pub fn result(&self, sums: &Sums) -> RiskResult {
        let n = sums.tornadoes.max(1) as f64;
        let lambda = self.lambda();
        let per_year = |x: f64| lambda * x / n;
        let sections: Vec<SectionRisk> = self
            .line
            .sections
            .iter()
            .zip(&sums.sections)
            .map(|(s, x)| section_risk(s, x, n, lambda))
            .collect();
        let total = |f: fn(&SectionSums) -> f64| per_year(sums.sections.iter().map(f).sum());
        RiskResult {
            tornadoes: sums.tornadoes,
            seed: self.config.seed,
            tornadoes_per_year_in_box: lambda,
            box_area_km2: self.sampler.area_m2() / 1e6,
            simulated_years: n / lambda,
            sections,
            line_overturn: Estimate::of(sums.line_p, sums.line_p2, n, lambda),
            line_overturn_with_rule: Estimate::of(sums.line_r, sums.line_r2, n, lambda),
            stop_train_minutes_per_year: total(|x| x.stop_minutes),
            restrict_train_minutes_per_year: total(|x| x.restrict_minutes),
            false_alarms_per_year: total(|x| x.false_alarms),
            detected: sums.detected,
            assessed: sums.assessed,
        }
    }
}

fn section_risk(
    s: &crate::risk::line_model::SectionModel,
    x: &SectionSums,
    n: f64,
    lambda: f64,
) -> SectionRisk {
    let per_year = |v: f64| lambda * v / n;
    SectionRisk {
        section_id: s.id.clone(),
        km_start: s.km_start,
        km_end: s.km_end,
        line_speed_kmh: s.line_speed_kmh,
        critical_wind_ms: s.critical_at_line_speed(),
        // a count: Σx² = Σx
        crossings_per_year: Estimate::of(x.crossings, x.crossings, n, lambda),
        dangers_per_year: per_year(x.dangers),
        overturn: Estimate::of(x.p, x.p2, n, lambda),
        overturn_with_rule: Estimate::of(x.r, x.r2, n, lambda),
        stop_train_minutes_per_year: per_year(x.stop_minutes),
        restrict_train_minutes_per_year: per_year(x.restrict_minutes),
        alarms_per_year: per_year(x.alarms),
        false_alarms_per_year: per_year(x.false_alarms),
    }
}
