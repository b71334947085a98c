//! Critical wind speed U_cr (first root of D(U) = D_lim) and the worst wind
//! direction (`physics.md` §7): the root on [0, 150] m/s to 1e-6 m/s (a
//! 0.5 m/s scan for the first crossing, then Brent's method), the minimum
//! over β ∈ [0°, 180°] on a 1° grid refined by golden section; and the
//! highest D over directions at one wind speed.

use super::equation::{Condition, DValue, RtriCase};
use super::section::WindSide;
use super::solve::{Bracket, brent_root, golden_section_min};
use serde::Serialize;
use std::sync::LazyLock;

/// Upper end of the wind-speed search interval (m/s).
pub const MAX_WIND_MS: f64 = 150.0;
/// Tolerance of U_cr: the reported value is within this of the root (m/s).
pub const WIND_TOLERANCE_MS: f64 = 1e-6;
/// Width of the final golden-section bracket of the worst direction (degrees);
/// the spec asks for the direction to 0.05°.
pub const DIRECTION_TOLERANCE_DEG: f64 = 0.01;
/// Step of the first-crossing scan of U_cr without a guess (m/s).
pub const SCAN_STEP_MS: f64 = 0.5;
/// Tolerance of U_cr on the direction grid, before refinement (m/s).
pub const COARSE_TOLERANCE_MS: f64 = 1e-2;
/// Direction grid step (degrees).
const GRID_STEP_DEG: f64 = 1.0;

/// Directions on the grid over β ∈ [0°, 180°].
const GRID_POINTS: usize = (180.0 / GRID_STEP_DEG) as usize + 1;

/// (sin β, cos β) of every grid direction, computed once as
/// [`RtriCase::evaluate`] computes them (the same bits).
static GRID_TRIG: LazyLock<[(f64, f64); GRID_POINTS]> =
    LazyLock::new(|| std::array::from_fn(|k| (k as f64 * GRID_STEP_DEG).to_radians().sin_cos()));

/// The critical wind speed at one direction, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum CriticalWind {
    /// D(U) reaches the limit at `speed_ms`; `bracket_ms` is the final
    /// bracket, `D(bracket[0]) < limit ≤ D(bracket[1])`.
    Root { speed_ms: f64, bracket_ms: [f64; 2] },
    /// D ≥ limit already without wind (e.g. too fast for the curve, or an
    /// unstable suspension): U_cr = 0.
    AtLimitWithoutWind,
    /// D stays below the limit up to `upper_ms`.
    AboveSearchRange { upper_ms: f64 },
}

impl CriticalWind {
    /// U_cr in m/s: 0 when at the limit without wind, `None` above the range.
    pub fn speed_ms(&self) -> Option<f64> {
        match *self {
            CriticalWind::Root { speed_ms, .. } => Some(speed_ms),
            CriticalWind::AtLimitWithoutWind => Some(0.0),
            CriticalWind::AboveSearchRange { .. } => None,
        }
    }

    /// U_cr for ordering: +∞ above the search range.
    pub(crate) fn ordering_ms(&self) -> f64 {
        self.speed_ms().unwrap_or(f64::INFINITY)
    }

    fn from_bracket(b: Bracket) -> Self {
        CriticalWind::Root {
            speed_ms: b.midpoint(),
            bracket_ms: [b.below, b.at_or_above],
        }
    }
}

/// The lowest critical wind speed over wind directions (and wind sides).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WorstDirection {
    pub critical_wind: CriticalWind,
    /// β of the minimum (degrees from the heading).
    pub direction_deg: f64,
    pub wind_side: WindSide,
    /// The 1° grid point the refinement started from.
    pub grid_direction_deg: f64,
}

/// The highest D over wind directions (and wind sides) at one wind speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WorstD {
    pub d: DValue,
    pub direction_deg: f64,
    pub wind_side: WindSide,
}

/// A predicted root and the half width of the first bracket tried around it.
#[derive(Debug, Clone, Copy)]
struct Guess {
    speed_ms: f64,
    half_width_ms: f64,
}

impl RtriCase {
    /// D at one point, as a number (+∞ when unstable).
    pub fn d(&self, c: &Condition) -> f64 {
        self.evaluate(c).d.value()
    }

    /// U_cr at direction `direction_deg` on `wind_side`: the wind speed at
    /// which D reaches `d_limit`.
    pub fn critical_wind_speed(
        &self,
        direction_deg: f64,
        train_speed_ms: f64,
        wind_side: WindSide,
        d_limit: f64,
    ) -> CriticalWind {
        if self.at_limit_without_wind(train_speed_ms, wind_side, d_limit) {
            return CriticalWind::AtLimitWithoutWind;
        }
        self.critical_with_guess(
            direction_deg,
            train_speed_ms,
            wind_side,
            d_limit,
            None,
            2.0 * WIND_TOLERANCE_MS,
        )
        .0
    }

