//! Verification of the 42-DOF vehicle model: tests V1–V12 of
//! `vehicle-model.md` §4. Each test names where its expected value comes from.
//! The vehicle is the commuter lead car of `reference-data.md` §1 (fixture
//! `data/rolling-stock/commuter-lead-car.json`) with the dynamic defaults of
//! `vehicle-model.md` §3.

use tornado_guard::physics::response::DMetrics;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::vehicle::bodies::{self, Coords, N_DOF, State};
use tornado_guard::physics::vehicle::equilibrium::{self, Equilibrium};
use tornado_guard::physics::vehicle::integrate::{self, Method, Settings};
use tornado_guard::physics::vehicle::parameters::ModelParameters;
use tornado_guard::physics::vehicle::{GRAVITY, Loads, ModelOptions, Vehicle, VehicleError, modes};

fn commuter_stock() -> RollingStock {
    let text = include_str!("../data/rolling-stock/commuter-lead-car.json");
    serde_json::from_str(text).expect("fixture parses")
}

fn commuter() -> Vehicle {
    Vehicle::from_rolling_stock(&commuter_stock()).expect("commuter car is valid")
}

/// Loads of `vehicle-model.md` V4: V = 0, β = 90°, C_S = 1.0, C_L = 0.5,
/// C_M = 0.55 about the track centre at rail level, A = 73 m², H = 3.65 m,
/// ρ = 1.225 kg/m³ (`physics.md` §7 "loads").
fn v4_loads(u: f64) -> Loads {
    let q = 0.5 * 1.225 * u * u;
    let (a, h) = (73.0, 3.65);
    Loads {
        f_s: q * a * 1.0,
        f_l: q * a * 0.5,
        m_r: q * a * h * 0.55,
        m_y: 0.0,
        m_z: 0.0,
    }
}

/// D of the right (windward for F_S > 0) side, from an equilibrium.
fn side_d(eq: &Equilibrium, p0: &[f64; 8]) -> DMetrics {
    let p = eq.wheel_loads();
    let d: [f64; 8] = std::array::from_fn(|i| 1.0 - p[i] / p0[i]);
    DMetrics::of_side(&d, false)
}

/// The RTRI detailed equation (reconstructed), `physics.md` §7 eqs. (1)–(9),
/// for straight track (R = ∞, C = 0: a_u = 0, g_n = g), α = 0, with the
/// commuter car's RTRI parameters. A private helper until the `rtri` module
/// is merged.
fn rtri_d(s: &RollingStock, l: &Loads) -> f64 {
    let g = GRAVITY;
    let (m_b, m_t) = (s.body_mass_kg, s.bogie_mass_kg);
    let (h_b, h_t, b) = (
        s.body_cg_height_m,
        s.bogie_cg_height_m,
        s.contact_half_distance_m,
    );
    let sec = &s.secondary;
    let pri = &s.primary;
    let (n2, n1) = (f64::from(sec.count), f64::from(pri.count));
    let f_yb = l.f_s; // (1) with a_u = 0, α = 0
    let w_b = m_b * g - l.f_l; // (2)
    let mut y2 = f_yb / (n2 * sec.lateral_stiffness_n_per_m); // (3)
    if y2.abs() > sec.stopper_clearance_m {
        let sg = y2.signum();
        y2 = sg * sec.stopper_clearance_m
            + (f_yb - sg * n2 * sec.lateral_stiffness_n_per_m * sec.stopper_clearance_m)
                / sec.stopper_stiffness_n_per_m;
    }
    let (h2, h1) = (sec.height_m, pri.height_m);
    let phi2 = ((l.m_r - l.f_s * h2) + w_b * y2)
        / (n2 * sec.vertical_stiffness_n_per_m * sec.half_spacing_m.powi(2) - w_b * (h_b - h2)); // (4)
    let y1 = f_yb / (n1 * pri.lateral_stiffness_n_per_m); // (5)
    let phi1 = ((l.m_r - l.f_s * h1) + w_b * (y1 + y2 + phi2 * (h_b - h2)) + 2.0 * m_t * g * y1)
        / (n1 * pri.vertical_stiffness_n_per_m * pri.half_spacing_m.powi(2)
            - w_b * (h_b - h1)
            - 2.0 * m_t * g * (h_t - h1)); // (6)
    let dy_b = y1 + phi1 * (h_b - h1) + y2 + phi2 * (h_b - h2); // (7)
    let dy_t = y1 + phi1 * (h_t - h1);
    let moment = l.m_r + w_b * dy_b + 2.0 * m_t * g * dy_t; // (8)
    let m = m_b + 2.0 * m_t;
    1.0 - (m * g - l.f_l) / (m * g) + moment / (b * m * g) // (9)
}

