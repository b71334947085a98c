//! The danger corridor of a vortex track and the time window of each section
//! inside it (`operations.md` §2).
//!
//! The corridor is the union over lead time τ ∈ [0, T_h] of discs centred on
//! the predicted path c(τ) with radius r(τ) = r_wind + r₀ + σ·τ. A section
//! (a polyline) is inside at τ when its distance to c(τ) is at most r(τ).

use crate::ops::geo::{Enu, point_polyline_distance};

/// The predicted path of the vortex centre in the local plane, as timed
/// points τ (seconds after the observation) → position. Linear between
/// points; beyond the last point it continues with the last velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedPath {
    points: Vec<(f64, Enu)>,
    /// Velocity used beyond the last point, m/s (east, north).
    tail_velocity: Enu,
}

impl PredictedPath {
    /// The straight-line extrapolation of the motion: speed m/s, heading
    /// radians clockwise from north.
    pub fn straight(start: Enu, speed: f64, heading: f64) -> Self {
        Self {
            points: vec![(0.0, start)],
            tail_velocity: Enu::new(speed * heading.sin(), speed * heading.cos()),
        }
    }

    /// A path through timed points (τ strictly increasing, the first at τ = 0
    /// being the observed centre). Beyond the last point the last segment's
    /// velocity is kept; with a single point, `fallback` is.
    pub fn through(points: Vec<(f64, Enu)>, fallback: Enu) -> Self {
        let tail_velocity = match points.as_slice() {
            [.., (t0, p0), (t1, p1)] => Enu::new(
                (p1.east - p0.east) / (t1 - t0),
                (p1.north - p0.north) / (t1 - t0),
            ),
            _ => fallback,
        };
        Self {
            points,
            tail_velocity,
        }
    }

    /// Centre position at lead time τ.
    pub fn at(&self, tau: f64) -> Enu {
        let i = self.points.partition_point(|(t, _)| *t <= tau);
        if i == 0 {
            return self.points[0].1;
        }
        if i == self.points.len() {
            let (t, p) = self.points[i - 1];
            return Enu::new(
                p.east + self.tail_velocity.east * (tau - t),
                p.north + self.tail_velocity.north * (tau - t),
            );
        }
        let (t0, p0) = self.points[i - 1];
        let (t1, p1) = self.points[i];
        let f = (tau - t0) / (t1 - t0);
        Enu::new(
            p0.east + f * (p1.east - p0.east),
            p0.north + f * (p1.north - p0.north),
        )
    }

    /// The largest speed along the path, m/s (a Lipschitz bound of c(τ)).
    pub fn max_speed(&self) -> f64 {
        let tail = self.tail_velocity.east.hypot(self.tail_velocity.north);
        self.points
            .windows(2)
            .map(|w| w[0].1.dist(w[1].1) / (w[1].0 - w[0].0))
            .fold(tail, f64::max)
    }
}

/// The corridor parameters of one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// T_h, s.
    pub horizon_s: f64,
    /// Radius at which the vortex wind falls below the wind of concern, m.
    pub wind_radius_m: f64,
    /// r₀, position uncertainty, m.
    pub position_uncertainty_m: f64,
    /// σ, growth of the path uncertainty, m/s.
    pub uncertainty_growth_ms: f64,
}

impl Corridor {
    /// r(τ) = r_wind + r₀ + σ·τ.
    pub fn radius(&self, tau: f64) -> f64 {
        self.wind_radius_m + self.position_uncertainty_m + self.uncertainty_growth_ms * tau
    }

    /// The largest radius, at the horizon.
    pub fn max_radius(&self) -> f64 {
        self.radius(self.horizon_s)
    }
}

/// Lead times at which a section is first and last inside the corridor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passage {
    /// First τ inside, s (rounded down).
    pub tau_in_s: f64,
    /// Last τ inside, s (rounded up; the horizon when still inside there).
    pub tau_out_s: f64,
    /// Closest distance of the section to the path centre, m.
    pub closest_m: f64,
}

/// Smallest step of the scan, s.
const MIN_STEP_S: f64 = 0.05;
/// Step while inside, s (an exit shorter than this is bridged: conservative).
const INSIDE_STEP_S: f64 = 1.0;
/// Boundary refinement, s.
const BOUNDARY_TOL_S: f64 = 0.01;

/// When `section` is inside the moving disc, or None if never within
/// [0, T_h].
///
/// f(τ) = dist(c(τ), section) − r(τ) changes no faster than
/// L = max|ċ| + σ, so while f > 0 a step of f/L cannot skip a crossing;
/// a margin L·MIN_STEP_S counts a graze as inside (conservative). Entry and
/// exit are refined by bisection and rounded outward.
pub fn passage(path: &PredictedPath, corridor: &Corridor, section: &[Enu]) -> Option<Passage> {
    let lipschitz = path.max_speed() + corridor.uncertainty_growth_ms.abs() + 1e-9;
    let margin = lipschitz * MIN_STEP_S;
    let gap =
        |tau: f64| point_polyline_distance(path.at(tau), section) - corridor.radius(tau) - margin;
    let horizon = corridor.horizon_s;
    let mut first: Option<f64> = None;
    let mut last = 0.0;
    let mut closest = f64::INFINITY;
    let mut tau = 0.0;
    let mut inside_prev: Option<bool> = None;
    let mut prev_tau = 0.0;
    loop {
        // gap(τ), with the distance kept for `closest`: one distance per step
        let distance = point_polyline_distance(path.at(tau), section);
        let g = distance - corridor.radius(tau) - margin;
        closest = closest.min(distance);
        let inside = g <= 0.0;
        match (inside_prev, inside) {
            (None, true) => first = Some(0.0),
            (Some(false), true) => {
                let t_in = refine(&gap, prev_tau, tau, true);
                first.get_or_insert(t_in);
            }
            (Some(true), false) => last = refine(&gap, prev_tau, tau, false),
            _ => {}
        }
        if inside {
            last = tau;
        }
        if tau >= horizon {
            break;
        }
        prev_tau = tau;
        inside_prev = Some(inside);
        let step = if inside {
            INSIDE_STEP_S
        } else {
            (g / lipschitz).max(MIN_STEP_S)
        };
        tau = (tau + step).min(horizon);
    }
    first.map(|tau_in| Passage {
        tau_in_s: tau_in,
        tau_out_s: last,
        closest_m: closest,
    })
}

