//! The danger corridor of a vortex track and the time window of each section
//! inside it (`operations.md` §2).
//!
//! The corridor is the union over lead time τ ∈ [0, T_h] of discs centred on
//! the predicted path c(τ) with radius r(τ) = r_wind + r₀ + σ·τ. A section
//! (a polyline) is inside at τ when its distance to c(τ) is at most r(τ).

use crate::ops::geo::{Enu, point_polyline_distance, segment_polyline_distance};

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

    /// The centre's trace over [0, `horizon`] as a polyline: c(0), the timed
    /// points strictly between, c(`horizon`).
    fn trace(&self, horizon: f64) -> impl Iterator<Item = Enu> + '_ {
        std::iter::once(self.at(0.0))
            .chain(
                self.points
                    .iter()
                    .filter(move |(t, _)| *t > 0.0 && *t < horizon)
                    .map(|(_, p)| *p),
            )
            .chain(std::iter::once(self.at(horizon)))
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

/// The least distance, m, from the centre to `section` over
/// τ ∈ [0, `horizon`]: c(τ) is linear between the path's points, so this is
/// the distance between the path's trace and the section, exactly.
pub fn closest_approach(path: &PredictedPath, horizon: f64, section: &[Enu]) -> f64 {
    let mut closest = f64::INFINITY;
    let mut previous: Option<Enu> = None;
    for vertex in path.trace(horizon) {
        if let Some(a) = previous {
            closest = closest.min(segment_polyline_distance(a, vertex, section));
        }
        previous = Some(vertex);
    }
    closest
}

/// f(τ) = dist(c(τ), section) − r(τ) − margin, the scan both [`passage`]
/// and [`reach`] step along.
///
/// f changes no faster than L = max|ċ| + σ, so while f > 0 a step of f/L
/// cannot skip a crossing; the margin L·MIN_STEP_S counts a graze as inside
/// (conservative).
struct Gap<'a> {
    path: &'a PredictedPath,
    corridor: &'a Corridor,
    section: &'a [Enu],
    lipschitz: f64,
    margin: f64,
}

impl<'a> Gap<'a> {
    fn new(path: &'a PredictedPath, corridor: &'a Corridor, section: &'a [Enu]) -> Self {
        let lipschitz = path.max_speed() + corridor.uncertainty_growth_ms.abs() + 1e-9;
        Gap {
            path,
            corridor,
            section,
            lipschitz,
            margin: lipschitz * MIN_STEP_S,
        }
    }

    /// f(τ); ≤ 0 is inside.
    fn at(&self, tau: f64) -> f64 {
        point_polyline_distance(self.path.at(tau), self.section)
            - self.corridor.radius(tau)
            - self.margin
    }

    /// Whether the closest approach rules the whole horizon out: the
    /// distance never falls below `closest_m` and r(τ) never exceeds r(T_h).
    fn never_inside(&self, closest_m: f64) -> bool {
        closest_m - self.corridor.max_radius() - self.margin > 0.0
    }

    /// The next τ to look at from an outside τ with gap `g` > 0.
    fn step_outside(&self, tau: f64, g: f64) -> f64 {
        (tau + (g / self.lipschitz).max(MIN_STEP_S)).min(self.corridor.horizon_s)
    }
}

