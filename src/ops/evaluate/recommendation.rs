//! What a section evaluation returns (`operations.md` §3): the
//! recommendation, and for each rolling stock type the numbers it rests on.

use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::WindSide;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use utoipa::ToSchema;

/// What trains may do in a section during its window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "recommendation", rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Recommendation {
    /// No train may be in the section; trains outside are held outside.
    Stop,
    /// Trains may run at no more than `speed_kmh`.
    Restrict { speed_kmh: f64 },
    /// Trains may run at line speed.
    Continue,
}

/// A recommendation's name, without its speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum RecommendationName {
    Stop,
    Restrict,
    Continue,
}

impl Recommendation {
    /// STOP, RESTRICT or CONTINUE.
    pub fn as_str(&self) -> &'static str {
        match self.name() {
            RecommendationName::Stop => "STOP",
            RecommendationName::Restrict => "RESTRICT",
            RecommendationName::Continue => "CONTINUE",
        }
    }

    /// Its name, without the speed.
    pub fn name(&self) -> RecommendationName {
        match self {
            Recommendation::Stop => RecommendationName::Stop,
            Recommendation::Restrict { .. } => RecommendationName::Restrict,
            Recommendation::Continue => RecommendationName::Continue,
        }
    }

    /// The permitted speed of a RESTRICT; None for STOP and CONTINUE.
    pub fn speed_kmh(&self) -> Option<f64> {
        match self {
            Recommendation::Restrict { speed_kmh } => Some(*speed_kmh),
            _ => None,
        }
    }

    /// Greater is more restrictive: STOP > RESTRICT (lower speed more) > CONTINUE.
    pub fn severity_cmp(&self, other: &Recommendation) -> Ordering {
        fn rank(r: &Recommendation) -> (u8, f64) {
            match r {
                Recommendation::Continue => (0, 0.0),
                Recommendation::Restrict { speed_kmh } => (1, -speed_kmh),
                Recommendation::Stop => (2, 0.0),
            }
        }
        let (a, b) = (rank(self), rank(other));
        a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
    }

    /// Whether `self` is strictly more restrictive than `other`.
    pub fn is_more_restrictive_than(&self, other: &Recommendation) -> bool {
        self.severity_cmp(other) == Ordering::Greater
    }

    /// The more restrictive of two.
    pub fn most_restrictive(self, other: Recommendation) -> Recommendation {
        if other.is_more_restrictive_than(&self) {
            other
        } else {
            self
        }
    }
}

/// The curvature a result was computed for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Curvature {
    /// None on straight track.
    pub radius_m: Option<f64>,
    pub cant_m: f64,
}

impl Curvature {
    /// From a curvature case of
    /// [`SectionProperties::curvature_cases`](crate::ops::line::SectionProperties::curvature_cases)
    /// (radius ∞ on straight track).
    pub fn new(radius: f64, cant: f64) -> Self {
        Curvature {
            radius_m: radius.is_finite().then_some(radius),
            cant_m: cant,
        }
    }
}

/// The RTRI result for one rolling stock type in one section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StockResult {
    pub rolling_stock_id: String,
    #[serde(flatten)]
    pub recommendation: Recommendation,
    /// The speed the type was evaluated at as "line speed": the section's
    /// line speed, or the type's maximum if lower.
    pub evaluated_line_speed_kmh: Option<f64>,
    /// D_HBN(V_d, line speed) at the worst direction; None when not computed.
    pub d_hbn_line_speed: Option<f64>,
    /// D_HBN(V_d, recommended speed); for STOP, at standstill.
    pub d_hbn_recommended: Option<f64>,
    /// U_cr (D = 1) at the worst direction, m/s, at line speed, at the
    /// recommended speed and standing. None: above the search range.
    pub u_cr_line_speed_ms: Option<f64>,
    pub u_cr_recommended_ms: Option<f64>,
    pub u_cr_standstill_ms: Option<f64>,
    /// β of D_HBN at the recommended speed (degrees from the heading).
    pub worst_direction_deg: Option<f64>,
    #[schema(value_type = Option<String>)]
    pub wind_side: Option<WindSide>,
    /// D_HBN(V_d, 0) < D_ops: a train standing here would be safe.
    pub standing_safe: bool,
    /// The curvature case that governs.
    pub curvature: Option<Curvature>,
    /// Why the result is what it is, in words.
    pub reasons: Vec<String>,
    /// The vehicle's data: `representative` or `measured`.
    pub data_quality: Option<crate::physics::data_quality::DataQuality>,
    /// The section's data, when some of it was estimated or assumed
    /// (`ops::line_provenance`): `estimated`. Absent for surveyed sections.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section_data_quality: Option<crate::physics::data_quality::DataQuality>,
}

impl StockResult {
    /// STOP for type `id` with the reason it could not be evaluated
    /// (`operations.md` §5).
    pub fn failed(id: &str, reason: String) -> Self {
        StockResult {
            rolling_stock_id: id.to_string(),
            recommendation: Recommendation::Stop,
            evaluated_line_speed_kmh: None,
            d_hbn_line_speed: None,
            d_hbn_recommended: None,
            u_cr_line_speed_ms: None,
            u_cr_recommended_ms: None,
            u_cr_standstill_ms: None,
            worst_direction_deg: None,
            wind_side: None,
            standing_safe: false,
            curvature: None,
            reasons: vec![reason],
            data_quality: None,
            section_data_quality: None,
        }
    }
}

/// The recommendation for a section with the results it rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SectionEvaluation {
    #[serde(flatten)]
    pub recommendation: Recommendation,
    /// The rolling stock type whose result governs (None when no type was evaluated).
    pub governing_rolling_stock: Option<String>,
    /// Every type's standing check passed.
    pub standing_safe: bool,
    pub reasons: Vec<String>,
    pub rolling_stock: Vec<StockResult>,
}

/// One rolling stock id a section names, with its stored type (None when
/// it is not stored).
pub type StockRef<'a> = (&'a str, Option<&'a RollingStock>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn severity_order() {
        use Recommendation::*;
        assert_eq!(
            Stop.severity_cmp(&Restrict { speed_kmh: 25.0 }),
            Ordering::Greater
        );
        assert_eq!(
            Restrict { speed_kmh: 30.0 }.severity_cmp(&Restrict { speed_kmh: 60.0 }),
            Ordering::Greater
        );
        assert_eq!(
            Continue.most_restrictive(Restrict { speed_kmh: 60.0 }),
            Restrict { speed_kmh: 60.0 }
        );
    }
}
