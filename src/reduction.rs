//! The reduction of one increment's system (paper eq. 43-46) to an LCP in the multipliers alone,
//! by eliminating du (the Schur complement), solved by Lemke (eq. 61-62). The paper's own eq.
//! 57-60 write this as the KKT system of a QP with Q = C K^-1 C^T, which is M only for associated
//! flow and leaves yield violated otherwise; M below is that of eq. 45 with du eliminated:
//!
//! ```text
//! K du - Phi dl = q,  v = d - C du + U dl >= 0,  dl >= 0,  v . dl = 0
//! du = K^-1 (q + Phi dl)  =>  v = r + M dl,  M = U - C K^-1 Phi,  r = d - C K^-1 q
//! ```
//!
//! Total conditions (the contact opening) use z = dl + shift, so the LCP solved is
//! w = (r - M shift) + M z.

use crate::assembly::{dot_free, Conditions, SparseVec, Stiffness};
use crate::lcp::bordered::BorderedError;
use crate::lcp::crossover;
use crate::lcp::interior::{predict_active_set, MAX_ITERATIONS};
use crate::lcp::lemke_bordered::{solve_lemke_bordered, Fallback, FallbackReason, Structure};
use crate::lcp::{
    restart_on_ray, solve_lemke_continued, solve_lemke_warm, Columns, LazyColumns, Lcp,
    LcpSolution, LcpStatus, LcpView, LemkeSettings, RayReport,
};
use faer::Mat;
use std::cell::RefCell;

/// The outcome of one reduced solve on a subset of the conditions.
#[derive(Debug, Clone)]
pub struct ReducedSolution {
    /// Multiplier increments dl of the included conditions (in their order).
    pub dl: Vec<f64>,
    /// Displacement increment on the free dofs.
    pub du: Vec<f64>,
    /// The LCP outcome.
    pub lcp: LcpSolution,
    /// After a ray: the restarts tried and M's definiteness ([`restart_on_ray`]).
    pub ray: RayReport,
    /// The LCP that was solved, M in full, when it was asked for (for export and independent
    /// checks; forming it costs every column that Lemke did not need).
    pub problem: Option<Lcp>,
    /// Columns of M that the solve formed (of `dl.len()`; before `problem` forms the rest).
    pub formed_columns: usize,
    /// Lemke was started on the bordered basis ([`LcpStrategy::bordered_from`]); `fallback`
    /// says whether it handed the LCP to the dense path.
    pub bordered: bool,
    /// On the bordered basis: why it handed the LCP to the dense path, if it did.
    pub fallback: Option<Fallback>,
    /// What the interior-point prediction of Lemke's start did ([`LcpStrategy::interior_from`]).
    pub interior: InteriorUse,
    /// |K du - Phi dl - q| over max(|q|, the increment's force level) (infinity norms,
    /// [`equilibrium_residual`]).
    pub equilibrium: f64,
}

/// The interior-point prediction of one reduced solve ([`crate::lcp::interior`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct InteriorUse {
    /// Its iterations (one factorization of the bordered matrix each; 0: not run).
    pub iterations: usize,
    /// Lemke's answer is the one from the predicted set: the iteration converged, and from its
    /// set (or from the crossover's vertex of it, [`InteriorUse::crossover`]) Lemke ended in a
    /// certified solution (else Lemke started from the guess).
    pub used: bool,
    /// A bordered matrix of the iteration did not factor, or the iteration converged but its
    /// set's M_ZZ did not factor and the crossover reached no vertex, or Lemke's path from the
    /// set (or the vertex) ended other than in a certified solution: Lemke started (again) from
    /// the guess (its pivots from the set are counted).
    pub dropped: bool,
    /// The predicted set's M_ZZ did not factor and Lemke started from the vertex of the
    /// crossover ([`crate::lcp::crossover`]).
    pub crossover: bool,
}

