//! The verdicts on synthetic curves drawn as the paper describes them (or
//! not): the checks, their parts and loci, the notes and the findings.

use crate::physics::coefficients::Structure;
use crate::study::grid::{BASIC, Parameter, Point, Value};
use crate::study::paper::Kind;
use crate::study::row::Row;
use crate::study::row::RunInputs;
use crate::study::verdicts::check::{Check, Finding, Locus, Verdict, check};
use crate::study::verdicts::data::{CurveData, FigureData, StudyData};
use crate::study::verdicts::findings::{STATEMENTS, finding1, finding2, finding6, finding9};
use crate::study::verdicts::measure::{asymmetry, grows, maximum, minimum, relative_spread};
use crate::study::verdicts::notes::data_notes;

fn row(p: Point, d_max: f64, daf: f64) -> Row {
    let mut r = Row::inputs(
        &p,
        &RunInputs {
            vehicle: "v".into(),
            coefficients: "c".into(),
            structure: Structure::Flat,
            step_s: 1e-3,
        },
    );
    r.status = crate::study::row::OK.into();
    r.d_max = Some(d_max);
    r.daf = Some(daf);
    r.d_s = Some(d_max / daf);
    r.lift_off = Some(d_max >= 1.0);
    r
}

/// A curve of `parameter` through `xs` with D_max = f(x), DAF = g(x).
fn curve(
    parameter: Parameter,
    xs: &[f64],
    f: impl Fn(f64) -> f64,
    g: impl Fn(f64) -> f64,
) -> CurveData {
    CurveData {
        label: "c".into(),
        varied: parameter,
        rows: xs
            .iter()
            .map(|&x| row(BASIC.with(parameter, Value::Number(x)).unwrap(), f(x), g(x)))
            .collect(),
    }
}

fn one(id: &str, c: CurveData) -> Vec<FigureData> {
    vec![FigureData {
        id: id.into(),
        curves: vec![c],
    }]
}

/// Verdict from the checks alone.
#[test]
fn verdict_follows_the_checks() {
    let c = |holds: Option<bool>| check(String::new(), || holds.map(|h| (h, String::new())));
    let (yes, no, open) = (c(Some(true)), c(Some(false)), c(None));
    assert_eq!(Verdict::of(&[yes.clone(), yes.clone()]), Verdict::Agrees);
    assert_eq!(Verdict::of(&[yes.clone(), no.clone()]), Verdict::Partly);
    // a check the data do not allow keeps "agrees" out of reach
    assert_eq!(Verdict::of(&[yes.clone(), open.clone()]), Verdict::Partly);
    assert_eq!(Verdict::of(&[no, open.clone()]), Verdict::Disagrees);
    assert_eq!(Verdict::of(&[open]), Verdict::NotEvaluated);
    assert_eq!(Verdict::of(&[]), Verdict::NotEvaluated);
}

/// Plateaus of tied values, growth with a fall, spread, mirror differences.
#[test]
fn primitives_measure_the_papers_words() {
    let s = [(0.0, 0.5), (1.0, 1.0), (2.0, 0.999), (3.0, 0.2)];
    let m = maximum(&s, 0.005).unwrap();
    assert_eq!((m.x_lo, m.x_hi, m.value, m.centre()), (1.0, 2.0, 1.0, 1.5));
    assert_eq!(minimum(&s, 0.0).unwrap().x_lo, 3.0);
    assert!(
        grows(&[(0.0, 0.1), (1.0, 0.3), (2.0, 0.5)], 0.005)
            .unwrap()
            .0
    );
    // rises overall but falls by 0.1 on the way
    assert!(
        !grows(&[(0.0, 0.1), (1.0, 0.4), (2.0, 0.3), (3.0, 0.6)], 0.005)
            .unwrap()
            .0
    );
    assert!(!grows(&[(0.0, 0.5), (1.0, 0.5)], 0.005).unwrap().0);
    assert!((relative_spread(&[(0.0, 0.9), (1.0, 1.1)]).unwrap() - 0.2).abs() < 1e-12);
    let a = asymmetry(&[(-60.0, 0.2), (0.0, 0.4), (60.0, 0.9), (90.0, 0.5)]).unwrap();
    assert_eq!(a.0, 60.0);
    assert!((a.1 - 0.7).abs() < 1e-12);
}

