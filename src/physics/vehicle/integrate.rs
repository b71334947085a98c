//! Time integration (`vehicle-model.md` §2).
//!
//! - [`Method::Rk4`]: classical fixed-step Runge–Kutta 4, the default; the
//!   state lives on the stack and a step allocates nothing.
//! - [`Method::Trapezoidal`]: the independent verification integrator, the
//!   implicit trapezoidal rule y₊ = y + h/2 (f(y) + f(y₊)) (A-stable, 2nd
//!   order, no numerical damping), solved by modified Newton on the
//!   numerically linearised system (I − h/2 J) Δ = −G with a
//!   forward-difference Jacobian J, refreshed when Newton slows down.
//!
//! One loop, [`integrate`], steps either method over a fixed grid and calls
//! a [`StepObserver`] at every grid point: [`simulate`] records the response
//! and a trace with it, the encounter simulation its pass, series and
//! progress (`crate::physics::simulation`).
//!
//! A non-finite state, a runaway (a body beyond the model's range of
//! motion) or a Newton failure is a [`VehicleError`], never a D.

use super::bodies::{N_BODIES, N_DOF, N_STATE, State};
use super::{LoadInput, Snapshot, Vehicle, VehicleError};
use crate::physics::response::{DMetrics, Response, ResponseTracker, Sample};
use nalgebra::{DMatrix, DVector};

/// Largest CG displacement (m) and rotation (rad) of any body the model accepts.
pub const MAX_DISPLACEMENT_M: f64 = 1.0;
pub const MAX_ROTATION_RAD: f64 = 0.6;
/// Largest wheelset spin perturbation (rad), below the pitch singularity.
/// Where the model is spin-invariant, [`Vehicle::rebase_spin`] keeps it
/// below `SPIN_REBASE_RAD` (0.5 rad), so exceeding it means a wheelset
/// really spinning away (or a model with a spin-dependent force).
pub const MAX_SPIN_PERTURBATION_RAD: f64 = 1.2;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Rk4,
    Trapezoidal,
}

/// Fixed-step simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub method: Method,
    /// Step h (s).
    pub step: f64,
    /// Simulated time from t = 0 (s).
    pub duration: f64,
    /// Start of the D averaging window (for D_S), if any.
    pub average_from: Option<f64>,
    /// Record a trace point every this many steps (0: no trace).
    pub trace_every: usize,
    /// RK4 only: a step that starts with a wheel load below
    /// [`REFINE_LOAD_FRACTION`] × P₀ (near or in a lift-off, where the
    /// contact force is not smooth) is taken as this many equal sub-steps
    /// (1: never refined). Deterministic: the choice depends on the state only.
    pub event_substeps: usize,
}

/// Wheel-load fraction of P₀ below which an RK4 step is refined.
pub const REFINE_LOAD_FRACTION: f64 = 0.1;

impl Settings {
    pub fn rk4(step: f64, duration: f64) -> Self {
        Self {
            method: Method::Rk4,
            step,
            duration,
            average_from: None,
            trace_every: 0,
            event_substeps: 1,
        }
    }

    fn steps(&self) -> Result<usize, VehicleError> {
        let ok = self.step.is_finite()
            && self.step > 0.0
            && self.duration.is_finite()
            && self.duration >= 0.0;
        if !ok {
            return Err(VehicleError::Settings(format!(
                "step {} s and duration {} s must be finite and positive",
                self.step, self.duration
            )));
        }
        Ok((self.duration / self.step).round() as usize)
    }
}

/// One recorded point of the time history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    pub t: f64,
    pub wheel_loads: [f64; 8],
    pub body_roll: f64,
    pub body_lateral: f64,
}

/// A finished simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub response: Response,
    pub final_state: State,
    pub steps: usize,
    pub trace: Vec<TracePoint>,
    /// ∫ non-potential power dt (J): with dampers and creep off, the energy
    /// balance is E(t) − E(0) = this work (V7). RK4 only (0 for the trapezoidal rule).
    pub non_potential_work: f64,
}

/// The response quantities of one state (wheel loads, body roll and
/// lateral position, bump stops).
pub(crate) fn sample(t: f64, y: &State, snap: &Snapshot) -> Sample {
    Sample {
        t,
        wheel_loads: snap.contacts.map(|c| c.normal),
        body_roll: y[3],
        body_lateral: y[1],
        stop_deflection: snap.stops.map(|s| s.deflection.y),
        stop_contact: snap.stops.map(|s| s.stop_contact),
    }
}

