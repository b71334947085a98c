//! The plausible range of every numeric input parameter: one table, which
//! the validation of rolling stock (`physics::rolling_stock`), sections
//! (`ops::line`) and vortex tracks (`ops::track`) cites, and which
//! `docs/input-ranges.md` lists (a test keeps that page equal to
//! [`markdown_table`]). A value outside its range is a 422 naming the field:
//! it is an input error (a unit slip, an exponent), never a vehicle, a line
//! or a vortex. The bounds are wide on purpose (they admit every real case
//! the rationale names, with margin) and each says where it comes from.

/// A closed range [min, max] of finite values, in the field's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausible {
    /// The JSON field (as the API names it).
    pub field: &'static str,
    pub min: f64,
    pub max: f64,
    /// Where the bounds come from.
    pub rationale: &'static str,
}

impl Plausible {
    /// Whether `v` is finite and within the range.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (self.min..=self.max).contains(&v)
    }

    /// The message of a value outside the range.
    pub fn message(&self) -> String {
        format!(
            "must be a finite number in [{}, {}] (plausible range: {})",
            self.min, self.max, self.rationale
        )
    }
}

impl Plausible {
    /// This range as the JSON Schema of an array of numbers each in it, for
    /// the OpenAPI document: the contract states the very bounds the server
    /// checks.
    pub fn numbers_schema(&self, description: &str) -> utoipa::openapi::Schema {
        schema_literal(serde_json::json!({
            "type": "array", "description": description,
            "items": {"type": "number", "minimum": self.min, "maximum": self.max},
        }))
    }

    /// Three principal moments of inertia (`xx_kg_m2`, `yy_kg_m2`,
    /// `zz_kg_m2`), each in this range (the triangle inequality between
    /// them is a rule JSON Schema cannot state).
    pub fn inertia_schema(&self, description: &str) -> utoipa::openapi::Schema {
        let moment =
            serde_json::json!({"type": "number", "minimum": self.min, "maximum": self.max});
        schema_literal(serde_json::json!({
            "type": "object", "description": description, "additionalProperties": false,
            "required": ["xx_kg_m2", "yy_kg_m2", "zz_kg_m2"],
            "properties": {"xx_kg_m2": moment, "yy_kg_m2": moment, "zz_kg_m2": moment},
        }))
    }
}

/// A JSON Schema literal as a utoipa schema, for the `schema_with` functions
/// that state what a derive cannot (bounds from a [`Plausible`], enums,
/// tuples).
pub fn schema_literal(value: serde_json::Value) -> utoipa::openapi::Schema {
    serde_json::from_value(value).expect("a valid schema literal")
}

macro_rules! ranges {
    ($($name:ident: $field:literal in [$min:expr, $max:expr], $why:literal;)*) => {
        $(
            #[doc = concat!("`", $field, "`: ", $why)]
            pub const $name: Plausible = Plausible { field: $field, min: $min, max: $max, rationale: $why };
        )*
        /// Every range, in the order of `docs/input-ranges.md`.
        pub const ALL: &[Plausible] = &[$($name),*];
    };
}

