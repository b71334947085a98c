//! The memo and parallel prefetch of section evaluations: an [`Evaluator`]
//! remembers every (rolling stock type, structure, curvature, line speed)
//! case it has computed for one design wind speed, so that the many
//! sections of a network that share their attributes run each RTRI search
//! once, and can compute the cases a batch of sections needs ahead, in
//! parallel.
//!
//! It decides nothing itself: every result is computed by the rules of
//! [`policy`](crate::ops::evaluate::policy) ([`policy::running_case`],
//! [`policy::standing_case`]) and combined by them ([`policy::section_with`],
//! [`policy::standing_with`]); it only chooses when a case is computed and
//! hands out clones of what it remembers. Results therefore equal those of
//! [`evaluate_section`](crate::ops::evaluate::evaluate_section), bit for
//! bit; only the wall time changes.

use crate::ops::config::DecisionConfig;
use crate::ops::evaluate::policy;
use crate::ops::evaluate::recommendation::{Curvature, SectionEvaluation, StockRef, StockResult};
use crate::ops::evaluate::solver::{Solver, solver};
use crate::ops::line::SectionProperties;
use crate::physics::coefficients::Structure;
use crate::physics::rolling_stock::RollingStock;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

/// One rolling stock type on one structure and curvature case: what a
/// result depends on besides the design wind, the configuration and the
/// line speed, which an [`Evaluator`] holds fixed. Floats by their bits:
/// equal keys are equal inputs, exactly.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct CaseKey {
    rolling_stock_id: String,
    structure: Structure,
    radius_bits: u64,
    cant_bits: u64,
}

impl CaseKey {
    fn new(vehicle: &RollingStock, structure: Structure, curvature: Curvature) -> Self {
        CaseKey {
            rolling_stock_id: vehicle.id.clone(),
            structure,
            radius_bits: curvature.radius_m.unwrap_or(f64::INFINITY).to_bits(),
            cant_bits: curvature.cant_m.to_bits(),
        }
    }
}

/// The memo key of a running case: the type's case and the section's line
/// speed (by its bits).
type RunningKey = (CaseKey, u64);

fn running_key(
    section: &SectionProperties,
    vehicle: &RollingStock,
    curvature: Curvature,
) -> RunningKey {
    (
        CaseKey::new(vehicle, section.structure.kind, curvature),
        section.line_speed_kmh.to_bits(),
    )
}

/// The case results an [`Evaluator`] computed, to hand to a later
/// evaluator for the same design wind speed, configuration and rolling
/// stock (the caller keys it on those).
#[derive(Debug, Clone, Default)]
pub struct EvaluationMemo {
    /// Results at a section line speed.
    cases: HashMap<RunningKey, StockResult>,
    /// Each case's solver, with the checks computed on it.
    solvers: HashMap<CaseKey, Solver>,
}

impl EvaluationMemo {
    /// How many results and case solvers are remembered.
    pub fn len(&self) -> usize {
        self.cases.len() + self.solvers.len()
    }

    /// Nothing is remembered.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The solver of a case, made on first use.
    fn solver(
        &mut self,
        vehicle: &RollingStock,
        structure: Structure,
        curvature: Curvature,
        v_d: f64,
        d_ops: f64,
    ) -> &mut Solver {
        self.solvers
            .entry(CaseKey::new(vehicle, structure, curvature))
            .or_insert_with(|| solver(vehicle, structure, curvature, v_d, d_ops))
    }

    /// [`policy::running_case`], remembered.
    fn running(
        &mut self,
        section: &SectionProperties,
        vehicle: &RollingStock,
        v_d: f64,
        curvature: Curvature,
        config: &DecisionConfig,
    ) -> StockResult {
        let key = running_key(section, vehicle, curvature);
        if let Some(result) = self.cases.get(&key) {
            return result.clone();
        }
        let structure = section.structure.kind;
        let solver = self.solver(vehicle, structure, curvature, v_d, config.d_ops);
        let result = policy::running_case(solver, section, vehicle, curvature, config);
        self.cases.insert(key, result.clone());
        result
    }
}