/// V1: static equilibrium under gravity: all 8 wheel loads equal, ΣP = W.
/// Expected P₀ = W/8 with W = (m_B + 2 m_T) g = 29 000 kg × 9.80665 m/s² =
/// 284 392.85 N, P₀ = 35 549.11 N (`vehicle-model.md` §4 V1: 35.549 kN,
/// 284.393 kN); relative error < 1e-9.
#[test]
fn v1_static_wheel_loads() {
    let v = commuter();
    let eq = v.static_equilibrium().expect("equilibrium");
    let w = 29_000.0 * 9.80665;
    let p = eq.wheel_loads();
    for pi in p {
        assert!(
            (pi - w / 8.0).abs() / (w / 8.0) < 1e-9,
            "P = {pi}, W/8 = {}",
            w / 8.0
        );
    }
    let sum: f64 = p.iter().sum();
    assert!((sum - w).abs() / w < 1e-9);
    assert!((w / 8.0 / 1000.0 - 35.549).abs() < 5e-4 && (w / 1000.0 - 284.393).abs() < 5e-4);
}

/// V2: at the solved equilibrium every body is at its design height
/// (body 1.55 m, frames (m_T h_T − 2 m_w r₀)/m_frame, wheelsets r₀) within
/// 1e-6 m — solved by Newton from a perturbed start, not assumed.
#[test]
fn v2_design_geometry_at_equilibrium() {
    let v = commuter();
    let mut guess = Coords::zeros();
    // body and frames 1–3 cm off in height and rolled; wheelsets 10 µm
    // (less than the 35 µm static overlap, so that they stay on the rails)
    for k in 0..3 {
        guess[6 * k + 2] = 0.01 * (k as f64 + 1.0);
        guess[6 * k + 3] = 0.002;
    }
    for k in 3..7 {
        guess[6 * k + 2] = 1e-5;
    }
    let eq = equilibrium::solve_from(&v, &Loads::default(), &guess).expect("equilibrium");
    assert!(eq.iterations > 0);
    let design = v.design_positions();
    for (k, d) in design.iter().enumerate() {
        let z = d.z + eq.state[6 * k + 2];
        assert!((z - d.z).abs() < 1e-6, "body {k}: z = {z}");
        assert!(eq.state[6 * k + 3].abs() < 1e-6);
    }
    assert!((design[0].z - 1.55).abs() < 1e-12);
    assert!((design[1].z - (5500.0 * 0.5 - 2800.0 * 0.43) / 2700.0).abs() < 1e-12);
    assert!((design[3].z - 0.43).abs() < 1e-12);
}

/// Total moment about the track x axis through the origin (track centre,
/// rail level) of all external forces at an equilibrium: contact forces at
/// their points, weights at the CGs, and the aerodynamic wrench as the
/// model applies it (force through the body's displaced CG, moment
/// (−M_R, M_Y, M_Z) + (O − CG_design) × F with O at height z_ref).
fn external_roll_moment(v: &Vehicle, eq: &Equilibrium, l: &Loads, z_ref: f64) -> f64 {
    let contacts: f64 = eq
        .snapshot
        .contacts
        .iter()
        .map(|c| c.point.y * c.force.z - c.point.z * c.force.y)
        .sum();
    let y = |k: usize| v.design_positions()[k].y + eq.state[6 * k + 1];
    let weights: f64 = (0..7).map(|k| -y(k) * v.masses()[k] * GRAVITY).sum();
    let (y_b, z_b) = (y(0), v.design_positions()[0].z + eq.state[2]);
    let h_b = v.design_positions()[0].z;
    let aero = (y_b * l.f_l - z_b * l.f_s) - l.m_r - (z_ref - h_b) * l.f_s;
    contacts + weights + aero
}

/// V3: whole-vehicle moment identity under static loads. With
/// moment-consistent elements all internal forces cancel in force and
/// moment, so about the track centre at rail level
/// Σ_wheels (y_X P − z_X Q) = M_R + Σ_j W_j y_j − F_L y_B (+ F_S (z_ref + Δz_B)),
/// the general form of `vehicle-model.md` §4 V3 (b(ΣP_lee − ΣP_wind) = M_R +
/// Σ W_j (y_j − y_w) − F_L (lift offset) once the contact points are at
/// y_w ± b and rail level). Residual < 1e-6 of the overturning moment
/// b |ΣP_L − ΣP_R|. Load cases: the V4 loads, and ones with pitch and yaw
/// moments, a raised reference point and the stopper engaged.
#[test]
fn v3_moment_identity() {
    let cases = [
        (v4_loads(15.0), 0.0),
        (v4_loads(30.0), 0.0),
        (
            Loads {
                f_s: 25e3,
                f_l: -8e3,
                m_r: 30e3,
                m_y: 40e3,
                m_z: -60e3,
            },
            0.0,
        ),
        (
            Loads {
                f_s: -20e3,
                f_l: 12e3,
                m_r: -10e3,
                m_y: -20e3,
                m_z: 30e3,
            },
            2.0,
        ),
    ];
    for (l, z_ref) in cases {
        let v = commuter().with_load_reference_height(z_ref);
        let eq = equilibrium::solve(&v, &l).expect("equilibrium");
        let p = eq.wheel_loads();
        let b = v.parameters().contact_half_distance;
        let overturning = b * ((0..4).map(|w| p[2 * w] - p[2 * w + 1]).sum::<f64>()).abs();
        let residual = external_roll_moment(&v, &eq, &l, z_ref);
        assert!(
            residual.abs() < 1e-6 * overturning,
            "residual {residual} N·m of {overturning} N·m for {l:?}"
        );
    }
}

