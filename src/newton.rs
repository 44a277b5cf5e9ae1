//! The conventional alternative to the LCP increment (issue 6, variant `newton`): incremental-
//! iterative Newton-Raphson with a return mapping per point and the consistent tangent, on the
//! same points, planes and contact conditions as [`crate::stepping`].
//!
//! Within increment n -> n+1, du is the displacement increment from the converged state n (the
//! prescribed part du_c fixed from the first iterate on). Each point maps its trial strain
//! increment de = B du back onto its planes by solving its own small LCP (eq. 8-9, 16-18 with
//! the hardening of eq. 15): with M = U / w = a D b^T + t and z = dl + shift (the contact
//! opening is a total quantity, as in [`crate::point::Point::emit`]),
//!
//! ```text
//! v = (-f0 - a D de - M shift) + M z >= 0,   z >= 0,   z . v = 0,   s = s0 + D (de - b^T dl)
//! ```
//!
//! i.e. v = -f(s) >= 0: the closest-point projection onto a piecewise-linear surface (in the D^-1
//! norm), with a vertex handled by two active planes. It is solved by the crate's Lemke (an
//! elastic trial, q >= 0, is its trivial solution z = 0 and needs no solve).
//! The global residual R(du) = F_ext(n+1) - sum w B^T s(du) on the free dofs is driven to zero
//! with the consistent tangent of every point's return mapping (active set A = {z > 0}):
//!
//! ```text
//! D_t = D - D b_A^T (a_A D b_A^T + t_AA)^-1 a_A D,     K_t = sum w B^T D_t B
//! ```
//!
//! For associated flow (b = a, t symmetric) D_t is symmetric and K_t is factored by the sparse
//! Cholesky of [`Stiffness`]; for non-associated flow and frictional contact (b != a) it is
//! not, and K_t is factored by faer's sparse LU ([`Stiffness::reassemble`]). Exact
//! contacts (U = 0, no return mapping) are refused with a message.
//!
//! Each increment starts with a predictor from the converged state (its tangent, the prescribed
//! increment linearized) and every step is scaled by a line search
//! ([`NewtonSettings::line_search`]): on the slope of the incremental energy for a symmetric
//! tangent; without one (no energy), backtracking on |R|_2. [`Analysis::step_newton`] solves the
//! increment it is given (the LCP path's schedule, so both solve the same increments);
//! [`Analysis::step_newton_cutting`] adds the conventional remedy of a failed increment, retrying
//! it in ever smaller sub-increments ([`NewtonSettings::cuts`]).
//!
//! Summed over the points, equilibrium and the local conditions are exactly the increment's
//! system K du - Phi dl = q, v = d - C du + U dl (eq. 43-46): Newton and the LCP path solve the
//! same discrete problem, and the residual is piecewise linear in du, so Newton ends exactly (up
//! to rounding) once the active sets stop changing; what it cannot do is certify that no solution
//! exists. Past collapse it diverges, cycles between active sets or meets a singular tangent, and
//! the increment is recorded as failed.

use crate::assembly::{add_products, Stiffness, StiffnessError};
use crate::lcp::{solve_lemke, Lcp, LcpStatus, LemkeSettings};
use crate::point::{Point, PointBlock};
use crate::stepping::Analysis;
use faer::Mat;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::borrow::Cow;

/// How Newton increments are solved. Defaults live here.
#[derive(Debug, Clone)]
pub struct NewtonSettings {
    /// Convergence: |R|_inf <= tolerance * max(|F_ext|_inf, |reactions|_inf). 1e-8: the residual
    /// is piecewise linear in du, so once the active sets are right one iteration takes it to
    /// rounding (measured at convergence: below 3e-14 on the footing and Hill meshes, up to
    /// 1.3e-10 on the finest Hertz mesh with its 1e16 penalty springs), while the iterate
    /// before had a wrong set and a residual of 1e-4 or more; the LCP path certifies its
    /// equilibrium at 1e-6 ([`crate::stepping::SolverSettings::equilibrium_tolerance`]).
    pub tolerance: f64,
    /// Iterations (tangent solves) per increment before the increment counts as failed.
    pub max_iterations: usize,
    /// Most extra residual evaluations of the line search per iteration (0: plain Newton, the
    /// full step always). The full step is kept when the slope g(1) of the incremental energy
    /// along the direction is at most `line_search_tolerance |g(0)|`; otherwise regula falsi
    /// seeks |g(alpha)| <= that. Measured on the footing's graded mesh (levels 0.25 / 0.5 / 1),
    /// the first failing increment of 15: without it 2 / 2 / 2 (a tangent that is not positive
    /// definite, after the active sets grew far beyond the answer's); with 8 evaluations 8 / 12 /
    /// 12 (the iteration limit: increment 8 of level 0.25 needs 32 iterations); with 20, the
    /// default, 15 / 12 / 12 (level 0.25 reaches the plateau and stops at its last increment on
    /// a tangent that is not positive definite). On Hertz it costs iterations (levels 0.25 / 1:
    /// 7 + 3 / 9 + 4 against 4 + 3 / 8 + 4 without it).
    pub line_search: usize,
    /// See `line_search` (Crisfield's slack, 0.5 here).
    pub line_search_tolerance: f64,
    /// Lemke's settings for the return mapping of each point.
    pub lemke: LemkeSettings,
    /// Increment cutting, the conventional remedy of a failed increment
    /// ([`Analysis::step_newton_cutting`]; [`Analysis::step_newton`] never cuts): the rest of
    /// the way is retried in 2, 4, ..., 2^`cuts` equal sub-increments. 0: the first failed
    /// increment stops the run. Default 6 (up to 64 sub-increments). Measured on the footing's
    /// T10 mesh, where without cutting Newton stops near collapse on every level (at its
    /// iteration limit or on a tangent that is not positive definite): levels 0.25 / 0.5 / 1
    /// reach the last settlement with at most 1 / 4 / 5 halvings of an increment.
    pub cuts: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            tolerance: 1e-8,
            max_iterations: 30,
            line_search: 20,
            line_search_tolerance: 0.5,
            lemke: LemkeSettings::default(),
            cuts: 6,
        }
    }
}

/// How a Newton increment ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NewtonStatus {
    /// The residual reached the tolerance.
    Converged,
    /// `max_iterations` tangent solves without convergence (divergence or cycling of the
    /// active sets).
    IterationLimit,
    /// The residual became non-finite.
    Diverged,
    /// The consistent tangent could not be factored (not positive definite) or a point's active
    /// block a_A D b_A^T + t_AA is singular.
    TangentFailure,
    /// A point's return-mapping LCP did not solve.
    ReturnMappingFailure,
    /// The model has what this Newton does not support (exact contacts: no return mapping).
    Unsupported,
}

