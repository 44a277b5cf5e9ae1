//! One timed run of a study scene at one mesh level with one solver variant, and the physical
//! limit of the same model (one factorization of K plus the block solves the increments need).

use crate::assembly::{DofMap, Stiffness};
use crate::benchmark::hertz::hertz_half_width;
use crate::benchmark::prandtl::prandtl_nc;
use crate::material::Polygon;
use crate::model::Model;
use crate::newton::{NewtonRecord, NewtonSettings};
use crate::point::Origin;
use crate::scene::Scene;
use crate::stepping::{Analysis, SolverSettings, StepRecord};
use faer::Mat;
use std::path::Path;
use std::time::Instant;

/// The solver variants of the study. All solve the same discrete conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The paper as written: every condition in M, cold Lemke each increment.
    Paper,
    /// The defaults: screening by the margins of the state extrapolated from the last
    /// increment, columns of M formed only when Lemke reads them, warm start.
    Fast,
    /// Incremental-iterative Newton-Raphson with a return mapping per point and the consistent
    /// tangent ([`crate::newton`], [`NewtonSettings::default`]); no certificate: an increment
    /// that does not converge is recorded and retried in sub-increments
    /// ([`NewtonSettings::cuts`]), and one that fails after the last halving stops the run.
    Newton,
    /// `fast` with the primal-dual active-set (semismooth Newton) iteration solving each
    /// screened LCP first ([`PDAS_ITERATIONS`] iterations at most, from the warm-start guess,
    /// [`crate::lcp::pdas`]); Lemke then starts from the PDAS set and certifies it: with 0 pivots
    /// when that set is the solution's, with pivots from there (and its cold fallback) when PDAS
    /// did not converge. So every answer is a certified LCP solution, and `pivots` counts
    /// Lemke's corrections of PDAS, not the PDAS iterations.
    Pdas,
}

/// Most PDAS iterations per LCP of the `pdas` variant (the footing LCPs of m = 450 converge in
/// 18, `benches/kernels.rs`).
pub const PDAS_ITERATIONS: usize = 50;

/// How a variant solves an increment.
#[derive(Debug, Clone)]
pub enum Solver {
    /// One LCP per increment ([`Analysis::step`]).
    Lcp(SolverSettings),
    /// Newton iterations with increment cutting ([`Analysis::step_newton_cutting`]).
    Newton(NewtonSettings),
}

impl Variant {
    /// Every variant, in the order of the study.
    pub const ALL: [Variant; 4] = [
        Variant::Paper,
        Variant::Fast,
        Variant::Newton,
        Variant::Pdas,
    ];

    /// Name used in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Fast => "fast",
            Variant::Newton => "newton",
            Variant::Pdas => "pdas",
        }
    }

    /// The solver of the variant.
    pub fn solver(self) -> Solver {
        match self {
            Variant::Paper => Solver::Lcp(SolverSettings {
                screening: false,
                warm_start: false,
                cache_columns: false,
                lazy_columns: false,
                bordered_basis_from: None,
                ..SolverSettings::default()
            }),
            Variant::Fast => Solver::Lcp(SolverSettings::default()),
            Variant::Newton => Solver::Newton(NewtonSettings::default()),
            Variant::Pdas => Solver::Lcp(SolverSettings {
                predictor_iterations: PDAS_ITERATIONS,
                ..SolverSettings::default()
            }),
        }
    }
}

/// The scenes of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Study {
    /// `prandtl-footing`, phi = 0, inscribed, associated, the scene's T10: error of the
    /// polygon bracket's midpoint ([`polygon_midpoint_factor`]) against 2 + pi.
    Footing,
    /// `hertz-tubes`: error of the half-width at P = 980 N/m against Hertz.
    Hertz,
}

impl Study {
    /// Scene id.
    pub fn id(self) -> &'static str {
        match self {
            Study::Footing => "prandtl-footing",
            Study::Hertz => "hertz-tubes",
        }
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Free dofs.
    pub dofs: usize,
    /// Conditions emitted in the last increment.
    pub conditions: usize,
    /// Active conditions at the end.
    pub active: usize,
    /// Increments solved.
    pub increments: usize,
    /// Lemke pivots over the run (`newton`: Newton iterations, i.e. tangent solves).
    pub pivots: usize,
    /// Wall time (s) of model build, assembly, factorization and all increments.
    pub wall: f64,
    /// Relative error of the study quantity.
    pub error: f64,
    /// The step records (LCP variants).
    pub history: Vec<StepRecord>,
    /// The Newton increments' records (`newton`).
    pub newton: Vec<NewtonRecord>,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
}

