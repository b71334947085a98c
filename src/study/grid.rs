//! The study grid: the paper's seven vortex parameters (Table 1) as a
//! [`Point`], and a [`GridSpec`] — a base point with axes of values —
//! expanded into the Cartesian product of its axes.

use crate::physics::coefficients::FieldError;
use crate::physics::encounter::{DEFAULT_AIR_DENSITY, Encounter};
use crate::physics::vortex::VortexModel;
use serde::{Deserialize, Serialize};

/// Most points one grid may expand to.
pub const MAX_POINTS: usize = 100_000;

/// One encounter of the study: the paper's seven parameters (Table 1) and
/// the rotation sense. The passing distance is given in core radii, as the
/// paper gives it (Figure 11, Table 2: y = 0.5 R_c).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    pub model: VortexModel,
    /// R_c, m.
    pub core_radius_m: f64,
    /// V_max = max V_t + V_m, m/s.
    pub v_max_ms: f64,
    /// c_t = V_m / V_max.
    pub c_t: f64,
    /// V_v, km/h.
    pub train_speed_kmh: f64,
    /// ψ, degrees (`physics.md` §3).
    pub psi_deg: f64,
    /// y / R_c (`physics.md` §3: y > 0 with the vortex centre on the car's right).
    pub y_over_rc: f64,
    /// σ: +1 counter-clockwise seen from above (the paper's), −1 clockwise.
    #[serde(default = "counter_clockwise")]
    pub rotation: i32,
}

fn counter_clockwise() -> i32 {
    1
}

/// A point's exact bits: equal keys are the same encounter, exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PointKey([u64; 7], i32);

impl Point {
    /// The point's [`PointKey`].
    pub fn key(&self) -> PointKey {
        PointKey(
            [
                model_index(self.model) as u64,
                self.core_radius_m.to_bits(),
                self.v_max_ms.to_bits(),
                self.c_t.to_bits(),
                self.train_speed_kmh.to_bits(),
                self.psi_deg.to_bits(),
                self.y_over_rc.to_bits(),
            ],
            self.rotation,
        )
    }

    /// The seven parameters in words: `{model:?}, R_c … m, V_max … m/s,
    /// c_t …, V_v … km/h, ψ …°, y … R_c`; `ascii` writes ψ as `psi` and ° as
    /// ` deg`.
    pub fn describe(&self, ascii: bool) -> String {
        let (psi, deg) = if ascii { ("psi", " deg") } else { ("ψ", "°") };
        format!(
            "{:?}, R_c {} m, V_max {} m/s, c_t {}, V_v {} km/h, {psi} {}{deg}, y {} R_c",
            self.model,
            self.core_radius_m,
            self.v_max_ms,
            self.c_t,
            self.train_speed_kmh,
            self.psi_deg,
            self.y_over_rc
        )
    }
}

/// The paper's Table 1 basic values with R_c = 40 m (the middle of its
/// three basic core radii): Burgers–Rott, V_max = 30 m/s, c_t = 0.5,
/// V_v = 120 km/h, ψ = 90°, y = 0.
pub const BASIC: Point = Point {
    model: VortexModel::BurgersRott,
    core_radius_m: 40.0,
    v_max_ms: 30.0,
    c_t: 0.5,
    train_speed_kmh: 120.0,
    psi_deg: 90.0,
    y_over_rc: 0.0,
    rotation: 1,
};

/// The paper's Table 2 identified values: Burgers–Rott, R_c = 30 m,
/// V_max = 30 m/s, c_t = 0.4, V_v = 120 km/h, ψ = 70°, y = 0.5 R_c.
pub const TABLE2: Point = Point {
    model: VortexModel::BurgersRott,
    core_radius_m: 30.0,
    v_max_ms: 30.0,
    c_t: 0.4,
    train_speed_kmh: 120.0,
    psi_deg: 70.0,
    y_over_rc: 0.5,
    rotation: 1,
};

impl Default for Point {
    fn default() -> Self {
        BASIC
    }
}

impl Point {
    /// The encounter of the simulation: y = (y/R_c)·R_c, ρ = 1.225 kg/m³.
    pub fn encounter(&self) -> Encounter {
        Encounter {
            model: self.model,
            core_radius_m: self.core_radius_m,
            v_max_ms: self.v_max_ms,
            c_t: Some(self.c_t),
            v_m_ms: None,
            train_speed_kmh: self.train_speed_kmh,
            psi_deg: self.psi_deg,
            y_m: self.y_m(),
            rotation: self.rotation,
            air_density_kg_m3: DEFAULT_AIR_DENSITY,
        }
    }

