//! Rigid-body kinematics and dynamics of the seven free bodies.
//!
//! State layout (84 = 2 × 42): coordinates first, then velocities. Body k
//! (0 car body, 1–2 bogie frames, 3–6 wheelsets) has coordinates
//! `q[6k..6k+3]` = CG displacement from its design position in the track
//! frame (x forward, y left, z up; the frame moves along the track at the
//! running speed) and `q[6k+3..6k+6]` = Tait–Bryan angles (roll φ, pitch θ,
//! yaw ψ; R = R_z(ψ) R_y(θ) R_x(φ)), and velocities `q[42+6k..42+6k+3]` =
//! CG velocity (track frame) and `q[42+6k+3..42+6k+6]` = angular velocity in
//! body axes. For a wheelset the frame does not spin: its pitch angle is the
//! perturbation of the spin angle about the nominal V t / r₀.

use nalgebra::{Matrix3, SVector, Vector3};

pub const N_BODIES: usize = 7;
pub const N_DOF: usize = 6 * N_BODIES;
pub const N_STATE: usize = 2 * N_DOF;

/// Full state: coordinates and velocities.
pub type State = SVector<f64, N_STATE>;
/// Generalised coordinates (or forces): 42 values.
pub type Coords = SVector<f64, N_DOF>;

/// Index of the car body, of frame f (0 front, 1 rear), of wheelset w (0–3, front to rear).
pub const BODY: usize = 0;
pub const fn frame(f: usize) -> usize {
    1 + f
}
pub const fn wheelset(w: usize) -> usize {
    3 + w
}

/// R = R_z(ψ) R_y(θ) R_x(φ): body axes to track axes.
pub fn rotation(angles: &Vector3<f64>) -> Matrix3<f64> {
    let (sf, cf) = angles.x.sin_cos();
    let (st, ct) = angles.y.sin_cos();
    let (sp, cp) = angles.z.sin_cos();
    Matrix3::new(
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// Tait–Bryan angle rates from body-axis angular velocity ω (ZYX kinematics):
/// φ̇ = ω_x + (ω_y sin φ + ω_z cos φ) tan θ, θ̇ = ω_y cos φ − ω_z sin φ,
/// ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ (singular only at θ = ±90°), with the
/// sines and cosines read from R = R_z R_y R_x (no trigonometric calls): cos θ = √(R₂₁² + R₂₂²), sin φ = R₂₁/cos θ,
/// cos φ = R₂₂/cos θ, sin θ = −R₂₀.
pub fn angle_rates_from_rotation(r: &Matrix3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let ct = (r[(2, 1)] * r[(2, 1)] + r[(2, 2)] * r[(2, 2)]).sqrt();
    let (sf, cf, st) = (r[(2, 1)] / ct, r[(2, 2)] / ct, -r[(2, 0)]);
    let a = w.y * sf + w.z * cf;
    Vector3::new(w.x + a * st / ct, w.y * cf - w.z * sf, a / ct)
}

/// Position, orientation and velocities of one body at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Kinematics {
    /// CG position in the track frame.
    pub p: Vector3<f64>,
    pub r: Matrix3<f64>,
    pub v: Vector3<f64>,
    /// Angular velocity of the (non-spinning) body frame, track axes.
    pub w: Vector3<f64>,
}

impl Kinematics {
    /// Kinematics of body k from the state and its design CG position.
    pub fn of(state: &State, k: usize, design: &Vector3<f64>) -> Self {
        let q = |i: usize| Vector3::new(state[i], state[i + 1], state[i + 2]);
        let r = rotation(&q(6 * k + 3));
        Self {
            p: design + q(6 * k),
            r,
            v: q(N_DOF + 6 * k),
            w: r * q(N_DOF + 6 * k + 3),
        }
    }

    /// World position of a body-fixed point given relative to the CG in body axes.
    pub fn point(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.p + self.r * local
    }

    /// Velocity of a body-fixed point at world position `x`.
    pub fn point_velocity(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.v + self.w.cross(&(x - self.p))
    }
}

/// Resultant force and moment (about the CG) on one body, track axes.
#[derive(Debug, Clone, Copy, Default)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl Wrench {
    /// Add force `f` acting at world point `x` on a body whose CG is at `cg`.
    pub fn add_at(&mut self, f: &Vector3<f64>, x: &Vector3<f64>, cg: &Vector3<f64>) {
        self.force += f;
        self.torque += (x - cg).cross(f);
    }
}

/// Newton–Euler: the body's state derivative block from its wrench.
/// m v̇ = F; I ω̇ = τ − ω × I(ω + Ω e_y) with τ in body axes and Ω the
/// nominal wheelset spin (0 for the body and frames): the gyroscopic term
/// of an axisymmetric body in a non-spinning frame.
pub fn accelerations(
    mass: f64,
    inertia: &[f64; 3],
    r: &Matrix3<f64>,
    w_body: &Vector3<f64>,
    spin: f64,
    wrench: &Wrench,
) -> (Vector3<f64>, Vector3<f64>) {
    let i = Vector3::from(*inertia);
    let tau = r.transpose() * wrench.torque;
    let h = (w_body + Vector3::new(0.0, spin, 0.0)).component_mul(&i);
    let dw = (tau - w_body.cross(&h)).component_div(&i);
    (wrench.force / mass, dw)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tait–Bryan angle rates from body-axis angular velocity ω (ZYX kinematics):
    /// φ̇ = ω_x + (ω_y sin φ + ω_z cos φ) tan θ, θ̇ = ω_y cos φ − ω_z sin φ,
    /// ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ. Singular only at θ = ±90°.
    fn angle_rates(angles: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
        let (sf, cf) = angles.x.sin_cos();
        let (st, ct) = angles.y.sin_cos();
        let a = w.y * sf + w.z * cf;
        Vector3::new(w.x + a * st / ct, w.y * cf - w.z * sf, a / ct)
    }

    /// The angle rates map the body angular velocity to dR/dt = R [ω]×
    /// (rigid-body kinematics), checked by a finite difference of R.
    #[test]
    fn angle_rates_are_the_kinematics_of_rotation() {
        let angles = Vector3::new(0.3, -0.2, 0.7);
        let w = Vector3::new(0.4, -1.1, 0.25);
        let dt = 1e-7;
        let r = rotation(&angles);
        let r1 = rotation(&(angles + angle_rates(&angles, &w) * dt));
        let expected = r * w.cross_matrix();
        let numeric = (r1 - r) / dt;
        assert!(
            (numeric - expected).norm() < 1e-6,
            "{numeric} vs {expected}"
        );
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        let from_r = angle_rates_from_rotation(&r, &w);
        assert!((from_r - angle_rates(&angles, &w)).norm() < 1e-14);
    }
}
