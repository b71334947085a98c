//! Rolling stock parameters: one vehicle description for the RTRI equation
//! (`physics.md` §7) and the 42-DOF model (`vehicle-model.md`).
//!
//! Field names follow `reference-data.md` §1: SI units, unit-suffixed names.
//! The shipped vehicles are `data/rolling-stock/*.json`.
//!
//! Extending the type: a new group of parameters (e.g. the 42-DOF model's
//! inertias and dampers) goes in as its own struct in an optional field with
//! `#[serde(default, skip_serializing_if = "Option::is_none")]` and its own
//! `validate` called from [`RollingStock::validate`] under its JSON pointer
//! prefix, so existing files keep loading.

use crate::physics::coefficients::{CoefficientSet, FieldError, Structure};
use crate::physics::data_quality::DataQuality;
use crate::physics::plausible::{self, Plausible};
use crate::physics::vehicle::dynamics::DynamicParameters;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Secondary suspension (air springs between body and bogie frames).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SecondarySuspension {
    /// n₂, air springs per car.
    #[serde(deserialize_with = "crate::physics::input::integral")]
    #[schema(minimum = 1, maximum = 64)]
    pub count: u32,
    /// k_y2 per spring.
    #[schema(minimum = 1000.0, maximum = 100000000.0)]
    pub lateral_stiffness_n_per_m: f64,
    /// k_z2 per spring.
    #[schema(minimum = 1000.0, maximum = 100000000.0)]
    pub vertical_stiffness_n_per_m: f64,
    /// b₂, half the lateral spacing of the springs.
    #[schema(minimum = 0.2, maximum = 1.5)]
    pub half_spacing_m: f64,
    /// h₂ above rail top.
    #[schema(minimum = 0.0, maximum = 2.5)]
    pub height_m: f64,
    /// δ_s, lateral bump-stop free clearance.
    #[schema(minimum = 0.0, maximum = 0.2)]
    pub stopper_clearance_m: f64,
    /// k_stop, bump-stop stiffness (per car).
    #[schema(minimum = 10000.0, maximum = 10000000000.0)]
    pub stopper_stiffness_n_per_m: f64,
}

/// Primary suspension (axle-box springs between bogie frames and wheelsets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PrimarySuspension {
    /// n₁, axle-box springs per car.
    #[serde(deserialize_with = "crate::physics::input::integral")]
    #[schema(minimum = 1, maximum = 64)]
    pub count: u32,
    /// k_y1 per spring.
    #[schema(minimum = 10000.0, maximum = 1000000000.0)]
    pub lateral_stiffness_n_per_m: f64,
    /// k_z1 per spring.
    #[schema(minimum = 10000.0, maximum = 1000000000.0)]
    pub vertical_stiffness_n_per_m: f64,
    /// b₁, half the lateral spacing of the springs.
    #[schema(minimum = 0.2, maximum = 1.5)]
    pub half_spacing_m: f64,
    /// h₁ above rail top.
    #[schema(minimum = 0.0, maximum = 2.5)]
    pub height_m: f64,
}

/// Body lateral vibration coefficient α(V) = α₀ + α₁·V[km/h] (acceleration / g).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Vibration {
    #[schema(minimum = 0.0, maximum = 0.5)]
    pub alpha0: f64,
    #[schema(minimum = 0.0, maximum = 0.01)]
    pub alpha1_per_kmh: f64,
}

