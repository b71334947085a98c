//! The per-section CSV of a run (`sections.csv`), written the same way by
//! the CLI (`risk run --out DIR`) and the HTTP endpoint
//! (`GET /v1/risk/runs/{id}/sections.csv`): one row per section, floats in
//! `{:.6e}` so that two runs with the same inputs give the same bytes.

use crate::risk::tally::RiskResult;

/// The CSV's columns, in order.
const COLUMNS: [&str; 17] = [
    "section_id",
    "km_start",
    "km_end",
    "line_speed_kmh",
    "critical_wind_ms",
    "crossings_per_year",
    "dangers_per_year",
    "p_overturn_per_year",
    "p_overturn_ci95_low",
    "p_overturn_ci95_high",
    "p_overturn_rule_per_year",
    "p_overturn_rule_ci95_low",
    "p_overturn_rule_ci95_high",
    "stop_train_minutes_per_year",
    "restrict_train_minutes_per_year",
    "alarms_per_year",
    "false_alarms_per_year",
];

/// `result`'s sections as CSV text (header first).
pub fn sections_csv(result: &RiskResult) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS)?;
    let f = |x: f64| format!("{x:.6e}");
    for s in &result.sections {
        w.write_record([
            s.section_id.clone(),
            s.km_start.to_string(),
            s.km_end.to_string(),
            s.line_speed_kmh.to_string(),
            format!("{:.3}", s.critical_wind_ms),
            f(s.crossings_per_year.per_year),
            f(s.dangers_per_year),
            f(s.overturn.per_year),
            f(s.overturn.ci95_low),
            f(s.overturn.ci95_high),
            f(s.overturn_with_rule.per_year),
            f(s.overturn_with_rule.ci95_low),
            f(s.overturn_with_rule.ci95_high),
            f(s.stop_train_minutes_per_year),
            f(s.restrict_train_minutes_per_year),
            f(s.alarms_per_year),
            f(s.false_alarms_per_year),
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    String::from_utf8(bytes).map_err(|e| std::io::Error::other(e).into())
}
