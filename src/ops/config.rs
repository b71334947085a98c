//! Every default of `operations.md`, as configuration: validated at start,
//! recorded with each decision.

use crate::physics::simulation::Span;
use crate::physics::vortex::VortexModel;
use clap::Args;
use serde::{Deserialize, Serialize};

/// Configuration of the decision layer (`operations.md` §2–5).
#[derive(Debug, Clone, PartialEq, Args, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecisionConfig {
    /// T_h, prediction horizon, s (`operations.md` §2.1).
    #[arg(long, env = "TG_HORIZON_S", default_value_t = 900.0)]
    pub horizon_s: f64,
    /// r₀, position uncertainty of the vortex centre, m (§2.2).
    #[arg(long, env = "TG_POSITION_UNCERTAINTY_M", default_value_t = 500.0)]
    pub position_uncertainty_m: f64,
    /// σ, growth of the path uncertainty with lead time, m/s (§2.2).
    #[arg(long, env = "TG_UNCERTAINTY_GROWTH_MS", default_value_t = 3.0)]
    pub uncertainty_growth_ms: f64,
    /// Wind speed below which the vortex's wind is of no concern, m/s (§2.2).
    #[arg(long, env = "TG_WIND_OF_CONCERN_MS", default_value_t = 15.0)]
    pub wind_of_concern_ms: f64,
    /// A section's window opens this long before the vortex can reach it, s (§2.3).
    #[arg(long, env = "TG_LEAD_MARGIN_S", default_value_t = 120.0)]
    pub lead_margin_s: f64,
    /// A section's window stays open this long after the vortex has left it, s (§2.3).
    #[arg(long, env = "TG_HOLD_S", default_value_t = 1800.0)]
    pub hold_s: f64,
    /// V_max uncertainty: V_d = V_max × (1 + this) without an upper bound (§2.4).
    #[arg(long, env = "TG_VMAX_UNCERTAINTY", default_value_t = 0.10)]
    pub vmax_uncertainty: f64,
    /// D_ops, the operating limit of the wheel load reduction rate (§3).
    #[arg(long, env = "TG_D_OPS", default_value_t = 0.8)]
    pub d_ops: f64,
    /// Lowest speed a RESTRICT may name, km/h; below it: STOP (§3).
    #[arg(long, env = "TG_RESTRICT_MIN_KMH", default_value_t = 25.0)]
    pub restrict_min_kmh: f64,
    /// Steps of the restricted speed, km/h (§3).
    #[arg(long, env = "TG_SPEED_STEP_KMH", default_value_t = 5.0)]
    pub speed_step_kmh: f64,
    /// A vortex whose newest scan is older than this is shown as stale, s (§4).
    #[arg(long, env = "TG_STALE_AFTER_S", default_value_t = 180.0)]
    pub stale_after_s: f64,
    /// A vortex unseen for longer than this is lost, s (§4); absent: 2 × `stale_after_s`.
    #[arg(long, env = "TG_LOST_AFTER_S")]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lost_after_s: Option<f64>,
    /// Period of the lost-vortex watch, s; the corridor is grown one
    /// period ahead so a section is covered before the disc reaches it
    /// (§4). Absent from a record: the default, 10 s.
    #[arg(long, env = "TG_LOST_WATCH_PERIOD_S", default_value_t = 10.0)]
    #[serde(
        default = "default_lost_watch_period_s",
        skip_serializing_if = "is_default_lost_watch_period"
    )]
    pub lost_watch_period_s: f64,
    /// Tracks further than this from the server clock are rejected, s (§5).
    #[arg(long, env = "TG_MAX_CLOCK_SKEW_S", default_value_t = 600.0)]
    pub max_clock_skew_s: f64,
    /// Vortex model for the wind radius and the dynamic check when the track
    /// names none (§3: Burgers–Rott).
    #[arg(long, env = "TG_DEFAULT_MODEL", value_parser = parse_model, default_value = "burgers_rott")]
    pub default_model: VortexModel,
    /// Core radius when the track gives none, m (§3: 30 m, the paper's most severe).
    #[arg(long, env = "TG_DEFAULT_CORE_RADIUS_M", default_value_t = 30.0)]
    pub default_core_radius_m: f64,
    /// Design wind speed assumed for the corridor of a track without V_max,
    /// m/s (every section in it is STOP; 70 m/s is the top of JMA F2).
    #[arg(long, env = "TG_UNKNOWN_VMAX_DESIGN_MS", default_value_t = 70.0)]
    pub unknown_vmax_design_ms: f64,
    /// Sections within this distance outside the corridor are candidates for
    /// holding trains, m.
    #[arg(long, env = "TG_HOLDING_SEARCH_M", default_value_t = 10_000.0)]
    pub holding_search_m: f64,
    /// Run the dynamic check for every track (`operations.md` §3).
    #[arg(long, env = "TG_DYNAMIC_CHECK", default_value_t = false)]
    pub dynamic_check: bool,
    /// Passing distances y simulated over [−R_c, +R_c], evenly spaced (at least 5).
    #[arg(long, env = "TG_DYNAMIC_OFFSETS", default_value_t = 5)]
    #[serde(default = "default_dynamic_offsets")]
    pub dynamic_offsets: usize,
    /// RK4 step of the dynamic check, s; absent: the simulation's default for the speed.
    #[arg(long, env = "TG_DYNAMIC_STEP_S")]
    #[serde(default)]
    pub dynamic_step_s: Option<f64>,
    /// Wall-clock budget of one track's dynamic check, s; sections not
    /// reached keep their quasi-static decision and are reported unchecked.
    #[arg(long, env = "TG_DYNAMIC_BUDGET_S", default_value_t = 600.0)]
    #[serde(default = "default_dynamic_budget_s")]
    pub dynamic_budget_s: f64,
    /// Dynamic checks run at the same time (each on one core).
    #[arg(long, env = "TG_DYNAMIC_CONCURRENCY", default_value_t = 1)]
    #[serde(default = "default_dynamic_concurrency")]
    pub dynamic_concurrency: usize,
    /// Dynamic checks that may wait for a free slot; beyond that a check is
    /// refused (recorded as such) and the quasi-static decisions stand.
    #[arg(long, env = "TG_DYNAMIC_QUEUE", default_value_t = 16)]
    #[serde(default = "default_dynamic_queue")]
    pub dynamic_queue: usize,
    /// Lease of a dynamic check, s: the instance running a check renews it
    /// every third of this; any instance marks a check whose lease ran out
    /// failed (its instance was killed or cut off from the database).
    /// Absent from a record: the default, 30 s.
    #[arg(long, env = "TG_DYNAMIC_LEASE_S", default_value_t = 30.0)]
    #[serde(
        default = "default_dynamic_lease_s",
        skip_serializing_if = "is_default_dynamic_lease"
    )]
    pub dynamic_lease_s: f64,
    /// A track whose parts disagree is assessed on the union of what each
    /// part predicts and none of its decisions is CONTINUE (`operations.md`
    /// §5, `ops::track_parts`). Not a setting: always on in this
    /// service; false only in a record written before the rule, which then
    /// replays as it was decided (and is written back without the field).
    #[arg(skip = true)]
    #[serde(default, skip_serializing_if = "is_false")]
    pub track_parts_rule: bool,
    /// The span of the dynamic check's simulations (`physics::simulation::Span`):
    /// not a setting, always `trimmed` in this service (equilibrium start,
    /// trimmed pass, D_S as an equilibrium; `docs/vehicle-model.md`
    /// "Trimmed span"). Absent from a record written before it: `full`, as
    /// that check was computed (and written back without the field).
    #[arg(skip = Span::Trimmed)]
    #[serde(default, skip_serializing_if = "is_full_span")]
    pub dynamic_span: Span,
}

