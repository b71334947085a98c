//! Static equilibrium, solved by Newton's method (`vehicle-model.md` §2:
//! "solved, not guessed"). Unknowns: the 42 coordinates with all velocities
//! zero; residual: force and moment (track axes) on each body. The Jacobian
//! is the central-difference one; the Newton step uses an SVD
//! pseudo-inverse, because a standing car on rolling wheels has one neutral
//! direction (the whole car rolling along the track), and a backtracking
//! line search.

use super::bodies::{self, Coords, N_BODIES, N_DOF, State};
use super::{GRAVITY, Loads, Snapshot, Vehicle, VehicleError};
use nalgebra::SMatrix;

/// Newton iteration limit and tolerances.
const MAX_ITERATIONS: usize = 60;
/// Residual tolerance relative to the car's weight W.
const RELATIVE_TOLERANCE: f64 = 1e-11;
/// A Newton step below this (m, rad), or a step without descent, with a
/// residual below LOOSE_TOLERANCE × W is converged to the round-off and
/// saturation floor (a wheel whose creep force is saturated has no tangent
/// stiffness left; the floor is then a fraction of a newton in a wheelset's
/// spin moment). The residual is reported with the equilibrium.
const STEP_TOLERANCE: f64 = 1e-13;
const LOOSE_TOLERANCE: f64 = 1e-6;
/// Forward-difference step for the Jacobian (m or rad), at most a tenth of
/// the static wheel overlap P₀/k_H so that no wheel lifts during the differencing.
fn fd_step(vehicle: &Vehicle) -> f64 {
    (0.1 * vehicle.design_wheel_load() / vehicle.parameters().contact.normal_stiffness_n_per_m)
        .min(1e-7)
}

impl Vehicle {
    /// The static equilibrium under gravity alone (straight level track).
    pub fn static_equilibrium(&self) -> Result<Equilibrium, VehicleError> {
        solve(self, &Loads::default())
    }
}

/// A solved equilibrium.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    pub state: State,
    pub snapshot: Snapshot,
    pub iterations: usize,
    /// Largest residual force or moment component at the solution (N, N·m).
    pub residual: f64,
}

impl Equilibrium {
    /// The eight wheel loads P (N).
    pub fn wheel_loads(&self) -> [f64; 8] {
        self.snapshot.contacts.map(|c| c.normal)
    }
}

/// Generalised residual: per body, force then moment about its CG (track axes).
pub fn residual(vehicle: &Vehicle, q: &Coords, loads: &Loads) -> Coords {
    residual_of(vehicle, Unknowns::Coordinates, q, loads)
}

/// What Newton's 42 unknowns are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unknowns {
    /// The 42 coordinates, every velocity zero: a static equilibrium.
    Coordinates,
    /// The coordinates, except that each wheelset's spin angle (neutral in a
    /// [`Vehicle::spin_invariant`] model) is replaced by its spin-rate
    /// perturbation ω_y, every other velocity zero: the steady state of a
    /// running car, whose off-centre wheelsets roll on radii 2 λ y_w apart
    /// and settle at a small ω_y ([`Vehicle::rebase_spin`]).
    RunningSpin,
}

/// Index of wheelset `w`'s spin angle among the coordinates.
fn spin_index(w: usize) -> usize {
    6 * bodies::wheelset(w) + 4
}

impl Unknowns {
    /// The state of unknowns `x`.
    fn state(self, x: &Coords) -> State {
        let mut s = state_of(x);
        if self == Unknowns::RunningSpin {
            for w in 0..4 {
                let i = spin_index(w);
                s[i] = 0.0;
                s[N_DOF + i] = x[i];
            }
        }
        s
    }
}

fn residual_of(vehicle: &Vehicle, u: Unknowns, x: &Coords, loads: &Loads) -> Coords {
    let snap = vehicle.evaluate(&u.state(x), loads);
    let mut r = Coords::zeros();
    for k in 0..N_BODIES {
        let w = &snap.wrenches[k];
        for i in 0..3 {
            r[6 * k + i] = w.force[i];
            r[6 * k + 3 + i] = w.torque[i];
        }
    }
    r
}

