//! From a record of the climatology to the parameters of the product's
//! vortex (`physics.md` §2–3): V_max, R_c, V_m, the profile. Every rule is a
//! field of [`VortexRules`] with its default and source, and `docs/risk.md`
//! states them.
//!
//! - **V_max** is drawn uniformly within the 3-second-gust range of the
//!   record's class on the Enhanced Fujita scale (NOAA/NWS Storm Prediction
//!   Center, "The Enhanced Fujita Scale", in force from 1 February 2007):
//!   EF0 65–85, EF1 86–110, EF2 111–135, EF3 136–165, EF4 166–200, EF5 > 200
//!   mph (EF5's upper end: [`VortexRules::ef5_upper_mph`]). Ratings before
//!   February 2007 are on the Fujita scale; by default they use the same EF
//!   ranges (the EF scale was built as the damage-to-wind correlation of the
//!   F classes, and the SPC did not re-rate old records), or, with
//!   `pre_2007_scale: "fujita"`, Fujita's own fastest-quarter-mile ranges
//!   (F0 40–72, F1 73–112, F2 113–157, F3 158–206, F4 207–260, F5 261–318
//!   mph; Fujita 1971, SMRP 91). The gust, a ground-relative 3-s wind at
//!   about 10 m, is taken as the product's V_max = max V_t + V_m times
//!   [`VortexRules::gust_to_vmax`] (default 1).
//! - **R_c**: the record's width is the damage path width, the band where
//!   the wind reached damaging speed. R_c is the core radius for which the
//!   wind V_m + V_t(r) falls to [`VortexRules::damage_wind_ms`] (default
//!   29 m/s, the EF0 lower bound of 65 mph) at r = width/2, with the
//!   product's profile ([`crate::ops::assess::wind_radius`]); when V_max
//!   does not exceed that wind, R_c = width/2. Widths of 0 (unrecorded) are
//!   [`VortexRules::min_width_m`]. R_c is kept in [min_core_radius_m,
//!   max_core_radius_m].
//! - **V_m**: the record has no translation speed. Default 15 m/s for every
//!   tornado (the typical forward speed of US tornadoes, 10–20 m/s;
//!   configurable), at most [`VortexRules::max_ct`] · V_max.
//! - **Lengths** of 0 are [`VortexRules::min_length_m`]; a record without a
//!   direction draws one from the records that have one.

use crate::ops::assess::wind_radius;
use crate::physics::vortex::VortexModel;
use crate::risk::climatology::PathSample;
use serde::{Deserialize, Serialize};

/// m/s per mph (exact).
pub const MS_PER_MPH: f64 = 0.44704;

/// EF 3-s gust ranges, mph, classes 0–5 (EF5's upper end is configurable).
pub const EF_RANGES_MPH: [(f64, f64); 6] = [
    (65.0, 85.0),
    (86.0, 110.0),
    (111.0, 135.0),
    (136.0, 165.0),
    (166.0, 200.0),
    (201.0, f64::NAN),
];
/// Fujita's fastest-quarter-mile ranges, mph, classes F0–F5.
pub const F_RANGES_MPH: [(f64, f64); 6] = [
    (40.0, 72.0),
    (73.0, 112.0),
    (113.0, 157.0),
    (158.0, 206.0),
    (207.0, 260.0),
    (261.0, 318.0),
];

/// The scale whose ranges rate the records before February 2007.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Pre2007Scale {
    #[default]
    Enhanced,
    Fujita,
}

/// The rules from a record to a vortex; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VortexRules {
    pub pre_2007_scale: Pre2007Scale,
    /// Upper end of EF5, mph (the EF scale gives none; 250 mph is above the
    /// highest estimated tornado wind at 10 m).
    pub ef5_upper_mph: f64,
    pub gust_to_vmax: f64,
    pub damage_wind_ms: f64,
    pub min_width_m: f64,
    pub min_length_m: f64,
    pub min_core_radius_m: f64,
    pub max_core_radius_m: f64,
    pub translation_speed_ms: f64,
    /// c_t = V_m / V_max at most this.
    pub max_ct: f64,
    pub model: VortexModel,
}

