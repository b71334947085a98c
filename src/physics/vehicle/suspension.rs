//! Moment-consistent suspension force elements (`vehicle-model.md` §1).
//!
//! An element joins point A on body i (the lower body: wheelset or frame)
//! and point B on body j. With d = B − A in track axes, its force on j is
//! −f and on i is +f, f = K (d − d₀) + s(d_y) ŷ + C ḋ (component springs and
//! dampers in the track axes, d₀ the free offset that carries the design
//! preload, s the bump-stop law), and both act at the one common point
//! M = (A + B)/2. The pair then cancels exactly in force and moment (no
//! false couple; V3). Unlike a pair at A and B, it is not derivable from
//! the potential ½ (d − d₀)ᵀ K (d − d₀): its power differs from −dE/dt by
//! ω̄ · (d × f), ω̄ = (ω_i + ω_j)/2 — the work of the moment-consistency
//! couple, reported as non-potential power for the energy balance (V7).
//! (An element that is both conservative and moment-consistent needs body
//! axes, and then its preload tilts with the bodies: a lateral force
//! preload × roll that the RTRI equation and the spec's element do not
//! have.) A primary element acts on its wheelset through the axle-box
//! bearing, which carries no moment about the axle: that component of the
//! pair's moment goes to the frame, so the spin is driven by creep alone.

use super::bodies::{Kinematics, Wrench};
use nalgebra::Vector3;

/// Lateral bump stop: free clearance, then a linear spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpStop {
    pub clearance: f64,
    pub stiffness: f64,
}

impl BumpStop {
    /// Force law on the lateral deflection e_y (restoring, odd in e_y).
    fn force(&self, e: f64) -> f64 {
        let excess = e.abs() - self.clearance;
        if excess > 0.0 {
            self.stiffness * excess * e.signum()
        } else {
            0.0
        }
    }

    fn energy(&self, e: f64) -> f64 {
        let excess = (e.abs() - self.clearance).max(0.0);
        0.5 * self.stiffness * excess * excess
    }
}

/// One spring–damper element with its design preload built into d₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    pub i: usize,
    pub j: usize,
    /// A relative to the CG of i, in i's axes.
    pub a_local: Vector3<f64>,
    /// B relative to the CG of j, in j's axes.
    pub b_local: Vector3<f64>,
    pub stiffness: Vector3<f64>,
    pub damping: Vector3<f64>,
    /// d₀: relative displacement at which the element is free of force.
    pub free_offset: Vector3<f64>,
    pub stop: Option<BumpStop>,
    /// Body i is a wheelset held by this element through an axle-box
    /// bearing: the element's moment about the axle goes to body j instead
    /// (a bearing transmits no moment about its axis).
    pub bearing: bool,
}

/// What an element did at one instant (for the outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElementState {
    /// Relative displacement d = B − A (zero at design geometry).
    pub deflection: Vector3<f64>,
    /// Whether the bump stop (if any) is in contact.
    pub stop_contact: bool,
    /// Non-potential power ω̄ · (d × f_elastic) (W).
    pub non_potential_power: f64,
}

impl Element {
    fn elastic(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let e = d - self.free_offset;
        let mut f = self.stiffness.component_mul(&e);
        if let Some(stop) = &self.stop {
            f.y += stop.force(e.y);
        }
        f
    }

    /// Add the element's forces to the wrenches of bodies i and j.
    pub fn apply(
        &self,
        kin: &[Kinematics],
        wrenches: &mut [Wrench],
        dampers: bool,
    ) -> ElementState {
        let (ki, kj) = (&kin[self.i], &kin[self.j]);
        let a = ki.point(&self.a_local);
        let b = kj.point(&self.b_local);
        let d = b - a;
        let m = 0.5 * (a + b);
        let fe = self.elastic(&d);
        let mut f = fe;
        if dampers {
            f += self
                .damping
                .component_mul(&(kj.point_velocity(&b) - ki.point_velocity(&a)));
        }
        wrenches[self.j].add_at(&(-f), &m, &kj.p);
        wrenches[self.i].add_at(&f, &m, &ki.p);
        let w_mean = 0.5 * (ki.w + kj.w);
        ElementState {
            deflection: d,
            stop_contact: self
                .stop
                .is_some_and(|s| (d.y - self.free_offset.y).abs() > s.clearance),
            non_potential_power: w_mean.dot(&d.cross(&fe)),
        }
    }

