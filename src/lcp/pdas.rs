//! Primal-dual active set (a semismooth Newton method on min(z, w / diag M) = 0) for the LCP
//! w = q + M z, z >= 0, w >= 0, z . w = 0, used as a PREDICTOR of the active set for a
//! warm-started Lemke ([`solve_pdas_lemke`]): the answer returned is always Lemke's, so it carries
//! Lemke's certificate whether the predictor converged or not.
//!
//! One iteration with the current active set A: z_I = 0, M_AA z_A = -q_A (dense LU), w = q + M z;
//! the next set is A' = { i : z_i > w_i / M_ii } (the row scaling by M_ii makes the rule
//! invariant under scaling of individual conditions; rows with M_ii <= 0 use 1). The iteration stops
//! when the set repeats (then z is complementary and, if z_A >= 0 and w_I >= 0, a solution), when
//! M_AA is numerically singular, or after `max_iterations`. For M-matrices the iteration is
//! monotone and finite (Hintermueller, Ito & Kunisch 2002); for general M (non-associated flow) it
//! may cycle, which is why it is only a predictor.

use super::{solve_lemke_warm, Lcp, LcpSolution, LemkeSettings};
use faer::Mat;

/// What the predictor did.
#[derive(Debug, Clone)]
pub struct PdasInfo {
    /// Iterations (linear solves) performed.
    pub iterations: usize,
    /// The active set repeated and the iterate was feasible (a solution up to rounding).
    pub converged: bool,
    /// The predicted active set (one flag per condition).
    pub active: Vec<bool>,
}

/// Runs the primal-dual active-set iteration from `start` (one flag per condition; `None`: the
/// conditions with q_i < 0).
pub fn predict_active_set(lcp: &Lcp, start: Option<&[bool]>, max_iterations: usize) -> PdasInfo {
    let n = lcp.q.len();
    let mut active: Vec<bool> = match start {
        Some(s) => {
            assert_eq!(s.len(), n, "start set has the wrong length");
            s.to_vec()
        }
        None => lcp.q.iter().map(|&q| q < 0.0).collect(),
    };
    let scale: Vec<f64> = (0..n)
        .map(|i| {
            let d = lcp.m[(i, i)];
            if d > 0.0 && d.is_finite() {
                d
            } else {
                1.0
            }
        })
        .collect();
    let mut best = active.clone();
    for it in 1..=max_iterations.max(1) {
        let a: Vec<usize> = (0..n).filter(|&i| active[i]).collect();
        let mut z = vec![0.0; n];
        if !a.is_empty() {
            let k = a.len();
            let maa = Mat::from_fn(k, k, |r, c| lcp.m[(a[r], a[c])]);
            let mut rhs = Mat::from_fn(k, 1, |r, _| -lcp.q[a[r]]);
            let lu = maa.partial_piv_lu();
            faer::linalg::solvers::Solve::solve_in_place(&lu, rhs.as_mut());
            if (0..k).any(|r| !rhs[(r, 0)].is_finite()) {
                return PdasInfo {
                    iterations: it,
                    converged: false,
                    active: best,
                };
            }
            for (r, &i) in a.iter().enumerate() {
                z[i] = rhs[(r, 0)];
            }
        }
        let w: Vec<f64> = (0..n)
            .map(|i| lcp.q[i] + a.iter().map(|&j| lcp.m[(i, j)] * z[j]).sum::<f64>())
            .collect();
        best.clone_from(&active);
        let next: Vec<bool> = (0..n).map(|i| z[i] > w[i] / scale[i]).collect();
        if next == active {
            let feasible = (0..n).all(|i| if active[i] { z[i] >= 0.0 } else { w[i] >= 0.0 });
            return PdasInfo {
                iterations: it,
                converged: feasible,
                active,
            };
        }
        active = next;
    }
    PdasInfo {
        iterations: max_iterations.max(1),
        converged: false,
        active: best,
    }
}

