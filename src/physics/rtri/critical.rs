//! Critical wind speed U_cr (root of D(U) = D_lim) and the worst wind
//! direction (`physics.md` §7): root bracketed on [0, 150] m/s to 1e-6 m/s,
//! minimum over β ∈ [0°, 180°] on a 1° grid refined by golden section.

use super::equation::{Condition, DValue, RtriCase};
use super::section::WindSide;
use super::solve::{Bracket, brent_root, golden_section_min};
use serde::Serialize;

/// Upper end of the wind-speed search interval (m/s).
pub const MAX_WIND_MS: f64 = 150.0;
/// Tolerance of U_cr: the reported value is within this of the root (m/s).
pub const WIND_TOLERANCE_MS: f64 = 1e-6;
/// Width of the final golden-section bracket of the worst direction (degrees);
/// the spec asks for the direction to 0.05°.
pub const DIRECTION_TOLERANCE_DEG: f64 = 0.01;
/// Direction grid step (degrees).
const GRID_STEP_DEG: f64 = 1.0;

/// The critical wind speed at one direction, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum CriticalWind {
    /// D(U) reaches the limit at `speed_ms`; `bracket_ms` is the final
    /// bracket, D(bracket[0]) < limit ≤ D(bracket[1]).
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstDirection {
    pub critical_wind: CriticalWind,
    /// β of the minimum (degrees from the heading).
    pub direction_deg: f64,
    pub wind_side: WindSide,
    /// The 1° grid point the refinement started from.
    pub grid_direction_deg: f64,
}

/// The highest D over wind directions (and wind sides) at one wind speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorstD {
    pub d: DValue,
    pub direction_deg: f64,
    pub wind_side: WindSide,
}

/// A guess for the root, with the step used to bracket it.
#[derive(Debug, Clone, Copy)]
struct Guess {
    speed_ms: f64,
    step_ms: f64,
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
        self.critical_with_guess(direction_deg, train_speed_ms, wind_side, d_limit, None)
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

    /// U_cr given D(0) < limit, starting from an optional guess: the bracket
    /// is grown from the guess (steps ×4) before Brent's method closes it.
    fn critical_with_guess(
        &self,
        direction_deg: f64,
        train_speed_ms: f64,
        wind_side: WindSide,
        d_limit: f64,
        guess: Option<Guess>,
    ) -> CriticalWind {
        let f = |u: f64| {
            self.d(&Condition {
                wind_speed_ms: u,
                direction_deg,
                train_speed_ms,
                wind_side,
            }) - d_limit
        };
        let (lo, hi) = match guess {
            Some(g) => grow_bracket(&f, g),
            None => ((0.0, f(0.0)), (MAX_WIND_MS, f(MAX_WIND_MS))),
        };
        if hi.1 >= 0.0 {
            CriticalWind::from_bracket(brent_root(f, lo, hi, WIND_TOLERANCE_MS))
        } else {
            CriticalWind::AboveSearchRange {
                upper_ms: MAX_WIND_MS,
            }
        }
    }

    /// The minimum of U_cr over β ∈ [0°, 180°] and over the section's wind
    /// sides: 1° grid, then golden section on the grid minimum's neighbours.
    pub fn worst_direction(&self, train_speed_ms: f64, d_limit: f64) -> WorstDirection {
        let mut best: Option<WorstDirection> = None;
        for &side in self.section().wind_sides() {
            let candidate = if self.at_limit_without_wind(train_speed_ms, side, d_limit) {
                WorstDirection {
                    critical_wind: CriticalWind::AtLimitWithoutWind,
                    direction_deg: 90.0,
                    wind_side: side,
                    grid_direction_deg: 90.0,
                }
            } else {
                self.worst_direction_on_side(train_speed_ms, side, d_limit)
            };
            if best.is_none_or(|b| {
                candidate.critical_wind.ordering_ms() < b.critical_wind.ordering_ms()
            }) {
                best = Some(candidate);
            }
        }
        best.expect("a section has at least one wind side")
    }