    /// y, m.
    pub fn y_m(&self) -> f64 {
        self.y_over_rc * self.core_radius_m
    }

    /// V_m = c_t V_max, m/s.
    pub fn v_m_ms(&self) -> f64 {
        self.c_t * self.v_max_ms
    }

    /// The value of one parameter; the model as its index in [`VortexModel::ALL`].
    pub fn get(&self, parameter: Parameter) -> f64 {
        match parameter {
            Parameter::Model => model_index(self.model) as f64,
            Parameter::CoreRadiusM => self.core_radius_m,
            Parameter::VMaxMs => self.v_max_ms,
            Parameter::CT => self.c_t,
            Parameter::TrainSpeedKmh => self.train_speed_kmh,
            Parameter::PsiDeg => self.psi_deg,
            Parameter::YOverRc => self.y_over_rc,
        }
    }

    /// The same point with one parameter set to `value`.
    pub fn with(mut self, parameter: Parameter, value: Value) -> Result<Point, String> {
        match (parameter, value) {
            (Parameter::Model, Value::Model(m)) => self.model = m,
            (Parameter::Model, Value::Number(_)) => {
                return Err("the model takes a model name".into());
            }
            (_, Value::Model(_)) => return Err("a number is expected".into()),
            (p, Value::Number(x)) => *self.number_mut(p) = x,
        }
        Ok(self)
    }

    fn number_mut(&mut self, parameter: Parameter) -> &mut f64 {
        match parameter {
            Parameter::CoreRadiusM => &mut self.core_radius_m,
            Parameter::VMaxMs => &mut self.v_max_ms,
            Parameter::CT => &mut self.c_t,
            Parameter::TrainSpeedKmh => &mut self.train_speed_kmh,
            Parameter::PsiDeg => &mut self.psi_deg,
            Parameter::YOverRc => &mut self.y_over_rc,
            Parameter::Model => unreachable!("the model is not a number"),
        }
    }
}

/// Index of a model in [`VortexModel::ALL`].
pub fn model_index(model: VortexModel) -> usize {
    VortexModel::ALL
        .iter()
        .position(|&m| m == model)
        .expect("ALL lists every model")
}

/// One of the seven parameters of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    Model,
    CoreRadiusM,
    VMaxMs,
    #[serde(rename = "c_t")]
    CT,
    TrainSpeedKmh,
    PsiDeg,
    YOverRc,
}

impl Parameter {
    /// The six continuous parameters.
    pub const CONTINUOUS: [Parameter; 6] = [
        Parameter::CoreRadiusM,
        Parameter::VMaxMs,
        Parameter::CT,
        Parameter::TrainSpeedKmh,
        Parameter::PsiDeg,
        Parameter::YOverRc,
    ];

    /// Axis label with unit.
    pub fn label(self) -> &'static str {
        match self {
            Parameter::Model => "vortex model",
            Parameter::CoreRadiusM => "R_c [m]",
            Parameter::VMaxMs => "V_max [m/s]",
            Parameter::CT => "c_t = V_m / V_max [-]",
            Parameter::TrainSpeedKmh => "V_v [km/h]",
            Parameter::PsiDeg => "psi [deg]",
            Parameter::YOverRc => "y / R_c [-]",
        }
    }

    /// The paper's range of the parameter (Table 1): the model index 0–2,
    /// R_c 10–100 m, V_max 15–30 m/s, c_t 0–1, V_v 0–120 km/h, ψ −90–90°,
    /// y −R_c–R_c.
    pub fn paper_range(self) -> (f64, f64) {
        match self {
            Parameter::Model => (0.0, 2.0),
            Parameter::CoreRadiusM => (10.0, 100.0),
            Parameter::VMaxMs => (15.0, 30.0),
            Parameter::CT => (0.0, 1.0),
            Parameter::TrainSpeedKmh => (0.0, 120.0),
            Parameter::PsiDeg => (-90.0, 90.0),
            Parameter::YOverRc => (-1.0, 1.0),
        }
    }
}

/// A value of an axis: a number, or a model name for the model axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Number(f64),
    Model(VortexModel),
}

/// One axis of a grid: listed `values`, or `from`, `to` and `step`
/// (from + k·step, k = 0…n, the last exactly `to`; (to − from)/step must be
/// a whole number).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    pub parameter: Parameter,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
}

impl Axis {
    /// An axis of listed numbers.
    pub fn list(parameter: Parameter, values: &[f64]) -> Axis {
        Axis {
            parameter,
            values: Some(values.iter().map(|&v| Value::Number(v)).collect()),
            from: None,
            to: None,
            step: None,
        }
    }

