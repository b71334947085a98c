//! From one vortex track to the affected sections, their windows and their
//! recommendations (`operations.md` §2–3). Pure: the caller loads the
//! network snapshot and stores the result.
//!
//! The snapshot is assessed as an [`IndexedNetwork`], its sections' R*-tree
//! built once, so that a service can keep it for every track until the
//! master data changes. Within one assessment an [`Evaluator`] runs each
//! distinct RTRI case once.

use crate::ops::config::DecisionConfig;
use crate::ops::corridor::{Corridor, Passage, PredictedPath};
use crate::ops::data_issue::{DataIssue, apply_safety_rule};
use crate::ops::evaluate::policy::sheltered;
use crate::ops::evaluate::{EvaluationMemo, Evaluator, SectionEvaluation, StockRef};
use crate::ops::geo::{LatLon, LocalFrame, metres_per_degree};
use crate::ops::line::{Line, Section, SectionProperties};
use crate::ops::section_index::SectionIndex;
use crate::ops::track::{TrackStatus, VortexTrack};
use crate::ops::track_parts::{TrackParts, timed_path};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::vortex::VortexModel;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Deref;
use time::{Duration, OffsetDateTime};
use utoipa::ToSchema;

/// A stored version of a document, as a decision cites it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DataVersion {
    pub id: String,
    pub version: i64,
    pub content_hash: String,
}

/// A line as stored, with its version.
#[derive(Debug, Clone)]
pub struct LineSnapshot {
    pub version: DataVersion,
    pub line: Line,
}

/// The master data a track is assessed against.
#[derive(Debug, Clone, Default)]
pub struct Network {
    pub lines: Vec<LineSnapshot>,
    pub rolling_stock: BTreeMap<String, (DataVersion, RollingStock)>,
}

/// A network with its sections' spatial index, built once and shared by
/// every track assessed against it; dereferences to the [`Network`].
pub struct IndexedNetwork {
    network: Network,
    /// (line, section) positions in `network`, in the index's order.
    sections: Vec<(usize, usize)>,
    index: SectionIndex,
}

impl IndexedNetwork {
    /// Index every section of `network`.
    pub fn new(network: Network) -> Self {
        let sections: Vec<(usize, usize)> = network
            .lines
            .iter()
            .enumerate()
            .flat_map(|(l, line)| (0..line.line.features.len()).map(move |s| (l, s)))
            .collect();
        let index = SectionIndex::build(sections.iter().map(|&(l, s)| {
            network.lines[l].line.features[s]
                .geometry
                .coordinates
                .as_slice()
        }));
        IndexedNetwork {
            network,
            sections,
            index,
        }
    }

    /// The sections whose bounding boxes meet a [lon, lat] box, with
    /// their lines (candidates: the caller tests the geometry).
    pub fn sections_within(
        &self,
        bounds: &[[f64; 2]; 2],
    ) -> impl Iterator<Item = (&LineSnapshot, &Section)> + '_ {
        self.index
            .within(bounds)
            .into_iter()
            .map(|i| self.section(i))
    }

    /// The sections whose bounding boxes meet a [lon, lat] box or come
    /// within `radius_m` of one of `points`, each once, with their lines
    /// (candidates: the caller tests the geometry).
    pub fn sections_within_or_near(
        &self,
        bounds: &[[f64; 2]; 2],
        points: &[LatLon],
        radius_m: f64,
    ) -> impl Iterator<Item = (&LineSnapshot, &Section)> + '_ {
        let mut found = self.index.within(bounds);
        if !points.is_empty() {
            found.extend(self.index.near(points, radius_m));
            found.sort_unstable();
            found.dedup();
        }
        found.into_iter().map(|i| self.section(i))
    }

    /// The `i`-th section in index order, with its line.
    fn section(&self, i: usize) -> (&LineSnapshot, &Section) {
        let (l, s) = self.sections[i];
        let line = &self.network.lines[l];
        (line, &line.line.features[s])
    }
}

impl From<Network> for IndexedNetwork {
    fn from(network: Network) -> Self {
        IndexedNetwork::new(network)
    }
}

impl Deref for IndexedNetwork {
    type Target = Network;

    fn deref(&self) -> &Network {
        &self.network
    }
}

/// The corridor of a track, as computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CorridorReport {
    pub horizon_s: f64,
    /// The wind speed the corridor was sized for: V_d, or the configured
    /// unknown-V_max design wind when the track has none.
    pub sizing_wind_ms: f64,
    #[schema(value_type = String)]
    pub model: VortexModel,
    pub core_radius_m: f64,
    /// Radius at which the vortex wind falls below the wind of concern.
    pub wind_radius_m: f64,
    pub position_uncertainty_m: f64,
    pub uncertainty_growth_ms: f64,
    /// r(T_h), the widest disc.
    pub max_radius_m: f64,
    /// Predicted path used (straight extrapolation or the track's points).
    pub path: String,
    pub notes: Vec<String>,
}