impl Default for VortexRules {
    fn default() -> Self {
        VortexRules {
            pre_2007_scale: Pre2007Scale::Enhanced,
            ef5_upper_mph: 250.0,
            gust_to_vmax: 1.0,
            damage_wind_ms: 29.0,
            min_width_m: 10.0,
            min_length_m: 100.0,
            min_core_radius_m: 5.0,
            max_core_radius_m: 2000.0,
            translation_speed_ms: 15.0,
            max_ct: 0.5,
            model: VortexModel::BurgersRott,
        }
    }
}

/// A vortex as the simulation places it (before its position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VortexParams {
    pub magnitude: u8,
    pub v_max_ms: f64,
    pub v_m_ms: f64,
    pub core_radius_m: f64,
    pub length_m: f64,
    pub heading_deg: f64,
    pub model: VortexModel,
}

impl VortexParams {
    /// V_tmax = V_max − V_m.
    pub fn v_tmax(&self) -> f64 {
        self.v_max_ms - self.v_m_ms
    }

    /// The peak wind a point at distance `d` from the path sees while the
    /// vortex passes: V_m + V_tmax · V̂(max(d, R_c)/R_c) (translation and
    /// swirl aligned, the side where they add; inside the core the point
    /// sees the core's edge pass).
    pub fn peak_wind(&self, d: f64) -> f64 {
        let s = (d / self.core_radius_m).max(1.0);
        self.v_m_ms + self.v_tmax() * self.model.v_hat(s)
    }

    /// The distance from the path within which the peak wind reaches `u`
    /// (0 when V_max < u).
    pub fn reach(&self, u: f64) -> f64 {
        if self.v_max_ms < u {
            return 0.0;
        }
        wind_radius(
            self.model,
            self.core_radius_m,
            self.v_tmax(),
            self.v_m_ms,
            u,
        )
        .0
        .max(self.core_radius_m)
    }
}

impl VortexRules {
    /// The 3-s gust range of class `m`, m/s, for a record on the EF scale
    /// (`enhanced`) or before it.
    pub fn range_ms(&self, m: u8, enhanced: bool) -> (f64, f64) {
        let table = if enhanced || self.pre_2007_scale == Pre2007Scale::Enhanced {
            EF_RANGES_MPH
        } else {
            F_RANGES_MPH
        };
        let (lo, hi) = table[m.min(5) as usize];
        let hi = if hi.is_nan() { self.ef5_upper_mph } else { hi };
        (lo * MS_PER_MPH, hi * MS_PER_MPH)
    }

    /// The vortex of `sample`, with `magnitude` its class (the record's, or
    /// one drawn for a −9), `heading_deg` its direction, `u` ∈ [0, 1) the
    /// position of V_max in its class range.
    pub fn vortex(
        &self,
        sample: &PathSample,
        magnitude: u8,
        heading_deg: f64,
        u: f64,
    ) -> VortexParams {
        let (lo, hi) = self.range_ms(magnitude, sample.enhanced);
        let v_max = (lo + u * (hi - lo)) * self.gust_to_vmax;
        let v_m = self.translation_speed_ms.min(self.max_ct * v_max);
        let half_width = sample.width_m.max(self.min_width_m) / 2.0;
        let (s_damage, _) = wind_radius(self.model, 1.0, v_max - v_m, v_m, self.damage_wind_ms);
        let core = if v_max > self.damage_wind_ms && s_damage > 1.0 {
            half_width / s_damage
        } else {
            half_width
        };
        VortexParams {
            magnitude,
            v_max_ms: v_max,
            v_m_ms: v_m,
            core_radius_m: core.clamp(self.min_core_radius_m, self.max_core_radius_m),
            length_m: sample.length_m.max(self.min_length_m),
            heading_deg,
            model: self.model,
        }
    }
}
