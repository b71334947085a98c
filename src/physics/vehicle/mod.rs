//! The 42-DOF vehicle dynamics model (`vehicle-model.md`): one car body, two
//! bogie frames and four wheelsets, free rigid bodies joined by
//! moment-consistent spring–damper elements, on straight level track, with
//! unilateral wheel–rail contact, saturated and low-speed-regularised creep
//! and flange contact. Loads are gravity and a time-dependent aerodynamic
//! wrench on the car body ([`Loads`], `physics.md` §4).
//!
//! - [`parameters`]: the parameter set and its defaults (§3).
//! - [`bodies`]: state layout, kinematics, Newton–Euler equations.
//! - [`suspension`], [`contact`]: force elements.
//! - [`equilibrium`]: the static equilibrium (Newton), [`modes`]: eigen-analysis,
//!   [`integrate`]: RK4 and the implicit trapezoidal verification integrator.

pub mod bodies;
pub mod contact;
pub mod dynamics;
pub mod equilibrium;
pub mod integrate;
pub mod modes;
pub mod parameters;
pub mod stability;
pub mod suspension;

use bodies::{
    Kinematics, N_BODIES, N_DOF, State, Wrench, accelerations, angle_rates_from_rotation,
};
use contact::{ContactForce, ContactOptions, Running, Wheel};
use nalgebra::Vector3;
use parameters::{ModelParameters, ParameterError};
use suspension::{AntiRollBar, BumpStop, Element, ElementState};

/// Standard gravity g (m/s²), the value of `reference-data.md` V1.
pub const GRAVITY: f64 = 9.80665;

/// The aerodynamic loads on the car body (`physics.md` §4), applied at the
/// coefficient set's moment reference point on the track centreline (height
/// [`Vehicle::with_load_reference_height`] above rail, default rail level).
pub use crate::physics::aero::Loads;

/// A time-dependent load input: `Fn(f64) -> Loads` closures implement it.
pub trait LoadInput {
    fn loads(&self, t: f64) -> Loads;
}

impl<F: Fn(f64) -> Loads + ?Sized> LoadInput for F {
    fn loads(&self, t: f64) -> Loads {
        self(t)
    }
}

/// A numerical failure: never a D (`vehicle-model.md` §2). The decision
/// layer maps it to STOP with the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    #[error("invalid vehicle parameters: {0}")]
    Parameters(#[from] ParameterError),
    #[error("non-finite state at t = {t} s")]
    NonFinite { t: f64 },
    #[error("runaway at t = {t} s: {what} = {value} exceeds the model's range {limit}")]
    Runaway {
        t: f64,
        what: &'static str,
        value: f64,
        limit: f64,
    },
    #[error(
        "static equilibrium did not converge: residual {residual} after {iterations} Newton iterations"
    )]
    Equilibrium { residual: f64, iterations: usize },
    #[error("implicit integrator: Newton failed at t = {t} s (update {update})")]
    Newton { t: f64, update: f64 },
    #[error("invalid simulation settings: {0}")]
    Settings(String),
    #[error("the eigenvalues of the linearised car did not converge (RK4 step limit)")]
    Eigenvalues,
}

/// Model switches for the verification cases; everything on by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelOptions {
    /// All dampers, including the contact damping c_H.
    pub dampers: bool,
    pub contact: ContactOptions,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            dampers: true,
            contact: ContactOptions::default(),
        }
    }
}

/// Everything the force evaluation produced at one state (outputs).
#[derive(Debug, Clone, Copy)]
pub struct Snapshot {
    pub wrenches: [Wrench; N_BODIES],
    pub contacts: [ContactForce; 8],
    /// The two bump stops (front, rear bogie): lateral deflection and contact.
    pub stops: [ElementState; 2],
    /// Power of the forces that do not derive from the model's potential
    /// energy: the moment-consistency couples of the elements and the
    /// cone's lateral normal-force component acting at rail level (W).
    /// With dampers and creep off, d/dt (kinetic + potential) equals it (V7).
    pub non_potential_power: f64,
}

/// The assembled model of one car.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: ModelParameters,
    design: [Vector3<f64>; N_BODIES],
    masses: [f64; N_BODIES],
    inertias: [[f64; 3]; N_BODIES],
    elements: Vec<Element>,
    stops: [Element; 2],
    anti_roll: Vec<AntiRollBar>,
    wheels: [Wheel; 8],
    options: ModelOptions,
    running: Running,
    load_reference_height: f64,
    speed_hold: SpeedHold,
}