/// Evaluates sections at one design wind speed under one configuration,
/// remembering each case's result.
///
/// A rolling stock id must name the same vehicle in every call on one
/// evaluator (as in one network snapshot): the memo is keyed on the id.
pub struct Evaluator<'a> {
    design_wind_ms: Option<f64>,
    config: &'a DecisionConfig,
    memo: EvaluationMemo,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for V_d `design_wind_ms` (None: the track has no V_max).
    pub fn new(design_wind_ms: Option<f64>, config: &'a DecisionConfig) -> Self {
        Self::resume(design_wind_ms, config, EvaluationMemo::default())
    }

    /// An evaluator that starts from the results in `memo`, which must have
    /// been computed for the same V_d, configuration and rolling stock.
    pub fn resume(
        design_wind_ms: Option<f64>,
        config: &'a DecisionConfig,
        memo: EvaluationMemo,
    ) -> Self {
        Evaluator {
            design_wind_ms,
            config,
            memo,
        }
    }

    /// The results computed so far.
    pub fn into_memo(self) -> EvaluationMemo {
        self.memo
    }

    /// The recommendation for a section, as
    /// [`evaluate_section`](crate::ops::evaluate::evaluate_section).
    pub fn section(
        &mut self,
        section: &SectionProperties,
        stock: &[StockRef<'_>],
    ) -> SectionEvaluation {
        let (memo, config) = (&mut self.memo, self.config);
        policy::section_with(section, stock, self.design_wind_ms, |v, v_d, c| {
            memo.running(section, v, v_d, c, config)
        })
    }

    /// Whether a standing train is safe at V_d, as
    /// [`standing_safe`](crate::ops::evaluate::standing_safe); false without
    /// a design wind speed.
    pub fn standing_safe(&mut self, section: &SectionProperties, stock: &[StockRef<'_>]) -> bool {
        let (memo, d_ops) = (&mut self.memo, self.config.d_ops);
        policy::standing_with(section, stock, self.design_wind_ms, |v, v_d, c| {
            policy::standing_case(memo.solver(v, section.structure.kind, c, v_d, d_ops))
        })
    }

    /// Compute, in parallel on rayon's pool, one task per case solver, what
    /// is not remembered yet of the running cases of `running` (a section and
    /// one type that runs there) and of the standing checks of `standing`,
    /// so that the [`Evaluator::section`] and [`Evaluator::standing_safe`]
    /// calls that follow find them all. Each task calls the policy's
    /// functions on the case's solver, as those calls would.
    pub fn prefetch<'s>(
        &mut self,
        running: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
        standing: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
    ) {
        let Some(v_d) = self.design_wind_ms else {
            return;
        };
        let work = self.plan(running, standing);
        let config = self.config;
        let done: Vec<_> = work
            .into_par_iter()
            .map(|(found, key, w)| {
                let mut solver = found.unwrap_or_else(|| {
                    solver(w.vehicle, w.structure, w.curvature, v_d, config.d_ops)
                });
                if w.standing {
                    policy::standing_case(&mut solver);
                }
                let results: Vec<_> = w
                    .running
                    .into_iter()
                    .map(|(key, section)| {
                        let r = policy::running_case(
                            &mut solver,
                            section,
                            w.vehicle,
                            w.curvature,
                            config,
                        );
                        (key, r)
                    })
                    .collect();
                (key, solver, results)
            })
            .collect();
        for (key, solver, results) in done {
            self.memo.solvers.insert(key, solver);
            self.memo.cases.extend(results);
        }
    }

    /// The prefetch's tasks: for each case solver some case needs, the
    /// solver if it is remembered (taken out of the memo), its key and the
    /// work to do on it.
    fn plan<'s>(
        &mut self,
        running: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
        standing: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
    ) -> Vec<Task<'s>> {
        let mut work: HashMap<CaseKey, SolverWork<'s>> = HashMap::new();
        let mut seen = HashSet::new();
        for (section, vehicle) in running {
            for curvature in policy::curvatures(section) {
                let key = running_key(section, vehicle, curvature);
                if !self.memo.cases.contains_key(&key) && seen.insert(key.clone()) {
                    work.entry(key.0.clone())
                        .or_insert_with(|| SolverWork::new(vehicle, section, curvature))
                        .running
                        .push((key, section));
                }
            }
        }
        for (section, vehicle) in standing {
            for curvature in policy::curvatures(section) {
                let key = CaseKey::new(vehicle, section.structure.kind, curvature);
                if !self.memo.solvers.contains_key(&key) {
                    work.entry(key)
                        .or_insert_with(|| SolverWork::new(vehicle, section, curvature))
                        .standing = true;
                }
            }
        }
        work.into_iter()
            .map(|(key, w)| (self.memo.solvers.remove(&key), key, w))
            .collect()
    }
}

