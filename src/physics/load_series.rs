//! The load time series of one encounter: what `tornado-guard loads` prints
//! and what `POST /v1/physics/loads` returns (one pure function for both).

use crate::physics::MODEL_VERSION;
use crate::physics::aero::{Loads, StripCar, side_force_star, strip_count};
use crate::physics::coefficients::CoefficientSet;
use crate::physics::data_quality::DataQuality;
use crate::physics::encounter::{Encounter, Kinematics, TimeWindow};
use crate::physics::input::{Input, InputError};
use serde::Serialize;

/// Default sampling step, s.
pub const DEFAULT_DT: f64 = 0.01;

/// Most samples one series may hold (protects the CLI and the API).
pub const MAX_SAMPLES: usize = 200_000;

/// Most strips one car may be cut into (a core radius far below the car's
/// length would otherwise ask for millions: N = ⌈10 L / R_c⌉).
pub const MAX_STRIPS: usize = 2_000;

/// Most strip evaluations (samples × strips) one series may cost, about
/// 5 s of one core.
pub const MAX_STRIP_EVALUATIONS: usize = 50_000_000;

/// One sample of the series. Loads at the coefficient set's reference point
/// (signs as in [`Loads`]); V_a, ψ_a at the front (ξ = +L/2), centre (ξ = 0)
/// and rear (ξ = −L/2) of the body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LoadSample {
    pub t_s: f64,
    pub f_s_n: f64,
    pub f_l_n: f64,
    pub m_r_nm: f64,
    pub m_y_nm: f64,
    pub m_z_nm: f64,
    /// F_S* (paper eq. 9); null when max V_t = 0.
    pub f_s_star: Option<f64>,
    pub v_a_front_ms: f64,
    pub psi_a_front_deg: f64,
    pub v_a_centre_ms: f64,
    pub psi_a_centre_deg: f64,
    pub v_a_rear_ms: f64,
    pub psi_a_rear_deg: f64,
}

impl LoadSample {
    /// CSV column names, in the order of [`LoadSample::csv_values`].
    pub const CSV_COLUMNS: [&'static str; 13] = [
        "t_s",
        "f_s_n",
        "f_l_n",
        "m_r_nm",
        "m_y_nm",
        "m_z_nm",
        "f_s_star",
        "v_a_front_ms",
        "psi_a_front_deg",
        "v_a_centre_ms",
        "psi_a_centre_deg",
        "v_a_rear_ms",
        "psi_a_rear_deg",
    ];

    /// The sample's values as CSV fields (empty for a null F_S*).
    pub fn csv_values(&self) -> [String; 13] {
        let star = self.f_s_star.map(|v| v.to_string()).unwrap_or_default();
        [
            self.t_s.to_string(),
            self.f_s_n.to_string(),
            self.f_l_n.to_string(),
            self.m_r_nm.to_string(),
            self.m_y_nm.to_string(),
            self.m_z_nm.to_string(),
            star,
            self.v_a_front_ms.to_string(),
            self.psi_a_front_deg.to_string(),
            self.v_a_centre_ms.to_string(),
            self.psi_a_centre_deg.to_string(),
            self.v_a_rear_ms.to_string(),
            self.psi_a_rear_deg.to_string(),
        ]
    }

    /// The loads of this sample.
    pub fn loads(&self) -> Loads {
        Loads {
            f_s: self.f_s_n,
            f_l: self.f_l_n,
            m_r: self.m_r_nm,
            m_y: self.m_y_nm,
            m_z: self.m_z_nm,
        }
    }
}

/// A load time series with what it was computed from.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LoadSeries {
    pub model_version: &'static str,
    /// The coefficient set's `data_quality` (`representative` for shipped sets).
    pub data_quality: DataQuality,
    pub coefficients_id: String,
    /// Height above rail top, on the track centreline, that M_R refers to.
    pub moment_reference_height_m: f64,
    pub encounter: Encounter,
    pub air_density_kg_m3: f64,
    /// max V_t = V_max − V_m.
    pub v_tmax_ms: f64,
    pub v_m_ms: f64,
    /// V_r, speed of the vortex centre relative to the car (paper eq. 3).
    pub relative_speed_ms: f64,
    /// True when V_r < 0.5 m/s: one sample at the given relative position.
    pub steady: bool,
    pub strips: usize,
    pub dt_s: f64,
    pub window: TimeWindow,
    pub series: Vec<LoadSample>,
}