    fn worst_direction_on_side(
        &self,
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
    ) -> WorstDirection {
        let grid = self.critical_grid(train_speed_ms, side, d_limit);
        let (k, grid_best) = grid
            .iter()
            .enumerate()
            .fold((0, grid[0]), |(kb, b), (k, &c)| {
                if c.ordering_ms() < b.ordering_ms() {
                    (k, c)
                } else {
                    (kb, b)
                }
            });
        let beta_k = k as f64 * GRID_STEP_DEG;
        let mut result = WorstDirection {
            critical_wind: grid_best,
            direction_deg: beta_k,
            wind_side: side,
            grid_direction_deg: beta_k,
        };
        if grid_best.speed_ms().is_none() {
            return result; // every direction is above the search range
        }
        golden_section_min(
            |beta| {
                let guess = Guess {
                    speed_ms: result.critical_wind.ordering_ms(),
                    step_ms: 0.01,
                };
                let c = self.critical_with_guess(beta, train_speed_ms, side, d_limit, Some(guess));
                if c.ordering_ms() < result.critical_wind.ordering_ms() {
                    result.critical_wind = c;
                    result.direction_deg = beta;
                }
                c.ordering_ms()
            },
            (beta_k - GRID_STEP_DEG).max(0.0),
            (beta_k + GRID_STEP_DEG).min(180.0),
            DIRECTION_TOLERANCE_DEG,
        );
        result
    }

    /// U_cr at every grid direction 0°, 1°, …, 180°, each root started from a
    /// linear extrapolation of the two previous ones.
    fn critical_grid(
        &self,
        train_speed_ms: f64,
        side: WindSide,
        d_limit: f64,
    ) -> Vec<CriticalWind> {
        let n = (180.0 / GRID_STEP_DEG) as usize + 1;
        let mut out: Vec<CriticalWind> = Vec::with_capacity(n);
        for k in 0..n {
            let guess = extrapolate(&out);
            let beta = k as f64 * GRID_STEP_DEG;
            out.push(self.critical_with_guess(beta, train_speed_ms, side, d_limit, guess));
        }
        out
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
        let n = (180.0 / GRID_STEP_DEG) as usize + 1;
        let mut best = WorstD {
            d: at(0.0),
            direction_deg: 0.0,
            wind_side: side,
        };
        for k in 1..n {
            let beta = k as f64 * GRID_STEP_DEG;
            let d = at(beta);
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

/// A guess for the next grid root from the previous ones.
fn extrapolate(previous: &[CriticalWind]) -> Option<Guess> {
    let roots: Vec<f64> = previous
        .iter()
        .rev()
        .take(2)
        .map_while(|c| match c {
            CriticalWind::Root { speed_ms, .. } => Some(*speed_ms),
            _ => None,
        })
        .collect();
    match roots[..] {
        [r1, r2] => Some(Guess {
            speed_ms: 2.0 * r1 - r2,
            step_ms: (0.5 * (r1 - r2).abs()).max(1e-3),
        }),
        [r1] => Some(Guess {
            speed_ms: r1,
            step_ms: 0.02 * r1 + 1e-3,
        }),
        _ => None,
    }
}

type Point = (f64, f64);

/// Grow a bracket of `f` around a guess, given f(0) < 0 (evaluated only if
/// the bracket reaches 0). Returns
/// `(below, upper)` with f(below) < 0; f(upper) ≥ 0 unless the upper end
/// reached `MAX_WIND_MS` without a sign change.
fn grow_bracket(f: &impl Fn(f64) -> f64, g: Guess) -> (Point, Point) {
    let x0 = g.speed_ms.clamp(0.0, MAX_WIND_MS);
    if x0 <= 0.0 {
        return ((0.0, f(0.0)), (MAX_WIND_MS, f(MAX_WIND_MS)));
    }
    let mut p = (x0, f(x0));
    let mut step = g.step_ms;
    if p.1 >= 0.0 {
        loop {
            let x = p.0 - step;
            if x <= 0.0 {
                return ((0.0, f(0.0)), p);
            }
            let q = (x, f(x));
            if q.1 < 0.0 {
                return (q, p);
            }
            p = q;
            step *= 4.0;
        }
    }
    loop {
        let x = (p.0 + step).min(MAX_WIND_MS);
        let q = (x, f(x));
        if q.1 >= 0.0 || x >= MAX_WIND_MS {
            return (p, q);
        }
        p = q;
        step *= 4.0;
    }
}