/// V4: quasi-static D (side average of the windward wheels at the static
/// equilibrium) against the RTRI equation with α = 0 (`physics.md` §7),
/// V = 0, β = 90°, C_S = 1.0, C_L = 0.5, C_M = 0.55: within 1 %. Expected
/// by the equation (`vehicle-model.md` §4 V4): 0.1715 / 0.3037 / 0.4586 /
/// 0.6468 at U = 15/20/25/30 m/s; the helper reproduces these to 5e-4.
#[test]
fn v4_quasi_static_d_against_rtri() {
    let stock = commuter_stock();
    let v = commuter();
    let p0 = v.static_wheel_loads().expect("static loads");
    for (u, spec) in [
        (15.0, 0.1715),
        (20.0, 0.3037),
        (25.0, 0.4586),
        (30.0, 0.6468),
    ] {
        let l = v4_loads(u);
        let rtri = rtri_d(&stock, &l);
        assert!(
            (rtri - spec).abs() < 5e-4,
            "RTRI helper at U = {u}: {rtri} vs spec {spec}"
        );
        let eq = equilibrium::solve(&v, &l).expect("equilibrium");
        let d = side_d(&eq, &p0).side;
        println!(
            "V4 U = {u}: D_42dof = {d:.4}, D_rtri = {rtri:.4}, rel {:+.3} %",
            100.0 * (d / rtri - 1.0)
        );
        assert!(
            (d / rtri - 1.0).abs() < 0.01,
            "U = {u}: D = {d}, RTRI {rtri}"
        );
    }
}

/// V5: rigid limit. With every stiffness × k the CG shifts vanish and D →
/// F_L/W + M_R/(b W) (`vehicle-model.md` §4 V5; the rigid equation of
/// `physics.md` §7). The deviation falls as 1/k (ratio ≈ 10 per decade)
/// (checked over 1e3–1e5) and is below 1e-6 at k = 1e6, where it reaches
/// the static solver's residual floor.
#[test]
fn v5_rigid_limit() {
    let stock = commuter_stock();
    let base = ModelParameters::from_rolling_stock(&stock).expect("params");
    let l = v4_loads(25.0);
    let w = 29_000.0 * GRAVITY;
    let rigid = l.f_l / w + l.m_r / (0.56 * w);
    let dev = |k: f64| {
        let v = Vehicle::new(base.stiffened(k)).expect("vehicle");
        let p0 = v.static_wheel_loads().expect("static");
        let eq = equilibrium::solve(&v, &l).expect("equilibrium");
        side_d(&eq, &p0).side - rigid
    };
    let (d3, d4, d5, d6) = (dev(1e3), dev(1e4), dev(1e5), dev(1e6));
    println!("V5 rigid {rigid:.6}: deviations {d3:.3e} {d4:.3e} {d5:.3e} {d6:.3e}");
    assert!((d3 / d4 - 10.0).abs() < 0.5, "1/k convergence: {d3} / {d4}");
    assert!((d4 / d5 - 10.0).abs() < 0.5, "1/k convergence: {d4} / {d5}");
    // at k = 1e6 the deviation is at the static solver's residual floor
    assert!(d6.abs() < 1e-6, "deviation at k = 1e6: {d6}");
}

/// V11: mirror symmetry. Loads mirrored y → −y (F_S, M_R, M_Z change sign)
/// give the mirrored wheel loads: P(w, left) under the mirrored loads =
/// P(w, right) under the original, to 1e-9 relative (an exact symmetry of
/// the model; `vehicle-model.md` §4 V11).
#[test]
fn v11_mirror_symmetry_static() {
    let v = commuter();
    let l = Loads {
        f_s: 28e3,
        f_l: 14e3,
        m_r: 56e3,
        m_y: 20e3,
        m_z: 50e3,
    };
    let a = equilibrium::solve(&v, &l)
        .expect("equilibrium")
        .wheel_loads();
    let b = equilibrium::solve(&v, &l.mirrored())
        .expect("equilibrium")
        .wheel_loads();
    for w in 0..4 {
        for (i, j) in [(2 * w, 2 * w + 1), (2 * w + 1, 2 * w)] {
            assert!(
                (a[i] - b[j]).abs() < 1e-9 * a[i].abs().max(1.0),
                "wheelset {w}: {} vs {}",
                a[i],
                b[j]
            );
        }
    }
}

/// A steady load `l` ramped in by a raised cosine of `rise` s starting at `start` s.
fn ramped(l: Loads, start: f64, rise: f64) -> impl Fn(f64) -> Loads {
    move |t| l.scaled(integrate::raised_cosine(t, start, rise))
}

fn run(
    v: &Vehicle,
    input: &dyn Fn(f64) -> Loads,
    method: Method,
    step: f64,
    duration: f64,
) -> Result<integrate::Simulation, VehicleError> {
    run_refined(v, input, method, step, duration, 1)
}