/// Bisect the boundary between `a` (outside when `entering`) and `b`;
/// return it rounded outward: the last outside time when entering (so the
/// window starts no later than the true entry), the first outside time when
/// leaving.
fn refine(gap: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, entering: bool) -> f64 {
    while b - a > BOUNDARY_TOL_S {
        let m = 0.5 * (a + b);
        let inside = gap(m) <= 0.0;
        if inside == entering {
            b = m;
        } else {
            a = m;
        }
    }
    if entering { a } else { b }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor(r: f64, sigma: f64) -> Corridor {
        Corridor {
            horizon_s: 900.0,
            wind_radius_m: r,
            position_uncertainty_m: 0.0,
            uncertainty_growth_ms: sigma,
        }
    }

    /// A vortex moving east at 10 m/s from (−5000, 0) toward a north–south
    /// section at x = 0 spanning y ∈ [−100, 100], disc radius 1000 m: the
    /// section is inside while |x(τ)| ≤ 1000 m, i.e. τ ∈ [400, 600] s.
    #[test]
    fn straight_crossing_closed_form() {
        let path =
            PredictedPath::straight(Enu::new(-5000.0, 0.0), 10.0, std::f64::consts::FRAC_PI_2);
        let section = [Enu::new(0.0, -100.0), Enu::new(0.0, 100.0)];
        let p = passage(&path, &corridor(1000.0, 0.0), &section).unwrap();
        // margin = 10 m/s × 0.05 s = 0.5 m widens by 0.05 s each side
        assert!(p.tau_in_s <= 400.0 && p.tau_in_s > 399.9, "{p:?}");
        assert!(p.tau_out_s >= 600.0 && p.tau_out_s < 600.1, "{p:?}");
        assert!(p.closest_m < 1e-6);
    }

    /// Growing radius: r(τ) = 1000 + 3τ; entry when 5000 − 10τ = 1000 + 3τ,
    /// τ = 4000/13 = 307.69 s; exit when 10τ − 5000 = 1000 + 3τ, τ = 857.14 s.
    #[test]
    fn growing_uncertainty_closed_form() {
        let path =
            PredictedPath::straight(Enu::new(-5000.0, 0.0), 10.0, std::f64::consts::FRAC_PI_2);
        let section = [Enu::new(0.0, 0.0), Enu::new(0.0, 1.0)];
        let p = passage(&path, &corridor(1000.0, 3.0), &section).unwrap();
        assert!((p.tau_in_s - 4000.0 / 13.0).abs() < 0.1, "{p:?}");
        assert!((p.tau_out_s - 6000.0 / 7.0).abs() < 0.1, "{p:?}");
    }

    #[test]
    fn a_section_out_of_reach_has_no_passage() {
        let path = PredictedPath::straight(Enu::new(0.0, 0.0), 10.0, 0.0);
        let section = [Enu::new(20_000.0, 0.0), Enu::new(21_000.0, 0.0)];
        assert!(passage(&path, &corridor(1000.0, 3.0), &section).is_none());
    }

    #[test]
    fn inside_at_the_start_and_at_the_horizon() {
        let path = PredictedPath::straight(Enu::new(0.0, 0.0), 0.0, 0.0);
        let section = [Enu::new(10.0, 0.0), Enu::new(20.0, 0.0)];
        let p = passage(&path, &corridor(1000.0, 0.0), &section).unwrap();
        assert_eq!((p.tau_in_s, p.tau_out_s), (0.0, 900.0));
    }

    /// A fast vortex grazing a section's end for a fraction of a second is
    /// still found (the adaptive step cannot skip it).
    #[test]
    fn brief_graze_is_not_skipped() {
        // passes 999.9 m from the section point with a 1000 m disc at 50 m/s
        let path = PredictedPath::straight(
            Enu::new(-20_000.0, 999.9),
            50.0,
            std::f64::consts::FRAC_PI_2,
        );
        let section = [Enu::new(0.0, 0.0), Enu::new(0.0, 0.0)];
        let p = passage(&path, &corridor(1000.0, 0.0), &section);
        assert!(p.is_some());
        let p = p.unwrap();
        assert!(p.tau_in_s <= 400.0 && p.tau_out_s >= 400.0, "{p:?}");
    }

    #[test]
    fn timed_path_interpolates_and_extrapolates() {
        let path = PredictedPath::through(
            vec![
                (0.0, Enu::new(0.0, 0.0)),
                (100.0, Enu::new(1000.0, 0.0)),
                (200.0, Enu::new(1000.0, 500.0)),
            ],
            Enu::default(),
        );
        assert_eq!(path.at(50.0), Enu::new(500.0, 0.0));
        assert_eq!(path.at(150.0), Enu::new(1000.0, 250.0));
        assert_eq!(path.at(300.0), Enu::new(1000.0, 1000.0));
        assert!((path.max_speed() - 10.0).abs() < 1e-12);
    }
}
