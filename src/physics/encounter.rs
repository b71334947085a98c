//! The encounter of a running car and a moving vortex (`physics.md` §1, §3).
//!
//! Track frame: x̂ along the track in the train's direction of travel, ŷ to
//! the train's left, ẑ up. The car centre is at p_c(t) = V_v t x̂ and strip ξ
//! (positive toward the front) at p_c(t) + ξ x̂; the wind itself is
//! [`crate::physics::wind_field`]. The paper's seven parameters
//! (model, R_c, V_max, V_m or c_t, V_v, ψ, y) and the rotation sense σ become
//! a [`MovingVortex`] and a train speed here, in SI units; km/h and degrees
//! are converted once, in [`Encounter::kinematics`].

use crate::physics::aero::{Loads, StripCar};
use crate::physics::coefficients::FieldError;
use crate::physics::vortex::VortexModel;
use crate::physics::wind_field::{
    MovingVortex, RelativeWind, UniformWind, Vec2, VortexSpec, from_direction,
    relative_air_velocity, relative_wind,
};
use serde::{Deserialize, Serialize};

/// Air density when the input gives none (`physics.md` §4).
pub const DEFAULT_AIR_DENSITY: f64 = 1.225;

/// Below this relative speed of car and vortex (m/s) the encounter is steady
/// (`physics.md` §3).
pub const STEADY_RELATIVE_SPEED: f64 = 0.5;

/// Minimum half-length of the simulated relative path, in core radii
/// (`physics.md` §3: X₀ ≥ 8 R_c).
pub const MIN_WINDOW_CORE_RADII: u32 = 8;

/// Longest half-path searched for the 2 % far-field criterion, in core radii.
/// The swirl decays only as 1/r, so some encounters never meet the criterion
/// at a practical distance; [`TimeWindow::within_tolerance`] then says so.
pub const MAX_WINDOW_CORE_RADII: u32 = 64;

/// Tolerance of the far-field criterion (`physics.md` §3: within 2 %).
pub const FAR_FIELD_TOLERANCE: f64 = 0.02;

/// An encounter as the API and the CLI accept it: the paper's seven
/// parameters (Table 1) plus the rotation sense, with unit-suffixed names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Encounter {
    /// Vortex tangential-velocity model.
    pub model: VortexModel,
    /// R_c, radius of the maximum tangential speed.
    #[schema(exclusive_minimum = 0.0, maximum = 5000.0)]
    pub core_radius_m: f64,
    /// V_max = max V_t + V_m, the maximum wind speed the radar reports.
    #[schema(minimum = 0.0, maximum = 150.0)]
    pub v_max_ms: f64,
    /// c_t = V_m / V_max (give exactly one of `c_t` and `v_m_ms`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 1.0)]
    pub c_t: Option<f64>,
    /// V_m, travel speed of the vortex (give exactly one of `c_t` and `v_m_ms`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0)]
    pub v_m_ms: Option<f64>,
    /// V_v, running speed of the train.
    #[schema(minimum = 0.0, maximum = 400.0)]
    pub train_speed_kmh: f64,
    /// ψ, direction from which the vortex approaches, from the train's
    /// heading, positive toward the train's right.
    #[schema(minimum = -360.0, maximum = 360.0)]
    pub psi_deg: f64,
    /// y, passing distance: positive when the vortex centre passes on the
    /// car's right.
    #[schema(minimum = -10000.0, maximum = 10000.0)]
    pub y_m: f64,
    /// σ: +1 counter-clockwise seen from above (default), −1 clockwise.
    #[serde(
        default = "default_rotation",
        deserialize_with = "crate::physics::input::integral"
    )]
    #[schema(schema_with = rotation_schema)]
    pub rotation: i32,
    /// ρ, air density.
    #[serde(default = "default_air_density")]
    #[schema(exclusive_minimum = 0.0, maximum = 2.0)]
    pub air_density_kg_m3: f64,
}

fn default_rotation() -> i32 {
    1
}

/// The largest core radius, m (`plausible::CORE_RADIUS_M`, El Reno 2013).
const MAX_CORE_RADIUS_M: f64 = crate::physics::plausible::CORE_RADIUS_M.max;
/// The largest V_max, m/s (`plausible::V_MAX_MS`, the highest measured tornado wind).
const MAX_V_MAX_MS: f64 = crate::physics::plausible::V_MAX_MS.max;
/// The fastest train, km/h (`plausible::MAX_SPEED_KMH`).
const MAX_TRAIN_SPEED_KMH: f64 = crate::physics::plausible::MAX_SPEED_KMH.max;
/// The farthest passing distance, m: twice the widest core radius; the
/// paper's cases are within a few R_c.
const MAX_PASSING_DISTANCE_M: f64 = 10_000.0;