/// When a section is inside the corridor, and its decision window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SectionWindow {
    /// First and last lead time inside the moving disc, s after observation.
    pub tau_in_s: f64,
    pub tau_out_s: f64,
    /// Closest distance of the section to the predicted centre, m.
    pub closest_m: f64,
    /// observed_at + τ_in − lead margin.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub start: OffsetDateTime,
    /// observed_at + τ_out + hold (for a dissipated vortex, at most observed_at + hold).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub end: OffsetDateTime,
}

/// One affected section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SectionAssessment {
    pub section_id: String,
    pub section_name: String,
    pub line: DataVersion,
    pub line_speed_kmh: f64,
    pub window: SectionWindow,
    pub evaluation: SectionEvaluation,
    /// The rolling stock versions the evaluation used.
    pub rolling_stock: Vec<DataVersion>,
    /// What is wrong with the data the decision rests on (`operations.md`
    /// §5); named among the reasons too, and the decision is not CONTINUE
    /// (unless sheltered). Absent when nothing is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub data_issues: Vec<DataIssue>,
}

/// A section near the corridor where a standing train would be safe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct HoldingPlace {
    pub section_id: String,
    pub section_name: String,
    pub line_id: String,
    /// Closest distance to the predicted centre over the horizon, m.
    pub closest_m: f64,
}

/// Everything a track gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackAssessment {
    /// V_d, None when the track has no V_max.
    pub design_wind_speed_ms: Option<f64>,
    pub corridor: CorridorReport,
    pub sections: Vec<SectionAssessment>,
    pub holding_places: Vec<HoldingPlace>,
    /// What is wrong with the track (its parts disagree, `operations.md`
    /// §5): every section's decision names it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub data_issues: Vec<DataIssue>,
}

/// The radius at which V_t(r) + V_m falls below the wind of concern
/// (`operations.md` §2.2), for r ≥ R_c where every profile decreases. When
/// the translation alone reaches the wind of concern, the radius where the
/// swirl falls to 10 % of its maximum is used instead, and said.
pub fn wind_radius(
    model: VortexModel,
    core_radius_m: f64,
    v_tmax: f64,
    v_m: f64,
    wind_of_concern: f64,
) -> (f64, Option<String>) {
    let (target, note) = if v_m >= wind_of_concern {
        (
            0.1 * v_tmax,
            Some(format!(
                "the translation speed {v_m} m/s alone reaches the wind of concern; the wind radius is where the swirl falls to 10 % of its maximum"
            )),
        )
    } else {
        (wind_of_concern - v_m, None)
    };
    if v_tmax <= target {
        return (0.0, note);
    }
    // V̂ decreases from 1 at s = 1; bisection on s (to 1e-9 relative).
    let f = |s: f64| v_tmax * model.v_hat(s) - target;
    let (mut lo, mut hi) = (1.0, 2.0);
    while f(hi) > 0.0 && hi < 1e7 {
        lo = hi;
        hi *= 2.0;
    }
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    (hi * core_radius_m, note)
}

/// Assess `track` against `network`. The track has been validated.
pub fn assess(
    track: &VortexTrack,
    network: &IndexedNetwork,
    config: &DecisionConfig,
) -> TrackAssessment {
    assess_memoised(track, network, config, EvaluationMemo::default()).0
}

/// [`assess`], starting from the RTRI results of earlier assessments in
/// `memo` and returning it with this one's added. `memo` must come from
/// assessments against the same network and configuration at the same
/// design wind speed ([`VortexTrack::design_wind_speed`]); the result is
/// then the same as [`assess`]'s, bit for bit.
pub fn assess_memoised(
    track: &VortexTrack,
    network: &IndexedNetwork,
    config: &DecisionConfig,
    memo: EvaluationMemo,
) -> (TrackAssessment, EvaluationMemo) {
    let frame = LocalFrame::new(track.centre.into());
    let design = track.design_wind_speed(config.vmax_uncertainty);
    let (corridor, mut report) = corridor_for(track, design, config);
    let parts = TrackParts::of(track, &frame, &corridor, config.track_parts_rule);
    report.path = parts.describe(track.path.len());
    let issues = [parts.issues(), unknown_motion(track)].concat();
    let found = locate(track, network, &frame, &parts, &corridor, config);

    let mut evaluator = Evaluator::resume(design, config, memo);
    let (running, standing): (Vec<_>, Vec<_>) = found
        .iter()
        .partition(|(_, f)| matches!(f, Found::Affected(_)));
    let stock_of = |(i, _): &&(usize, Found)| stored_stock(network.section(*i).1, network);
    evaluator.prefetch(
        running.iter().flat_map(stock_of),
        standing.iter().flat_map(stock_of),
    );
    let mut affected = Vec::new();
    let mut holding = Vec::new();
    for (i, found) in found {
        let (line, section) = network.section(i);
        let stock = resolve_stock(section, network);
        match found {
            Found::Affected(p) => {
                let versions = stock_versions(section, network);
                let mut evaluation = evaluator.section(&section.properties, &stock);
                apply_safety_rule(&mut evaluation, &issues, sheltered(&section.properties));
                let mut assessment =
                    section_assessment(track, line, section, &p, evaluation, versions, config);
                assessment.data_issues.clone_from(&issues);
                affected.push(assessment);
            }
            Found::Near(closest_m) => {
                if design.is_some() && evaluator.standing_safe(&section.properties, &stock) {
                    holding.push(HoldingPlace {
                        section_id: section.id.clone(),
                        section_name: section.properties.name.clone(),
                        line_id: line.version.id.clone(),
                        closest_m,
                    });
                }
            }
        }
    }
    let assessment = TrackAssessment {
        design_wind_speed_ms: design,
        corridor: report,
        sections: affected,
        holding_places: holding,
        data_issues: issues,
    };
    (assessment, evaluator.into_memo())
}