/// Error if the state is not finite or a body left the model's range.
pub fn check_state(t: f64, y: &State) -> Result<(), VehicleError> {
    if y.iter().any(|x| !x.is_finite()) {
        return Err(VehicleError::NonFinite { t });
    }
    for k in 0..N_BODIES {
        for i in 0..3 {
            let (d, a) = (y[6 * k + i].abs(), y[6 * k + 3 + i].abs());
            if d > MAX_DISPLACEMENT_M {
                return Err(VehicleError::Runaway {
                    t,
                    what: "body displacement (m)",
                    value: d,
                    limit: MAX_DISPLACEMENT_M,
                });
            }
            // a wheelset's pitch is its spin perturbation: only the Tait–Bryan
            // singularity at 90° limits it
            let (what, limit) = if k >= 3 && i == 1 {
                (
                    "wheelset spin perturbation (rad)",
                    MAX_SPIN_PERTURBATION_RAD,
                )
            } else {
                ("body rotation (rad)", MAX_ROTATION_RAD)
            };
            if a > limit {
                return Err(VehicleError::Runaway {
                    t,
                    what,
                    value: a,
                    limit,
                });
            }
        }
    }
    Ok(())
}

/// One classical RK4 step from (t, y) with k₁ = f(t, y) and its snapshot
/// given; returns y₊ and the step's non-potential work, the power
/// integrated with the same RK4 weights (the augmented system).
pub fn rk4_step<L: LoadInput + ?Sized>(
    vehicle: &Vehicle,
    loads: &L,
    t: f64,
    y: &State,
    k1: (&State, &Snapshot),
    h: f64,
) -> (State, f64) {
    let mid = loads.loads(t + 0.5 * h);
    let (mut k2, mut k3, mut k4) = (State::zeros(), State::zeros(), State::zeros());
    let mut stage = y + k1.0 * (0.5 * h);
    let p2 = vehicle.rate(&stage, &mid, &mut k2);
    stage = y + k2 * (0.5 * h);
    let p3 = vehicle.rate(&stage, &mid, &mut k3);
    stage = y + k3 * h;
    let p4 = vehicle.rate(&stage, &loads.loads(t + h), &mut k4);
    let power = k1.1.non_potential_power + 2.0 * (p2 + p3) + p4;
    (
        y + (k1.0 + (k2 + k3) * 2.0 + k4) * (h / 6.0),
        power * h / 6.0,
    )
}

/// The implicit trapezoidal integrator's Newton machinery.
struct Trapezoidal {
    lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

const NEWTON_MAX: usize = 12;
/// After this many iterations the Jacobian is refreshed for the next step.
const NEWTON_SLOW: usize = 5;
/// Convergence: |Δ| below these per coordinate (m, rad) and per velocity (m/s, rad/s).
const NEWTON_TOL_COORD: f64 = 1e-11;
const NEWTON_TOL_VEL: f64 = 1e-8;
const JACOBIAN_STEP: f64 = 1e-7;

impl Trapezoidal {
    fn refresh<L: LoadInput + ?Sized>(
        &mut self,
        vehicle: &Vehicle,
        loads: &L,
        t: f64,
        y: &State,
        h: f64,
    ) {
        let l = loads.loads(t);
        let (f0, _) = vehicle.derivative(y, &l);
        let mut a = DMatrix::<f64>::identity(N_STATE, N_STATE);
        for c in 0..N_STATE {
            let mut yp = *y;
            yp[c] += JACOBIAN_STEP;
            let (fp, _) = vehicle.derivative(&yp, &l);
            let col = (fp - f0) * (-0.5 * h / JACOBIAN_STEP);
            for r in 0..N_STATE {
                a[(r, c)] += col[r];
            }
        }
        self.lu = Some(a.lu());
    }

    fn converged(d: &DVector<f64>) -> bool {
        (0..N_STATE).all(|i| {
            d[i].abs()
                < if i < N_DOF {
                    NEWTON_TOL_COORD
                } else {
                    NEWTON_TOL_VEL
                }
        })
    }