/// A state at rest at coordinates q.
pub fn state_of(q: &Coords) -> State {
    let mut s = State::zeros();
    s.fixed_rows_mut::<N_DOF>(0).copy_from(q);
    s
}

/// Central-difference Jacobian ∂r/∂q.
pub fn jacobian(vehicle: &Vehicle, q: &Coords, loads: &Loads) -> SMatrix<f64, N_DOF, N_DOF> {
    jacobian_of(vehicle, Unknowns::Coordinates, q, loads)
}

fn jacobian_of(
    vehicle: &Vehicle,
    u: Unknowns,
    x: &Coords,
    loads: &Loads,
) -> SMatrix<f64, N_DOF, N_DOF> {
    let mut j = SMatrix::<f64, N_DOF, N_DOF>::zeros();
    let h = fd_step(vehicle);
    for c in 0..N_DOF {
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += h;
        xm[c] -= h;
        let col =
            (residual_of(vehicle, u, &xp, loads) - residual_of(vehicle, u, &xm, loads)) / (2.0 * h);
        j.set_column(c, &col);
    }
    j
}

/// The steady state of the car running at its speed under constant `loads`:
/// for a [`Vehicle::spin_invariant`] model, every coordinate constant and
/// every velocity zero except the wheelsets' spin-rate perturbations
/// ([`Unknowns::RunningSpin`], solved as Newton's unknowns in place of the
/// neutral spin angles); otherwise (a standing or slow car, whose wheels
/// stick on their low-speed spring) the static equilibrium [`solve`]. Under
/// constant loads a stable car settles there, so its wheel loads are those
/// of the settled run (`docs/vehicle-model.md` "Trimmed span").
pub fn steady_state(vehicle: &Vehicle, loads: &Loads) -> Result<Equilibrium, VehicleError> {
    if !vehicle.spin_invariant() {
        return solve(vehicle, loads);
    }
    let u = Unknowns::RunningSpin;
    let direct = newton(vehicle, u, loads, &Coords::zeros(), LOOSE_TOLERANCE);
    direct.map(|s| s.equilibrium).or_else(|error| {
        let mut result = Err(error);
        let mut increments = 2;
        while result.is_err() && increments <= 64 {
            result = continuation_of(vehicle, u, loads, increments);
            increments *= 2;
        }
        result
    })
}

/// The car following slowly varying loads quasi-statically at τ = 0:
/// the [`steady_state`] under `loads_at(0)`, its velocities those of the
/// steady state moving with the loads, q̇ = (−3 q(0) + 4 q(δ) − q(2δ)) / 2δ
/// (the one-sided second-order difference, δ = `delta`), each wheelset's
/// spin-rate perturbation that of τ = 0. Started from rest instead, a car on
/// moving loads carries a transient of the velocity it lacks (about q̇ / ω of
/// its slowest mode) through the whole run.
pub fn following_state(
    vehicle: &Vehicle,
    loads_at: &dyn Fn(f64) -> Loads,
    delta: f64,
) -> Result<Equilibrium, VehicleError> {
    let at = |k: f64| steady_state(vehicle, &loads_at(k * delta));
    let (mut start, q1, q2) = (at(0.0)?, at(1.0)?.state, at(2.0)?.state);
    let spins: [usize; 4] = std::array::from_fn(spin_index);
    for i in (0..N_DOF).filter(|i| !spins.contains(i) || !vehicle.spin_invariant()) {
        start.state[N_DOF + i] = (-3.0 * start.state[i] + 4.0 * q1[i] - q2[i]) / (2.0 * delta);
    }
    start.snapshot = vehicle.evaluate(&start.state, &loads_at(0.0));
    Ok(start)
}

/// Solve from the design geometry; if Newton fails, by load continuation
/// (the loads applied in 2, 4, … 64 equal increments, each solved from the last).
pub fn solve(vehicle: &Vehicle, loads: &Loads) -> Result<Equilibrium, VehicleError> {
    solve_from(vehicle, loads, &Coords::zeros()).or_else(|e| by_continuation(vehicle, loads, e))
}

