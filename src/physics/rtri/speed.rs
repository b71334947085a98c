//! The highest safe running speed for a wind speed (`operations.md` §3):
//! the highest speed in steps (5 km/h) with D at the worst wind direction
//! below the limit, and the exact speed where that D reaches the limit.

use super::constants::MODEL_NAME;
use super::critical::WorstD;
use super::equation::RtriCase;
use super::solve::brent_root;
use crate::physics::MODEL_VERSION;
use serde::Serialize;

/// Tolerance of the exact limiting speed (km/h).
pub const SPEED_TOLERANCE_KMH: f64 = 1e-6;

/// D at the worst direction at one running speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SpeedCheck {
    pub train_speed_kmh: f64,
    pub worst: WorstD,
    /// worst D < limit.
    pub safe: bool,
}

/// What the search found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum SafeSpeedOutcome {
    /// D < limit at the line speed itself.
    LineSpeedSafe,
    /// The highest step speed below the line speed with D < limit, and the
    /// exact speed between it and the next step (or the line speed) where D
    /// reaches the limit; `exact_bracket_kmh` = [D < limit, D ≥ limit].
    Restricted {
        speed_kmh: f64,
        exact_speed_kmh: f64,
        exact_bracket_kmh: [f64; 2],
    },
    /// D ≥ limit even standing (0 km/h).
    NoSafeSpeed,
}

/// The safe-speed answer with the checks it is based on (highest first).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SafeSpeed {
    /// "RTRI detailed equation (reconstructed)".
    pub model: &'static str,
    pub model_version: &'static str,
    pub wind_speed_ms: f64,
    pub d_limit: f64,
    pub line_speed_kmh: f64,
    pub step_kmh: f64,
    pub outcome: SafeSpeedOutcome,
    /// The line speed first, then each step below it down to the first safe one.
    pub checks: Vec<SpeedCheck>,
}

impl SafeSpeed {
    /// The speed a train may run at: the line speed, the restricted step
    /// speed, or `None` (no speed is safe).
    pub fn allowed_speed_kmh(&self) -> Option<f64> {
        match self.outcome {
            SafeSpeedOutcome::LineSpeedSafe => Some(self.line_speed_kmh),
            SafeSpeedOutcome::Restricted { speed_kmh, .. } => Some(speed_kmh),
            SafeSpeedOutcome::NoSafeSpeed => None,
        }
    }
}

/// The step speeds below `line_speed_kmh`, highest first: every multiple
/// of `step_kmh` under it, down to 0 (the speeds [`RtriCase::safe_speed`]
/// tries after the line speed).
pub fn steps_below(line_speed_kmh: f64, step_kmh: f64) -> impl Iterator<Item = f64> {
    let top = (line_speed_kmh / step_kmh).ceil() as i64 - 1;
    (0..=top).rev().map(move |k| k as f64 * step_kmh)
}

impl RtriCase {
    /// D_HBN(U, v) at the worst direction and wind side, v in km/h, and
    /// whether it is below `d_limit`.
    pub fn speed_check(
        &self,
        wind_speed_ms: f64,
        train_speed_kmh: f64,
        d_limit: f64,
    ) -> SpeedCheck {
        let worst = self.worst_d(wind_speed_ms, train_speed_kmh / 3.6);
        SpeedCheck {
            train_speed_kmh,
            worst,
            safe: worst.d.value() < d_limit,
        }
    }

    /// The highest safe running speed for wind speed `wind_speed_ms`:
    /// D_HBN(U, v) < `d_limit` at the worst direction, v ≤ `line_speed_kmh`
    /// in steps of `step_kmh` (scanned downward, so the answer is the highest
    /// safe step even where D is not monotone in v), plus the exact limiting
    /// speed by Brent's method to [`SPEED_TOLERANCE_KMH`]. The caller applies
    /// its own minimum (`restrict_min`).
    ///
    /// # Panics
    ///
    /// If `step_kmh` is not a positive number or `line_speed_kmh` is negative
    /// or not finite (programming errors: these are configuration constants).
    pub fn safe_speed(
        &self,
        wind_speed_ms: f64,
        d_limit: f64,
        line_speed_kmh: f64,
        step_kmh: f64,
    ) -> SafeSpeed {
        assert!(
            step_kmh.is_finite() && step_kmh > 0.0,
            "safe_speed: step_kmh must be > 0, got {step_kmh}"
        );
        assert!(
            line_speed_kmh.is_finite() && line_speed_kmh >= 0.0,
            "safe_speed: line_speed_kmh must be >= 0, got {line_speed_kmh}"
        );
        let check = |v: f64| self.speed_check(wind_speed_ms, v, d_limit);
        let mut checks = vec![check(line_speed_kmh)];
        let mut outcome = SafeSpeedOutcome::NoSafeSpeed;
        if checks[0].safe {
            outcome = SafeSpeedOutcome::LineSpeedSafe;
        } else {
            let mut unsafe_above = (line_speed_kmh, checks[0].worst.d.value() - d_limit);
            for v in steps_below(line_speed_kmh, step_kmh) {
                let c = check(v);
                checks.push(c);
                let f = c.worst.d.value() - d_limit;
                if c.safe {
                    outcome = self.restricted(wind_speed_ms, d_limit, (v, f), unsafe_above);
                    break;
                }
                unsafe_above = (v, f);
            }
        }
        SafeSpeed {
            model: MODEL_NAME,
            model_version: MODEL_VERSION,
            wind_speed_ms,
            d_limit,
            line_speed_kmh,
            step_kmh,
            outcome,
            checks,
        }
    }

    /// The exact limiting speed between a safe step and the unsafe speed above it.
    fn restricted(
        &self,
        wind_speed_ms: f64,
        d_limit: f64,
        safe: (f64, f64),
        unsafe_above: (f64, f64),
    ) -> SafeSpeedOutcome {
        let exact = brent_root(
            |v| self.worst_d(wind_speed_ms, v / 3.6).d.value() - d_limit,
            safe,
            unsafe_above,
            SPEED_TOLERANCE_KMH,
        );
        SafeSpeedOutcome::Restricted {
            speed_kmh: safe.0,
            exact_speed_kmh: exact.midpoint(),
            exact_bracket_kmh: [exact.below, exact.at_or_above],
        }
    }
}