fn is_full_span(span: &Span) -> bool {
    *span == Span::Full
}

fn is_false(v: &bool) -> bool {
    !v
}

fn default_lost_watch_period_s() -> f64 {
    10.0
}

/// Records written before the watch existed have no period: the default.
fn is_default_lost_watch_period(v: &f64) -> bool {
    *v == default_lost_watch_period_s()
}

fn default_dynamic_offsets() -> usize {
    5
}

fn default_dynamic_budget_s() -> f64 {
    600.0
}

fn default_dynamic_concurrency() -> usize {
    1
}

fn default_dynamic_queue() -> usize {
    16
}

fn default_dynamic_lease_s() -> f64 {
    30.0
}

/// Records written before the lease existed have none: the default.
fn is_default_dynamic_lease(v: &f64) -> bool {
    *v == default_dynamic_lease_s()
}

fn parse_model(s: &str) -> Result<VortexModel, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string()))
        .map_err(|_| format!("unknown vortex model `{s}` (rankine, burgers_rott, sullivan)"))
}

impl Default for DecisionConfig {
    fn default() -> Self {
        Self {
            horizon_s: 900.0,
            position_uncertainty_m: 500.0,
            uncertainty_growth_ms: 3.0,
            wind_of_concern_ms: 15.0,
            lead_margin_s: 120.0,
            hold_s: 1800.0,
            vmax_uncertainty: 0.10,
            d_ops: 0.8,
            restrict_min_kmh: 25.0,
            speed_step_kmh: 5.0,
            stale_after_s: 180.0,
            lost_after_s: None,
            lost_watch_period_s: default_lost_watch_period_s(),
            max_clock_skew_s: 600.0,
            default_model: VortexModel::BurgersRott,
            default_core_radius_m: 30.0,
            unknown_vmax_design_ms: 70.0,
            holding_search_m: 10_000.0,
            dynamic_check: false,
            dynamic_offsets: default_dynamic_offsets(),
            dynamic_step_s: None,
            dynamic_budget_s: default_dynamic_budget_s(),
            dynamic_concurrency: default_dynamic_concurrency(),
            dynamic_queue: default_dynamic_queue(),
            dynamic_lease_s: default_dynamic_lease_s(),
            track_parts_rule: true,
            dynamic_span: Span::Trimmed,
        }
    }
}