fn run_refined(
    v: &Vehicle,
    input: &dyn Fn(f64) -> Loads,
    method: Method,
    step: f64,
    duration: f64,
    event_substeps: usize,
) -> Result<integrate::Simulation, VehicleError> {
    let eq = v.static_equilibrium()?;
    let settings = Settings {
        method,
        step,
        duration,
        average_from: None,
        trace_every: 0,
        event_substeps,
    };
    integrate::simulate(v, &eq.state, input, &settings)
}

fn find<'a>(m: &'a modes::ModalAnalysis, name: &str) -> &'a modes::Mode {
    m.modes
        .iter()
        .find(|x| x.name.starts_with(name))
        .unwrap_or_else(|| panic!("no mode named {name}"))
}

/// V6: undamped eigenfrequencies of the linearised standing car against
/// `vehicle-model.md` §3 (independent multibody model [C]) within 5 %, and
/// the body bounce against the closed form of a body on the series springs
/// k = (1/(4 k_z2) + 1/(8 k_z1))⁻¹ = (1/1.4e6 + 1/6.4e6)⁻¹ N/m:
/// f = √(k/m_B)/2π = 1.2715 Hz (the frames' mass lowers it slightly: 1 %).
#[test]
fn v6_eigenfrequencies() {
    let v = commuter();
    let eq = v.static_equilibrium().expect("equilibrium");
    let m = modes::analyse(&v, &eq);
    assert!(m.asymmetry < 1e-3, "stiffness asymmetry {}", m.asymmetry);
    let k = 1.0 / (1.0 / 1.4e6 + 1.0 / 6.4e6);
    let bounce = (k / 18_000.0f64).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((bounce - 1.2715).abs() < 1e-3);
    let spec = [
        ("body lower sway", 0.71),
        ("body yaw", 1.05),
        ("body upper sway", 1.23),
        ("body bounce", bounce),
        ("body pitch", 1.39),
        ("bogie bounce", 6.08),
        ("bogie roll", 7.08),
        ("bogie pitch", 7.42),
        ("wheelset bounce", 190.0),
    ];
    for (name, f) in spec {
        let got = find(&m, name).frequency_hz;
        println!(
            "V6 {name}: {got:.3} Hz vs {f:.3} Hz ({:+.1} %)",
            100.0 * (got / f - 1.0)
        );
        assert!((got / f - 1.0).abs() < 0.05, "{name}: {got} Hz vs {f} Hz");
    }
    assert!((find(&m, "body bounce").frequency_hz / bounce - 1.0).abs() < 0.01);
    // one free mode: the standing car rolling along the track
    assert_eq!(
        m.modes
            .iter()
            .filter(|x| x.name.starts_with("free"))
            .count(),
        1
    );
}

/// V7: energy. Dampers and creep off, bilateral contact, an initial
/// velocity perturbation from the equilibrium; RK4 h = 0.1 ms over 10 s.
/// d/dt (kinetic + gravity + elastic) equals the power of the forces that
/// do not derive from that potential (the moment-consistency couples and
/// the cone's lateral normal component at rail level, integrated alongside
/// with the RK4 weights), so the balance E(t) − E(0) − W_np(t) must stay
/// below 1e-6 of the perturbation energy (`vehicle-model.md` §4 V7).
#[test]
fn v7_energy_balance() {
    let options = ModelOptions {
        dampers: false,
        contact: tornado_guard::physics::vehicle::contact::ContactOptions {
            creep: false,
            bilateral: true,
        },
    };
    let v = commuter().with_options(options);
    let eq = v.static_equilibrium().expect("equilibrium");
    let mut y0: State = eq.state;
    let (vel, rate) = (N_DOF, N_DOF + 3);
    // Without creep nothing holds the wheelsets laterally but the cone, and
    // a lateral perturbation drifts them into flange contact, an event where
    // RK4 loses its order; so the perturbation is in bounce, pitch and roll
    // rates of the body and frames (roll still couples lateral motion in).
    y0[vel + 2] = 0.03; // body bounce 3 cm/s
    y0[rate] = 0.01; // body roll rate
    y0[rate + 1] = 0.005; // body pitch rate
    y0[N_DOF + 6 + 2] = -0.02; // front frame bounce
    y0[N_DOF + 12 + 3] = 0.03; // rear frame roll rate
    y0[N_DOF + 12 + 4] = 0.02; // rear frame pitch rate
    let e0 = v.energy(&y0);
    let perturbation = e0 - v.energy(&eq.state);
    let settings = Settings::rk4(1e-4, 10.0);
    let sim =
        integrate::simulate(&v, &y0, &|_t: f64| Loads::default(), &settings).expect("simulation");
    let drift = v.energy(&sim.final_state) - e0;
    let balance = drift - sim.non_potential_work;
    println!(
        "V7 perturbation {perturbation:.4} J, raw drift {:.3e}, balance {:.3e} (relative)",
        drift / perturbation,
        balance / perturbation
    );
    assert!(
        balance.abs() < 1e-6 * perturbation,
        "energy balance {balance} J of {perturbation} J"
    );
}