/// A rolling stock type.
///
/// Every field is checked by [`RollingStock::validate`]; use
/// [`RollingStock::from_json`] or [`RollingStock::load`] to get a checked value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RollingStock {
    /// The id it is stored under (`PUT /v1/rolling-stock/{id}` with the same id).
    #[schema(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub id: String,
    /// Not blank.
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub name: String,
    /// `measured` or `representative` (`reference-data.md`); a vehicle's
    /// values are never `estimated` (that is for inferred line data), and
    /// validation refuses it.
    #[schema(schema_with = vehicle_data_quality)]
    pub data_quality: DataQuality,
    /// m_B.
    #[schema(minimum = 1000.0, maximum = 100000.0)]
    pub body_mass_kg: f64,
    /// m_T, one bogie frame including its two wheelsets.
    #[schema(minimum = 300.0, maximum = 20000.0)]
    pub bogie_mass_kg: f64,
    /// Part of `bogie_mass_kg` carried by each wheelset.
    #[schema(minimum = 100.0, maximum = 5000.0)]
    pub wheelset_mass_kg: f64,
    /// h_B above rail top.
    #[schema(minimum = 0.3, maximum = 4.0)]
    pub body_cg_height_m: f64,
    /// h_T above rail top (frame and wheelsets).
    #[schema(minimum = 0.1, maximum = 1.5)]
    pub bogie_cg_height_m: f64,
    /// b, half the lateral distance between the wheel–rail contact points.
    #[schema(minimum = 0.3, maximum = 0.9)]
    pub contact_half_distance_m: f64,
    #[schema(minimum = 0.2, maximum = 0.7)]
    pub wheel_radius_m: f64,
    #[schema(minimum = 2.0, maximum = 35.0)]
    pub bogie_centre_distance_m: f64,
    #[schema(minimum = 1.0, maximum = 4.5)]
    pub wheelbase_m: f64,
    #[schema(minimum = 3.0, maximum = 40.0)]
    pub body_length_m: f64,
    #[schema(minimum = 1.5, maximum = 4.0)]
    pub body_width_m: f64,
    #[schema(minimum = 1.5, maximum = 5.0)]
    pub body_height_m: f64,
    #[schema(minimum = 10.0, maximum = 400.0)]
    pub max_speed_kmh: f64,
    /// Track gauge the vehicle runs on, mm. A section that states its gauge
    /// refuses (STOP) a type of another gauge or of none: absent means
    /// unknown, never "standard" (a 1067 mm car evaluated on 1435 mm track
    /// would be computed with the wrong contact geometry). Optional so that
    /// descriptions written before it still load.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::physics::input::integral_option"
    )]
    #[schema(minimum = 300, maximum = 1800)]
    pub gauge_mm: Option<u32>,
    pub secondary: SecondarySuspension,
    pub primary: PrimarySuspension,
    pub vibration: Vibration,
    /// Aerodynamic coefficient sets keyed by structure (at least one).
    #[schema(schema_with = aerodynamics_schema)]
    pub aerodynamics: BTreeMap<Structure, CoefficientSet>,
    /// Extra parameters of the 42-DOF model; `vehicle-model.md` §3 defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicParameters>,
}

/// The schema of a vehicle's `data_quality`: `measured` or
/// `representative`, never `estimated` (what [`RollingStock::validate`] admits).
fn vehicle_data_quality() -> utoipa::openapi::Object {
    utoipa::openapi::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::String)
        .enum_values(Some(["representative", "measured"]))
        .build()
}

/// The schema of `aerodynamics`: coefficient sets keyed by structure, at
/// least one (what [`RollingStock::validate`] admits).
fn aerodynamics_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::schema_literal(serde_json::json!({
        "type": "object",
        "description": "Aerodynamic coefficient sets keyed by structure (at least one).",
        "minProperties": 1,
        "propertyNames": {"type": "string", "enum": ["flat", "embankment", "bridge", "cutting", "tunnel"]},
        "additionalProperties": {"$ref": "#/components/schemas/CoefficientSet"},
    }))
}

/// Why a rolling stock file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("not a rolling stock description: {0}")]
    Parse(#[from] serde_json::Error),
    #[error("invalid rolling stock: {}", crate::physics::coefficients::join_errors(.0))]
    Invalid(Vec<FieldError>),
}

/// Collects field errors under JSON pointers (`/secondary/count`, …).
struct Checker<'a> {
    prefix: &'a str,
    errors: &'a mut Vec<FieldError>,
}

impl Checker<'_> {
    fn push(&mut self, field: &str, message: impl Into<String>) {
        self.errors
            .push(FieldError::new(format!("{}/{field}", self.prefix), message));
    }

    /// A finite value within its plausible range ([`crate::physics::plausible`]).
    fn within(&mut self, field: &str, range: &Plausible, v: f64) {
        if !range.contains(v) {
            self.push(field, range.message());
        }
    }
}

/// Check the fields a spring set of either suspension has (the two types
/// declare them alike): its count, the lateral and vertical stiffness of
/// one spring, its half spacing and height, in that order.
macro_rules! check_springs {
    ($c:expr, $set:expr, $stiffness:expr) => {{
        let (c, set) = ($c, $set);
        c.within("count", &plausible::SPRING_COUNT, f64::from(set.count));
        c.within(
            "lateral_stiffness_n_per_m",
            $stiffness,
            set.lateral_stiffness_n_per_m,
        );
        c.within(
            "vertical_stiffness_n_per_m",
            $stiffness,
            set.vertical_stiffness_n_per_m,
        );
        c.within(
            "half_spacing_m",
            &plausible::HALF_SPACING_M,
            set.half_spacing_m,
        );
        c.within("height_m", &plausible::SPRING_HEIGHT_M, set.height_m);
    }};
}

