//! The RTRI detailed equation (reconstructed) against `validation.md` §3,
//! with the shipped commuter lead car (`data/rolling-stock/commuter-lead-car.json`,
//! `reference-data.md` §1) and its flat-ground coefficients (§3).
//!
//! The §3 vectors are printed to 2 decimals (wind speeds) or 4 (D). The
//! spec's default tolerance, 1e-4 relative, is finer than that rounding for
//! small values (0.1879 is only good to 2.7e-4 relative), so each vector is
//! checked to the rounding of its printed figure: |actual − expected| ≤ half
//! a unit in its last digit. Closed forms are checked to 1e-9 relative.

use proptest::prelude::*;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::rtri::classic::curve_overturning_speed_ms;
use tornado_guard::physics::rtri::critical::WIND_TOLERANCE_MS;
use tornado_guard::physics::rtri::report::{CurveRequest, RtriRequest};
use tornado_guard::physics::rtri::{
    CaseError, Condition, CriticalWind, DValue, G, RtriCase, SafeSpeedOutcome, Section, Stage,
    SuspensionModel, SuspensionResponse, WindSide,
};

fn commuter() -> RollingStock {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/rolling-stock/commuter-lead-car.json"
    );
    RollingStock::load(std::path::Path::new(path)).unwrap()
}

fn case(section: Section) -> RtriCase {
    RtriCase::new(&commuter(), Structure::Flat, section).unwrap()
}

fn kmh(v: f64) -> f64 {
    v / 3.6
}

fn at(u: f64, beta: f64, v_kmh: f64, side: WindSide) -> Condition {
    Condition {
        wind_speed_ms: u,
        direction_deg: beta,
        train_speed_ms: kmh(v_kmh),
        wind_side: side,
    }
}

/// |actual − expected| within half a unit of the expected figure's last digit.
fn assert_rounds_to(actual: f64, expected: f64, decimals: i32, what: &str) {
    let half_unit = 0.5 * 10f64.powi(-decimals) + 1e-12;
    assert!(
        (actual - expected).abs() <= half_unit,
        "{what}: {actual} does not round to {expected}"
    );
}

fn root(c: CriticalWind) -> f64 {
    match c {
        CriticalWind::Root { speed_ms, .. } => speed_ms,
        other => panic!("expected a root, got {other:?}"),
    }
}

// ---------------------------------------------------------------- §3 vectors

/// validation.md §3 row 1: U_cr at β = 90°, V = 0/40/100/120 km/h.
#[test]
fn critical_wind_at_90_degrees() {
    let c = case(Section::STRAIGHT);
    for (v, expected) in [(0.0, 48.01), (40.0, 43.38), (100.0, 36.09), (120.0, 33.62)] {
        let u = root(c.critical_wind_speed(90.0, kmh(v), WindSide::Straight, 1.0));
        assert_rounds_to(u, expected, 2, &format!("U_cr(90°, {v} km/h)"));
    }
}

/// validation.md §3 row 2: worst direction, to 0.05 m/s and 0.5°.
#[test]
fn critical_wind_at_worst_direction() {
    let c = case(Section::STRAIGHT);
    for (v, u_expected, betas) in [
        (0.0, 44.93, &[70.0, 110.0][..]),
        (40.0, 40.71, &[73.7][..]),
        (100.0, 33.77, &[69.8][..]),
        (120.0, 31.25, &[67.2][..]),
    ] {
        let w = c.worst_direction(kmh(v), 1.0);
        let u = root(w.critical_wind);
        assert!(
            (u - u_expected).abs() <= 0.05,
            "V = {v}: U_cr {u} vs {u_expected}"
        );
        assert!(
            betas.iter().any(|b| (w.direction_deg - b).abs() <= 0.5),
            "V = {v}: worst β {} vs {betas:?}",
            w.direction_deg
        );
    }
}

/// validation.md §3 rows 3–4: D at U = 30 m/s for V = 0/40/80/120 km/h and
/// at V = 0 for U = 20/30/40 m/s, β = 90°.
#[test]
fn d_table() {
    let c = case(Section::STRAIGHT);
    for (v, expected) in [
        (0.0, 0.4103),
        (40.0, 0.5602),
        (80.0, 0.7023),
        (120.0, 0.8734),
    ] {
        let d = c.d(&at(30.0, 90.0, v, WindSide::Straight));
        assert_rounds_to(d, expected, 4, &format!("D(30 m/s, {v} km/h)"));
    }
    for (u, expected) in [(20.0, 0.1879), (30.0, 0.4103), (40.0, 0.7055)] {
        let d = c.d(&at(u, 90.0, 0.0, WindSide::Straight));
        assert_rounds_to(d, expected, 4, &format!("D({u} m/s, standing)"));
    }
}

