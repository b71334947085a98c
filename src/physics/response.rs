//! Vehicle response metrics (`physics.md` §6): wheel load reduction rate
//! D_ij(t) = 1 − P_ij(t)/P₀,ij, D_max over time (unfiltered and after a
//! 2nd-order Butterworth low-pass at 20 Hz on the wheel loads), per wheel,
//! bogie-averaged (mean of a bogie's two wheels of one side, EN 14067-6
//! style) and side-averaged (all four wheels of one side, comparable to the
//! RTRI equation); D ≤ 1 (a filtered load that undershoots below zero
//! after a lift-off is taken as zero: "wheel lift" is reported by the
//! lift-off events, not by D > 1); lift-off events and durations; bump-stop contact; body
//! roll and lateral displacement. Both sides are tracked; the reported
//! D_max is the worse side (the windward one).

/// Cut-off of the wheel-load filter, `physics.md` §6.
pub const FILTER_CUTOFF_HZ: f64 = 20.0;
/// Stated with every result.
pub const FILTER_DESCRIPTION: &str = "2nd-order Butterworth low-pass, 20 Hz, bilinear transform with pre-warping, on the wheel loads";

/// 2nd-order Butterworth low-pass, bilinear transform with pre-warping
/// (K = tan(π f_c / f_s); b = K²/n·(1, 2, 1), a₁ = 2(K² − 1)/n,
/// a₂ = (1 − √2 K + K²)/n, n = 1 + √2 K + K²), transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Butterworth2 {
    pub fn lowpass(cutoff_hz: f64, sample_rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * cutoff_hz / sample_rate_hz).tan();
        let s2 = std::f64::consts::SQRT_2;
        let n = 1.0 + s2 * k + k * k;
        let b0 = k * k / n;
        Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) / n, (1.0 - s2 * k + k * k) / n],
            z: [0.0; 2],
        }
    }

    /// Start in steady state at input (and output) x₀.
    pub fn reset(&mut self, x0: f64) {
        self.z[1] = (self.b[2] - self.a[1]) * x0;
        self.z[0] = (self.b[1] - self.a[0]) * x0 + self.z[1];
    }

    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// A time interval [start, end] (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub start: f64,
    pub end: f64,
}

impl Interval {
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// D metrics of one side: the worst wheel, the worse bogie average, the side average.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DMetrics {
    pub wheel: f64,
    pub bogie: f64,
    pub side: f64,
}

impl DMetrics {
    /// Metrics of one side from the eight D values (wheel index 2w + (0 left, 1 right)).
    pub fn of_side(d: &[f64; 8], left: bool) -> Self {
        let s = usize::from(!left);
        let wd = |w: usize| d[2 * w + s];
        let bogie = |f: usize| 0.5 * (wd(2 * f) + wd(2 * f + 1));
        Self {
            wheel: (0..4).map(wd).fold(f64::NEG_INFINITY, f64::max),
            bogie: bogie(0).max(bogie(1)),
            side: (0..4).map(wd).sum::<f64>() / 4.0,
        }
    }

    fn max(&self, other: &Self) -> Self {
        Self {
            wheel: self.wheel.max(other.wheel),
            bogie: self.bogie.max(other.bogie),
            side: self.side.max(other.side),
        }
    }

    /// The worse of two sides, metric by metric.
    pub fn worse(a: &Self, b: &Self) -> Self {
        a.max(b)
    }

    /// Every metric `d`.
    pub fn uniform(d: f64) -> Self {
        Self {
            wheel: d,
            bogie: d,
            side: d,
        }
    }

    /// The metrics of the worse side of the eight D values.
    pub fn worse_side(d: &[f64; 8]) -> Self {
        Self::worse(&Self::of_side(d, true), &Self::of_side(d, false))
    }
}

