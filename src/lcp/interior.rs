//! A primal-dual interior-point iteration (Mehrotra's predictor-corrector) for the reduced LCP
//! w = q + M z, z >= 0, w >= 0, z . w = 0 of a symmetric condition system (M = U - Phi^T K^-1
//! Phi positive semidefinite: associated flow, frictionless contact), used as a PREDICTOR of
//! the active set for Lemke on the bordered basis ([`super::lemke_bordered`]): the answer is
//! always Lemke's, certified, whether the predictor converged or not.
//!
//! Each iteration keeps z > 0, w > 0 and the residual r = w - M z - q, and solves the Newton
//! equations of w - M z - q = 0, z_i w_i = sigma mu:
//!
//! ```text
//! dw - M dz = -r,  w dz + z dw = sigma mu - z w   =>   (M + D) dz = g,  dw = g - D dz - r
//! g = (sigma mu - z w) / z + r,  D = diag(w / z)
//! ```
//!
//! M + D is the Schur complement of K in [[K, Phi], [Phi^T, U + D]], so each iteration is one
//! sparse Cholesky of that bordered matrix ([`Bordered::factor`]) and two solves with it
//! (the affine step, sigma = 0, then the corrector with sigma = (mu_aff / mu)^3 and the affine
//! step's z w term), and forms no column of M. A step of length alpha scales r by 1 - alpha
//! exactly, so r costs one product with M, at the start. The predicted set is
//! { i : z_i U_ii > [`RATIO`] w_i }: U_ii (the condition's own stiffness, its scale) makes the
//! rule invariant under a scaling of one condition.
//!
//! Where the prediction is no basis: in the footing's increment into collapse the multipliers
//! are not unique (a mechanism) and the iteration ends inside their set. Measured on level 8
//! (24,143 dofs; a throwaway driver, not kept) with a [`REDUCTION`] of 1e-10 (run to 1e-14,
//! these sets factor), passes 2 and 3 of that increment (LCPs of
//! 18,933 and 19,036 rows): the predicted sets (10,170 and 10,259 conditions; Lemke's solutions
//! have 11,459 and 11,436 z > 0) fail the Cholesky of their bordered matrix at a pivot of K's
//! part. faer's dynamic regularization (threshold and value 1e-14 to 1e-8 of the largest
//! diagonal entry) did not make it factor; a shift of 1e-14 U_ii on the conditions' diagonal
//! did, so M_ZZ is singular to rounding, not indefinite (M is positive semidefinite). Through
//! that shifted factor the null space of M_ZZ has about 190 dimensions. Such a set goes to the
//! crossover ([`super::crossover`]), which drops one condition per null direction.

use super::bordered::{Bordered, BorderedError};
use super::lemke_bordered::{Rows, Structure};

/// The iteration stops when the mean complementarity z . w / m and the residual |r|_inf have
/// both fallen by this factor from their starting values. Near rounding on purpose: the
/// further the iterate is along the central path, the more clearly the ratio z_i U_ii / w_i
/// separates the active conditions ([`RATIO`]), most of all at the collapse, where the
/// multipliers are not unique. Measured on footing level 8 (24,143 dofs; a throwaway driver,
/// pivots deterministic) with 1e-10 / 1e-12 / 1e-13 / 1e-14: the increment into collapse made
/// 6,090 / 1,945 / 1,239 / 902 pivots, the one before it 997 / 584 / 554 / 541, every
/// prediction converged (in at most 36 iterations), and from 1e-12 on no predicted set needed the
/// crossover ([`super::crossover`]); with 1e-14 the whole run made 4,287 pivots instead of
/// 10,418 and took 89.5 s (at the same time as another level-8 run) where 1e-10 took 143 s
/// alone on the same day (1e-8 made more pivots than 1e-10 from the fourth predicted increment
/// on: 758 against 203 in the 12th). On level 7 (11,846 dofs) the run made 3,286 pivots
/// instead of 4,957 in about the same time (35.4 s against 33.9 s, the two at the same time):
/// there the saved pivots cost about as much as the extra iterations.
pub const REDUCTION: f64 = 1e-14;

/// A condition is predicted active when z_i U_ii > RATIO w_i. At the end of the central path a
/// strictly complementary pair has z_i U_ii / w_i of order 1 / mu, a degenerate one (z_i = w_i
/// = 0 at the solution) of order 1: leaving those out keeps their w basic at 0, which is
/// feasible, and keeps M_ZZ of the predicted set from holding dependent planes. Measured on
/// footing level 7 (11,846 dofs; a throwaway driver, the two runs at the same time, with a
/// [`REDUCTION`] of 1e-10): with 1
/// instead of 100, four predicted sets did not factor (none with 100) and Lemke made 8,378
/// pivots against 3,114, in 45.5 s against 28.5 s.
pub const RATIO: f64 = 100.0;