/// The record of one Newton increment.
#[derive(Debug, Clone, Serialize)]
pub struct NewtonRecord {
    /// Increment number (1-based).
    pub step: usize,
    /// Load factor reached (or attempted, when the increment failed).
    pub load_factor: f64,
    /// How the increment ended.
    pub status: NewtonStatus,
    /// Tangent solves performed.
    pub iterations: usize,
    /// Return mappings of all points performed (one per iterate, line-search trials included).
    pub evaluations: usize,
    /// Relative residual |R|_inf / max(|F_ext|_inf, |reactions|_inf) of the last iterate.
    pub residual: f64,
    /// The relative residual of every iterate (the first is the predictor's,
    /// R(0) - K_t,fc du_c at the converged state).
    pub residuals: Vec<f64>,
    /// Conditions of all points.
    pub conditions: usize,
    /// Conditions with z > 0 at the last iterate (open contacts included, as in
    /// [`crate::stepping::StepRecord::active`]).
    pub active: usize,
    /// Why a failed increment failed (empty when converged).
    pub message: String,
}

impl NewtonRecord {
    /// True when the increment converged.
    pub fn ok(&self) -> bool {
        self.status == NewtonStatus::Converged
    }

    /// One line for a failed increment: status, iterations, residual, message.
    pub fn failure(&self) -> String {
        format!(
            "increment {} (load factor {}) {:?} after {} Newton iterations, residual {:.2e}{}",
            self.step,
            self.load_factor,
            self.status,
            self.iterations,
            self.residual,
            if self.message.is_empty() {
                String::new()
            } else {
                format!(": {}", self.message)
            }
        )
    }
}

/// The return mapping of one point over an increment: its blocks at the converged state
/// ([`Point::emit`]) and its LCP, whose q changes with the trial.
pub struct ReturnMapping {
    block: PointBlock,
    lcp: Lcp,
    /// Every entry of the LCP's M (the point's U) is finite.
    finite_m: bool,
}

/// A point's return-mapped multipliers.
#[derive(Debug, Clone)]
pub struct Projection {
    /// Multiplier increments dl.
    pub dl: DVector<f64>,
    /// Complementarity variables z = dl + shift (z > 0: the condition is active).
    pub z: DVector<f64>,
}

impl ReturnMapping {
    /// The return mapping of a point with a law, at its current (converged) state.
    pub fn new(point: &Point) -> Option<Self> {
        let block = point.emit()?;
        let p = block.d.len();
        let lcp = Lcp {
            m: Mat::from_fn(p, p, |i, j| block.u[(i, j)]),
            q: vec![0.0; p],
        };
        let finite_m = block.u.iter().all(|x| x.is_finite());
        Some(ReturnMapping {
            block,
            lcp,
            finite_m,
        })
    }

    /// Projects the trial of the global displacement increment `du`: solves
    /// v = (d - C du - U shift) + U z (the point's rows of eq. 45, scaled by w).
    pub fn project(
        &mut self,
        point: &Point,
        du: &[f64],
        lemke: &LemkeSettings,
    ) -> Result<Projection, LcpStatus> {
        let b = &self.block;
        let q = &b.d - &b.c * point.gather(du) - &b.u * &b.shift;
        // An elastic trial (finite q >= 0, finite M) projects to z = 0: Lemke's trivial case,
        // without its solve; anything else (a NaN, an infinity) goes to Lemke, which reports it.
        if self.finite_m && q.iter().all(|&x| x >= 0.0 && x.is_finite()) {
            let z = DVector::zeros(q.len());
            return Ok(Projection {
                dl: &z - &b.shift,
                z,
            });
        }
        self.lcp.q.copy_from_slice(q.as_slice());
        let sol = solve_lemke(&self.lcp, lemke);
        if sol.status != LcpStatus::Solved {
            return Err(sol.status);
        }
        let z = DVector::from_vec(sol.z);
        Ok(Projection {
            dl: &z - &b.shift,
            z,
        })
    }
}

/// The consistent tangent D_t = D - D b_A^T (a_A D b_A^T + t_AA)^-1 a_A D of a point for the
/// active set `active` (one flag per condition): the derivative of its return-mapped stress with
/// respect to the strain increment while the set stays the same. D itself for an empty set or
/// a point without a law; `None` when the active block is singular.
pub fn consistent_tangent(point: &Point, active: &[bool]) -> Option<DMatrix<f64>> {
    let Some(law) = point.law.as_ref() else {
        return Some(point.d.clone());
    };
    let set: Vec<usize> = (0..law.a.nrows()).filter(|&i| active[i]).collect();
    if set.is_empty() {
        return Some(point.d.clone());
    }
    let a = law.a.select_rows(&set);
    let b = law.b.select_rows(&set);
    let t = law.t.select_rows(&set).select_columns(&set);
    let ad = &a * &point.d;
    let g = &ad * b.transpose() + t;
    let x = g.lu().solve(&ad)?;
    Some(&point.d - &point.d * b.transpose() * x)
}

/// Every point's state at one Newton iterate.
struct Iterate {
    /// Per point: the projection (None without a law).
    projections: Vec<Option<Projection>>,
    /// F_int = sum w B^T s over all dofs.
    internal: Vec<f64>,
}

impl Analysis {
    /// Why [`Analysis::step_newton`] cannot solve this model, if it cannot.
    fn newton_unsupported(&self) -> Option<String> {
        (!self.model.exact.is_empty()).then(|| {
            format!(
                "{} exact contacts: U = 0, no return mapping (use penalty contact)",
                self.model.exact.len()
            )
        })
    }

    /// Every law is associated (b = a) with a symmetric t: the consistent tangent is symmetric.
    fn newton_symmetric(&self) -> bool {
        self.model.points.iter().all(|p| {
            p.law.as_ref().is_none_or(|law| {
                let tol = 1e-12 * law.a.amax().max(f64::MIN_POSITIVE);
                (&law.a - &law.b).amax() <= tol
                    && (&law.t - law.t.transpose()).amax() <= 1e-12 * law.t.amax()
            })
        })
    }

    /// Return mapping of every point for the displacement increment `du`.
    fn newton_iterate(
        &self,
        maps: &mut [Option<ReturnMapping>],
        du: &[f64],
        lemke: &LemkeSettings,
    ) -> Result<Iterate, String> {
        let n = self.model.points.len();
        let mut it = Iterate {
            projections: Vec::with_capacity(n),
            internal: vec![0.0; self.model.ndof],
        };
        for (i, (p, map)) in self.model.points.iter().zip(maps.iter_mut()).enumerate() {
            let proj = match map {
                Some(m) => Some(m.project(p, du, lemke).map_err(|status| {
                    format!("return mapping of {} ended as {status:?}", self.describe(i))
                })?),
                None => None,
            };
            let s = p.stress_after(du, proj.as_ref().map(|x| &x.dl));
            p.add_internal_force_of(&s, &mut it.internal);
            it.projections.push(proj);
        }
        Ok(it)
    }