/// Per-wheel result.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WheelResponse {
    pub d_max: f64,
    pub d_max_filtered: f64,
    /// Time of the filtered maximum.
    pub t_max_filtered: f64,
    pub min_load: f64,
    /// Intervals with zero wheel load (unfiltered), and their total duration.
    pub lift_offs: Vec<Interval>,
    pub lift_off_duration: f64,
}

/// The response of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    pub filter: &'static str,
    /// P₀,ij (N).
    pub static_loads: [f64; 8],
    pub wheels: [WheelResponse; 8],
    /// Maxima over time of each side's metrics, [left, right].
    pub sides: [DMetrics; 2],
    pub sides_filtered: [DMetrics; 2],
    /// The worse side.
    pub d_max: DMetrics,
    pub d_max_filtered: DMetrics,
    /// Time-averaged D per wheel (filtered loads) over the averaging window, if one was set.
    pub mean_d: Option<[f64; 8]>,
    /// Largest |body roll| (rad) and |body lateral displacement| (m), with their signed values.
    pub body_roll_max: f64,
    pub body_lateral_max: f64,
    /// Bump-stop contact intervals and the largest lateral deflection, per bogie.
    pub bump_stop_contacts: [Vec<Interval>; 2],
    pub bump_stop_max_deflection: [f64; 2],
    /// The last state's unfiltered wheel loads.
    pub final_loads: [f64; 8],
}

impl Response {
    /// Any wheel lifted off during the run.
    pub fn lifted_off(&self) -> bool {
        self.wheels.iter().any(|w| !w.lift_offs.is_empty())
    }

    /// D_S-style settled metrics from `mean_d`: the worse side.
    pub fn settled(&self) -> Option<DMetrics> {
        self.mean_d.map(|d| DMetrics::worse_side(&d))
    }
}

/// One sample of the outputs.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub wheel_loads: [f64; 8],
    pub body_roll: f64,
    pub body_lateral: f64,
    pub stop_deflection: [f64; 2],
    pub stop_contact: [bool; 2],
}

/// Tracks the response at every integration step (no allocation except
/// when an event interval opens).
#[derive(Debug, Clone)]
pub struct ResponseTracker {
    p0: [f64; 8],
    filters: [Butterworth2; 8],
    wheels: [WheelResponse; 8],
    open_lift: [Option<f64>; 8],
    sides: [DMetrics; 2],
    sides_filtered: [DMetrics; 2],
    average_from: Option<f64>,
    sum_d: [f64; 8],
    n_avg: usize,
    roll: f64,
    lateral: f64,
    stops: [Vec<Interval>; 2],
    open_stop: [Option<f64>; 2],
    stop_max: [f64; 2],
    last: Option<Sample>,
}

fn d_of(loads: &[f64; 8], p0: &[f64; 8]) -> [f64; 8] {
    std::array::from_fn(|i| 1.0 - loads[i] / p0[i])
}

impl ResponseTracker {
    /// `step` is the sampling interval (the integration step); `average_from`
    /// starts the D averaging window (for D_S).
    pub fn new(p0: [f64; 8], step: f64, average_from: Option<f64>) -> Self {
        let mut filters = [Butterworth2::lowpass(FILTER_CUTOFF_HZ, 1.0 / step); 8];
        for (f, p) in filters.iter_mut().zip(p0) {
            f.reset(p);
        }
        let low = DMetrics {
            wheel: f64::NEG_INFINITY,
            bogie: f64::NEG_INFINITY,
            side: f64::NEG_INFINITY,
        };
        Self {
            p0,
            filters,
            wheels: std::array::from_fn(|_| WheelResponse {
                d_max: f64::NEG_INFINITY,
                d_max_filtered: f64::NEG_INFINITY,
                min_load: f64::INFINITY,
                ..Default::default()
            }),
            open_lift: [None; 8],
            sides: [low; 2],
            sides_filtered: [low; 2],
            average_from,
            sum_d: [0.0; 8],
            n_avg: 0,
            roll: 0.0,
            lateral: 0.0,
            stops: [Vec::new(), Vec::new()],
            open_stop: [None; 2],
            stop_max: [0.0; 2],
            last: None,
        }
    }

