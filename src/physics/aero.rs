//! Quasi-steady strip theory: aerodynamic loads on a running car body
//! (`physics.md` §4, paper eq. 6–9).
//!
//! Per strip of length dξ at ξ ∈ [−L/2, L/2] (positive toward the front):
//! dF_S = ½ρH V_a² C_S(ψ_a) dξ, dF_L = ½ρH V_a² C_L(ψ_a) dξ,
//! dM_R = ½ρH² V_a² C_M(ψ_a) dξ, dM_Z = ξ dF_S, dM_Y = −ξ dF_L,
//! summed with the midpoint rule.

use crate::physics::coefficients::CoefficientSet;
use crate::physics::wind_field::{WindField, relative_air_velocity, yaw_angle};
use serde::Serialize;

/// Fewest strips (`physics.md` §4: N ≥ 20).
pub const MIN_STRIPS: usize = 20;

/// Loads on the car body at the coefficient set's reference point.
///
/// Signs (`physics.md` §4): `f_s` toward the car's left (a wind from the
/// right gives f_s > 0); `f_l` up; `m_r` about the set's moment reference
/// point, positive rolling the car's left side down (leeward of a +90° wind);
/// `m_z = Σ ξ dF_S`, right-handed about ẑ (nose toward the left positive);
/// `m_y = −Σ ξ dF_L`, right-handed about ŷ (the car's left): positive nose
/// down, so a lift on the front half gives m_y < 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct Loads {
    /// F_S, N.
    pub f_s: f64,
    /// F_L, N.
    pub f_l: f64,
    /// M_R, N·m.
    pub m_r: f64,
    /// M_Y, N·m.
    pub m_y: f64,
    /// M_Z, N·m.
    pub m_z: f64,
}

impl Loads {
    /// The loads multiplied by `factor` (ramps).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            f_s: self.f_s * factor,
            f_l: self.f_l * factor,
            m_r: self.m_r * factor,
            m_y: self.m_y * factor,
            m_z: self.m_z * factor,
        }
    }

    /// The loads of the mirror image y → −y (wind from the other side).
    pub fn mirrored(&self) -> Self {
        Self {
            f_s: -self.f_s,
            f_l: self.f_l,
            m_r: -self.m_r,
            m_y: self.m_y,
            m_z: -self.m_z,
        }
    }

    /// The five components, in the order f_s, f_l, m_r, m_y, m_z.
    pub fn to_array(self) -> [f64; 5] {
        [self.f_s, self.f_l, self.m_r, self.m_y, self.m_z]
    }

    /// Loads from the five components, in the order of [`Loads::to_array`].
    pub fn from_array(a: [f64; 5]) -> Self {
        Loads {
            f_s: a[0],
            f_l: a[1],
            m_r: a[2],
            m_y: a[3],
            m_z: a[4],
        }
    }

    /// Componentwise absolute value.
    pub fn abs(self) -> Self {
        Self::from_array(self.to_array().map(f64::abs))
    }

    /// Componentwise max(self, |other|).
    pub fn max_abs(self, other: &Loads) -> Self {
        let (a, b) = (self.to_array(), other.abs().to_array());
        Self::from_array(std::array::from_fn(|i| a[i].max(b[i])))
    }

    /// max over components of |self − reference| / scale (a component with
    /// zero scale counts only if it deviates at all).
    pub fn deviation_from(&self, reference: &Loads, scale: &Loads) -> f64 {
        let (a, r, s) = (self.to_array(), reference.to_array(), scale.to_array());
        (0..5)
            .map(|i| {
                let d = (a[i] - r[i]).abs();
                if s[i] > 0.0 {
                    d / s[i]
                } else if d > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max)
    }
}