/// Load continuation in 2, 4, … 64 increments until one converges; `error`
/// (the direct solve's) when none does.
fn by_continuation(
    vehicle: &Vehicle,
    loads: &Loads,
    error: VehicleError,
) -> Result<Equilibrium, VehicleError> {
    let mut result = Err(error);
    let mut increments = 2;
    while result.is_err() && increments <= 64 {
        result = continuation(vehicle, loads, increments);
        increments *= 2;
    }
    result
}

fn continuation(
    vehicle: &Vehicle,
    loads: &Loads,
    increments: usize,
) -> Result<Equilibrium, VehicleError> {
    continuation_of(vehicle, Unknowns::Coordinates, loads, increments)
}

fn continuation_of(
    vehicle: &Vehicle,
    u: Unknowns,
    loads: &Loads,
    increments: usize,
) -> Result<Equilibrium, VehicleError> {
    let mut x = Coords::zeros();
    let mut last = None;
    for n in 1..=increments {
        let scaled = loads.scaled(n as f64 / increments as f64);
        let eq = newton(vehicle, u, &scaled, &x, LOOSE_TOLERANCE)?;
        x = eq.unknowns;
        last = Some(eq.equilibrium);
    }
    last.ok_or(VehicleError::Equilibrium {
        residual: f64::NAN,
        iterations: 0,
    })
}

/// Solve from an initial guess of the coordinates.
pub fn solve_from(
    vehicle: &Vehicle,
    loads: &Loads,
    guess: &Coords,
) -> Result<Equilibrium, VehicleError> {
    newton(
        vehicle,
        Unknowns::Coordinates,
        loads,
        guess,
        LOOSE_TOLERANCE,
    )
    .map(|s| s.equilibrium)
}

/// Newton's solution: the equilibrium and its unknowns.
struct Solved {
    equilibrium: Equilibrium,
    unknowns: Coords,
}

/// Newton from `guess`; a stalled iteration is converged when its residual
/// is at most `floor` × W (the round-off and saturation floor).
fn newton(
    vehicle: &Vehicle,
    u: Unknowns,
    loads: &Loads,
    guess: &Coords,
    floor: f64,
) -> Result<Solved, VehicleError> {
    let weight: f64 = vehicle.masses().iter().sum::<f64>() * GRAVITY;
    let tol = RELATIVE_TOLERANCE * weight;
    let done = |q: &Coords, iterations: usize, residual: f64| {
        let state = u.state(q);
        Solved {
            equilibrium: Equilibrium {
                state,
                snapshot: vehicle.evaluate(&state, loads),
                iterations,
                residual,
            },
            unknowns: *q,
        }
    };
    let mut q = *guess;
    let mut r = residual_of(vehicle, u, &q, loads);
    let mut norm = r.amax();
    for it in 0..MAX_ITERATIONS {
        if !norm.is_finite() {
            break;
        }
        if norm <= tol {
            return Ok(done(&q, it, norm));
        }
        let jac = jacobian_of(vehicle, u, &q, loads);
        let svd = jac.svd(true, true);
        let eps = 1e-12 * svd.singular_values.max();
        let Ok(step) = svd.solve(&(-r), eps) else {
            break;
        };
        if step.amax() < STEP_TOLERANCE && norm <= floor * weight {
            // converged to round-off (stiff cases: the residual cannot fall further)
            return Ok(done(&q, it, norm));
        }
        let mut alpha = 1.0;
        loop {
            let q_try = q + step * alpha;
            let r_try = residual_of(vehicle, u, &q_try, loads);
            let n_try = r_try.amax();
            if n_try < norm {
                q = q_try;
                r = r_try;
                norm = n_try;
                break;
            }
            alpha *= 0.5;
            if alpha < 1e-3 {
                // no descent left: round-off floor (converged if small) or failure
                if norm <= floor * weight {
                    return Ok(done(&q, it, norm));
                }
                return Err(VehicleError::Equilibrium {
                    residual: norm,
                    iterations: it,
                });
            }
        }
    }
    Err(VehicleError::Equilibrium {
        residual: norm,
        iterations: MAX_ITERATIONS,
    })
}