impl SecondarySuspension {
    fn check(&self, c: &mut Checker<'_>) {
        check_springs!(&mut *c, self, &plausible::SECONDARY_STIFFNESS_N_PER_M);
        c.within(
            "stopper_clearance_m",
            &plausible::STOPPER_CLEARANCE_M,
            self.stopper_clearance_m,
        );
        c.within(
            "stopper_stiffness_n_per_m",
            &plausible::STOPPER_STIFFNESS_N_PER_M,
            self.stopper_stiffness_n_per_m,
        );
    }
}

impl PrimarySuspension {
    fn check(&self, c: &mut Checker<'_>) {
        check_springs!(&mut *c, self, &plausible::PRIMARY_STIFFNESS_N_PER_M);
    }
}

impl Vibration {
    fn check(&self, c: &mut Checker<'_>) {
        c.within("alpha0", &plausible::ALPHA0, self.alpha0);
        c.within(
            "alpha1_per_kmh",
            &plausible::ALPHA1_PER_KMH,
            self.alpha1_per_kmh,
        );
    }
}

impl RollingStock {
    /// Every problem with the description, each with the JSON pointer of its
    /// field; empty when the vehicle is physically usable.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errors = Vec::new();
        let mut c = Checker {
            prefix: "",
            errors: &mut errors,
        };
        self.check_identity(&mut c);
        self.check_masses(&mut c);
        self.check_geometry(&mut c);
        self.secondary.check(&mut Checker {
            prefix: "/secondary",
            errors: &mut errors,
        });
        self.primary.check(&mut Checker {
            prefix: "/primary",
            errors: &mut errors,
        });
        self.vibration.check(&mut Checker {
            prefix: "/vibration",
            errors: &mut errors,
        });
        self.check_aerodynamics(&mut errors);
        if let Some(dynamics) = &self.dynamics {
            errors.extend(dynamics.validate("/dynamics"));
        }
        errors
    }

    fn check_identity(&self, c: &mut Checker<'_>) {
        if self.id.trim().is_empty() {
            c.push("id", "must not be empty");
        }
        if self.name.trim().is_empty() {
            c.push("name", "must not be empty");
        }
        if self.data_quality == DataQuality::Estimated {
            c.push("data_quality", "must be `measured` or `representative`");
        }
    }

    /// A stated gauge is plausible and agrees with the contact geometry: the
    /// contact points lie about a rail-head width outside the gauge (2b =
    /// gauge + ~53–70 mm: 1120 mm on 1067 mm, 1500 mm on 1435 mm), so 2b must
    /// lie within [gauge, gauge + 150 mm]; outside it one of the two is a slip.
    fn check_gauge(&self, c: &mut Checker<'_>) {
        let Some(g) = self.gauge_mm else { return };
        let gauge_m = f64::from(g) / 1000.0;
        if !plausible::GAUGE_MM.contains(f64::from(g)) {
            c.push("gauge_mm", plausible::GAUGE_MM.message());
        } else if !(gauge_m..=gauge_m + 0.15).contains(&(2.0 * self.contact_half_distance_m)) {
            c.push(
                "gauge_mm",
                format!(
                    "contradicts contact_half_distance_m: 2b = {} m must lie within [gauge, gauge + 0.15 m] = [{gauge_m}, {}] m",
                    2.0 * self.contact_half_distance_m,
                    gauge_m + 0.15
                ),
            );
        }
    }

    fn check_masses(&self, c: &mut Checker<'_>) {
        c.within("body_mass_kg", &plausible::BODY_MASS_KG, self.body_mass_kg);
        c.within(
            "bogie_mass_kg",
            &plausible::BOGIE_MASS_KG,
            self.bogie_mass_kg,
        );
        c.within(
            "wheelset_mass_kg",
            &plausible::WHEELSET_MASS_KG,
            self.wheelset_mass_kg,
        );
        if 2.0 * self.wheelset_mass_kg >= self.bogie_mass_kg {
            c.push(
                "wheelset_mass_kg",
                "two wheelsets must weigh less than `bogie_mass_kg`, which includes them",
            );
        }
    }

    fn check_geometry(&self, c: &mut Checker<'_>) {
        c.within(
            "body_cg_height_m",
            &plausible::BODY_CG_HEIGHT_M,
            self.body_cg_height_m,
        );
        c.within(
            "bogie_cg_height_m",
            &plausible::BOGIE_CG_HEIGHT_M,
            self.bogie_cg_height_m,
        );
        c.within(
            "contact_half_distance_m",
            &plausible::CONTACT_HALF_DISTANCE_M,
            self.contact_half_distance_m,
        );
        c.within(
            "wheel_radius_m",
            &plausible::WHEEL_RADIUS_M,
            self.wheel_radius_m,
        );
        c.within(
            "bogie_centre_distance_m",
            &plausible::BOGIE_CENTRE_DISTANCE_M,
            self.bogie_centre_distance_m,
        );
        c.within("wheelbase_m", &plausible::WHEELBASE_M, self.wheelbase_m);
        self.check_gauge(c);
        c.within(
            "body_length_m",
            &plausible::BODY_LENGTH_M,
            self.body_length_m,
        );
        c.within("body_width_m", &plausible::BODY_WIDTH_M, self.body_width_m);
        c.within(
            "body_height_m",
            &plausible::BODY_HEIGHT_M,
            self.body_height_m,
        );
        c.within(
            "max_speed_kmh",
            &plausible::MAX_SPEED_KMH,
            self.max_speed_kmh,
        );
        if self.bogie_centre_distance_m >= self.body_length_m {
            c.push("bogie_centre_distance_m", "must be shorter than the body");
        }
        if self.wheelbase_m >= self.bogie_centre_distance_m {
            c.push(
                "wheelbase_m",
                "must be shorter than `bogie_centre_distance_m`",
            );
        }
    }

    fn check_aerodynamics(&self, errors: &mut Vec<FieldError>) {
        if self.aerodynamics.is_empty() {
            errors.push(FieldError::new(
                "/aerodynamics",
                "needs at least one coefficient set",
            ));
        }
        for (structure, set) in &self.aerodynamics {
            let prefix = format!("/aerodynamics/{structure}");
            if let Err(set_errors) = set.validate() {
                errors.extend(set_errors.into_iter().map(|e| e.under(&prefix)));
            }
            if set.structure != *structure {
                errors.push(FieldError::new(
                    format!("{prefix}/structure"),
                    format!(
                        "is `{}` but the set is filed under `{structure}`",
                        set.structure
                    ),
                ));
            }
        }
    }

    /// The coefficient set for a structure, if the vehicle has one.
    pub fn coefficients(&self, structure: Structure) -> Option<&CoefficientSet> {
        self.aerodynamics.get(&structure)
    }

    /// Parse and validate a JSON description.
    pub fn from_json(text: &str) -> Result<Self, LoadError> {
        let vehicle: RollingStock = serde_json::from_str(text)?;
        let errors = vehicle.validate();
        if errors.is_empty() {
            Ok(vehicle)
        } else {
            Err(LoadError::Invalid(errors))
        }
    }

    /// Read, parse and validate a JSON file.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_json(&text)
    }

    /// The description as pretty-printed JSON (what [`RollingStock::from_json`] reads).
    pub fn to_json(&self) -> String {
        let mut text =
            serde_json::to_string_pretty(self).expect("a rolling stock always serialises");
        text.push('\n');
        text
    }

    /// Write the description to a JSON file.
    pub fn save(&self, path: &Path) -> Result<(), LoadError> {
        std::fs::write(path, self.to_json()).map_err(|source| LoadError::Io {
            path: path.display().to_string(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> RollingStock {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/rolling-stock")
            .join(format!("{name}.json"));
        RollingStock::load(&path).unwrap()
    }

    fn pointers(v: &RollingStock) -> Vec<String> {
        v.validate().into_iter().map(|e| e.pointer).collect()
    }

    /// Both shipped vehicles load, validate and carry the values of
    /// `reference-data.md` §1–2.
    #[test]
    fn shipped_vehicles_are_valid() {
        let c = shipped("commuter-lead-car");
        assert_eq!(c.id, "commuter-lead-car");
        assert_eq!((c.body_mass_kg, c.bogie_mass_kg), (18000.0, 5500.0));
        assert_eq!(c.secondary.stopper_clearance_m, 0.025);
        assert_eq!(c.vibration.alpha1_per_kmh, 0.0005);
        let s = shipped("shinkansen-car");
        assert_eq!((s.body_mass_kg, s.contact_half_distance_m), (30000.0, 0.75));
        assert_eq!(s.max_speed_kmh, 320.0);
        for v in [c, s] {
            assert_eq!(v.data_quality, DataQuality::Representative);
            assert_eq!(v.aerodynamics.len(), 4);
        }
    }

    /// The coefficient sets embedded in the vehicle files are exactly the
    /// files in `data/coefficients/`.
    #[test]
    fn embedded_sets_equal_the_coefficient_files() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/coefficients");
        for name in ["commuter-lead-car", "shinkansen-car"] {
            let v = shipped(name);
            for (structure, set) in &v.aerodynamics {
                let file = dir.join(format!("{name}-{structure}.json"));
                let text = std::fs::read_to_string(&file).unwrap();
                let expected: CoefficientSet = serde_json::from_str(&text).unwrap();
                assert_eq!(set, &expected, "{}", file.display());
            }
        }
    }

    #[test]
    fn save_and_load_round_trip() {
        let v = shipped("commuter-lead-car");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("car.json");
        v.save(&path).unwrap();
        assert_eq!(RollingStock::load(&path).unwrap(), v);
    }

    /// Non-physical values are rejected, each with its JSON pointer, all at once.
    #[test]
    fn validation_names_every_bad_field() {
        let mut v = shipped("commuter-lead-car");
        v.body_mass_kg = -1.0;
        v.body_cg_height_m = -0.2;
        v.contact_half_distance_m = 0.0;
        v.wheelset_mass_kg = 3000.0;
        v.secondary.lateral_stiffness_n_per_m = 0.0;
        v.primary.count = 0;
        v.vibration.alpha1_per_kmh = -0.001;
        v.aerodynamics
            .get_mut(&Structure::Flat)
            .unwrap()
            .c_s
            .push(1.0);
        let p = pointers(&v);
        for expected in [
            "/body_mass_kg",
            "/body_cg_height_m",
            "/contact_half_distance_m",
            "/wheelset_mass_kg",
            "/secondary/lateral_stiffness_n_per_m",
            "/primary/count",
            "/vibration/alpha1_per_kmh",
            "/aerodynamics/flat/c_s",
        ] {
            assert!(
                p.iter().any(|q| q == expected),
                "{expected} missing from {p:?}"
            );
        }
        let text = serde_json::to_string(&v).unwrap();
        match RollingStock::from_json(&text) {
            Err(LoadError::Invalid(errors)) => assert_eq!(errors.len(), p.len()),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn validation_checks_set_placement_and_geometry() {
        let mut v = shipped("shinkansen-car");
        let set = v.aerodynamics.remove(&Structure::Bridge).unwrap();
        v.aerodynamics.insert(Structure::Cutting, set);
        v.wheelbase_m = 20.0;
        let p = pointers(&v);
        assert!(p.contains(&"/aerodynamics/cutting/structure".to_string()));
        assert!(p.contains(&"/wheelbase_m".to_string()));
        v.aerodynamics.clear();
        assert!(pointers(&v).contains(&"/aerodynamics".to_string()));
    }

    #[test]
    fn unknown_fields_are_rejected() {
        let v = shipped("commuter-lead-car");
        let mut json = serde_json::to_value(&v).unwrap();
        json["secondary"]["dampers"] = serde_json::json!(1);
        assert!(matches!(
            RollingStock::from_json(&json.to_string()),
            Err(LoadError::Parse(_))
        ));
    }

    /// The shipped cars state their gauges (`reference-data.md` §1–2:
    /// 1067 mm and 1435 mm); a description without `gauge_mm` (written
    /// before it) still loads, as unknown; a gauge that contradicts the
    /// contact geometry or is no gauge is refused at `/gauge_mm`.
    #[test]
    fn gauge_is_optional_and_checked() {
        assert_eq!(shipped("commuter-lead-car").gauge_mm, Some(1067));
        assert_eq!(shipped("shinkansen-car").gauge_mm, Some(1435));
        let text = include_str!("../../data/rolling-stock/commuter-lead-car.json")
            .replace("  \"gauge_mm\": 1067,\n", "");
        let old = RollingStock::from_json(&text).unwrap();
        assert_eq!(old.gauge_mm, None);
        assert!(!serde_json::to_string(&old).unwrap().contains("gauge_mm"));
        let mut v = shipped("commuter-lead-car");
        v.gauge_mm = Some(1435);
        assert_eq!(pointers(&v), ["/gauge_mm"], "2b = 1.12 m is no 1435 mm car");
        v.gauge_mm = Some(14350);
        assert_eq!(pointers(&v), ["/gauge_mm"]);
    }
}
