//! Wheel–rail contact, per wheel (`vehicle-model.md` §1, contact).
//!
//! Geometry: conical tread of conicity λ; the wheel of side s (+1 left,
//! −1 right) touches its rail at the point X = C − r_s ẑ below the point C
//! of the axle at ±b, with rolling radius r_s = r₀ + s λ y_w (y_w the
//! wheelset's lateral displacement). Normal: penetration δ = δ₀ − X_z with
//! the static overlap δ₀ = P₀/k_H; unilateral P = max(0, k_H δ + c_H δ̇) for
//! δ > 0, else 0. The normal force is tilted by the contact angle λ of the
//! cone: (0, −s λ P, P). Tangential: linear Kalker creep F = −f ξ with
//! ξ = slip velocity / V and f₁₁, f₂₂ scaled by (P/P₀)^(2/3); below the
//! regularisation speed V_r the division uses V_r and a friction-limited
//! tangential spring k_t (P/P₀)^(2/3) on the contact point's displacement
//! fades in with weight 1 − V/V_r (a standing wheel sticks). The resultant
//! is saturated with Shen–Hedrick–Elkins at μP. Flange: beyond the
//! flangeway clearance c the wheel on the side the wheelset moved to
//! gets −s k_f (s y_w − c) laterally at rail level.

use super::bodies::{Kinematics, Wrench};
use super::dynamics::ContactParameters;
use nalgebra::Vector3;

/// One wheel: its wheelset, side and static load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// Body index of the wheelset.
    pub body: usize,
    /// +1 left, −1 right.
    pub side: f64,
    /// P₀ used for the overlap and the creep scaling (design static load).
    pub static_load: f64,
    /// Design CG position of the wheelset.
    pub design: Vector3<f64>,
}

/// Switches of the verification cases (V7); all on in normal use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContactOptions {
    /// Tangential (creep and low-speed spring) forces.
    pub creep: bool,
    /// A contact that can pull (linear spring without lift-off), V7 only.
    pub bilateral: bool,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self {
            creep: true,
            bilateral: false,
        }
    }
}

/// Forces at one wheel at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Wheel load P (normal force), never negative in unilateral mode.
    pub normal: f64,
    /// Creep (or sticking) forces along x and y.
    pub longitudinal: f64,
    pub lateral: f64,
    /// Flange force (lateral).
    pub flange: f64,
    /// Contact point, track frame.
    pub point: Vector3<f64>,
    /// Total force on the wheel, track axes.
    pub force: Vector3<f64>,
    /// Power of the cone's lateral normal component and the flange force
    /// beyond their potential part: ω · ((X − p) × F_lateral) (W).
    pub non_potential_power: f64,
}

/// Shen–Hedrick–Elkins saturation of a linear creep force of magnitude β at
/// the limit μP: F = μP (x − x²/3 + x³/27) with x = β/(μP) for x < 3, else μP.
pub fn she_saturation(beta: f64, limit: f64) -> f64 {
    if limit <= 0.0 {
        return 0.0;
    }
    let x = beta / limit;
    if x >= 3.0 {
        limit
    } else {
        limit * x * (1.0 - x / 3.0 + x * x / 27.0)
    }
}

/// Rolling speed and spin of the wheelsets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Running {
    /// V, train speed along x.
    pub speed: f64,
    /// Ω = V / r₀.
    pub spin: f64,
}

impl Wheel {
    /// Contact geometry: (contact point X, penetration δ).
    fn geometry(
        &self,
        c: &ContactParameters,
        k: &Kinematics,
        b: f64,
        r0: f64,
    ) -> (Vector3<f64>, f64) {
        let y_w = k.p.y - self.design.y;
        let r_s = r0 + self.side * c.conicity * y_w;
        let x = k.point(&Vector3::new(0.0, self.side * b, 0.0)) - Vector3::new(0.0, 0.0, r_s);
        let overlap = self.static_load / c.normal_stiffness_n_per_m;
        (x, overlap - x.z)
    }