    /// The iterate of `du` and its residual F_ext - F_int on the free dofs, relative to
    /// max(|F_ext|_inf, |reactions|_inf).
    fn newton_evaluate(
        &self,
        maps: &mut [Option<ReturnMapping>],
        du: &[f64],
        f_ext: &[f64],
        lemke: &LemkeSettings,
    ) -> Result<Evaluated, String> {
        let it = self.newton_iterate(maps, du, lemke)?;
        let map = &self.stiffness.map;
        let mut residual = vec![0.0; map.nfree];
        let mut scale = f_ext.iter().fold(0.0f64, |a, f| a.max(f.abs()));
        for (g, f) in map.free.iter().enumerate() {
            let r = f_ext[g] - it.internal[g];
            match f {
                Some(f) => residual[*f] = r,
                None => scale = scale.max(r.abs()),
            }
        }
        Ok(Evaluated {
            it,
            residual,
            scale,
        })
    }

    /// Every point's consistent tangent D_t at an iterate (None: elastic, D_t = D). With
    /// `converged_set` the sets are those of the converged state instead of the iterate's: open
    /// contacts, and the plastic conditions active in the last increment.
    fn newton_tangents(
        &self,
        it: &Iterate,
        converged_set: bool,
    ) -> Result<Vec<Option<DMatrix<f64>>>, String> {
        let mut offset = 0;
        let mut tangents = Vec::with_capacity(self.model.points.len());
        for (i, (p, proj)) in self.model.points.iter().zip(&it.projections).enumerate() {
            let (Some(proj), Some(law)) = (proj, p.law.as_ref()) else {
                tangents.push(None);
                continue;
            };
            let set: Vec<bool> = if converged_set {
                (0..proj.z.len())
                    .map(|a| {
                        if law.total[a] {
                            law.accumulated[a] > 0.0
                        } else {
                            self.active.get(offset + a) == Some(&true)
                        }
                    })
                    .collect()
            } else {
                proj.z.iter().map(|&z| z > 0.0).collect()
            };
            offset += set.len();
            if !set.contains(&true) {
                // Elastic: D_t = D, whose w B^T D B is kept ([`Analysis::tangent_stiffness`]).
                tangents.push(None);
                continue;
            }
            let d = consistent_tangent(p, &set)
                .ok_or_else(|| format!("the active block of {} is singular", self.describe(i)))?;
            tangents.push(Some(d));
        }
        Ok(tangents)
    }

    /// K_t = sum w B^T D_t B on the free dofs, factored: Cholesky when it is `symmetric`,
    /// else LU. On K's sparsity and symbolic factorizations ([`Stiffness::reassemble`]), with
    /// the elastic points' w B^T D B computed once per analysis.
    fn newton_factor(
        &self,
        tangents: &[Option<DMatrix<f64>>],
        symmetric: bool,
    ) -> Result<Stiffness, String> {
        self.stiffness
            .reassemble(
                &self.model.points,
                self.tangent_stiffness(tangents),
                symmetric,
            )
            .map_err(|e| match e {
                StiffnessError::NotPositiveDefinite(s) => {
                    format!("the consistent tangent is not positive definite ({s})")
                }
                StiffnessError::Singular(s) => format!("the consistent tangent is singular ({s})"),
                StiffnessError::Empty | StiffnessError::OutOfMemory(_) => e.to_string(),
            })
    }