/// A later screening pass runs the interior-point prediction again only when it added more
/// than this fraction of its rows. Measured on footing level 7 (11,846 dofs; a throwaway
/// driver): 0.005 took 30.7 s, 0.02 32.8 s, every pass 43.4 s, the first pass only 40.4 s.
/// With the interior point's [`crate::lcp::interior::REDUCTION`] at 1e-14, on level 8 (two
/// runs at the same time): 0.005 89.5 s (4,287 pivots), every pass 109 s (2,989 pivots).
pub const INTERIOR_REPEAT: f64 = 0.005;

/// How the LCP of a reduced solve is solved.
#[derive(Debug, Clone, Copy)]
pub struct LcpStrategy<'a> {
    /// Lemke's settings.
    pub lemke: &'a LemkeSettings,
    /// Primal-dual active-set iterations that refine the guess first (0: off).
    pub predictor_iterations: usize,
    /// On the bordered basis, LCPs of at least this many rows start Lemke from the set that
    /// the interior-point iteration predicts ([`crate::lcp::interior`]; None: from `guess`).
    pub interior_from: Option<usize>,
    /// Covering-vector restarts after a ray of a non-PSD M ([`restart_on_ray`]).
    pub restarts: usize,
    /// Form a column of M only when the solver reads it (else all of M before the solve).
    pub lazy_columns: bool,
    /// Hold Lemke's basis as the sparse factor of its bordered block
    /// ([`crate::lcp::lemke_bordered`]) for LCPs of at least this many rows with a symmetric
    /// condition system (None: always the dense inverse).
    pub bordered_from: Option<usize>,
}

/// The columns K^-1 Phi_c of conditions c (free dofs), kept across the passes and increments of
/// an analysis: K is factored once, and a yield plane's Phi column does not change between
/// increments. A column is reused only while the condition's Phi column is exactly the one it was
/// solved for, so a changed gradient (another plane, another contact geometry) is solved again.
/// It holds one column of n_free doubles per condition that has ever entered an LCP solved on
/// the dense path (or whose column was formed anyway: a shifted condition, an LCP asked for in
/// full), where the paper's path forms them anew in every increment.
#[derive(Debug, Clone, Default)]
pub struct ColumnCache {
    /// Per condition index: the Phi column the stored solve belongs to, and K^-1 Phi_c (empty: none).
    phi: Vec<SparseVec>,
    x: Vec<Vec<f64>>,
}

impl ColumnCache {
    /// Forgets every column.
    pub fn clear(&mut self) {
        self.phi.clear();
        self.x.clear();
    }

    /// out += sum_c w_c K^-1 Phi_c over the pairs (c, w_c): from the kept columns when every one
    /// is kept for its current Phi, else by one refined solve K^-1 (sum_c w_c Phi_c) (no column
    /// is solved for this alone: after an LCP on the bordered basis, which forms none, that
    /// is one solve instead of one per condition). The two differ by rounding (unrefined
    /// columns against one refined solve): where the screening's margins take the solve (a
    /// column not kept, a changed Phi, `cache_columns: false`) which conditions are screened in
    /// can differ at rounding level, and the LCP that is solved, checked against all conditions,
    /// with it.
    pub fn add_combination(
        &self,
        stiff: &Stiffness,
        cs: &Conditions,
        weights: &[(usize, f64)],
        out: &mut [f64],
    ) {
        if weights.iter().all(|&(c, _)| self.has(cs, c)) {
            for &(c, w) in weights {
                for (o, x) in out.iter_mut().zip(&self.x[c]) {
                    *o += w * x;
                }
            }
            return;
        }
        let mut f = vec![0.0; stiff.map.nfree];
        for &(c, w) in weights {
            for (i, v) in stiff.map.on_free(&cs.phi[c]) {
                f[i] += w * v;
            }
        }
        for (o, x) in out.iter_mut().zip(stiff.solve(&f)) {
            *o += x;
        }
    }

    /// True when K^-1 Phi_c is kept for condition c's current Phi column.
    fn has(&self, cs: &Conditions, c: usize) -> bool {
        self.x.get(c).is_some_and(|x| !x.is_empty()) && self.phi[c] == cs.phi[c]
    }