/// V8: step convergence of RK4 outside lift-off: the state after 1 s of a
/// ramped U = 15 m/s load at h, h/2, h/4 (0.8, 0.4, 0.2 ms; at 0.2 ms and
/// below the differences are already at round-off, 1e-16 m): successive
/// differences fall by 2⁴ = 16 (classical RK4 is 4th order), accepted 12–20.
/// Running at 120 km/h: standing, the regularised creep damping f/V_r makes
/// the wheelset spin mode stiff (λ ≈ 2 r₀² f₁₁/(V_r I_yy) ≈ 1.3e4 s⁻¹,
/// hλ ≈ 2.6 at 0.2 ms), outside RK4's asymptotic range though stable.
#[test]
fn v8_step_convergence_order() {
    let v = commuter();
    let input = ramped(v4_loads(15.0), 0.1, 0.5);
    let v = v.with_speed(120.0 / 3.6).expect("speed");
    let fin = |h: f64| {
        run(&v, &input, Method::Rk4, h, 1.0)
            .expect("simulation")
            .final_state
    };
    let (a, b, c) = (fin(8e-4), fin(4e-4), fin(2e-4));
    let ratio = (a - b).fixed_rows::<N_DOF>(0).norm() / (b - c).fixed_rows::<N_DOF>(0).norm();
    println!("V8 error ratio {ratio:.2}");
    assert!((12.0..20.0).contains(&ratio), "RK4 error ratio {ratio}");
}

/// V9: the implicit trapezoidal integrator (h = 0.5 ms) against RK4
/// (h = 0.2 ms): |ΔD_max| < 1e-3 (`vehicle-model.md` §2, §4 V9), for the
/// V9 case of `notes/vehicle-dynamics.md` §6.4 (U = 25 m/s steady load,
/// 0.5 s raised-cosine rise starting at 0.5 s), 3 s simulated.
#[test]
fn v9_second_integrator_agrees() {
    let v = commuter();
    let input = ramped(v4_loads(25.0), 0.5, 0.5);
    let rk = run(&v, &input, Method::Rk4, 2e-4, 3.0)
        .expect("rk4")
        .response;
    let tr = run(&v, &input, Method::Trapezoidal, 5e-4, 3.0)
        .expect("trapezoidal")
        .response;
    println!(
        "V9 D_max side (filtered): RK4 {:.6}, trapezoidal {:.6}, abs diff {:.1e}",
        rk.d_max_filtered.side,
        tr.d_max_filtered.side,
        (rk.d_max_filtered.side - tr.d_max_filtered.side).abs()
    );
    for (a, b) in [
        (rk.d_max_filtered.side, tr.d_max_filtered.side),
        (rk.d_max_filtered.wheel, tr.d_max_filtered.wheel),
        (rk.d_max.wheel, tr.d_max.wheel),
    ] {
        assert!((a - b).abs() < 1e-3, "RK4 {a} vs trapezoidal {b}");
    }
}

/// V10: dynamic amplification against rise time. U = 25 m/s equivalent
/// steady load, raised-cosine rise over 0.25/0.5/1/2/3/5 s from t = 0.5 s,
/// DAF = D_max/D_S on the side-averaged windward D (filtered), D_S from the
/// steady-wind simulation. Expected (`vehicle-model.md` §4 V10, independent
/// model with the same dampers): 1.54/1.50/1.36/1.08/1.02/1.01, falling to
/// 1.0, static evaluation adequate for rise ≥ 3 s (RTRI). Checked: DAF
/// non-increasing, within 0.05 of the independent values.
#[test]
fn v10_dynamic_amplification_against_rise_time() {
    let v = commuter();
    let l = v4_loads(25.0);
    let d_s = integrate::steady_d(&v, &l, Method::Rk4, 2e-4)
        .expect("steady")
        .side;
    let eq = equilibrium::solve(&v, &l).expect("equilibrium");
    let static_d = side_d(&eq, &v.static_wheel_loads().expect("p0")).side;
    println!("V10 D_S = {d_s:.4} (static equilibrium {static_d:.4})");
    assert!(
        (d_s - static_d).abs() < 1e-3,
        "settled D {d_s} vs static {static_d}"
    );
    let mut last = f64::INFINITY;
    for (rise, expected) in [
        (0.25, 1.54),
        (0.5, 1.50),
        (1.0, 1.36),
        (2.0, 1.08),
        (3.0, 1.02),
        (5.0, 1.01),
    ] {
        let input = ramped(l, 0.5, rise);
        let r = run(&v, &input, Method::Rk4, 2e-4, 0.5 + rise + 3.0)
            .expect("simulation")
            .response;
        let daf = r.d_max_filtered.side / d_s;
        println!(
            "V10 rise {rise} s: D_max {:.4}, DAF {daf:.3} (independent model {expected})",
            r.d_max_filtered.side
        );
        assert!(daf <= last + 1e-3, "DAF not falling: {daf} after {last}");
        assert!(
            (daf - expected).abs() < 0.05,
            "rise {rise}: DAF {daf} vs {expected}"
        );
        last = daf;
    }
}