/// The schema of `rotation`: +1 or -1 (what [`Encounter::validate`] admits).
fn rotation_schema() -> utoipa::openapi::Object {
    utoipa::openapi::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::Integer)
        .enum_values(Some([1, -1]))
        .default(Some(1.into()))
        .build()
}

fn default_air_density() -> f64 {
    DEFAULT_AIR_DENSITY
}

impl Encounter {
    /// Check every field; all problems are returned, each with its JSON pointer.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut errors = Vec::new();
        let mut check = |pointer: &str, ok: bool, message: &str| {
            if !ok {
                errors.push(FieldError::new(pointer, message));
            }
        };
        let within = |v: f64, lo: f64, hi: f64| v.is_finite() && (lo..=hi).contains(&v);
        check(
            "/core_radius_m",
            self.core_radius_m > 0.0 && within(self.core_radius_m, 0.0, MAX_CORE_RADIUS_M),
            "must be a finite number in (0, 5000] m",
        );
        check(
            "/v_max_ms",
            within(self.v_max_ms, 0.0, MAX_V_MAX_MS),
            "must be a finite number in [0, 150] m/s",
        );
        check(
            "/train_speed_kmh",
            within(self.train_speed_kmh, 0.0, MAX_TRAIN_SPEED_KMH),
            "must be a finite number in [0, 400] km/h",
        );
        check(
            "/psi_deg",
            within(self.psi_deg, -360.0, 360.0),
            "must be a finite number in [-360, 360] degrees",
        );
        check(
            "/y_m",
            within(self.y_m, -MAX_PASSING_DISTANCE_M, MAX_PASSING_DISTANCE_M),
            "must be a finite number in [-10000, 10000] m",
        );
        check(
            "/rotation",
            self.rotation == 1 || self.rotation == -1,
            "must be +1 (counter-clockwise) or -1 (clockwise)",
        );
        check(
            "/air_density_kg_m3",
            self.air_density_kg_m3 > 0.0 && within(self.air_density_kg_m3, 0.0, 2.0),
            "must be a finite number in (0, 2] kg/m³",
        );
        self.validate_translation(&mut errors);
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// Exactly one of c_t ∈ [0, 1] and 0 ≤ v_m_ms ≤ v_max_ms.
    fn validate_translation(&self, errors: &mut Vec<FieldError>) {
        let both = "give exactly one of c_t and v_m_ms, not both";
        match (self.c_t, self.v_m_ms) {
            (Some(_), Some(_)) => {
                errors.push(FieldError::new("/c_t", both));
                errors.push(FieldError::new("/v_m_ms", both));
            }
            (None, None) => errors.push(FieldError::new("", "give exactly one of c_t and v_m_ms")),
            (Some(c), None) if !(c.is_finite() && (0.0..=1.0).contains(&c)) => {
                errors.push(FieldError::new("/c_t", "must be a finite number in [0, 1]"));
            }
            (None, Some(v)) if !(v.is_finite() && v >= 0.0) => {
                errors.push(FieldError::new("/v_m_ms", "must be a finite number >= 0"));
            }
            (None, Some(v)) if v > self.v_max_ms => errors.push(FieldError::new(
                "/v_m_ms",
                "must not exceed v_max_ms (V_max = max V_t + V_m)",
            )),
            _ => {}
        }
    }

    /// V_m from c_t or v_m_ms (after validation: exactly one is given).
    fn translation_speed(&self) -> f64 {
        match (self.c_t, self.v_m_ms) {
            (Some(c), _) => c * self.v_max_ms,
            (None, v) => v.unwrap_or(0.0),
        }
    }

    /// Validate, convert to SI once, and place vortex and car as
    /// `physics.md` §3 defines.
    pub fn kinematics(&self) -> Result<Kinematics, Vec<FieldError>> {
        self.validate()?;
        let v_m = self.translation_speed();
        Ok(Kinematics::new(
            VortexSpec {
                model: self.model,
                core_radius: self.core_radius_m,
                v_tmax: (self.v_max_ms - v_m).max(0.0),
                v_m,
                psi: self.psi_deg.to_radians(),
                rotation: f64::from(self.rotation),
            },
            self.train_speed_kmh / 3.6,
            self.y_m,
        ))
    }
}

/// A car running at V_v through a moving vortex, placed so that the car
/// centre is at closest approach at t = 0, at passing distance y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub vortex: MovingVortex,
    /// V_v, m/s.
    pub train_speed: f64,
    /// u_rel = V_v x̂ − V_m m̂, the car's velocity seen from the vortex centre.
    pub u_rel: Vec2,
    /// n̂ = ẑ × u_rel/|u_rel|, the left normal of the car's relative path
    /// (ŷ when u_rel = 0).
    pub normal: Vec2,
}

