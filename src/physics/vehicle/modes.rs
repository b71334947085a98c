//! Linearisation about an equilibrium and undamped eigen-analysis
//! (`vehicle-model.md` §4 V6): K = −∂Q/∂q by central differences of the
//! static residual, M = block-diagonal (m I₃, diag I) per body (exact at
//! the gravity-only equilibrium, where all angles are zero),
//! K ψ = ω² M ψ solved as the symmetric problem M^(−½) K_s M^(−½) with
//! K_s = ½ (K + Kᵀ). Velocity-dependent terms (dampers, creep) are not
//! part of the undamped problem. Modes are named by their dominant motion
//! (kinetic-energy share per body group and coordinate).

use super::bodies::{Coords, N_DOF};
use super::equilibrium::{Equilibrium, residual};
use super::{Loads, Vehicle};
use nalgebra::{SMatrix, SymmetricEigen};

type Matrix42 = SMatrix<f64, N_DOF, N_DOF>;

/// Central-difference step (m or rad).
const FD_STEP: f64 = 1e-6;
/// Below this frequency a mode is a free (rigid-body) mode.
const FREE_MODE_HZ: f64 = 0.02;

/// One eigenmode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    pub frequency_hz: f64,
    pub name: String,
    /// Mass-normalised shape in the 42 coordinates.
    pub shape: Coords,
    /// Share of the modal kinetic energy per body and coordinate (sums to 1).
    pub energy_share: [[f64; 6]; 7],
}

/// The result of the eigen-analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalAnalysis {
    pub modes: Vec<Mode>,
    /// ‖K − Kᵀ‖ / ‖K‖ of the linearised stiffness (0 for a conservative system).
    pub asymmetry: f64,
}

/// Stiffness matrix K = −∂Q/∂q at the equilibrium (central differences).
pub fn stiffness(vehicle: &Vehicle, eq: &Equilibrium) -> Matrix42 {
    let q0: Coords = eq.state.fixed_rows::<N_DOF>(0).into_owned();
    let loads = Loads::default();
    let mut k = Matrix42::zeros();
    for c in 0..N_DOF {
        let (mut qp, mut qm) = (q0, q0);
        qp[c] += FD_STEP;
        qm[c] -= FD_STEP;
        let col =
            (residual(vehicle, &qm, &loads) - residual(vehicle, &qp, &loads)) / (2.0 * FD_STEP);
        k.set_column(c, &col);
    }
    k
}

/// Diagonal of the mass matrix.
pub fn mass_diagonal(vehicle: &Vehicle) -> Coords {
    Coords::from_fn(|i, _| {
        let (k, d) = (i / 6, i % 6);
        if d < 3 {
            vehicle.masses()[k]
        } else {
            vehicle.inertias()[k][d - 3]
        }
    })
}

/// Undamped modes at the gravity-only equilibrium `eq` of a standing car, ascending in frequency.
pub fn analyse(vehicle: &Vehicle, eq: &Equilibrium) -> ModalAnalysis {
    let k = stiffness(vehicle, eq);
    let asymmetry = (k - k.transpose()).norm() / k.norm();
    let m = mass_diagonal(vehicle);
    let inv_sqrt = m.map(|x| 1.0 / x.sqrt());
    let ks = (k + k.transpose()) * 0.5;
    let a = Matrix42::from_fn(|i, j| ks[(i, j)] * inv_sqrt[i] * inv_sqrt[j]);
    let eig = SymmetricEigen::new(a);
    let mut modes: Vec<Mode> = (0..N_DOF)
        .map(|n| {
            let lambda = eig.eigenvalues[n];
            let shape = eig.eigenvectors.column(n).component_mul(&inv_sqrt);
            let frequency_hz = lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
            let energy_share = shares(&shape, &m);
            let name = name(frequency_hz, &shape, &energy_share, vehicle);
            Mode {
                frequency_hz,
                name,
                shape,
                energy_share,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    ModalAnalysis { modes, asymmetry }
}

fn shares(shape: &Coords, m: &Coords) -> [[f64; 6]; 7] {
    let e = shape.component_mul(shape).component_mul(m);
    let total = e.sum();
    std::array::from_fn(|k| std::array::from_fn(|d| e[6 * k + d] / total))
}

const DOF_NAMES: [&str; 6] = ["longitudinal", "lateral", "bounce", "roll", "pitch", "yaw"];

/// Name a mode by its dominant body group and coordinate.
fn name(f: f64, shape: &Coords, share: &[[f64; 6]; 7], vehicle: &Vehicle) -> String {
    if f < FREE_MODE_HZ {
        return "free (rigid-body) mode".to_string();
    }
    let groups: [(&str, &[usize]); 3] = [
        ("body", &[0]),
        ("bogie", &[1, 2]),
        ("wheelset", &[3, 4, 5, 6]),
    ];
    let group_share = |g: &[usize], d: usize| g.iter().map(|&k| share[k][d]).sum::<f64>();
    let total = |g: &[usize]| (0..6).map(|d| group_share(g, d)).sum::<f64>();
    let (gname, members) = groups
        .iter()
        .max_by(|a, b| total(a.1).total_cmp(&total(b.1)))
        .copied()
        .unwrap_or(groups[0]);
    let dof = (0..6)
        .max_by(|&a, &b| group_share(members, a).total_cmp(&group_share(members, b)))
        .unwrap_or(0);
    if gname == "body" && (dof == 1 || dof == 3) && share[0][1].min(share[0][3]) > 0.05 {
        // roll centre height z_rc = h_B + y/φ: below the CG → lower sway
        let h_b = vehicle.design_positions()[0].z;
        let z_rc = h_b + shape[1] / shape[3];
        let which = if z_rc < h_b { "lower" } else { "upper" };
        return format!("body {which} sway (lateral + roll, roll centre {z_rc:.2} m)");
    }
    let phase = match members {
        [a, b] => {
            let (x, y) = (shape[6 * a + dof], shape[6 * b + dof]);
            if x * y >= 0.0 {
                " (in phase)"
            } else {
                " (anti-phase)"
            }
        }
        _ => "",
    };
    format!("{gname} {}{phase}", DOF_NAMES[dof])
}