    /// D(U = 0) ≥ limit. Without wind D does not depend on β.
    fn at_limit_without_wind(
        &self,
        train_speed_ms: f64,
        wind_side: WindSide,
        d_limit: f64,
    ) -> bool {
        let calm = Condition {
            wind_speed_ms: 0.0,
            direction_deg: 90.0,
            train_speed_ms,
            wind_side,
        };
        self.d(&calm) >= d_limit
    }

    /// U_cr with its final bracket no wider than `width` (so the midpoint is
    /// within `width / 2`), and the bracket's secant estimate (for
    /// extrapolating to the next direction), starting from an optional
    /// guess: a bracket
    /// around the guess, grown (×4) until D crosses the limit, then closed
    /// by Brent's method. Without a guess the first crossing is searched:
    /// D is stepped up from 0 in [`SCAN_STEP_MS`] steps to the first step
    /// at or above the limit (D is not monotone in U everywhere, see
    /// [`first_crossing`]).
    fn critical_with_guess(
        &self,
        direction_deg: f64,
        train_speed_ms: f64,
        wind_side: WindSide,
        d_limit: f64,
        guess: Option<Guess>,
        width: f64,
    ) -> (CriticalWind, f64) {
        let trig = direction_deg.to_radians().sin_cos();
        let f = |u: f64| {
            let c = Condition {
                wind_speed_ms: u,
                direction_deg,
                train_speed_ms,
                wind_side,
            };
            self.evaluate_with_trig(&c, trig).d.value() - d_limit
        };
        let (lo, hi) = match guess {
            Some(g) => grow_bracket(&f, g),
            None => first_crossing(&f),
        };
        if lo.1 >= 0.0 {
            (CriticalWind::AtLimitWithoutWind, 0.0)
        } else if hi.1 >= 0.0 {
            let bracket = brent_root(f, lo, hi, width);
            (CriticalWind::from_bracket(bracket), bracket.estimate)
        } else {
            let above = CriticalWind::AboveSearchRange {
                upper_ms: MAX_WIND_MS,
            };
            (above, f64::INFINITY)
        }
    }

    /// The minimum of U_cr over β ∈ [0°, 180°] and over the section's wind
    /// sides: 1° grid, then golden section on the grid minimum's neighbours.
    pub fn worst_direction(&self, train_speed_ms: f64, d_limit: f64) -> WorstDirection {
        let sides = self.sides_worst_first(train_speed_ms);
        let mut best = WorstDirection {
            critical_wind: CriticalWind::AboveSearchRange {
                upper_ms: MAX_WIND_MS,
            },
            direction_deg: 90.0,
            wind_side: sides[0],
            grid_direction_deg: 90.0,
        };
        for side in sides {
            let candidate = if self.at_limit_without_wind(train_speed_ms, side, d_limit) {
                Some(WorstDirection {
                    critical_wind: CriticalWind::AtLimitWithoutWind,
                    direction_deg: 90.0,
                    wind_side: side,
                    grid_direction_deg: 90.0,
                })
            } else {
                let bound = best.critical_wind.ordering_ms();
                self.worst_direction_on_side(train_speed_ms, side, d_limit, bound)
            };
            if let Some(c) = candidate
                && c.critical_wind.ordering_ms() < best.critical_wind.ordering_ms()
            {
                best = c;
            }
        }
        best
    }

    /// The section's wind sides, the one with the higher D in a 30 m/s
    /// crosswind first, so that its minimum bounds the search on the other.
    fn sides_worst_first(&self, train_speed_ms: f64) -> Vec<WindSide> {
        let mut sides: Vec<(WindSide, f64)> = self
            .section()
            .wind_sides()
            .iter()
            .map(|&side| {
                let probe = Condition {
                    wind_speed_ms: 30.0,
                    direction_deg: 90.0,
                    train_speed_ms,
                    wind_side: side,
                };
                (side, self.d(&probe))
            })
            .collect();
        sides.sort_by(|a, b| b.1.total_cmp(&a.1));
        sides.into_iter().map(|(side, _)| side).collect()
    }

