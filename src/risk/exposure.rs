//! Exposure: the probability that a train is inside the danger while it
//! lasts, from the traffic of the section.
//!
//! Trains run in each direction as a Poisson stream of `trains_per_hour`,
//! each of length L_t at speed v. The danger of one tornado on a section
//! ([`Danger`]) is bounded by a rectangle in (position along the line, time):
//! ℓ m of track for [t₀, t₁]. A train meets the rectangle when its front
//! enters the exposed length before t₁ and its tail leaves it after t₀: the
//! fronts that do occupy (t₁ − t₀)·v + ℓ + L_t m of the line, so the expected
//! number of trains met is, per direction,
//!
//! m = n/3600 · [(t₁ − t₀) + (ℓ + L_t)/v],
//!
//! and P(at least one train in the danger) = 1 − exp(−Σ m). The rectangle
//! contains the true danger region (a swept disc), so this is conservative.

use crate::risk::crossing::Danger;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The traffic of a section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traffic {
    /// Trains per hour in the km direction and against it.
    pub trains_per_hour: [f64; 2],
    pub train_length_m: f64,
}

impl Default for Traffic {
    /// 4 trains an hour each way, 200 m long (a commuter service; an input).
    fn default() -> Self {
        Traffic {
            trains_per_hour: [4.0, 4.0],
            train_length_m: 200.0,
        }
    }
}

/// The traffic of every section: a default and per-section values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrafficInput {
    pub default: Traffic,
    pub sections: BTreeMap<String, Traffic>,
}

impl TrafficInput {
    /// The traffic of section `id`.
    pub fn of(&self, id: &str) -> Traffic {
        self.sections.get(id).copied().unwrap_or(self.default)
    }
}

impl Traffic {
    /// Trains per second, both directions.
    pub fn rate_per_s(&self) -> f64 {
        (self.trains_per_hour[0] + self.trains_per_hour[1]) / 3600.0
    }

    /// P(a train at `speed_kmh` is in `danger`): 1 − exp(−m).
    pub fn hit_probability(&self, danger: &Danger, speed_kmh: f64) -> f64 {
        let v = (speed_kmh / 3.6).max(0.1);
        let m = self.rate_per_s()
            * ((danger.t1_s - danger.t0_s).max(0.0) + (danger.exposed_m + self.train_length_m) / v);
        -(-m).exp_m1()
    }

    /// Train-minutes held by a STOP of `window_s`: trains arriving during
    /// it wait on average half of it, n·W·W/2.
    pub fn stop_train_minutes(&self, window_s: f64) -> f64 {
        self.rate_per_s() * window_s * window_s / 2.0 / 60.0
    }

    /// Train-minutes lost by a RESTRICT of `window_s` to `restricted_kmh` on
    /// `length_m` of line run at `line_kmh`: n·W trains, each
    /// length·(1/v_r − 1/v) later.
    pub fn restrict_train_minutes(
        &self,
        window_s: f64,
        length_m: f64,
        restricted_kmh: f64,
        line_kmh: f64,
    ) -> f64 {
        let delay = length_m * (3.6 / restricted_kmh.max(1.0) - 3.6 / line_kmh.max(1.0));
        self.rate_per_s() * window_s * delay.max(0.0) / 60.0
    }
}
