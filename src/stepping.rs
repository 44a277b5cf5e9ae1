//! The load path: each increment is one LCP (no Newton iterations). Increment n -> n+1:
//! prescribed du_c, the residual q = F_ext(n+1) - F_int(n) - K_fc du_c (so no drift accumulates),
//! the conditions of every point, screening, the reduced LCP (eq. 43-46 with du eliminated,
//! [`crate::reduction`]; Lemke eq. 61-62), its certificate and the
//! state update. A step whose LCP has no solution is reported as data and stops the run.

use crate::assembly::{add_products, dot_free, Conditions, DofMap, Stiffness, StiffnessError};
use crate::lcp::{LcpStatus, LemkeSettings};
use crate::model::Model;
use crate::reduction::{solve_increment, ColumnCache, LcpStrategy};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::borrow::Cow;
use std::sync::OnceLock;

/// What [`Analysis::step_with`] calls for every LCP solved: (pass, the LCP with M in full, its
/// solution).
pub type EachLcp<'a> = dyn FnMut(usize, &crate::lcp::Lcp, &crate::lcp::LcpSolution) + 'a;

/// Rows of an LCP from which Lemke's basis is held as the sparse factor of its bordered block
/// ([`SolverSettings::bordered_basis_from`]). Measured on the footing study, `fast` (same pivots
/// and errors either way), with the sparse forward solves of the border columns: from 500 rows
/// against from 2,000, level 4 (LCPs up to 1,313 rows) 1.39 to 1.97 s against 2.21 to 2.38 s,
/// level 5 (up to 2,656) 4.74 to 4.80 s against 5.19 to 5.35 s; levels 2 and 3 (up to 450 and
/// 776 rows) even within the noise (from 250 against 2,000: 0.26 to 0.32 s against 0.28 to
/// 0.29 s, 0.64 to 0.75 s against 0.66 to 0.69 s). `make validate`'s footing took 33.6 s of CPU
/// (31.7 s from 250, 33.4 s from 1,000), measured while a single-threaded run used the other
/// core, against 45.8 s from 2,000 on the idle machine earlier the same day: the machine's
/// speed varies, so only the direction of that comparison is firm.
pub const BORDERED_BASIS_FROM: usize = 500;

/// Rows of an LCP on the bordered basis from which Lemke's start is predicted by the
/// interior-point iteration ([`SolverSettings::interior_prediction_from`]). Measured on the
/// footing (throwaway driver, pairs of runs at the same time, both orders): level 4 (LCPs up to
/// 1,313 rows) 1.56 to 1.67 s from 2,000 (no prediction) against 1.69 to 1.84 s from 500;
/// level 5 (up to 2,656 rows) 4.49 to 4.63 s against 4.40 to 4.46 s. From 500, against no
/// prediction: level 7 29.5 s against 85.7 s; level 6 10.6 s against 17.3 s and level 8 185 s
/// against 519 s (18,227 pivots against 73,450, 14,247 of them in the increment into collapse,
/// where the predicted sets did not factor), these two with every violated plane of a point
/// screened in per pass (`screen_per_block` = 24, measured the same on level 7: 29.3 s).
/// Again with the interior point's [`crate::lcp::interior::REDUCTION`] at 1e-14, from 500 and
/// from 1,000 rows run at the same time: level 7 25.3 s (1,427 pivots) and 27.6 s (2,228),
/// level 8 87.5 s (2,342) and 79.4 s (2,807), where from 2,000 level 7 took 27.3 and 27.8 s
/// (3,286 pivots) and level 8 87.0 s (4,287) in other pairs: fewer pivots, no time gain beyond
/// the machine's noise, so 2,000 stays.
pub const INTERIOR_PREDICTION_FROM: usize = 2000;

/// [`SolverSettings::state_tolerance`]: 1e-5 of the stress level. Measured (worst state excess
/// of a certified increment): 2.8e-6 on the footing's increment into collapse (validation mesh,
/// v at -2.8e-10 of its global scale), 9.1e-8 in the stress sweeps (increment 17 of a
/// 210-point model), 9.3e-14 on random models 1-200 and 2.2e-7 on 100,000 random models from
/// seed 1000; random model 353377 hid 0.033. Far below the yield polygons' facet resolution
/// (1 - cos(pi / 24) = 8.6e-3).
pub const STATE_TOLERANCE: f64 = 1e-5;