/// validation.md §3 row 5: rigid, α = 0, V = 0: the closed form
/// U_cr = √(2 m g b / (ρ A (b C_L + H C_M))) with C_L(90°) = 0.30,
/// C_M(90°) = 0.34 (reference-data.md §3) is 50.2786 m/s; the solver finds
/// it to its tolerance, and D at the closed-form speed is 1 to 1e-9.
#[test]
fn rigid_closed_form() {
    let v = commuter();
    let m = v.body_mass_kg + 2.0 * v.bogie_mass_kg;
    let (b, a, h) = (v.contact_half_distance_m, 73.0, 3.65);
    let closed = (2.0 * m * G * b / (1.225 * a * (b * 0.30 + h * 0.34))).sqrt();
    assert_rounds_to(closed, 50.2786, 4, "closed form");
    // V = 0 makes α = α₀ = 0 for the shipped car.
    let rigid = case(Section::STRAIGHT).with_suspension(SuspensionModel::Rigid);
    let d = rigid.d(&at(closed, 90.0, 0.0, WindSide::Straight));
    assert!((d - 1.0).abs() <= 1e-9, "D at closed form = {d}");
    let u = root(rigid.critical_wind_speed(90.0, 0.0, WindSide::Straight, 1.0));
    assert!((u - closed).abs() <= WIND_TOLERANCE_MS, "{u} vs {closed}");
}

/// validation.md §3 rows 6–7: curve R = 400 m, cant 105 mm.
#[test]
fn canted_curve() {
    let c = case(Section::curve(400.0, 0.105));
    let inner = root(c.critical_wind_speed(90.0, 0.0, WindSide::TowardInnerRail, 1.0));
    let outer = root(c.critical_wind_speed(90.0, 0.0, WindSide::TowardOuterRail, 1.0));
    assert_rounds_to(inner, 42.43, 2, "standing, wind toward the inner rail");
    assert_rounds_to(outer, 52.83, 2, "standing, wind toward the outer rail");
    let fast = root(c.critical_wind_speed(90.0, kmh(90.0), WindSide::TowardOuterRail, 1.0));
    assert_rounds_to(fast, 33.65, 2, "90 km/h, wind toward the outer rail");
}

/// validation.md §3 row 8: Amagasaki 2005, G = 1.067 m, h_G = 1.45 m,
/// C = 0.097 m, R = 304 m, g = 9.8: V_cr = 3.6·√(g R (G/(2h_G) + C/G)) =
/// 133.10 km/h; `physics.md` writes it with b = G/2.
#[test]
fn amagasaki_curve_overturning_speed() {
    let v = 3.6 * curve_overturning_speed_ms(304.0, 0.097, 1.067 / 2.0, 1.45, 9.8);
    assert_rounds_to(v, 133.10, 2, "Amagasaki V_cr");
    let literal = 3.6 * (9.8f64 * 304.0 * (1.067 / 2.9 + 0.097 / 1.067)).sqrt();
    assert!((v - literal).abs() <= 1e-9 * literal);
}

/// The no-wind rigid branch of the equation agrees with the closed form:
/// on an uncanted curve, D = a_u h_G / (b g) = 1 at V² / R = g b / h_G.
#[test]
fn rigid_equation_overturns_at_closed_form_speed_without_wind() {
    let rigid = case(Section::curve(300.0, 0.0)).with_suspension(SuspensionModel::Rigid);
    let v = commuter();
    let m = v.body_mass_kg + 2.0 * v.bogie_mass_kg;
    let h_g =
        (v.body_mass_kg * v.body_cg_height_m + 2.0 * v.bogie_mass_kg * v.bogie_cg_height_m) / m;
    let v_cr = curve_overturning_speed_ms(300.0, 0.0, v.contact_half_distance_m, h_g, G);
    // α(V) adds α m_B h_B / (b m); subtract it to isolate the curve term.
    let alpha = v.vibration.alpha1_per_kmh * v_cr * 3.6;
    let vibration = alpha * v.body_mass_kg * v.body_cg_height_m / (v.contact_half_distance_m * m);
    let d = rigid.d(&Condition {
        wind_speed_ms: 0.0,
        direction_deg: 90.0,
        train_speed_ms: v_cr,
        wind_side: WindSide::TowardOuterRail,
    });
    assert!((d - vibration - 1.0).abs() <= 1e-9, "D = {d}");
}

/// Structures (reference-data.md §3: embankment C_S, C_M ×1.4, C_L ×1.2;
/// bridge C_S, C_M ×1.6, C_L ×1.0; cutting ×0.6 for all three): U_cr at 90°
/// orders bridge < embankment < flat < cutting, and for the rigid standing
/// car, where U_cr² ∝ 1/(b C_L + H C_M), the cutting's U_cr is the flat
/// one's / √0.6.
#[test]
fn structures_order_the_critical_wind_speed() {
    let v = commuter();
    let at90 = |structure, suspension| {
        let c = RtriCase::new(&v, structure, Section::STRAIGHT)
            .unwrap()
            .with_suspension(suspension);
        root(c.critical_wind_speed(90.0, 0.0, WindSide::Straight, 1.0))
    };
    let flexible = SuspensionModel::Flexible;
    let u: Vec<f64> = [
        Structure::Bridge,
        Structure::Embankment,
        Structure::Flat,
        Structure::Cutting,
    ]
    .into_iter()
    .map(|s| at90(s, flexible))
    .collect();
    assert!(u.windows(2).all(|w| w[0] < w[1]), "{u:?}");
    let rigid = SuspensionModel::Rigid;
    let ratio = at90(Structure::Cutting, rigid) / at90(Structure::Flat, rigid);
    assert!((ratio - 1.0 / 0.6f64.sqrt()).abs() <= 1e-7, "{ratio}");
}