    /// Makes K^-1 Phi_c available for every c in `incl`: the missing or changed ones are solved
    /// as one block of right-hand sides.
    fn prepare(&mut self, stiff: &Stiffness, cs: &Conditions, incl: &[usize]) {
        let nc = cs.len();
        if self.x.len() < nc {
            self.x.resize(nc, Vec::new());
            self.phi.resize(nc, Vec::new());
        }
        let missing: Vec<usize> = incl.iter().copied().filter(|&c| !self.has(cs, c)).collect();
        if missing.is_empty() {
            return;
        }
        let map = &stiff.map;
        let mut x = Mat::<f64>::zeros(map.nfree, missing.len());
        for (j, &c) in missing.iter().enumerate() {
            for (f, v) in map.on_free(&cs.phi[c]) {
                x[(f, j)] += v;
            }
        }
        stiff.solve_in_place(&mut x);
        for (j, &c) in missing.iter().enumerate() {
            self.x[c] = x.col_as_slice(j).to_vec();
            self.phi[c] = cs.phi[c].clone();
        }
    }
}

/// Forms r and, column by column as the solver reads them, M for the conditions `incl`
/// (eq. 45 with du eliminated, see the module doc: column j of M = U_j - C K^-1 Phi_j, from the
/// columns K^-1 Phi of `cache`),
/// solves the LCP with Lemke (eq. 61-62),
/// warm-started from the guessed active set `guess` (one flag per included condition; all
/// `false` is the cold start) or, with `strategy.predictor_iterations > 0`, from the active set that a
/// primal-dual active-set iteration predicts from that guess (the answer is always Lemke's;
/// the predictor reads all of M),
/// restarts with other covering vectors after a ray of a non-PSD M (at most
/// `strategy.restarts`, [`restart_on_ray`]), and recovers du = K^-1 (q + Phi dl).
///
/// Lemke reads only the columns of the variables that enter its basis (and of the guessed set),
/// so with `strategy.lazy_columns` the others are never formed; on the bordered basis of
/// `strategy.bordered_from` it reads none (only q's shift forms the columns of shifted total
/// conditions), unless it falls back to the dense path. On the dense path the solves K^-1 Phi
/// of all the included conditions are made first, as one block: measured, single solves on
/// demand for the columns Lemke reads cost more than the block (they are kept for the later
/// increments anyway). On the bordered basis they are not made (a column formed anyway is
/// solved alone, and the block is made on a fallback to the dense path or when `keep_problem`
/// asks for the whole LCP), and du takes one
/// refined solve ([`ColumnCache::add_combination`]): measured on footing level 7 (11,846
/// dofs), fast went from 110 s to 86 s.
///
/// `previous`: the conditions and the solution of an earlier pass of the same increment (the same
/// q and conditions). If that pass solved and its conditions are among `incl`, Lemke continues
/// from its final basis with the added conditions' w basic ([`solve_lemke_continued`]) instead
/// of the warm start from `guess` (unless a predictor is asked for, or the bordered basis of
/// `strategy.bordered_from` is used: its warm start from the last pass's active set is that
/// same basis, and it keeps no dense inverse to continue from).
///
/// On the bordered basis, an LCP of at least `strategy.interior_from` rows starts Lemke from
/// the set that the interior-point iteration predicts ([`crate::lcp::interior`]) instead of
/// `guess`: in the first pass, and in a later one that added more than [`INTERIOR_REPEAT`] of
/// its rows; when the iteration does not converge Lemke starts from `guess`; when the set's
/// M_ZZ does not factor Lemke starts from the vertex the crossover reaches from the last iterate
/// ([`crate::lcp::crossover`]); and when there is no such vertex or Lemke's path ends other than
/// in a certified solution, Lemke starts again from `guess` ([`ReducedSolution::interior`]
/// records which).
///
/// `keep_problem`: return the LCP with M in full in [`ReducedSolution::problem`].
#[allow(clippy::too_many_arguments)]
pub fn solve_increment(
    stiff: &Stiffness,
    q: &[f64],
    cs: &Conditions,
    incl: &[usize],
    guess: &[bool],
    strategy: LcpStrategy,
    cache: &mut ColumnCache,
    previous: Option<(&[usize], &ReducedSolution)>,
    keep_problem: bool,
    force_scale: f64,
) -> ReducedSolution {
    let settings = strategy.lemke;
    let map = &stiff.map;
    let k = incl.len();
    let u0 = stiff.solve(q);
    let shift: Vec<f64> = incl.iter().map(|&c| cs.shift[c]).collect();
    let block_of = cs.block_index();
    let structure = Structure {
        stiff,
        cs,
        incl,
        block_of: &block_of,
    };
    let bordered = !(strategy.predictor_iterations > 0 && k > 0)
        && strategy.bordered_from.is_some_and(|from| k >= from)
        && settings.covering.is_none()
        && structure.is_symmetric();
    // The bordered basis reads no column of M: the block of solves K^-1 Phi is made only if
    // it falls back to the dense path or the whole LCP is asked for (a shifted condition's
    // column for q is solved alone).
    if !bordered || keep_problem {
        cache.prepare(stiff, cs, incl);
    }
    let cache = RefCell::new(cache);
    // C's rows on the free dofs.
    let c_free: Vec<Vec<(usize, f64)>> = incl
        .iter()
        .map(|&c| map.on_free(&cs.c[c]).collect())
        .collect();
    let mut position = vec![usize::MAX; cs.len()];
    for (i, &c) in incl.iter().enumerate() {
        position[c] = i;
    }
    let r: Vec<f64> = incl
        .iter()
        .map(|&c| cs.d[c] - dot_free(&cs.c[c], map, &u0))
        .collect();
    // Column j of M: -C K^-1 Phi_j, plus U_ij for the included conditions i of j's block.
    let m = LazyColumns::new(k, |j| {
        let cj = incl[j];
        let mut cache = cache.borrow_mut();
        cache.prepare(stiff, cs, &[cj]);
        let xj = &cache.x[cj];
        let mut col: Vec<f64> = c_free
            .iter()
            .map(|row| -row.iter().map(|&(f, v)| v * xj[f]).sum::<f64>())
            .collect();
        let b = &cs.blocks[block_of[cj]];
        for (ci, &i) in (b.start..).zip(&position[b.start..b.start + b.len]) {
            if i != usize::MAX {
                col[i] += cs.u_entry(&block_of, ci, cj);
            }
        }
        col
    });
    if !strategy.lazy_columns {
        for j in 0..k {
            m.column(j);
        }
    }
    // q = r - M shift, column by column over the (few) total conditions with a shift.
    let mut qz = r;
    for (j, &sj) in shift.iter().enumerate() {
        if sj != 0.0 {
            for (q, mij) in qz.iter_mut().zip(m.column(j)) {
                *q -= mij * sj;
            }
        }
    }
    let view = LcpView { m: &m, q: &qz };
    // The earlier pass, if it solved and all its conditions are still in: old_rows[a] is the
    // row here of its row a.
    let carried = previous.and_then(|(pi, ps)| {
        let basis = ps.lcp.basis.as_ref()?;
        let old_rows: Option<Vec<usize>> = pi
            .iter()
            .map(|&c| Some(position[c]).filter(|&i| i != usize::MAX))
            .collect();
        Some((old_rows?, basis))
    });
    // On the bordered basis, the interior-point prediction replaces the guess: in the first
    // pass, and in a later one that added more than INTERIOR_REPEAT of its rows (a few added
    // rows cost Lemke less from the last pass's basis than a prediction costs).
    let mut interior = InteriorUse::default();
    let predict = bordered
        && strategy.interior_from.is_some_and(|from| k >= from)
        && previous
            .is_none_or(|(pi, _)| k.saturating_sub(pi.len()) as f64 > INTERIOR_REPEAT * k as f64);
    let (start, interior_z) = if predict {
        match predict_active_set(&structure, &qz, MAX_ITERATIONS) {
            Ok(info) => {
                interior.iterations = info.iterations;
                interior.used = info.converged;
                if info.converged {
                    (info.active, info.z)
                } else {
                    (guess.to_vec(), Vec::new())
                }
            }
            Err(_) => {
                interior.dropped = true;
                (guess.to_vec(), Vec::new())
            }
        }
    } else {
        (guess.to_vec(), Vec::new())
    };
    let dense;
    let mut fallback = None;
    let first = match &carried {
        _ if strategy.predictor_iterations > 0 && k > 0 => {
            let iterations = strategy.predictor_iterations;
            dense = Lcp {
                m: m.to_dense(),
                q: qz.clone(),
            };
            crate::lcp::pdas::solve_pdas_lemke(&dense, settings, Some(guess), iterations).0
        }
        _ if bordered => {
            let from_start = match solve_lemke_bordered(&structure, &qz, settings, &start) {
                // A predicted set whose M_ZZ does not factor (before any pivot): Lemke starts
                // from the vertex the crossover reaches from the interior point, if it reaches
                // one.
                Err(f)
                    if interior.used
                        && f.pivots == 0
                        && matches!(
                            f.reason,
                            FallbackReason::Factor(BorderedError::NotPositiveDefinite(_))
                        ) =>
                {
                    match crossover::vertex_of(&structure, &start, &interior_z) {
                        Some(vertex) => {
                            interior.crossover = true;
                            solve_lemke_bordered(&structure, &qz, settings, &vertex)
                        }
                        None => Err(f),
                    }
                }
                other => other,
            };
            // A predicted set whose M_ZZ does not factor, or whose path ends other than in a
            // certified solution: Lemke starts again from the guess, as without the
            // prediction, and the pivots spent are counted.
            let solved = match from_start {
                Err(f) if interior.used => {
                    interior.used = false;
                    interior.dropped = true;
                    match solve_lemke_bordered(&structure, &qz, settings, guess) {
                        Ok(mut sol) => {
                            sol.pivots += f.pivots;
                            Ok(sol)
                        }
                        Err(mut g) => {
                            g.pivots += f.pivots;
                            Err(g)
                        }
                    }
                }
                other => other,
            };
            match solved {
                Ok(sol) => sol,
                Err(f) => {
                    cache.borrow_mut().prepare(stiff, cs, incl);
                    let mut sol = solve_lemke_warm(view, settings, guess);
                    sol.pivots += f.pivots;
                    fallback = Some(f);
                    sol
                }
            }
        }
        Some((old_rows, basis)) => solve_lemke_continued(view, settings, basis, old_rows, guess),
        None => solve_lemke_warm(view, settings, guess),
    };
    let (sol, ray) = restart_on_ray(view, settings, first, strategy.restarts);
    let formed_columns = m.formed_count();
    let problem = keep_problem.then(|| Lcp {
        m: m.to_dense(),
        q: qz.clone(),
    });
    drop(m);
    let dl: Vec<f64> = if sol.status == LcpStatus::Solved {
        sol.z.iter().zip(&shift).map(|(z, s)| z - s).collect()
    } else {
        vec![0.0; k]
    };
    let mut du = u0;
    let weights: Vec<(usize, f64)> = incl
        .iter()
        .zip(&dl)
        .filter(|(_, &l)| l != 0.0)
        .map(|(&c, &l)| (c, l))
        .collect();
    cache.borrow().add_combination(stiff, cs, &weights, &mut du);
    let equilibrium = equilibrium_residual(stiff, q, cs, incl, &dl, &du, force_scale);
    ReducedSolution {
        dl,
        du,
        lcp: sol,
        ray,
        problem,
        formed_columns,
        bordered,
        fallback,
        interior,
        equilibrium,
    }
}

