//! The older rigid-body formulas, for comparison with the detailed equation
//! (`physics.md` §7): Kunieda (1972) and the curve overturning speed.

use super::constants::G;
use super::equation::RtriCase;
use super::section::WindSide;

/// Curve overturning speed without wind of a rigid car (`physics.md` §7):
/// V_cr = √(g R (b/h_G + C/(2b))), in m/s. `g` is a parameter because the
/// published checks use g = 9.8 m/s².
pub fn curve_overturning_speed_ms(
    radius_m: f64,
    cant_m: f64,
    contact_half_distance_m: f64,
    cg_height_m: f64,
    g: f64,
) -> f64 {
    let b = contact_half_distance_m;
    (g * radius_m * (b / cg_height_m + cant_m / (2.0 * b))).sqrt()
}

/// Inputs of Kunieda's formula, signs toward the leeward side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KuniedaInputs {
    /// b.
    pub contact_half_distance_m: f64,
    /// h_G, whole-car CG height.
    pub cg_height_m: f64,
    /// 1/R, positive when the centrifugal force points to leeward.
    pub signed_curvature_per_m: f64,
    /// C, positive when the outer (high) rail is on the leeward side.
    pub signed_cant_m: f64,
    pub train_speed_ms: f64,
    /// α, lateral vibration acceleration / g.
    pub alpha: f64,
    /// P h_P: side force times its height (N·m).
    pub wind_moment_nm: f64,
    /// W = m g.
    pub weight_n: f64,
    /// y_G, the simplified CG displacement.
    pub cg_shift_m: f64,
}

/// Kunieda's formula (`physics.md` §7):
/// D_K = (1/b)[(V²/(gR) − C/(2b)) h_G + α h_G + (P/W) h_P + y_G].
pub fn kunieda_d(k: &KuniedaInputs) -> f64 {
    let b = k.contact_half_distance_m;
    let curve =
        k.train_speed_ms.powi(2) * k.signed_curvature_per_m / G - k.signed_cant_m / (2.0 * b);
    (curve * k.cg_height_m + k.alpha * k.cg_height_m + k.wind_moment_nm / k.weight_n + k.cg_shift_m)
        / b
}

impl RtriCase {
    /// Kunieda's D for this vehicle and section with the wind normal to the
    /// car at speed U (the formula has no yaw angle): P = ½ ρ U² C_S(90°) A
    /// at h_P = H C_M(90°)/C_S(90°), so P h_P = ½ ρ U² A H C_M(90°) (rail
    /// level); y_G = 0, because how Kunieda computed it is not known here.
    pub fn kunieda_d(&self, wind_speed_ms: f64, train_speed_ms: f64, side: WindSide) -> f64 {
        let (curvature, cant_angle) = self
            .section()
            .signed_geometry(side, self.contact_half_distance());
        let b = self.contact_half_distance();
        let c90 = self.coefficients().at(std::f64::consts::FRAC_PI_2);
        let q = 0.5 * self.air_density() * wind_speed_ms.powi(2);
        kunieda_d(&KuniedaInputs {
            contact_half_distance_m: b,
            cg_height_m: self.car_cg_height(),
            signed_curvature_per_m: curvature,
            signed_cant_m: 2.0 * b * cant_angle.sin(),
            train_speed_ms,
            alpha: self.vibration_alpha(train_speed_ms),
            wind_moment_nm: q
                * self.reference_area()
                * self.coefficients().reference_height_m
                * c90.c_m,
            weight_n: self.car_mass() * G,
            cg_shift_m: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Kunieda with no curve, no vibration and no shift reduces to the rigid
    /// moment balance M_R/(b W) — the same as the detailed equation's rigid
    /// car without lift (D = F_L/W + M/(bW) with F_L = 0).
    #[test]
    fn kunieda_straight_is_the_moment_balance() {
        let k = KuniedaInputs {
            contact_half_distance_m: 0.56,
            cg_height_m: 1.3,
            signed_curvature_per_m: 0.0,
            signed_cant_m: 0.0,
            train_speed_ms: 0.0,
            alpha: 0.0,
            wind_moment_nm: 100e3,
            weight_n: 29000.0 * G,
            cg_shift_m: 0.0,
        };
        assert!((kunieda_d(&k) - 100e3 / (0.56 * 29000.0 * G)).abs() < 1e-12);
        // cant alone on a standing car: −C h_G / (2b²)
        let canted = KuniedaInputs {
            signed_cant_m: 0.105,
            wind_moment_nm: 0.0,
            ..k
        };
        let expected = -0.105 / (2.0 * 0.56) * 1.3 / 0.56;
        assert!((kunieda_d(&canted) - expected).abs() < 1e-12);
    }
}