    /// Evaluate the wheel and add its force to the wheelset's wrench.
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &self,
        c: &ContactParameters,
        options: ContactOptions,
        dampers: bool,
        running: Running,
        k: &Kinematics,
        b: f64,
        r0: f64,
        wrench: &mut Wrench,
    ) -> ContactForce {
        let (x, delta) = self.geometry(c, k, b, r0);
        let axle = k.r * Vector3::y();
        let w_total = k.w + axle * running.spin;
        let v_x = k.v + w_total.cross(&(x - k.p));
        let c_h = if dampers {
            c.normal_damping_n_s_per_m
        } else {
            0.0
        };
        let p = if options.bilateral {
            c.normal_stiffness_n_per_m * delta - c_h * v_x.z
        } else if delta > 0.0 {
            (c.normal_stiffness_n_per_m * delta - c_h * v_x.z).max(0.0)
        } else {
            0.0
        };
        let cone = Vector3::new(0.0, -self.side * c.conicity * p, 0.0);
        let mut force = cone + Vector3::new(0.0, 0.0, p);
        let (mut fx, mut fy) = (0.0, 0.0);
        if options.creep && p > 0.0 {
            // (P/P₀)^(2/3) as ∛((P/P₀)²): one cube root, cheaper than powf
            let ratio = p / self.static_load;
            let scale = (ratio * ratio).cbrt();
            let v_eff = running.speed.max(c.regularisation_speed_m_per_s);
            let slip = v_x + Vector3::new(running.speed, 0.0, 0.0);
            fx = -scale * c.longitudinal_creep_n * slip.x / v_eff;
            fy = -scale * c.lateral_creep_n * slip.y / v_eff;
            let stick = (1.0 - running.speed / c.regularisation_speed_m_per_s).max(0.0);
            if stick > 0.0 {
                let u = self.material_displacement(k, b, r0);
                let kt = stick * scale * c.tangential_stiffness_n_per_m;
                fx -= kt * u.x;
                fy -= kt * u.y;
            }
            let beta = (fx * fx + fy * fy).sqrt();
            if beta > 0.0 {
                let ratio = she_saturation(beta, c.friction * p) / beta;
                fx *= ratio;
                fy *= ratio;
            }
        }
        let flange = self.flange_force(c, k);
        // the cone and flange forces derive from potentials in y_w but act at rail level
        let lateral = cone + Vector3::new(0.0, flange, 0.0);
        let non_potential_power = k.w.dot(&(x - k.p).cross(&lateral));
        force += Vector3::new(fx, fy + flange, 0.0);
        wrench.add_at(&force, &x, &k.p);
        ContactForce {
            normal: p,
            longitudinal: fx,
            lateral: fy,
            flange,
            point: x,
            force,
            non_potential_power,
        }
    }

    /// Flange force −s k_f (s y_w − c) when the wheelset moved beyond the clearance toward this side.
    fn flange_force(&self, c: &ContactParameters, k: &Kinematics) -> f64 {
        let excess = self.flange_excess(c, k);
        if excess > 0.0 {
            -self.side * c.flange_stiffness_n_per_m * excess
        } else {
            0.0
        }
    }

    fn flange_excess(&self, c: &ContactParameters, k: &Kinematics) -> f64 {
        self.side * (k.p.y - self.design.y) - c.flangeway_clearance_m
    }

    /// Displacement of the wheel's material point that sits at the contact at
    /// design geometry, (0, s b, −r₀) in wheelset axes, from its design position.
    fn material_displacement(&self, k: &Kinematics, b: f64, r0: f64) -> Vector3<f64> {
        let local = Vector3::new(0.0, self.side * b, -r0);
        k.point(&local) - self.design - local
    }

    /// ½ k_H δ² (bilateral, or unilateral where δ > 0) plus the flange spring's ½ k_f (s y_w − c)², for V7.
    pub fn energy(
        &self,
        c: &ContactParameters,
        options: ContactOptions,
        k: &Kinematics,
        b: f64,
        r0: f64,
    ) -> f64 {
        let (_, delta) = self.geometry(c, k, b, r0);
        let flange = self.flange_excess(c, k).max(0.0);
        let normal = if options.bilateral || delta > 0.0 {
            delta
        } else {
            0.0
        };
        0.5 * c.normal_stiffness_n_per_m * normal * normal
            + 0.5 * c.flange_stiffness_n_per_m * flange * flange
    }
}

#[cfg(test)]
mod tests {
    use super::she_saturation;

    /// SHE saturation: slope 1 at the origin, C¹ at x = 3, limit μP beyond
    /// (Shen, Hedrick & Elkins 1983, the cubic law quoted in vehicle-dynamics.md §4.2).
    #[test]
    fn she_is_linear_near_zero_and_saturates() {
        let l = 1000.0;
        assert!((she_saturation(1e-3, l) - 1e-3).abs() < 1e-8);
        assert_eq!(she_saturation(5000.0, l), l);
        assert!((she_saturation(2999.999, l) - l).abs() < 1e-6);
        assert!(she_saturation(1500.0, l) < l);
    }
}