/// Spin perturbation (rad) beyond which [`Vehicle::rebase_spin`] re-bases a
/// wheelset's spin angle: well inside the check's MAX_SPIN_PERTURBATION_RAD
/// and far beyond what a short run (D_S, Table 2) reaches, so those are
/// untouched.
pub const SPIN_REBASE_RAD: f64 = 0.5;

/// Largest spin creepage |ω_y| r₀ / max(V, V_r) of a wheelset
/// ([`Vehicle::check_spin`]).
pub const MAX_SPIN_CREEPAGE: f64 = 0.1;

/// Natural frequency (Hz) of the speed hold ([`Vehicle::speed_hold`]): the
/// car's longitudinal rigid-body mode on it, critically damped; far below
/// every suspension and contact mode (≥ 0.7 Hz), so it takes no part in them.
pub const SPEED_HOLD_HZ: f64 = 0.2;

/// The train's traction holding the car at the running speed V.
///
/// The state is written in a frame moving at V (`vehicle-model.md` §1), but
/// nothing in the free-body model made the car keep up with it: there is no
/// traction, and the creep forces of a wheelset that is yawed against a
/// steady lateral load (lateral creepage ξ_y ≈ ψ, the crabbing that carries
/// a side wind into the rails) dissipate f₂₂ ξ_y² V per wheel, i.e. a real
/// running resistance of about 50 N for 30 m/s of side wind at 120 km/h. The
/// car then coasted: it fell behind the frame at ≈ 1.6 × 10⁻³ m/s², its
/// wheelsets' spin perturbation rate followed ẋ/r₀, and after 30–90 s the
/// spin angle passed the Tait–Bryan range (a `Runaway`, `docs/vehicle-model.md`).
/// The rest of the train (its traction, through the couplers) keeps the car
/// at V; here that is a longitudinal spring–damper between the body's CG and
/// the moving frame, f_x = −k x_B − c ẋ_B, k = M ω², c = 2 M ω (M the car's
/// mass, ω = 2π [`SPEED_HOLD_HZ`]). It supplies the running resistance at an
/// offset x_B = −F_drag / k of about a millimetre and acts through the CG, so
/// it adds no moment and no lateral or vertical force. Only a running car
/// (V > 0, [`Vehicle::with_speed`]) has it; standing, it is zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedHold {
    /// k (N/m).
    pub stiffness: f64,
    /// c (N·s/m), a damper (off with `ModelOptions::dampers`).
    pub damping: f64,
}

/// The eight axle-box springs (bearing elements), two per wheelset at
/// ±primary_half_spacing, preloaded by the static load f1 of one spring.
fn push_primary_elements(
    params: &ModelParameters,
    design: &[Vector3<f64>; N_BODIES],
    f1: f64,
    elements: &mut Vec<Element>,
) {
    for w in 0..4 {
        let (iw, jf) = (bodies::wheelset(w), bodies::frame(w / 2));
        for s in [1.0, -1.0] {
            let x = design[iw] - design[jf];
            let y = s * params.primary_half_spacing;
            elements.push(Element {
                i: iw,
                j: jf,
                a_local: Vector3::new(0.0, y, params.primary_height - design[iw].z),
                b_local: Vector3::new(x.x, y, params.primary_height - design[jf].z),
                stiffness: Vector3::from(params.primary_stiffness),
                damping: Vector3::from(params.primary_damping),
                free_offset: Vector3::new(0.0, 0.0, f1 / params.primary_stiffness[2]),
                stop: None,
                bearing: true,
            });
        }
    }
}

/// One anti-roll bar per bogie (frame to body) of this roll stiffness; none at 0.
fn anti_roll_bars(stiffness: f64) -> Vec<AntiRollBar> {
    if stiffness > 0.0 {
        (0..2)
            .map(|f| AntiRollBar {
                i: bodies::frame(f),
                j: bodies::BODY,
                stiffness,
            })
            .collect()
    } else {
        Vec::new()
    }
}