/// Sample index range k_start..=k_end (t = k·dt) covering the window, with
/// k = 0 (t = 0 exactly) always included.
fn sample_range(window: &TimeWindow, dt: f64) -> (i64, i64) {
    (
        (window.t_start / dt).floor() as i64,
        (window.t_end / dt).ceil() as i64,
    )
}

/// One sample at time t.
fn sample(
    kin: &Kinematics,
    car: &StripCar,
    coefficients: &CoefficientSet,
    rho: f64,
    t: f64,
) -> LoadSample {
    let loads = kin.loads(car, t);
    let half = 0.5 * coefficients.reference_length_m;
    let [front, centre, rear] = [half, 0.0, -half].map(|xi| kin.relative_wind(xi, t));
    LoadSample {
        t_s: t,
        f_s_n: loads.f_s,
        f_l_n: loads.f_l,
        m_r_nm: loads.m_r,
        m_y_nm: loads.m_y,
        m_z_nm: loads.m_z,
        f_s_star: side_force_star(loads.f_s, rho, kin.vortex.spec.v_tmax, coefficients),
        v_a_front_ms: front.v_a,
        psi_a_front_deg: front.psi_a.to_degrees(),
        v_a_centre_ms: centre.v_a,
        psi_a_centre_deg: centre.psi_a.to_degrees(),
        v_a_rear_ms: rear.v_a,
        psi_a_rear_deg: rear.psi_a.to_degrees(),
    }
}

/// The load series of `encounter` on a car described by `coefficients`,
/// sampled every `dt` seconds over the window of `physics.md` §3, with the
/// strip count of `physics.md` §4. Each error names its input (the
/// encounter, the coefficient set or the step `dt`) and the JSON pointer
/// within it.
pub fn load_series(
    encounter: &Encounter,
    coefficients: &CoefficientSet,
    dt: f64,
) -> Result<LoadSeries, Vec<InputError>> {
    let mut errors = Vec::new();
    let kin = encounter
        .kinematics()
        .map_err(|e| errors.extend(InputError::all(Input::Encounter, e)))
        .ok();
    if let Err(e) = coefficients.validate() {
        errors.extend(InputError::all(Input::Coefficients, e));
    }
    if !(dt.is_finite() && dt > 0.0) {
        errors.push(InputError::new(
            Input::Step,
            "",
            "must be a finite number > 0",
        ));
    }
    let Some(kin) = kin.filter(|_| errors.is_empty()) else {
        return Err(errors);
    };
    let rho = encounter.air_density_kg_m3;
    let n = strip_count(coefficients.reference_length_m, encounter.core_radius_m);
    if n > MAX_STRIPS {
        return Err(vec![InputError::new(
            Input::Encounter,
            "/core_radius_m",
            format!("too small for this car: more than {MAX_STRIPS} strips of at most R_c/10"),
        )]);
    }
    let car = StripCar::new(coefficients, rho, n);
    let window = kin.time_window(&car);
    let (k0, k1) = sample_range(&window, dt);
    let samples = (k1 - k0 + 1) as usize;
    if samples > MAX_SAMPLES || samples * n > MAX_STRIP_EVALUATIONS {
        return Err(vec![InputError::new(
            Input::Step,
            "",
            format!(
                "too fine for the window {:.1} s .. {:.1} s: {samples} samples of {n} strips \
                 (at most {MAX_SAMPLES} samples and {MAX_STRIP_EVALUATIONS} strip evaluations)",
                window.t_start, window.t_end
            ),
        )]);
    }
    let series = (k0..=k1)
        .map(|k| sample(&kin, &car, coefficients, rho, k as f64 * dt))
        .collect();
    let spec = kin.vortex.spec;
    Ok(LoadSeries {
        model_version: MODEL_VERSION,
        data_quality: coefficients.data_quality,
        coefficients_id: coefficients.id.clone(),
        moment_reference_height_m: coefficients.moment_reference_height_m,
        encounter: encounter.clone(),
        air_density_kg_m3: rho,
        v_tmax_ms: spec.v_tmax,
        v_m_ms: spec.v_m,
        relative_speed_ms: kin.relative_speed(),
        steady: kin.is_steady(),
        strips: n,
        dt_s: dt,
        window,
        series,
    })
}
