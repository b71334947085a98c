//! The RTRI detailed equation (reconstructed), `physics.md` §7.
//!
//! A quasi-static roll equilibrium of car body and two bogies (Hibino &
//! Ishida, 2003, as described by RTRI; its verbatim published form is not
//! available, so this is the reconstruction of `physics.md` §7, containing
//! every term the sources name): the body's CG shift through the secondary
//! and primary suspension with a lateral stopper, measured side force, lift
//! and rolling moment, centrifugal force and cant on curves, and the
//! vibration inertia term α(V) = α₀ + α₁·V[km/h].
//!
//! - [`RtriCase::evaluate`]: the wheel load reduction rate D(U, β, V) with
//!   every intermediate term (the one function the verbatim form replaces);
//! - [`RtriCase::critical_wind_speed`], [`RtriCase::worst_direction`]: U_cr at
//!   D = D_lim, at one direction or minimised over directions;
//! - [`RtriCase::worst_d`], [`RtriCase::safe_speed`]: D_HBN at the worst
//!   direction and the highest safe running speed (`operations.md` §3);
//! - [`classic`]: the rigid car and Kunieda's formula, for comparison;
//! - [`report`]: request and result types shared by the CLI and HTTP.
//!
//! Units: SI (m, s, kg, N); directions in degrees; train speeds in m/s in
//! the library and km/h in requests and reports.

pub mod classic;
mod constants;
pub mod critical;
pub mod equation;
pub mod report;
pub mod section;
pub mod solve;
pub mod speed;
mod yaw_table;

pub use constants::{AIR_DENSITY_KG_M3, G, MODEL_NAME};
pub use critical::{CriticalWind, WorstD, WorstDirection};
pub use equation::{
    CaseError, Condition, DValue, Displacements, Evaluation, RtriCase, Stage, SuspensionModel,
    SuspensionResponse, Terms,
};
pub use section::{Section, WindSide};
pub use speed::{SafeSpeed, SafeSpeedOutcome, SpeedCheck, steps_below};