/// How increments are solved. Defaults live here.
#[derive(Debug, Clone)]
pub struct SolverSettings {
    /// Lemke's settings.
    pub lemke: LemkeSettings,
    /// Screen conditions by their trial margin (only those that can become active enter the LCP;
    /// the skipped ones are checked after the solve and added back if violated). `false` is the
    /// paper as written: every condition in M.
    pub screening: bool,
    /// Screen by the margins of the state predicted from the last increment (its multipliers
    /// scaled to this increment's load step: dl_p = dl_last (to - from) / (from - from_last),
    /// du_p = K^-1 (q + Phi dl_p)) instead of the elastic trial (dl = 0), which is what is used
    /// when there is no last increment or the load step changes sign. Only what enters the
    /// first pass changes, not the answer where the LCP's solution is unique (for a non-PSD M
    /// another screened set can lead Lemke to another solution): near collapse the elastic
    /// trial violates conditions all around the plastic zone that the solution leaves elastic,
    /// and each is a row of every pivot. Measured on the footing's study levels 3 to 5 (800 to 3,041 dofs): 28 to 30 %
    /// fewer rows in the largest LCP, 16 % fewer pivots and 29 to 40 % less time.
    pub extrapolated_screening: bool,
    /// Warm-start Lemke from the active set of the last increment (open contacts included).
    pub warm_start: bool,
    /// Keep the columns K^-1 Phi of the conditions across passes and increments
    /// ([`ColumnCache`]); `false` solves them again in every increment, as the paper does.
    pub cache_columns: bool,
    /// Form a column of M only when Lemke reads it: the columns of the variables that enter the
    /// basis and of the guessed active set ([`solve_increment`]; on the dense path the solves
    /// K^-1 Phi are made for every included condition, on the bordered basis for none).
    /// `false` forms M in full before every solve, as the paper does.
    pub lazy_columns: bool,
    /// In a later screening pass, continue Lemke from the last pass's final basis (the added
    /// conditions' w basic; [`solve_increment`]'s `previous`), instead of a warm start from the
    /// last pass's active set, which factors its M_GG anew. Only with `warm_start` (a
    /// continuation is a warm start). The same LCPs either
    /// way, so the same answers where they are unique. An LCP on the bordered basis
    /// ([`SolverSettings::bordered_basis_from`]) starts from the last pass's active set instead,
    /// which is the same basis.
    pub continue_passes: bool,
    /// Primal-dual active-set iterations that refine that guess before Lemke starts from it
    /// (0: off, the default: when its set makes the warm start fail, the cold fallback can end
    /// on a numerically false ray on large footing LCPs). Only a predictor: Lemke still solves
    /// and certifies every increment.
    pub predictor_iterations: usize,
    /// Rows of an LCP on the bordered basis from which Lemke's starting set is predicted by
    /// the interior-point iteration ([`crate::lcp::interior`], at most
    /// [`crate::lcp::interior::MAX_ITERATIONS`]; again in a later pass only after
    /// [`crate::reduction::INTERIOR_REPEAT`]); None: off, the warm start alone. Only a
    /// predictor: Lemke still solves and certifies every increment, from the predicted set when
    /// the iteration converged (from the crossover's vertex of it when its M_ZZ does not factor,
    /// [`crate::lcp::crossover`]), and again from the warm start when there is no such vertex
    /// or the path ends other than in a certified solution.
    pub interior_prediction_from: Option<usize>,
    /// How many of a point's violated conditions enter the LCP per pass (the most violated ones;
    /// a polygon vertex needs two). The others are checked after the solve.
    pub screen_per_block: usize,
    /// Maximum number of screen-solve-check passes per increment.
    pub max_passes: usize,
    /// Hold Lemke's basis as the sparse Cholesky of K bordered by the basic conditions
    /// ([`crate::lcp::lemke_bordered`]) instead of a dense inverse, for LCPs of at least this
    /// many rows of a symmetric condition system (associated flow, frictionless contact); None:
    /// always the dense inverse (the paper's way). Any end of that path other than a certified
    /// solution falls back to the dense path from the same guess.
    pub bordered_basis_from: Option<usize>,
    /// Lemke restarts with other covering vectors after a ray of a non-PSD M (non-associated
    /// flow, friction), where the ray of d = 1 proves nothing ([`crate::lcp::restart_on_ray`]).
    /// Each restart is a cold solve. Measured on the psi = 0, phi = 30 footing (validation
    /// mesh): the second restart solved an increment whose d = 1 start had ended on a ray; at
    /// the later increments where three restarts failed, five other d (diag M, four random)
    /// failed too.
    pub covering_restarts: usize,
    /// Halvings of an increment that ended on a ray of a non-PSD M, in
    /// [`Analysis::step_cutting`] (0: none, the default; `Analysis::step` never cuts).
    pub ray_cuts: usize,
    /// Relative tolerance of the feasibility check of the conditions (v >= -tol * scale), on
    /// the scale |d| + sum_j |C_ij| max |du| + |U dl|: the rounding of v when du's error is as
    /// large as its largest entry.
    pub feasibility_tolerance: f64,
    /// The same check on each condition's own magnitudes L = |d| + sum_j |C_ij du_j| + |U dl|,
    /// v >= -(local tol L + 100 eps G) with G the first scale: a guard against gross errors
    /// that the first scale hides when a near-rigid motion makes max |du| large against the
    /// strains (random model 261447 of `tests/stress.rs`: a state whose recovered stresses
    /// violated a yield plane by half the stress scale passed the first check at -5e-10, with
    /// v / L = -0.5). Loose, because du carries its solve error relative to G into every
    /// condition: measured v / L down to -1.6e-3 on the footing pushed to 8 b in 100
    /// increments (v / G -4.6e-10), -9e-9 on Hertz.
    pub local_feasibility_tolerance: f64,
    /// Largest equilibrium residual ([`crate::reduction::equilibrium_residual`]) of a certified
    /// increment: far
    /// above round-off (1e-16 cond(K)), far below any physical effect; beyond it K is too
    /// ill-conditioned (e.g. a penalty stiffness far above the body's) to trust the step.
    pub equilibrium_tolerance: f64,
    /// Largest condition excess of the state a certified increment ends in
    /// ([`crate::point::Point::condition_excess`]: a . s - k on the stresses after the increment,
    /// over |k| + |a|_1 S with S the largest stress of the point's kind). The checks of v are on
    /// the scales of the increment's terms, and a near-mechanism makes those terms far larger
    /// than the stresses: random model 353377 of `tests/stress.rs` (4 T3, a frictional
    /// contact, loaded past collapse) ended an increment with multipliers 1e5 times the yield
    /// strain, v at -8.8e-12 of its global scale and equilibrium at 5.8e-7, and a friction
    /// condition exceeded by 14 % of its bound (excess 0.033 on this scale).
    pub state_tolerance: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            lemke: LemkeSettings::default(),
            screening: true,
            extrapolated_screening: true,
            warm_start: true,
            cache_columns: true,
            lazy_columns: true,
            continue_passes: true,
            predictor_iterations: 0,
            interior_prediction_from: Some(INTERIOR_PREDICTION_FROM),
            screen_per_block: 1,
            max_passes: 50,
            bordered_basis_from: Some(BORDERED_BASIS_FROM),
            covering_restarts: 3,
            ray_cuts: 0,
            feasibility_tolerance: 1e-9,
            local_feasibility_tolerance: 1e-2,
            equilibrium_tolerance: 1e-6,
            state_tolerance: STATE_TOLERANCE,
        }
    }
}