impl Kinematics {
    /// Place the vortex: p_c(t) − c(t) = y n̂ + u_rel t, with p_c(0) = 0, so
    /// c₀ = −y n̂ (`physics.md` §3).
    pub fn new(spec: VortexSpec, train_speed: f64, y: f64) -> Self {
        let heading = from_direction(spec.psi);
        let u_rel = Vec2::new(train_speed, 0.0) - spec.v_m * heading;
        let speed = u_rel.norm();
        let normal = if speed > 0.0 {
            Vec2::new(-u_rel.y, u_rel.x) / speed
        } else {
            Vec2::new(0.0, 1.0)
        };
        Kinematics {
            vortex: MovingVortex {
                spec,
                heading,
                centre0: -y * normal,
            },
            train_speed,
            u_rel,
            normal,
        }
    }

    /// V_r = |u_rel| (paper eq. 3).
    pub fn relative_speed(&self) -> f64 {
        self.u_rel.norm()
    }

    /// Steady when V_r < 0.5 m/s (`physics.md` §3).
    pub fn is_steady(&self) -> bool {
        self.relative_speed() < STEADY_RELATIVE_SPEED
    }

    /// Relative wind at strip ξ and time t.
    pub fn relative_wind(&self, xi: f64, t: f64) -> RelativeWind {
        relative_wind(relative_air_velocity(&self.vortex, self.train_speed, xi, t))
    }

    /// The far field: the translation wind V_m m̂ alone.
    pub fn far_field(&self) -> UniformWind {
        UniformWind {
            velocity: self.vortex.spec.v_m * self.vortex.heading,
        }
    }

    /// Loads on `car` at time t.
    pub fn loads(&self, car: &StripCar, t: f64) -> Loads {
        car.loads(&self.vortex, self.train_speed, t)
    }

    /// The simulated time window (`physics.md` §3), see [`TimeWindow`].
    pub fn time_window(&self, car: &StripCar) -> TimeWindow {
        if self.is_steady() {
            return TimeWindow {
                x0: 0.0,
                t_start: 0.0,
                t_end: 0.0,
                end_deviation: 0.0,
                within_tolerance: true,
            };
        }
        let rc = self.vortex.spec.core_radius;
        let v_r = self.relative_speed();
        let far = car.loads(&self.far_field(), self.train_speed, 0.0);
        let scale = self.load_scale(car, &far);
        let deviation = |x: f64| {
            let t = x / v_r;
            let before = self.loads(car, -t).deviation_from(&far, &scale);
            let after = self.loads(car, t).deviation_from(&far, &scale);
            before.max(after)
        };
        let mut n = MIN_WINDOW_CORE_RADII;
        let mut dev = deviation(f64::from(n) * rc);
        while dev > FAR_FIELD_TOLERANCE && n < MAX_WINDOW_CORE_RADII {
            n += 1;
            dev = deviation(f64::from(n) * rc);
        }
        let x0 = f64::from(n) * rc;
        TimeWindow {
            x0,
            t_start: -x0 / v_r,
            t_end: x0 / v_r,
            end_deviation: dev,
            within_tolerance: dev <= FAR_FIELD_TOLERANCE,
        }
    }

    /// Per-component scale of the 2 % criterion: the larger of the far-field
    /// magnitude and the peak magnitude over the core passage |x| ≤ 8 R_c
    /// (scanned at Δt = R_c/(20 V_r)), so that a load whose far-field value
    /// vanishes (M_Z, M_Y, or every load in a pure head wind) still has a scale;
    /// no scale is below 1e-9 of the largest.
    pub(in crate::physics) fn load_scale(&self, car: &StripCar, far: &Loads) -> Loads {
        let rc = self.vortex.spec.core_radius;
        let v_r = self.relative_speed();
        let dt = rc / (20.0 * v_r);
        let steps = 20 * MIN_WINDOW_CORE_RADII as i32;
        let peak = (-steps..=steps).fold(far.abs(), |acc, k| {
            acc.max_abs(&self.loads(car, f64::from(k) * dt))
        });
        // Rounding floor: a component that vanishes by symmetry (M_Z in a
        // uniform wind) is judged against 1e-9 of the largest, not against 0.
        let floor = 1e-9 * peak.to_array().into_iter().fold(0.0, f64::max);
        peak.max_abs(&Loads::from_array([floor; 5]))
    }
}

/// Simulated window: the relative path runs from X₀ before closest approach
/// to X₀ after (`physics.md` §3). X₀ is the smallest whole number of core
/// radii, at least 8, for which every load at both ends is within 2 % of its
/// far-field value, measured against the scale of `Kinematics::load_scale`;
/// the search stops at `MAX_WINDOW_CORE_RADII`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TimeWindow {
    /// X₀, m.
    pub x0: f64,
    /// −X₀ / V_r, s.
    pub t_start: f64,
    /// +X₀ / V_r, s.
    pub t_end: f64,
    /// Largest end deviation |L(±X₀) − L∞| / scale over the five loads.
    pub end_deviation: f64,
    /// Whether `end_deviation` ≤ 2 %.
    pub within_tolerance: bool,
}