/// Residual tolerance of [`Follower`] relative to W: a wheel-load error below
/// 10⁻⁷ W (about 0.03 N for the shipped commuter car, 10⁻⁶ of P₀).
const FOLLOW_TOLERANCE: f64 = 1e-7;
/// The saturation floor [`Follower`] accepts from Newton, relative to W:
/// 10⁻⁵ W (about 3 N for the shipped car, 10⁻⁴ of P₀). A wheel whose
/// tangential force is at its friction limit leaves a fraction of a newton
/// in a wheelset's spin moment that Newton cannot remove; it does not move
/// the wheel loads. The largest residual accepted is reported.
const FOLLOW_FLOOR: f64 = 1e-5;
/// Chord iterations before the Jacobian is refreshed.
const CHORD_ITERATIONS: usize = 25;

/// Equilibria along a slowly changing load history (the quasi-static
/// response to an encounter): each solve starts from the previous solution
/// and iterates q ← q − J⁺ r(q) with the pseudo-inverse J⁺ of the last
/// Jacobian (the chord method: one residual per iteration, no Jacobian).
/// When the chord iteration stalls or diverges, Newton runs from the
/// previous solution, then from the design geometry (both accepting the
/// saturation floor [`FOLLOW_FLOOR`]), and its Jacobian becomes the new J⁺;
/// load continuation (as in [`solve`]) is the last resort.
pub struct Follower<'a> {
    vehicle: &'a Vehicle,
    q: Coords,
    inverse: Option<SMatrix<f64, N_DOF, N_DOF>>,
    refreshes: usize,
}

impl<'a> Follower<'a> {
    /// A follower starting from the design geometry.
    pub fn new(vehicle: &'a Vehicle) -> Self {
        Follower {
            vehicle,
            q: Coords::zeros(),
            inverse: None,
            refreshes: 0,
        }
    }

    /// How many times the Jacobian was computed.
    pub fn refreshes(&self) -> usize {
        self.refreshes
    }

    /// The equilibrium under `loads`, from the previous one.
    pub fn solve(&mut self, loads: &Loads) -> Result<Equilibrium, VehicleError> {
        if let Some(eq) = self.chord(loads) {
            return Ok(eq);
        }
        let coords = Unknowns::Coordinates;
        let eq = newton(self.vehicle, coords, loads, &self.q, FOLLOW_FLOOR)
            .or_else(|_| newton(self.vehicle, coords, loads, &Coords::zeros(), FOLLOW_FLOOR))
            .map(|s| s.equilibrium)
            .or_else(|e| by_continuation(self.vehicle, loads, e))?;
        self.q = eq.state.fixed_rows::<N_DOF>(0).into_owned();
        self.refresh(loads);
        Ok(eq)
    }

    fn chord(&mut self, loads: &Loads) -> Option<Equilibrium> {
        let inverse = self.inverse.as_ref()?;
        let weight: f64 = self.vehicle.masses().iter().sum::<f64>() * GRAVITY;
        let mut q = self.q;
        let mut r = residual(self.vehicle, &q, loads);
        let mut norm = r.amax();
        for it in 0..CHORD_ITERATIONS {
            if norm <= FOLLOW_TOLERANCE * weight {
                self.q = q;
                return Some(Equilibrium {
                    state: state_of(&q),
                    snapshot: self.vehicle.evaluate(&state_of(&q), loads),
                    iterations: it,
                    residual: norm,
                });
            }
            q -= inverse * r;
            r = residual(self.vehicle, &q, loads);
            let next = r.amax();
            if next.is_nan() || next >= norm {
                return None; // diverging or stalled: refresh the Jacobian
            }
            norm = next;
        }
        None
    }

    fn refresh(&mut self, loads: &Loads) {
        self.refreshes += 1;
        let svd = jacobian(self.vehicle, &self.q, loads).svd(true, true);
        let eps = 1e-12 * svd.singular_values.max();
        self.inverse = svd.pseudo_inverse(eps).ok();
    }
}
