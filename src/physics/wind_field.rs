//! The wind field seen by a running car (`physics.md` §1, §3): the air
//! velocity u(p, t) of a uniform wind or a moving vortex in the track frame,
//! and the relative wind w = u − V_v x̂ with its speed V_a and yaw angle ψ_a.
//!
//! Track frame: x̂ along the track in the train's direction of travel, ŷ to
//! the train's left, ẑ up.

use crate::physics::vortex::{AXIS_GUARD_M, VortexModel};
use nalgebra::Vector2;

/// A horizontal vector in the track frame, components (x̂, ŷ).
pub type Vec2 = Vector2<f64>;

/// Something that gives the air velocity (ground frame) anywhere, any time.
pub trait WindField {
    /// Air velocity u(p, t) at the point `p` of the track frame.
    fn air_velocity(&self, p: Vec2, t: f64) -> Vec2;
}

/// Unit vector m̂ = (−cos ψ, +sin ψ): travel of something that comes from
/// direction ψ (measured from the train's heading, positive toward its right;
/// `physics.md` §3).
pub fn from_direction(psi: f64) -> Vec2 {
    Vec2::new(-psi.cos(), psi.sin())
}

/// A uniform, steady wind: the steady-flow reference D_S (`physics.md` §6)
/// and the far field of an encounter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformWind {
    /// Air velocity, ground frame.
    pub velocity: Vec2,
}

impl UniformWind {
    /// A wind of `speed` blowing from direction `beta` (radians from the
    /// train's heading, positive toward its right: β = 90° is a wind from the
    /// right, as in the RTRI equation of `physics.md` §7).
    pub fn from_direction(speed: f64, beta: f64) -> Self {
        Self {
            velocity: speed * from_direction(beta),
        }
    }
}

impl WindField for UniformWind {
    fn air_velocity(&self, _p: Vec2, _t: f64) -> Vec2 {
        self.velocity
    }
}

/// The vortex parameters in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VortexSpec {
    pub model: VortexModel,
    /// R_c, m.
    pub core_radius: f64,
    /// max V_t = V_max − V_m, m/s.
    pub v_tmax: f64,
    /// V_m, m/s.
    pub v_m: f64,
    /// ψ, radians.
    pub psi: f64,
    /// σ = ±1.
    pub rotation: f64,
}

/// A vortex translating at V_m m̂ with centre c(t) = c₀ + V_m m̂ t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingVortex {
    pub spec: VortexSpec,
    /// m̂, the direction of travel.
    pub heading: Vec2,
    /// c₀, the centre at t = 0.
    pub centre0: Vec2,
}

impl MovingVortex {
    /// Centre c(t).
    pub fn centre(&self, t: f64) -> Vec2 {
        self.centre0 + self.spec.v_m * t * self.heading
    }
}

impl WindField for MovingVortex {
    /// u(p, t) = V_m m̂ + σ V_t(r) ẑ × ê_r, d = p − c(t), r = |d| (`physics.md` §3);
    /// no swirl within `AXIS_GUARD_M` of the axis.
    fn air_velocity(&self, p: Vec2, t: f64) -> Vec2 {
        let s = &self.spec;
        let d = p - self.centre(t);
        let r = d.norm();
        let translation = s.v_m * self.heading;
        if r < AXIS_GUARD_M {
            return translation;
        }
        let v_t = s.v_tmax * s.model.v_hat(r / s.core_radius);
        // ẑ × ê_r = (−d_y, d_x)/r
        translation + (s.rotation * v_t / r) * Vec2::new(-d.y, d.x)
    }
}

/// Relative wind on one point of the car: speed and yaw angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeWind {
    /// V_a = |w|, m/s.
    pub v_a: f64,
    /// ψ_a = atan2(w·ŷ, −w·x̂) ∈ (−π, π]: 0 head wind, +π/2 wind from the right.
    pub psi_a: f64,
}

/// w(ξ, t) = u(p(ξ, t), t) − V_v x̂, the air velocity seen from the car at
/// strip ξ, with p(ξ, t) = (V_v t + ξ) x̂ (`physics.md` §1, §3).
pub fn relative_air_velocity(field: &impl WindField, train_speed: f64, xi: f64, t: f64) -> Vec2 {
    let p = Vec2::new(train_speed * t + xi, 0.0);
    field.air_velocity(p, t) - Vec2::new(train_speed, 0.0)
}

/// ψ_a = atan2(w·ŷ, −w·x̂) of the relative wind w (`physics.md` §3).
pub fn yaw_angle(w: Vec2) -> f64 {
    w.y.atan2(-w.x)
}

/// V_a and ψ_a of the relative wind w (`physics.md` §3).
pub fn relative_wind(w: Vec2) -> RelativeWind {
    RelativeWind {
        v_a: w.norm(),
        psi_a: yaw_angle(w),
    }
}
