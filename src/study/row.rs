//! One row of a study CSV: every input of the simulation, then its results
//! (empty when the simulation failed; `status` then says why).

use crate::physics::coefficients::Structure;
use crate::physics::vortex::VortexModel;
use crate::study::grid::Point;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `status` of a row whose simulation succeeded.
pub const OK: &str = "ok";

/// The `status` column of a row: empty before the simulation, [`OK`], or
/// why there is no result (the error's message, which names its kind).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RunStatus {
    /// Not simulated yet (empty).
    #[default]
    Pending,
    /// The simulation succeeded (`ok`).
    Ok,
    /// The simulation failed, and why.
    Failed(String),
}

impl RunStatus {
    /// The text of the column.
    pub fn as_str(&self) -> &str {
        match self {
            RunStatus::Pending => "",
            RunStatus::Ok => OK,
            RunStatus::Failed(why) => why,
        }
    }
}

impl From<&str> for RunStatus {
    /// The status a column's text stands for.
    fn from(text: &str) -> Self {
        match text {
            "" => RunStatus::Pending,
            OK => RunStatus::Ok,
            why => RunStatus::Failed(why.to_string()),
        }
    }
}

impl Serialize for RunStatus {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for RunStatus {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(RunStatus::from(String::deserialize(deserializer)?.as_str()))
    }
}

/// The CSV record of one simulation. The columns before `status` are the
/// inputs: a resumed row is reused only when all of them match.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub model: VortexModel,
    pub core_radius_m: f64,
    pub v_max_ms: f64,
    pub c_t: f64,
    pub v_m_ms: f64,
    pub train_speed_kmh: f64,
    pub psi_deg: f64,
    pub y_over_rc: f64,
    pub y_m: f64,
    pub rotation: i32,
    pub vehicle: String,
    pub coefficients: String,
    pub structure: Structure,
    /// RK4 step of the run, s.
    pub step_s: f64,
    /// `ok`, or why there is no result.
    pub status: RunStatus,
    /// D_max: filtered worst wheel over the pass (`physics.md` §6).
    pub d_max: Option<f64>,
    /// D_S: the steady wind of V_max at 90°, filtered worst wheel.
    pub d_s: Option<f64>,
    /// DAF = D_max / D_S.
    pub daf: Option<f64>,
    pub d_max_bogie: Option<f64>,
    pub d_max_side: Option<f64>,
    pub d_max_unfiltered: Option<f64>,
    pub d_s_bogie: Option<f64>,
    pub d_s_side: Option<f64>,
    /// A wheel lifted off (D_max is then 1).
    pub lift_off: Option<bool>,
    pub lift_off_longest_s: Option<f64>,
    /// Time of D_max, s (0: closest approach).
    pub t_d_max_s: Option<f64>,
    /// The windward side of the worst wheel: `left` or `right`.
    pub windward: Option<String>,
    /// D_HBN: the RTRI detailed equation (reconstructed) at U = V_max,
    /// β = 90°, the train at V_v (the paper's Figure 12).
    pub d_hbn: Option<f64>,
    /// D_HBN at the worst wind direction at U = V_max, and that direction.
    pub d_hbn_worst: Option<f64>,
    pub d_hbn_worst_direction_deg: Option<f64>,
    /// D_qs: the largest D of the car's static equilibrium under the
    /// encounter's loads over the pass (`physics::quasi_static`), its time
    /// and its wheel (2·(axle − 1) + 0 left / 1 right).
    pub d_qs: Option<f64>,
    pub t_d_qs_s: Option<f64>,
    /// The load factor D_qs / D_S and the dynamic factor D_max / D_qs:
    /// DAF = load factor × dynamic factor.
    pub load_factor: Option<f64>,
    pub dynamic_factor: Option<f64>,
    /// Why there is no D_qs (empty when there is one, or no simulation).
    pub quasi_static_error: String,
    /// V_r, the relative speed of car and vortex centre, m/s.
    pub relative_speed_ms: Option<f64>,
    /// X₀ of the simulated window, m, and whether its ends met the 2 % criterion.
    pub window_x0_m: Option<f64>,
    pub window_within_tolerance: Option<bool>,
    /// Settle + pass, s, and the integration steps (with the steady run).
    pub simulated_s: Option<f64>,
    pub steps: Option<u64>,
}

/// What identifies a run besides the point: vehicle, coefficients,
/// structure and step.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInputs {
    pub vehicle: String,
    pub coefficients: String,
    pub structure: Structure,
    pub step_s: f64,
}