/// When `section` is inside the moving disc, or None if never within
/// [0, T_h]. Entry and exit are refined by bisection and rounded outward;
/// inside, the scan steps [`INSIDE_STEP_S`].
pub fn passage(path: &PredictedPath, corridor: &Corridor, section: &[Enu]) -> Option<Passage> {
    let gap = Gap::new(path, corridor, section);
    let closest = closest_approach(path, corridor.horizon_s, section);
    if gap.never_inside(closest) {
        return None;
    }
    let horizon = corridor.horizon_s;
    let mut first: Option<f64> = None;
    let mut last = 0.0;
    let mut tau = 0.0;
    let mut inside_prev: Option<bool> = None;
    let mut prev_tau = 0.0;
    loop {
        let g = gap.at(tau);
        let inside = g <= 0.0;
        match (inside_prev, inside) {
            (None, true) => first = Some(0.0),
            (Some(false), true) => {
                let t_in = refine(&|t| gap.at(t), prev_tau, tau, true);
                first.get_or_insert(t_in);
            }
            (Some(true), false) => last = refine(&|t| gap.at(t), prev_tau, tau, false),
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
        tau = if inside {
            (tau + INSIDE_STEP_S).min(horizon)
        } else {
            gap.step_outside(tau, g)
        };
    }
    first.map(|tau_in| Passage {
        tau_in_s: tau_in,
        tau_out_s: last,
        closest_m: closest,
    })
}

/// The closest approach to `section` if it comes inside the corridor at
/// some τ ∈ [0, T_h], else None: [`passage`]'s test without the window,
/// so the scan stops at the first τ inside. Used for the wide search of
/// holding places, where most sections are near and no window is needed.
pub fn reach(path: &PredictedPath, corridor: &Corridor, section: &[Enu]) -> Option<f64> {
    let gap = Gap::new(path, corridor, section);
    let closest = closest_approach(path, corridor.horizon_s, section);
    if gap.never_inside(closest) {
        return None;
    }
    // r(τ) ≥ r(0): at the closest approach's τ the section is inside.
    if closest - corridor.radius(0.0) - gap.margin <= 0.0 {
        return Some(closest);
    }
    let mut tau = 0.0;
    loop {
        let g = gap.at(tau);
        if g <= 0.0 {
            return Some(closest);
        }
        if tau >= corridor.horizon_s {
            return None;
        }
        tau = gap.step_outside(tau, g);
    }
}

/// A section's passage through a fixed disc of the corridor
/// (`operations.md` §5): a path point whose time is not usable, where the
/// vortex may be at any lead time, so the section is inside for the whole
/// horizon when it comes within `radius_m` of the disc's centre. `section`
/// is given in the disc's own local plane (its centre at the origin).
pub fn disc_passage(horizon_s: f64, radius_m: f64, section: &[Enu]) -> Option<Passage> {
    let closest_m = point_polyline_distance(Enu::default(), section);
    (closest_m <= radius_m).then_some(Passage {
        tau_in_s: 0.0,
        tau_out_s: horizon_s,
        closest_m,
    })
}

/// The passage of a section through the union of two corridor parts: the
/// earlier entry, the later exit and the lesser distance (one window that
/// covers both; conservative where they leave a gap between them).
pub fn union(a: Option<Passage>, b: Option<Passage>) -> Option<Passage> {
    match (a, b) {
        (Some(a), Some(b)) => Some(Passage {
            tau_in_s: a.tau_in_s.min(b.tau_in_s),
            tau_out_s: a.tau_out_s.max(b.tau_out_s),
            closest_m: a.closest_m.min(b.closest_m),
        }),
        (a, b) => a.or(b),
    }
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

    /// A vortex moving east along y = 300 m from x = −5000 m at 10 m/s passes
    /// the section (0, 0)–(0, 100) at 200 m, at τ = 500 s; with a 400 s
    /// horizon it gets no nearer than its position then, (−1000, 300):
    /// √(1000² + 200²).
    #[test]
    fn closest_approach_closed_form() {
        let path =
            PredictedPath::straight(Enu::new(-5000.0, 300.0), 10.0, std::f64::consts::FRAC_PI_2);
        let section = [Enu::new(0.0, 0.0), Enu::new(0.0, 100.0)];
        assert!((closest_approach(&path, 900.0, &section) - 200.0).abs() < 1e-9);
        let short = closest_approach(&path, 400.0, &section);
        assert!((short - (1000f64.powi(2) + 200f64.powi(2)).sqrt()).abs() < 1e-9);
        // a timed path that turns south through the section's top
        let bent = PredictedPath::through(
            vec![
                (0.0, Enu::new(-5000.0, 300.0)),
                (500.0, Enu::new(0.0, 50.0)),
            ],
            Enu::default(),
        );
        assert_eq!(closest_approach(&bent, 900.0, &section), 0.0);
    }

    #[test]
    fn reach_on_the_closed_forms() {
        let east = std::f64::consts::FRAC_PI_2;
        let path = PredictedPath::straight(Enu::new(-5000.0, 0.0), 10.0, east);
        let section = [Enu::new(0.0, -100.0), Enu::new(0.0, 100.0)];
        assert_eq!(reach(&path, &corridor(1000.0, 0.0), &section), Some(0.0));
        let far = [Enu::new(20_000.0, 0.0), Enu::new(21_000.0, 0.0)];
        assert_eq!(reach(&path, &corridor(1000.0, 3.0), &far), None);
        let graze = PredictedPath::straight(Enu::new(-20_000.0, 999.9), 50.0, east);
        let point = [Enu::new(0.0, 0.0), Enu::new(0.0, 0.0)];
        assert!(reach(&graze, &corridor(1000.0, 0.0), &point).is_some());
    }

    /// A disc of radius 1000 m about the origin holds a section 999 m
    /// away for the whole horizon and not one 1001 m away; the union of two
    /// windows spans both.
    #[test]
    fn disc_passage_and_union() {
        let near = [Enu::new(999.0, -50.0), Enu::new(999.0, 50.0)];
        let far = [Enu::new(1001.0, -50.0), Enu::new(1001.0, 50.0)];
        let p = disc_passage(900.0, 1000.0, &near).unwrap();
        assert_eq!((p.tau_in_s, p.tau_out_s, p.closest_m), (0.0, 900.0, 999.0));
        assert!(disc_passage(900.0, 1000.0, &far).is_none());
        let a = Passage {
            tau_in_s: 100.0,
            tau_out_s: 200.0,
            closest_m: 30.0,
        };
        let b = Passage {
            tau_in_s: 500.0,
            tau_out_s: 700.0,
            closest_m: 10.0,
        };
        let u = union(Some(a), Some(b)).unwrap();
        assert_eq!((u.tau_in_s, u.tau_out_s, u.closest_m), (100.0, 700.0, 10.0));
        assert_eq!(union(None, Some(a)), Some(a));
        assert_eq!(union(None, None), None);
    }

    proptest::proptest! {
        /// `reach` finds exactly the sections `passage` finds, with the same
        /// closest distance, and no sampled τ comes nearer than the closest
        /// approach.
        #[test]
        fn reach_agrees_with_passage(
            (x0, y0) in (-30_000.0..30_000.0f64, -30_000.0..30_000.0f64),
            speed in 0.0..40.0f64,
            heading in 0.0..std::f64::consts::TAU,
            turn in proptest::option::of((-20_000.0..20_000.0f64, -20_000.0..20_000.0f64)),
            // the section starts near the centre's position at τ = t_s
            (t_s, ox, oy) in (0.0..900.0f64, -8000.0..8000.0f64, -8000.0..8000.0f64),
            (dx, dy) in (-500.0..500.0f64, -500.0..500.0f64),
            (r, sigma) in (100.0..5000.0f64, 0.0..5.0f64),
        ) {
            let start = Enu::new(x0, y0);
            let path = match turn {
                None => PredictedPath::straight(start, speed, heading),
                Some((tx, ty)) => PredictedPath::through(
                    vec![(0.0, start), (300.0, Enu::new(tx, ty))],
                    Enu::default(),
                ),
            };
            let near = path.at(t_s);
            let (sx, sy) = (near.east + ox, near.north + oy);
            let section = [
                Enu::new(sx, sy),
                Enu::new(sx + dx, sy + dy),
                Enu::new(sx + 2.0 * dx, sy),
            ];
            let c = corridor(r, sigma);
            let p = passage(&path, &c, &section);
            proptest::prop_assert_eq!(p.map(|p| p.closest_m), reach(&path, &c, &section));
            let closest = closest_approach(&path, c.horizon_s, &section);
            for k in 0..=900 {
                let d = point_polyline_distance(path.at(k as f64), &section);
                proptest::prop_assert!(closest <= d + 1e-6, "τ = {k}: {d} < {closest}");
            }
        }
    }
}