// ------------------------------------------------------------- terms & cases

/// The reported terms reproduce D by eq. (9) and the loads by their
/// definitions (F_S = q A C_S, …), and α(120 km/h) = 0.06.
#[test]
fn terms_are_consistent() {
    let c = case(Section::STRAIGHT);
    let e = c.evaluate(&at(30.0, 80.0, 120.0, WindSide::Straight));
    let t = e.terms;
    let q = 0.5 * 1.225 * t.relative_wind_speed_ms.powi(2);
    assert!((t.dynamic_pressure_pa - q).abs() <= 1e-9 * q);
    assert!((t.side_force_n - q * 73.0 * t.c_s).abs() <= 1e-6);
    assert!((t.lift_n - q * 73.0 * t.c_l).abs() <= 1e-6);
    assert!((t.rolling_moment_nm - q * 73.0 * 3.65 * t.c_m).abs() <= 1e-6);
    assert!((t.vibration_alpha - 0.06).abs() <= 1e-15);
    let SuspensionResponse::Flexible {
        overturning_moment_nm: m_o,
        displacements,
    } = t.suspension
    else {
        panic!("stable suspension expected");
    };
    let mg = 29000.0 * G;
    let d = t.lift_n / mg + m_o / (0.56 * mg);
    assert!((e.d.value() - d).abs() <= 1e-12);
    // ψ = atan2(U sin β, V + U cos β)
    let (ux, uy) = (
        kmh(120.0) + 30.0 * 80f64.to_radians().cos(),
        30.0 * 80f64.to_radians().sin(),
    );
    assert!((t.yaw_angle_deg - uy.atan2(ux).to_degrees()).abs() <= 1e-12);
    assert!(displacements.body_cg_shift_m > displacements.bogie_cg_shift_m);
}

/// The vibration term alone (rigid, no wind, straight, 120 km/h):
/// D = α m_B g h_B / (b m g) with α = 0.0005 · 120.
#[test]
fn vibration_term_closed_form() {
    let rigid = case(Section::STRAIGHT).with_suspension(SuspensionModel::Rigid);
    let d = rigid.d(&at(0.0, 90.0, 120.0, WindSide::Straight));
    let expected = 0.06 * 18000.0 * 1.55 / (0.56 * 29000.0);
    assert!(
        (d - expected).abs() <= 1e-12 * expected,
        "{d} vs {expected}"
    );
}

/// The stopper engages where F_yB = n₂ k_y2 δ_s (4 · 0.18e6 · 0.025 = 18 kN),
/// D is continuous there, and beyond it D rises more slowly: the lateral
/// rate jumps from n₂ k_y2 = 0.72 MN/m to k_stop = 5 MN/m (eq. 3).
#[test]
fn stopper_kink() {
    let c = case(Section::STRAIGHT);
    let lateral = |u: f64| c.evaluate(&at(u, 90.0, 0.0, WindSide::Straight));
    let f_contact: f64 = 4.0 * 0.18e6 * 0.025;
    // F_yB = q A C_S at V = 0 (α = 0): U = √(2 F / (ρ A C_S)).
    let u_kink = (2.0 * f_contact / (1.225 * 73.0 * 0.62)).sqrt();
    let contact = |u: f64| match lateral(u).terms.suspension {
        SuspensionResponse::Flexible { displacements, .. } => displacements.stopper_contact,
        other => panic!("{other:?}"),
    };
    assert!(!contact(u_kink - 1e-6) && contact(u_kink + 1e-6));
    let d = |u: f64| lateral(u).d.value();
    assert!((d(u_kink + 1e-7) - d(u_kink - 1e-7)).abs() < 1e-6);
    let h = 0.5;
    let slope_below = (d(u_kink) - d(u_kink - h)) / h;
    let slope_above = (d(u_kink + h) - d(u_kink)) / h;
    assert!(slope_above < slope_below, "{slope_below} vs {slope_above}");
}

