//! Wind field of a moving vortex and aerodynamic loads on a running car:
//! the vectors of `validation.md` §1–2 and the properties it lists.
//!
//! Every expected value names its source. Tolerances follow `validation.md`:
//! computed vectors to 1e-4 relative; values printed to a fixed number of
//! decimals are compared to half a unit of their last decimal when that is
//! wider (a 4-decimal table value to ±5e-5, a 3-decimal one to ±5e-4).

use proptest::prelude::*;
use tornado_guard::physics::aero::{Loads, StripCar, strip_count};
use tornado_guard::physics::coefficients::CoefficientSet;
use tornado_guard::physics::encounter::{Encounter, Kinematics};
use tornado_guard::physics::input::Input;
use tornado_guard::physics::load_series::{DEFAULT_DT, load_series};
use tornado_guard::physics::vortex::{VortexModel, sullivan};
use tornado_guard::physics::wind_field::UniformWind;

fn flat() -> CoefficientSet {
    serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap()
}

fn shipped_encounter(name: &str) -> Encounter {
    let path = format!("{}/data/encounters/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// |actual − expected| ≤ max(rel·|expected|, abs).
#[track_caller]
fn assert_close(what: &str, actual: f64, expected: f64, rel: f64, abs: f64) {
    let tol = (rel * expected.abs()).max(abs);
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: got {actual}, expected {expected} (tolerance {tol})"
    );
}

// ---------------------------------------------------------------- §1 profiles

/// validation.md §1, table of V_t/V_tmax (4 decimals: ±5e-5).
#[test]
fn profile_table_of_validation_md_1() {
    let s = [0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0];
    let table = [
        (
            VortexModel::Rankine,
            [
                0.1000, 0.2500, 0.5000, 0.7500, 1.0, 0.8000, 0.6667, 0.5000, 0.3333, 0.2000, 0.1000,
            ],
        ),
        (
            VortexModel::BurgersRott,
            [
                0.1745, 0.4223, 0.7537, 0.9446, 1.0, 0.9613, 0.8768, 0.6944, 0.4660, 0.2796, 0.1398,
            ],
        ),
        (
            VortexModel::Sullivan,
            [
                0.0198, 0.0677, 0.3087, 0.7841, 1.0, 0.8963, 0.7550, 0.5665, 0.3777, 0.2266, 0.1133,
            ],
        ),
    ];
    for (model, expected) in table {
        for (si, e) in s.iter().zip(expected) {
            assert_close(
                &format!("{model:?} V̂({si})"),
                model.v_hat(*si),
                e,
                0.0,
                5e-5,
            );
        }
    }
}

/// validation.md §1: V̂(1) = 1 exactly, maximal there, V̂(0) = 0.
#[test]
fn profiles_peak_at_the_core_radius() {
    for model in VortexModel::ALL {
        assert_close(
            &format!("{model:?} V̂(1)"),
            model.v_hat(1.0),
            1.0,
            1e-12,
            0.0,
        );
        assert_eq!(model.v_hat(0.0), 0.0);
        for k in 1..=4000 {
            let s = k as f64 * 0.001;
            assert!(
                model.v_hat(s) <= 1.0 + 1e-12,
                "{model:?} V̂({s}) = {} > 1",
                model.v_hat(s)
            );
        }
    }
}

/// validation.md §1: far field V̂ → k/s, k = 1, 1.3979525, 1.1329689 (7 decimals: ±5e-8).
#[test]
fn far_field_constants() {
    for (model, k) in [
        (VortexModel::Rankine, 1.0),
        (VortexModel::BurgersRott, 1.3979525),
        (VortexModel::Sullivan, 1.1329689),
    ] {
        let s = 100.0;
        assert_close(
            &format!("{model:?} s·V̂(s)"),
            s * model.v_hat(s),
            k,
            0.0,
            5e-8,
        );
    }
}

/// validation.md §1: Sullivan H(x) and Ein(x) vectors (10 decimals). The spec
/// tolerance is 1e-4 relative; the RK4 table reproduces them to 1e-9.
#[test]
fn sullivan_h_and_ein_vectors() {
    let t = sullivan();
    let vectors = [
        (0.1, 0.1104161639, Some(0.0975545303)),
        (0.5, 0.8005098032, Some(0.4438420791)),
        (1.0, 2.3682993747, Some(0.7965995993)),
        (2.0, 8.0459462258, Some(1.3192633562)),
        (2.8214393721, 14.3335329454, Some(1.6308592142)),
        (5.0, 28.9099035285, Some(2.1878018729)),
        (6.2380859827, 33.4557725363, Some(2.4081632480)),
        (10.0, 37.5539593627, Some(2.8798049149)),
        (20.0, 37.9042416539, None),
        (40.0, 37.9043502590, None),
    ];
    for (x, h, ein) in vectors {
        assert_close(&format!("H({x})"), t.h(x), h, 1e-9, 0.0);
        if let Some(e) = ein {
            assert_close(&format!("Ein({x})"), t.ein(x), e, 1e-9, 0.0);
        }
    }
}

/// physics.md §2 constants: x_m = 6.2380859827, H(x_m) = 33.4557725363,
/// H(∞) = 37.9043502590 (found by the table itself, not copied in).
#[test]
fn sullivan_constants() {
    let t = sullivan();
    assert_close("x_m", t.x_m, 6.2380859827, 1e-9, 0.0);
    assert_close("H(x_m)", t.h_x_m, 33.4557725363, 1e-9, 0.0);
    assert_close("H(inf)", t.h_inf, 37.9043502590, 1e-10, 0.0);
    assert_eq!(t.h(45.0), t.h_inf, "physics.md §2: H(x) = H(∞) for x > 40");
}

/// validation.md §1: two-cell boundary (v_r = 0 ⇔ x = 3(1 − e^(−x)),
/// vortex-and-gust-models.md §1.3) at r = 0.6725 R_c (4 decimals: ±5e-5).
#[test]
fn sullivan_two_cell_boundary() {
    let f = |x: f64| x - 3.0 * (1.0 - (-x).exp());
    let (mut lo, mut hi) = (1.0_f64, 5.0_f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let x_b = 0.5 * (lo + hi);
    assert_close("x_b", x_b, 2.8214393721, 1e-9, 0.0);
    assert_close(
        "r_b / R_c",
        (x_b / sullivan().x_m).sqrt(),
        0.6725,
        0.0,
        5e-5,
    );
}

// ------------------------------------------------------- §2 kinematics, loads

/// validation.md §2 Case A = paper Table 2 = `data/encounters/table2.json`.
fn case_a() -> Kinematics {
    let e = shipped_encounter("table2");
    assert_eq!(
        (
            e.model,
            e.core_radius_m,
            e.v_max_ms,
            e.c_t,
            e.train_speed_kmh,
            e.psi_deg,
            e.y_m,
            e.rotation
        ),
        (
            VortexModel::BurgersRott,
            30.0,
            30.0,
            Some(0.4),
            120.0,
            70.0,
            15.0,
            1
        ),
        "data/encounters/table2.json must hold validation.md §2 Case A"
    );
    e.kinematics().unwrap()
}

/// validation.md §2 Case A: V_r = 39.0989 m/s (4 decimals), V_m = 12, V_tmax = 18.
#[test]
fn case_a_relative_speed() {
    let k = case_a();
    assert_close("V_r", k.relative_speed(), 39.0989, 1e-4, 5e-5);
    assert_close("V_m", k.vortex.spec.v_m, 12.0, 1e-12, 0.0);
    assert_close("V_tmax", k.vortex.spec.v_tmax, 18.0, 1e-12, 0.0);
}

/// validation.md §2 Case A: V_a, ψ_a at front/centre/rear (3 decimals).
#[test]
fn case_a_relative_wind() {
    let k = case_a();
    let rows = [
        (-1.0, [(50.607, -0.670), (47.552, -2.102), (44.919, -1.624)]),
        (0.0, [(53.984, 24.937), (52.665, 16.762), (50.691, 7.014)]),
        (1.0, [(45.981, 33.633), (47.552, 35.627), (48.823, 36.644)]),
    ];
    for (t, points) in rows {
        for (xi, (v_a, psi_a)) in [10.0, 0.0, -10.0].into_iter().zip(points) {
            let w = k.relative_wind(xi, t);
            assert_close(&format!("V_a(ξ={xi}, t={t})"), w.v_a, v_a, 1e-4, 5e-4);
            assert_close(
                &format!("ψ_a(ξ={xi}, t={t})"),
                w.psi_a.to_degrees(),
                psi_a,
                1e-4,
                5e-4,
            );
        }
    }
}

/// validation.md §2 Case A: F_S, F_L, M_R, M_Z with 80 midpoint strips (kN, kN·m, 3 decimals).
#[test]
fn case_a_loads() {
    let k = case_a();
    let set = flat();
    let car = StripCar::new(&set, 1.225, 80);
    let rows = [
        (-1.0, [-2.666, 0.860, -5.336, 1.162]),
        (0.0, [30.023, 10.154, 60.094, 59.044]),
        (1.0, [48.410, 18.140, 96.898, -15.650]),
    ];
    for (t, [f_s, f_l, m_r, m_z]) in rows {
        let l = k.loads(&car, t);
        assert_close(&format!("F_S({t})"), l.f_s / 1e3, f_s, 1e-4, 5e-4);
        assert_close(&format!("F_L({t})"), l.f_l / 1e3, f_l, 1e-4, 5e-4);
        assert_close(&format!("M_R({t})"), l.m_r / 1e3, m_r, 1e-4, 5e-4);
        assert_close(&format!("M_Z({t})"), l.m_z / 1e3, m_z, 1e-4, 5e-4);
    }
}

/// validation.md §2 Case B: Rankine, standing train, at the car centre.
#[test]
fn case_b_standing_train() {
    let e = Encounter {
        model: VortexModel::Rankine,
        core_radius_m: 40.0,
        v_max_ms: 40.0,
        c_t: Some(0.5),
        v_m_ms: None,
        train_speed_kmh: 0.0,
        psi_deg: 90.0,
        y_m: 0.0,
        rotation: 1,
        air_density_kg_m3: 1.225,
    };
    let k = e.kinematics().unwrap();
    let rows = [
        (-2.0, 28.284, 45.0),
        (-1.0, 22.361, 63.435),
        (0.0, 20.000, 90.0),
        (1.0, 22.361, 116.565),
        (2.0, 28.284, 135.0),
    ];
    for (t, v_a, psi_a) in rows {
        let w = k.relative_wind(0.0, t);
        assert_close(&format!("V_a({t})"), w.v_a, v_a, 1e-4, 5e-4);
        assert_close(
            &format!("ψ_a({t})"),
            w.psi_a.to_degrees(),
            psi_a,
            1e-4,
            5e-4,
        );
    }
}

/// physics.md §2: α is the root of (1 + 2α)e^(−α) = 1 and 1 + 1/(2α) =
/// 1.3979525473 = 1/(1 − e^(−α)) (10 digits given: 1e-9 relative).
#[test]
fn burgers_rott_constant() {
    use tornado_guard::physics::vortex::BURGERS_ROTT_ALPHA as A;
    assert!(((1.0 + 2.0 * A) * (-A).exp() - 1.0).abs() < 1e-10);
    assert_close("1 + 1/(2α)", 1.0 + 0.5 / A, 1.3979525473, 1e-9, 0.0);
    assert_close(
        "1/(1 − e^(−α))",
        1.0 / (1.0 - (-A).exp()),
        1.3979525473,
        1e-9,
        0.0,
    );
}

// ------------------------------------------------------------- §2 properties

fn encounter(
    model: VortexModel,
    rc: f64,
    v_max: f64,
    c_t: f64,
    v_v_kmh: f64,
    psi: f64,
    y: f64,
) -> Encounter {
    Encounter {
        model,
        core_radius_m: rc,
        v_max_ms: v_max,
        c_t: Some(c_t),
        v_m_ms: None,
        train_speed_kmh: v_v_kmh,
        psi_deg: psi,
        y_m: y,
        rotation: 1,
        air_density_kg_m3: 1.225,
    }
}

fn any_model() -> impl Strategy<Value = VortexModel> {
    prop_oneof![
        Just(VortexModel::Rankine),
        Just(VortexModel::BurgersRott),
        Just(VortexModel::Sullivan)
    ]
}

/// Load scale ½ρA(V_max + V_v)² C_max, for absolute tolerances.
fn scale(e: &Encounter) -> f64 {
    let v = e.v_max_ms + e.train_speed_kmh / 3.6;
    0.5 * 1.225 * 73.0 * v * v * 20.0
}

/// Angle difference wrapped to (−180°, 180°].
fn angle_diff_deg(a: f64, b: f64) -> f64 {
    (a - b + 180.0).rem_euclid(360.0) - 180.0
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// validation.md §2: (σ, y, ψ) → (−σ, −y, −ψ) mirrors the field in the
    /// track axis, so F_S, M_R, M_Z change sign and F_L (and M_Y) do not;
    /// V_a is unchanged and ψ_a changes sign.
    #[test]
    fn mirror_symmetry(model in any_model(), rc in 10.0..100.0f64, v_max in 5.0..60.0f64,
                       c_t in 0.0..1.0f64, v_v in 0.0..200.0f64, psi in -180.0..180.0f64,
                       y_rc in -3.0..3.0f64, ccw in any::<bool>(), t in -4.0..4.0f64,
                       xi in -10.0..10.0f64) {
        let sigma = if ccw { 1 } else { -1 };
        let set = flat();
        let car = StripCar::new(&set, 1.225, 40);
        let a = Encounter { rotation: sigma, ..encounter(model, rc, v_max, c_t, v_v, psi, y_rc * rc) };
        let b = Encounter { rotation: -sigma, ..encounter(model, rc, v_max, c_t, v_v, -psi, -y_rc * rc) };
        let (ka, kb) = (a.kinematics().unwrap(), b.kinematics().unwrap());
        let (la, lb) = (ka.loads(&car, t), kb.loads(&car, t));
        let tol = 1e-9 * scale(&a);
        prop_assert!((la.f_s + lb.f_s).abs() <= tol, "F_S {} vs {}", la.f_s, lb.f_s);
        prop_assert!((la.m_r + lb.m_r).abs() <= tol, "M_R {} vs {}", la.m_r, lb.m_r);
        prop_assert!((la.m_z + lb.m_z).abs() <= tol, "M_Z {} vs {}", la.m_z, lb.m_z);
        prop_assert!((la.f_l - lb.f_l).abs() <= tol, "F_L {} vs {}", la.f_l, lb.f_l);
        prop_assert!((la.m_y - lb.m_y).abs() <= tol, "M_Y {} vs {}", la.m_y, lb.m_y);
        let (wa, wb) = (ka.relative_wind(xi, t), kb.relative_wind(xi, t));
        prop_assert!((wa.v_a - wb.v_a).abs() <= 1e-9 * (1.0 + wa.v_a));
        prop_assert!(angle_diff_deg(wa.psi_a.to_degrees(), -wb.psi_a.to_degrees()).abs() <= 1e-7);
    }

    /// validation.md §2: V_t = 0 (c_t = 1, so max V_t = V_max − V_m = 0) ⇒
    /// V_a = |V_m m̂ − V_v x̂| on every strip at every time, which is the
    /// paper's eq. 3 V_r = √((V_m sin ψ)² + (V_m cos ψ + V_v)²), and ψ_a is
    /// the paper's eq. 4 angle atan2(V_m sin ψ, V_m cos ψ + V_v).
    #[test]
    fn no_swirl_gives_the_relative_translation_wind(model in any_model(), rc in 10.0..100.0f64,
            v_max in 0.0..60.0f64, v_v in 0.0..200.0f64, psi in -180.0..180.0f64,
            y in -200.0..200.0f64, t in -20.0..20.0f64, xi in -10.0..10.0f64) {
        let k = encounter(model, rc, v_max, 1.0, v_v, psi, y).kinematics().unwrap();
        prop_assert_eq!(k.vortex.spec.v_tmax, 0.0);
        let (v_m, v_v, p) = (v_max, v_v / 3.6, psi.to_radians());
        let v_r = ((v_m * p.sin()).powi(2) + (v_m * p.cos() + v_v).powi(2)).sqrt();
        let w = k.relative_wind(xi, t);
        prop_assert!((w.v_a - v_r).abs() <= 1e-9 * (1.0 + v_r));
        prop_assert!((k.relative_speed() - v_r).abs() <= 1e-9 * (1.0 + v_r));
        if v_r > 1e-6 {
            let psi_r = (v_m * p.sin()).atan2(v_m * p.cos() + v_v);
            prop_assert!(angle_diff_deg(w.psi_a.to_degrees(), psi_r.to_degrees()).abs() <= 1e-7);
        }
    }

    /// validation.md §2: c_t = 1 is a uniform steady wind V_max from ψ
    /// (physics.md §3): the loads do not depend on time and equal those of
    /// `UniformWind::from_direction(V_max, ψ)` through the same strip code,
    /// and the closed form q·A·C(ψ_r) with q = ½ρV_r² (a uniform wind loads
    /// every strip alike; A = L·H).
    #[test]
    fn unit_c_t_is_a_uniform_steady_wind(v_max in 1.0..60.0f64, v_v in 0.0..200.0f64,
            psi in -180.0..180.0f64, y in -200.0..200.0f64, t in -20.0..20.0f64) {
        let set = flat();
        let car = StripCar::new(&set, 1.225, 20);
        let k = encounter(VortexModel::BurgersRott, 30.0, v_max, 1.0, v_v, psi, y).kinematics().unwrap();
        let steady = UniformWind::from_direction(v_max, psi.to_radians());
        let a = k.loads(&car, t);
        let b = k.loads(&car, 0.0);
        let c = car.loads(&steady, v_v / 3.6, t);
        let (v_m, v_v, p) = (v_max, v_v / 3.6, psi.to_radians());
        let v_r2 = (v_m * p.sin()).powi(2) + (v_m * p.cos() + v_v).powi(2);
        let coef = set.at((v_m * p.sin()).atan2(v_m * p.cos() + v_v));
        let q_a = 0.5 * 1.225 * v_r2 * 73.0;
        let tol = 1e-9 * q_a.max(1.0);
        for (name, x, y, z, closed) in [
            ("F_S", a.f_s, b.f_s, c.f_s, q_a * coef.c_s),
            ("F_L", a.f_l, b.f_l, c.f_l, q_a * coef.c_l),
            ("M_R", a.m_r, b.m_r, c.m_r, q_a * 3.65 * coef.c_m),
        ] {
            prop_assert!((x - y).abs() <= tol, "{} not steady: {} vs {}", name, x, y);
            prop_assert!((x - z).abs() <= tol, "{} vs uniform wind: {} vs {}", name, x, z);
            prop_assert!((x - closed).abs() <= tol, "{} vs closed form: {} vs {}", name, x, closed);
        }
        prop_assert!(a.m_z.abs() <= tol && a.m_y.abs() <= tol, "uniform wind: no yaw or pitch moment");
    }

    /// validation.md §2: scaling every speed (V_max, V_m through c_t, V_v) by
    /// λ at fixed geometry scales every load by λ² when time is scaled by 1/λ
    /// (V_a scales with λ, ψ_a is unchanged; C depends on ψ_a only).
    /// The speeds stay within what an encounter admits after scaling
    /// (λ·V_max ≤ 150 m/s, λ·V_v ≤ 400 km/h for λ ≤ 4).
    #[test]
    fn loads_scale_with_v_max_squared(model in any_model(), rc in 10.0..100.0f64,
            v_max in 5.0..37.0f64, c_t in 0.0..1.0f64, v_v in 0.0..100.0f64,
            psi in -180.0..180.0f64, y_rc in -3.0..3.0f64, t in -4.0..4.0f64,
            lambda in 0.25..4.0f64) {
        let set = flat();
        let car = StripCar::new(&set, 1.225, 40);
        let a = encounter(model, rc, v_max, c_t, v_v, psi, y_rc * rc);
        let b = encounter(model, rc, lambda * v_max, c_t, lambda * v_v, psi, y_rc * rc);
        let la = a.kinematics().unwrap().loads(&car, t).to_array();
        let lb = b.kinematics().unwrap().loads(&car, t / lambda).to_array();
        let tol = 1e-8 * scale(&b);
        for i in 0..5 {
            prop_assert!((lb[i] - lambda * lambda * la[i]).abs() <= tol,
                "component {}: {} vs λ²·{}", i, lb[i], la[i]);
        }
    }
}

// ----------------------------------------------------- strip-count convergence

/// physics.md §4: the midpoint sum converges as the strips get finer. For
/// Case A and the basic case (paper Table 1), over the core passage, the
/// error against a 2560-strip reference falls as 1/N² (midpoint rule), and the strip count
/// of the spec's rule (N ≥ 20, Δξ ≤ R_c/10) is within 0.5 % of the peak.
#[test]
fn strip_count_convergence() {
    let set = flat();
    for name in ["table2", "basic"] {
        let e = shipped_encounter(name);
        let k = e.kinematics().unwrap();
        let reference = StripCar::new(&set, 1.225, 2560);
        let times: Vec<f64> = (-30..=30).map(|i| i as f64 * 0.1).collect();
        let exact: Vec<Loads> = times.iter().map(|&t| k.loads(&reference, t)).collect();
        let peak = exact.iter().fold(Loads::default(), |acc, l| acc.max_abs(l));
        let error = |n: usize| {
            let car = StripCar::new(&set, 1.225, n);
            times
                .iter()
                .zip(&exact)
                .map(|(&t, x)| k.loads(&car, t).deviation_from(x, &peak))
                .fold(0.0, f64::max)
        };
        let errors: Vec<f64> = [20, 40, 80, 160, 320].into_iter().map(error).collect();
        eprintln!("{name}: errors {errors:?}");
        // Midpoint rule: second order, so doubling N cuts the error about 4×.
        for w in errors.windows(2) {
            assert!(
                w[0] / w[1] > 3.0,
                "{name}: not second order in N: {errors:?}"
            );
        }
        let rule = strip_count(20.0, e.core_radius_m);
        assert_eq!(rule, 20, "L = 20 m, R_c ≥ 20 m: the rule gives N = 20");
        assert!(
            error(rule) < 5e-3,
            "{name}: N = {rule} error {}",
            error(rule)
        );
    }
}

/// physics.md §4: N = max(20, ⌈10 L / R_c⌉).
#[test]
fn strip_count_rule() {
    assert_eq!(strip_count(20.0, 40.0), 20);
    assert_eq!(strip_count(20.0, 10.0), 20);
    assert_eq!(strip_count(20.0, 5.0), 40);
    assert_eq!(strip_count(20.0, 3.0), 67);
    assert_eq!(strip_count(25.0, 1.0), 250);
}

// ------------------------------------------------------------ the load series

/// The series of Case A at the default step: samples at t = k·dt with t = 0
/// exactly (the closest approach, physics.md §3), covering the window, whose
/// half-path X₀ is at least 8 R_c and whose ends are within 2 % of the far
/// field (re-checked here against the translation wind alone). V_a and ψ_a
/// at the sampled t = −1, 0, +1 s are validation.md §2 Case A's (they do not
/// depend on the strip count).
#[test]
fn case_a_series() {
    let set = flat();
    let s = load_series(&shipped_encounter("table2"), &set, DEFAULT_DT).unwrap();
    assert_eq!(s.strips, 20);
    assert!(!s.steady);
    assert!(s.window.x0 >= 8.0 * 30.0);
    assert!(s.window.within_tolerance);
    let first = s.series.first().unwrap();
    let last = s.series.last().unwrap();
    assert!(first.t_s <= s.window.t_start && last.t_s >= s.window.t_end);
    for (i, row) in s.series.iter().enumerate() {
        assert_eq!(
            row.t_s,
            (i as i64 + (first.t_s / DEFAULT_DT).round() as i64) as f64 * DEFAULT_DT
        );
    }
    let at = |t: f64| {
        s.series
            .iter()
            .find(|r| r.t_s == t)
            .unwrap_or_else(|| panic!("no sample at t = {t}"))
    };
    assert_close("V_a centre t=0", at(0.0).v_a_centre_ms, 52.665, 1e-4, 5e-4);
    assert_close("ψ_a front t=0", at(0.0).psi_a_front_deg, 24.937, 1e-4, 5e-4);
    assert_close("ψ_a rear t=1", at(1.0).psi_a_rear_deg, 36.644, 1e-4, 5e-4);
    assert_close("V_a front t=-1", at(-1.0).v_a_front_ms, 50.607, 1e-4, 5e-4);
    // F_S* = F_S / (½ρ V_tmax² L H), V_tmax = 18 m/s (paper eq. 9).
    let r = at(0.0);
    assert_close(
        "F_S*",
        r.f_s_star.unwrap(),
        r.f_s_n / (0.5 * 1.225 * 18.0 * 18.0 * 73.0),
        1e-12,
        0.0,
    );
    // Ends against the far field, V_m m̂ alone.
    let k = shipped_encounter("table2").kinematics().unwrap();
    let car = StripCar::new(&set, 1.225, s.strips);
    let far = car.loads(&k.far_field(), k.train_speed, 0.0);
    let peak = s
        .series
        .iter()
        .fold(far.abs(), |acc, r| acc.max_abs(&r.loads()));
    for t in [s.window.t_start, s.window.t_end] {
        let d = k.loads(&car, t).deviation_from(&far, &peak);
        assert!(d <= 0.02 + 1e-9, "end t = {t}: deviation {d}");
    }
}

/// physics.md §3: V_r < 0.5 m/s is a steady encounter: one sample at t = 0.
#[test]
fn standing_train_under_a_standing_vortex_is_steady() {
    let e = encounter(VortexModel::Rankine, 40.0, 30.0, 0.0, 0.0, 90.0, 20.0);
    let s = load_series(&e, &flat(), DEFAULT_DT).unwrap();
    assert!(s.steady);
    assert_eq!(s.series.len(), 1);
    assert_eq!(s.series[0].t_s, 0.0);
    // The car centre sits y = 20 m from the axis of a Rankine vortex of
    // R_c = 40 m: V_a = V_tmax · 20/40 = 15 m/s (physics.md §2).
    assert_close("V_a", s.series[0].v_a_centre_ms, 15.0, 1e-12, 0.0);
}

/// The JSON the CLI prints and the API returns: `series` rows with exactly
/// the columns of the issue, and `null` F_S* when there is no swirl.
#[test]
fn series_json_columns() {
    let s = load_series(&shipped_encounter("basic"), &flat(), 0.1).unwrap();
    let v = serde_json::to_value(&s).unwrap();
    let row = v["series"][0].as_object().unwrap();
    let keys: Vec<&str> = row.keys().map(String::as_str).collect();
    let mut expected = tornado_guard::physics::load_series::LoadSample::CSV_COLUMNS.to_vec();
    let mut got = keys.clone();
    expected.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, expected);
    assert_eq!(v["data_quality"], "representative");
    let e = encounter(VortexModel::BurgersRott, 40.0, 30.0, 1.0, 120.0, 90.0, 0.0);
    let v = serde_json::to_value(load_series(&e, &flat(), 0.1).unwrap()).unwrap();
    assert!(v["series"][0]["f_s_star"].is_null());
}

/// Every problem is reported, with its JSON pointer.
#[test]
fn load_series_reports_every_error() {
    let mut e = shipped_encounter("basic");
    e.core_radius_m = -1.0;
    e.c_t = Some(1.5);
    let mut set = flat();
    set.reference_height_m = f64::NAN;
    let errors = load_series(&e, &set, 0.0).unwrap_err();
    let pointers: Vec<(Input, &str)> = errors
        .iter()
        .map(|e| (e.input, e.error.pointer.as_str()))
        .collect();
    assert_eq!(
        pointers,
        [
            (Input::Encounter, "/core_radius_m"),
            (Input::Encounter, "/c_t"),
            (Input::Coefficients, "/reference_height_m"),
            (Input::Step, "")
        ]
    );
    let errors = load_series(&shipped_encounter("basic"), &flat(), 1e-6).unwrap_err();
    assert_eq!(
        (errors[0].input, errors[0].error.pointer.as_str()),
        (Input::Step, ""),
        "too many samples"
    );
    let mut tiny = shipped_encounter("basic");
    tiny.core_radius_m = 0.05; // N = 10·20/0.05 = 4000 strips
    let errors = load_series(&tiny, &flat(), 0.01).unwrap_err();
    assert_eq!(
        (errors[0].input, errors[0].error.pointer.as_str()),
        (Input::Encounter, "/core_radius_m"),
        "too many strips"
    );
}

// ------------------------------------------------------- the encounter format

fn parse(json: &str) -> Result<Encounter, serde_json::Error> {
    serde_json::from_str(json)
}

const BASE: &str = r#""model": "sullivan", "core_radius_m": 40, "v_max_ms": 30, "train_speed_kmh": 120, "psi_deg": 90, "y_m": 0"#;

#[test]
fn encounter_format() {
    let e = parse(&format!("{{{BASE}, \"c_t\": 0.5}}")).unwrap();
    assert_eq!(
        (e.rotation, e.air_density_kg_m3),
        (1, 1.225),
        "defaults σ = +1, ρ = 1.225"
    );
    assert!(e.validate().is_ok());
    let k = e.kinematics().unwrap();
    assert_close("V_v [m/s]", k.train_speed, 120.0 / 3.6, 1e-15, 0.0);
    assert_close("V_m", k.vortex.spec.v_m, 15.0, 1e-15, 0.0);
    let e = parse(&format!("{{{BASE}, \"v_m_ms\": 12, \"rotation\": -1}}")).unwrap();
    assert_eq!(e.kinematics().unwrap().vortex.spec.v_tmax, 18.0);
    assert!(
        parse(&format!("{{{BASE}, \"c_t\": 0.5, \"colour\": 1}}")).is_err(),
        "unknown fields are refused"
    );
    assert!(parse(&format!("{{{BASE}, \"c_t\": 0.5, \"model\": \"tanh\"}}")).is_err());
}

#[test]
fn encounter_validation_names_every_field() {
    let pointers = |json: String| -> Vec<String> {
        parse(&json)
            .unwrap()
            .validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.pointer)
            .collect()
    };
    assert_eq!(
        pointers(format!("{{{BASE}, \"c_t\": 0.5, \"v_m_ms\": 1}}")),
        ["/c_t", "/v_m_ms"]
    );
    assert_eq!(pointers(format!("{{{BASE}}}")), [""]);
    assert_eq!(pointers(format!("{{{BASE}, \"c_t\": -0.1}}")), ["/c_t"]);
    assert_eq!(pointers(format!("{{{BASE}, \"v_m_ms\": 31}}")), ["/v_m_ms"]);
    assert_eq!(
        pointers(format!("{{{BASE}, \"c_t\": 0.5, \"rotation\": 2}}")),
        ["/rotation"]
    );
    let mut e = parse(&format!("{{{BASE}, \"c_t\": 0.5}}")).unwrap();
    (
        e.core_radius_m,
        e.v_max_ms,
        e.train_speed_kmh,
        e.psi_deg,
        e.y_m,
        e.air_density_kg_m3,
    ) = (0.0, -1.0, f64::INFINITY, f64::NAN, f64::NAN, 0.0);
    let got: Vec<String> = e
        .validate()
        .unwrap_err()
        .into_iter()
        .map(|e| e.pointer)
        .collect();
    assert_eq!(
        got,
        [
            "/core_radius_m",
            "/v_max_ms",
            "/train_speed_kmh",
            "/psi_deg",
            "/y_m",
            "/air_density_kg_m3"
        ]
    );
}
