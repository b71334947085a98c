//! The worst encounter over the paper's whole seven-parameter space
//! (Table 1 ranges, all parameters together): a coarse full-factorial grid,
//! then a compass (pattern) search from its best points for each objective.
//!
//! Compass search (Kolda, Lewis & Torczon, SIAM Review 45, 2003): from the
//! current best point try ± the step in each continuous parameter (clamped
//! to its range) and every other vortex model; move to the best trial if it
//! is strictly better, else halve every step; stop after a given number of
//! halvings or evaluations. It needs only comparisons, so the lexicographic
//! [`Objective`] (D_max saturates at 1 on wheel lift) is fine.

use crate::physics::vortex::VortexModel;
use crate::study::grid::{Axis, GridSpec, Parameter, Point, PointKey, Value};
use crate::study::row::Row;
use std::cmp::Ordering;
use std::collections::HashSet;

/// What to maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// D_max; ties (D_max = 1, wheel lift) broken by the longest lift-off,
    /// then by the side-averaged D_max.
    DMax,
    /// DAF; ties broken by D_max.
    Daf,
}

impl Objective {
    pub fn name(self) -> &'static str {
        match self {
            Objective::DMax => "largest D_max",
            Objective::Daf => "largest DAF",
        }
    }

    /// The score of a row (`None`: no result, worse than any score).
    pub fn score(self, r: &Row) -> Option<[f64; 3]> {
        match self {
            Objective::DMax => Some([r.d_max?, r.lift_off_longest_s?, r.d_max_side?]),
            Objective::Daf => Some([r.daf?, r.d_max?, 0.0]),
        }
    }

    /// Order of two rows by score.
    pub fn compare(self, a: &Row, b: &Row) -> Ordering {
        match (self.score(a), self.score(b)) {
            (Some(x), Some(y)) => x
                .iter()
                .zip(&y)
                .map(|(p, q)| p.total_cmp(q))
                .find(|o| o.is_ne())
                .unwrap_or(Ordering::Equal),
            (Some(_), None) => Ordering::Greater,
            (None, Some(_)) => Ordering::Less,
            (None, None) => Ordering::Equal,
        }
    }
}

/// The coarse grid: every model and two levels of each continuous
/// parameter, at about a quarter and the top of its range where the
/// response grows with it, else at ±half: R_c 20 and 50 m, V_max 22.5 and
/// 30 m/s, c_t 0.2 and 0.6, V_v 60 and 120 km/h, ψ ±45°, y ±0.5 R_c
/// (3 × 2⁶ = 192 points).
pub fn coarse_grid() -> Vec<Point> {
    let levels = [
        (Parameter::CoreRadiusM, [20.0, 50.0]),
        (Parameter::VMaxMs, [22.5, 30.0]),
        (Parameter::CT, [0.2, 0.6]),
        (Parameter::TrainSpeedKmh, [60.0, 120.0]),
        (Parameter::PsiDeg, [-45.0, 45.0]),
        (Parameter::YOverRc, [-0.5, 0.5]),
    ];
    let mut axes = vec![Axis {
        parameter: Parameter::Model,
        values: Some(VortexModel::ALL.iter().map(|&m| Value::Model(m)).collect()),
        from: None,
        to: None,
        step: None,
    }];
    axes.extend(levels.iter().map(|(p, v)| Axis::list(*p, v)));
    GridSpec {
        name: "coarse".into(),
        base: Point::default(),
        axes,
    }
    .points()
    .expect("the coarse grid is valid")
}

/// First steps of the search: half the coarse spacing, in the order of
/// [`Parameter::CONTINUOUS`].
pub const FIRST_STEPS: [f64; 6] = [15.0, 3.75, 0.2, 30.0, 45.0, 0.5];

/// When a search stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Step halvings after which the search stops (3: steps of 1/8 the first).
    pub halvings: u32,
    /// Most evaluations of one search.
    pub max_evaluations: usize,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            halvings: 3,
            max_evaluations: 60,
        }
    }
}

/// The result of one search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    pub best: Row,
    pub evaluations: usize,
    /// Moves to a better point.
    pub moves: usize,
    /// The steps at the end.
    pub steps: [f64; 6],
}

/// The trial points around `p`: ± step in each continuous parameter
/// (clamped to the paper's range, dropped when the clamp leaves it
/// unchanged), then every other model.
pub fn neighbours(p: &Point, steps: &[f64; 6]) -> Vec<Point> {
    let mut out = Vec::new();
    for (&param, &step) in Parameter::CONTINUOUS.iter().zip(steps) {
        let (lo, hi) = param.paper_range();
        for sign in [-1.0, 1.0] {
            let x = p.get(param);
            let v = (x + sign * step).clamp(lo, hi);
            if v != x {
                out.push(p.with(param, Value::Number(v)).expect("a number"));
            }
        }
    }
    for &m in VortexModel::ALL.iter().filter(|&&m| m != p.model) {
        out.push(Point { model: m, ..*p });
    }
    out
}

/// Compass search from `start` (an evaluated row) for `objective`;
/// `evaluate` simulates a batch of points and returns their rows in order.
pub fn compass_search<E>(
    start: Row,
    objective: Objective,
    settings: SearchSettings,
    evaluate: &mut impl FnMut(&[Point]) -> Result<Vec<Row>, E>,
) -> Result<SearchResult, E> {
    let mut best = start;
    let mut steps = FIRST_STEPS;
    let mut seen: HashSet<PointKey> = HashSet::from([best.point().key()]);
    let (mut evaluations, mut moves, mut halvings) = (0, 0, 0);
    while halvings <= settings.halvings && evaluations < settings.max_evaluations {
        let mut trials: Vec<Point> = neighbours(&best.point(), &steps)
            .into_iter()
            .filter(|p| seen.insert(p.key()))
            .collect();
        trials.truncate(settings.max_evaluations - evaluations);
        let rows = if trials.is_empty() {
            Vec::new()
        } else {
            evaluate(&trials)?
        };
        evaluations += rows.len();
        let top = rows.into_iter().max_by(|a, b| objective.compare(a, b));
        match top {
            Some(t) if objective.compare(&t, &best).is_gt() => {
                best = t;
                moves += 1;
            }
            _ => {
                halvings += 1;
                steps = steps.map(|s| s / 2.0);
            }
        }
    }
    Ok(SearchResult {
        best,
        evaluations,
        moves,
        steps,
    })
}