impl DecisionConfig {
    /// `lost_after` (§4): as configured, else 2 × `stale_after`.
    pub fn lost_after_s(&self) -> f64 {
        self.lost_after_s.unwrap_or(2.0 * self.stale_after_s)
    }

    /// Every value must be usable; the service refuses to start otherwise.
    pub fn validate(&self) -> Result<(), String> {
        let checks: [(&str, f64, f64, f64); 22] = [
            ("--horizon-s", self.horizon_s, 60.0, 7200.0),
            (
                "--position-uncertainty-m",
                self.position_uncertainty_m,
                0.0,
                50_000.0,
            ),
            (
                "--uncertainty-growth-ms",
                self.uncertainty_growth_ms,
                0.0,
                50.0,
            ),
            ("--wind-of-concern-ms", self.wind_of_concern_ms, 1.0, 60.0),
            ("--lead-margin-s", self.lead_margin_s, 0.0, 3600.0),
            ("--hold-s", self.hold_s, 0.0, 86_400.0),
            ("--vmax-uncertainty", self.vmax_uncertainty, 0.0, 2.0),
            ("--d-ops", self.d_ops, 0.1, 1.0),
            ("--restrict-min-kmh", self.restrict_min_kmh, 0.0, 200.0),
            ("--speed-step-kmh", self.speed_step_kmh, 1.0, 50.0),
            ("--stale-after-s", self.stale_after_s, 10.0, 3600.0),
            (
                "--lost-after-s",
                self.lost_after_s(),
                self.stale_after_s,
                86_400.0,
            ),
            (
                "--lost-watch-period-s",
                self.lost_watch_period_s,
                1.0,
                600.0,
            ),
            ("--max-clock-skew-s", self.max_clock_skew_s, 1.0, 86_400.0),
            (
                "--default-core-radius-m",
                self.default_core_radius_m,
                1.0,
                5000.0,
            ),
            (
                "--unknown-vmax-design-ms",
                self.unknown_vmax_design_ms,
                20.0,
                150.0,
            ),
            ("--holding-search-m", self.holding_search_m, 0.0, 100_000.0),
            ("--dynamic-offsets", self.dynamic_offsets as f64, 5.0, 41.0),
            ("--dynamic-budget-s", self.dynamic_budget_s, 1.0, 3600.0),
            (
                "--dynamic-concurrency",
                self.dynamic_concurrency as f64,
                1.0,
                64.0,
            ),
            ("--dynamic-queue", self.dynamic_queue as f64, 0.0, 1000.0),
            ("--dynamic-lease-s", self.dynamic_lease_s, 1.0, 600.0),
        ];
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("{name} must be in [{lo}, {hi}], got {v}"));
            }
        }
        // RK4 loses stability near 2.3 ms on the wheelset contact mode
        // (`docs/vehicle-model.md`); a failed run would be a STOP, not an answer.
        if let Some(h) = self.dynamic_step_s
            && !(h.is_finite() && (1e-5..=0.002).contains(&h))
        {
            return Err(format!(
                "--dynamic-step-s must be in [1e-5, 0.002], got {h}"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_those_of_operations_md_and_valid() {
        let c = DecisionConfig::default();
        c.validate().unwrap();
        assert_eq!(
            (
                c.horizon_s,
                c.position_uncertainty_m,
                c.uncertainty_growth_ms
            ),
            (900.0, 500.0, 3.0)
        );
        assert_eq!(
            (c.wind_of_concern_ms, c.lead_margin_s, c.hold_s),
            (15.0, 120.0, 1800.0)
        );
        assert_eq!(
            (c.d_ops, c.restrict_min_kmh, c.vmax_uncertainty),
            (0.8, 25.0, 0.10)
        );
        assert_eq!((c.stale_after_s, c.max_clock_skew_s), (180.0, 600.0));
        assert_eq!(c.lost_after_s(), 360.0, "§4: lost_after = 2 × stale_after");
    }

    #[test]
    fn clap_defaults_match_default() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            c: DecisionConfig,
        }
        let parsed = <Cli as clap::Parser>::try_parse_from(["x"]).unwrap();
        assert_eq!(parsed.c, DecisionConfig::default());
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let c = DecisionConfig {
            d_ops: 1.5,
            ..DecisionConfig::default()
        };
        assert!(c.validate().unwrap_err().contains("--d-ops"));
    }
}
