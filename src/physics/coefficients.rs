//! Aerodynamic coefficient sets: C_S, C_L, C_M tabulated over the yaw angle.
//!
//! `physics.md` §4: tables over ψ ∈ [0°, 180°] (or [0°, 90°] for a car with
//! symmetric ends, then C(180° − ψ) = C(ψ)), linear interpolation, extended to
//! negative yaw by C_S(−ψ) = −C_S(ψ), C_M(−ψ) = −C_M(ψ), C_L(−ψ) = C_L(ψ).
//! A set carries its reference length, height and area and the height of its
//! moment reference point above rail top on the track centreline.

use crate::physics::data_quality::DataQuality;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Track structure a coefficient set was measured on (`operations.md` §1).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Structure {
    Flat,
    Embankment,
    Bridge,
    Cutting,
    Tunnel,
}

impl Structure {
    /// Every structure, in a fixed order (for deterministic iteration).
    pub const ALL: [Structure; 5] = [
        Structure::Flat,
        Structure::Embankment,
        Structure::Bridge,
        Structure::Cutting,
        Structure::Tunnel,
    ];

    /// The snake_case name used in JSON and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Structure::Flat => "flat",
            Structure::Embankment => "embankment",
            Structure::Bridge => "bridge",
            Structure::Cutting => "cutting",
            Structure::Tunnel => "tunnel",
        }
    }
}

impl fmt::Display for Structure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Structure {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Structure::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                format!("unknown structure `{s}` (flat, embankment, bridge, cutting, tunnel)")
            })
    }
}

/// The three coefficients at one yaw angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Side force coefficient, positive toward the car's left for wind from the right.
    pub c_s: f64,
    /// Lift coefficient, positive up.
    pub c_l: f64,
    /// Rolling moment coefficient about the set's moment reference point.
    pub c_m: f64,
}

/// A validation failure, with the JSON pointer of the offending field
/// relative to the coefficient set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{pointer}: {message}")]
pub struct FieldError {
    pub pointer: String,
    pub message: String,
}

impl FieldError {
    pub fn new(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            pointer: pointer.into(),
            message: message.into(),
        }
    }

    /// The same error with `prefix` put before its pointer (for nesting).
    pub fn under(mut self, prefix: &str) -> Self {
        self.pointer = format!("{prefix}{}", self.pointer);
        self
    }
}

/// Errors in one line, `; `-separated (for error messages).
pub fn join_errors<E: ToString>(errors: &[E]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// An aerodynamic coefficient set, as stored in `data/coefficients/*.json`
/// and accepted by the API.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CoefficientSet {
    /// Stable identifier, e.g. `commuter-lead-car-flat` (not blank).
    #[schema(
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub id: String,
    /// The vehicle the coefficients were measured (or estimated) on.
    pub vehicle: String,
    /// The structure they apply to.
    pub structure: Structure,
    /// Height of the embankment or bridge, where it matters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 400.0)]
    pub structure_height_m: Option<f64>,
    /// Reference length L (the body length).
    #[schema(minimum = 1.0, maximum = 50.0)]
    pub reference_length_m: f64,
    /// Reference height H (the body height).
    #[schema(minimum = 0.5, maximum = 6.0)]
    pub reference_height_m: f64,
    /// Reference area A = L·H.
    #[schema(minimum = 0.5, maximum = 300.0)]
    pub reference_area_m2: f64,
    /// Height of the moment reference point above rail top, on the track centreline.
    #[schema(minimum = -10.0, maximum = 10.0)]
    pub moment_reference_height_m: f64,
    /// Where the numbers come from.
    pub source: String,
    /// `measured`, `representative` or `estimated` (`reference-data.md`).
    pub data_quality: DataQuality,
    /// Yaw angles of the table, strictly increasing from 0 to 90 or 180 degrees.
    #[schema(min_items = 2)]
    pub yaw_deg: Vec<f64>,
    #[schema(schema_with = c_s_schema)]
    pub c_s: Vec<f64>,
    #[schema(schema_with = c_l_schema)]
    pub c_l: Vec<f64>,
    #[schema(schema_with = c_m_schema)]
    pub c_m: Vec<f64>,
}

fn c_s_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::AERO_COEFFICIENT
        .numbers_schema("Side-force coefficient C_S at each yaw angle of `yaw_deg`.")
}

fn c_l_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::AERO_COEFFICIENT
        .numbers_schema("Lift coefficient C_L at each yaw angle of `yaw_deg`.")
}