/// The record of one increment: its status and its certificate.
#[derive(Debug, Clone, Serialize)]
pub struct StepRecord {
    /// Increment number (1-based).
    pub step: usize,
    /// Load factor reached (or attempted, when the step failed).
    pub load_factor: f64,
    /// How the final LCP of the increment ended.
    pub status: LcpStatus,
    /// Lemke pivots, summed over the passes.
    pub pivots: usize,
    /// All conditions emitted in the increment.
    pub conditions: usize,
    /// Conditions in the last LCP.
    pub in_lcp: usize,
    /// Conditions screened out of the last LCP (each checked feasible after the solve).
    pub screened_out: usize,
    /// Columns of the last LCP's M that were formed (of `in_lcp`; all of them without
    /// [`SolverSettings::lazy_columns`]).
    pub formed_columns: usize,
    /// Conditions with z > 0 in the solution.
    pub active: usize,
    /// Screen-solve-check passes.
    pub passes: usize,
    /// Covering-vector restarts tried after rays (summed over the passes).
    pub restarts: usize,
    /// Passes whose LCP was started on the bordered basis
    /// ([`SolverSettings::bordered_basis_from`]), those that fell back included.
    pub bordered_passes: usize,
    /// Passes whose Lemke started from the interior-point prediction
    /// ([`SolverSettings::interior_prediction_from`]).
    pub interior_passes: usize,
    /// The prediction's iterations (one factorization of the bordered matrix each), summed
    /// over all the passes that ran it.
    pub interior_iterations: usize,
    /// Passes whose prediction was dropped ([`crate::reduction::InteriorUse::dropped`]): a
    /// bordered matrix of the iteration did not factor, or its set's M_ZZ did not factor as
    /// Lemke's basis and the crossover reached no vertex, or Lemke's path from the set (or the
    /// vertex) ended other than in a certified solution; Lemke started (again) from the warm
    /// start.
    pub interior_dropped: usize,
    /// Passes whose predicted set did not factor and whose Lemke started from the vertex of
    /// the crossover ([`crate::reduction::InteriorUse::crossover`]).
    pub interior_crossovers: usize,
    /// Per pass whose bordered solve handed its LCP to the dense path: the pass, the pivots it
    /// had spent and why ([`crate::lcp::lemke_bordered::Fallback`]).
    pub fallbacks: Vec<String>,
    /// |K du - Phi dl - q| over max(|q|, the increment's force level at every dof)
    /// ([`crate::reduction::equilibrium_residual`]).
    pub equilibrium: f64,
    /// max |min(z, w)| of the LCP, relative (lcp certificate).
    pub complementarity: f64,
    /// Smallest v of all conditions (screened ones included) over its scale; a condition that
    /// fails the local check ([`SolverSettings::local_feasibility_tolerance`]) enters as
    /// tol v / (local tol L + 100 eps G), below -tol; >= -tol is feasible.
    pub feasibility: f64,
    /// The worst condition excess of the state the increment ends in
    /// ([`SolverSettings::state_tolerance`]); -inf for a model without conditions, NaN for a
    /// state that is NaN somewhere, 0 when the LCP did not solve (not evaluated).
    pub state_excess: f64,
    /// The LCP solved, every condition is feasible within the tolerance, equilibrium holds and
    /// the state's conditions hold within [`SolverSettings::state_tolerance`].
    pub certified: bool,
    /// Continuum points with a yield law whose out-of-plane stress s_z = nu (s_x + s_y) is not
    /// between their in-plane principal stresses after the increment: there the planes' in-plane
    /// Mohr-Coulomb criterion is not the 3D one ([`crate::point::Point::out_of_plane_is_intermediate`]).
    pub out_of_plane_outside: usize,
    /// Continuum points with a yield law, those that `out_of_plane_outside` checks.
    pub out_of_plane_checked: usize,
    /// For an increment without a solution: the points whose conditions are basic (z > 0) in
    /// Lemke's last basis, e.g. the points on the ray (at most 12 listed).
    pub involved: Vec<String>,
    /// For an increment that ended on a ray: the spectrum of the symmetric part of its last LCP's
    /// M; a negative eigenvalue means the ray is no proof that this LCP has no solution.
    pub spectrum: Option<crate::lcp::SymmetricSpectrum>,
}