impl Vehicle {
    /// Assemble the model at design geometry, standing (V = 0). The
    /// suspension preloads and wheel overlaps follow from the statics of the
    /// symmetric car (body load shared by the 4 air springs, each axle box
    /// carrying ⅛ of the body and ¼ of its frame), so that design geometry is
    /// the equilibrium; [`equilibrium`] then solves for it.
    pub fn new(params: ModelParameters) -> Result<Self, VehicleError> {
        let bodies = params.bodies();
        let design = bodies.map(|b| Vector3::from(b.design_position));
        let g = GRAVITY;
        let f2 = params.body.mass * g / 4.0;
        let f1 = (2.0 * f2 + params.frames[0].mass * g) / 4.0;
        let p0 = f1 + params.wheelsets[0].mass * g / 2.0;
        let mut elements = Vec::with_capacity(12);
        push_primary_elements(&params, &design, f1, &mut elements);
        let secondary = |f: usize, y: f64, stiffness: Vector3<f64>, damping, offset, stop| {
            let (i, j) = (bodies::frame(f), bodies::BODY);
            let h = params.secondary_height;
            Element {
                i,
                j,
                a_local: Vector3::new(0.0, y, h - design[i].z),
                b_local: Vector3::new(design[i].x, y, h - design[j].z),
                stiffness,
                damping,
                free_offset: offset,
                stop,
                bearing: false,
            }
        };
        for f in 0..2 {
            for s in [1.0, -1.0] {
                elements.push(secondary(
                    f,
                    s * params.secondary_half_spacing,
                    Vector3::from(params.secondary_stiffness),
                    Vector3::from(params.secondary_damping),
                    Vector3::new(0.0, 0.0, f2 / params.secondary_stiffness[2]),
                    None,
                ));
            }
        }
        let stop = BumpStop {
            clearance: params.stopper_clearance,
            stiffness: params.stopper_stiffness_per_bogie,
        };
        let stops = [0, 1].map(|f| {
            secondary(
                f,
                0.0,
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                Some(stop),
            )
        });
        let anti_roll = anti_roll_bars(params.anti_roll_stiffness);
        let wheels = std::array::from_fn(|n| {
            let body = bodies::wheelset(n / 2);
            Wheel {
                body,
                side: if n % 2 == 0 { 1.0 } else { -1.0 },
                static_load: p0,
                design: design[body],
            }
        });
        Ok(Self {
            speed_hold: SpeedHold {
                stiffness: 0.0,
                damping: 0.0,
            },
            masses: bodies.map(|b| b.mass),
            inertias: bodies.map(|b| b.inertia),
            design,
            params,
            elements,
            stops,
            anti_roll,
            wheels,
            options: ModelOptions::default(),
            running: Running {
                speed: 0.0,
                spin: 0.0,
            },
            load_reference_height: 0.0,
        })
    }

    /// The model of a rolling stock type (its `dynamics`, or the §3 defaults).
    pub fn from_rolling_stock(
        stock: &crate::physics::rolling_stock::RollingStock,
    ) -> Result<Self, VehicleError> {
        Self::new(ModelParameters::from_rolling_stock(stock)?)
    }