/// A prefetch task: the case's remembered solver if any, its key, the work.
type Task<'s> = (Option<Solver>, CaseKey, SolverWork<'s>);

/// What one prefetch task computes on one case solver: the solver's
/// inputs, the running cases (memo key and section) to evaluate on it, and
/// whether a standing check wants it.
struct SolverWork<'s> {
    vehicle: &'s RollingStock,
    structure: Structure,
    curvature: Curvature,
    running: Vec<(RunningKey, &'s SectionProperties)>,
    standing: bool,
}

impl<'s> SolverWork<'s> {
    fn new(vehicle: &'s RollingStock, section: &SectionProperties, curvature: Curvature) -> Self {
        SolverWork {
            vehicle,
            structure: section.structure.kind,
            curvature,
            running: Vec::new(),
            standing: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::evaluate::policy::tests::{commuter, section, stock};
    use crate::ops::evaluate::{evaluate_section, standing_safe};
    use crate::ops::line::{CurvePiece, Line};
    use crate::ops::track::VortexTrack;

    /// Prefetching computes every running case and standing check of the
    /// sections given (here a curve with its straight rest, on several
    /// structures and speeds, and a tunnel, which has none), in parallel, to
    /// the same values the one-by-one evaluation gives; the evaluations
    /// after it compute nothing.
    #[test]
    fn prefetched_cases_equal_the_ones_computed_in_turn() {
        let c = DecisionConfig::default();
        let vehicle = commuter();
        let mut curved = section(Structure::Embankment, 95.0);
        curved.curves = vec![CurvePiece {
            km_start: Some(0.2),
            km_end: Some(0.6),
            radius_m: -600.0,
            cant_m: 0.08,
        }];
        let sections = [
            curved,
            section(Structure::Flat, 120.0),
            section(Structure::Bridge, 85.0),
            section(Structure::Flat, 120.0),
            section(Structure::Tunnel, 120.0),
        ];
        let mut one_by_one = Evaluator::new(Some(32.0), &c);
        let expected: Vec<_> = sections
            .iter()
            .map(|s| one_by_one.section(s, &stock()))
            .collect();

        let mut prefetched = Evaluator::new(Some(32.0), &c);
        prefetched.prefetch(sections.iter().map(|s| (s, &vehicle)), []);
        assert_eq!(prefetched.memo.cases.len(), 4);
        let got: Vec<_> = sections
            .iter()
            .map(|s| prefetched.section(s, &stock()))
            .collect();
        assert_eq!(prefetched.memo.cases.len(), 4);
        assert_eq!(got, expected);

        // standing checks alone: one solver per curvature case and structure
        let standing: Vec<bool> = sections
            .iter()
            .map(|s| one_by_one.standing_safe(s, &stock()))
            .collect();
        let mut prefetched = Evaluator::new(Some(32.0), &c);
        prefetched.prefetch([], sections.iter().map(|s| (s, &vehicle)));
        assert_eq!(prefetched.memo.solvers.len(), 4);
        let got: Vec<bool> = sections
            .iter()
            .map(|s| prefetched.standing_safe(s, &stock()))
            .collect();
        assert_eq!(prefetched.memo.solvers.len(), 4);
        assert_eq!(got, standing);
    }

    /// Every section of the shipped sample line at its own line speed and
    /// at 45, 95 and 130 km/h.
    fn sample_sections() -> Vec<SectionProperties> {
        let line: Line =
            serde_json::from_str(include_str!("../../../data/lines/coastal-line.json")).unwrap();
        let mut sections: Vec<SectionProperties> = Vec::new();
        for s in &line.features {
            for speed in [s.properties.line_speed_kmh, 45.0, 95.0, 130.0] {
                sections.push(SectionProperties {
                    line_speed_kmh: speed,
                    ..s.properties.clone()
                });
            }
        }
        sections
    }

    /// The design wind speed of every shipped sample track (None for one
    /// without V_max), then none and a sweep from weak to overturning.
    fn sample_winds(config: &DecisionConfig) -> Vec<Option<f64>> {
        let mut winds: Vec<Option<f64>> = [
            include_str!("../../../data/tracks/crossing-bridge.json"),
            include_str!("../../../data/tracks/dissipating.json"),
            include_str!("../../../data/tracks/missing.json"),
            include_str!("../../../data/tracks/parallel.json"),
        ]
        .into_iter()
        .map(|text| {
            let track: VortexTrack = serde_json::from_str(text).unwrap();
            track.design_wind_speed(config.vmax_uncertainty)
        })
        .collect();
        winds.extend([
            None,
            Some(15.0),
            Some(28.0),
            Some(31.9),
            Some(36.0),
            Some(45.0),
        ]);
        winds
    }

    /// The memo and the prefetch give what the plain policy gives, bit for
    /// bit (compared by their `Debug` text, which writes every float
    /// exactly), on every section of the shipped sample line at several line
    /// speeds, with each type alone, both types and a missing one, at the
    /// design wind speed of every shipped sample track and a sweep of winds
    /// from weak to overturning: evaluated in turn on one evaluator, after a
    /// prefetch of them all, and on an evaluator resumed from the memo of a
    /// prefetch in the other order.
    #[test]
    fn the_cache_gives_the_plain_policy_results_on_the_sample_line() {
        let config = DecisionConfig::default();
        let vehicles: Vec<RollingStock> = [
            include_str!("../../../data/rolling-stock/commuter-lead-car.json"),
            include_str!("../../../data/rolling-stock/shinkansen-car.json"),
        ]
        .into_iter()
        .map(|text| RollingStock::from_json(text).unwrap())
        .collect();
        let sections = sample_sections();
        let (a, b) = (&vehicles[0], &vehicles[1]);
        let stocks: Vec<Vec<StockRef<'_>>> = vec![
            vec![(a.id.as_str(), Some(a))],
            vec![(b.id.as_str(), Some(b))],
            vec![(a.id.as_str(), Some(a)), (b.id.as_str(), Some(b))],
            vec![(b.id.as_str(), Some(b)), ("ghost", None)],
        ];
        let mut compared = 0;
        let mut seen = HashSet::new();
        for v_d in sample_winds(&config) {
            let cases: Vec<(&SectionProperties, &[StockRef<'_>])> = sections
                .iter()
                .flat_map(|s| stocks.iter().map(move |k| (s, k.as_slice())))
                .collect();
            let plain: Vec<String> = cases
                .iter()
                .map(|(s, k)| {
                    let standing = v_d.is_some_and(|u| standing_safe(s, k, u, &config));
                    format!("{:?} {standing}", evaluate_section(s, k, v_d, &config))
                })
                .collect();
            let through = |e: &mut Evaluator<'_>| -> Vec<String> {
                cases
                    .iter()
                    .map(|(s, k)| {
                        let standing = v_d.is_some() && e.standing_safe(s, k);
                        format!("{:?} {standing}", e.section(s, k))
                    })
                    .collect()
            };
            let forward: Vec<(&SectionProperties, &RollingStock)> = cases
                .iter()
                .flat_map(|(s, k)| k.iter().filter_map(move |(_, v)| v.map(|v| (*s, v))))
                .collect();
            let backward: Vec<_> = forward.iter().rev().copied().collect();

            let mut in_turn = Evaluator::new(v_d, &config);
            assert_eq!(through(&mut in_turn), plain, "in turn, V_d {v_d:?}");

            let mut prefetched = Evaluator::new(v_d, &config);
            prefetched.prefetch(forward.iter().copied(), forward.iter().copied());
            assert_eq!(through(&mut prefetched), plain, "prefetched, V_d {v_d:?}");

            let mut half = Evaluator::new(v_d, &config);
            let (first, _) = backward.split_at(backward.len() / 2);
            half.prefetch(first.iter().copied(), []);
            let mut resumed = Evaluator::resume(v_d, &config, half.into_memo());
            resumed.prefetch([], backward.iter().copied());
            assert_eq!(through(&mut resumed), plain, "resumed, V_d {v_d:?}");
            compared += plain.len();
            for text in &plain {
                for kind in ["Stop", "Restrict", "Continue"] {
                    if text.starts_with(&format!("SectionEvaluation {{ recommendation: {kind}")) {
                        seen.insert(kind);
                    }
                }
            }
        }
        assert!(compared > 1000, "{compared}");
        assert_eq!(seen.len(), 3, "every recommendation occurs: {seen:?}");
    }
}