    /// The per-point stiffness w B^T D_t B of a set of tangents (None: the elastic w B^T D B,
    /// computed on first use and kept: a point's B, D and w do not change).
    fn tangent_stiffness<'a>(
        &'a self,
        tangents: &'a [Option<DMatrix<f64>>],
    ) -> impl Fn(usize, &'a Point) -> Cow<'a, DMatrix<f64>> + 'a {
        let elastic = self
            .elastic_stiffness
            .get_or_init(|| self.model.points.iter().map(Point::stiffness).collect());
        move |i, p| match &tangents[i] {
            Some(d) => Cow::Owned(p.stiffness_with(d)),
            None => Cow::Borrowed(&elastic[i]),
        }
    }

    /// One Newton increment to load factor `to` (the same load and prescribed displacements as
    /// [`Analysis::step`]). On success the points' states are updated with the converged
    /// multipliers exactly as the LCP path updates them; on failure the state is left unchanged.
    /// The record is also kept in [`Analysis::newton_history`].
    ///
    /// The first iteration is the predictor from the converged state: its tangent (the active
    /// sets of the last increment, open contacts) with the prescribed increment linearized,
    /// K_t,ff delta = R(0) - K_t,fc du_c (the LCP path's q with K_t for K), du = du_c + delta.
    /// (Evaluating the return mapping at du = du_c instead distorts the elements next to the
    /// prescribed dofs: their tangent is far from the answer's, singular even when the answer
    /// is elastic, and the coarse footing then diverged in its first increment.) An elastic
    /// increment thus takes one iteration. Every later tangent is the consistent tangent of the
    /// current iterate. Each step is scaled by a line search ([`NewtonSettings::line_search`]).
    pub fn step_newton(&mut self, to: f64, settings: &NewtonSettings) -> NewtonRecord {
        let conditions: usize = self.model.points.iter().map(Point::conditions).sum();
        let mut rec = NewtonRecord {
            step: self.newton_history.len() + 1,
            load_factor: to,
            status: NewtonStatus::Converged,
            iterations: 0,
            evaluations: 0,
            residual: f64::NAN,
            residuals: Vec::new(),
            conditions,
            active: 0,
            message: String::new(),
        };
        let outcome = self.newton_solve(to, settings, &mut rec);
        match outcome {
            Ok((du, it)) => self.newton_update(to, &du, &it),
            Err((status, message)) => {
                rec.status = status;
                rec.message = message;
            }
        }
        self.newton_history.push(rec.clone());
        rec
    }

    /// [`Analysis::step_newton`] with increment cutting: if the increment fails (iteration limit,
    /// a tangent that is not positive definite, a failed return mapping), the rest of the way to
    /// `to` is retried from the last converged state in 2, 4, ..., 2^`settings.cuts` equal
    /// sub-increments (the state is unchanged by a failed increment). Every attempt stays in
    /// [`Analysis::newton_history`], the failed ones as failed. An unsupported model is not
    /// retried. Returns the last record and the number of halvings used.
    pub fn step_newton_cutting(
        &mut self,
        to: f64,
        settings: &NewtonSettings,
    ) -> (NewtonRecord, usize) {
        self.cut_increment(
            to,
            settings.cuts,
            &mut |an, f| an.step_newton(f, settings),
            &|rec| !rec.ok() && rec.status != NewtonStatus::Unsupported,
            &NewtonRecord::ok,
        )
    }

    /// The iterations of [`Analysis::step_newton`]: the converged du and iterate, or why not.
    fn newton_solve(
        &self,
        to: f64,
        settings: &NewtonSettings,
        rec: &mut NewtonRecord,
    ) -> Result<(Vec<f64>, Iterate), (NewtonStatus, String)> {
        if let Some(why) = self.newton_unsupported() {
            return Err((NewtonStatus::Unsupported, why));
        }
        let free = &self.stiffness.map.free;
        let symmetric = self.newton_symmetric();
        let du_c = self.prescribed_increment(to);
        let f_ext: Vec<f64> = self.model.load.iter().map(|l| to * l).collect();
        let mut maps: Vec<Option<ReturnMapping>> =
            self.model.points.iter().map(ReturnMapping::new).collect();
        let mapping = |e: String| (NewtonStatus::ReturnMappingFailure, e);
        let tangent = |e: String| (NewtonStatus::TangentFailure, e);
        let mut evaluate = |du: &[f64], rec: &mut NewtonRecord| {
            rec.evaluations += 1;
            self.newton_evaluate(&mut maps, du, &f_ext, &settings.lemke)
        };
        let record = |rec: &mut NewtonRecord, e: &Evaluated, r: &[f64]| {
            rec.residual = e.relative(r);
            rec.residuals.push(rec.residual);
            rec.active = e.it.active();
        };
        // Predictor: from the converged state (du = 0) with its tangent and the prescribed
        // increment linearized, K_t,ff delta = R(0) - K_t,fc du_c (the q of the LCP path, with
        // K_t for K); du = du_c + delta.
        let start = evaluate(&vec![0.0; self.model.ndof], rec).map_err(mapping)?;
        let tangents = self.newton_tangents(&start.it, true).map_err(tangent)?;
        let mut rhs = start.residual.clone();
        let mut kdu = vec![0.0; self.model.ndof];
        add_products(
            &self.model.points,
            self.tangent_stiffness(&tangents),
            &du_c,
            &mut kdu,
        );
        for (g, f) in free.iter().enumerate() {
            if let Some(f) = f {
                rhs[*f] -= kdu[g];
            }
        }
        record(rec, &start, &rhs);
        if du_c.iter().all(|&x| x == 0.0) && rec.residual <= settings.tolerance {
            return Ok((du_c, start.it));
        }
        let delta = self
            .newton_factor(&tangents, symmetric)
            .map_err(tangent)?
            .solve(&rhs);
        rec.iterations = 1;
        let search = if symmetric { line_search } else { backtracking };
        let (mut du, mut cur) = search(&du_c, &delta, None, free, settings, &mut |x| {
            evaluate(x, rec)
        })
        .map_err(mapping)?;
        loop {
            record(rec, &cur, &cur.residual);
            if !rec.residual.is_finite() {
                return Err((NewtonStatus::Diverged, String::new()));
            }
            if rec.residual <= settings.tolerance {
                return Ok((du, cur.it));
            }
            if rec.iterations == settings.max_iterations {
                return Err((NewtonStatus::IterationLimit, String::new()));
            }
            let tangents = self.newton_tangents(&cur.it, false).map_err(tangent)?;
            let delta = self
                .newton_factor(&tangents, symmetric)
                .map_err(tangent)?
                .solve(&cur.residual);
            rec.iterations += 1;
            (du, cur) = search(&du, &delta, Some(&cur), free, settings, &mut |x| {
                evaluate(x, rec)
            })
            .map_err(mapping)?;
        }
    }

    /// The state update of the LCP path ([`Analysis::step`]) with the converged multipliers.
    fn newton_update(&mut self, to: f64, du: &[f64], it: &Iterate) {
        let mut flags = Vec::new();
        for (p, proj) in self.model.points.iter_mut().zip(&it.projections) {
            let dl = proj.as_ref().map(|x| &x.dl);
            p.update(du, dl);
            if let Some(dl) = dl {
                flags.extend(dl.iter().map(|&l| l != 0.0));
            }
        }
        self.active = flags;
        self.forget_last_increment();
        for (u, d) in self.u.iter_mut().zip(du) {
            *u += d;
        }
        self.factor = to;
    }
}

/// An iterate with its residual on the free dofs.
struct Evaluated {
    it: Iterate,
    residual: Vec<f64>,
    /// max(|F_ext|_inf, |reactions|_inf).
    scale: f64,
}

impl Evaluated {
    /// |r|_inf / scale (0 for r = 0).
    fn relative(&self, r: &[f64]) -> f64 {
        let n = norm(r);
        if n == 0.0 {
            0.0
        } else {
            n / self.scale
        }
    }
}

impl Iterate {
    /// Conditions with z > 0.
    fn active(&self) -> usize {
        self.projections
            .iter()
            .flatten()
            .map(|p| p.z.iter().filter(|&&z| z > 0.0).count())
            .sum()
    }
}

/// The step from `base` along the Newton direction `delta` (free dofs): base + alpha delta with
/// a line search on the slope g(alpha) = -delta . R(base + alpha delta) of the incremental energy
/// along delta (convex for associated flow and frictionless contact, so g increases; for a
/// corrector g(0) = -R^T K_t^-1 R < 0). The full step is kept when g(1) <= tol |g(0)|; otherwise
/// regula falsi on g's sign change seeks |g(alpha)| <= tol |g(0)|, at most
/// `settings.line_search` more evaluations. `at_base` is the evaluated base (None: evaluated
/// only if the search needs g(0); if g(0) >= 0 there the full step is kept).
fn line_search(
    base: &[f64],
    delta: &[f64],
    at_base: Option<&Evaluated>,
    free: &[Option<usize>],
    settings: &NewtonSettings,
    evaluate: &mut dyn FnMut(&[f64]) -> Result<Evaluated, String>,
) -> Result<(Vec<f64>, Evaluated), String> {
    let slope = |e: &Evaluated| -dot(delta, &e.residual);
    let shifted = |alpha: f64| along(base, free, alpha, delta);
    let full = shifted(1.0);
    let mut trial = evaluate(&full)?;
    let mut g = slope(&trial);
    if settings.line_search == 0 {
        return Ok((full, trial));
    }
    let g0 = match at_base {
        Some(e) => slope(e),
        None if g > 0.0 => slope(&evaluate(base)?),
        None => g,
    };
    let accept = settings.line_search_tolerance * g0.abs();
    if g0 >= 0.0 || g <= accept {
        return Ok((full, trial));
    }
    // Illinois: when the same end moves twice in a row, the other end's slope is halved (plain
    // regula falsi stalls next to a stiff kink, e.g. a contact spring closing).
    let (mut alpha, mut lo, mut hi) = (1.0, (0.0, g0), (1.0, g));
    let mut last_low = None;
    for _ in 0..settings.line_search {
        alpha = lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1);
        trial = evaluate(&shifted(alpha))?;
        g = slope(&trial);
        if g.abs() <= accept {
            break;
        }
        let low = g < 0.0;
        if low {
            lo = (alpha, g);
        } else {
            hi = (alpha, g);
        }
        if last_low == Some(low) {
            if low {
                hi.1 *= 0.5;
            } else {
                lo.1 *= 0.5;
            }
        }
        last_low = Some(low);
    }
    Ok((shifted(alpha), trial))
}