    /// Potential ½ (d − d₀)ᵀ K (d − d₀) plus the bump stop's.
    pub fn energy(&self, kin: &[Kinematics]) -> f64 {
        let d = kin[self.j].point(&self.b_local) - kin[self.i].point(&self.a_local);
        let e = d - self.free_offset;
        0.5 * e.dot(&self.stiffness.component_mul(&e)) + self.stop.map_or(0.0, |s| s.energy(e.y))
    }
}

/// Anti-roll bar: torsional spring on the relative roll of body j and frame i,
/// M = −k (φ_j − φ_i) about the track x axis, as a pure couple (moment-consistent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AntiRollBar {
    pub i: usize,
    pub j: usize,
    pub stiffness: f64,
}

impl AntiRollBar {
    fn relative_roll(&self, kin: &[Kinematics]) -> f64 {
        // roll of a body = angle of its y axis about the track x axis
        let roll = |k: &Kinematics| k.r[(2, 1)].atan2(k.r[(1, 1)]);
        roll(&kin[self.j]) - roll(&kin[self.i])
    }

    pub fn apply(&self, kin: &[Kinematics], wrenches: &mut [Wrench]) {
        let m = Vector3::new(self.stiffness * self.relative_roll(kin), 0.0, 0.0);
        wrenches[self.j].torque -= m;
        wrenches[self.i].torque += m;
    }

    pub fn energy(&self, kin: &[Kinematics]) -> f64 {
        0.5 * self.stiffness * self.relative_roll(kin).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kin(p: [f64; 3], roll: f64) -> Kinematics {
        let r = super::super::bodies::rotation(&Vector3::new(roll, 0.0, 0.0));
        Kinematics {
            p: Vector3::from(p),
            r,
            v: Vector3::zeros(),
            w: Vector3::zeros(),
        }
    }

    /// Internal forces of one element sum to zero force and zero moment about
    /// any point, for separated and rotated attachment points (Newton's third
    /// law with a common point; vehicle-model.md §1 "moment-consistent").
    #[test]
    fn element_pair_has_no_net_force_or_moment() {
        let e = Element {
            i: 0,
            j: 1,
            a_local: Vector3::new(0.3, 0.95, 0.4),
            b_local: Vector3::new(0.3, 0.95, -0.6),
            stiffness: Vector3::new(1.8e5, 1.8e5, 3.5e5),
            damping: Vector3::new(0.0, 2e4, 1.5e4),
            free_offset: Vector3::new(0.0, 0.0, 0.126),
            stop: Some(BumpStop {
                clearance: 0.025,
                stiffness: 2e6,
            }),
            bearing: true,
        };
        let mut kins = [kin([0.0, 0.0, 0.57], 0.01), kin([0.0, 0.06, 1.55], 0.05)];
        kins[1].v = Vector3::new(0.0, 0.3, -0.1);
        let mut w = [Wrench::default(); 2];
        let state = e.apply(&kins, &mut w, true);
        assert!(state.stop_contact);
        let f = w[0].force + w[1].force;
        // moment about the origin = Σ (τ_cg + p × F)
        let m =
            w[0].torque + kins[0].p.cross(&w[0].force) + w[1].torque + kins[1].p.cross(&w[1].force);
        let scale = w[0].force.norm();
        assert!(f.norm() < 1e-12 * scale, "net force {f}");
        assert!(m.norm() < 1e-12 * scale, "net moment {m}");
    }
}