/// Figure 10 drawn as the paper describes it agrees on every check; its
/// mirror image (peaks at negative ψ) disagrees with all but the asymmetry.
#[test]
fn finding6_agrees_with_the_papers_shape_and_not_its_mirror() {
    let psi: Vec<f64> = (-9..=9).map(|k| f64::from(k) * 10.0).collect();
    let d = |x: f64| 0.1 + 0.8 * (-((x - 60.0) / 25.0).powi(2)).exp();
    let daf = |x: f64| 1.0 + 0.6 * (-(x / 15.0).powi(2)).exp() * f64::from(u8::from(x >= 0.0));
    let figs = one("fig10", curve(Parameter::PsiDeg, &psi, d, daf));
    let f = finding6(&StudyData { figures: &figs });
    assert_eq!(f.verdict, Verdict::Agrees, "{:#?}", f.checks);
    assert_eq!(f.checks.len(), 6);

    let figs = one(
        "fig10",
        curve(Parameter::PsiDeg, &psi, |x| d(-x), |x| daf(-x)),
    );
    let f = finding6(&StudyData { figures: &figs });
    assert_eq!(f.verdict, Verdict::Partly);
    let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
    // DAF peak at 0 and D_max small there still hold; the rest do not
    assert_eq!(held, [false, true, true, false, false, true]);
    assert!(f.reason().starts_with("3 of 6 checks hold"));
}

/// Figure 12: D_HBN below D_max at high speed is a disagreement of that
/// check, with the margin note giving D_HBN/D_S against DAF.
#[test]
fn finding9_compares_d_hbn_with_d_max_at_every_speed() {
    let speeds = [0.0, 60.0, 120.0];
    let mut c = curve(
        Parameter::TrainSpeedKmh,
        &speeds,
        |v| 0.4 + 0.6 * v / 120.0,
        |v| 1.0 + 0.3 * v / 120.0,
    );
    for r in &mut c.rows {
        r.d_hbn = Some(0.5 + 0.3 * r.train_speed_kmh / 120.0);
    }
    let figs = one("fig12", c);
    let f = finding9(&StudyData { figures: &figs });
    let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
    assert_eq!(held, [true, true, true, false]);
    assert_eq!(f.verdict, Verdict::Partly);
    assert!(f.checks[3].evidence.contains("not at 2 of 3 speeds"));
    assert!(
        f.notes
            .iter()
            .any(|n| n.contains("at 120 km/h") && n.contains("(D_max = 1"))
    );
}

/// Runaways and refused runs are counted in the notes, grouped by kind.
#[test]
fn failures_are_noted_by_kind() {
    let ok = row(BASIC, 1.0, 1.2);
    let run = |msg: &str| Row {
        status: msg.into(),
        d_max: None,
        lift_off: None,
        ..ok.clone()
    };
    let rows = [
        ok.clone(),
        run("numerical failure: runaway at t = 3 s: body rotation"),
        run("numerical failure: runaway at t = 9 s: body rotation"),
        run("invalid input: /dt_s: the run would simulate 400 s in 3000000 steps; at most 300 s"),
    ];
    let notes = data_notes(&rows.iter().collect::<Vec<_>>());
    assert_eq!(notes.len(), 3);
    let mut timed = rows.clone();
    for r in &mut timed[1..3] {
        r.window_x0_m = Some(400.0);
        r.relative_speed_ms = Some(40.0);
    }
    let notes = data_notes(&timed.iter().collect::<Vec<_>>());
    // τ = 15 s settle + 10 s to closest approach + t = 3 and 9 s
    assert_eq!(
        notes[3],
        "the 2 run-aways happen 28.0–34.0 s of simulated time after the start of their runs \
         (settle included), while their closest approaches fall 25.0–25.0 s after it"
    );
    assert!(notes[0].starts_with("1 of 4 simulations lifted a wheel"));
    assert!(notes[1].starts_with("2 of 4 simulations gave no D: the 42-DOF model ran away"));
    assert!(notes[2].contains("limit on simulated time"));
}

/// Finding 2's peak band and the fall-off on both sides.
#[test]
fn finding2_locates_the_core_radius_peak() {
    let rc = [10.0, 20.0, 25.0, 30.0, 60.0, 100.0];
    let figs = one(
        "fig06",
        curve(
            Parameter::CoreRadiusM,
            &rc,
            |r| 1.0 - ((r - 25.0) / 60.0).powi(2),
            |r| 1.5 - ((r - 80.0) / 60.0).powi(2),
        ),
    );
    let f = finding2(&StudyData { figures: &figs });
    let held: Vec<bool> = f.checks.iter().map(|c| c.holds == Some(true)).collect();
    assert_eq!(held, [true, false, true]);
}