/// A too-soft secondary suspension (roll stiffness 4·0.02e6·0.95² = 72.2 kN·m
/// below W_B (h_B − h₂) = 18000·g·0.6 = 105.9 kN·m) is unstable: D = ∞ with
/// the stage named, U_cr = 0, and the JSON says "infinity".
#[test]
fn unstable_suspension_is_explicit() {
    let mut v = commuter();
    v.secondary.vertical_stiffness_n_per_m = 0.02e6;
    assert!(v.validate().is_empty());
    let c = RtriCase::new(&v, Structure::Flat, Section::STRAIGHT).unwrap();
    let e = c.evaluate(&at(20.0, 90.0, 0.0, WindSide::Straight));
    assert_eq!(e.d, DValue::UnstableSuspension);
    assert!(matches!(
        e.terms.suspension,
        SuspensionResponse::Unstable { stage: Stage::Secondary, roll_denominator_nm } if roll_denominator_nm <= 0.0
    ));
    assert_eq!(
        c.critical_wind_speed(90.0, 0.0, WindSide::Straight, 1.0),
        CriticalWind::AtLimitWithoutWind
    );
    let json = serde_json::to_value(e).unwrap();
    assert_eq!(json["d"], "infinity");
    assert_eq!(json["terms"]["suspension"]["state"], "unstable");
    // Non-physical data never reach the equation.
    let mut bad = commuter();
    bad.body_mass_kg = -1.0;
    assert!(matches!(
        RtriCase::new(&bad, Structure::Flat, Section::STRAIGHT),
        Err(CaseError::InvalidVehicle(_))
    ));
    assert!(matches!(
        RtriCase::new(&commuter(), Structure::Tunnel, Section::STRAIGHT),
        Err(CaseError::NoCoefficients { .. })
    ));
    assert!(matches!(
        RtriCase::new(&commuter(), Structure::Flat, Section::curve(0.0, 0.0)),
        Err(CaseError::InvalidSection(_))
    ));
    // The primary stage: roll stiffness 8·0.01e6·1² = 80 kN·m is below
    // W_B (h_B − h₁) + 2 m_T g (h_T − h₁) ≈ 192 kN·m.
    let mut p = commuter();
    p.primary.vertical_stiffness_n_per_m = 0.01e6;
    let c = RtriCase::new(&p, Structure::Flat, Section::STRAIGHT).unwrap();
    let e = c.evaluate(&at(20.0, 90.0, 0.0, WindSide::Straight));
    assert!(matches!(
        e.terms.suspension,
        SuspensionResponse::Unstable {
            stage: Stage::Primary,
            ..
        }
    ));
}

/// Found by the property test: with a running train and a tail-quarter wind
/// (β > 90°) D is NOT monotone in U — the wind's tail component cancels the
/// running wind (U_r falls while U grows), contrary to `physics.md` §7's
/// "D is monotone in U apart from the stopper kink". U_cr must still be the
/// first crossing of the limit: D stays below it on a 0.05 m/s scan up to U_cr.
#[test]
fn tail_wind_is_not_monotone_but_u_cr_is_the_first_crossing() {
    let c = case(Section::STRAIGHT);
    let d = |u: f64| {
        c.d(&at(
            u,
            161.293957482865,
            86.63046114433985,
            WindSide::Straight,
        ))
    };
    assert!(d(16.68739487650733) < d(16.67739487650733));
    for v in [40.0, 80.0, 120.0] {
        for beta in (95..=175).step_by(10) {
            let beta = f64::from(beta);
            let u_cr = root(c.critical_wind_speed(beta, kmh(v), WindSide::Straight, 1.0));
            let mut u = 0.0;
            while u < u_cr - 1e-3 {
                assert!(
                    c.d(&at(u, beta, v, WindSide::Straight)) < 1.0,
                    "β {beta}, V {v}, U {u}"
                );
                u += 0.05;
            }
        }
    }
}

/// Worse at high speed: the shipped Shinkansen car on a bridge at 320 km/h
/// with β = 152° has D(U) rising to a local maximum at U ≈ 84.4 m/s
/// (D ≈ 0.8656), dipping by 4e-4 over about 1 m/s (the yaw angle passes the
/// 70° peak of the coefficient table) and rising again (found by scanning D
/// over U for β in 91°–179°). For a limit between the local maximum and the
/// following minimum there are three roots in [0, 150] m/s; U_cr must be the
/// first: D stays below the limit on a 0.05 m/s scan up to it.
#[test]
fn critical_wind_is_the_first_of_several_crossings() {
    let v = RollingStock::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/rolling-stock/shinkansen-car.json"
    )))
    .unwrap();
    let c = RtriCase::new(&v, Structure::Bridge, Section::STRAIGHT).unwrap();
    let d = |u: f64| c.d(&at(u, 152.0, 320.0, WindSide::Straight));
    let profile: Vec<f64> = (0..15000).map(|i| d(f64::from(i) * 0.01)).collect();
    let peak = (1..profile.len() - 1)
        .find(|&i| profile[i] > profile[i - 1] && profile[i] > profile[i + 1])
        .expect("a local maximum");
    let valley = (peak + 1..profile.len() - 1)
        .find(|&i| profile[i] < profile[i - 1] && profile[i] <= profile[i + 1])
        .expect("a local minimum after it");
    let limit = 0.5 * (profile[peak] + profile[valley]);
    let crossings = profile
        .windows(2)
        .filter(|w| (w[0] < limit) != (w[1] < limit))
        .count();
    assert_eq!(
        crossings, 3,
        "peak {} valley {}",
        profile[peak], profile[valley]
    );
    let u_cr = root(c.critical_wind_speed(152.0, kmh(320.0), WindSide::Straight, limit));
    assert!(
        u_cr < f64::from(peak as u32) * 0.01,
        "{u_cr} is not the first crossing"
    );
    let mut u = 0.0;
    while u < u_cr - 1e-3 {
        assert!(d(u) < limit, "D({u}) = {} below U_cr = {u_cr}", d(u));
        u += 0.05;
    }
}