ranges! {
    // Rolling stock (reference-data.md §1, physics.md §7, vehicle-model.md).
    BODY_MASS_KG: "body_mass_kg" in [1.0e3, 1.0e5], "reference vehicles 18 t (commuter) and 30 t (Shinkansen); 25 t axle load × 4 axles bounds any car at 100 t";
    BOGIE_MASS_KG: "bogie_mass_kg" in [3.0e2, 2.0e4], "reference 5.5 t; a locomotive bogie is under 20 t";
    WHEELSET_MASS_KG: "wheelset_mass_kg" in [1.0e2, 5.0e3], "reference 1.4 t; a powered wheelset is under 5 t";
    BODY_CG_HEIGHT_M: "body_cg_height_m" in [0.3, 4.0], "reference 1.55 m; loading gauges stop at about 4.5 m";
    BOGIE_CG_HEIGHT_M: "bogie_cg_height_m" in [0.1, 1.5], "reference 0.5 m, about the axle height";
    CONTACT_HALF_DISTANCE_M: "contact_half_distance_m" in [0.3, 0.9], "half of gauge + ~70 mm: 0.33 m (600 mm gauge) to 0.87 m (1676 mm); reference 0.56 m (1067 mm) and 0.75 m (1435 mm)";
    GAUGE_MM: "gauge_mm" in [300.0, 1800.0], "track gauge of a vehicle or a section: 381 mm (minimum-gauge railways) to 1676 mm (Indian broad gauge), with margin";
    WHEEL_RADIUS_M: "wheel_radius_m" in [0.2, 0.7], "reference 0.43 m; wheels are 0.4–1.25 m in diameter";
    BOGIE_CENTRE_DISTANCE_M: "bogie_centre_distance_m" in [2.0, 35.0], "reference 13.8 m and 17.5 m on 20–25 m bodies";
    WHEELBASE_M: "wheelbase_m" in [1.0, 4.5], "reference 2.1 m and 2.5 m";
    BODY_LENGTH_M: "body_length_m" in [3.0, 40.0], "reference 20 m and 25 m; the longest cars are under 30 m";
    BODY_WIDTH_M: "body_width_m" in [1.5, 4.0], "reference 2.95 m and 3.38 m; loading gauges stop near 3.5 m";
    BODY_HEIGHT_M: "body_height_m" in [1.5, 5.0], "reference 3.65 m; loading gauges stop near 4.8 m (bilevel)";
    MAX_SPEED_KMH: "max_speed_kmh" in [10.0, 400.0], "reference 120 and 320 km/h; no line is faster than the 400 km/h of line_speed_kmh";
    SPRING_COUNT: "count" in [1.0, 64.0], "springs per car: reference 4 air springs and 8 axle boxes";
    SECONDARY_STIFFNESS_N_PER_M: "secondary/*_stiffness_n_per_m" in [1.0e3, 1.0e8], "air spring, reference 0.18–0.35 MN/m per spring";
    PRIMARY_STIFFNESS_N_PER_M: "primary/*_stiffness_n_per_m" in [1.0e4, 1.0e9], "axle-box spring, reference 0.8–3 MN/m per spring";
    STOPPER_STIFFNESS_N_PER_M: "secondary/stopper_stiffness_n_per_m" in [1.0e4, 1.0e10], "bump stop, reference 5 MN/m";
    HALF_SPACING_M: "*/half_spacing_m" in [0.2, 1.5], "half the lateral spring spacing, reference 0.95–1.0 m; within half the body width";
    SPRING_HEIGHT_M: "*/height_m" in [0.0, 2.5], "spring height above rail top, reference 0.43–0.95 m";
    STOPPER_CLEARANCE_M: "secondary/stopper_clearance_m" in [0.0, 0.2], "lateral bump-stop clearance, reference 25 mm";
    ALPHA0: "vibration/alpha0" in [0.0, 0.5], "body lateral vibration acceleration at standstill, in g (reference 0)";
    ALPHA1_PER_KMH: "vibration/alpha1_per_kmh" in [0.0, 0.01], "reference 0.0005 /(km/h): 0.16 g at 320 km/h; 0.01 would be 3 g";
    // The 42-DOF model's `dynamics` of a rolling stock (vehicle-model.md §1, §3).
    BODY_INERTIA_KG_M2: "dynamics/body_inertia/*_kg_m2" in [1.0e3, 1.0e8], "reference 3.0e4 / 7.5e5 / 7.5e5 (vehicle-model.md §3), Manchester benchmark vehicle 5.68e4 / 1.97e6 / 1.97e6; a 100 t, 40 m body has I_zz ≈ m L²/12 ≈ 1.3e7; the three must satisfy the triangle inequality";
    FRAME_INERTIA_KG_M2: "dynamics/frame_inertia/*_kg_m2" in [10.0, 1.0e5], "reference 1800 / 1600 / 3000; a 20 t, 4 m locomotive bogie frame has I_zz ≈ m L²/12 ≈ 2.7e4; triangle inequality as above";
    WHEELSET_INERTIA_KG_M2: "dynamics/wheelset_inertia/*_kg_m2" in [1.0, 1.0e4], "reference 700 / 100 / 700; a 5 t wheelset over 2.2 m has I_xx ≈ m L²/12 ≈ 2e3; triangle inequality as above";
    PRIMARY_LONGITUDINAL_STIFFNESS_N_PER_M: "dynamics/primary_longitudinal_stiffness_n_per_m" in [1.0e4, 1.0e9], "axle-box k_x, reference 10 MN/m per box; Manchester benchmark 31.4 MN/m";
    SECONDARY_LONGITUDINAL_STIFFNESS_N_PER_M: "dynamics/secondary_longitudinal_stiffness_n_per_m" in [1.0e3, 1.0e8], "air spring k_x, reference 0.18 MN/m per spring; Manchester benchmark 0.16 MN/m";
    DAMPING_N_S_PER_M: "dynamics/*_damping_n_s_per_m" in [0.0, 1.0e6], "suspension dampers, reference 10–20 kN·s/m per element; the stiffest railway dampers (yaw dampers) are a few hundred kN·s/m";
    ANTI_ROLL_STIFFNESS_N_M_PER_RAD: "dynamics/anti_roll_stiffness_n_m_per_rad" in [0.0, 1.0e8], "reference none (0); anti-roll bars are of the order of 1–5 MN·m/rad per bogie [M]";
    CONTACT_NORMAL_STIFFNESS_N_PER_M: "dynamics/contact/normal_stiffness_n_per_m" in [1.0e7, 1.0e11], "linearised Hertz k_H, reference 1.0e9 N/m (vehicle-model.md §1); two orders of magnitude either way";
    CONTACT_NORMAL_DAMPING_N_S_PER_M: "dynamics/contact/normal_damping_n_s_per_m" in [0.0, 1.0e7], "c_H, reference 1e5 N·s/m";
    FRICTION: "dynamics/contact/friction" in [0.01, 1.0], "μ, reference 0.3; leaf-covered rail about 0.05, dry sanded rail about 0.5; steel on steel stays below 1";
    CREEP_N: "dynamics/contact/*_creep_n" in [1.0e5, 1.0e8], "Kalker f₁₁ / f₂₂ per wheel at the static load, reference 7 / 6 MN; they grow with P^(2/3) and stay near 10 MN at 25 t axle load";
    TANGENTIAL_STIFFNESS_N_PER_M: "dynamics/contact/tangential_stiffness_n_per_m" in [0.0, 1.0e9], "friction-limited spring below the regularisation speed, reference 5 MN/m";
    REGULARISATION_SPEED_M_PER_S: "dynamics/contact/regularisation_speed_m_per_s" in [0.01, 10.0], "reference 2 m/s (vehicle-model.md §1: about 2 m/s)";
    CONICITY: "dynamics/contact/conicity" in [0.0, 0.5], "λ, reference 1/40 (new narrow-gauge tread); worn profiles reach equivalent conicities of 0.3–0.4";
    FLANGEWAY_CLEARANCE_M: "dynamics/contact/flangeway_clearance_m" in [0.001, 0.03], "reference ±7 mm (vehicle-model.md §1); wheelset play in track is 5–15 mm";
    FLANGE_STIFFNESS_N_PER_M: "dynamics/contact/flange_stiffness_n_per_m" in [1.0e5, 1.0e10], "reference 5e7 N/m (vehicle-model.md §1)";
    // Aerodynamic coefficient sets (reference-data.md §3, physics.md §4).
    AERO_REFERENCE_LENGTH_M: "aerodynamics/*/reference_length_m" in [1.0, 50.0], "the body's length, reference 20 m and 25 m; as body_length_m, with margin";
    AERO_REFERENCE_HEIGHT_M: "aerodynamics/*/reference_height_m" in [0.5, 6.0], "the body's height, reference 3.65 m; as body_height_m, with margin";
    AERO_REFERENCE_AREA_M2: "aerodynamics/*/reference_area_m2" in [0.5, 300.0], "L × H, reference 73 m² and 91 m²; 50 m × 6 m bounds it";
    AERO_MOMENT_REFERENCE_HEIGHT_M: "aerodynamics/*/moment_reference_height_m" in [-10.0, 10.0], "reference 0 (the rail level); a reference point 10 m from the rail is a unit slip";
    AERO_STRUCTURE_HEIGHT_M: "aerodynamics/*/structure_height_m" in [0.0, 400.0], "as structure/height_m: the highest railway bridge (Chenab, 2022) is 359 m above the river";
    AERO_COEFFICIENT: "aerodynamics/*/c_s, c_l, c_m" in [-5.0, 5.0], "reference peaks C_S 1.14, C_L 0.38, C_M 0.63 (lead car on a bridge, reference-data.md §3); published railway-vehicle sets stay below about 2.5 [M]";
    // Lines and sections (operations.md §1, reference-data.md §4).
    KM: "km_start, km_end" in [0.0, 10000.0], "chainage; the Trans-Siberian, the longest line, is 9289 km";
    LINE_SPEED_KMH: "line_speed_kmh" in [1.0, 400.0], "the fastest commercial operation is 350 km/h";
    CURVE_RADIUS_M: "radius_m (|R|)" in [50.0, 1.0e5], "tighter than 50 m is no main-line track; beyond 100 km a curve is straight track (omit the piece)";
    CANT_M: "cant_m" in [0.0, 0.25], "Japanese practice: at most 0.105 m on 1067 mm gauge, 0.2 m on 1435 mm; 0.25 m with margin";
    STRUCTURE_HEIGHT_M: "structure/height_m" in [0.0, 400.0], "the highest railway bridge (Chenab, 2022) is 359 m above the river";
    // Vortex tracks (operations.md §1, §5).
    V_MAX_MS: "v_max_ms, v_max_upper_ms" in [1.0, 150.0], "the highest radar-measured tornado wind is 135 ± 20 m/s (Bridge Creek–Moore, 3 May 1999, Doppler on Wheels)";
    MOTION_SPEED_MS: "motion/speed_ms" in [0.0, 60.0], "tornadoes translate at up to ~30 m/s (Tri-State 1925 averaged 26–33 m/s); 60 m/s with margin";
    CORE_RADIUS_M: "core_radius_m" in [1.0, 5000.0], "the widest tornado measured (El Reno 2013) was 4.2 km across";
}