/// The active set predicted by [`predict_active_set`] (at most `max_iterations`), then Lemke
/// warm-started from it ([`solve_lemke_warm`], which falls back to the cold start if the warm
/// start does not end in a solution). The returned solution and certificate are Lemke's.
pub fn solve_pdas_lemke(
    lcp: &Lcp,
    settings: &LemkeSettings,
    start: Option<&[bool]>,
    max_iterations: usize,
) -> (LcpSolution, PdasInfo) {
    let info = predict_active_set(lcp, start, max_iterations);
    let sol = solve_lemke_warm(lcp, settings, &info.active);
    (sol, info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcp::{solve_lemke, LcpStatus};

    /// A random symmetric positive definite LCP (deterministic).
    fn spd(n: usize, seed: u64) -> Lcp {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let a = Mat::from_fn(n, n, |_, _| next());
        let mut m = &a * a.transpose();
        for i in 0..n {
            m[(i, i)] += n as f64 * 0.1;
        }
        let q = (0..n).map(|_| next()).collect();
        Lcp { m, q }
    }

    /// cond_inf(M_JJ) = |M_JJ|_inf |M_JJ^-1|_inf for the support J (1 for an empty J).
    fn kappa_of_support(lcp: &Lcp, z: &[f64]) -> f64 {
        let j: Vec<usize> = (0..z.len()).filter(|&i| z[i] > 0.0).collect();
        if j.is_empty() {
            return 1.0;
        }
        let k = j.len();
        let mjj = Mat::from_fn(k, k, |a, b| lcp.m[(j[a], j[b])]);
        let inv = faer::linalg::solvers::DenseSolveCore::inverse(&mjj.partial_piv_lu());
        let norm = |a: &Mat<f64>| {
            (0..k)
                .map(|r| (0..k).map(|c| a[(r, c)].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        norm(&mjj) * norm(&inv)
    }

    /// Forward-error constant of the z comparison (as K_FWD in tests/lcp.rs).
    const K_FWD: f64 = 16.0;

    /// The warm start from the predicted set reaches the cold start's z. Both are Lemke
    /// solutions of the same SPD (hence P-matrix) LCP, whose solution is unique: z_J solves
    /// M_JJ z_J = -q_J on the support J, and each of the two Gauss-Jordan/refined solves has a
    /// forward error of about n eps kappa z_scale, with kappa = cond_inf(M_JJ) and z_scale =
    /// max(|z|_inf, |q|_inf / |M|_inf) (the bound of tests/lcp.rs), so they differ by at most
    /// 2 n eps kappa z_scale; allowed: K_FWD = 16 times that unit (a factor 8 for the
    /// constants of the elimination bounds). Measured: kappa 12 to 24, worst error 4e-3 units.
    /// The pivots are measured, not bounded: a failed warm attempt plus its cold fallback can
    /// take more pivots than the cold start alone (only a converged prediction has a known
    /// count, 0).
    #[test]
    fn pdas_predicts_lemkes_active_set() {
        let n = 40;
        let mut worst = 0.0f64;
        for seed in 0..5 {
            let lcp = spd(n, seed);
            let cold = solve_lemke(&lcp, &LemkeSettings::default());
            let (sol, info) = solve_pdas_lemke(&lcp, &LemkeSettings::default(), None, 50);
            assert_eq!(cold.status, LcpStatus::Solved);
            assert_eq!(sol.status, LcpStatus::Solved);
            let kappa = kappa_of_support(&lcp, &cold.z);
            // z scale of the certificate module: max(|z|_inf, |q|_inf / |M|_inf).
            let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let m_inf = (0..n)
                .map(|r| (0..n).map(|c| lcp.m[(r, c)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let zs = inf(&cold.z).max(inf(&lcp.q) / m_inf);
            let unit = n as f64 * f64::EPSILON * kappa * zs;
            let err = sol
                .z
                .iter()
                .zip(&cold.z)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            worst = worst.max(err / unit);
            eprintln!(
                "pdas seed {seed}: converged {} in {} iterations, pivots {} (cold {}), \
                 kappa {kappa:.2e}, |z - z_cold| = {err:.1e} = {:.1e} n eps kappa z_scale",
                info.converged,
                info.iterations,
                sol.pivots,
                cold.pivots,
                err / unit
            );
            assert!(
                err <= K_FWD * unit,
                "seed {seed}: pdas + Lemke differs from cold Lemke by {err:e} > {:e}",
                K_FWD * unit
            );
            if info.converged {
                assert_eq!(
                    sol.pivots, 0,
                    "seed {seed}: a converged prediction needs no pivot"
                );
            }
        }
        eprintln!("pdas: worst |z - z_cold| / (n eps kappa z_scale) = {worst:.1e}");
    }
}