/// Strip count for a car of `length` in a vortex of `core_radius`:
/// the smallest N with N ≥ 20 and Δξ = L/N ≤ R_c/10 (`physics.md` §4).
pub fn strip_count(length: f64, core_radius: f64) -> usize {
    let needed = (10.0 * length / core_radius).ceil();
    if needed.is_finite() && needed > MIN_STRIPS as f64 {
        needed as usize
    } else {
        MIN_STRIPS
    }
}

/// A car body cut into N equal strips, with its coefficient set.
/// Strip positions are computed once; [`StripCar::loads`] does not allocate.
#[derive(Debug, Clone)]
pub struct StripCar<'a> {
    coefficients: &'a CoefficientSet,
    /// Midpoints ξ_i = −L/2 + (i + ½) Δξ.
    xi: Vec<f64>,
    /// ½ ρ H Δξ.
    force_factor: f64,
    /// H, for the rolling moment.
    height: f64,
}

impl<'a> StripCar<'a> {
    /// A car of the set's reference length L and height H, in `n_strips`
    /// midpoint strips, in air of density `rho`.
    pub fn new(coefficients: &'a CoefficientSet, rho: f64, n_strips: usize) -> Self {
        let length = coefficients.reference_length_m;
        let height = coefficients.reference_height_m;
        let n = n_strips.max(1);
        let dxi = length / n as f64;
        let xi = (0..n)
            .map(|i| -0.5 * length + (i as f64 + 0.5) * dxi)
            .collect();
        StripCar {
            coefficients,
            xi,
            force_factor: 0.5 * rho * height * dxi,
            height,
        }
    }

    /// Loads at time t on the car running at `train_speed` through `field`
    /// (paper eq. 6–8 by the midpoint rule).
    pub fn loads(&self, field: &impl WindField, train_speed: f64, t: f64) -> Loads {
        let mut sum = Loads::default();
        for &xi in &self.xi {
            let w = relative_air_velocity(field, train_speed, xi, t);
            let q = w.norm_squared();
            let c = self.coefficients.at(yaw_angle(w));
            let d_fs = self.force_factor * q * c.c_s;
            let d_fl = self.force_factor * q * c.c_l;
            sum.f_s += d_fs;
            sum.f_l += d_fl;
            sum.m_r += self.force_factor * self.height * q * c.c_m;
            sum.m_z += xi * d_fs;
            sum.m_y -= xi * d_fl;
        }
        sum
    }
}

/// Dimensionless side force F_S* = F_S / (½ ρ max[V_t]² S_A), S_A = L·H
/// (paper eq. 9); `None` when max V_t = 0 (no swirl to refer to).
pub fn side_force_star(
    f_s: f64,
    rho: f64,
    v_tmax: f64,
    coefficients: &CoefficientSet,
) -> Option<f64> {
    let area = coefficients.reference_length_m * coefficients.reference_height_m;
    let q = 0.5 * rho * v_tmax * v_tmax * area;
    (q > 0.0).then(|| f_s / q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviation_is_relative_to_the_scale_per_component() {
        let far = Loads {
            f_s: 100.0,
            ..Loads::default()
        };
        let scale = Loads {
            f_s: 200.0,
            f_l: 10.0,
            ..Loads::default()
        };
        let at = Loads {
            f_s: 104.0,
            f_l: 0.1,
            ..Loads::default()
        };
        assert!((at.deviation_from(&far, &scale) - 0.02).abs() < 1e-15);
        let moved = Loads { m_z: 1e-3, ..at };
        assert_eq!(
            moved.deviation_from(&far, &scale),
            f64::INFINITY,
            "zero scale, nonzero deviation"
        );
    }

    /// physics.md §4: N ≥ 20, Δξ ≤ R_c/10.
    #[test]
    fn strip_rule_bounds() {
        for rc in [0.7, 3.0, 9.99, 10.0, 55.0, 1e9] {
            let n = strip_count(20.0, rc);
            assert!(
                n >= MIN_STRIPS && 20.0 / n as f64 <= rc / 10.0 + 1e-12,
                "R_c {rc}: N {n}"
            );
        }
    }
}