/// The step from `base` along the Newton direction `delta` where no energy exists
/// (non-associated flow, friction): base + alpha delta, alpha = 1, 1/2, 1/4, ... until
/// |R|_2 <= (1 - 1e-4 alpha) |R(base)|_2 (Armijo on |R|_2^2 / 2, for which delta is a descent
/// direction with the exact tangent), at most `settings.line_search` halvings; after them the
/// smallest step is kept (the iteration limit then ends a failing increment). `at_base`: the
/// evaluated base; None for the predictor, whose full step is kept (its base du_c, the
/// prescribed increment alone, strains the elements next to the prescribed dofs far beyond
/// the answer, where a non-associated point's return mapping can fail).
fn backtracking(
    base: &[f64],
    delta: &[f64],
    at_base: Option<&Evaluated>,
    free: &[Option<usize>],
    settings: &NewtonSettings,
    evaluate: &mut dyn FnMut(&[f64]) -> Result<Evaluated, String>,
) -> Result<(Vec<f64>, Evaluated), String> {
    let two_norm = |e: &Evaluated| dot(&e.residual, &e.residual).sqrt();
    let shifted = |alpha: f64| along(base, free, alpha, delta);
    let mut alpha = 1.0;
    let mut trial = evaluate(&shifted(alpha))?;
    let Some(r0) = at_base.map(two_norm).filter(|_| settings.line_search > 0) else {
        return Ok((shifted(alpha), trial));
    };
    for _ in 0..settings.line_search {
        if two_norm(&trial) <= (1.0 - 1e-4 * alpha) * r0 {
            break;
        }
        alpha *= 0.5;
        trial = evaluate(&shifted(alpha))?;
    }
    Ok((shifted(alpha), trial))
}

/// base + alpha x on the free dofs.
fn along(base: &[f64], free: &[Option<usize>], alpha: f64, x: &[f64]) -> Vec<f64> {
    let mut u = base.to_vec();
    add_free(&mut u, free, alpha, x);
    u
}