    /// An axis from `from` to `to` in steps of `step`.
    pub fn range(parameter: Parameter, from: f64, to: f64, step: f64) -> Axis {
        Axis {
            parameter,
            values: None,
            from: Some(from),
            to: Some(to),
            step: Some(step),
        }
    }

    /// The axis's values, in order.
    pub fn expand(&self) -> Result<Vec<Value>, String> {
        match (&self.values, self.from, self.to, self.step) {
            (Some(v), None, None, None) if !v.is_empty() => Ok(v.clone()),
            (Some(_), None, None, None) => Err("`values` is empty".into()),
            (None, Some(from), Some(to), Some(step)) => Ok(range(from, to, step)?
                .into_iter()
                .map(Value::Number)
                .collect()),
            _ => Err("give either `values` or all of `from`, `to` and `step`".into()),
        }
    }
}

/// from + k·step for k = 0…n with n = (to − from)/step a whole number (to
/// 1e-9 relative), each rounded to 1e-9; the last value is exactly `to`.
pub fn range(from: f64, to: f64, step: f64) -> Result<Vec<f64>, String> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Err("needs finite from <= to and step > 0".into());
    }
    let n = (to - from) / step;
    let whole = n.round();
    if (n - whole).abs() > 1e-9 * whole.max(1.0) {
        return Err(format!("(to - from) / step = {n} is not a whole number"));
    }
    if whole >= MAX_POINTS as f64 {
        return Err(format!("more than {MAX_POINTS} values"));
    }
    let n = whole as usize;
    Ok((0..=n)
        .map(|k| {
            if k == n {
                to
            } else {
                decimal(from + k as f64 * step)
            }
        })
        .collect())
}

/// `v` rounded to 1e-9: a grid value written in decimal (0.3, not
/// 0.30000000000000004 = 3 × 0.1).
fn decimal(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// A user-defined grid (`study sweep --spec`): every combination of the
/// axes' values, the other parameters from `base`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Name of the output CSV (`NAME.csv`) and the plot.
    pub name: String,
    /// The fixed parameters [default: the paper's basic values, R_c = 40 m].
    #[serde(default)]
    pub base: Point,
    /// Axes; the first varies slowest.
    pub axes: Vec<Axis>,
}

impl GridSpec {
    /// The points of the grid, first axis outermost (row-major), each
    /// checked as an encounter. Every problem is returned with its JSON pointer.
    pub fn points(&self) -> Result<Vec<Point>, Vec<FieldError>> {
        let mut errors = Vec::new();
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            errors.push(FieldError::new(
                "/name",
                "must be non-empty letters, digits, `-` or `_`",
            ));
        }
        let mut levels = Vec::new();
        for (i, axis) in self.axes.iter().enumerate() {
            match axis.expand() {
                Ok(v) => levels.push((axis.parameter, v)),
                Err(e) => errors.push(FieldError::new(format!("/axes/{i}"), e)),
            }
        }
        let count = levels
            .iter()
            .try_fold(1_usize, |n, (_, v)| n.checked_mul(v.len()));
        if count.is_none_or(|n| n > MAX_POINTS) {
            errors.push(FieldError::new(
                "/axes",
                format!("more than {MAX_POINTS} points"),
            ));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let points = cartesian(self.base, &levels)
            .map_err(|(axis, e)| vec![FieldError::new(format!("/axes/{axis}/values"), e)])?;
        for (i, p) in points.iter().enumerate() {
            if let Err(e) = p.encounter().validate() {
                errors.extend(e.into_iter().map(|f| f.under(&format!("/points/{i}"))));
            }
        }
        if errors.is_empty() {
            Ok(points)
        } else {
            Err(errors)
        }
    }
}

