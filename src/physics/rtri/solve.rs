//! One-dimensional numerics for the RTRI searches: a bracketing root finder
//! (Brent's method) and golden-section minimisation.

/// A sign-change bracket of `f`: `f(below) < 0 ≤ f(at_or_above)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    pub below: f64,
    pub at_or_above: f64,
    /// The secant (regula falsi) point of the two ends: inside the bracket,
    /// usually far closer to the root than the midpoint, but without a bound.
    pub estimate: f64,
}

impl Bracket {
    /// The midpoint: within half the bracket width of the root.
    pub fn midpoint(&self) -> f64 {
        0.5 * (self.below + self.at_or_above)
    }
}

/// Brent's method (R. P. Brent, *Algorithms for Minimization without
/// Derivatives*, 1973, ch. 4, "zeroin"): inverse quadratic interpolation and
/// secant steps, safeguarded by bisection, on a bracket `(a, fa)`, `(b, fb)`
/// with `fa < 0 ≤ fb` (or the reverse). Returns a bracket of width at most
/// `tol` (plus a few ulps), so its midpoint is within `tol / 2` of a root.
///
/// `f ≥ 0` counts as the positive side; infinite values are allowed (the
/// step then falls back to bisection).
pub fn brent_root(
    mut f: impl FnMut(f64) -> f64,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    tol: f64,
) -> Bracket {
    debug_assert!((fa >= 0.0) != (fb >= 0.0), "brent_root needs a sign change");
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    loop {
        if (fb >= 0.0) == (fc >= 0.0) {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 {
            let ((below, f_below), (above, f_above)) = if fb >= 0.0 {
                ((c, fc), (b, fb))
            } else {
                ((b, fb), (c, fc))
            };
            let secant = below - f_below * (above - below) / (f_above - f_below);
            let estimate = if secant.is_finite() {
                secant.clamp(below.min(above), below.max(above))
            } else {
                0.5 * (below + above)
            };
            return Bracket {
                below,
                at_or_above: above,
                estimate,
            };
        }
        let step = interpolation_step(a, fa, b, fb, c, fc, xm, tol1, e, d);
        (e, d) = step.unwrap_or((xm, xm));
        (a, fa) = (b, fb);
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
}

/// The interpolation step of Brent's method as `(e, d)`, or `None` when
/// bisection must be used (the step would leave the bracket or converge too
/// slowly, or the values are not finite).
#[allow(clippy::too_many_arguments)]
fn interpolation_step(
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    c: f64,
    fc: f64,
    xm: f64,
    tol1: f64,
    e: f64,
    d: f64,
) -> Option<(f64, f64)> {
    if e.abs() < tol1 || fa.abs() <= fb.abs() || !(fa.is_finite() && fb.is_finite()) {
        return None;
    }
    let s = fb / fa;
    let (mut p, mut q) = if a == c {
        (2.0 * xm * s, 1.0 - s)
    } else {
        let q = fa / fc;
        let r = fb / fc;
        (
            s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0)),
            (q - 1.0) * (r - 1.0) * (s - 1.0),
        )
    };
    if p > 0.0 {
        q = -q;
    } else {
        p = -p;
    }
    // NaN fails the comparison and so falls back to bisection too.
    (2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs())).then_some((d, p / q))
}

/// Golden-section search for a minimum of `f` on `[a, b]`, narrowing the
/// bracket to at most `tol`. Returns the best point evaluated and its value;
/// for a unimodal `f` it is within `tol` of the minimiser.
pub fn golden_section_min(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_8; // (√5 − 1) / 2
    let (mut a, mut b) = (a, b);
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc <= fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - R * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + R * (b - a);
            fd = f(d);
        }
    }
    if fc <= fd { (c, fc) } else { (d, fd) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The returned bracket holds the root of a cubic with a known root
    /// (x³ − 2 has the root 2^(1/3)), is no wider than the tolerance, and
    /// has the sign change it promises.
    #[test]
    fn brent_brackets_a_known_root_to_tolerance() {
        let f = |x: f64| x * x * x - 2.0;
        let mut calls = 0;
        let br = brent_root(
            |x| {
                calls += 1;
                f(x)
            },
            (0.0, f(0.0)),
            (150.0, f(150.0)),
            1e-6,
        );
        let root = 2f64.cbrt();
        let width = (br.at_or_above - br.below).abs();
        assert!(width <= 1e-6 + 1e-12, "width {width}");
        assert!(f(br.below) < 0.0 && f(br.at_or_above) >= 0.0);
        assert!((br.midpoint() - root).abs() <= 0.5e-6);
        assert!((br.estimate - root).abs() <= (br.midpoint() - root).abs() + 1e-15);
        assert!(calls < 60, "{calls} evaluations");
    }

    /// A kinked, step-like function (slope changes by a factor of 200 at the
    /// kink, like a suspension hitting its stopper) is still bracketed.
    #[test]
    fn brent_handles_a_kink_and_infinite_values() {
        let f = |x: f64| {
            if x > 100.0 {
                f64::INFINITY
            } else if x < 37.0 {
                (x - 37.0) * 1e-3 - 0.01
            } else {
                (x - 37.0) * 0.2 - 0.01
            }
        };
        let br = brent_root(f, (0.0, f(0.0)), (150.0, f(150.0)), 1e-6);
        let root = 37.0 + 0.01 / 0.2;
        assert!((br.at_or_above - br.below).abs() <= 1e-6 + 1e-12);
        assert!((br.midpoint() - root).abs() <= 0.5e-6, "{}", br.midpoint());
    }

    /// Golden section on |x − x₀| (a kinked minimum like the one at a
    /// coefficient table node) and on a parabola lands within the tolerance.
    #[test]
    fn golden_section_reaches_its_tolerance() {
        for x0 in [0.3, 69.95, 70.0, 110.04] {
            let (x, fx) = golden_section_min(|x| (x - x0).abs(), x0 - 1.0, x0 + 0.7, 0.01);
            assert!((x - x0).abs() <= 0.01, "{x} vs {x0}");
            assert!(fx <= 0.01);
            let (x, _) = golden_section_min(|x| (x - x0).powi(2), x0 - 0.2, x0 + 1.0, 0.01);
            assert!((x - x0).abs() <= 0.01, "{x} vs {x0}");
        }
    }
}
