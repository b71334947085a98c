//! What a run accumulates and what it reports. Sums are kept per chunk of
//! tornadoes and added chunk after chunk in index order, so a run's figures
//! are the same bits on any number of threads.
//!
//! For a quantity X_i per simulated tornado (the probability that a train
//! is overturned, a count, train-minutes), with λ_box tornadoes per year in
//! the box and N simulated: the annual frequency is f = λ_box · mean(X),
//! its 95 % interval f ± 1.96 · λ_box · s/√N (s the sample standard
//! deviation of X; the central limit theorem, N large), and the annual
//! probability of at least one event 1 − exp(−f) (events Poisson in time).

use serde::Serialize;

/// Sums over tornadoes for one section.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SectionSums {
    /// Tornado paths that cross the section's polyline.
    pub crossings: f64,
    /// Tornadoes that bring danger (D ≥ 1 at line speed) to some of it.
    pub dangers: f64,
    /// Σ P(train overturned), Σ P², without the rule.
    pub p: f64,
    pub p2: f64,
    /// The same with the rule.
    pub r: f64,
    pub r2: f64,
    pub stop_minutes: f64,
    pub restrict_minutes: f64,
    pub alarms: f64,
    pub false_alarms: f64,
}

impl SectionSums {
    pub fn add(&mut self, o: &SectionSums) {
        self.crossings += o.crossings;
        self.dangers += o.dangers;
        self.p += o.p;
        self.p2 += o.p2;
        self.r += o.r;
        self.r2 += o.r2;
        self.stop_minutes += o.stop_minutes;
        self.restrict_minutes += o.restrict_minutes;
        self.alarms += o.alarms;
        self.false_alarms += o.false_alarms;
    }
}

/// One crossing kept for the dynamic sample: the most severe by the margin
/// of the peak wind over U_cr.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorstCrossing {
    pub index: u64,
    pub section: usize,
    /// Peak wind at the closest approach minus U_cr at line speed, m/s.
    pub margin_ms: f64,
    pub peak_wind_ms: f64,
    pub closest_m: f64,
    pub tornado: crate::risk::crossing::PlacedTornado,
}

/// The sums of a chunk of tornadoes (or of the whole run).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sums {
    pub tornadoes: u64,
    pub sections: Vec<SectionSums>,
    /// P(some train on the line overturned) = 1 − Π(1 − P_s), without and with the rule.
    pub line_p: f64,
    pub line_p2: f64,
    pub line_r: f64,
    pub line_r2: f64,
    pub detected: u64,
    pub assessed: u64,
    pub worst: Vec<WorstCrossing>,
}

impl Sums {
    pub fn new(sections: usize) -> Self {
        Sums {
            sections: vec![SectionSums::default(); sections],
            ..Default::default()
        }
    }

    /// Add `o` (the next chunk), keeping the `keep` worst crossings.
    pub fn add(&mut self, o: &Sums, keep: usize) {
        self.tornadoes += o.tornadoes;
        for (a, b) in self.sections.iter_mut().zip(&o.sections) {
            a.add(b);
        }
        self.line_p += o.line_p;
        self.line_p2 += o.line_p2;
        self.line_r += o.line_r;
        self.line_r2 += o.line_r2;
        self.detected += o.detected;
        self.assessed += o.assessed;
        self.worst.extend(o.worst.iter().copied());
        keep_worst(&mut self.worst, keep);
    }
}

/// The `keep` largest margins, ties by index (a total order: deterministic).
pub fn keep_worst(worst: &mut Vec<WorstCrossing>, keep: usize) {
    worst.sort_by(|a, b| {
        b.margin_ms
            .total_cmp(&a.margin_ms)
            .then(a.index.cmp(&b.index))
            .then(a.section.cmp(&b.section))
    });
    worst.truncate(keep);
}

/// An annual frequency with its 95 % interval, and the annual probability.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Estimate {
    pub per_year: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    /// 1 − exp(−per_year).
    pub probability: f64,
}

impl Estimate {
    /// From Σx, Σx² over `n` tornadoes at `lambda` tornadoes per year.
    pub fn of(sum: f64, sum2: f64, n: f64, lambda: f64) -> Estimate {
        let mean = sum / n;
        let var = ((sum2 / n - mean * mean).max(0.0)) * n / (n - 1.0).max(1.0);
        let half = 1.96 * lambda * (var / n).sqrt();
        let f = lambda * mean;
        Estimate {
            per_year: f,
            ci95_low: (f - half).max(0.0),
            ci95_high: f + half,
            probability: -(-f).exp_m1(),
        }
    }
}

/// One section's result.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SectionRisk {
    pub section_id: String,
    pub km_start: f64,
    pub km_end: f64,
    pub line_speed_kmh: f64,
    /// U_cr (D = 1, worst direction, governing rolling stock) at line speed,
    /// m/s; null (infinite) in a tunnel.
    #[schema(value_type = Option<f64>)]
    pub critical_wind_ms: f64,
    /// Tornado paths crossing the section per year.
    pub crossings_per_year: Estimate,
    /// Tornadoes bringing D ≥ 1 at line speed to part of it, per year.
    pub dangers_per_year: f64,
    /// A train overturned (quasi-static D ≥ 1: wheel lift, the overturning limit).
    pub overturn: Estimate,
    pub overturn_with_rule: Estimate,
    pub stop_train_minutes_per_year: f64,
    pub restrict_train_minutes_per_year: f64,
    pub alarms_per_year: f64,
    pub false_alarms_per_year: f64,
}

/// A whole run's result.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RiskResult {
    pub tornadoes: u64,
    pub seed: u64,
    /// λ_box, tornadoes per year starting in the box.
    pub tornadoes_per_year_in_box: f64,
    pub box_area_km2: f64,
    /// N / λ_box.
    pub simulated_years: f64,
    pub sections: Vec<SectionRisk>,
    pub line_overturn: Estimate,
    pub line_overturn_with_rule: Estimate,
    pub stop_train_minutes_per_year: f64,
    pub restrict_train_minutes_per_year: f64,
    pub false_alarms_per_year: f64,
    pub detected: u64,
    pub assessed: u64,
}