/// The midpoint of the inscribed and circumscribed polygons over the inscribed load for phi = 0,
/// (1 + 1 / cos(pi / p)) / 2: the circumscribed p-gon of Tresca is the inscribed one scaled by
/// 1 / cos(pi / p) (and turned by pi / p), and their limit loads scale with it (the footing's
/// validation measures the deviation, `polygon_scaling_deviation_phi0`).
pub fn polygon_midpoint_factor(scene: &Scene) -> f64 {
    let p = scene.material[0]
        .plastic
        .map_or(f64::NAN, |p| p.planes as f64);
    0.5 * (1.0 + 1.0 / (std::f64::consts::PI / p).cos())
}

/// The study's scene at scale `s` (footing: phi = 0, inscribed, associated, the scene's T10).
pub fn level_scene(base: &Scene, study: Study, s: f64) -> Scene {
    let mut sc = crate::benchmark::refined(base, s);
    if study == Study::Footing {
        if let Some(pl) = sc.material[0].plastic.as_mut() {
            pl.friction_angle = 0.0;
            pl.polygon = Polygon::Inscribed;
            pl.dilatancy_factor = 1.0;
        }
    }
    sc
}

/// The study's coarsest footing scene (level 0, scale 0.25) and its path, for tests.
#[cfg(test)]
pub(crate) fn coarsest_footing() -> (Scene, &'static Path) {
    let path = Path::new("reference/prandtl-footing/scene.toml");
    let base = Scene::read(path).expect("the footing scene reads");
    (level_scene(&base, Study::Footing, 0.25), path)
}

/// Footing half-width b of the scene's `[benchmark]` table.
pub fn half_width(scene: &Scene) -> f64 {
    scene
        .benchmark
        .as_ref()
        .and_then(|t| t.get("half_width"))
        .and_then(|v| v.as_float())
        .unwrap_or(1.0)
}

/// The model of a study scene, ready for [`Analysis::new`], and the footing nodes (empty for
/// Hertz).
pub fn build(scene: &Scene, path: &Path, study: Study) -> Result<(Model, Vec<usize>), String> {
    let (mesh, mut model) = scene.build(path).map_err(|e| e.to_string())?;
    let mut footing = Vec::new();
    if study == Study::Footing {
        let b = half_width(scene);
        let top = mesh.node_set("top")?;
        footing = crate::benchmark::prandtl::prescribe_footing(&mesh, &mut model, top, b);
    }
    Ok((model, footing))
}

/// Conditions the model can emit: (yield conditions of continuum points, contact conditions).
pub fn condition_kinds(model: &Model) -> (usize, usize) {
    let (mut y, mut c) = (0, model.exact.len());
    for p in &model.points {
        if let Some(l) = &p.law {
            match p.origin {
                Origin::Continuum { .. } => y += l.k.len(),
                Origin::Contact { .. } => c += l.k.len(),
            }
        }
    }
    (y, c)
}

/// Second-moment half-width of the penalty contact forces: b^2 = 4 sum F x^2 / sum F.
fn penalty_half_width(an: &Analysis) -> f64 {
    let (mut f, mut m2) = (0.0, 0.0);
    for p in &an.model.points {
        if matches!(p.origin, Origin::Contact { .. }) {
            let force = -p.stress[1];
            f += force;
            m2 += force * p.position[0] * p.position[0];
        }
    }
    (4.0 * m2 / f).sqrt()
}

/// One increment with the variant's solver: why it failed, if it did.
pub(super) fn increment(an: &mut Analysis, to: f64, solver: &Solver) -> Option<String> {
    match solver {
        Solver::Lcp(settings) => {
            let rec = an.step(to, settings);
            (!rec.ok()).then(|| {
                format!(
                    "increment {} ended as {:?} (feasibility {:.2e}) with {} conditions in the LCP",
                    rec.step, rec.status, rec.feasibility, rec.in_lcp
                )
            })
        }
        Solver::Newton(settings) => {
            let (rec, _) = an.step_newton_cutting(to, settings);
            (!rec.ok()).then(|| rec.failure())
        }
    }
}