    /// Running at `speed` m/s (≥ 0) along +x; wheelsets spin at V / r₀, and
    /// for V > 0 the [`SpeedHold`] keeps the car at V.
    pub fn with_speed(mut self, speed: f64) -> Result<Self, VehicleError> {
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(VehicleError::Settings(format!(
                "speed must be finite and ≥ 0, got {speed}"
            )));
        }
        self.running = Running {
            speed,
            spin: speed / self.params.wheel_radius,
        };
        self.speed_hold = if speed > 0.0 {
            let total_mass: f64 = self.masses.iter().sum();
            let omega = 2.0 * std::f64::consts::PI * SPEED_HOLD_HZ;
            SpeedHold {
                stiffness: total_mass * omega * omega,
                damping: 2.0 * total_mass * omega,
            }
        } else {
            // standing, the wheels stick (the low-speed tangential spring):
            // no running resistance to supply, and the car keeps its free mode
            SpeedHold {
                stiffness: 0.0,
                damping: 0.0,
            }
        };
        Ok(self)
    }

    /// Verification switches (V7).
    pub fn with_options(mut self, options: ModelOptions) -> Self {
        self.options = options;
        self
    }

    /// Height above rail of the loads' moment reference point (on the track centreline).
    pub fn with_load_reference_height(mut self, z: f64) -> Self {
        self.load_reference_height = z;
        self
    }

    pub fn parameters(&self) -> &ModelParameters {
        &self.params
    }

    pub fn options(&self) -> ModelOptions {
        self.options
    }

    pub fn speed(&self) -> f64 {
        self.running.speed
    }

    /// Design CG positions of the bodies.
    pub fn design_positions(&self) -> &[Vector3<f64>; N_BODIES] {
        &self.design
    }

    pub fn masses(&self) -> &[f64; N_BODIES] {
        &self.masses
    }

    pub fn inertias(&self) -> &[[f64; 3]; N_BODIES] {
        &self.inertias
    }

    /// The design static wheel load used for the overlaps (W/8 for the symmetric car).
    pub fn design_wheel_load(&self) -> f64 {
        self.wheels[0].static_load
    }

    /// P₀,ij: the wheel loads of the gravity-only equilibrium (`physics.md` §6).
    pub fn static_wheel_loads(&self) -> Result<[f64; 8], VehicleError> {
        Ok(self.static_equilibrium()?.wheel_loads())
    }

    fn kinematics(&self, state: &State) -> [Kinematics; N_BODIES] {
        // a plain loop: array::from_fn copies each element through memmove
        let mut kin = [Kinematics::default(); N_BODIES];
        for (k, (slot, design)) in kin.iter_mut().zip(&self.design).enumerate() {
            *slot = Kinematics::of(state, k, design);
        }
        kin
    }

    /// All forces at `state` under `loads` (track axes, moments about each CG).
    pub fn evaluate(&self, state: &State, loads: &Loads) -> Snapshot {
        let kin = self.kinematics(state);
        self.evaluate_kinematics(&kin, loads)
    }

    fn evaluate_kinematics(&self, kin: &[Kinematics; N_BODIES], loads: &Loads) -> Snapshot {
        let mut w = [Wrench::default(); N_BODIES];
        for (k, wr) in w.iter_mut().enumerate() {
            wr.force.z -= self.masses[k] * GRAVITY;
        }
        let dampers = self.options.dampers;
        let mut power = 0.0;
        for e in &self.elements {
            power += e.apply(kin, &mut w, dampers).non_potential_power;
        }
        // plain loops rather than array::map, which copies through memmove
        let mut stops = [ElementState::default(); 2];
        for (slot, e) in stops.iter_mut().zip(&self.stops) {
            *slot = e.apply(kin, &mut w, false);
        }
        power += stops.iter().map(|s| s.non_potential_power).sum::<f64>();
        for bar in &self.anti_roll {
            bar.apply(kin, &mut w);
        }
        let (b, r0) = (self.params.contact_half_distance, self.params.wheel_radius);
        let (c, options, running) = (&self.params.contact, self.options.contact, self.running);
        let mut contacts = [ContactForce::default(); 8];
        for (slot, wheel) in contacts.iter_mut().zip(&self.wheels) {
            let k = wheel.body;
            *slot = wheel.apply(c, options, dampers, running, &kin[k], b, r0, &mut w[k]);
        }
        power += contacts.iter().map(|c| c.non_potential_power).sum::<f64>();
        self.apply_loads(loads, &mut w[bodies::BODY]);
        w[bodies::BODY].force.x += self.speed_hold_force(&kin[bodies::BODY], dampers);
        Snapshot {
            wrenches: w,
            contacts,
            stops,
            non_potential_power: power,
        }
    }

    /// The aerodynamic wrench, carried by the body: at design geometry it
    /// equals the given loads about the reference point O; its force acts
    /// through the body's displaced CG with the moment
    /// M = (−M_R, M_Y, M_Z) + (O − CG_design) × F. So the lift moves with the
    /// body (as W_B = m_B g − F_L does in the RTRI equation, `physics.md` §7)
    /// and the whole-car moment identity has the lift offset y_B − y_w (V3).
    fn apply_loads(&self, loads: &Loads, w: &mut Wrench) {
        let o = Vector3::new(0.0, 0.0, self.load_reference_height);
        let f = Vector3::new(0.0, loads.f_s, loads.f_l);
        w.force += f;
        w.torque += Vector3::new(-loads.m_r, loads.m_y, loads.m_z)
            + (o - self.design[bodies::BODY]).cross(&f);
    }

    /// The speed hold's longitudinal force on the body, at its CG.
    fn speed_hold_force(&self, body: &Kinematics, dampers: bool) -> f64 {
        let x = body.p.x - self.design[bodies::BODY].x;
        let c = if dampers {
            self.speed_hold.damping
        } else {
            0.0
        };
        -self.speed_hold.stiffness * x - c * body.v.x
    }

    /// Whether the equations are invariant under a rotation of a wheelset
    /// about its own axle, i.e. the spin angle enters only through the
    /// Tait–Bryan parameterisation: the wheelset is axisymmetric
    /// (I_xx = I_zz), its primary elements attach on the axle (design
    /// height h₁ = r₀, so the attachment (0, ±b₁, 0) lies on the axis), and
    /// no low-speed sticking spring acts on a wheel's material point
    /// (V ≥ V_r). The contact reads only the axle direction R e_y and the
    /// contact points R (0, ±b, 0), all other forces act in track axes.
    pub fn spin_invariant(&self) -> bool {
        let ws = bodies::wheelset(0);
        let axisymmetric = (0..4).all(|w| {
            let i = &self.inertias[bodies::wheelset(w)];
            i[0] == i[2]
        });
        let on_axle = self
            .elements
            .iter()
            .filter(|e| e.i >= ws)
            .all(|e| e.a_local.x.abs() < 1e-12 && e.a_local.z.abs() < 1e-12);
        axisymmetric
            && on_axle
            && self.running.speed >= self.params.contact.regularisation_speed_m_per_s
    }

    /// Re-base the spin angle of each wheelset whose spin perturbation
    /// (Tait–Bryan pitch) exceeds [`SPIN_REBASE_RAD`] in magnitude, when the
    /// model is [`Vehicle::spin_invariant`]; returns whether any was re-based.
    ///
    /// A wheelset's frame carries its spin perturbation, the integral of the
    /// spin-rate perturbation ω_y. Under a steady side load that rate
    /// settles at a small non-zero value (the rear wheelsets run ≈ 3 mm
    /// off-centre on loads of ≈ 58 and 8 kN: their rolling radii differ by
    /// 2 λ y_w and creep scales with (P/P₀)^(2/3), so the torque balance
    /// r (F_x,L + F_x,R) = 0 has a spin creepage of ≈ 10⁻⁴, ω_y ≈ −8.5 ×
    /// 10⁻³ rad/s at 30 m/s of side wind), so the angle grows linearly and
    /// would reach the parameterisation's singularity at ±90° after minutes,
    /// though nothing physical changes. The re-base turns the body axes
    /// about the axle, R' = R R_y(−α), with α chosen so that the new pitch
    /// is zero (tan α = −R₂₀/R₂₂), and rotates the body-axis angular
    /// velocity with them, ω' = R_y(α) ω (ω_y, the spin-rate perturbation,
    /// is kept). Position, axle direction, contact points, velocities and
    /// every force are unchanged, so the trajectory is the same.
    pub fn rebase_spin(&self, state: &mut State) -> bool {
        let beyond = (0..4).any(|w| state[6 * bodies::wheelset(w) + 4].abs() > SPIN_REBASE_RAD);
        if !beyond || !self.spin_invariant() {
            return false;
        }
        let mut any = false;
        for w in 0..4 {
            let c = 6 * bodies::wheelset(w);
            if state[c + 4].abs() <= SPIN_REBASE_RAD {
                continue;
            }
            let r = bodies::rotation(&Vector3::new(state[c + 3], state[c + 4], state[c + 5]));
            let alpha = (-r[(2, 0)]).atan2(r[(2, 2)]);
            let (sa, ca) = alpha.sin_cos();
            // R_y(β) = [[cos β, 0, sin β], [0, 1, 0], [−sin β, 0, cos β]]
            let ry = |s: f64, c: f64| nalgebra::Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
            let r1 = r * ry(-sa, ca);
            let theta = (-r1[(2, 0)]).clamp(-1.0, 1.0).asin();
            let phi = r1[(2, 1)].atan2(r1[(2, 2)]);
            let psi = r1[(1, 0)].atan2(r1[(0, 0)]);
            let wv = c + N_DOF + 3;
            let omega = ry(sa, ca) * Vector3::new(state[wv], state[wv + 1], state[wv + 2]);
            state[c + 3] = phi;
            state[c + 4] = theta;
            state[c + 5] = psi;
            for i in 0..3 {
                state[wv + i] = omega[i];
            }
            any = true;
        }
        any
    }

    /// Error if a wheelset's spin-rate perturbation ω_y exceeds
    /// [`MAX_SPIN_CREEPAGE`] as a creepage, |ω_y| r₀ / max(V, V_r).
    ///
    /// Sliding sets in at a creepage of μ P₀ / f₁₁ ≈ 1.5 × 10⁻³, and on a
    /// free-rolling wheelset (no traction or brake torque) the creep torque
    /// always drives the spin back toward rolling, so 0.1 cannot be reached
    /// physically: it is the spin mode going unstable (an RK4 step beyond its
    /// limit). This check replaces, for a re-based wheelset, the detection
    /// that the spin angle's own limit gave before.
    pub fn check_spin(&self, t: f64, state: &State) -> Result<(), VehicleError> {
        let scale = self.params.wheel_radius
            / self
                .running
                .speed
                .max(self.params.contact.regularisation_speed_m_per_s);
        for w in 0..4 {
            let creepage = (state[N_DOF + 6 * bodies::wheelset(w) + 4] * scale).abs();
            if creepage > MAX_SPIN_CREEPAGE {
                return Err(VehicleError::Runaway {
                    t,
                    what: "wheelset spin creepage |ω_y| r₀ / V",
                    value: creepage,
                    limit: MAX_SPIN_CREEPAGE,
                });
            }
        }
        Ok(())
    }

    /// The speed hold ([`SpeedHold`]).
    pub fn speed_hold(&self) -> SpeedHold {
        self.speed_hold
    }

    // the body index addresses several parallel arrays (state, kinematics, masses)
    #[allow(clippy::needless_range_loop)]
    /// State derivative ẏ = f(y) under `loads`, and the snapshot it came from.
    pub fn derivative(&self, state: &State, loads: &Loads) -> (State, Snapshot) {
        let kin = self.kinematics(state);
        let snap = self.evaluate_kinematics(&kin, loads);
        let mut dy = State::zeros();
        self.fill_derivative(state, &kin, &snap, &mut dy);
        (dy, snap)
    }

    /// ẏ into `dy`, returning only the non-potential power (RK4 stages: no
    /// snapshot is copied out).
    pub fn rate(&self, state: &State, loads: &Loads, dy: &mut State) -> f64 {
        let kin = self.kinematics(state);
        let snap = self.evaluate_kinematics(&kin, loads);
        self.fill_derivative(state, &kin, &snap, dy);
        snap.non_potential_power
    }

    // the body index addresses several parallel arrays (state, kinematics, masses)
    #[allow(clippy::needless_range_loop)]
    fn fill_derivative(
        &self,
        state: &State,
        kin: &[Kinematics; N_BODIES],
        snap: &Snapshot,
        dy: &mut State,
    ) {
        for k in 0..N_BODIES {
            let c = 6 * k;
            let w_body = Vector3::new(
                state[N_DOF + c + 3],
                state[N_DOF + c + 4],
                state[N_DOF + c + 5],
            );
            let spin = if k >= bodies::wheelset(0) {
                self.running.spin
            } else {
                0.0
            };
            let (a, dw) = accelerations(
                self.masses[k],
                &self.inertias[k],
                &kin[k].r,
                &w_body,
                spin,
                &snap.wrenches[k],
            );
            let rates = angle_rates_from_rotation(&kin[k].r, &w_body);
            for i in 0..3 {
                dy[c + i] = state[N_DOF + c + i];
                dy[c + 3 + i] = rates[i];
                dy[N_DOF + c + i] = a[i];
                dy[N_DOF + c + 3 + i] = dw[i];
            }
        }
    }

    #[allow(clippy::needless_range_loop)]
    /// Total mechanical energy (kinetic + gravity + elastic, with the speed
    /// hold's ½ k x_B²), for V7. The
    /// wheelset's nominal spin energy is constant and left out.
    pub fn energy(&self, state: &State) -> f64 {
        let kin = self.kinematics(state);
        let mut e = 0.0;
        for k in 0..N_BODIES {
            let c = N_DOF + 6 * k;
            let w = Vector3::new(state[c + 3], state[c + 4], state[c + 5]);
            e += 0.5 * self.masses[k] * kin[k].v.norm_squared()
                + 0.5 * w.component_mul(&w).dot(&Vector3::from(self.inertias[k]))
                + self.masses[k] * GRAVITY * kin[k].p.z;
        }
        e += self
            .elements
            .iter()
            .chain(&self.stops)
            .map(|el| el.energy(&kin))
            .sum::<f64>();
        let x_body = kin[bodies::BODY].p.x - self.design[bodies::BODY].x;
        e += 0.5 * self.speed_hold.stiffness * x_body * x_body;
        e += self
            .anti_roll
            .iter()
            .map(|bar| bar.energy(&kin))
            .sum::<f64>();
        let (b, r0) = (self.params.contact_half_distance, self.params.wheel_radius);
        e + self
            .wheels
            .iter()
            .map(|wh| {
                wh.energy(
                    &self.params.contact,
                    self.options.contact,
                    &kin[wh.body],
                    b,
                    r0,
                )
            })
            .sum::<f64>()
    }
}