/// The issue of a track without a motion (`operations.md` §5): named by
/// every decision, none CONTINUE unless sheltered.
fn unknown_motion(track: &VortexTrack) -> Vec<DataIssue> {
    track
        .motion_unknown_up_to_ms
        .map(|u| DataIssue {
            kind: crate::ops::data_issue::DataIssueKind::MotionUnknown,
            pointer: Some("/motion".into()),
            description: format!(
                "the radar gave no motion: the corridor covers every motion up to {u} m/s"
            ),
        })
        .into_iter()
        .collect()
}

/// What the geometry found for a candidate section.
enum Found {
    /// Inside the corridor: its window.
    Affected(Passage),
    /// Outside the corridor but inside the holding-place search's wider
    /// one: its closest distance, m.
    Near(f64),
}

/// Every candidate section from the spatial index (the boxes about the
/// timed paths and the discs of `parts`), with what the exact geometry
/// finds for it: inside the union corridor, or near it for holding places.
fn locate(
    track: &VortexTrack,
    network: &IndexedNetwork,
    frame: &LocalFrame,
    parts: &TrackParts,
    corridor: &Corridor,
    config: &DecisionConfig,
) -> Vec<(usize, Found)> {
    let search = corridor.max_radius() + config.holding_search_m;
    let mut candidates = network.index.within(&search_box(
        track.centre.into(),
        &parts.paths,
        corridor,
        search,
    ));
    let discs: Vec<LatLon> = parts.discs.iter().map(|d| d.centre).collect();
    // every disc's radius is at most r(T_h)
    candidates.extend(network.index.near(&discs, search));
    candidates.sort_unstable();
    candidates.dedup();
    candidates
        .into_par_iter()
        .filter_map(|i| {
            let coordinates = &network.section(i).1.geometry.coordinates;
            match parts.passage(corridor, frame, coordinates) {
                Some(p) => Some((i, Found::Affected(p))),
                None => parts
                    .reach(corridor, config.holding_search_m, frame, coordinates)
                    .map(|c| (i, Found::Near(c))),
            }
        })
        .collect()
}

/// The predicted path of the centre in the local plane about the observed
/// centre: the track's timed path ([`timed_path`]).
pub fn predicted_path(track: &VortexTrack, frame: &LocalFrame) -> PredictedPath {
    timed_path(track, frame)
}

/// The corridor of `track` at design wind speed `design` (§2.2), and its report.
pub fn corridor_for(
    track: &VortexTrack,
    design: Option<f64>,
    config: &DecisionConfig,
) -> (Corridor, CorridorReport) {
    let mut notes = Vec::new();
    let sizing = design.unwrap_or_else(|| {
        notes.push(format!(
            "no v_max_ms: corridor sized for {} m/s and every section in it is STOP",
            config.unknown_vmax_design_ms
        ));
        config.unknown_vmax_design_ms
    });
    let model = track.model.unwrap_or(config.default_model);
    let core_radius = track.core_radius_m.unwrap_or(config.default_core_radius_m);
    let v_m = track.motion.speed_ms;
    let (r_wind, note) = wind_radius(
        model,
        core_radius,
        (sizing - v_m).max(0.0),
        v_m,
        config.wind_of_concern_ms,
    );
    notes.extend(note);
    let growth = config.uncertainty_growth_ms + track.motion_unknown_up_to_ms.unwrap_or(0.0);
    if let Some(u) = track.motion_unknown_up_to_ms {
        notes.push(format!(
            "motion unknown: the corridor grows by σ + {u} m/s, every motion up to {u} m/s"
        ));
    }
    let corridor = Corridor {
        horizon_s: config.horizon_s,
        wind_radius_m: r_wind,
        position_uncertainty_m: config.position_uncertainty_m,
        uncertainty_growth_ms: growth,
    };
    let report = CorridorReport {
        horizon_s: config.horizon_s,
        sizing_wind_ms: sizing,
        model,
        core_radius_m: core_radius,
        wind_radius_m: r_wind,
        position_uncertainty_m: config.position_uncertainty_m,
        uncertainty_growth_ms: growth,
        max_radius_m: corridor.max_radius(),
        path: String::new(),
        notes,
    };
    (corridor, report)
}