/// One timed run. The clock covers model build, assembly, factorization and every increment.
pub fn run_once(
    scene: &Scene,
    path: &Path,
    study: Study,
    solver: &Solver,
) -> Result<RunResult, String> {
    let t0 = Instant::now();
    let (model, footing) = build(scene, path, study)?;
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let mut failure = None;
    let mut curve = Vec::new();
    let mut width = f64::NAN;
    let b = half_width(scene);
    let c = scene.material[0].plastic.map_or(f64::NAN, |p| p.cohesion);
    for (k, &f) in scene.load.factors.iter().enumerate() {
        failure = increment(&mut an, f, solver);
        if failure.is_some() {
            break;
        }
        match study {
            Study::Footing => {
                let r = an.reactions();
                let q = -footing.iter().map(|&n| r[2 * n + 1]).sum::<f64>() / (b * c);
                curve.push((f, q));
            }
            Study::Hertz => {
                if k == 0 {
                    width = penalty_half_width(&an);
                }
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let error = if failure.is_some() {
        f64::NAN
    } else {
        match study {
            Study::Footing => {
                let midpoint =
                    crate::benchmark::prandtl::plateau(&curve) * polygon_midpoint_factor(scene);
                (midpoint / prandtl_nc(0.0) - 1.0).abs()
            }
            Study::Hertz => {
                let m = scene.material[0];
                let p = scene
                    .benchmark
                    .as_ref()
                    .and_then(|t| t.get("load_per_factor"))
                    .and_then(|v| v.as_float())
                    .unwrap_or(980.0)
                    * scene.load.factors[0];
                let r = scene
                    .benchmark
                    .as_ref()
                    .and_then(|t| t.get("outer_radius"))
                    .and_then(|v| v.as_float())
                    .unwrap_or(0.16);
                (width / hertz_half_width(p, r, m.young, m.poisson) - 1.0).abs()
            }
        }
    };
    let (h, n) = (&an.history, &an.newton_history);
    let (conditions, active, increments, pivots) = match solver {
        Solver::Lcp(_) => (
            h.last().map_or(0, |r| r.conditions),
            h.last().map_or(0, |r| r.active),
            h.len(),
            h.iter().map(|r| r.pivots).sum(),
        ),
        Solver::Newton(_) => (
            n.last().map_or(0, |r| r.conditions),
            n.last().map_or(0, |r| r.active),
            n.len(),
            n.iter().map(|r| r.iterations).sum(),
        ),
    };
    Ok(RunResult {
        dofs: an.stiffness.map.nfree,
        conditions,
        active,
        increments,
        pivots,
        wall,
        error,
        history: an.history,
        newton: an.newton_history,
        failure,
    })
}

/// The physical limit of a run on this model: one assembly + factorization of K plus, per
/// increment, one block solve of (k + 1) right-hand sides for the k conditions active in it.
#[derive(Debug, Clone)]
pub struct Limit {
    /// Median time of `Stiffness::assemble` (assembly, symbolic and numeric Cholesky), s.
    pub factor: f64,
    /// Sum over the increments of the block solve time of (k + 1) columns, s.
    pub solves: f64,
    /// Number of increments.
    pub increments: usize,
}

impl Limit {
    /// Total time of the limit for the whole run (s).
    pub fn total(&self) -> f64 {
        self.factor + self.solves
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Measures the physical limit of the model of `scene` for the active counts `active` (one per
/// increment), each timing the median of `repeats`.
pub fn physical_limit(
    scene: &Scene,
    path: &Path,
    study: Study,
    active: &[usize],
    repeats: usize,
) -> Result<Limit, String> {
    let (model, _) = build(scene, path, study)?;
    let constrained: Vec<usize> = model.prescribed.iter().map(|p| p.0).collect();
    let mut times = Vec::new();
    let mut stiff = None;
    for _ in 0..repeats.max(1) {
        let map = DofMap::new(model.ndof, &constrained);
        let t = Instant::now();
        let s = Stiffness::assemble(&model.points, map).map_err(|e| e.to_string())?;
        times.push(t.elapsed().as_secs_f64());
        stiff = Some(s);
    }
    let stiff = stiff.expect("at least one repeat");
    let n = stiff.map.nfree;
    let mut solves = 0.0;
    for &k in active {
        let mut ts = Vec::new();
        for _ in 0..repeats.max(1) {
            let mut x = Mat::from_fn(n, k + 1, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
            let t = Instant::now();
            stiff.solve_in_place(&mut x);
            ts.push(t.elapsed().as_secs_f64());
            std::hint::black_box(&x);
        }
        solves += median(ts);
    }
    Ok(Limit {
        factor: median(times),
        solves,
        increments: active.len(),
    })
}

/// The median of a list (NaN for an empty one).
pub fn median_of(v: &[f64]) -> f64 {
    median(v.to_vec())
}