// ------------------------------------------------------- solver tolerances

/// The U_cr bracket really changes sign and is no wider than 2e-6 m/s, so
/// the reported midpoint is within the 1e-6 m/s of `physics.md` §7.
#[test]
fn critical_wind_bracket_holds_the_root() {
    let c = case(Section::STRAIGHT);
    for (beta, v) in [(90.0, 0.0), (70.0, 100.0), (30.0, 120.0), (150.0, 40.0)] {
        let CriticalWind::Root {
            speed_ms,
            bracket_ms: [lo, hi],
        } = c.critical_wind_speed(beta, kmh(v), WindSide::Straight, 1.0)
        else {
            panic!("root expected at β = {beta}, V = {v}");
        };
        assert!(
            hi - lo <= 2.0 * WIND_TOLERANCE_MS + 1e-12,
            "width {}",
            hi - lo
        );
        assert!((speed_ms - 0.5 * (lo + hi)).abs() <= 1e-12);
        assert!(speed_ms - lo <= WIND_TOLERANCE_MS && hi - speed_ms <= WIND_TOLERANCE_MS);
        assert!(c.d(&at(lo, beta, v, WindSide::Straight)) < 1.0);
        assert!(c.d(&at(hi, beta, v, WindSide::Straight)) >= 1.0);
    }
}

/// The refined worst direction agrees with a brute-force 0.005° scan around
/// it to 0.05° (the spec's direction tolerance), and its U_cr is no higher.
#[test]
fn worst_direction_matches_brute_force() {
    let c = case(Section::STRAIGHT);
    for v in [0.0, 40.0, 100.0, 120.0] {
        let w = c.worst_direction(kmh(v), 1.0);
        let u_best = root(w.critical_wind);
        let (mut beta_bf, mut u_bf) = (f64::NAN, f64::INFINITY);
        for i in -300..=300 {
            let beta = w.grid_direction_deg + i as f64 * 0.005;
            if !(0.0..=180.0).contains(&beta) {
                continue;
            }
            let u = root(c.critical_wind_speed(beta, kmh(v), WindSide::Straight, 1.0));
            if u < u_bf {
                (beta_bf, u_bf) = (beta, u);
            }
        }
        assert!(
            (w.direction_deg - beta_bf).abs() <= 0.05,
            "V = {v}: {} vs brute force {beta_bf}",
            w.direction_deg
        );
        assert!(
            u_best <= u_bf + 2.0 * WIND_TOLERANCE_MS,
            "{u_best} vs {u_bf}"
        );
    }
}

/// The worst-direction search (coarse grid with pruning, golden section) is
/// no higher than U_cr computed independently at every 1° direction on every
/// wind side, for both shipped vehicles, straight and canted track.
#[test]
fn worst_direction_is_below_every_grid_direction() {
    let shinkansen = RollingStock::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/rolling-stock/shinkansen-car.json"
    )))
    .unwrap();
    for (vehicle, speeds) in [
        (commuter(), &[0.0, 25.0, 70.0, 120.0][..]),
        (shinkansen, &[0.0, 200.0, 320.0][..]),
    ] {
        for section in [Section::STRAIGHT, Section::curve(400.0, 0.105)] {
            let c = RtriCase::new(&vehicle, Structure::Flat, section).unwrap();
            for &v in speeds {
                let worst = c.worst_direction(kmh(v), 1.0);
                let u_worst = worst.critical_wind.speed_ms().unwrap();
                for &side in section.wind_sides() {
                    for beta in 0..=180 {
                        let u = c
                            .critical_wind_speed(f64::from(beta), kmh(v), side, 1.0)
                            .speed_ms()
                            .unwrap_or(f64::INFINITY);
                        assert!(
                            u_worst <= u + 2.0 * WIND_TOLERANCE_MS,
                            "{} {section:?} V {v}: worst {u_worst} above {u} at {beta}° {side:?}",
                            vehicle.id
                        );
                    }
                }
            }
        }
    }
}

// ------------------------------------------------------------- safe speed