/// V11 (dynamic): the mirrored load history gives the mirrored wheel-load
/// response: D_max of wheel (w, left) under the mirrored loads equals that
/// of (w, right) under the original, to 1e-9.
#[test]
fn v11_mirror_symmetry_dynamic() {
    let v = commuter();
    let l = Loads {
        f_s: 28e3,
        f_l: 14e3,
        m_r: 56e3,
        m_y: 20e3,
        m_z: 50e3,
    };
    let a = run(&v, &ramped(l, 0.1, 0.5), Method::Rk4, 2e-4, 1.5)
        .expect("simulation")
        .response;
    let b = run(&v, &ramped(l.mirrored(), 0.1, 0.5), Method::Rk4, 2e-4, 1.5)
        .expect("simulation")
        .response;
    for w in 0..4 {
        for (i, j) in [(2 * w, 2 * w + 1), (2 * w + 1, 2 * w)] {
            let (x, y) = (a.wheels[i].d_max_filtered, b.wheels[j].d_max_filtered);
            assert!((x - y).abs() < 1e-9, "wheel {i}: {x} vs mirrored {y}");
        }
    }
    assert!((a.body_roll_max + b.body_roll_max).abs() < 1e-12);
}

/// A pulse: raised-cosine up over `rise` from t = 0.1 s, held `hold`, down over `rise`.
fn pulse(l: Loads, rise: f64, hold: f64) -> impl Fn(f64) -> Loads {
    move |t| {
        let up = integrate::raised_cosine(t, 0.1, rise);
        let down = integrate::raised_cosine(t, 0.1 + rise + hold, rise);
        l.scaled(up - down)
    }
}

/// V12: lift-off. A U = 33 m/s-equivalent pulse (0.25 s rise, 0.3 s hold)
/// lifts the windward wheels (statically D ≈ 0.8 there; the dynamic
/// amplification ≈ 1.5 of V10 takes it past 1) and the car comes back:
/// D ≤ 1 everywhere, wheel loads never negative, lift-off reported with
/// its duration, D = 1 exactly on a lifted wheel (`physics.md` §6,
/// `vehicle-model.md` §4 V12). A diverging integrator (RK4 at h = 20 ms,
/// beyond its stability limit ≈ 2.8/ω_max ≈ 2.3 ms for the 190 Hz contact
/// mode) and an overturning load are errors, never a D.
#[test]
fn v12_lift_off() {
    let v = commuter();
    let input = pulse(v4_loads(33.0), 0.25, 0.3);
    let r = run(&v, &input, Method::Rk4, 1e-4, 3.0)
        .expect("simulation")
        .response;
    assert!(r.lifted_off(), "expected lift-off, D_max = {:?}", r.d_max);
    for (i, w) in r.wheels.iter().enumerate() {
        assert!(w.min_load >= 0.0, "wheel {i}: negative load {}", w.min_load);
        assert!(
            w.d_max <= 1.0 && w.d_max_filtered <= 1.0 + 1e-9,
            "wheel {i}: D {} / {}",
            w.d_max,
            w.d_max_filtered
        );
        if !w.lift_offs.is_empty() {
            assert_eq!(w.d_max, 1.0);
            assert!(w.lift_off_duration > 0.0);
            println!(
                "V12 wheel {i}: {} lift-offs, {:.4} s in total",
                w.lift_offs.len(),
                w.lift_off_duration
            );
        }
    }
    // back on the rails at the end
    assert!(
        r.final_loads.iter().all(|&p| p > 0.0),
        "final loads {:?}",
        r.final_loads
    );

    let diverging = run(
        &v,
        &ramped(v4_loads(15.0), 0.1, 0.5),
        Method::Rk4,
        0.02,
        2.0,
    );
    assert!(
        matches!(
            diverging,
            Err(VehicleError::NonFinite { .. } | VehicleError::Runaway { .. })
        ),
        "{diverging:?}"
    );
    let overturning = run(
        &v,
        &ramped(v4_loads(60.0), 0.1, 0.5),
        Method::Rk4,
        1e-4,
        3.0,
    );
    assert!(
        matches!(overturning, Err(VehicleError::Runaway { .. })),
        "{:?}",
        overturning.map(|s| s.response.d_max)
    );
}

/// The `modes` command's report lists all 42 modes, ascending, with the
/// named body modes of V6 among them.
#[test]
fn modes_command_report() {
    let lines = tornado_guard::cli::modes::report(&commuter_stock()).expect("report");
    assert_eq!(lines.len(), 1 + 42);
    assert!(lines[0].starts_with("commuter-lead-car (representative)"));
    for name in [
        "body lower sway",
        "body yaw",
        "body upper sway",
        "body bounce",
        "body pitch",
        "bogie bounce",
    ] {
        assert!(lines.iter().any(|l| l.contains(name)), "{name} missing");
    }
}