/// Every combination of `levels` applied to `base`, the first level
/// outermost; an error names the axis whose value does not fit its parameter.
pub fn cartesian(
    base: Point,
    levels: &[(Parameter, Vec<Value>)],
) -> Result<Vec<Point>, (usize, String)> {
    let mut points = vec![base];
    for (axis, (parameter, values)) in levels.iter().enumerate() {
        let mut next = Vec::with_capacity(points.len() * values.len());
        for p in &points {
            for &v in values {
                next.push(p.with(*parameter, v).map_err(|e| (axis, e))?);
            }
        }
        points = next;
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The words of `report.md` (Table 2's finding) and of `study
    /// worst-case`'s summary.
    #[test]
    fn a_point_in_words() {
        assert_eq!(
            BASIC.describe(false),
            "BurgersRott, R_c 40 m, V_max 30 m/s, c_t 0.5, V_v 120 km/h, ψ 90°, y 0 R_c"
        );
        assert_eq!(
            TABLE2.describe(true),
            "BurgersRott, R_c 30 m, V_max 30 m/s, c_t 0.4, V_v 120 km/h, psi 70 deg, y 0.5 R_c"
        );
        assert_ne!(BASIC.key(), TABLE2.key());
        assert_eq!(BASIC.key(), Point { ..BASIC }.key());
    }

    /// 0, 0.1, …, 1 is eleven values, the last exactly 1 (not 0.1·10 rounded).
    #[test]
    fn range_ends_exactly_and_counts_whole_steps() {
        let v = range(0.0, 1.0, 0.1).unwrap();
        assert_eq!(v.len(), 11);
        assert_eq!(v[0], 0.0);
        assert_eq!(v[10], 1.0);
        assert_eq!(v[3], 0.3); // 3 × 0.1 = 0.30000000000000004, rounded to 1e-9
        assert_eq!(v[7], 0.7);
        assert_eq!(range(-90.0, 90.0, 5.0).unwrap().len(), 37);
        assert_eq!(range(5.0, 5.0, 1.0).unwrap(), vec![5.0]);
        assert!(range(0.0, 1.0, 0.3).is_err());
        assert!(range(1.0, 0.0, 0.1).is_err());
        assert!(range(0.0, 1.0, 0.0).is_err());
    }

    /// The first axis varies slowest; the other parameters keep the base values.
    #[test]
    fn grid_is_row_major_over_the_base() {
        let spec = GridSpec {
            name: "g".into(),
            base: TABLE2,
            axes: vec![
                Axis {
                    parameter: Parameter::Model,
                    values: Some(vec![
                        Value::Model(VortexModel::Rankine),
                        Value::Model(VortexModel::Sullivan),
                    ]),
                    from: None,
                    to: None,
                    step: None,
                },
                Axis::range(Parameter::PsiDeg, 0.0, 90.0, 45.0),
            ],
        };
        let p = spec.points().unwrap();
        let got: Vec<(VortexModel, f64)> = p.iter().map(|p| (p.model, p.psi_deg)).collect();
        use VortexModel::*;
        assert_eq!(
            got,
            [
                (Rankine, 0.0),
                (Rankine, 45.0),
                (Rankine, 90.0),
                (Sullivan, 0.0),
                (Sullivan, 45.0),
                (Sullivan, 90.0)
            ]
        );
        assert!(
            p.iter()
                .all(|q| q.core_radius_m == 30.0 && q.y_over_rc == 0.5)
        );
    }

    /// The JSON form: listed values, ranges, model names; defaults to the basic point.
    #[test]
    fn spec_parses_from_json() {
        let spec: GridSpec = serde_json::from_str(
            r#"{"name": "psi", "axes": [
                {"parameter": "c_t", "values": [0.2, 0.4]},
                {"parameter": "y_over_rc", "from": -1, "to": 1, "step": 1}]}"#,
        )
        .unwrap();
        let p = spec.points().unwrap();
        assert_eq!(p.len(), 6);
        assert_eq!(p[5].c_t, 0.4);
        assert_eq!(p[5].y_over_rc, 1.0);
        assert_eq!(p[5].core_radius_m, BASIC.core_radius_m);
        assert_eq!(p[0].encounter().y_m, -40.0);
    }

    /// Every bad axis and every invalid encounter is reported by pointer.
    #[test]
    fn bad_specs_name_their_fields() {
        let spec = GridSpec {
            name: "bad name".into(),
            base: BASIC,
            axes: vec![
                Axis::range(Parameter::CT, 0.0, 1.0, 0.3),
                Axis {
                    parameter: Parameter::PsiDeg,
                    values: Some(vec![]),
                    from: None,
                    to: None,
                    step: None,
                },
            ],
        };
        let e = spec.points().unwrap_err();
        let ptrs: Vec<&str> = e.iter().map(|f| f.pointer.as_str()).collect();
        assert_eq!(ptrs, ["/name", "/axes/0", "/axes/1"]);

        let spec = GridSpec {
            name: "ct".into(),
            base: BASIC,
            axes: vec![Axis::list(Parameter::CT, &[0.5, 1.5])],
        };
        let e = spec.points().unwrap_err();
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].pointer, "/points/1/c_t");

        let spec = GridSpec {
            name: "m".into(),
            base: BASIC,
            axes: vec![Axis::list(Parameter::Model, &[1.0])],
        };
        assert_eq!(spec.points().unwrap_err()[0].pointer, "/axes/0/values");
    }
}