/// A [lon, lat] box that holds every disc of the corridor widened by
/// `reach`, from path samples every 100 s or less (conservative: degree
/// lengths at the box's most poleward latitude, 5 % margin).
pub fn search_box(
    centre: LatLon,
    paths: &[PredictedPath],
    corridor: &Corridor,
    reach: f64,
) -> [[f64; 2]; 2] {
    let steps = (corridor.horizon_s / 100.0).ceil().max(1.0) as usize;
    let (mut e0, mut e1, mut n0, mut n1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut max_speed = 0.0_f64;
    for path in paths {
        for k in 0..=steps {
            let tau = corridor.horizon_s * k as f64 / steps as f64;
            let p = path.at(tau);
            e0 = e0.min(p.east);
            e1 = e1.max(p.east);
            n0 = n0.min(p.north);
            n1 = n1.max(p.north);
        }
        max_speed = max_speed.max(path.max_speed());
    }
    // between samples the centre moves at most max_speed × 100 s / 2
    let slack = 1.05 * (reach + max_speed * corridor.horizon_s / steps as f64);
    let lat_extent = (n0.abs().max(n1.abs()) + slack) / 111_000.0;
    let (m_lat, m_lon) = metres_per_degree(centre.lat_deg.abs() + lat_extent);
    [
        [
            centre.lon_deg + (e0 - slack) / m_lon,
            centre.lat_deg + (n0 - slack) / m_lat,
        ],
        [
            centre.lon_deg + (e1 + slack) / m_lon,
            centre.lat_deg + (n1 + slack) / m_lat,
        ],
    ]
}

fn resolve_stock<'n>(section: &'n Section, network: &'n Network) -> Vec<StockRef<'n>> {
    section
        .properties
        .rolling_stock
        .iter()
        .map(|id| (id.as_str(), network.rolling_stock.get(id).map(|(_, v)| v)))
        .collect()
}

/// The section with each stored type that runs there (missing ones are absent).
fn stored_stock<'n>(
    section: &'n Section,
    network: &'n Network,
) -> impl Iterator<Item = (&'n SectionProperties, &'n RollingStock)> {
    section
        .properties
        .rolling_stock
        .iter()
        .filter_map(|id| network.rolling_stock.get(id))
        .map(|(_, vehicle)| (&section.properties, vehicle))
}

/// The stored versions of the rolling stock a section names (missing ones are absent).
fn stock_versions(section: &Section, network: &Network) -> Vec<DataVersion> {
    section
        .properties
        .rolling_stock
        .iter()
        .filter_map(|id| network.rolling_stock.get(id).map(|(v, _)| v.clone()))
        .collect()
}

fn section_assessment(
    track: &VortexTrack,
    line: &LineSnapshot,
    section: &Section,
    p: &Passage,
    mut evaluation: SectionEvaluation,
    versions: Vec<DataVersion>,
    config: &DecisionConfig,
) -> SectionAssessment {
    let seconds = Duration::seconds_f64;
    let mut end = track.observed_at + seconds(p.tau_out_s + config.hold_s);
    if track.status == TrackStatus::Dissipated {
        end = end.min(track.observed_at + seconds(config.hold_s));
    }
    let window = SectionWindow {
        tau_in_s: p.tau_in_s,
        tau_out_s: p.tau_out_s,
        closest_m: p.closest_m,
        start: truncate_ms(track.observed_at + seconds(p.tau_in_s - config.lead_margin_s)),
        end: truncate_ms(end),
    };
    if track.status == TrackStatus::Dissipated {
        evaluation.reasons.push(format!(
            "the vortex has dissipated: the window ends at most {} s after the observation",
            config.hold_s
        ));
    }
    SectionAssessment {
        section_id: section.id.clone(),
        section_name: section.properties.name.clone(),
        line: line.version.clone(),
        line_speed_kmh: section.properties.line_speed_kmh,
        window,
        evaluation,
        rolling_stock: versions,
        data_issues: Vec::new(),
    }
}

/// Times are kept to the millisecond (both databases store that exactly).
fn truncate_ms(t: OffsetDateTime) -> OffsetDateTime {
    t.replace_nanosecond(t.nanosecond() / 1_000_000 * 1_000_000)
        .unwrap_or(t)
}