/// Parameters the model cannot run with are rejected with the field named:
/// a car without 8 axle boxes, a bump stop softer than the air springs
/// (RTRI eq. 3 needs k_stop > n₂ k_y2), a non-positive mass.
#[test]
fn invalid_parameters_are_rejected() {
    use tornado_guard::physics::vehicle::parameters::ParameterError;
    let mut s = commuter_stock();
    s.primary.count = 4;
    assert!(matches!(
        ModelParameters::from_rolling_stock(&s),
        Err(ParameterError::Count { got: 4, .. })
    ));
    let mut s = commuter_stock();
    s.secondary.stopper_stiffness_n_per_m = 0.5e6;
    assert!(matches!(
        ModelParameters::from_rolling_stock(&s),
        Err(ParameterError::Stopper { .. })
    ));
    let mut s = commuter_stock();
    s.body_mass_kg = f64::NAN;
    assert!(matches!(
        Vehicle::from_rolling_stock(&s),
        Err(VehicleError::Parameters(ParameterError::NotPositive {
            field: "body_mass_kg",
            ..
        }))
    ));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 12, ..Default::default() })]
    /// V3 under arbitrary static loads (either side, with lift or
    /// downforce, pitch and yaw moments, reference point up to 3 m): the
    /// whole-car moment identity holds to 1e-6 of the overturning moment.
    #[test]
    fn v3_moment_identity_any_load(
        f_s in -30e3..30e3f64,
        f_l in -10e3..15e3f64,
        lever in 1.0..2.5f64,
        m_y in -40e3..40e3f64,
        m_z in -60e3..60e3f64,
        z_ref in 0.0..3.0f64,
    ) {
        // M_R about the reference point from a side force acting `lever` m above rail
        let l = Loads { f_s, f_l, m_r: f_s * (lever - z_ref), m_y, m_z };
        let v = commuter().with_load_reference_height(z_ref);
        let eq = equilibrium::solve(&v, &l).expect("equilibrium");
        let p = eq.wheel_loads();
        let b = v.parameters().contact_half_distance;
        let overturning = b * ((0..4).map(|w| p[2 * w] - p[2 * w + 1]).sum::<f64>()).abs();
        let residual = external_roll_moment(&v, &eq, &l, z_ref);
        proptest::prop_assert!(residual.abs() < 1e-6 * overturning.max(1.0), "residual {} of {}", residual, overturning);
    }
}

/// Lift-off windows refined: the V12 pulse at h = 1 ms with steps near or in
/// lift-off cut into 10 agrees with a uniform 0.1 ms run (the reference):
/// side-averaged D_max (filtered) within 2e-3 and the lift-off duration of
/// each windward wheel within 3 ms (the coarse run samples at 1 ms).
#[test]
fn lift_off_refinement_matches_fine_steps() {
    let v = commuter();
    let input = pulse(v4_loads(33.0), 0.25, 0.3);
    let fine = run(&v, &input, Method::Rk4, 1e-4, 3.0)
        .expect("fine")
        .response;
    let coarse = run_refined(&v, &input, Method::Rk4, 1e-3, 3.0, 10)
        .expect("refined")
        .response;
    println!(
        "refined: D side {:.5} vs {:.5}",
        coarse.d_max_filtered.side, fine.d_max_filtered.side
    );
    assert!((coarse.d_max_filtered.side - fine.d_max_filtered.side).abs() < 2e-3);
    for w in [1, 3, 5, 7] {
        let (a, b) = (
            coarse.wheels[w].lift_off_duration,
            fine.wheels[w].lift_off_duration,
        );
        println!("refined: wheel {w} lift-off {a:.4} s vs {b:.4} s");
        assert!((a - b).abs() < 3e-3, "wheel {w}: {a} vs {b}");
    }
}

/// A sustained side wind at speed: the V4 loads of 30 m/s at 120 km/h held
/// for 70 s. Before the speed hold the car coasted against the creep
/// running resistance (≈ 50 N) and the rear wheelsets' spin perturbation
/// reached 1.2 rad after ≈ 26 s (`docs/vehicle-model.md`, "Long runs").
/// Expected values: the run completes, the body stays within millimetres of
/// its place in the moving frame (offset F_drag / k ≈ 1 mm, k of
/// `SPEED_HOLD_HZ`), every wheelset's spin perturbation stays below the
/// re-base threshold, and the settled D of the last second equals the
/// standard D_S run's (6 s; its residual transient of the lightly damped
/// lateral/roll mode, ζ ≈ 3 %, bounds the tolerance: 5 × 10⁻³).
#[test]
fn long_steady_crosswind_is_bounded_and_steady() {
    use tornado_guard::physics::vehicle::SPIN_REBASE_RAD;
    let v = commuter().with_speed(120.0 / 3.6).unwrap();
    assert!(v.spin_invariant());
    let l = v4_loads(30.0);
    let h = 1e-3;
    let short = integrate::steady_d(&v, &l, Method::Rk4, h).unwrap();
    let eq = v.static_equilibrium().unwrap();
    let duration = 70.0;
    let settings = Settings {
        average_from: Some(duration - 1.0),
        ..Settings::rk4(h, duration)
    };
    let sim = integrate::simulate(&v, &eq.state, &ramped(l, 0.0, 3.0), &settings)
        .expect("a steady side wind is no runaway");
    let long = sim.response.settled().unwrap();
    let y = &sim.final_state;
    assert!(y[0].abs() < 5e-3, "body x {}", y[0]);
    for w in 0..4 {
        let c = 6 * (3 + w);
        assert!(
            y[c + 4].abs() <= SPIN_REBASE_RAD,
            "wheelset {w} spin {}",
            y[c + 4]
        );
        assert!(y[c + 5].abs() < 0.01, "wheelset {w} yaw {}", y[c + 5]);
    }
    for (a, b) in [
        (long.wheel, short.wheel),
        (long.bogie, short.bogie),
        (long.side, short.side),
    ] {
        assert!(a.is_finite() && a > 0.0 && a < 1.0, "D {a}");
        assert!((a - b).abs() < 5e-3, "long {long:?} vs short {short:?}");
    }
    eprintln!("long {long:?} short {short:?} body x {}", y[0]);
}