/// A quantity the figures and verdicts read from a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    DMax,
    DS,
    Daf,
    DHbn,
    /// D_qs, the quasi-static response to the encounter's loads.
    DQs,
    /// D_qs / D_S.
    LoadFactor,
    /// D_max / D_qs.
    DynamicFactor,
}

impl Quantity {
    pub fn label(self) -> &'static str {
        match self {
            Quantity::DMax => "D_max",
            Quantity::DS => "D_S",
            Quantity::Daf => "DAF",
            Quantity::DHbn => "D_HBN",
            Quantity::DQs => "D_qs",
            Quantity::LoadFactor => "load factor D_qs/D_S",
            Quantity::DynamicFactor => "dynamic factor D_max/D_qs",
        }
    }

    /// The factors of the quantity, quasi-static first
    /// (`physics::quasi_static`): D_max = D_qs × dynamic factor, DAF = load
    /// factor × dynamic factor; the others none.
    pub fn parts(self) -> &'static [Quantity] {
        match self {
            Quantity::DMax => &[Quantity::DQs, Quantity::DynamicFactor],
            Quantity::Daf => &[Quantity::LoadFactor, Quantity::DynamicFactor],
            _ => &[],
        }
    }

    /// A ratio (baseline 1, tolerance of DAF) rather than a D (baseline 0).
    pub fn is_ratio(self) -> bool {
        matches!(
            self,
            Quantity::Daf | Quantity::LoadFactor | Quantity::DynamicFactor
        )
    }
}

impl Row {
    /// A row with the inputs and no result yet (`status` empty).
    pub fn inputs(point: &Point, run: &RunInputs) -> Row {
        Row {
            model: point.model,
            core_radius_m: point.core_radius_m,
            v_max_ms: point.v_max_ms,
            c_t: point.c_t,
            v_m_ms: point.v_m_ms(),
            train_speed_kmh: point.train_speed_kmh,
            psi_deg: point.psi_deg,
            y_over_rc: point.y_over_rc,
            y_m: point.y_m(),
            rotation: point.rotation,
            vehicle: run.vehicle.clone(),
            coefficients: run.coefficients.clone(),
            structure: run.structure,
            step_s: run.step_s,
            status: RunStatus::Pending,
            d_max: None,
            d_s: None,
            daf: None,
            d_max_bogie: None,
            d_max_side: None,
            d_max_unfiltered: None,
            d_s_bogie: None,
            d_s_side: None,
            lift_off: None,
            lift_off_longest_s: None,
            t_d_max_s: None,
            windward: None,
            d_hbn: None,
            d_hbn_worst: None,
            d_hbn_worst_direction_deg: None,
            d_qs: None,
            t_d_qs_s: None,
            load_factor: None,
            dynamic_factor: None,
            quasi_static_error: String::new(),
            relative_speed_ms: None,
            window_x0_m: None,
            window_within_tolerance: None,
            simulated_s: None,
            steps: None,
        }
    }

    /// The row of a failed simulation.
    pub fn failed(mut self, why: impl Into<String>) -> Row {
        self.status = RunStatus::Failed(why.into());
        self
    }

    /// The point this row simulated.
    pub fn point(&self) -> Point {
        Point {
            model: self.model,
            core_radius_m: self.core_radius_m,
            v_max_ms: self.v_max_ms,
            c_t: self.c_t,
            train_speed_kmh: self.train_speed_kmh,
            psi_deg: self.psi_deg,
            y_over_rc: self.y_over_rc,
            rotation: self.rotation,
        }
    }

    /// The simulation succeeded.
    pub fn is_ok(&self) -> bool {
        self.status == RunStatus::Ok
    }

    /// A quantity, `None` when the simulation failed (or D_S ≤ 0 for DAF).
    pub fn get(&self, q: Quantity) -> Option<f64> {
        match q {
            Quantity::DMax => self.d_max,
            Quantity::DS => self.d_s,
            Quantity::Daf => self.daf,
            Quantity::DHbn => self.d_hbn,
            Quantity::DQs => self.d_qs,
            Quantity::LoadFactor => self.load_factor,
            Quantity::DynamicFactor => self.dynamic_factor,
        }
    }

    /// Whether a wheel lifted off (D_max saturated at 1).
    pub fn lifted(&self) -> bool {
        self.lift_off == Some(true)
    }
}