    /// Start the wheel-load filters settled on `loads` (N) instead of P₀:
    /// for a run that starts from an equilibrium under loads.
    pub fn settle_filters(&mut self, loads: &[f64; 8]) {
        for (f, &p) in self.filters.iter_mut().zip(loads) {
            f.reset(p);
        }
    }

    /// Whether a wheel is off the rail at the last sample (a lift-off
    /// interval open).
    pub fn lifted_now(&self) -> bool {
        self.open_lift.iter().any(Option::is_some)
    }

    pub fn push(&mut self, s: &Sample) {
        // the filter's undershoot after a lift-off cannot make a load negative: D ≤ 1
        let filtered: [f64; 8] =
            std::array::from_fn(|i| self.filters[i].step(s.wheel_loads[i]).max(0.0));
        let d = d_of(&s.wheel_loads, &self.p0);
        let df = d_of(&filtered, &self.p0);
        for i in 0..8 {
            let w = &mut self.wheels[i];
            w.d_max = w.d_max.max(d[i]);
            if df[i] > w.d_max_filtered {
                w.d_max_filtered = df[i];
                w.t_max_filtered = s.t;
            }
            w.min_load = w.min_load.min(s.wheel_loads[i]);
            let lifted = s.wheel_loads[i] <= 0.0;
            match (lifted, self.open_lift[i]) {
                (true, None) => self.open_lift[i] = Some(s.t),
                (false, Some(t0)) => {
                    w.lift_offs.push(Interval {
                        start: t0,
                        end: s.t,
                    });
                    self.open_lift[i] = None;
                }
                _ => {}
            }
        }
        for (side, left) in [true, false].into_iter().enumerate() {
            self.sides[side] = self.sides[side].max(&DMetrics::of_side(&d, left));
            self.sides_filtered[side] =
                self.sides_filtered[side].max(&DMetrics::of_side(&df, left));
        }
        if self.average_from.is_some_and(|t0| s.t >= t0) {
            self.sum_d.iter_mut().zip(df).for_each(|(a, x)| *a += x);
            self.n_avg += 1;
        }
        if s.body_roll.abs() > self.roll.abs() {
            self.roll = s.body_roll;
        }
        if s.body_lateral.abs() > self.lateral.abs() {
            self.lateral = s.body_lateral;
        }
        for f in 0..2 {
            if s.stop_deflection[f].abs() > self.stop_max[f].abs() {
                self.stop_max[f] = s.stop_deflection[f];
            }
            match (s.stop_contact[f], self.open_stop[f]) {
                (true, None) => self.open_stop[f] = Some(s.t),
                (false, Some(t0)) => {
                    self.stops[f].push(Interval {
                        start: t0,
                        end: s.t,
                    });
                    self.open_stop[f] = None;
                }
                _ => {}
            }
        }
        self.last = Some(*s);
    }

    /// Start the evaluation window: forget the extremes, events and averages
    /// so far but keep the filters running (the settle phase before an
    /// encounter warms the filters up without counting toward D_max).
    pub fn start_window(&mut self) {
        let fresh = Self::new(self.p0, 1.0, self.average_from);
        let filters = self.filters;
        *self = Self { filters, ..fresh };
    }