/// The spin re-base changes coordinates only: at a state with a large spin
/// perturbation and small roll and yaw, the forces on every body (the
/// snapshot's wrenches and wheel loads) and the wheelset's angular velocity
/// in track axes are the same before and after (expected: equal to rounding,
/// since R e_y and R (0, ±b, 0) are unchanged), and the new pitch is zero.
#[test]
fn spin_rebase_leaves_the_physics_unchanged() {
    let v = commuter().with_speed(120.0 / 3.6).unwrap();
    let mut y = v.static_equilibrium().unwrap().state;
    let c = 6 * 4; // wheelset 1
    y[c + 1] = 0.003;
    (y[c + 3], y[c + 4], y[c + 5]) = (0.004, 0.9, -0.002);
    (y[N_DOF + c + 3], y[N_DOF + c + 4], y[N_DOF + c + 5]) = (0.05, -0.3, 0.02);
    let l = v4_loads(30.0);
    let (_, before) = v.derivative(&y, &l);
    let mut z = y;
    assert!(v.rebase_spin(&mut z));
    assert!(z[c + 4].abs() < 1e-12, "pitch after re-base {}", z[c + 4]);
    let (_, after) = v.derivative(&z, &l);
    for k in 0..7 {
        let (a, b) = (before.wrenches[k], after.wrenches[k]);
        assert!((a.force - b.force).norm() < 1e-6, "body {k} force");
        assert!((a.torque - b.torque).norm() < 1e-6, "body {k} torque");
    }
    for (a, b) in before.contacts.iter().zip(&after.contacts) {
        assert!((a.normal - b.normal).abs() < 1e-6);
    }
    let omega = |s: &State| {
        let r = tornado_guard::physics::vehicle::bodies::rotation(&nalgebra::Vector3::new(
            s[c + 3],
            s[c + 4],
            s[c + 5],
        ));
        r * nalgebra::Vector3::new(s[N_DOF + c + 3], s[N_DOF + c + 4], s[N_DOF + c + 5])
    };
    assert!((omega(&y) - omega(&z)).norm() < 1e-12);
}

/// `equilibrium::following_state`, the trimmed run's start: under constant
/// loads it is the steady state at rest (every velocity zero but the
/// wheelsets' spin-rate perturbations, `steady_state`); under loads that
/// grow linearly in time, slowly and within the linear range (V4 loads of
/// 5–6 m/s over 1 s), its velocities are the secant (q(1 s) − q(0)) / 1 s of
/// the steady states, the closed form of a linear system's quasi-static
/// motion, to 2 % of the largest.
#[test]
fn following_state_moves_with_the_loads() {
    let v = commuter().with_speed(25.0).expect("speed");
    let constant = equilibrium::following_state(&v, &|_| v4_loads(5.0), 0.01).unwrap();
    let steady = equilibrium::steady_state(&v, &v4_loads(5.0)).unwrap();
    assert!((constant.state - steady.state).amax() < 1e-9);
    let ramp = |t: f64| v4_loads(5.0).scaled(1.0 + 0.44 * t); // (6/5)² − 1 over 1 s
    let moving = equilibrium::following_state(&v, &ramp, 0.01).unwrap();
    let later = equilibrium::steady_state(&v, &ramp(1.0)).unwrap();
    let secant: Coords = later.state.fixed_rows::<N_DOF>(0) - moving.state.fixed_rows::<N_DOF>(0);
    let velocity: Coords = moving.state.fixed_rows::<N_DOF>(N_DOF).into_owned();
    let spin: Vec<usize> = (0..4).map(|w| 6 * bodies::wheelset(w) + 4).collect();
    let largest = secant.amax();
    assert!(largest > 0.0);
    for i in (0..N_DOF).filter(|i| !spin.contains(i)) {
        assert!(
            (velocity[i] - secant[i]).abs() <= 0.02 * largest,
            "coordinate {i}: velocity {} against secant {}",
            velocity[i],
            secant[i]
        );
    }
}