fn c_m_schema() -> utoipa::openapi::Schema {
    crate::physics::plausible::AERO_COEFFICIENT
        .numbers_schema("Rolling-moment coefficient C_M (about the moment reference point) at each yaw angle of `yaw_deg`.")
}

impl CoefficientSet {
    /// Check the set as a whole; every problem is reported with its field.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        use crate::physics::plausible::{self as p};
        let mut errors = Vec::new();
        let mut within = |name: &str, range: &p::Plausible, v: f64| {
            if !range.contains(v) {
                errors.push(FieldError::new(format!("/{name}"), range.message()));
            }
        };
        within(
            "reference_length_m",
            &p::AERO_REFERENCE_LENGTH_M,
            self.reference_length_m,
        );
        within(
            "reference_height_m",
            &p::AERO_REFERENCE_HEIGHT_M,
            self.reference_height_m,
        );
        within(
            "reference_area_m2",
            &p::AERO_REFERENCE_AREA_M2,
            self.reference_area_m2,
        );
        within(
            "moment_reference_height_m",
            &p::AERO_MOMENT_REFERENCE_HEIGHT_M,
            self.moment_reference_height_m,
        );
        if let Some(h) = self.structure_height_m {
            within("structure_height_m", &p::AERO_STRUCTURE_HEIGHT_M, h);
        }
        if self.id.trim().is_empty() {
            errors.push(FieldError::new("/id", "must not be empty"));
        }
        self.validate_table(&mut errors);
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    fn validate_table(&self, errors: &mut Vec<FieldError>) {
        let n = self.yaw_deg.len();
        if n < 2 {
            errors.push(FieldError::new("/yaw_deg", "needs at least two angles"));
            return;
        }
        for (i, w) in self.yaw_deg.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                errors.push(FieldError::new(
                    format!("/yaw_deg/{}", i + 1),
                    "angles must be strictly increasing",
                ));
            }
        }
        if self.yaw_deg[0] != 0.0 {
            errors.push(FieldError::new(
                "/yaw_deg/0",
                "the table must start at 0 degrees",
            ));
        }
        let last = self.yaw_deg[n - 1];
        if last != 90.0 && last != 180.0 {
            errors.push(FieldError::new(
                format!("/yaw_deg/{}", n - 1),
                "the table must end at 90 (symmetric car ends) or 180 degrees",
            ));
        }
        for (name, column) in [("c_s", &self.c_s), ("c_l", &self.c_l), ("c_m", &self.c_m)] {
            if column.len() != n {
                errors.push(FieldError::new(
                    format!("/{name}"),
                    format!("must have {n} values, one per yaw angle"),
                ));
                continue;
            }
            let range = &crate::physics::plausible::AERO_COEFFICIENT;
            for (i, v) in column.iter().enumerate() {
                if !range.contains(*v) {
                    errors.push(FieldError::new(format!("/{name}/{i}"), range.message()));
                }
            }
        }
        // Odd coefficients vanish at 0 (and at 180) degrees by symmetry.
        for (name, column) in [("c_s", &self.c_s), ("c_m", &self.c_m)] {
            if column.len() == n && column[0] != 0.0 {
                errors.push(FieldError::new(
                    format!("/{name}/0"),
                    "must be 0 at 0 degrees (C(-ψ) = -C(ψ))",
                ));
            }
            if column.len() == n && last == 180.0 && column[n - 1] != 0.0 {
                errors.push(FieldError::new(
                    format!("/{name}/{}", n - 1),
                    "must be 0 at 180 degrees (C(-ψ) = -C(ψ))",
                ));
            }
        }
    }

    /// Coefficients at yaw angle `psi` (radians, any value), by linear
    /// interpolation and the symmetries of `physics.md` §4.
    pub fn at(&self, psi: f64) -> Coefficients {
        let mut deg = psi.to_degrees().rem_euclid(360.0);
        if deg > 180.0 {
            deg -= 360.0;
        }
        let sign = if deg < 0.0 { -1.0 } else { 1.0 };
        let mut a = deg.abs();
        let last = self.yaw_deg[self.yaw_deg.len() - 1];
        if last < 180.0 && a > last {
            a = 180.0 - a;
        }
        let (i, f) = self.bracket(a);
        let lerp = |c: &[f64]| c[i] + f * (c[i + 1] - c[i]);
        Coefficients {
            c_s: sign * lerp(&self.c_s),
            c_l: lerp(&self.c_l),
            c_m: sign * lerp(&self.c_m),
        }
    }

    /// Index of the table interval holding `a` degrees and the fraction within it.
    fn bracket(&self, a: f64) -> (usize, f64) {
        let y = &self.yaw_deg;
        let n = y.len();
        let i = match y.partition_point(|&v| v <= a) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        let f = ((a - y[i]) / (y[i + 1] - y[i])).clamp(0.0, 1.0);
        (i, f)
    }

    /// The same set with its rolling moment referred to another point on the
    /// track centreline, `z0` above rail top (`physics.md` §4):
    /// M(z₀) = M(z₁) − F_S·(z₀ − z₁), i.e. C_M' = C_M − C_S·(z₀ − z₁)/H.
    pub fn with_moment_reference(&self, z0: f64) -> CoefficientSet {
        let dz = (z0 - self.moment_reference_height_m) / self.reference_height_m;
        let mut out = self.clone();
        out.c_m = self
            .c_m
            .iter()
            .zip(&self.c_s)
            .map(|(m, s)| m - s * dz)
            .collect();
        out.moment_reference_height_m = z0;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> CoefficientSet {
        CoefficientSet {
            id: "t".into(),
            vehicle: "test".into(),
            structure: Structure::Flat,
            structure_height_m: None,
            reference_length_m: 20.0,
            reference_height_m: 3.65,
            reference_area_m2: 73.0,
            moment_reference_height_m: 0.0,
            source: "test".into(),
            data_quality: DataQuality::Representative,
            yaw_deg: vec![0.0, 45.0, 90.0],
            c_s: vec![0.0, 0.5, 0.6],
            c_l: vec![0.1, 0.2, 0.3],
            c_m: vec![0.0, 0.25, 0.3],
        }
    }

    #[test]
    fn interpolates_linearly_and_hits_nodes() {
        let s = sample();
        let c = s.at(45f64.to_radians());
        assert!((c.c_s - 0.5).abs() < 1e-12);
        let c = s.at(67.5f64.to_radians());
        assert!((c.c_s - 0.55).abs() < 1e-12);
        assert!((c.c_l - 0.25).abs() < 1e-12);
    }

    #[test]
    fn symmetries_of_physics_md_4() {
        let s = sample();
        for deg in [5.0, 30.0, 60.0, 89.0, 120.0, 170.0] {
            let p = s.at(f64::to_radians(deg));
            let m = s.at(f64::to_radians(-deg));
            assert!((p.c_s + m.c_s).abs() < 1e-12);
            assert!((p.c_m + m.c_m).abs() < 1e-12);
            assert!((p.c_l - m.c_l).abs() < 1e-12);
            // symmetric car ends: C(180 - ψ) = C(ψ)
            let r = s.at(f64::to_radians(180.0 - deg));
            assert!((r.c_s - p.c_s).abs() < 1e-12);
            assert!((r.c_l - p.c_l).abs() < 1e-12);
        }
    }

    #[test]
    fn moment_reference_conversion_round_trips() {
        let s = sample();
        let moved = s.with_moment_reference(1.2);
        // F_S·1.2 subtracted: C_M' = C_M − C_S·1.2/H
        let c = moved.at(90f64.to_radians());
        assert!((c.c_m - (0.3 - 0.6 * 1.2 / 3.65)).abs() < 1e-12);
        let back = moved.with_moment_reference(0.0);
        for (a, b) in back.c_m.iter().zip(&s.c_m) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn validation_names_the_field() {
        let mut s = sample();
        s.c_l.pop();
        s.reference_height_m = -1.0;
        let errs = s.validate().unwrap_err();
        let pointers: Vec<_> = errs.iter().map(|e| e.pointer.as_str()).collect();
        assert!(pointers.contains(&"/c_l"));
        assert!(pointers.contains(&"/reference_height_m"));
    }

    /// Every shipped set under `data/coefficients/` parses and validates, and
    /// its 90° values are those of `reference-data.md` §3.
    #[test]
    fn shipped_sets_are_valid() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/coefficients");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let set: CoefficientSet =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            set.validate().unwrap();
            assert_eq!(path.file_stem().unwrap().to_str().unwrap(), set.id);
            n += 1;
        }
        assert_eq!(n, 8);
        let flat: CoefficientSet = serde_json::from_str(include_str!(
            "../../data/coefficients/commuter-lead-car-flat.json"
        ))
        .unwrap();
        let c = flat.at(90f64.to_radians());
        assert_eq!((c.c_s, c.c_l, c.c_m), (0.62, 0.30, 0.34));
    }
}