/// Most iterations of one prediction (the footing's LCPs up to 35,000 rows converged in 15 to
/// 29 with a [`REDUCTION`] of 1e-10; level 8's, up to 19,761 rows, in at most 36 with 1e-14).
pub const MAX_ITERATIONS: usize = 50;

/// Fraction of the step to the boundary of z, w > 0 that is taken.
const STEP_FRACTION: f64 = 0.995;

/// What the predictor did.
#[derive(Debug, Clone)]
pub struct InteriorInfo {
    /// Iterations (factorizations) performed.
    pub iterations: usize,
    /// Both reductions of [`REDUCTION`] were reached.
    pub converged: bool,
    /// The predicted active set (one flag per LCP row).
    pub active: Vec<bool>,
    /// The last iterate's multipliers (one per LCP row), for the crossover
    /// ([`super::crossover`]).
    pub z: Vec<f64>,
}

/// Runs at most `max_iterations` interior-point iterations on the LCP of `s` with vector `q`
/// (from z = tau / U_ii, w = tau, tau = |q|_inf), Err if a bordered matrix cannot be factored.
///
/// Every prediction starts cold. Measured and not kept (a throwaway driver): a later pass's
/// prediction started from the last one's first iterate with z . w / m below f mu0 on the rows
/// it had (an added row at that mean, z_i U_ii = w_i). On footing level 7 the increments'
/// iterations summed to 454 / 438 / 425 / 448 / 496 (f = 1e-1 / 1e-2 / 1e-3 / 1e-4 / 1e-5)
/// against 500 cold, with the same pivots within 21; 1e-7 and 1e-10 made far more of both. On
/// level 8 with 1e-3: 609 iterations against 696 and 4,289 pivots against 4,287, but no faster:
/// 89.0 s against 85.9 s at the same time, and on level 7, alternating, 27.9 and 24.5 s against
/// 26.1 and 23.7 s.
pub fn predict_active_set(
    s: &Structure,
    q: &[f64],
    max_iterations: usize,
) -> Result<InteriorInfo, BorderedError> {
    let m = q.len();
    if m == 0 {
        return Ok(InteriorInfo {
            iterations: 0,
            converged: true,
            active: Vec::new(),
            z: Vec::new(),
        });
    }
    let mut row_of = vec![usize::MAX; s.cs.len()];
    for (i, &c) in s.incl.iter().enumerate() {
        row_of[c] = i;
    }
    let rows = Rows::new(s, &row_of);
    let scale: Vec<f64> = s
        .incl
        .iter()
        .map(|&c| {
            let u = s.cs.u_entry(s.block_of, c, c);
            if u > 0.0 && u.is_finite() {
                u
            } else {
                1.0
            }
        })
        .collect();
    let tau = q.iter().fold(f64::MIN_POSITIVE, |a, x| a.max(x.abs()));
    let mut z: Vec<f64> = scale.iter().map(|u| tau / u).collect();
    let mut w = vec![tau; m];
    let mz = rows.product(s, &z).0;
    let mut r: Vec<f64> = (0..m).map(|i| w[i] - mz[i] - q[i]).collect();
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let mean = |z: &[f64], w: &[f64]| z.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / m as f64;
    let (mu0, r0) = (mean(&z, &w), norm(&r));
    let mut iterations = 0;
    let mut converged = false;
    let mut factor: Option<Bordered> = None;
    while iterations < max_iterations {
        let mu = mean(&z, &w);
        if mu <= REDUCTION * mu0 && norm(&r) <= REDUCTION * r0 {
            converged = true;
            break;
        }
        iterations += 1;
        let d: Vec<f64> = w.iter().zip(&z).map(|(w, z)| w / z).collect();
        match &mut factor {
            None => factor = Some(Bordered::factor(s.stiff, s.cs, s.block_of, s.incl, &d)?),
            Some(a) => a.set_diagonal(&d)?,
        }
        let a = factor.as_ref().expect("factored above");
        let direction = |g: Vec<f64>| {
            let dz = a.solve_conditions(&g);
            let dw: Vec<f64> = (0..m).map(|i| g[i] - d[i] * dz[i] - r[i]).collect();
            (dz, dw)
        };
        // The affine step (sigma = 0): g = -w + r.
        let (dza, dwa) = direction((0..m).map(|i| r[i] - w[i]).collect());
        let alpha = step_to_boundary(&z, &dza, &w, &dwa).min(1.0);
        let mu_aff = (0..m)
            .map(|i| (z[i] + alpha * dza[i]) * (w[i] + alpha * dwa[i]))
            .sum::<f64>()
            / m as f64;
        let sigma = (mu_aff / mu).powi(3);
        let (dz, dw) = direction(
            (0..m)
                .map(|i| (sigma * mu - z[i] * w[i] - dza[i] * dwa[i]) / z[i] + r[i])
                .collect(),
        );
        let alpha = (STEP_FRACTION * step_to_boundary(&z, &dz, &w, &dw)).min(1.0);
        for i in 0..m {
            z[i] += alpha * dz[i];
            w[i] += alpha * dw[i];
            r[i] *= 1.0 - alpha;
        }
    }
    Ok(InteriorInfo {
        iterations,
        converged,
        active: (0..m).map(|i| z[i] * scale[i] > RATIO * w[i]).collect(),
        z,
    })
}

