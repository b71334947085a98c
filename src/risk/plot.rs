//! The report's figures as SVG text (plotters' SVG backend, as
//! `import::osm::plot` and the study do): the annual overturning probability
//! along the line, without and with the rule; and the line's residual
//! probability against the radar's detection probability, one curve per
//! lead time.

use crate::risk::tally::RiskResult;
use plotters::prelude::*;

/// One point of a sweep: detection probability, lead time s, the line's
/// annual overturning probability with the rule, and without.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    pub detection_probability: f64,
    pub lead_time_s: f64,
    pub with_rule: f64,
    pub without_rule: f64,
    pub stop_train_minutes_per_year: f64,
}

type PlotResult = Result<String, String>;
/// A named, coloured polyline of the figure.
type Series = (&'static str, RGBColor, Vec<(f64, f64)>);

/// Annual probability per section along the line (km), both cases.
pub fn along_line(result: &RiskResult, title: &str) -> PlotResult {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let km_max = result.sections.iter().map(|s| s.km_end).fold(0.0, f64::max);
        let p_max = result
            .sections
            .iter()
            .map(|s| s.overturn.ci95_high)
            .fold(0.0, f64::max)
            .max(1e-12)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..km_max, 0.0..p_max)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("km along the line")
            .y_desc("annual P(train overturned)")
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = |f: &dyn Fn(&crate::risk::tally::SectionRisk) -> f64| -> Vec<(f64, f64)> {
            result
                .sections
                .iter()
                .flat_map(|s| [(s.km_start, f(s)), (s.km_end, f(s))])
                .collect()
        };
        let series: [Series; 4] = [
            (
                "without the rule",
                RGBColor(214, 39, 40),
                steps(&|s| s.overturn.probability),
            ),
            (
                "95 % upper bound",
                RGBColor(240, 160, 160),
                steps(&|s| s.overturn.ci95_high),
            ),
            (
                "with the rule",
                RGBColor(31, 119, 180),
                steps(&|s| s.overturn_with_rule.probability),
            ),
            (
                "95 % upper bound, rule",
                RGBColor(150, 190, 230),
                steps(&|s| s.overturn_with_rule.ci95_high),
            ),
        ];
        for (name, colour, points) in series {
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The line's residual annual probability against detection probability,
/// one curve per lead time, and the no-rule level.
pub fn against_detection(points: &[SweepPoint], title: &str) -> PlotResult {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let y_max = points
            .iter()
            .map(|p| p.without_rule.max(p.with_rule))
            .fold(0.0, f64::max)
            .max(1e-12)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..1.0, 0.0..y_max)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("radar detection probability")
            .y_desc("annual P(train overturned on the line)")
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut leads: Vec<f64> = points.iter().map(|p| p.lead_time_s).collect();
        leads.sort_by(f64::total_cmp);
        leads.dedup();
        for (k, lead) in leads.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let curve: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.lead_time_s == *lead)
                .map(|p| (p.detection_probability, p.with_rule))
                .collect();
            chart
                .draw_series(LineSeries::new(curve, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(format!("lead time {:.0} min", lead / 60.0))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        if let Some(p) = points.first() {
            let level = p.without_rule;
            chart
                .draw_series(LineSeries::new(
                    vec![(0.0, level), (1.0, level)],
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| e.to_string())?
                .label("without the rule")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