/// Crossing check of two search paths: at the wind speed equal to the worst
/// U_cr at 100 km/h, the exact limiting speed for D_lim = 1 is 100 km/h.
#[test]
fn safe_speed_inverts_the_critical_wind_speed() {
    let c = case(Section::STRAIGHT);
    // just above the root, so that 100 km/h itself is (barely) unsafe
    let u = root(c.worst_direction(kmh(100.0), 1.0).critical_wind) + 1e-5;
    let s = c.safe_speed(u, 1.0, 120.0, 5.0);
    let SafeSpeedOutcome::Restricted {
        speed_kmh,
        exact_speed_kmh,
        exact_bracket_kmh: [lo, hi],
    } = s.outcome
    else {
        panic!("{:?}", s.outcome);
    };
    assert_eq!(speed_kmh, 95.0);
    assert!(
        exact_speed_kmh < 100.0 && exact_speed_kmh > 100.0 - 1e-3,
        "{exact_speed_kmh}"
    );
    assert!(hi - lo <= 1e-6 + 1e-9);
    assert_eq!(s.allowed_speed_kmh(), Some(95.0));
}

/// operations.md §3 with D_ops = 0.8 at U = 30 m/s: the highest 5 km/h step
/// with D_HBN < 0.8 is safe and the next one up is not.
#[test]
fn safe_speed_steps() {
    let c = case(Section::STRAIGHT);
    let s = c.safe_speed(30.0, 0.8, 120.0, 5.0);
    let SafeSpeedOutcome::Restricted {
        speed_kmh,
        exact_speed_kmh,
        ..
    } = s.outcome
    else {
        panic!("{:?}", s.outcome);
    };
    assert!(c.worst_d(30.0, kmh(speed_kmh)).d.value() < 0.8);
    assert!(c.worst_d(30.0, kmh(speed_kmh + 5.0)).d.value() >= 0.8);
    assert!((speed_kmh..speed_kmh + 5.0).contains(&exact_speed_kmh));
    assert!((c.worst_d(30.0, kmh(exact_speed_kmh)).d.value() - 0.8).abs() < 1e-6);
    // the worst direction's D is at least the 90° value
    assert!(
        c.worst_d(30.0, kmh(120.0)).d.value() >= c.d(&at(30.0, 90.0, 120.0, WindSide::Straight))
    );
    assert_eq!(
        c.safe_speed(10.0, 0.8, 120.0, 5.0).outcome,
        SafeSpeedOutcome::LineSpeedSafe
    );
    assert_eq!(
        c.safe_speed(60.0, 0.8, 120.0, 5.0).outcome,
        SafeSpeedOutcome::NoSafeSpeed
    );
}

/// On the canted curve (R = 400 m, 105 mm) D_HBN is not monotone in the
/// running speed: the wind toward the inner rail governs at low speed (the
/// cant adds to it, the centrifugal force relieves it) and the wind toward
/// the outer rail at high speed. At U = 37.33 m/s and D_lim = 1, 40 km/h is
/// unsafe while 50–70 km/h are safe; the downward scan must still return the
/// highest safe step below the 80 km/h line speed, every step above it being
/// unsafe.
#[test]
fn safe_speed_on_a_curve_is_the_highest_safe_step() {
    let c = case(Section::curve(400.0, 0.105));
    let s = c.safe_speed(37.33, 1.0, 80.0, 5.0);
    let SafeSpeedOutcome::Restricted {
        speed_kmh,
        exact_speed_kmh,
        ..
    } = s.outcome
    else {
        panic!("{:?}", s.outcome);
    };
    assert!(c.speed_check(37.33, speed_kmh, 1.0).safe);
    let mut v = speed_kmh + 5.0;
    while v <= 80.0 {
        assert!(!c.speed_check(37.33, v, 1.0).safe, "{v} km/h is safe too");
        v += 5.0;
    }
    assert!((speed_kmh..speed_kmh + 5.0).contains(&exact_speed_kmh));
    let slower = c.speed_check(37.33, 40.0, 1.0);
    assert!(!slower.safe && slower.worst.wind_side == WindSide::TowardInnerRail);
    assert_eq!(speed_kmh, 70.0);
}

// ----------------------------------------------------------- requests

fn request_json(extra: &str) -> String {
    let vehicle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/rolling-stock/commuter-lead-car.json"
    ))
    .unwrap();
    format!(r#"{{"vehicle": {vehicle}, "wind_speed_ms": 30, "train_speed_kmh": 100 {extra}}}"#)
}