/// The `n` best rows for `objective`, best first (ties: input order).
pub fn best_rows(rows: &[Row], objective: Objective, n: usize) -> Vec<Row> {
    let mut sorted: Vec<&Row> = rows
        .iter()
        .filter(|r| objective.score(r).is_some())
        .collect();
    sorted.sort_by(|a, b| objective.compare(b, a));
    sorted.into_iter().take(n).cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::coefficients::Structure;
    use crate::study::row::RunInputs;

    /// A synthetic response: D_max a smooth hill with its top at R_c = 33 m,
    /// ψ = 62°, y = 0.55 R_c, the other parameters at the top of their
    /// range, Sullivan best; DAF = D_max.
    fn synthetic(p: &Point) -> Row {
        let mut r = Row::inputs(
            p,
            &RunInputs {
                vehicle: "v".into(),
                coefficients: "c".into(),
                structure: Structure::Flat,
                step_s: 1e-3,
            },
        );
        let d = 1.0
            - ((p.core_radius_m - 33.0) / 50.0).powi(2)
            - ((p.psi_deg - 62.0) / 100.0).powi(2)
            - (p.y_over_rc - 0.55).powi(2)
            + 0.01 * p.v_max_ms
            + 0.001 * p.train_speed_kmh
            - 0.1 * p.c_t
            + if p.model == VortexModel::Sullivan {
                0.05
            } else {
                0.0
            };
        r.status = crate::study::row::OK.into();
        r.d_max = Some(d);
        r.daf = Some(d);
        r.lift_off_longest_s = Some(0.0);
        r.d_max_side = Some(d);
        r
    }

    /// From the coarse grid's best point the search reaches the hill's top
    /// to within its final steps, and evaluates no point twice.
    #[test]
    fn compass_search_climbs_to_the_top() {
        let coarse: Vec<Row> = coarse_grid().iter().map(synthetic).collect();
        assert_eq!(coarse.len(), 192);
        let start = best_rows(&coarse, Objective::DMax, 1).remove(0);
        let mut seen = Vec::new();
        let settings = SearchSettings {
            halvings: 4,
            max_evaluations: 400,
        };
        let r = compass_search(start, Objective::DMax, settings, &mut |pts: &[Point]| {
            seen.extend(pts.iter().map(Point::key));
            Ok::<_, ()>(pts.iter().map(synthetic).collect())
        })
        .unwrap();
        let p = r.best.point();
        assert_eq!(p.model, VortexModel::Sullivan);
        assert_eq!((p.v_max_ms, p.train_speed_kmh, p.c_t), (30.0, 120.0, 0.0));
        assert!(
            (p.core_radius_m - 33.0).abs() <= 15.0 / 16.0 + 1e-9,
            "{p:?}"
        );
        assert!((p.psi_deg - 62.0).abs() <= 45.0 / 16.0 + 1e-9, "{p:?}");
        assert!((p.y_over_rc - 0.55).abs() <= 0.5 / 16.0 + 1e-9, "{p:?}");
        let unique: HashSet<_> = seen.iter().collect();
        assert_eq!(unique.len(), seen.len());
        assert_eq!(r.evaluations, seen.len());
    }

    /// The evaluation budget is a hard limit.
    #[test]
    fn search_stops_at_its_budget() {
        let start = synthetic(&Point::default());
        let settings = SearchSettings {
            halvings: 10,
            max_evaluations: 20,
        };
        let r = compass_search(start, Objective::Daf, settings, &mut |pts: &[Point]| {
            Ok::<_, ()>(pts.iter().map(synthetic).collect())
        })
        .unwrap();
        assert_eq!(r.evaluations, 20);
    }

    /// D_max ties at 1 are broken by the lift-off duration; no result ranks last.
    #[test]
    fn objective_breaks_saturated_ties() {
        let mut a = synthetic(&Point::default());
        a.d_max = Some(1.0);
        a.lift_off_longest_s = Some(0.1);
        let mut b = a.clone();
        b.lift_off_longest_s = Some(0.3);
        let failed = Row {
            d_max: None,
            ..a.clone()
        };
        assert!(Objective::DMax.compare(&b, &a).is_gt());
        assert!(Objective::DMax.compare(&failed, &a).is_lt());
        let best = best_rows(&[a.clone(), failed, b.clone()], Objective::DMax, 2);
        assert_eq!(best, vec![b, a]);
    }

    /// Neighbours stay in the paper's ranges.
    #[test]
    fn neighbours_are_clamped_to_the_ranges() {
        let p = Point {
            v_max_ms: 30.0,
            c_t: 0.0,
            ..Point::default()
        };
        let n = neighbours(&p, &FIRST_STEPS);
        assert!(n.iter().all(|q| q.v_max_ms <= 30.0 && q.c_t >= 0.0));
        // V_max, V_v and ψ at their tops and c_t at its bottom clamp one
        // of their two trials onto p itself: 12 − 4 trials, plus 2 models
        assert_eq!(n.len(), 12 - 4 + 2);
    }
}
