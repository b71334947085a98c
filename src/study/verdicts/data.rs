//! The study's rows as the checks read them: by figure, by curve, each
//! curve with the parameter it varies.

use crate::study::grid::Parameter;
use crate::study::row::{Quantity, Row};

/// One curve's rows with the varied parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveData {
    pub label: String,
    pub varied: Parameter,
    pub rows: Vec<Row>,
}

impl CurveData {
    /// (x, value) of the rows that have the quantity, in row order.
    pub fn series(&self, q: Quantity) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter_map(|r| r.get(q).map(|v| (r.point().get(self.varied), v)))
            .collect()
    }
}

/// A figure's curves.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureData {
    pub id: String,
    pub curves: Vec<CurveData>,
}

impl FigureData {
    /// Every row of the figure, curve by curve.
    pub fn rows(&self) -> impl Iterator<Item = &Row> {
        self.curves.iter().flat_map(|c| c.rows.iter())
    }
}

/// The study's data by figure id; a missing figure gives no checks.
pub struct StudyData<'a> {
    pub figures: &'a [FigureData],
}

impl StudyData<'_> {
    /// The figure `id`, if the study has it.
    pub fn figure(&self, id: &str) -> Option<&FigureData> {
        self.figures.iter().find(|f| f.id == id)
    }

    /// The curves of figure `id`; none for a missing figure.
    pub fn curves(&self, id: &str) -> &[CurveData] {
        self.figure(id).map_or(&[], |f| f.curves.as_slice())
    }
}

/// The vortex models by their index on a model curve
/// ([`model_index`](crate::study::grid::model_index)).
pub const MODEL_NAMES: [&str; 3] = ["Rankine", "Burgers–Rott", "Sullivan"];
