//! Transposition: simulated tornado `i` of a run, drawn from its own random
//! stream — ChaCha8 seeded with the run's seed, stream `i` — so that it is
//! the same whatever thread draws it and in whatever order.
//!
//! The draws, in this order: a record of the climatology (uniform), for a
//! magnitude −9 a class from a record of known magnitude, for a record
//! without direction a direction from a record with one, the position of
//! V_max in its class range (uniform), the start point (uniform over the
//! box), then the radar's draws (detection, two Gaussian position errors by
//! Box–Muller) whether or not the rule is applied.

use crate::ops::geo::Enu;
use crate::risk::climatology::Climatology;
use crate::risk::crossing::PlacedTornado;
use crate::risk::params::VortexRules;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The climatology as the sampler draws from it.
#[derive(Debug)]
pub struct Sampler<'a> {
    pub climatology: &'a Climatology,
    pub rules: &'a VortexRules,
    /// The box tornadoes start in, [e_min, n_min, e_max, n_max], m.
    pub bbox: [f64; 4],
    /// Indexes of the records with a known magnitude, and with a direction.
    known_magnitude: Vec<usize>,
    with_heading: Vec<usize>,
}

/// One simulated tornado with the radar's draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    pub tornado: PlacedTornado,
    /// Uniform in [0, 1): detected when below p.
    pub detection_u: f64,
    /// Standard normal position errors (east, north).
    pub error: [f64; 2],
}

impl<'a> Sampler<'a> {
    /// A sampler over `bbox`, or why the climatology cannot be drawn from.
    pub fn new(
        climatology: &'a Climatology,
        rules: &'a VortexRules,
        bbox: [f64; 4],
    ) -> Result<Self, String> {
        let s = &climatology.samples;
        let known_magnitude: Vec<usize> =
            (0..s.len()).filter(|&i| s[i].magnitude.is_some()).collect();
        let with_heading: Vec<usize> = (0..s.len())
            .filter(|&i| s[i].heading_deg.is_some())
            .collect();
        if known_magnitude.is_empty() || with_heading.is_empty() {
            return Err(
                "the climatology needs records with a magnitude and with a direction".into(),
            );
        }
        Ok(Sampler {
            climatology,
            rules,
            bbox,
            known_magnitude,
            with_heading,
        })
    }

    /// The box's area, m².
    pub fn area_m2(&self) -> f64 {
        (self.bbox[2] - self.bbox[0]) * (self.bbox[3] - self.bbox[1])
    }

    /// Tornado `index` of the run seeded `seed`.
    pub fn draw(&self, seed: u64, index: u64) -> Draw {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index);
        let samples = &self.climatology.samples;
        let sample = &samples[rng.random_range(0..samples.len())];
        let magnitude = match sample.magnitude {
            Some(m) => m,
            None => samples[self.known_magnitude[rng.random_range(0..self.known_magnitude.len())]]
                .magnitude
                .unwrap_or(0),
        };
        let heading = match sample.heading_deg {
            Some(h) => h,
            None => samples[self.with_heading[rng.random_range(0..self.with_heading.len())]]
                .heading_deg
                .unwrap_or(0.0),
        };
        let vortex = self
            .rules
            .vortex(sample, magnitude, heading, rng.random::<f64>());
        let b = self.bbox;
        let start = Enu::new(
            b[0] + rng.random::<f64>() * (b[2] - b[0]),
            b[1] + rng.random::<f64>() * (b[3] - b[1]),
        );
        let detection_u = rng.random::<f64>();
        let (u1, u2) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        Draw {
            tornado: PlacedTornado { vortex, start },
            detection_u,
            error: [radius * angle.cos(), radius * angle.sin()],
        }
    }
}