/// The largest alpha (at most 1 / STEP_FRACTION, so that a full step is possible) with
/// z + alpha dz >= 0 and w + alpha dw >= 0.
fn step_to_boundary(z: &[f64], dz: &[f64], w: &[f64], dw: &[f64]) -> f64 {
    z.iter()
        .zip(dz)
        .chain(w.iter().zip(dw))
        .filter(|(_, &d)| d < 0.0)
        .fold(1.0 / STEP_FRACTION, |a, (&x, &d)| a.min(-x / d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::{Conditions, Stiffness};
    use crate::lcp::bordered::{chain, lattice};
    use crate::lcp::lemke_bordered::{on_all_rows, solve_lemke_bordered};
    use crate::lcp::LemkeSettings;

    /// The predicted set is the set z > 0 of Lemke's solution (from the cold start), and Lemke
    /// started from it makes no pivot: its basis is feasible at once.
    fn assert_predicts(stiff: &Stiffness, cs: &Conditions, q: &[f64]) {
        on_all_rows(stiff, cs, |s| assert_predicts_on(s, q));
    }

    fn assert_predicts_on(s: &Structure, q: &[f64]) {
        let settings = LemkeSettings::default();
        let cold = solve_lemke_bordered(s, q, &settings, &vec![false; q.len()]).unwrap();
        let info = predict_active_set(s, q, MAX_ITERATIONS).unwrap();
        assert!(info.converged, "{q:?}: {} iterations", info.iterations);
        let solved: Vec<bool> = cold.z.iter().map(|&z| z > 0.0).collect();
        assert_eq!(info.active, solved, "{q:?}: z {:?}, w {:?}", cold.z, cold.w);
        let warm = solve_lemke_bordered(s, q, &settings, &info.active).unwrap();
        assert_eq!(warm.pivots, 0, "{q:?}");
    }

    #[test]
    fn predicts_lemkes_active_set_on_a_chain() {
        let (stiff, cs) = chain();
        for q in [[-1.0, -2.0, 0.5, -0.3], [2.0, -0.5, -4.0, 1.0], [-1.0; 4]] {
            assert_predicts(&stiff, &cs, &q);
        }
    }

    #[test]
    fn predicts_lemkes_active_set_on_a_lattice() {
        let (stiff, cs) = lattice();
        let q = [-1.0, 0.5, -2.0, -0.3, 0.2, -1.5, -0.7, -0.1, 1.0, -2.5];
        assert_predicts(&stiff, &cs, &q);
    }

    /// An LCP without rows needs no iteration (nor a factorization of K alone).
    #[test]
    fn an_empty_lcp_is_predicted_at_once() {
        let (stiff, cs) = chain();
        let block_of = cs.block_index();
        let s = Structure {
            stiff: &stiff,
            cs: &cs,
            incl: &[],
            block_of: &block_of,
        };
        let info = predict_active_set(&s, &[], MAX_ITERATIONS).unwrap();
        assert!(info.converged && info.iterations == 0 && info.active.is_empty());
    }

    /// With q >= 0 the solution is z = 0: nothing is predicted active.
    #[test]
    fn predicts_nothing_when_q_is_feasible() {
        let (stiff, cs) = lattice();
        assert_predicts(&stiff, &cs, &[1.0; 10]);
    }
}