#[test]
fn report_has_the_keys_and_names_the_model() {
    let req: RtriRequest = serde_json::from_str(&request_json("")).unwrap();
    let report = req.run().unwrap();
    let json = serde_json::to_value(&report).unwrap();
    for key in [
        "d",
        "critical_wind_speed_ms",
        "worst_direction_deg",
        "terms",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["model"], "RTRI detailed equation (reconstructed)");
    assert_eq!(json["data_quality"], "representative");
    assert_eq!(json["direction_deg"], 90.0);
    // critical wind speed: the worst direction at 100 km/h (validation.md §3)
    assert!((json["critical_wind_speed_ms"].as_f64().unwrap() - 33.77).abs() <= 0.05);
    assert_rounds_to(
        json["critical_wind_speed_at_direction_ms"]
            .as_f64()
            .unwrap(),
        36.09,
        2,
        "U_cr at 90°",
    );
    // the rigid car is less unloaded than the flexible one
    assert!(report.comparison.rigid_d.value() < report.d.value());
}

#[test]
fn request_validation_names_fields() {
    let bad: RtriRequest = serde_json::from_str(&request_json(
        r#", "direction_deg": 200, "worst_direction": true, "cant_m": 0.1, "d_limit": 0"#,
    ))
    .unwrap();
    let pointers: Vec<String> = bad.validate().into_iter().map(|e| e.pointer).collect();
    for p in ["/direction_deg", "/worst_direction", "/cant_m", "/d_limit"] {
        assert!(pointers.iter().any(|q| q == p), "{p} not in {pointers:?}");
    }
    assert!(serde_json::from_str::<RtriRequest>(&request_json(r#", "surprise": 1"#)).is_err());
    let mut tunnel: RtriRequest = serde_json::from_str(&request_json("")).unwrap();
    tunnel.structure = Structure::Tunnel;
    assert_eq!(tunnel.validate()[0].pointer, "/structure");
    tunnel.structure = Structure::Flat;
    tunnel.vehicle.secondary.lateral_stiffness_n_per_m = 0.0;
    assert_eq!(
        tunnel.validate()[0].pointer,
        "/vehicle/secondary/lateral_stiffness_n_per_m"
    );
}

/// The curve report runs 0 … max speed and its U_cr at 90° matches the
/// validation.md §3 row 1 figures at 0, 40 and 120 km/h; on straight track
/// the worst-direction U_cr falls with speed, as validation.md §3 row 2 does
/// (44.93 / 40.71 / 33.77 / 31.25 m/s).
#[test]
fn characteristic_wind_curve() {
    let vehicle = commuter();
    let req = CurveRequest {
        vehicle,
        structure: Structure::Flat,
        curve_radius_m: None,
        cant_m: 0.0,
        d_limit: 1.0,
        air_density_kg_m3: 1.225,
        step_kmh: 20.0,
    };
    let r = req.run().unwrap();
    let speeds: Vec<f64> = r.points.iter().map(|p| p.train_speed_kmh).collect();
    assert_eq!(speeds, [0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0]);
    for (i, expected) in [(0, 48.01), (2, 43.38), (6, 33.62)] {
        assert_rounds_to(
            r.points[i].critical_wind_speed_90_ms.unwrap(),
            expected,
            2,
            "curve",
        );
    }
    for w in r.points.windows(2) {
        assert!(w[1].critical_wind_speed_ms < w[0].critical_wind_speed_ms);
    }
}

/// On a curve the report takes the worse side: standing on the R = 400 m,
/// 105 mm curve the worst side is toward the inner rail.
#[test]
fn report_on_a_curve_takes_the_worse_side() {
    let req: RtriRequest =
        serde_json::from_str(&request_json(r#", "curve_radius_m": 400, "cant_m": 0.105"#)).unwrap();
    let standing = RtriRequest {
        train_speed_kmh: 0.0,
        ..req
    };
    let r = standing.run().unwrap();
    assert_eq!(r.worst_wind_side, WindSide::TowardInnerRail);
    assert_eq!(r.wind_side, WindSide::TowardInnerRail);
    assert_rounds_to(
        r.critical_wind_speed_at_direction_ms.unwrap(),
        42.43,
        2,
        "inner",
    );
    assert_eq!(r.d_by_side.len(), 2);
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// D increases with U at fixed β (validation.md §3 properties) for head
    /// and cross winds, β ≤ 90°, where U_r grows with U — tested over the
    /// whole range, the stopper kink included. (For tail winds see
    /// `tail_wind_is_not_monotone_but_u_cr_is_the_first_crossing`.)
    #[test]
    fn d_is_monotone_in_wind_speed(
        beta in 5.0f64..90.0,
        v in 0.0f64..120.0,
        u1 in 0.0f64..60.0,
        du in 0.01f64..20.0,
    ) {
        let c = case(Section::STRAIGHT);
        let d1 = c.d(&at(u1, beta, v, WindSide::Straight));
        let d2 = c.d(&at(u1 + du, beta, v, WindSide::Straight));
        prop_assert!(d2 > d1, "D({}) = {} vs D({}) = {}", u1, d1, u1 + du, d2);
    }

    /// A standing train: D increases with U at every direction.
    #[test]
    fn d_is_monotone_in_wind_speed_standing(
        beta in 5.0f64..175.0,
        u1 in 0.0f64..60.0,
        du in 0.01f64..20.0,
    ) {
        let c = case(Section::STRAIGHT);
        let d1 = c.d(&at(u1, beta, 0.0, WindSide::Straight));
        let d2 = c.d(&at(u1 + du, beta, 0.0, WindSide::Straight));
        prop_assert!(d2 > d1, "D({}) = {} vs D({}) = {}", u1, d1, u1 + du, d2);
    }

    /// The flexible suspension raises D above the rigid value (straight track,
    /// some wind).
    #[test]
    fn flexible_is_above_rigid(beta in 5.0f64..175.0, v in 0.0f64..120.0, u in 1.0f64..60.0) {
        let flexible = case(Section::STRAIGHT);
        let rigid = flexible.clone().with_suspension(SuspensionModel::Rigid);
        let p = at(u, beta, v, WindSide::Straight);
        prop_assert!(flexible.d(&p) > rigid.d(&p));
    }

    /// Mirror on curves: the curve direction (sign of R) does not matter; at
    /// the balance speed V² = g R tan θ the two wind sides coincide, and
    /// without cant and speed they coincide too.
    #[test]
    fn curve_mirror(r in 200.0f64..2000.0, cant in 0.0f64..0.15, beta in 5.0f64..175.0, u in 0.0f64..50.0) {
        let left = case(Section::curve(r, cant));
        let right = case(Section::curve(-r, cant));
        let theta = (cant / 1.12).asin();
        let v_balance = (G * r * theta.tan()).sqrt();
        let p = |side| Condition { wind_speed_ms: u, direction_deg: beta, train_speed_ms: v_balance, wind_side: side };
        let out = left.d(&p(WindSide::TowardOuterRail));
        let inner = left.d(&p(WindSide::TowardInnerRail));
        prop_assert_eq!(out, right.d(&p(WindSide::TowardOuterRail)));
        // a_u = 0 on both sides; only the α(V) term differs from standing
        prop_assert!((out - inner).abs() <= 1e-9 * (1.0 + out.abs()), "{} vs {}", out, inner);
        let flat = case(Section::curve(r, 0.0));
        let q = |side| Condition { wind_speed_ms: u, direction_deg: beta, train_speed_ms: 0.0, wind_side: side };
        prop_assert_eq!(flat.d(&q(WindSide::TowardOuterRail)), flat.d(&q(WindSide::TowardInnerRail)));
    }

    /// Canted track, standing train: the wind toward the low (inner) rail is
    /// worse than straight track, the wind toward the outer rail better.
    #[test]
    fn cant_orders_the_sides(cant in 0.01f64..0.15, beta in 5.0f64..175.0, u in 0.0f64..50.0) {
        let curve = case(Section::curve(400.0, cant));
        let straight = case(Section::STRAIGHT);
        let p = |side| at(u, beta, 0.0, side);
        let inner = curve.d(&p(WindSide::TowardInnerRail));
        let outer = curve.d(&p(WindSide::TowardOuterRail));
        let s = straight.d(&p(WindSide::Straight));
        prop_assert!(inner > s && s > outer, "{} {} {}", inner, s, outer);
    }

    /// U_cr really is where D reaches the limit, for any limit in (0, 1].
    #[test]
    fn critical_wind_solves_d_equals_limit(beta in 10.0f64..170.0, v in 0.0f64..120.0, limit in 0.3f64..1.0) {
        let c = case(Section::STRAIGHT);
        if let CriticalWind::Root { bracket_ms: [lo, hi], .. } =
            c.critical_wind_speed(beta, kmh(v), WindSide::Straight, limit)
        {
            prop_assert!(c.d(&at(lo, beta, v, WindSide::Straight)) < limit);
            prop_assert!(c.d(&at(hi, beta, v, WindSide::Straight)) >= limit);
            prop_assert!(hi - lo <= 2.0 * WIND_TOLERANCE_MS + 1e-12);
        } else {
            prop_assert!(false, "no root at β = {}, V = {}", beta, v);
        }
    }
}

/// The CLI prints exactly the library's report as JSON (what the HTTP API
/// will return), and refuses bad input with the field named.
#[test]
fn cli_json_is_the_report() {
    let vehicle = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/rolling-stock/commuter-lead-car.json"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .args([
            "rtri",
            "--vehicle",
            vehicle,
            "--wind-speed",
            "30",
            "--train-speed-kmh",
            "100",
            "--curve-radius-m",
            "400",
            "--cant-m",
            "0.105",
            "--worst-direction",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let request: RtriRequest = serde_json::from_str(&request_json(
        r#", "curve_radius_m": 400, "cant_m": 0.105, "worst_direction": true"#,
    ))
    .unwrap();
    let expected = serde_json::to_value(request.run().unwrap()).unwrap();
    assert_eq!(printed, expected);
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .args([
            "rtri",
            "--vehicle",
            vehicle,
            "--wind-speed=-1",
            "--train-speed-kmh",
            "0",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/wind_speed_ms"));
}