    /// y₊ solving G(z) = z − y − h/2 (f₀ + f(t + h, z)) = 0.
    fn step<L: LoadInput + ?Sized>(
        &mut self,
        vehicle: &Vehicle,
        loads: &L,
        t: f64,
        y: &State,
        f0: &State,
        h: f64,
    ) -> Result<(State, State, Snapshot), VehicleError> {
        let l1 = loads.loads(t + h);
        for attempt in 0..2 {
            if self.lu.is_none() || attempt == 1 {
                self.refresh(vehicle, loads, t, y, h);
            }
            let lu = self.lu.as_ref().ok_or(VehicleError::Newton {
                t,
                update: f64::NAN,
            })?;
            let mut z = y + f0 * h;
            let mut last = f64::INFINITY;
            for iteration in 0..NEWTON_MAX {
                let (f1, _) = vehicle.derivative(&z, &l1);
                let g = z - y - (f0 + f1) * (0.5 * h);
                let Some(d) = lu.solve(&DVector::from_column_slice(g.as_slice())) else {
                    break;
                };
                for i in 0..N_STATE {
                    z[i] -= d[i];
                }
                last = d.amax();
                if !last.is_finite() {
                    break;
                }
                if Self::converged(&d) {
                    let (f1, snap1) = vehicle.derivative(&z, &l1);
                    if iteration >= NEWTON_SLOW {
                        self.lu = None; // slow convergence: fresh Jacobian next step
                    }
                    return Ok((z, f1, snap1));
                }
            }
            if attempt == 1 {
                return Err(VehicleError::Newton { t, update: last });
            }
        }
        Err(VehicleError::Newton {
            t,
            update: f64::NAN,
        })
    }
}

/// What a run reports at each point of its grid: the one integrator loop
/// ([`integrate`]) calls [`StepObserver::observe`] at τ = i·h, i = 0..=n,
/// with the state there, before the step from it.
pub trait StepObserver {
    /// The error of the run: a numerical failure of the model, or whatever
    /// the observer stops the run with.
    type Error: From<VehicleError>;

    /// Grid point `i` at clock τ = `tau`: the state `y` and its snapshot
    /// (contact and bump-stop forces). An error stops the run.
    fn observe(
        &mut self,
        i: usize,
        tau: f64,
        y: &State,
        snap: &Snapshot,
    ) -> Result<(), Self::Error>;

    /// The time that a numerical failure at clock τ names (default τ).
    fn time(&self, tau: f64) -> f64 {
        tau
    }
}

/// The fixed grid of one run: `steps` steps of `step` s by `method`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub method: Method,
    /// h, s.
    pub step: f64,
    /// n: the run ends at τ = n·h.
    pub steps: usize,
    /// RK4: sub-steps of a step near a lift-off, see [`Settings::event_substeps`].
    pub event_substeps: usize,
    /// P₀ (N): a wheel below [`REFINE_LOAD_FRACTION`] × P₀ refines the step.
    pub static_loads: [f64; 8],
}

/// Where a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    pub final_state: State,
    /// ∫ non-potential power dt (J), RK4 only.
    pub non_potential_work: f64,
}

/// The one integrator loop: from `initial` under `loads` over `grid`,
/// calling `observer` at every grid point. RK4 takes a step that starts
/// with a wheel load below [`REFINE_LOAD_FRACTION`] × P₀ as
/// `event_substeps` sub-steps; after every (sub-)step the wheelset spins are
/// re-based ([`Vehicle::rebase_spin`]) and the state is checked
/// ([`check_state`], [`Vehicle::check_spin`]).
pub fn integrate<L, O>(
    vehicle: &Vehicle,
    initial: &State,
    loads: &L,
    grid: &Grid,
    observer: &mut O,
) -> Result<RunEnd, O::Error>
where
    L: LoadInput + ?Sized,
    O: StepObserver,
{
    let (n, h) = (grid.steps, grid.step);
    let mut y = *initial;
    check_state(0.0, &y)?;
    let (mut f, mut snap) = vehicle.derivative(&y, &loads.loads(0.0));
    let mut implicit = Trapezoidal { lu: None };
    let mut work = 0.0;
    for i in 0..=n {
        let tau = i as f64 * h;
        observer.observe(i, tau, &y, &snap)?;
        if i == n {
            break;
        }
        y = match grid.method {
            Method::Rk4 => {
                let parts = if near_event(&snap, &grid.static_loads) {
                    grid.event_substeps.max(1)
                } else {
                    1
                };
                let hs = h / parts as f64;
                for j in 0..parts {
                    let ts = tau + j as f64 * hs;
                    let (mut y1, dw) = rk4_step(vehicle, loads, ts, &y, (&f, &snap), hs);
                    work += dw;
                    vehicle.rebase_spin(&mut y1);
                    let t1 = observer.time(ts + hs);
                    check_state(t1, &y1)?;
                    vehicle.check_spin(t1, &y1)?;
                    (f, snap) = vehicle.derivative(&y1, &loads.loads(ts + hs));
                    y = y1;
                }
                y
            }
            Method::Trapezoidal => {
                let (mut y1, f1, s1) = implicit.step(vehicle, loads, tau, &y, &f, h)?;
                if vehicle.rebase_spin(&mut y1) {
                    // new coordinates: f and the Jacobian are re-evaluated
                    (f, snap) = vehicle.derivative(&y1, &loads.loads(tau + h));
                    implicit.lu = None;
                } else {
                    (f, snap) = (f1, s1);
                }
                let t1 = observer.time(tau + h);
                check_state(t1, &y1)?;
                vehicle.check_spin(t1, &y1)?;
                y1
            }
        };
    }
    Ok(RunEnd {
        final_state: y,
        non_potential_work: work,
    })
}