    /// Close open intervals at the last sample and assemble the response.
    pub fn finish(mut self) -> Response {
        let t_end = self.last.map_or(0.0, |s| s.t);
        for i in 0..8 {
            if let Some(t0) = self.open_lift[i].take() {
                self.wheels[i].lift_offs.push(Interval {
                    start: t0,
                    end: t_end,
                });
            }
            let w = &mut self.wheels[i];
            w.lift_off_duration = w.lift_offs.iter().map(Interval::duration).sum();
        }
        for f in 0..2 {
            if let Some(t0) = self.open_stop[f].take() {
                self.stops[f].push(Interval {
                    start: t0,
                    end: t_end,
                });
            }
        }
        let n = self.n_avg as f64;
        Response {
            filter: FILTER_DESCRIPTION,
            static_loads: self.p0,
            d_max: DMetrics::worse(&self.sides[0], &self.sides[1]),
            d_max_filtered: DMetrics::worse(&self.sides_filtered[0], &self.sides_filtered[1]),
            sides: self.sides,
            sides_filtered: self.sides_filtered,
            wheels: self.wheels,
            mean_d: (self.n_avg > 0).then(|| self.sum_d.map(|s| s / n)),
            body_roll_max: self.roll,
            body_lateral_max: self.lateral,
            bump_stop_contacts: self.stops,
            bump_stop_max_deflection: self.stop_max,
            final_loads: self.last.map_or(self.p0, |s| s.wheel_loads),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |H(f_c)| = 1/√2 for a Butterworth filter at its cut-off (definition),
    /// DC gain 1; measured on a sampled sine after the transient.
    #[test]
    fn butterworth_gain_at_cutoff_is_minus_3db() {
        let fs = 5000.0;
        let amplitude = |f: f64| {
            let mut filt = Butterworth2::lowpass(20.0, fs);
            let mut peak: f64 = 0.0;
            for n in 0..(fs as usize * 4) {
                let y = filt.step((2.0 * std::f64::consts::PI * f * n as f64 / fs).sin());
                if n > fs as usize * 2 {
                    peak = peak.max(y.abs());
                }
            }
            peak
        };
        assert!((amplitude(20.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 2e-3);
        assert!(amplitude(1.0) > 0.999);
        assert!(amplitude(200.0) < 0.011); // −40 dB/decade: (20/200)² = 0.01
        let mut f = Butterworth2::lowpass(20.0, fs);
        f.reset(3.0);
        assert!((f.step(3.0) - 3.0).abs() < 1e-12);
    }
}

#[cfg(test)]
mod tracker_tests {
    use super::*;

    fn sample(t: f64, loads: [f64; 8]) -> Sample {
        Sample {
            t,
            wheel_loads: loads,
            body_roll: 0.0,
            body_lateral: 0.0,
            stop_deflection: [0.0; 2],
            stop_contact: [false; 2],
        }
    }

    /// A wheel load of zero between t = 1.0 and 1.5 s (sampled at 0.1 s) is
    /// one lift-off of 0.5 s with D = 1; D of the others from 1 − P/P₀;
    /// the side average is the mean of the side's four D (definition, `physics.md` §6).
    #[test]
    fn lift_off_interval_and_metrics() {
        let p0 = [100.0; 8];
        let mut tr = ResponseTracker::new(p0, 0.1, None);
        for n in 0..30 {
            let t = n as f64 * 0.1;
            let mut l = [100.0, 60.0, 100.0, 80.0, 100.0, 80.0, 100.0, 80.0];
            if (10..15).contains(&n) {
                l[1] = 0.0;
            }
            tr.push(&sample(t, l));
        }
        let r = tr.finish();
        assert_eq!(r.wheels[1].lift_offs.len(), 1);
        let i = r.wheels[1].lift_offs[0];
        assert!((i.start - 1.0).abs() < 1e-12 && (i.end - 1.5).abs() < 1e-12);
        assert!((r.wheels[1].lift_off_duration - 0.5).abs() < 1e-12);
        assert_eq!(r.wheels[1].d_max, 1.0);
        assert!((r.sides[1].side - (1.0 + 0.2 * 3.0) / 4.0).abs() < 1e-12);
        assert!((r.sides[1].bogie - 0.6).abs() < 1e-12);
        assert_eq!(r.d_max.wheel, 1.0);
        assert!(r.lifted_off());
    }
}