    /// One wind side: U_cr on the 1° grid to [`COARSE_TOLERANCE_MS`]; every
    /// grid point that could be the grid's minimum at full precision (within
    /// twice the coarse tolerance of it) is a candidate, and each run of
    /// adjacent candidates is refined by golden section on the run widened
    /// by 1° each side, with roots to [`WIND_TOLERANCE_MS`]. `None` when no
    /// direction has U_cr below `bound` (another side's minimum, or +∞).
    fn worst_direction_on_side(
        &self,
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
        bound: f64,
    ) -> Option<WorstDirection> {
        let grid = self.critical_grid(train_speed_ms, side, d_limit, bound);
        let (k_min, min) =
            grid.iter()
                .map(grid_key)
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (k, u)| if u < b.1 { (k, u) } else { b },
                );
        if !min.is_finite() {
            return None;
        }
        let threshold = min + 2.0 * COARSE_TOLERANCE_MS;
        candidate_runs(&grid, threshold)
            .into_iter()
            .map(|(first, last)| {
                let k = if (first..=last).contains(&k_min) {
                    k_min
                } else {
                    (first..=last)
                        .min_by(|&a, &b| grid_key(&grid[a]).total_cmp(&grid_key(&grid[b])))
                        .expect("a run is not empty")
                };
                self.refine_direction(
                    k,
                    grid_key(&grid[k]),
                    (first, last),
                    train_speed_ms,
                    side,
                    d_limit,
                )
            })
            .reduce(|a, b| {
                if b.critical_wind.ordering_ms() < a.critical_wind.ordering_ms() {
                    b
                } else {
                    a
                }
            })
            .map(|best| self.confirm_first_crossing(best, train_speed_ms, d_limit))
    }

    /// The refinement brackets roots near its neighbours' roots; re-solve the
    /// winner's direction by the first-crossing scan and keep the lower U_cr.
    fn confirm_first_crossing(
        &self,
        mut best: WorstDirection,
        train_speed_ms: f64,
        d_limit: f64,
    ) -> WorstDirection {
        let (first, _) = self.critical_with_guess(
            best.direction_deg,
            train_speed_ms,
            best.wind_side,
            d_limit,
            None,
            2.0 * WIND_TOLERANCE_MS,
        );
        if first.ordering_ms() < best.critical_wind.ordering_ms() {
            best.critical_wind = first;
        }
        best
    }

    /// U_cr to full precision at grid point `k` and golden section on the
    /// run `first..=last` of grid points widened by 1° each side; the lowest
    /// value evaluated wins.
    fn refine_direction(
        &self,
        k: usize,
        coarse_ms: f64,
        (first, last): (usize, usize),
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
    ) -> WorstDirection {
        let precise = |beta: f64, seed: f64| {
            let guess = Guess {
                speed_ms: seed,
                half_width_ms: 0.005,
            };
            self.critical_with_guess(
                beta,
                train_speed_ms,
                side,
                d_limit,
                Some(guess),
                2.0 * WIND_TOLERANCE_MS,
            )
            .0
        };
        let beta_k = k as f64 * GRID_STEP_DEG;
        let mut result = WorstDirection {
            critical_wind: precise(beta_k, coarse_ms),
            direction_deg: beta_k,
            wind_side: side,
            grid_direction_deg: beta_k,
        };
        golden_section_min(
            |beta| {
                let c = precise(beta, result.critical_wind.ordering_ms());
                if c.ordering_ms() < result.critical_wind.ordering_ms() {
                    result.critical_wind = c;
                    result.direction_deg = beta;
                }
                c.ordering_ms()
            },
            ((first as f64 - 1.0) * GRID_STEP_DEG).max(0.0),
            ((last as f64 + 1.0) * GRID_STEP_DEG).min(180.0),
            DIRECTION_TOLERANCE_DEG,
        );
        result
    }

    /// U_cr to [`COARSE_TOLERANCE_MS`] on the 1° grid, scanned from 90°
    /// down to 0° and from 91° up to 180°, each root started from an
    /// extrapolation of the previous ones. A direction where D is still below
    /// the limit at the current candidate threshold (the lowest U_cr so far,
    /// or `bound`, plus twice the coarse tolerance) has, D being monotone in
    /// U there, a higher U_cr and cannot be a candidate: it costs one
    /// evaluation and is left `None`.
    fn critical_grid(
        &self,
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
        bound: f64,
    ) -> Vec<Option<CriticalWind>> {
        let n = GRID_POINTS;
        let centre = n / 2;
        let mut grid: Vec<Option<CriticalWind>> = vec![None; n];
        let mut lowest = bound;
        let mut centre_estimate = Vec::new();
        for run in [
            (0..=centre).rev().collect::<Vec<_>>(),
            (centre + 1..n).collect(),
        ] {
            let mut history: Vec<f64> = std::mem::take(&mut centre_estimate);
            for k in run {
                let beta = k as f64 * GRID_STEP_DEG;
                let threshold = lowest + 2.0 * COARSE_TOLERANCE_MS;
                if threshold < MAX_WIND_MS
                    && self.below_limit(beta, threshold, train_speed_ms, side, d_limit)
                {
                    history.clear();
                    continue;
                }
                // Without history: Brent on the whole range (the final
                // result's root is confirmed by the first-crossing scan).
                let whole_range = Guess {
                    speed_ms: 0.5 * MAX_WIND_MS,
                    half_width_ms: 0.5 * MAX_WIND_MS,
                };
                let (c, estimate) = self.critical_with_guess(
                    beta,
                    train_speed_ms,
                    side,
                    d_limit,
                    Some(extrapolate(&history).unwrap_or(whole_range)),
                    2.0 * COARSE_TOLERANCE_MS,
                );
                lowest = lowest.min(c.ordering_ms());
                grid[k] = Some(c);
                history.push(estimate);
                if k == centre {
                    centre_estimate = vec![estimate];
                }
            }
        }
        grid
    }

    /// Whether D at the grid direction nearest `direction_deg` (1° grid) on
    /// `wind_side` is at or above `d_limit`. Then so is [`RtriCase::worst_d`]
    /// at these speeds, whose grid holds that very point: a one-evaluation
    /// proof that a running speed is unsafe, which leaves the search's
    /// answer unchanged.
    pub fn exceeds_on_grid(
        &self,
        wind_speed_ms: f64,
        train_speed_ms: f64,
        direction_deg: f64,
        wind_side: WindSide,
        d_limit: f64,
    ) -> bool {
        let k = (direction_deg / GRID_STEP_DEG)
            .round()
            .clamp(0.0, (GRID_POINTS - 1) as f64) as usize;
        self.d_on_grid(wind_speed_ms, train_speed_ms, k, wind_side)
            .value()
            >= d_limit
    }

    /// D at grid direction `k` (β = k × 1°), with the grid's trigonometry.
    fn d_on_grid(
        &self,
        wind_speed_ms: f64,
        train_speed_ms: f64,
        k: usize,
        wind_side: WindSide,
    ) -> DValue {
        let c = Condition {
            wind_speed_ms,
            direction_deg: k as f64 * GRID_STEP_DEG,
            train_speed_ms,
            wind_side,
        };
        self.evaluate_with_trig(&c, GRID_TRIG[k]).d
    }

    /// D < limit at wind speed `u` from direction `beta`.
    fn below_limit(
        &self,
        beta: f64,
        u: f64,
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
    ) -> bool {
        let c = Condition {
            wind_speed_ms: u,
            direction_deg: beta,
            train_speed_ms,
            wind_side: side,
        };
        self.d(&c) < d_limit
    }

    /// The highest D over β ∈ [0°, 180°] and the section's wind sides at wind
    /// speed `wind_speed_ms`: 1° grid, then golden section. D_HBN at the
    /// worst direction (`physics.md` §7, `operations.md` §3).
    pub fn worst_d(&self, wind_speed_ms: f64, train_speed_ms: f64) -> WorstD {
        let mut best: Option<WorstD> = None;
        for &side in self.section().wind_sides() {
            let candidate = self.worst_d_on_side(wind_speed_ms, train_speed_ms, side);
            if best.is_none_or(|b| candidate.d.value() > b.d.value()) {
                best = Some(candidate);
            }
        }
        best.expect("a section has at least one wind side")
    }

    fn worst_d_on_side(&self, wind_speed_ms: f64, train_speed_ms: f64, side: WindSide) -> WorstD {
        let at = |direction_deg: f64| {
            self.evaluate(&Condition {
                wind_speed_ms,
                direction_deg,
                train_speed_ms,
                wind_side: side,
            })
            .d
        };
        let on_grid = |k: usize| self.d_on_grid(wind_speed_ms, train_speed_ms, k, side);
        let mut best = WorstD {
            d: on_grid(0),
            direction_deg: 0.0,
            wind_side: side,
        };
        for k in 1..GRID_POINTS {
            let beta = k as f64 * GRID_STEP_DEG;
            let d = on_grid(k);
            if d.value() > best.d.value() {
                best = WorstD {
                    d,
                    direction_deg: beta,
                    wind_side: side,
                };
            }
        }
        if best.d == DValue::UnstableSuspension {
            return best;
        }
        let k = best.direction_deg;
        let (beta, neg_d) = golden_section_min(
            |beta| -at(beta).value(),
            (k - GRID_STEP_DEG).max(0.0),
            (k + GRID_STEP_DEG).min(180.0),
            DIRECTION_TOLERANCE_DEG,
        );
        if -neg_d > best.d.value() {
            best.d = at(beta);
            best.direction_deg = beta;
        }
        best
    }
}

