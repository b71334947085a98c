//! The track section as the RTRI equation sees it: curve radius, cant, and
//! which side the wind blows toward (`physics.md` §7, "Signs").

use crate::physics::coefficients::FieldError;
use serde::{Deserialize, Serialize};

/// Plain-track geometry of a section. Straight track has no radius and no cant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Curve radius R in m; the sign (curve direction) does not matter here
    /// because both wind sides are evaluated. `None` on straight track.
    pub curve_radius_m: Option<f64>,
    /// Cant C in m (height of the outer rail above the inner one), ≥ 0.
    pub cant_m: f64,
}

/// The side the wind blows toward, relative to the curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum WindSide {
    /// Straight track: both sides are mirror images.
    Straight,
    /// Wind toward the outer (high) rail: centrifugal force adds to it, the
    /// cant works against it (the dangerous side for a fast train).
    TowardOuterRail,
    /// Wind toward the inner (low) rail: the cant adds to it (the dangerous
    /// side for a standing train). The mirror case R → −R, C → −C.
    TowardInnerRail,
}

impl WindSide {
    /// +1 when the outside of the curve is leeward, −1 when it is windward.
    pub(crate) fn sign(self) -> f64 {
        match self {
            WindSide::Straight | WindSide::TowardOuterRail => 1.0,
            WindSide::TowardInnerRail => -1.0,
        }
    }
}

impl Section {
    /// Straight, level track.
    pub const STRAIGHT: Section = Section {
        curve_radius_m: None,
        cant_m: 0.0,
    };

    /// A curve of radius `radius_m` with cant `cant_m`.
    pub fn curve(radius_m: f64, cant_m: f64) -> Section {
        Section {
            curve_radius_m: Some(radius_m),
            cant_m,
        }
    }

    /// The wind sides to evaluate: one on straight track, both on a curve.
    pub fn wind_sides(&self) -> &'static [WindSide] {
        match self.curve_radius_m {
            None => &[WindSide::Straight],
            Some(_) => &[WindSide::TowardOuterRail, WindSide::TowardInnerRail],
        }
    }

    /// Problems with the geometry for a vehicle of half contact distance `b`
    /// (pointers relative to the object holding `curve_radius_m`, `cant_m`).
    pub fn validate(&self, contact_half_distance_m: f64) -> Vec<FieldError> {
        let mut errors = Vec::new();
        match self.curve_radius_m {
            Some(r) if !(r.is_finite() && r != 0.0) => errors.push(FieldError::new(
                "/curve_radius_m",
                "must be a finite, non-zero radius (omit it for straight track)",
            )),
            None if self.cant_m != 0.0 => errors.push(FieldError::new(
                "/cant_m",
                "a cant needs `curve_radius_m` (straight track has no cant)",
            )),
            _ => {}
        }
        let max_cant = 2.0 * contact_half_distance_m;
        if !(self.cant_m.is_finite() && self.cant_m >= 0.0 && self.cant_m < max_cant) {
            errors.push(FieldError::new(
                "/cant_m",
                format!("must be >= 0 and below 2b = {max_cant} m"),
            ));
        }
        errors
    }

    /// Leeward-signed curvature 1/R and cant angle θ for one wind side:
    /// positive when the outside of the curve is leeward.
    pub(crate) fn signed_geometry(&self, side: WindSide, b: f64) -> (f64, f64) {
        let s = side.sign();
        let curvature = self.curve_radius_m.map_or(0.0, |r| s / r.abs());
        let cant_angle = (s * self.cant_m / (2.0 * b)).asin();
        (curvature, cant_angle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_has_one_side_curve_two_and_mirror_signs() {
        assert_eq!(Section::STRAIGHT.wind_sides(), &[WindSide::Straight]);
        let c = Section::curve(-400.0, 0.105);
        assert_eq!(c.wind_sides().len(), 2);
        let (k_out, th_out) = c.signed_geometry(WindSide::TowardOuterRail, 0.56);
        let (k_in, th_in) = c.signed_geometry(WindSide::TowardInnerRail, 0.56);
        assert_eq!(k_out, 1.0 / 400.0);
        assert_eq!(k_in, -k_out);
        assert_eq!(th_in, -th_out);
        // sin θ = C / (2b)
        assert!((th_out.sin() - 0.105 / 1.12).abs() < 1e-15);
    }

    #[test]
    fn validation_rejects_bad_geometry() {
        let ptrs = |s: Section| -> Vec<String> {
            s.validate(0.56).into_iter().map(|e| e.pointer).collect()
        };
        assert!(ptrs(Section::curve(400.0, 0.105)).is_empty());
        assert_eq!(ptrs(Section::curve(0.0, 0.0)), ["/curve_radius_m"]);
        assert_eq!(ptrs(Section::curve(400.0, 1.2)), ["/cant_m"]);
        assert_eq!(ptrs(Section::curve(400.0, -0.1)), ["/cant_m"]);
        let canted_straight = Section {
            curve_radius_m: None,
            cant_m: 0.05,
        };
        assert_eq!(ptrs(canted_straight), ["/cant_m"]);
    }
}