/// u[g] += alpha x[f] over the free dofs g (f their free index).
fn add_free(u: &mut [f64], free: &[Option<usize>], alpha: f64, x: &[f64]) {
    for (g, f) in free.iter().enumerate() {
        if let Some(f) = f {
            u[g] += alpha * x[*f];
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::perf::runs::{build, level_scene, Study};
    use crate::point::{Law, Origin};
    use crate::scene::Scene;
    use crate::stepping::SolverSettings;
    use std::path::Path;

    /// A 1D bar point: e = u, D = E, one plane s <= k (associated) with hardening t = H.
    fn bar(e: f64, h: f64, k: f64) -> Point {
        Point {
            dofs: vec![0],
            b: DMatrix::from_element(1, 1, 1.0),
            d: DMatrix::from_element(1, 1, e),
            weight: 1.0,
            stress: DVector::zeros(1),
            law: Some(Law {
                a: DMatrix::from_element(1, 1, 1.0),
                b: DMatrix::from_element(1, 1, 1.0),
                k: DVector::from_element(1, k),
                t: DMatrix::from_element(1, 1, h),
                total: vec![false],
                accumulated: DVector::zeros(1),
            }),
            origin: Origin::Contact { index: 0 },
            position: [0.0, 0.0],
        }
    }

    /// By hand, one plane in 1D: D_t = E - E (E + H)^-1 E = E H / (E + H); E = 10, H = 5:
    /// 10 / 3, and 0 for perfect plasticity. The return mapping of u = 1 with k = 4:
    /// f_trial = 10 - 4 = 6, dl = 6 / (E + H) = 0.4, s = 10 (1 - 0.4) = 6 = k + H dl.
    #[test]
    fn consistent_tangent_by_hand_in_one_dimension() {
        let p = bar(10.0, 5.0, 4.0);
        let dt = consistent_tangent(&p, &[true]).unwrap();
        assert!((dt[(0, 0)] - 10.0 / 3.0).abs() < 1e-14);
        assert_eq!(consistent_tangent(&p, &[false]).unwrap()[(0, 0)], 10.0);
        assert_eq!(
            consistent_tangent(&bar(10.0, 0.0, 4.0), &[true]).unwrap()[(0, 0)],
            0.0
        );
        let lemke = LemkeSettings::default();
        let mut rm = ReturnMapping::new(&p).unwrap();
        let x = rm.project(&p, &[1.0], &lemke).unwrap();
        assert!((x.dl[0] - 0.4).abs() < 1e-14);
        assert!((p.stress_after(&[1.0], Some(&x.dl))[0] - 6.0).abs() < 1e-13);
        // Elastic trial: no multiplier.
        assert_eq!(rm.project(&p, &[0.3], &lemke).unwrap().dl[0], 0.0);
    }

    /// On a plane-strain Tresca point (24 planes) the tangent is the derivative of the return
    /// mapping: on a face and at a vertex (two active planes), finite differences of the mapped
    /// stress equal D_t times the strain perturbation, and a_A . (D_t de) = 0 (perfect plasticity).
    #[test]
    fn consistent_tangent_is_the_derivative_of_the_return_mapping() {
        let mat = crate::material::Material {
            young: 1000.0,
            poisson: 0.3,
            plastic: Some(crate::material::MohrCoulomb {
                cohesion: 1.0,
                friction_angle: 0.0,
                dilatancy_factor: 1.0,
                planes: 24,
                polygon: crate::material::Polygon::Inscribed,
                hardening: 0.0,
            }),
        };
        let p = Point {
            dofs: vec![0, 1, 2],
            b: DMatrix::identity(3, 3),
            d: mat.d(),
            weight: 0.5,
            stress: DVector::zeros(3),
            law: mat.plastic.map(|m| m.law()),
            origin: Origin::Contact { index: 0 },
            position: [0.0, 0.0],
        };
        let lemke = LemkeSettings::default();
        let mut rm = ReturnMapping::new(&p).unwrap();
        // In the plane (sx - sy, 2 txy) plane k has the normal at theta_k = 15 k deg. Pure shear
        // (90 deg) maps onto the middle of side 6; a deviatoric trial at 22.5 deg, deep in the
        // normal cone of the vertex of sides 1 and 2, onto that vertex.
        let vertex = 0.01 * std::f64::consts::FRAC_PI_8.tan();
        for (de, planes) in [([0.0, 0.0, 0.01], 1), ([0.005, -0.005, vertex], 2)] {
            let x = rm.project(&p, &de, &lemke).unwrap();
            let set: Vec<bool> = x.z.iter().map(|&z| z > 0.0).collect();
            assert_eq!(set.iter().filter(|&&a| a).count(), planes, "{de:?}");
            let dt = consistent_tangent(&p, &set).unwrap();
            let s0 = p.stress_after(&de, Some(&x.dl));
            let law = p.law.as_ref().unwrap();
            for dir in 0..3 {
                let h = 1e-7;
                let mut de2 = de;
                de2[dir] += h;
                let x2 = rm.project(&p, &de2, &lemke).unwrap();
                let fd = (p.stress_after(&de2, Some(&x2.dl)) - &s0) / h;
                let col = dt.column(dir);
                assert!(
                    (&fd - col).amax() < 1e-6 * mat.young,
                    "{de:?} dir {dir}: {fd} vs {col}"
                );
                for (a, _) in set.iter().enumerate().filter(|(_, &on)| on) {
                    assert!((law.a.row(a) * col)[0].abs() < 1e-9 * mat.young);
                }
            }
        }
    }

    fn hill(factors: &[f64]) -> (Scene, std::path::PathBuf) {
        let path = Path::new("reference/hill-cylinder/scene.toml").to_path_buf();
        let mut scene = crate::benchmark::refined(&Scene::read(&path).unwrap(), 0.5);
        scene.load.factors = factors.to_vec();
        (scene, path)
    }

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
    }

    /// Elastic range of the Hill cylinder (p = 0.5 k < p_e = 0.75 k): one Newton iteration, the
    /// same displacements as the LCP path.
    #[test]
    fn newton_elastic_problem_converges_in_one_iteration() {
        let (scene, path) = hill(&[0.5]);
        let (_, model) = scene.build(&path).unwrap();
        let mut lcp = Analysis::new(model.clone()).unwrap();
        let mut newton = Analysis::new(model).unwrap();
        assert!(lcp.step(0.5, &SolverSettings::default()).ok());
        let rec = newton.step_newton(0.5, &NewtonSettings::default());
        assert!(rec.ok(), "{}", rec.failure());
        assert_eq!(rec.iterations, 1);
        assert_eq!(rec.active, 0);
        let diff: Vec<f64> = lcp.u.iter().zip(&newton.u).map(|(a, b)| a - b).collect();
        assert!(
            max_abs(&diff) <= 1e-10 * max_abs(&lcp.u),
            "{}",
            max_abs(&diff)
        );
    }

    /// Past collapse (p_c = 2 ln 2 k = 1.386 k for Tresca; the LCP path finds no certified
    /// solution at 1.45 either) Newton reports a failed increment: the history is kept, the
    /// state is that of the last converged increment, whose displacements are the LCP path's.
    #[test]
    fn newton_reports_failure_past_collapse() {
        let factors = [0.5, 1.0, 1.3, 1.37, 1.45];
        let (scene, path) = hill(&factors);
        let (_, model) = scene.build(&path).unwrap();
        let mut lcp = Analysis::new(model.clone()).unwrap();
        let mut newton = Analysis::new(model).unwrap();
        let settings = NewtonSettings::default();
        let mut agreement = Agreement::default();
        let mut bound = 0.0;
        for &f in &factors[..4] {
            assert!(lcp.step(f, &SolverSettings::default()).ok());
            let rec = newton.step_newton(f, &settings);
            assert!(rec.ok(), "{}", rec.failure());
            bound = agreement.add(&newton, &lcp);
        }
        let diff: Vec<f64> = lcp.u.iter().zip(&newton.u).map(|(a, b)| a - b).collect();
        let du = max_abs(&diff) / max_abs(&lcp.u);
        eprintln!("hill at 1.37: |du| / |u| = {du:.1e}, bound {bound:.1e}");
        assert!(du <= bound, "{du:e} > {bound:e}");
        assert!(!lcp.step(1.45, &SolverSettings::default()).ok());
        let u = newton.u.clone();
        let rec = newton.step_newton(1.45, &settings);
        assert!(!rec.ok());
        assert!(
            matches!(
                rec.status,
                NewtonStatus::TangentFailure
                    | NewtonStatus::IterationLimit
                    | NewtonStatus::Diverged
            ),
            "{}",
            rec.failure()
        );
        assert_eq!(rec.step, 5);
        assert_eq!(newton.newton_history.len(), 5);
        assert_eq!(newton.factor, 1.37);
        assert_eq!(newton.u, u);
        assert!(rec.failure().starts_with("increment 5 (load factor 1.45)"));
    }

    /// The coarse footing of the study (level 0.25: phi = 0, inscribed, T10), its model with the
    /// footing prescribed, and the footing load of an analysis of it.
    fn coarse_footing() -> (Scene, Model, impl Fn(&Analysis) -> f64) {
        let path = Path::new("reference/prandtl-footing/scene.toml");
        let scene = level_scene(&Scene::read(path).unwrap(), Study::Footing, 0.25);
        let (model, footing) = build(&scene, path, Study::Footing).unwrap();
        let load = move |an: &Analysis| {
            let r = an.reactions();
            -footing.iter().map(|&n| r[2 * n + 1]).sum::<f64>()
        };
        (scene, model, load)
    }

    /// A tangent reassembled on K's pattern is, bit for bit, the matrix faer builds from the
    /// same triplets anew (what every Newton iteration did before the pattern was kept), on the
    /// coarse footing's T10 mesh with a tangent D / 2 at half of the points (any per-point
    /// matrices test the summation order), and with no tangent it is K itself.
    #[test]
    fn reassembled_tangent_is_the_triplet_matrix_bit_for_bit() {
        let (_, model, _) = coarse_footing();
        let an = Analysis::new(model).unwrap();
        let points = &an.model.points;
        let half = points.len() / 2;
        let tangents: Vec<Option<DMatrix<f64>>> = (0..points.len())
            .map(|i| (i >= half).then(|| &points[i].d * 0.5))
            .collect();
        let kt = an.newton_factor(&tangents, true).unwrap();
        let map = &an.stiffness.map;
        let mut trip = Vec::new();
        for (i, p) in points.iter().enumerate() {
            let ke = tangents[i]
                .as_ref()
                .map_or_else(|| p.stiffness(), |d| p.stiffness_with(d));
            for (a, &ga) in p.dofs.iter().enumerate() {
                let Some(fa) = map.free[ga] else { continue };
                for (b, &gb) in p.dofs.iter().enumerate() {
                    if let Some(fb) = map.free[gb] {
                        trip.push(faer::sparse::Triplet::new(fa, fb, ke[(a, b)]));
                    }
                }
            }
        }
        let n = map.nfree;
        let fresh = faer::sparse::SparseColMat::try_new_from_triplets(n, n, &trip).unwrap();
        let bits = |m: &faer::sparse::SparseColMat<usize, f64>| -> Vec<u64> {
            m.val().iter().map(|x| x.to_bits()).collect()
        };
        assert_eq!(kt.k.symbolic().row_idx(), fresh.symbolic().row_idx());
        assert_eq!(bits(&kt.k), bits(&fresh));
        assert_ne!(
            bits(&kt.k),
            bits(&an.stiffness.k),
            "the tangent differs from K"
        );
        let elastic = an.newton_factor(&vec![None; points.len()], true).unwrap();
        assert_eq!(bits(&elastic.k), bits(&an.stiffness.k));
    }

    /// |F_int - F_ext|_inf on the free dofs over max(|F_ext|_inf, |reactions|_inf): Newton's
    /// relative residual, of the current state of either path (recomputed from the stresses).
    fn imbalance(an: &Analysis) -> f64 {
        let reac = an.reactions();
        let mut scale = an
            .model
            .load
            .iter()
            .fold(f64::MIN_POSITIVE, |a, l| a.max((an.factor * l).abs()));
        let mut r = 0.0f64;
        for (g, f) in an.stiffness.map.free.iter().enumerate() {
            match f {
                Some(_) => r = r.max(reac[g].abs()),
                None => scale = scale.max(reac[g].abs()),
            }
        }
        r / scale
    }

    /// An estimate of cond(K_t) = |K_t|_1 |K_t^-1|_1 (= cond_inf for a symmetric K_t) of the
    /// consistent tangent at the converged state of `an` (the active sets of its last
    /// increment), |K_t^-1|_1 by Hager's estimator (Higham 2002, alg. 15.1: a lower bound,
    /// in practice within a factor 3). Infinite when K_t cannot be factored.
    fn tangent_condition(an: &Analysis) -> f64 {
        let mut maps: Vec<Option<ReturnMapping>> =
            an.model.points.iter().map(ReturnMapping::new).collect();
        let zero = vec![0.0; an.model.ndof];
        let it = an
            .newton_iterate(&mut maps, &zero, &LemkeSettings::default())
            .unwrap();
        let tangents = an.newton_tangents(&it, true).unwrap();
        let Ok(k) = an.newton_factor(&tangents, an.newton_symmetric()) else {
            return f64::INFINITY;
        };
        let n = k.map.nfree;
        let kr = k.k.as_ref();
        let (cp, v) = (kr.col_ptr(), kr.val());
        let k_norm = (0..n)
            .map(|j| v[cp[j]..cp[j + 1]].iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let mut x = vec![1.0 / n as f64; n];
        let mut inv_norm = 0.0;
        for _ in 0..5 {
            let y = k.solve(&x);
            inv_norm = y.iter().map(|a| a.abs()).sum::<f64>();
            let sign: Vec<f64> = y
                .iter()
                .map(|&a| if a >= 0.0 { 1.0 } else { -1.0 })
                .collect();
            let z = k.solve_transpose(&sign);
            let (j, zj) = z.iter().enumerate().fold((0, 0.0), |(bj, bv), (i, &a)| {
                if a.abs() > bv {
                    (i, a.abs())
                } else {
                    (bj, bv)
                }
            });
            if zj <= dot(&z, &x) {
                break;
            }
            x = vec![0.0; n];
            x[j] = 1.0;
        }
        k_norm * inv_norm
    }

    /// Safety factor of [`Agreement`]: 3 for Hager's estimate (a lower bound of |K_t^-1|),
    /// 3 for the force scale (|reactions| against |K_t| |u|, and the LCP path's equilibrium
    /// measured against its own increment), rounded up to 10.
    const AGREEMENT_SAFETY: f64 = 10.0;

    /// Newton and the LCP path solve the same discrete problem, so their answers differ by
    /// what their residuals leave: with R_N, R_L the force imbalances of the two states
    /// ([`imbalance`], relative to the force scale F), |u_N - u_L| <= |K_t^-1| |R_N - R_L|,
    /// i.e. |u_N - u_L| / |u_L| <= cond(K_t) (r_N + r_L) for the increment, and the states
    /// carry the earlier increments' differences on: the bound after increment n is
    /// AGREEMENT_SAFETY * sum_{i <= n} cond_i (r_N,i + r_L,i + eps), with cond_i the
    /// [`tangent_condition`] of Newton's state. The same bound holds for the footing load
    /// (a sum of reactions, |dF| <= |K_t| |du|). Measured on the coarse footing (13
    /// increments): cond 9.4e2 to 4.2e3, residuals 4e-16 to 1.1e-14, bound 1.1e-10 to 1.2e-9
    /// against an agreement of at most 3.2e-15 (u) and 1.6e-15 (load); on the Hill cylinder
    /// to 1.37 k: cond 1.4e4 to 8.2e5, bound 3.8e-7 against 3.7e-13. (The former fixed
    /// 2e-4, from cond 2e4 times Newton's tolerance 1e-8, ignored the residuals reached.)
    #[derive(Default)]
    struct Agreement {
        sum: f64,
    }

    impl Agreement {
        /// Adds an increment both paths have converged and returns the bound.
        fn add(&mut self, newton: &Analysis, lcp: &Analysis) -> f64 {
            let kappa = tangent_condition(newton);
            let (rn, rl) = (imbalance(newton), imbalance(lcp));
            self.sum += AGREEMENT_SAFETY * kappa * (rn + rl + f64::EPSILON);
            eprintln!(
                "agreement at {}: cond {kappa:.2e}, r_N {rn:.1e}, r_L {rl:.1e}, bound {:.1e}",
                newton.factor, self.sum
            );
            self.sum
        }
    }

    /// The coarse footing (level 0.25, displacement control): every increment Newton converges
    /// gives the LCP path's displacements and footing load; the elastic ones take one
    /// iteration (the predictor linearizes the prescribed increment). Newton stops at the
    /// plateau (measured: it converges 13 of the 15 increments and fails the 14th), which
    /// must not come before increment 13.
    #[test]
    fn newton_footing_matches_the_lcp_path() {
        assert_eq!(NewtonSettings::default().tolerance, 1e-8);
        let (scene, model, load) = coarse_footing();
        let mut lcp = Analysis::new(model.clone()).unwrap();
        let mut newton = Analysis::new(model).unwrap();
        let mut converged = 0;
        let mut agreement = Agreement::default();
        for &f in &scene.load.factors {
            let answer = lcp.step(f, &SolverSettings::default());
            assert!(answer.ok());
            let rec = newton.step_newton(f, &NewtonSettings::default());
            if !rec.ok() {
                break;
            }
            converged += 1;
            let bound = agreement.add(&newton, &lcp);
            let diff: Vec<f64> = lcp.u.iter().zip(&newton.u).map(|(a, b)| a - b).collect();
            let (du, dq) = (
                max_abs(&diff) / max_abs(&lcp.u),
                (load(&newton) - load(&lcp)).abs() / load(&lcp),
            );
            eprintln!("footing {f}: |du| / |u| = {du:.1e}, |dQ| / Q = {dq:.1e}, bound {bound:.1e}");
            assert!(du <= bound, "{f}: {du:e} > {bound:e}");
            assert!(dq <= bound, "{f}: {dq:e} > {bound:e}");
            if answer.active == 0 {
                assert_eq!(rec.iterations, 1, "{f}");
            }
        }
        eprintln!(
            "footing: Newton converged {converged} of {} increments",
            scene.load.factors.len()
        );
        assert!(converged >= 13, "{converged}");
    }

    /// Increment cutting on the coarse footing: where a full increment fails near collapse,
    /// halves (or smaller pieces) converge, the failed attempt stays in the history, and the run
    /// reaches the last settlement (measured: the increment to 0.05 b fails and converges in 2
    /// halves, 17 attempts in all). The final load is that of the LCP path to 1 %: sub-increments
    /// change the path of a path-dependent problem (measured 5e-4), and the load still rises
    /// 1.05 % over the last increment of the plateau (6.096 to 6.160), which bounds how far two
    /// paths that both reached it can differ there.
    #[test]
    fn newton_cutting_reaches_the_plateau() {
        let (scene, model, load) = coarse_footing();
        let mut lcp = Analysis::new(model.clone()).unwrap();
        let mut newton = Analysis::new(model.clone()).unwrap();
        let settings = NewtonSettings::default();
        let mut halvings = 0;
        for &f in &scene.load.factors {
            assert!(lcp.step(f, &SolverSettings::default()).ok());
            let (rec, cuts) = newton.step_newton_cutting(f, &settings);
            assert!(rec.ok(), "{}", rec.failure());
            assert_eq!(newton.factor, f);
            halvings += cuts;
        }
        assert!(halvings > 0, "no increment needed cutting");
        let failed = newton.newton_history.iter().filter(|r| !r.ok()).count();
        assert!(failed >= 1);
        assert!(newton.newton_history.len() > scene.load.factors.len() + failed);
        let (qn, ql) = (load(&newton), load(&lcp));
        assert!((qn / ql - 1.0).abs() <= 1e-2, "{qn} vs {ql}");
        // Without cutting, the same schedule stops (the failure the cutting repairs).
        let mut plain = Analysis::new(model).unwrap();
        let uncut = NewtonSettings {
            cuts: 0,
            ..settings
        };
        let stopped = scene
            .load
            .factors
            .iter()
            .any(|&f| !plain.step_newton_cutting(f, &uncut).0.ok());
        assert!(stopped);
    }

    /// Non-associated flow (psi = 0 at phi = 30): the consistent tangent is nonsymmetric and
    /// factored by LU, the corrector's line search backtracks on |R|_2. On the coarse footing
    /// every increment Newton converges gives the LCP path's state to the agreement bound (the
    /// same bound as for associated flow: Hager's estimate with K_t^-T for the nonsymmetric
    /// K_t). Measured: 13 of the 15 increments converge, 4 of them plastic, |du| / |u| at most
    /// 9.8e-16 against bounds of 9e-11 to 5.7e-10; then an increment fails where the LCP path
    /// goes on. Fewer converged increments than that fails the test.
    #[test]
    fn newton_non_associated_footing_matches_the_lcp_path() {
        let path = Path::new("reference/prandtl-footing/scene.toml");
        let mut scene = level_scene(&Scene::read(path).unwrap(), Study::Footing, 0.25);
        if let Some(pl) = scene.material[0].plastic.as_mut() {
            pl.friction_angle = 30.0;
            pl.dilatancy_factor = 0.0;
        }
        let (model, _) = build(&scene, path, Study::Footing).unwrap();
        let mut lcp = Analysis::new(model.clone()).unwrap();
        let mut newton = Analysis::new(model).unwrap();
        assert!(!newton.newton_symmetric());
        let mut agreement = Agreement::default();
        let (mut converged, mut plastic) = (0, 0);
        for &f in &scene.load.factors {
            let answer = lcp.step(f, &SolverSettings::default());
            assert!(answer.ok());
            let rec = newton.step_newton(f, &NewtonSettings::default());
            if !rec.ok() {
                break;
            }
            converged += 1;
            plastic += usize::from(answer.active > 0);
            let bound = agreement.add(&newton, &lcp);
            let diff: Vec<f64> = lcp.u.iter().zip(&newton.u).map(|(a, b)| a - b).collect();
            let du = max_abs(&diff) / max_abs(&lcp.u);
            eprintln!("non-associated footing {f}: |du| / |u| = {du:.1e}, bound {bound:.1e}");
            assert!(du <= bound, "{f}: {du:e} > {bound:e}");
        }
        eprintln!(
            "non-associated footing: Newton converged {converged} increments, {plastic} plastic"
        );
        assert!(converged >= 13 && plastic >= 4, "{converged}, {plastic}");
    }

    /// Exact contacts have no return mapping: refused with a message, the state untouched,
    /// and not retried in sub-increments.
    #[test]
    fn newton_refuses_exact_contacts() {
        let path = Path::new("reference/hertz-tubes/scene.toml");
        let mut scene = Scene::read(path).unwrap();
        for c in &mut scene.contact {
            c.exact = true;
            c.friction = 0.0;
        }
        let (model, _) = build(&scene, path, Study::Hertz).unwrap();
        let mut an = Analysis::new(model).unwrap();
        let rec = an.step_newton(1.0, &NewtonSettings::default());
        assert_eq!(rec.status, NewtonStatus::Unsupported);
        assert!(rec.message.contains("exact contacts"), "{}", rec.message);
        assert_eq!(an.factor, 0.0);
        let (rec, cuts) = an.step_newton_cutting(1.0, &NewtonSettings::default());
        assert_eq!((rec.status, cuts), (NewtonStatus::Unsupported, 0));
        assert_eq!(an.newton_history.len(), 2);
    }
}