/// A grid point's U_cr for ordering: +∞ when it was ruled out.
fn grid_key(c: &Option<CriticalWind>) -> f64 {
    c.map_or(f64::INFINITY, |c| c.ordering_ms())
}

/// Runs `(first, last)` of adjacent grid points at or below `threshold`.
fn candidate_runs(grid: &[Option<CriticalWind>], threshold: f64) -> Vec<(usize, usize)> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for (k, c) in grid.iter().enumerate() {
        if grid_key(c) > threshold {
            continue;
        }
        match runs.last_mut() {
            Some((_, last)) if *last + 1 == k => *last = k,
            _ => runs.push((k, k)),
        }
    }
    runs
}

/// A prediction of the next grid root from up to three previous root
/// estimates (quadratic, linear or constant extrapolation), bracketed to the
/// coarse tolerance. Estimates of 0 or +∞ (no root) end the history.
fn extrapolate(previous: &[f64]) -> Option<Guess> {
    let roots: Vec<f64> = previous
        .iter()
        .rev()
        .take(3)
        .copied()
        .take_while(|u| u.is_finite() && *u > 0.0)
        .collect();
    let speed_ms = match roots[..] {
        [r1, r2, r3] => 3.0 * r1 - 3.0 * r2 + r3,
        [r1, r2] => 2.0 * r1 - r2,
        [r1] => r1,
        _ => return None,
    };
    Some(Guess {
        speed_ms,
        half_width_ms: COARSE_TOLERANCE_MS,
    })
}