impl StepRecord {
    /// True when the step solved and its certificate holds.
    pub fn ok(&self) -> bool {
        self.status == LcpStatus::Solved && self.certified
    }

    /// True for a ray of a PSD M: in exact arithmetic a proof that this (screened) LCP has no
    /// solution, so a smaller increment is no remedy of the method.
    pub fn ray_proves_infeasible(&self) -> bool {
        self.status == LcpStatus::RayTermination && self.spectrum.is_some_and(|s| s.is_psd())
    }

    /// What follows the status in a failed step's message ([`StepFailure`]): the points
    /// involved, what a ray means ([`StepRecord::ray_meaning`]) and the passes that fell back
    /// from the bordered basis to the dense path, the last two only when there are any.
    pub fn failure_details(&self) -> String {
        let mut parts = vec![format!("points involved: {}", self.involved.join("; "))];
        let ray = self.ray_meaning();
        if !ray.is_empty() {
            parts.push(ray);
        }
        if !self.fallbacks.is_empty() {
            parts.push(format!(
                "the bordered basis fell back to the dense path ({})",
                self.fallbacks.join("; ")
            ));
        }
        parts.join("; ")
    }

    /// What a ray means for this increment, from [`StepRecord::spectrum`] (empty for any other
    /// status). The LCP is the screened one: a proof covers its `in_lcp` conditions with the
    /// `screened_out` others held at zero, not the increment with every condition.
    pub fn ray_meaning(&self) -> String {
        if self.status != LcpStatus::RayTermination {
            return String::new();
        }
        match self.spectrum {
            Some(s) if !s.is_psd() => format!(
                "M is not positive semidefinite ({} eigenvalues of its symmetric part below -{:.0e} \
                 of the largest, the smallest {:.3e} against {:.3e}), so the ray does not prove \
                 that no solution exists",
                s.negative,
                crate::lcp::PSD_TOLERANCE,
                s.min,
                s.max
            ),
            Some(_) => format!(
                "M is positive semidefinite, so in exact arithmetic the ray proves that this LCP \
                 has no solution (its {} conditions, with the {} screened out held at zero)",
                self.in_lcp, self.screened_out
            ),
            None => format!(
                "M's definiteness was not checked (more than {} conditions)",
                crate::lcp::SPECTRUM_MAX_CONDITIONS
            ),
        }
    }
}

/// A run that stopped: the failed step's record.
#[derive(Debug, Clone, thiserror::Error)]
#[error("increment {} (load factor {}) ended without a solution: {:?} after {} pivots with {} conditions in the LCP; {}", .0.step, crate::report::format::format_sig(.0.load_factor, 15), .0.status, .0.pivots, .0.in_lcp, .0.failure_details())]
pub struct StepFailure(pub Box<StepRecord>);

/// An analysis in progress: the model with its state, the factored K and the history.
pub struct Analysis {
    /// The model (its points carry the state).
    pub model: Model,
    /// K on the free dofs, factored once.
    pub stiffness: Stiffness,
    /// Total displacements.
    pub u: Vec<f64>,
    /// Current load factor.
    pub factor: f64,
    /// One record per increment.
    pub history: Vec<StepRecord>,
    /// One record per Newton increment ([`Analysis::step_newton`], [`crate::newton`]).
    pub newton_history: Vec<crate::newton::NewtonRecord>,
    /// Per condition: its multiplier changed in the last increment (dl != 0).
    pub(crate) active: Vec<bool>,
    /// K^-1 Phi columns kept across passes and increments.
    columns: ColumnCache,
    /// The last increment's multipliers: the screening's predictor.
    predictor: Predictor,
    /// Per point: w B^T D B, made on first use by [`crate::newton`]'s tangents.
    pub(crate) elastic_stiffness: OnceLock<Vec<DMatrix<f64>>>,
    /// The largest stress (inf-norm) of a continuum point and of a contact point that the
    /// certified increments have ended in: the scale of [`SolverSettings::state_tolerance`].
    stress_level: [f64; 2],
}

/// dl of the last increment of the LCP path (per condition) and that increment's load step:
/// the predictor of [`SolverSettings::extrapolated_screening`].
#[derive(Debug, Clone, Default)]
struct Predictor {
    dl: Vec<f64>,
    step: f64,
}