/// The out-of-balance of the second row of eq. 45 on the free dofs, |K du - Phi dl - q|_inf,
/// over max(|q|_inf, `force_scale`). |K du| is no scale (stiff contact springs make it large
/// with forces that cancel); `force_scale` is the increment's force level at every dof,
/// reactions included (see [`crate::stepping::Analysis::step_with`]): a displacement-controlled
/// increment can leave q at round-off (free dofs that the prescribed motion does not load), and
/// a residual at round-off over it would read as O(1).
pub fn equilibrium_residual(
    stiff: &Stiffness,
    q: &[f64],
    cs: &Conditions,
    incl: &[usize],
    dl: &[f64],
    du: &[f64],
    force_scale: f64,
) -> f64 {
    let mut res = stiff.apply(du);
    let scale = q
        .iter()
        .fold(force_scale.max(f64::MIN_POSITIVE), |a, v| a.max(v.abs()));
    for (&c, &l) in incl.iter().zip(dl) {
        for (f, v) in stiff.map.on_free(&cs.phi[c]) {
            res[f] -= v * l;
        }
    }
    // NaN-propagating maximum: a non-finite du or q must fail the certificate (f64::max drops
    // NaN).
    res.iter()
        .zip(q)
        .map(|(r, q)| (r - q).abs())
        .fold(0.0, |a: f64, x| if x.is_nan() || x > a { x } else { a })
        / scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::DofMap;
    use crate::lcp::lemke_bordered::FallbackReason;
    use crate::point::Point;

    /// A spring of stiffness k from dof 0 to dof 1 (dof 0 also grounded with k): K = [[2k, -k], [-k, k]].
    fn stiffness(k: f64) -> Stiffness {
        let points = [
            Point::spring(vec![0], &[1.0], k),
            Point::spring(vec![0, 1], &[-1.0, 1.0], k),
        ];
        Stiffness::assemble(&points, DofMap::new(2, &[])).unwrap()
    }

    /// K^-1 Phi by hand for K = [[2, -1], [-1, 1]] (k = 1): K^-1 = [[1, 1], [1, 2]]. A cached
    /// column is reused while its Phi column is unchanged and solved again when it changes.
    #[test]
    fn column_cache_solves_new_and_changed_columns() {
        let stiff = stiffness(1.0);
        let mut cs = Conditions {
            phi: vec![vec![(0, 1.0)], vec![(1, 1.0)]],
            d: vec![0.0; 2],
            ..Default::default()
        };
        let mut cache = ColumnCache::default();
        cache.prepare(&stiff, &cs, &[1]);
        assert!(cache.x[0].is_empty(), "only the included column is solved");
        let close = |x: &[f64], e: [f64; 2]| x.iter().zip(e).all(|(a, b)| (a - b).abs() < 1e-14);
        assert!(close(&cache.x[1], [1.0, 2.0]), "{:?}", cache.x[1]);
        cache.prepare(&stiff, &cs, &[0, 1]);
        assert!(close(&cache.x[0], [1.0, 1.0]), "{:?}", cache.x[0]);
        // Condition 1's gradient changes: its column is solved again, not reused.
        cs.phi[1] = vec![(0, 1.0), (1, -1.0)];
        cache.prepare(&stiff, &cs, &[0, 1]);
        assert!(close(&cache.x[1], [0.0, -1.0]), "{:?}", cache.x[1]);
        // A combination from the kept columns, 2 (1, 1) - (0, -1) = (2, 3), and, with a column
        // not kept (its Phi changed again), from one solve: 2 K^-1 e0 - K^-1 (e0 + e1) =
        // (2, 2) - (2, 3) = (0, -1).
        let weights = [(0, 2.0), (1, -1.0)];
        let mut kept = vec![0.0; 2];
        cache.add_combination(&stiff, &cs, &weights, &mut kept);
        assert!(close(&kept, [2.0, 3.0]), "{kept:?}");
        cs.phi[1] = vec![(0, 1.0), (1, 1.0)];
        let mut solved = vec![0.0; 2];
        cache.add_combination(&stiff, &cs, &weights, &mut solved);
        assert!(close(&solved, [0.0, -1.0]), "{solved:?}");
    }

    /// Two identical conditions on dof 0 of [`stiffness`] (k = 1: K^-1 = [[1, 1], [1, 2]]),
    /// Phi = C^T = e0 and U = [[10, 10], [10, 10]], so M = U - Phi^T K^-1 Phi = 9 in every
    /// entry: positive semidefinite and singular. With d = -9 and no load, w = -9 + 9 (z1 + z2):
    /// every z >= 0 with z1 + z2 = 1 solves it. The interior point ends at the centre of that
    /// set, z1 = z2 = 1/2, so both conditions are predicted active, and that set's M_ZZ is
    /// singular (A_Z's second pivot is 10 - 10 * 10 / 10 = 0). Its null space is (1, -1) /
    /// sqrt 2, orthogonal to z: the crossover moves along it to a vertex, (1, 0) or (0, 1),
    /// whose basis is feasible at once, and Lemke makes no pivot from it.
    #[test]
    fn a_predicted_set_that_is_no_basis_crosses_over_to_a_vertex() {
        let stiff = stiffness(1.0);
        let mut cs = Conditions::default();
        cs.push_block(
            0,
            &[0],
            |_, _| 1.0,
            |_, _| 1.0,
            vec![10.0; 4],
            &[-9.0, -9.0],
            &[0.0, 0.0],
        );
        let settings = LemkeSettings::default();
        let strategy = LcpStrategy {
            lemke: &settings,
            predictor_iterations: 0,
            interior_from: Some(0),
            restarts: 0,
            lazy_columns: true,
            bordered_from: Some(0),
        };
        let sol = solve_increment(
            &stiff,
            &[0.0; 2],
            &cs,
            &[0, 1],
            &[false, false],
            strategy,
            &mut ColumnCache::default(),
            None,
            false,
            1.0,
        );
        assert!(sol.bordered && sol.fallback.is_none());
        assert!(
            sol.interior.iterations > 0
                && sol.interior.crossover
                && sol.interior.used
                && !sol.interior.dropped,
            "{:?}",
            sol.interior
        );
        assert_eq!(sol.lcp.status, LcpStatus::Solved);
        assert_eq!(sol.lcp.pivots, 0);
        assert!(
            sol.lcp.certificate.holds(1e-12),
            "{:?}",
            sol.lcp.certificate
        );
        let total = sol.dl[0] + sol.dl[1];
        assert!((total - 1.0).abs() < 1e-12, "{:?}", sol.dl);
        assert!(sol.dl.contains(&0.0), "a vertex: {:?}", sol.dl);
    }

    /// An LCP without solution on the bordered basis: its ray hands the LCP to the dense path,
    /// whose ray is the answer, and the solution records that it fell back and why. Condition 3
    /// of [`crate::lcp::bordered::chain`] with U = 0 has M = -Phi^T K^-1 Phi = -1; d = -1 and no
    /// load give q = -1, so w = -1 - z >= 0 has no z >= 0.
    #[test]
    fn a_fallback_from_the_bordered_basis_is_recorded() {
        let (stiff, mut cs) = crate::lcp::bordered::chain();
        for b in cs.blocks.iter_mut() {
            b.u.iter_mut().for_each(|u| *u = 0.0);
        }
        cs.d[3] = -1.0;
        let settings = LemkeSettings::default();
        let strategy = LcpStrategy {
            lemke: &settings,
            predictor_iterations: 0,
            interior_from: None,
            restarts: 0,
            lazy_columns: true,
            bordered_from: Some(1),
        };
        let mut cache = ColumnCache::default();
        let sol = solve_increment(
            &stiff,
            &[0.0; 3],
            &cs,
            &[3],
            &[false],
            strategy,
            &mut cache,
            None,
            false,
            1.0,
        );
        assert_eq!(sol.lcp.status, LcpStatus::RayTermination);
        assert!(sol.bordered);
        let f = sol.fallback.expect("the bordered solve fell back");
        assert!(matches!(f.reason, FallbackReason::Ray), "{f}");
        // Its pivots (z0 entered) are counted in the total, the dense path's own after them.
        assert!(
            f.pivots >= 1 && sol.lcp.pivots > f.pivots,
            "{f}, {}",
            sol.lcp.pivots
        );
        // Below the threshold the dense path solves it alone.
        let dense = solve_increment(
            &stiff,
            &[0.0; 3],
            &cs,
            &[3],
            &[false],
            LcpStrategy {
                bordered_from: Some(2),
                ..strategy
            },
            &mut cache,
            None,
            false,
            1.0,
        );
        assert!(!dense.bordered && dense.fallback.is_none());
        assert_eq!(dense.lcp.pivots, sol.lcp.pivots - f.pivots);
    }
}
