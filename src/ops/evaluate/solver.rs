//! The RTRI speed checks of one rolling stock type on one structure and
//! curvature case at one design wind speed (`operations.md` §3): D_HBN at
//! the worst direction against D_ops, and U_cr at D = 1, each computed once
//! per running speed.

use crate::ops::evaluate::recommendation::Curvature;
use crate::physics::coefficients::Structure;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::{self, RtriCase, SpeedCheck, WorstD};
use std::collections::HashMap;

/// One rolling stock type on one structure and curvature case at one V_d:
/// the prepared RTRI case with every speed check and critical wind computed
/// on it. Sections that differ only in line speed share it, and with it
/// their checks below the line speed.
#[derive(Debug, Clone)]
pub struct CaseSolver {
    case: RtriCase,
    v_d: f64,
    d_ops: f64,
    /// D_HBN(V_d, v) at the worst direction, by the bits of v (km/h).
    checks: HashMap<u64, SpeedCheck>,
    /// U_cr (D = 1) at the worst direction, m/s, by the bits of v (km/h).
    critical: HashMap<u64, Option<f64>>,
    /// The worst direction of the last check computed, where the next
    /// speed is tried first.
    hint: Option<WorstD>,
}

/// A case's solver, or the reason the case cannot be evaluated
/// (`operations.md` §5: it is then STOP with that reason).
pub type Solver = Result<CaseSolver, String>;

/// The solver of `vehicle` on `structure` and `curvature` at V_d `v_d`.
pub fn solver(
    vehicle: &RollingStock,
    structure: Structure,
    curvature: Curvature,
    v_d: f64,
    d_ops: f64,
) -> Solver {
    let id = vehicle.id.as_str();
    let geometry = match curvature.radius_m {
        Some(r) => rtri::Section::curve(r.abs(), curvature.cant_m),
        None => rtri::Section::STRAIGHT,
    };
    if let Some(e) = geometry.validate(vehicle.contact_half_distance_m).first() {
        return Err(format!("curve unusable for `{id}`: {}", e.message));
    }
    let case = RtriCase::new(vehicle, structure, geometry)
        .map_err(|e| format!("rolling stock `{id}`: {e}"))?;
    Ok(CaseSolver {
        case,
        v_d,
        d_ops,
        checks: HashMap::new(),
        critical: HashMap::new(),
        hint: None,
    })
}

impl CaseSolver {
    /// D_ops, the limit the checks compare against.
    pub fn d_ops(&self) -> f64 {
        self.d_ops
    }

    /// D_HBN(V_d, `kmh`) at the worst direction, against D_ops.
    pub fn check(&mut self, kmh: f64) -> SpeedCheck {
        if let Some(c) = self.checks.get(&kmh.to_bits()) {
            return *c;
        }
        let c = self.case.speed_check(self.v_d, kmh, self.d_ops);
        self.hint = Some(c.worst);
        self.checks.insert(kmh.to_bits(), c);
        c
    }

    /// `check(kmh).safe`, with less work where the speed is unsafe: D at or
    /// above D_ops at the last check's worst grid direction proves it
    /// ([`RtriCase::exceeds_on_grid`]), without the full search.
    pub fn is_safe(&mut self, kmh: f64) -> bool {
        if let Some(c) = self.checks.get(&kmh.to_bits()) {
            return c.safe;
        }
        let proven_unsafe = self.hint.is_some_and(|h| {
            self.case.exceeds_on_grid(
                self.v_d,
                kmh / 3.6,
                h.direction_deg,
                h.wind_side,
                self.d_ops,
            )
        });
        !proven_unsafe && self.check(kmh).safe
    }

    /// U_cr at D = 1 and the worst direction for a train at `kmh`.
    pub fn critical_wind(&mut self, kmh: f64) -> Option<f64> {
        let case = &self.case;
        *self.critical.entry(kmh.to_bits()).or_insert_with(|| {
            case.worst_direction(kmh / 3.6, 1.0)
                .critical_wind
                .speed_ms()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn commuter() -> RollingStock {
        RollingStock::from_json(include_str!(
            "../../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap()
    }

    /// The unsafe shortcut never changes a verdict: at winds around the
    /// limit, on straight track and on a canted curve, `is_safe` at every
    /// 5 km/h step (tried on the worst direction of the check before it)
    /// equals the full search's verdict, and it does take the shortcut.
    #[test]
    fn unsafe_shortcut_agrees_with_the_full_search() {
        let vehicle = commuter();
        let mut shortcuts = 0;
        for u in [25.0, 30.0, 35.0, 40.0] {
            for curvature in [
                Curvature::new(f64::INFINITY, 0.0),
                Curvature::new(-400.0, 0.105),
            ] {
                let make = || solver(&vehicle, Structure::Bridge, curvature, u, 0.85).unwrap();
                let (mut fast, mut full) = (make(), make());
                fast.check(130.0);
                for k in (0..=26).rev() {
                    let v = k as f64 * 5.0;
                    let before = fast.checks.len();
                    assert_eq!(
                        fast.is_safe(v),
                        full.check(v).safe,
                        "U {u}, {curvature:?}, {v} km/h"
                    );
                    shortcuts += usize::from(fast.checks.len() == before && v != 130.0);
                }
            }
        }
        assert!(shortcuts > 0);
    }
}