impl Predictor {
    /// The screening's trial margins v = d - C du_t + U dl_t of the conditions `cs` for an
    /// increment of load step `step` with residual load `q`: du_t = K^-1 (q + Phi dl_t), with
    /// dl_t the last increment's multipliers scaled to this step (`extrapolate`, when there is
    /// a last increment of the same conditions and the step keeps its sign), else dl_t = 0 (the
    /// elastic trial).
    #[allow(clippy::too_many_arguments)]
    fn margins(
        &self,
        stiff: &Stiffness,
        columns: &ColumnCache,
        step: f64,
        q: &[f64],
        cs: &Conditions,
        block_of: &[usize],
        extrapolate: bool,
    ) -> Vec<f64> {
        let nc = cs.len();
        let scale = step / self.step;
        let dl: Vec<f64> = if extrapolate && self.dl.len() == nc && scale.is_finite() && scale > 0.0
        {
            self.dl.iter().map(|l| l * scale).collect()
        } else {
            vec![0.0; nc]
        };
        let mut trial = stiff.solve(q);
        let weights: Vec<(usize, f64)> = (0..nc)
            .filter(|&c| dl[c] != 0.0)
            .map(|c| (c, dl[c]))
            .collect();
        columns.add_combination(stiff, cs, &weights, &mut trial);
        (0..nc)
            .map(|i| {
                let b = &cs.blocks[block_of[i]];
                let udl: f64 = (b.start..b.start + b.len)
                    .map(|j| cs.u_entry(block_of, i, j) * dl[j])
                    .sum();
                cs.d[i] - dot_free(&cs.c[i], &stiff.map, &trial) + udl
            })
            .collect()
    }
}

impl Analysis {
    /// Assembles and factorizes K (once for the whole analysis).
    pub fn new(model: Model) -> Result<Self, StiffnessError> {
        let constrained: Vec<usize> = model.prescribed.iter().map(|p| p.0).collect();
        let map = DofMap::new(model.ndof, &constrained);
        let stiffness = Stiffness::assemble(&model.points, map)?;
        let u = vec![0.0; model.ndof];
        Ok(Analysis {
            model,
            stiffness,
            u,
            factor: 0.0,
            history: Vec::new(),
            newton_history: Vec::new(),
            active: Vec::new(),
            columns: ColumnCache::default(),
            predictor: Predictor::default(),
            elastic_stiffness: OnceLock::new(),
            stress_level: [0.0; 2],
        })
    }