/// The table of `docs/input-ranges.md`.
pub fn markdown_table() -> String {
    let mut out = String::from("| field | min | max | rationale |\n| --- | --- | --- | --- |\n");
    for r in ALL {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            r.field, r.min, r.max, r.rationale
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `docs/input-ranges.md` lists exactly this table (regenerate it with
    /// `UPDATE_DOCS=1 cargo test --lib physics::plausible`).
    #[test]
    fn the_docs_list_this_table() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/input-ranges.md");
        let doc = std::fs::read_to_string(&path).unwrap_or_default();
        let table = markdown_table();
        if std::env::var_os("UPDATE_DOCS").is_some() && !doc.contains(&table) {
            let head = doc
                .split("| field |")
                .next()
                .unwrap_or_default()
                .to_string();
            std::fs::write(&path, format!("{head}{table}")).unwrap();
            return;
        }
        assert!(doc.contains(&table), "docs/input-ranges.md is not current");
    }

    #[test]
    fn bounds_are_closed_and_finite() {
        for r in ALL {
            assert!(
                r.min.is_finite() && r.max.is_finite() && r.min < r.max,
                "{r:?}"
            );
            assert!(r.contains(r.min) && r.contains(r.max) && !r.contains(f64::NAN));
            assert!(!r.contains(1e308), "{}", r.field);
        }
    }
}
