//! The paper's parameter study (§3–4, Figures 5–12, Table 2) as grids of
//! points: one parameter varied at a time from the Table 1 basic values,
//! with a curve for each of the three basic core radii where the paper
//! varies another parameter; Table 2; and the Figure 12 comparison over
//! the running speed at the Table 2 conditions.
//!
//! Resolution: chosen to locate each peak the paper names (ψ ≈ 60°, 0°
//! on a 10° grid; y ≈ 0.6 R_c on a 0.2 R_c grid; c_t ≈ 0.6 on 0.1; R_c
//! 20–30 m on 2.5 m) and keep `study paper` near two minutes on two cores
//! (`BENCHMARKS.md`).

use crate::physics::vortex::VortexModel;
use crate::study::grid::{BASIC, Parameter, Point, TABLE2, range};

/// The paper's three basic core radii (Table 1), m.
pub const BASIC_CORE_RADII: [f64; 3] = [20.0, 40.0, 80.0];

/// What a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// D_max and DAF against the varied parameter (Figures 5–11).
    OneAtATime,
    /// The Table 2 encounter alone.
    Table2,
    /// D_max, D_S and D_HBN against V_v at the Table 2 conditions (Figure 12).
    Comparison,
}

/// One curve of a figure: its label and points in order of the varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub label: String,
    pub points: Vec<Point>,
}

/// A figure of the paper as points to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem: `fig05` … `fig12`, `table2`.
    pub id: &'static str,
    pub title: &'static str,
    pub kind: Kind,
    pub varied: Parameter,
    pub curves: Vec<Curve>,
}

impl Figure {
    /// Every point, curve after curve (the CSV's row order).
    pub fn points(&self) -> Vec<Point> {
        self.curves.iter().flat_map(|c| c.points.clone()).collect()
    }
}

fn values(from: f64, to: f64, step: f64) -> Vec<f64> {
    range(from, to, step).expect("the paper's grids are whole steps")
}

/// One curve per basic core radius, `parameter` through `xs`, the rest basic.
fn per_core_radius(parameter: Parameter, xs: &[f64]) -> Vec<Curve> {
    BASIC_CORE_RADII
        .iter()
        .map(|&rc| Curve {
            label: format!("R_c = {rc} m"),
            points: xs
                .iter()
                .map(|&x| {
                    let base = Point {
                        core_radius_m: rc,
                        ..BASIC
                    };
                    base.with(parameter, crate::study::grid::Value::Number(x))
                        .expect("a numeric parameter")
                })
                .collect(),
        })
        .collect()
}

fn one_at_a_time(
    id: &'static str,
    title: &'static str,
    parameter: Parameter,
    curves: Vec<Curve>,
) -> Figure {
    Figure {
        id,
        title,
        kind: Kind::OneAtATime,
        varied: parameter,
        curves,
    }
}

/// Figures 5–12 and Table 2 in the paper's order.
pub fn figures() -> Vec<Figure> {
    let models = BASIC_CORE_RADII
        .iter()
        .map(|&rc| Curve {
            label: format!("R_c = {rc} m"),
            points: VortexModel::ALL
                .iter()
                .map(|&model| Point {
                    model,
                    core_radius_m: rc,
                    ..BASIC
                })
                .collect(),
        })
        .collect();
    let core_radii: Vec<f64> = values(10.0, 40.0, 2.5)
        .into_iter()
        .chain(values(45.0, 100.0, 5.0))
        .collect();
    let fig6 = vec![Curve {
        label: "basic values".into(),
        points: core_radii
            .iter()
            .map(|&rc| Point {
                core_radius_m: rc,
                ..BASIC
            })
            .collect(),
    }];
    let fig12 = vec![Curve {
        label: "Table 2 conditions".into(),
        points: values(0.0, 120.0, 10.0)
            .iter()
            .map(|&v| Point {
                train_speed_kmh: v,
                ..TABLE2
            })
            .collect(),
    }];
    vec![
        one_at_a_time("fig05", "Figure 5: vortex model", Parameter::Model, models),
        one_at_a_time(
            "fig06",
            "Figure 6: core radius R_c",
            Parameter::CoreRadiusM,
            fig6,
        ),
        one_at_a_time(
            "fig07",
            "Figure 7: maximum wind speed V_max",
            Parameter::VMaxMs,
            per_core_radius(Parameter::VMaxMs, &values(15.0, 30.0, 2.5)),
        ),
        one_at_a_time(
            "fig08",
            "Figure 8: vortex travel speed c_t = V_m / V_max",
            Parameter::CT,
            per_core_radius(Parameter::CT, &values(0.0, 1.0, 0.1)),
        ),
        one_at_a_time(
            "fig09",
            "Figure 9: running speed V_v",
            Parameter::TrainSpeedKmh,
            per_core_radius(Parameter::TrainSpeedKmh, &values(0.0, 120.0, 20.0)),
        ),
        one_at_a_time(
            "fig10",
            "Figure 10: relative angle psi",
            Parameter::PsiDeg,
            per_core_radius(Parameter::PsiDeg, &values(-90.0, 90.0, 10.0)),
        ),
        one_at_a_time(
            "fig11",
            "Figure 11: passing distance y / R_c",
            Parameter::YOverRc,
            per_core_radius(Parameter::YOverRc, &values(-1.0, 1.0, 0.2)),
        ),
        Figure {
            id: "table2",
            title: "Table 2: identified values",
            kind: Kind::Table2,
            varied: Parameter::TrainSpeedKmh,
            curves: vec![Curve {
                label: "Table 2".into(),
                points: vec![TABLE2],
            }],
        },
        Figure {
            id: "fig12",
            title: "Figure 12: D_max, D_S and D_HBN at the Table 2 conditions",
            kind: Kind::Comparison,
            varied: Parameter::TrainSpeedKmh,
            curves: fig12,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each figure varies only its parameter from the basic values (Table 1),
    /// within the paper's range, with a curve per basic R_c where the paper
    /// has them.
    #[test]
    fn figures_vary_one_parameter_from_the_basic_values() {
        for f in figures() {
            for c in &f.curves {
                for p in &c.points {
                    let (lo, hi) = f.varied.paper_range();
                    let x = p.get(f.varied);
                    assert!((lo..=hi).contains(&x), "{} {x}", f.id);
                    let base = if f.kind == Kind::OneAtATime {
                        Point {
                            core_radius_m: p.core_radius_m,
                            ..BASIC
                        }
                    } else {
                        TABLE2
                    };
                    let expected = base
                        .with(
                            f.varied,
                            if f.varied == Parameter::Model {
                                crate::study::grid::Value::Model(p.model)
                            } else {
                                crate::study::grid::Value::Number(x)
                            },
                        )
                        .unwrap();
                    assert_eq!(*p, expected, "{}", f.id);
                }
            }
        }
        let f = figures();
        let ids: Vec<&str> = f.iter().map(|f| f.id).collect();
        assert_eq!(
            ids,
            [
                "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "table2", "fig12"
            ]
        );
        assert_eq!(f[5].curves.len(), 3);
        assert_eq!(f[5].curves[2].points[0].core_radius_m, 80.0);
        assert_eq!(f[1].points().len(), 25);
    }
}