    /// F_int = sum w B^T s over the points, minus the exact contact forces.
    pub fn internal_force(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.model.ndof];
        for p in &self.model.points {
            p.add_internal_force(&mut f);
        }
        for c in &self.model.exact {
            c.add_internal_force(&mut f);
        }
        f
    }

    /// The condition system at the current state.
    fn conditions(&self) -> Conditions {
        let mut cs = Conditions::from_points(&self.model.points);
        let n = self.model.points.len();
        for (i, c) in self.model.exact.iter().enumerate() {
            c.emit(n + i, &mut cs);
        }
        cs
    }

    /// The prescribed displacements' increment du_c to load factor `to` (zero on the free dofs).
    pub(crate) fn prescribed_increment(&self, to: f64) -> Vec<f64> {
        let mut du_c = vec![0.0; self.model.ndof];
        for &(dof, v) in &self.model.prescribed {
            du_c[dof] = (to - self.factor) * v;
        }
        du_c
    }

    /// Runs the increments to the given load factors; stops at the first failed step.
    pub fn run(&mut self, factors: &[f64], settings: &SolverSettings) -> Result<(), StepFailure> {
        for &f in factors {
            let rec = self.step(f, settings);
            if !rec.ok() {
                return Err(StepFailure(Box::new(rec)));
            }
        }
        Ok(())
    }

    /// One increment to load factor `to`. On failure the state is left unchanged and the record
    /// says why.
    pub fn step(&mut self, to: f64, settings: &SolverSettings) -> StepRecord {
        self.step_with(to, settings, None)
    }

    /// [`Analysis::step`], with increment cutting after a ray that proves nothing: if the
    /// increment ends as `RayTermination` and its M is not known to be positive semidefinite
    /// ([`StepRecord::ray_meaning`]; non-associated flow, friction), the rest of the way to `to`
    /// is retried from the current state in 2, 4, ..., 2^`settings.ray_cuts` equal
    /// sub-increments. Each LCP is still one Lemke solve with its own certificate; a smaller
    /// increment is a different LCP, which may have a solution where the large one's Lemke path
    /// ended on a ray. Every attempt stays in the history (the failed ones as failed, so the
    /// history shows what was tried). Returns the last record and the number of halvings used.
    pub fn step_cutting(&mut self, to: f64, settings: &SolverSettings) -> (StepRecord, usize) {
        self.cut_increment(
            to,
            settings.ray_cuts,
            &mut |an, f| an.step(f, settings),
            &|rec| rec.status == LcpStatus::RayTermination && !rec.ray_proves_infeasible(),
            &StepRecord::ok,
        )
    }

    /// Increment cutting of either path: `step` to `to`; while the record calls for a `retry`
    /// (at most `max_cuts` times), the rest of the way from the current (last converged) load
    /// factor is stepped again in 2, 4, ..., 2^`max_cuts` equal sub-increments, stopping at the
    /// first that is not `ok`. Returns the last record and the number of halvings used.
    pub(crate) fn cut_increment<R>(
        &mut self,
        to: f64,
        max_cuts: usize,
        step: &mut dyn FnMut(&mut Analysis, f64) -> R,
        retry: &dyn Fn(&R) -> bool,
        ok: &dyn Fn(&R) -> bool,
    ) -> (R, usize) {
        let mut rec = step(self, to);
        let mut cuts = 0;
        while cuts < max_cuts && retry(&rec) {
            cuts += 1;
            let (from, pieces) = (self.factor, 1usize << cuts);
            for k in 1..=pieces {
                rec = step(self, from + (to - from) * k as f64 / pieces as f64);
                if !ok(&rec) {
                    break;
                }
            }
        }
        (rec, cuts)
    }

    /// [`Analysis::step`], calling `each_lcp(pass, lcp, solution)` for every LCP solved in the
    /// increment (one per screening pass), e.g. to export it: M is then formed in full.
    pub fn step_with(
        &mut self,
        to: f64,
        settings: &SolverSettings,
        mut each_lcp: Option<&mut EachLcp<'_>>,
    ) -> StepRecord {
        let map = &self.stiffness.map;
        let du_c = self.prescribed_increment(to);
        // q = F_ext(n+1) - F_int(n) - K_fc du_c on the free dofs.
        let mut rhs = self.internal_force();
        add_products(
            &self.model.points,
            |_, p| Cow::Owned(p.stiffness()),
            &du_c,
            &mut rhs,
        );
        // The increment's force level at every dof, reactions included: the scale of the
        // equilibrium certificate where q itself is at round-off
        // ([`crate::reduction::equilibrium_residual`]).
        let force_scale = rhs
            .iter()
            .zip(&self.model.load)
            .fold(0.0f64, |a, (r, l)| a.max(r.abs()).max((to * l).abs()));
        let q: Vec<f64> = map
            .free
            .iter()
            .enumerate()
            .filter_map(|(g, f)| f.map(|_| to * self.model.load[g] - rhs[g]))
            .collect();
        let mut cs = self.conditions();
        cs.apply_prescribed(map, &du_c);
        let nc = cs.len();
        if self.active.len() != nc {
            self.active = vec![false; nc];
        }
        // Screening, condition by condition: those violated by the trial, open (a total
        // variable with shift > 0) or active in the last increment enter the LCP.
        let block_of = cs.block_index();
        let mut guess_active: Vec<bool> = (0..nc)
            .map(|i| self.active[i] || cs.shift[i] > 0.0)
            .collect();
        let mut included = vec![!settings.screening; nc];
        if settings.screening && nc > 0 {
            let margin = self.predictor.margins(
                &self.stiffness,
                &self.columns,
                to - self.factor,
                &q,
                &cs,
                &block_of,
                settings.extrapolated_screening,
            );
            for (i, inc) in included.iter_mut().enumerate() {
                *inc = self.active[i] || cs.shift[i] > 0.0;
            }
            // Only violated conditions. Measured on footing level 8 (a throwaway driver; 14,134
            // pivots, 9,806 of them in the increment into collapse): also those within 1e-3 (or
            // 1e-2) of their bound, 15,777 (16,291) pivots, 11,657 (11,651) in that increment;
            // also the cyclic neighbours of every active plane of a polygon (one or two on each
            // side), fewer pivots on level 7 (3,853 and 3,881 against 4,957) but not on level 8
            // (22,645 and 14,962), where the predicted sets of the collapse still did not factor
            // (all with the interior point stopped at a reduction of 1e-10).
            add_most_violated(&cs, &margin, settings.screen_per_block, 0.0, &mut included);
        }
        if !settings.cache_columns {
            self.columns.clear();
        }
        let mut pivots = 0;
        let mut restarts = 0;
        let mut passes = 0;
        let mut bordered_passes = 0;
        let (mut interior_passes, mut interior_iterations, mut interior_dropped) = (0, 0, 0);
        let mut interior_crossovers = 0;
        let mut fallbacks = Vec::new();
        let mut previous: Option<(Vec<usize>, crate::reduction::ReducedSolution)> = None;
        loop {
            passes += 1;
            let incl: Vec<usize> = (0..nc).filter(|&i| included[i]).collect();
            // The first pass guesses the last increment's active set, later passes the previous
            // pass's solution.
            let guess: Vec<bool> = incl
                .iter()
                .map(|&i| settings.warm_start && guess_active[i])
                .collect();
            let sol = solve_increment(
                &self.stiffness,
                &q,
                &cs,
                &incl,
                &guess,
                LcpStrategy {
                    lemke: &settings.lemke,
                    predictor_iterations: if settings.warm_start {
                        settings.predictor_iterations
                    } else {
                        0
                    },
                    // A prediction dropped in an earlier pass of this increment (a mechanism
                    // whose set was no basis, the crossover's vertex included) is not made
                    // again: on footing level 8, before the crossover made both of the
                    // collapse's failed predictions bases, that saved the 31 iterations of a
                    // third prediction that was dropped too (the same pivots).
                    interior_from: settings
                        .interior_prediction_from
                        .filter(|_| interior_dropped == 0),
                    restarts: settings.covering_restarts,
                    lazy_columns: settings.lazy_columns,
                    bordered_from: settings.bordered_basis_from,
                },
                &mut self.columns,
                previous.as_ref().map(|(pi, ps)| (pi.as_slice(), ps)),
                each_lcp.is_some(),
                force_scale,
            );
            if let (Some(f), Some(problem)) = (each_lcp.as_mut(), &sol.problem) {
                f(passes, problem, &sol.lcp);
            }
            pivots += sol.lcp.pivots;
            restarts += sol.ray.restarts;
            bordered_passes += usize::from(sol.bordered);
            interior_passes += usize::from(sol.interior.used);
            interior_iterations += sol.interior.iterations;
            interior_dropped += usize::from(sol.interior.dropped);
            interior_crossovers += usize::from(sol.interior.crossover);
            if let Some(f) = &sol.fallback {
                fallbacks.push(format!("pass {passes}: {f}"));
            }
            let mut record = StepRecord {
                step: self.history.len() + 1,
                load_factor: to,
                status: sol.lcp.status,
                pivots,
                conditions: cs.len(),
                in_lcp: incl.len(),
                screened_out: cs.len() - incl.len(),
                formed_columns: sol.formed_columns,
                active: sol.lcp.z.iter().filter(|&&z| z > 0.0).count(),
                passes,
                restarts,
                bordered_passes,
                interior_passes,
                interior_iterations,
                interior_dropped,
                interior_crossovers,
                fallbacks: fallbacks.clone(),
                equilibrium: sol.equilibrium,
                complementarity: sol.lcp.certificate.complementarity,
                feasibility: 0.0,
                state_excess: 0.0,
                certified: false,
                out_of_plane_outside: 0,
                out_of_plane_checked: 0,
                involved: Vec::new(),
                spectrum: None,
            };
            if sol.lcp.status != LcpStatus::Solved {
                let mut owners: Vec<usize> = incl
                    .iter()
                    .zip(&sol.lcp.z)
                    .filter(|(_, &z)| z > 0.0)
                    .map(|(&c, _)| cs.blocks[block_of[c]].owner)
                    .collect();
                owners.dedup();
                record.involved = owners.iter().take(12).map(|&o| self.describe(o)).collect();
                record.spectrum = sol.ray.spectrum;
                self.history.push(record.clone());
                return record;
            }
            let mut dl = vec![0.0; cs.len()];
            for ((&c, &l), &z) in incl.iter().zip(&sol.dl).zip(&sol.lcp.z) {
                dl[c] = l;
                guess_active[c] = z > 0.0;
            }
            // Feasibility of every condition: v = d - C du + U dl, on the global and on the
            // local scale (see SolverSettings).
            let mut worst = f64::INFINITY;
            let mut margin = vec![f64::INFINITY; nc];
            let du_max = sol.du.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for (i, row) in cs.c.iter().enumerate() {
                let (cdu, cdu_abs) = map
                    .on_free(row)
                    .map(|(f, c)| c * sol.du[f])
                    .fold((0.0, 0.0), |(s, a), t| (s + t, a + t.abs()));
                let c_abs: f64 = row.iter().map(|(_, c)| c.abs()).sum();
                let b = &cs.blocks[block_of[i]];
                let udl: f64 = (b.start..b.start + b.len)
                    .map(|j| cs.u_entry(&block_of, i, j) * dl[j])
                    .sum();
                let v = cs.d[i] - cdu + udl;
                let base = cs.d[i].abs() + udl.abs() + f64::MIN_POSITIVE;
                // Global: v >= -tol G. Local: v >= -(local_tol L + 100 eps G), each condition
                // to local_tol of its own magnitudes L, but never finer than rounding of G (a
                // condition whose every term is round-off of the global sums is not checked
                // locally); in units of tol for `feasibility`.
                let global = base + c_abs * du_max;
                let local = settings.local_feasibility_tolerance * (base + cdu_abs)
                    + 100.0 * f64::EPSILON * global;
                // A local violation enters `feasibility` below -tol; otherwise it reports the
                // global value.
                worst = worst.min(v / global);
                if v < -local {
                    worst = worst.min(settings.feasibility_tolerance * v / local);
                }
                // Screening adds back on the global scale only: the local check certifies the
                // last pass, it does not change which conditions the passes solve.
                if !included[i] {
                    margin[i] = v / global;
                }
            }
            let violated = add_most_violated(
                &cs,
                &margin,
                settings.screen_per_block,
                -settings.feasibility_tolerance,
                &mut included,
            );
            record.feasibility = if worst.is_finite() { worst } else { 0.0 };
            if violated && passes < settings.max_passes {
                // Kept (its basis) only for a continuation of the next pass.
                previous = (settings.continue_passes && settings.warm_start).then_some((incl, sol));
                continue;
            }
            let du = map.extend(&sol.du, &du_c);
            let mut block_dl: Vec<Option<DVector<f64>>> =
                vec![None; self.model.points.len() + self.model.exact.len()];
            for b in &cs.blocks {
                block_dl[b.owner] = Some(DVector::from_column_slice(&dl[b.start..b.start + b.len]));
            }
            let stress_level;
            (record.state_excess, stress_level) = self.state_excess(&du, &block_dl);
            record.certified = record.feasibility >= -settings.feasibility_tolerance
                && record.equilibrium <= settings.equilibrium_tolerance
                && record.state_excess <= settings.state_tolerance;
            if !record.certified {
                if !(record.equilibrium <= settings.equilibrium_tolerance) {
                    // The LCP's certificate holds relative to |M| |z| (or to the terms of M z
                    // on the bordered basis), but du = K^-1 (q + Phi dl)
                    // does not balance q: multipliers far beyond the load's scale lost the
                    // accuracy (measured just past the Hill cylinder's limit load, where the LCP
                    // is on the verge of having no solution: equilibrium 2.2), or a load too
                    // large for f64 left it NaN.
                    record.status = LcpStatus::NumericalBreakdown;
                }
                self.history.push(record.clone());
                return record;
            }
            // Update the state.
            self.stress_level = stress_level;
            let npts = self.model.points.len();
            for (a, &l) in self.active.iter_mut().zip(&dl) {
                *a = l != 0.0;
            }
            self.predictor = Predictor {
                dl,
                step: to - self.factor,
            };
            for (i, p) in self.model.points.iter_mut().enumerate() {
                p.update(&du, block_dl[i].as_ref());
            }
            for (i, c) in self.model.exact.iter_mut().enumerate() {
                c.update(&du, block_dl[npts + i].as_ref().map_or(0.0, |v| v[0]));
            }
            for (u, d) in self.u.iter_mut().zip(&du) {
                *u += d;
            }
            let checks: Vec<bool> = self
                .model
                .points
                .iter()
                .filter_map(|p| p.out_of_plane_is_intermediate())
                .collect();
            record.out_of_plane_checked = checks.len();
            record.out_of_plane_outside = checks.iter().filter(|&&ok| !ok).count();
            self.factor = to;
            self.history.push(record.clone());
            return record;
        }
    }

    /// The worst [`crate::point::Point::condition_excess`] of the state an increment (`du`, the
    /// multipliers per emitter) would end in, k with its hardening (k + t dl), each point on
    /// the largest stress of its kind (continuum, contact) the analysis has carried, this
    /// increment's end included: an open contact's round-off force is no tension when the
    /// contacts have carried a load. -inf without points with a law, NaN if any stress is.
    /// Returns it with those largest stresses.
    fn state_excess(&self, du: &[f64], block_dl: &[Option<DVector<f64>>]) -> (f64, [f64; 2]) {
        let after: Vec<_> = self
            .model
            .points
            .iter()
            .zip(block_dl)
            .filter_map(|(p, dl)| {
                let law = p.law.as_ref()?;
                let k = match dl {
                    Some(dl) => &law.k + &law.t * dl,
                    None => law.k.clone(),
                };
                Some((p, p.stress_after(du, dl.as_ref()), k))
            })
            .collect();
        let kind = |p: &crate::point::Point| {
            usize::from(matches!(p.origin, crate::point::Origin::Contact { .. }))
        };
        let mut scale = self.stress_level;
        for (p, s, _) in &after {
            let level = crate::point::worst(s.amax(), p.stress.amax());
            scale[kind(p)] = crate::point::worst(scale[kind(p)], level);
        }
        let excess = after
            .iter()
            .filter_map(|(p, s, k)| p.condition_excess(s, k, scale[kind(p)]))
            .fold(f64::NEG_INFINITY, crate::point::worst);
        (excess, scale)
    }

    /// Forgets the last increment's multipliers, after the state moved by another path
    /// ([`crate::newton`]): the next screening uses the elastic trial.
    pub(crate) fn forget_last_increment(&mut self) {
        self.predictor = Predictor::default();
    }

    /// A readable name of an emitter (a point, or an exact contact after the points).
    pub(crate) fn describe(&self, owner: usize) -> String {
        match self.model.points.get(owner) {
            Some(p) => {
                let at = format!("at ({:.4e}, {:.4e})", p.position[0], p.position[1]);
                match p.origin {
                    crate::point::Origin::Continuum { element, gauss } => {
                        format!("element {element} Gauss point {gauss} {at}")
                    }
                    crate::point::Origin::Contact { index } => format!("contact {index} {at}"),
                }
            }
            None => format!("exact contact {}", owner - self.model.points.len()),
        }
    }

    /// Reactions F_int - F_ext at every dof (nonzero at constrained dofs).
    pub fn reactions(&self) -> Vec<f64> {
        let f = self.internal_force();
        f.iter()
            .zip(&self.model.load)
            .map(|(fi, l)| fi - self.factor * l)
            .collect()
    }
}

/// Includes, per block, up to `per_block` of the not yet included conditions whose margin is
/// below `threshold`, the most violated first; returns whether any was added.
fn add_most_violated(
    cs: &Conditions,
    margin: &[f64],
    per_block: usize,
    threshold: f64,
    included: &mut [bool],
) -> bool {
    let mut added = false;
    for b in &cs.blocks {
        let mut cand: Vec<usize> = (b.start..b.start + b.len)
            .filter(|&i| !included[i] && margin[i] < threshold)
            .collect();
        cand.sort_by(|&i, &j| margin[i].total_cmp(&margin[j]));
        for &i in cand.iter().take(per_block.max(1)) {
            included[i] = true;
            added = true;
        }
    }
    added
}