/// True when a wheel load is below [`REFINE_LOAD_FRACTION`] × P₀ (near or
/// in a lift-off, where the contact force is not smooth).
fn near_event(snap: &Snapshot, static_loads: &[f64; 8]) -> bool {
    snap.contacts
        .iter()
        .zip(static_loads)
        .any(|(c, p)| c.normal < REFINE_LOAD_FRACTION * p)
}

/// The observer of [`simulate`]: the response tracker and the trace.
struct Recorder {
    tracker: ResponseTracker,
    trace_every: usize,
    trace: Vec<TracePoint>,
}

impl StepObserver for Recorder {
    type Error = VehicleError;

    fn observe(
        &mut self,
        i: usize,
        tau: f64,
        y: &State,
        snap: &Snapshot,
    ) -> Result<(), VehicleError> {
        let s = sample(tau, y, snap);
        self.tracker.push(&s);
        if self.trace_every > 0 && i.is_multiple_of(self.trace_every) {
            self.trace.push(TracePoint {
                t: tau,
                wheel_loads: s.wheel_loads,
                body_roll: s.body_roll,
                body_lateral: s.body_lateral,
            });
        }
        Ok(())
    }
}

/// Simulate from `initial` (usually a solved equilibrium) under `loads`.
pub fn simulate<L: LoadInput + ?Sized>(
    vehicle: &Vehicle,
    initial: &State,
    loads: &L,
    settings: &Settings,
) -> Result<Simulation, VehicleError> {
    let n = settings.steps()?;
    let h = settings.step;
    let p0 = vehicle.static_wheel_loads()?;
    let mut recorder = Recorder {
        tracker: ResponseTracker::new(p0, h, settings.average_from),
        trace_every: settings.trace_every,
        trace: Vec::with_capacity(n.checked_div(settings.trace_every).map_or(0, |c| c + 1)),
    };
    let grid = Grid {
        method: settings.method,
        step: h,
        steps: n,
        event_substeps: settings.event_substeps,
        static_loads: p0,
    };
    let end = integrate(vehicle, initial, loads, &grid, &mut recorder)?;
    Ok(Simulation {
        response: recorder.tracker.finish(),
        final_state: end.final_state,
        steps: n,
        trace: recorder.trace,
        non_potential_work: end.non_potential_work,
    })
}

/// Raised-cosine ramp from 0 at `start` to 1 at `start + rise` (`physics.md` §3).
pub fn raised_cosine(t: f64, start: f64, rise: f64) -> f64 {
    if t <= start {
        0.0
    } else if t >= start + rise {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * (t - start) / rise).cos())
    }
}

/// Ramp of the steady-wind simulation (s): raised cosine over 3 s, then held.
pub const STEADY_RISE_S: f64 = 3.0;
/// Hold after the ramp (s); D is averaged over its last second.
pub const STEADY_HOLD_S: f64 = 3.0;

/// D_S (`physics.md` §6): the settled, time-averaged D of a steady load,
/// simulated from the gravity equilibrium (ramp 3 s, hold 3 s, mean over
/// the last second of filtered wheel loads), for each metric, worse side.
pub fn steady_d(
    vehicle: &Vehicle,
    loads: &super::Loads,
    method: Method,
    step: f64,
) -> Result<DMetrics, VehicleError> {
    let eq = vehicle.static_equilibrium()?;
    let duration = STEADY_RISE_S + STEADY_HOLD_S;
    let settings = Settings {
        method,
        step,
        duration,
        average_from: Some(duration - 1.0),
        trace_every: 0,
        event_substeps: 1,
    };
    settled_d(vehicle, &eq.state, loads, STEADY_RISE_S, &settings)
}

/// The settled D of a steady load: from `initial`, `loads` ramped in by a
/// raised cosine over `rise` s and then held, simulated by `settings`; D of
/// the filtered wheel loads averaged from `settings.average_from` to the
/// end, each metric, the worse side.
pub fn settled_d(
    vehicle: &Vehicle,
    initial: &State,
    loads: &super::Loads,
    rise: f64,
    settings: &Settings,
) -> Result<DMetrics, VehicleError> {
    let input = |t: f64| loads.scaled(raised_cosine(t, 0.0, rise));
    simulate(vehicle, initial, &input, settings)?
        .response
        .settled()
        .ok_or_else(|| VehicleError::Settings("no averaging samples".into()))
}

/// DAF = D_max / D_S (`physics.md` §6, paper eq. 11), metric by metric.
pub fn amplification(d_max: &DMetrics, d_s: &DMetrics) -> DMetrics {
    DMetrics {
        wheel: d_max.wheel / d_s.wheel,
        bogie: d_max.bogie / d_s.bogie,
        side: d_max.side / d_s.side,
    }
}