/// The row with its quasi-static part: D_qs, and the two factors.
fn with_qs(mut r: Row, d_qs: f64) -> Row {
    r.d_qs = Some(d_qs);
    r.load_factor = Some(d_qs / r.d_s.unwrap());
    r.dynamic_factor = Some(r.d_max.unwrap() / d_qs);
    r
}

fn part(holds: bool, spread: f64) -> Check {
    Check {
        spread: Some(spread),
        ..check(String::new(), || Some((holds, String::new())))
    }
}

/// The locus is the part that fails alone; when both fail (or both
/// hold), the part that varies more; none for a check that holds.
#[test]
fn locus_follows_the_failing_part() {
    let failed = |parts: Vec<Check>| Check {
        parts,
        ..check(String::new(), || Some((false, String::new())))
    };
    let cases = [
        (vec![part(false, 1.1), part(true, 1.5)], Locus::QuasiStatic),
        (vec![part(true, 1.5), part(false, 1.1)], Locus::Dynamic),
        (
            vec![part(false, 1.1), part(false, 1.5)],
            Locus::MostlyDynamic,
        ),
        (
            vec![part(true, 1.5), part(true, 1.1)],
            Locus::MostlyQuasiStatic,
        ),
        (vec![part(false, 1.0)], Locus::QuasiStatic),
        (vec![part(true, 1.0)], Locus::Dynamic),
    ];
    for (parts, locus) in cases {
        assert_eq!(failed(parts.clone()).locus(), Some(locus), "{parts:?}");
    }
    let open = Check {
        holds: None,
        ..part(true, 1.0)
    };
    assert_eq!(
        failed(vec![open, part(true, 1.0)]).locus(),
        Some(Locus::Unknown)
    );
    let held = Check {
        parts: vec![part(false, 1.0)],
        ..part(true, 1.0)
    };
    assert_eq!(held.locus(), None);
}

/// Finding 1 when the encounter's loads follow the paper (Burgers–Rott
/// gives the largest D_qs) and the dynamics do not (Sullivan's larger
/// dynamic factor gives it the largest D_max): the failed D_max check is
/// made on both parts and located in the dynamics.
#[test]
fn a_difference_of_the_dynamics_is_located_there() {
    use crate::physics::vortex::VortexModel::{BurgersRott, Rankine, Sullivan};
    let rows = [
        (Rankine, 0.70, 0.61),
        (BurgersRott, 0.65, 0.645),
        (Sullivan, 0.80, 0.635),
    ]
    .into_iter()
    .map(|(m, d_max, qs)| {
        let p = BASIC.with(Parameter::Model, Value::Model(m)).unwrap();
        with_qs(row(p, d_max, 0.9), qs)
    })
    .collect();
    let c = CurveData {
        label: "c".into(),
        varied: Parameter::Model,
        rows,
    };
    let f = finding1(&StudyData {
        figures: &one("fig05", c),
    });
    let d_max = &f.checks[0];
    assert_eq!(d_max.holds, Some(false));
    let held: Vec<Option<bool>> = d_max.parts.iter().map(|p| p.holds).collect();
    assert_eq!(held, [Some(true), Some(false)], "{:?}", d_max.parts);
    assert_eq!(d_max.locus(), Some(Locus::Dynamic));
    assert!(
        f.likely_reason().starts_with("dynamic in"),
        "{}",
        f.likely_reason()
    );
    assert!(f.loci_summary().contains("dynamic"));
}

/// The reason counts every failed check: located ones by locus, the
/// others as not split; a finding whose checks hold has none.
#[test]
fn likely_reason_counts_every_failed_check() {
    let fail = |parts: Vec<Check>| Check {
        parts,
        ..check(String::new(), || Some((false, String::new())))
    };
    let f = Finding::new(
        1,
        ("fig05", Kind::OneAtATime),
        STATEMENTS[0],
        vec![
            fail(vec![part(true, 1.0), part(false, 1.2)]),
            fail(vec![]),
            part(true, 1.0),
        ],
        vec![],
    );
    let why = f.likely_reason();
    assert!(why.starts_with("dynamic in 1 of 2 failed checks"), "{why}");
    assert!(why.contains("1 of 2 failed checks not split"), "{why}");
    assert_eq!(f.loci_summary(), "dynamic 1");
    let agrees = Finding::new(
        1,
        ("fig05", Kind::OneAtATime),
        STATEMENTS[0],
        vec![part(true, 1.0)],
        vec![],
    );
    assert_eq!(agrees.likely_reason(), "");
}