type Point = (f64, f64);

/// The first step `(u − 0.5, u)` of a scan from 0 m/s in [`SCAN_STEP_MS`]
/// steps where f changes sign, or `(0, f(0))` twice if f(0) ≥ 0, or the last
/// step below 150 m/s if f never reaches 0.
///
/// Why a scan: D is not monotone in U for tail-quarter winds on a running
/// train (the tail component first cancels the running wind): D(U) rises,
/// dips and rises again, so a bracket [0, 150] can hold three roots for a
/// limit just below a local maximum (D ≈ 0.8656 at U ≈ 84.4 m/s, dipping by
/// 4e-4 over about 1 m/s, for the shipped Shinkansen car on a bridge at
/// 320 km/h, β = 152°). The scan returns the first crossing unless D crosses
/// the limit twice within one step.
fn first_crossing(f: &impl Fn(f64) -> f64) -> (Point, Point) {
    let mut lo = (0.0, f(0.0));
    if lo.1 >= 0.0 {
        return (lo, lo);
    }
    loop {
        let x = (lo.0 + SCAN_STEP_MS).min(MAX_WIND_MS);
        let p = (x, f(x));
        if p.1 >= 0.0 || x >= MAX_WIND_MS {
            return (lo, p);
        }
        lo = p;
    }
}

/// A bracket of `f` from a guess: [g − h, g + h] (within [0, 150] m/s),
/// moved outward with steps growing ×4 until f changes sign or an end of
/// the range is reached. Returns `(lower, upper)`; the caller checks the
/// signs (f(lower) ≥ 0 only at 0 m/s, f(upper) < 0 only at 150 m/s).
fn grow_bracket(f: &impl Fn(f64) -> f64, g: Guess) -> (Point, Point) {
    let lo_x = (g.speed_ms - g.half_width_ms).max(0.0);
    let hi_x = (g.speed_ms + g.half_width_ms).min(MAX_WIND_MS);
    if lo_x >= hi_x {
        return first_crossing(f);
    }
    let (mut lo, mut hi) = ((lo_x, f(lo_x)), (hi_x, f(hi_x)));
    let mut step = 4.0 * (hi_x - lo_x);
    if lo.1 >= 0.0 {
        while lo.1 >= 0.0 && lo.0 > 0.0 {
            hi = lo;
            let x = (lo.0 - step).max(0.0);
            lo = (x, f(x));
            step *= 4.0;
        }
    } else {
        while hi.1 < 0.0 && hi.0 < MAX_WIND_MS {
            lo = hi;
            let x = (hi.0 + step).min(MAX_WIND_MS);
            hi = (x, f(x));
            step *= 4.0;
        }
    }
    (lo, hi)
}
