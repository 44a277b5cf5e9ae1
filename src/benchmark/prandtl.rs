//! `prandtl-footing`: the paper's example 3. A weightless Mohr-Coulomb half-space (half model),
//! a smooth rigid strip of half-width b pushed down under displacement control far past
//! collapse. Prandtl (1920): q_u = c N_c, N_c = (N_q - 1) cot(phi), N_q = e^(pi tan phi)
//! tan^2(45 + phi/2), N_c(0) = 2 + pi. The strip is smooth: the footing nodes get a prescribed
//! vertical displacement and a free horizontal one; the load is the sum of their reactions.
//!
//! q_u is read on the plateau of the P-delta curve (its last point, far past collapse); the rise
//! over the last increment is reported with it.

use super::{params, BenchmarkError, FigureOut, Outcome, Plot, Table};
use crate::material::Polygon;
use crate::mesh::generate::Pattern;
use crate::mesh::Mesh;
use crate::model::Model;
use crate::newton::NewtonSettings;
use crate::point::Origin;
use crate::report::figure::{Figure, MeshPlot, Series, SeriesStyle};
use crate::run::RunError;
use crate::scene::{MeshSpec, Scene, SceneError};
use crate::stepping::{Analysis, SolverSettings, StepRecord};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Footing half-width b (m).
    half_width: f64,
    /// Friction angles of the study (degrees).
    friction_angles: Vec<f64>,
    /// Mesh of the non-associated study (the psi = 0 runs and their associated twins, before
    /// their cell scale); absent: the scene's own. See the scene file for why.
    #[serde(default)]
    nonassociated_mesh: Option<MeshSpec>,
    /// The non-associated (psi = 0) runs, each with its associated twin on the same mesh.
    #[serde(default)]
    nonassociated: Vec<NonAssociated>,
}

/// One psi = 0 run of the study (`[[benchmark.nonassociated]]` in scene.toml).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NonAssociated {
    /// Friction angle (degrees): one of `friction_angles`, above 0 (psi has no effect at 0).
    friction_angle: f64,
    /// Cell scale of `nonassociated_mesh` (every segment's cell count times it).
    cell_scale: f64,
}

impl Params {
    /// The cell scale of the psi = 0 run at friction angle phi, if the study has one.
    fn nonassociated_scale(&self, phi: f64) -> Option<f64> {
        self.nonassociated
            .iter()
            .find(|n| n.friction_angle == phi)
            .map(|n| n.cell_scale)
    }

    /// Every psi = 0 run must name a friction angle of the study above 0, once, with a positive
    /// finite cell scale.
    fn check(&self, path: &Path) -> Result<(), BenchmarkError> {
        for (i, n) in self.nonassociated.iter().enumerate() {
            let problem = if !self.friction_angles.contains(&n.friction_angle) {
                Some(format!(
                    "friction_angle = {} is not one of friction_angles {:?}",
                    n.friction_angle, self.friction_angles
                ))
            } else if n.friction_angle <= 0.0 {
                Some("friction_angle must be above 0 (psi has no effect at phi = 0)".into())
            } else if !(n.cell_scale.is_finite() && n.cell_scale > 0.0) {
                Some(format!(
                    "cell_scale = {} must be a positive finite number",
                    n.cell_scale
                ))
            } else if self.nonassociated[..i]
                .iter()
                .any(|m| m.friction_angle == n.friction_angle)
            {
                Some(format!(
                    "friction_angle = {} appears twice",
                    n.friction_angle
                ))
            } else {
                None
            };
            if let Some(message) = problem {
                return Err(BenchmarkError::Run(RunError::Scene(SceneError::Invalid {
                    path: path.to_path_buf(),
                    field: format!("benchmark.nonassociated[{i}]"),
                    message,
                })));
            }
        }
        Ok(())
    }
}

/// Prandtl's bearing capacity factor N_c(phi), phi in degrees.
pub fn prandtl_nc(phi_deg: f64) -> f64 {
    if phi_deg == 0.0 {
        return 2.0 + std::f64::consts::PI;
    }
    let p = phi_deg.to_radians();
    let nq = (std::f64::consts::PI * p.tan()).exp()
        * (std::f64::consts::FRAC_PI_4 + p / 2.0).tan().powi(2);
    (nq - 1.0) / p.tan()
}

/// One displacement-controlled footing run.
pub struct FootingRun {
    /// (settlement / b, q / c) after each solved increment.
    pub curve: Vec<(f64, f64)>,
    /// Plateau value q_u / c (see [`plateau`]).
    pub capacity: f64,
    /// Settlement at first yield (m), from the elastic solution of the same mesh.
    pub first_yield: f64,
    /// Step records.
    pub history: Vec<StepRecord>,
    /// The failed step, if the run stopped early.
    pub failure: Option<String>,
    /// Mesh and plastic multiplier sum per element at the end.
    pub mesh: Mesh,
    /// Accumulated multipliers per element.
    pub plastic: Vec<f64>,
    /// Integration points with a yield law: the paper's L of its pivot bound L + l + 2 (sec.
    /// 4.2; no contact elements here, l = 0).
    pub yield_points: usize,
    /// Increments that were solved only in sub-increments ([`RAY_CUTS`]): (settlement factor,
    /// number of sub-increments).
    pub cut_increments: Vec<(f64, usize)>,
    /// The conventional Newton method on the same mesh and schedule (only where the benchmark
    /// asks for it: the non-associated study runs).
    pub newton: Option<NewtonReach>,
}

fn variant(scene: &Scene, phi: f64, polygon: Polygon, psi: f64, pattern: Option<Pattern>) -> Scene {
    let mut s = scene.clone();
    if let Some(pl) = s.material[0].plastic.as_mut() {
        pl.friction_angle = phi;
        pl.polygon = polygon;
        pl.dilatancy_factor = psi;
    }
    if let (Some(p), MeshSpec::Rectangle { pattern: pt, .. }) = (pattern, &mut s.mesh) {
        *pt = p;
    }
    // Settlements scale with the expected capacity so that every run goes as far past collapse.
    let scale = prandtl_nc(phi) / prandtl_nc(0.0);
    for f in s.load.factors.iter_mut() {
        *f *= scale;
    }
    s
}

/// Halvings of an increment whose Lemke path ended on a ray of a non-PSD M (psi = 0):
/// [`Analysis::step_cutting`] retries it in 2, then 4 sub-increments. Measured on the half-scale
/// non-associated mesh: the phi = 20 run's ray at 19.0 x first yield is passed with 2 halves; the
/// phi = 30 ray at 7.2 x first yield is not passed with 4, nor with 16 (tried with 4 halvings, which gave the
/// same curves in 6 % more time for the footing's validation), nor with 256 (8 halvings: the
/// load reaches q / c = 12.39, still rising, then a ray). Associated runs never ray under
/// displacement control, so they are unaffected.
///
/// The phi = 30 ray is not an artefact of the method's shortcuts: with screening off (all 6,912
/// conditions in the LCP) the same increment ends on a ray, and a globalized
/// semismooth Newton method (Fischer-Burmeister, Armijo line search; a diagnostic, not part of
/// the suite) from 12 starting points stagnates at merit residuals 4e-4 to 1.3e-3 of the LCP
/// of that increment (264 conditions) without reaching a complementary point. Nor does another
/// control pass it (as it would pass a snap-back): with the footing's settlement increment t an
/// unknown (bounded below by -10 increments) and the sum of the increment's multipliers
/// prescribed instead (plastic-multiplier control: the LCP of all 6,912 conditions bordered by
/// the settlement's column of r and that equation; a diagnostic), Lemke also ends on a ray,
/// after the same 103 pivots for a prescribed sum of 0.01 to 2 times the last increment's, and
/// so do 10 covering-vector restarts (for this non-PSD M a ray proves nothing either way). A
/// mixed-integer search on the screened LCP of the failing sub-increment (119 conditions,
/// big-M complementarity, HiGHS through SciPy; a diagnostic outside the suite) found no solution
/// with z below 1e1 and 1e3 times |q| / median diag M in 300 s each, and above that only a
/// spurious one on a numerically singular support (cond M_SS 4e16; the exact basic solution of
/// that support has z down to -6e10): inconclusive, neither a proof nor a counterexample.
/// Non-associated perfect plasticity with psi < phi can lose the ellipticity of its rate
/// problem (Rudnicki & Rice 1975), and then a displacement increment need not have a
/// quasi-static solution at all; finite-element and finite-difference studies of footings on
/// such soils report computational difficulties that grow with phi and with phi - psi (Frydman
/// & Burd 1997, J. Geotech. Geoenviron. Eng.).
pub const RAY_CUTS: usize = 2;

/// The reach target: a P-delta curve goes on to at least this many times the first-yield
/// settlement (no step of the run fails before). Checked on every run of the study, associated
/// (both polygons and the psi = 0 runs' twins) and psi = 0 (`reach_shortfall_*`).
const REACH_TARGET: f64 = 20.0;

/// How far a run's reach (settlement of its last solved increment over the first-yield
/// settlement) falls short of [`REACH_TARGET`], as a fraction of it: exactly 0 when the target is
/// met, so that its check needs no tolerance; NaN for a NaN reach, which fails it.
fn reach_shortfall(reach: f64) -> f64 {
    if reach >= REACH_TARGET {
        0.0
    } else {
        1.0 - reach / REACH_TARGET
    }
}

/// How far a ratio exceeds 1: exactly 0 up to 1, so that its check needs no tolerance; NaN for a
/// NaN ratio, which fails it.
fn excess_over_one(ratio: f64) -> f64 {
    if ratio <= 1.0 {
        0.0
    } else {
        ratio - 1.0
    }
}

/// Cell scales (of the non-associated mesh) of the reach scan: on each, the psi = 0 run at the
/// largest friction angle that has a `[[benchmark.nonassociated]]` entry (a scale the study runs
/// at that angle is not run again: the study's run gives its row), to show how far each mesh's
/// curve gets before its ray (the study's phi = 30 run, on x1, reaches 22.75 x first yield).
/// Measured outside validate, phi = 30: x0.85 reaches 10.4 x (0.6 s). Earlier solver versions
/// gave x0.85 20.8 x: which of the several solutions of a non-PSD LCP Lemke finds moves the ray.
const REACH_SCALES: [f64; 5] = [0.25, 0.35, 0.5, 0.6, 0.71];

/// Largest cell scale whose psi = 0 runs (the study's and the reach scan's) are also solved by
/// the conventional Newton method (`newton_settlement_over_first_yield` in
/// nonassociated_reach.csv, NaN where it is not run). Measured: on x0.25 and x0.35 Newton stops
/// at the very increment where Lemke rays (44.7 and 12.65 x first yield), on x0.5 at 2.70 x
/// against Lemke's 7.19 x at phi = 30 and at 12.69 x against 31.72 x at phi = 20. Outside
/// validate (2 s, 4 to 6 s and 10.4 s, which validate cannot spare): on x0.6, x0.71 and x1 at
/// 6.01, 3.75 and 4.55 x against 15.0, 6.56 and 22.75 x.
const NEWTON_MAX_CELL_SCALE: f64 = 0.5;

/// Mesh codes of p_delta.csv: the validation mesh, and `nonassociated_mesh` at a psi = 0 run's
/// cell scale.
const VALIDATION_MESH: f64 = 0.0;
const NONASSOCIATED_MESH: f64 = 1.0;

/// Cell scales of the coarser levels of the phi = 0 convergence study (the validation mesh, 1,
/// is the finest).
const CONVERGENCE_SCALES: [f64; 2] = [0.5, 0.75];

/// The other element types of the locking comparison, with their cell scale (of the T10
/// validation mesh, whose run is the phi = 0 study run) and quantity suffix: T3 on the cells
/// x 1.5, T6 on the same cells as T10. (T3 on the T10 node grid, cells x 3, would cost 93 s for
/// the crossed pattern; T6 on about that grid, cells x 1.5, 5.8 s, which the 30 s of
/// `make validate` cannot spare: it measured +0.30 % inscribed at 1,794 dofs, see scene.toml.)
const LOCKING: [(Pattern, f64, &str, &str); 3] = [
    (Pattern::Diagonal, 1.5, "ordinary T3", "t3"),
    (Pattern::Crossed, 1.5, "crossed-diagonal T3", "t3_crossed"),
    (Pattern::Quadratic, 1.0, "T6", "t6"),
];

/// A run's label in the report's table of certificates: its part of the benchmark, friction
/// angle, polygon, dilatancy factor, element pattern and cell scale.
fn run_label(part: &str, scene: &Scene, cells: f64) -> String {
    let pattern = match &scene.mesh {
        MeshSpec::Rectangle { pattern, .. } => match pattern {
            Pattern::Diagonal => "T3",
            Pattern::Crossed => "crossed T3",
            Pattern::Quadratic => "T6",
            Pattern::QuadraticStraight => "straight-sided T6",
            Pattern::Cubic => "T10",
        },
        _ => "mesh",
    };
    match scene.material[0].plastic {
        Some(p) => format!(
            "{part}: phi = {}, {:?}, psi factor {}, {pattern}, cells x {cells}",
            p.friction_angle, p.polygon, p.dilatancy_factor
        ),
        None => format!("{part}: elastic, {pattern}, cells x {cells}"),
    }
}

/// A footing scene's mesh and model with the strip prescribed, the strip's nodes and the
/// cohesion c.
fn footing_model(
    scene: &Scene,
    path: &Path,
    b: f64,
) -> Result<(Mesh, Model, Vec<usize>, f64), BenchmarkError> {
    let (mesh, mut model) = scene.build(path).map_err(RunError::from)?;
    let c = scene.material[0].plastic.map_or(f64::NAN, |p| p.cohesion);
    let top = mesh.node_set("top").map_err(|e| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e,
    })?;
    let footing = prescribe_footing(&mesh, &mut model, top, b);
    Ok((mesh, model, footing, c))
}

/// q / c of the strip's reactions.
fn strip_load(an: &Analysis, footing: &[usize], b: f64, c: f64) -> f64 {
    let r = an.reactions();
    -footing.iter().map(|&n| r[2 * n + 1]).sum::<f64>() / (b * c)
}

/// How far the conventional Newton method ([`crate::newton`], increment cutting included) takes
/// a footing run on the same mesh and schedule.
#[derive(Debug, Clone)]
pub struct NewtonReach {
    /// The last settlement / b it converged, and q / c there (0 and 0 if none).
    pub last: (f64, f64),
    /// Why it stopped, if it did.
    pub failure: Option<String>,
}

/// Runs the scene's schedule with [`Analysis::step_newton_cutting`] until an increment fails.
pub fn newton_reach(scene: &Scene, path: &Path, b: f64) -> Result<NewtonReach, BenchmarkError> {
    let (_, model, footing, c) = footing_model(scene, path, b)?;
    let mut an = Analysis::new(model).map_err(|e| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e.to_string(),
    })?;
    let settings = NewtonSettings::default();
    let mut last = (0.0, 0.0);
    for &f in &scene.load.factors {
        let (rec, _) = an.step_newton_cutting(f, &settings);
        if !rec.ok() {
            return Ok(NewtonReach {
                last,
                failure: Some(rec.failure()),
            });
        }
        last = (f, strip_load(&an, &footing, b, c));
    }
    Ok(NewtonReach {
        last,
        failure: None,
    })
}

impl FootingRun {
    /// The last solved settlement over the first-yield settlement (0 if none was solved), for
    /// a footing of half-width b.
    pub fn reach(&self, b: f64) -> f64 {
        self.curve.last().map_or(0.0, |p| p.0) * b / self.first_yield
    }

    /// The same for the conventional Newton method's last converged settlement, if it ran.
    pub fn newton_reach(&self, b: f64) -> Option<f64> {
        self.newton
            .as_ref()
            .map(|n| n.last.0 * b / self.first_yield)
    }
}

/// Runs one footing variant.
pub fn footing(scene: &Scene, path: &Path, b: f64) -> Result<FootingRun, BenchmarkError> {
    let (mesh, model, footing, c) = footing_model(scene, path, b)?;
    let settings = SolverSettings {
        ray_cuts: RAY_CUTS,
        ..SolverSettings::default()
    };
    let failed = |e: String| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e,
    };
    // First yield from the purely elastic response to a unit settlement factor (the same model
    // with its yield laws removed, one linear solve): the smallest factor at which a point
    // reaches one of its planes, times b.
    let first_yield = {
        let mut elastic = model.clone();
        for p in &mut elastic.points {
            p.law = None;
        }
        let mut ea = Analysis::new(elastic).map_err(|e| failed(e.to_string()))?;
        if !ea.step(1.0, &settings).ok() {
            return Err(failed(
                "the elastic solve for the first yield failed".into(),
            ));
        }
        model
            .points
            .iter()
            .zip(&ea.model.points)
            .filter_map(|(p, e)| {
                let law = p.law.as_ref()?;
                let g = &law.a * &e.stress;
                (0..g.len())
                    .filter(|&i| g[i] > 0.0)
                    .map(|i| law.k[i] / g[i])
                    .reduce(f64::min)
            })
            .fold(f64::INFINITY, f64::min)
            * b
    };
    let mut an = Analysis::new(model).map_err(|e| failed(e.to_string()))?;
    let load = |an: &Analysis| strip_load(an, &footing, b, c);
    let mut curve = Vec::new();
    let mut failure = None;
    let mut cut_increments = Vec::new();
    for &f in &scene.load.factors {
        let (rec, cuts) = an.step_cutting(f, &settings);
        if cuts > 0 && rec.ok() {
            cut_increments.push((f, 1usize << cuts));
        }
        if !rec.ok() {
            failure = Some(format!(
                "increment {} (settlement {:.4} b) ended as {:?} with {} conditions in the LCP \
                 (after {cuts} halvings of the increment); {}",
                rec.step,
                f,
                rec.status,
                rec.in_lcp,
                rec.ray_meaning()
            ));
            break;
        }
        curve.push((f, load(&an)));
    }
    // A run that stopped before the plateau has no capacity.
    let capacity = if failure.is_none() {
        plateau(&curve)
    } else {
        f64::NAN
    };
    let mut plastic = vec![0.0; mesh.elements.len()];
    for p in &an.model.points {
        if let (Origin::Continuum { element, .. }, Some(l)) = (p.origin, p.law.as_ref()) {
            plastic[element] += l.accumulated.sum();
        }
    }
    let yield_points = an.model.points.iter().filter(|p| p.law.is_some()).count();
    Ok(FootingRun {
        curve,
        capacity,
        first_yield,
        history: an.history,
        failure,
        mesh,
        plastic,
        yield_points,
        cut_increments,
        newton: None,
    })
}

/// Prescribes the smooth strip: a settlement of b per unit load factor on the nodes of `top`
/// with x <= b (their x stays free); returns those nodes.
pub fn prescribe_footing(
    mesh: &Mesh,
    model: &mut crate::model::Model,
    top: &[usize],
    b: f64,
) -> Vec<usize> {
    let footing: Vec<usize> = top
        .iter()
        .copied()
        .filter(|&n| mesh.nodes[n][0] <= b * (1.0 + 1e-12))
        .collect();
    let mut fixed: std::collections::BTreeMap<usize, f64> =
        model.prescribed.iter().copied().collect();
    for &n in &footing {
        fixed.insert(2 * n + 1, -b);
    }
    model.prescribed = fixed.into_iter().collect();
    footing
}

/// q_u: the plateau of the discrete P-delta curve, read as its last solved point.
///
/// With perfect plasticity and a polygonal yield surface every increment is linear between
/// active-set changes, so the discrete curve is piecewise linear; it bends over at collapse and
/// then rises only by the slow creep of contained flow, which [`plateau_rise`] measures (on the
/// inscribed run). The last point is therefore a lower estimate of the mesh's limit load, short
/// of it by at most that creep. (A fit q = q_u - A / delta over the last three increments, used
/// before, overshot: on the validation mesh it added +1.4 % to a curve that rose 0.13 % over its
/// last increment.)
pub fn plateau(curve: &[(f64, f64)]) -> f64 {
    curve.last().map_or(f64::NAN, |p| p.1)
}

/// Relative rise of the load over the last increment, (q_n - q_(n-1)) / q_n: how far the run
/// is from a flat plateau (NaN for fewer than two points).
pub fn plateau_rise(curve: &[(f64, f64)]) -> f64 {
    match curve {
        [.., (_, a), (_, b)] => (b - a) / b,
        _ => f64::NAN,
    }
}

fn mesh_plot(run: &FootingRun, title: &str) -> MeshPlot {
    MeshPlot {
        title: title.to_string(),
        nodes: run.mesh.nodes.clone(),
        triangles: run
            .mesh
            .elements
            .iter()
            .map(|e| [e.nodes[0], e.nodes[1], e.nodes[2]])
            .collect(),
        value: run.plastic.clone(),
        value_label: "sum of plastic multipliers (log scale)".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        // The multipliers span decades: largest at the footing edge, where the mesh is graded.
        log_scale: true,
    }
}

/// Runs the footing study.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let prm: Params = params(scene, path)?;
    prm.check(path)?;
    let b = prm.half_width;
    let mut out = Outcome::default();
    let mut curves = Table::new(
        "p_delta",
        &[
            "phi_deg",
            "polygon",
            "psi",
            "settlement_over_b",
            "q_over_c",
            "cell_scale",
            "mesh",
        ],
    );
    let mut summary = Table::new(
        "bearing_capacity",
        &[
            "phi_deg",
            "nc_prandtl",
            "inscribed",
            "circumscribed",
            "midpoint",
            "nonassociated_psi0",
            "associated_twin",
            "nonassociated_cell_scale",
        ],
    );
    let mut p_delta_figures = Vec::new();
    let mut tasks = Vec::new();
    for &phi in &prm.friction_angles {
        tasks.push((phi, Polygon::Inscribed, 1.0, None));
        tasks.push((phi, Polygon::Circumscribed, 1.0, None));
        if let Some(cells) = prm.nonassociated_scale(phi) {
            tasks.push((phi, Polygon::Inscribed, 0.0, Some(cells)));
            tasks.push((phi, Polygon::Inscribed, 1.0, Some(cells)));
        }
    }
    // Every run of the benchmark in one parallel batch (so that the short ones fill the gaps of
    // the long ones): the study runs above, the coarser levels of the convergence study, and the
    // two T3 patterns of the locking comparison.
    // A study task's cells: None for the validation mesh, Some(scale) for the non-associated one.
    let study_scenes = tasks.iter().map(|&(phi, pol, psi, cells)| {
        let mut v = variant(scene, phi, pol, psi, None);
        let Some(cells) = cells else {
            return v;
        };
        if let Some(mesh) = &prm.nonassociated_mesh {
            v.mesh = mesh.clone();
        }
        super::refined(&v, cells)
    });
    let coarse_scenes = CONVERGENCE_SCALES.iter().flat_map(|&sc| {
        [Polygon::Inscribed, Polygon::Circumscribed]
            .map(|pol| super::refined(&variant(scene, 0.0, pol, 1.0, None), sc))
    });
    let locking_scenes = LOCKING.iter().map(|&(p, cells, _, _)| {
        super::refined(
            &variant(scene, 0.0, Polygon::Inscribed, 1.0, Some(p)),
            cells,
        )
    });
    // The reach scan: at the largest friction angle with a psi = 0 run, on the scales the study
    // does not run.
    let phi_reach = prm
        .nonassociated
        .iter()
        .map(|n| n.friction_angle)
        .fold(0.0, f64::max);
    let reach_scales: Vec<f64> = REACH_SCALES
        .into_iter()
        .filter(|_| phi_reach > 0.0)
        .filter(|&c| prm.nonassociated_scale(phi_reach) != Some(c))
        .collect();
    let reach_scenes = reach_scales.iter().map(|&cells| {
        let mut v = variant(scene, phi_reach, Polygon::Inscribed, 0.0, None);
        if let Some(mesh) = &prm.nonassociated_mesh {
            v.mesh = mesh.clone();
        }
        super::refined(&v, cells)
    });
    let scenes: Vec<Scene> = study_scenes
        .chain(coarse_scenes)
        .chain(locking_scenes)
        .chain(reach_scenes)
        .collect();
    let locking_start = tasks.len() + 2 * CONVERGENCE_SCALES.len();
    let reach_start = locking_start + LOCKING.len();
    // The cell scale of run i and whether it is a psi = 0 run (of the study or the reach scan).
    let cells_of = |i: usize| match tasks.get(i) {
        Some(t) => (t.3.unwrap_or(1.0), t.2 == 0.0),
        None => match reach_scales.get(i.wrapping_sub(reach_start)) {
            Some(&c) => (c, true),
            None => (
                CONVERGENCE_SCALES
                    .get((i - tasks.len()) / 2)
                    .copied()
                    .unwrap_or(1.0),
                false,
            ),
        },
    };
    // Cost estimate: the plastic zone grows with the friction angle, the dofs with the cube of
    // the cell scale (the T3 meshes and the phi = 0 runs are the cheap ones).
    let cost = |i: usize| {
        let phi = scenes[i].material[0]
            .plastic
            .map_or(0.0, |p| p.friction_angle);
        let cells = cells_of(i).0;
        (1.0 + phi) * cells * cells * cells
    };
    // The psi = 0 runs on the coarser meshes are also solved by the conventional Newton
    // method, for comparison (NEWTON_MAX_CELL_SCALE).
    let with_newton = |i: usize| {
        let (cells, psi0) = cells_of(i);
        psi0 && cells <= NEWTON_MAX_CELL_SCALE
    };
    let mut runs = super::run_longest_first(scenes.len(), cost, |i| {
        let mut run = footing(&scenes[i], path, b)?;
        if with_newton(i) {
            run.newton = Some(newton_reach(&scenes[i], path, b)?);
        }
        Ok(run)
    });
    for (i, r) in runs.iter().enumerate() {
        if let Ok(r) = r {
            let part = if i < tasks.len() {
                "study"
            } else if i < locking_start {
                "convergence"
            } else if i < reach_start {
                "locking"
            } else {
                "reach scan"
            };
            out.run(run_label(part, &scenes[i], cells_of(i).0), &r.history);
        }
    }
    let reach_runs = runs.split_off(reach_start);
    let locking_runs = runs.split_off(locking_start);
    let coarse_runs = runs.split_off(tasks.len());
    let mut main_history = Vec::new();
    let mut pivot_bound = Vec::new();
    let mut tresca: Option<FootingRun> = None;
    let mut tresca_circumscribed = f64::NAN;
    let mut reach = Table::new(
        "nonassociated_reach",
        &[
            "phi_deg",
            "cell_scale",
            "first_yield_over_b",
            "last_settlement_over_b",
            "settlement_over_first_yield",
            "q_over_c",
            "stopped",
            "newton_settlement_over_first_yield",
        ],
    );
    let mut runs_iter = runs.into_iter();
    for &phi in &prm.friction_angles {
        let nc = prandtl_nc(phi);
        let ins = runs_iter.next().expect("task order")?;
        let cir = runs_iter.next().expect("task order")?;
        // psi = 0 and its associated twin, both on the non-associated mesh at its cell scale.
        let non = match prm.nonassociated_scale(phi) {
            Some(_) => {
                let psi0 = runs_iter.next().expect("task order")?;
                let twin = runs_iter.next().expect("task order")?;
                Some((psi0, twin))
            }
            None => None,
        };
        // Read only with `non` (NaN in bearing_capacity.csv where phi has no psi = 0 run).
        let cs = prm.nonassociated_scale(phi).unwrap_or(f64::NAN);
        let mesh_name = |mesh: f64, cells: f64| {
            if mesh == VALIDATION_MESH {
                "validation mesh".to_string()
            } else {
                format!("non-associated mesh x {cells}")
            }
        };
        let (m0, m1) = (VALIDATION_MESH, NONASSOCIATED_MESH);
        for (r, pol, psi, cells, mesh) in [(&ins, 0.0, 1.0, 1.0, m0), (&cir, 1.0, 1.0, 1.0, m0)]
            .into_iter()
            .chain(
                non.as_ref()
                    .map(|(r, t)| [(r, 0.0, 0.0, cs, m1), (t, 0.0, 1.0, cs, m1)])
                    .into_iter()
                    .flatten(),
            )
        {
            let on = mesh_name(mesh, cells);
            for &(f, pieces) in &r.cut_increments {
                out.notes.push(format!(
                    "phi = {phi}, psi = {psi}, {on}: the increment to settlement {f:.4} b \
                     ended on a ray of a non-PSD M and was solved in {pieces} sub-increments."
                ));
            }
            if let Some(f) = &r.failure {
                out.notes.push(format!(
                    "phi = {phi}, {} polygon, psi = {psi}, {on}: the run stopped: {f}.",
                    if pol == 0.0 {
                        "inscribed"
                    } else {
                        "circumscribed"
                    }
                ));
            }
            for &(d, q) in &r.curve {
                curves.push(&[phi, pol, psi, d, q, cells, mesh]);
            }
        }
        let tag = format!("phi{}", phi as i64);
        out.quantity(
            &format!("plateau_rise_{tag}"),
            plateau_rise(&ins.curve),
            "1",
        );
        for (r, name) in [(&ins, "inscribed"), (&cir, "circumscribed")] {
            let bound = r.yield_points + 2;
            let max = r.history.iter().map(|h| h.pivots).max().unwrap_or(0);
            let over = r.history.iter().filter(|h| h.pivots > bound).count();
            pivot_bound.push(format!(
                "phi = {phi} {name}: at most {max} pivots (bound {bound}), {over} of {} \
                 increments above it",
                r.history.len()
            ));
        }
        let mid = 0.5 * (ins.capacity + cir.capacity);
        out.quantity(&format!("bearing_capacity_factor_{tag}"), mid, "1");
        out.quantity(
            &format!("bearing_capacity_factor_{tag}_inscribed"),
            ins.capacity,
            "1",
        );
        out.quantity(
            &format!("bearing_capacity_factor_{tag}_circumscribed"),
            cir.capacity,
            "1",
        );
        out.quantity(
            &format!("nc_bracket_position_{tag}"),
            (nc - ins.capacity) / (cir.capacity - ins.capacity),
            "1",
        );
        // psi = 0: a capacity only if the run reached the plateau; in any case the ratio to the
        // associated load at the last settlement both runs solved.
        let mut nonv = f64::NAN;
        if let Some((r, twin)) = &non {
            if r.failure.is_none() {
                nonv = r.capacity;
                out.quantity(
                    &format!("bearing_capacity_factor_{tag}_psi0"),
                    r.capacity,
                    "1",
                );
            }
            if let (Some(nr), Some(reach)) = (&r.newton, r.newton_reach(b)) {
                out.quantity(
                    &format!("newton_settlement_over_first_yield_{tag}_psi0"),
                    reach,
                    "1",
                );
                let lcp = r.reach(b);
                out.notes.push(format!(
                    "phi = {phi}, psi = 0, {}: the conventional \
                     Newton method (return mapping per point, consistent tangent factored by \
                     sparse LU, line search, up to {} halvings of a failed increment) on the same \
                     mesh and schedule converges to {reach:.2} x the first-yield settlement \
                     (q / c = {:.3}){}; the LCP path reaches {lcp:.2} x.",
                    mesh_name(m1, cs),
                    NewtonSettings::default().cuts,
                    nr.last.1,
                    nr.failure
                        .as_ref()
                        .map_or(String::new(), |f| format!(", then stops: {f}"))
                ));
            }
            out.quantity(
                &format!("reach_shortfall_{tag}_psi0"),
                reach_shortfall(r.reach(b)),
                "1",
            );
            if let Some(&(d, q)) = r.curve.last() {
                out.quantity(
                    &format!("settlement_over_first_yield_{tag}_psi0"),
                    r.reach(b),
                    "1",
                );
                if let Some(&(_, qa)) = twin.curve.iter().find(|p| p.0 == d) {
                    out.quantity(&format!("nonassociated_ratio_{tag}"), q / qa, "1");
                    out.quantity(
                        &format!("nonassociated_excess_{tag}"),
                        excess_over_one(q / qa),
                        "1",
                    );
                }
            }
        }
        if phi == phi_reach {
            if let Some((r, _)) = &non {
                reach.push(&reach_row(phi, cs, r, b));
            }
        }
        let twin = non.as_ref().map_or(f64::NAN, |(_, t)| t.capacity);
        summary.push(&[phi, nc, ins.capacity, cir.capacity, mid, nonv, twin, cs]);
        // The reach of every associated run: both polygons, and the psi = 0 run's twin.
        let twin_run = non.as_ref().map(|(_, t)| (t, "_twin"));
        for (r, suffix) in [(&ins, ""), (&cir, "_circumscribed")]
            .into_iter()
            .chain(twin_run)
        {
            out.quantity(
                &format!("settlement_over_first_yield_{tag}{suffix}"),
                r.reach(b),
                "1",
            );
            out.quantity(
                &format!("reach_shortfall_{tag}{suffix}"),
                reach_shortfall(r.reach(b)),
                "1",
            );
        }
        if phi == 0.0 {
            main_history = ins.history.clone();
        }
        let code = |pol: f64, psi: f64, mesh: f64| {
            curves
                .rows
                .iter()
                .filter(|r| r[0] == phi && r[1] == pol && r[2] == psi && r[6] == mesh)
                .map(|r| (r[3], r[4]))
                .collect::<Vec<_>>()
        };
        let mut fig = Figure {
            title: format!("Prandtl footing, phi = {phi} deg: load against settlement (Fig. 11)"),
            x_label: "settlement delta / b".into(),
            y_label: "footing pressure q / c".into(),
            log_x: false,
            log_y: false,
            series: Vec::new(),
        };
        fig.series.push(Series {
            label: format!("phi = {phi}: inscribed"),
            points: code(0.0, 1.0, m0),
            style: SeriesStyle::LineMarkers,
        });
        fig.series.push(Series {
            label: format!("phi = {phi}: circumscribed"),
            points: code(1.0, 1.0, m0),
            style: SeriesStyle::Dashed,
        });
        if non.is_some() {
            fig.series.push(Series {
                label: format!("phi = {phi}: psi = 0, inscribed, {}", mesh_name(m1, cs)),
                points: code(0.0, 0.0, m1),
                style: SeriesStyle::Line,
            });
            fig.series.push(Series {
                label: format!("phi = {phi}: psi = 1, inscribed, {}", mesh_name(m1, cs)),
                points: code(0.0, 1.0, m1),
                style: SeriesStyle::Line,
            });
        }
        let xmax = ins.curve.last().map_or(1.0, |p| p.0);
        fig.series.push(Series {
            label: format!("Prandtl N_c = {nc:.3}"),
            points: vec![(0.0, nc), (xmax, nc)],
            style: SeriesStyle::Dashed,
        });
        p_delta_figures.push(FigureOut {
            name: format!("p_delta_{tag}"),
            caption: format!(
                "Footing pressure against settlement at phi = {phi} deg (the paper's Fig. 11): the \
                 associated curves must flatten near Prandtl's N_c, the inscribed below the \
                 circumscribed, and must not diverge past collapse{}",
                if non.is_some() {
                    "; psi = 0 must lie below its associated twin on the same mesh (where it \
                     stops, Lemke ended on a ray: see the notes)."
                } else {
                    "."
                }
            ),
            plot: Plot::Chart(fig),
        });
        if phi == 0.0 {
            tresca = Some(ins);
            tresca_circumscribed = cir.capacity;
        }
    }
    out.history = main_history;
    let nu = scene.material[0].poisson;
    out.notes.push(format!(
        "Out-of-plane stress (the line after the certificate): the planes, like Prandtl's N_c and \
         every plane-strain limit analysis, are an in-plane criterion. With Tresca, s_z = nu (s_x \
         + s_y) leaves the in-plane principal range where the mean stress exceeds c / (1 - 2 nu) \
         = {:.3} c in magnitude (nu = {nu}), which Prandtl's field reaches in the active wedge \
         and the inner fan (mean stress down to -(1 + pi) c). A 3D Tresca material would yield \
         there on a face that involves s_z; the benchmark keeps the in-plane criterion of the \
         reference.",
        1.0 / (1.0 - 2.0 * nu)
    ));
    out.notes.push(format!(
        "Pivots per increment (all screening passes summed) against the paper's bound \
         L + l + 2 (sec. 4.2; L = yield points, l = 0 contacts), associated runs: {}.",
        pivot_bound.join("; ")
    ));

    // Refinement: phi = 0, the midpoint of the polygon bracket, on coarser copies of the
    // validation mesh (cells scaled by 1/2 and 3/4; the validation mesh is the finest level).
    let nc0 = prandtl_nc(0.0);
    let mut conv = Table::new(
        "convergence",
        &["cell_scale", "dofs", "capacity", "rel_error"],
    );
    // For phi = 0 the circumscribed polygon is the inscribed one scaled by 1 / cos(pi / p) and
    // turned by pi / p in the deviatoric plane; the bench estimates the midpoint from an
    // inscribed run alone by that factor. The deviation from it, over the levels here:
    let facet = scene.material[0]
        .plastic
        .map_or(f64::NAN, |p| (std::f64::consts::PI / p.planes as f64).cos());
    let mut scaling_deviation =
        (tresca_circumscribed / tresca.as_ref().map_or(f64::NAN, |r| r.capacity) * facet - 1.0)
            .abs();
    let mut coarse = coarse_runs.into_iter();
    for &sc in &CONVERGENCE_SCALES {
        let ins = coarse.next().expect("two runs per scale")?;
        let cir = coarse.next().expect("two runs per scale")?;
        scaling_deviation =
            scaling_deviation.max((cir.capacity / ins.capacity * facet - 1.0).abs());
        let mid = 0.5 * (ins.capacity + cir.capacity);
        conv.push(&[
            sc,
            2.0 * ins.mesh.nodes.len() as f64,
            mid,
            (mid - nc0) / nc0,
        ]);
    }
    out.quantity("polygon_scaling_deviation_phi0", scaling_deviation, "1");
    if let Some(r) = &tresca {
        let mid = 0.5 * (r.capacity + tresca_circumscribed);
        conv.push(&[1.0, 2.0 * r.mesh.nodes.len() as f64, mid, (mid - nc0) / nc0]);
    }
    let hs: Vec<f64> = conv.rows.iter().map(|r| 1.0 / r[0]).collect();
    let es: Vec<f64> = conv.rows.iter().map(|r| r[3].abs()).collect();
    let order = super::observed_order(&hs, &es);
    out.figures.push(FigureOut {
        name: "convergence".into(),
        caption: format!(
            "Relative error of q_u / c against 2 + pi under refinement (phi = 0, the midpoint of \
             the inscribed and circumscribed 24-gons, T10; cells scaled by 1/2, 3/4 and 1 of the \
             validation mesh, the same grading). Observed order {order:.2} against 2 + pi. The \
             midpoint removes the polygon's first-order error (the two polygons' limits differ \
             by the factor 1 / cos(pi/24) = 1.0086), not all of it; the bench carries the same \
             refinement on to finer levels (`reports/perf/work_precision.csv`, `fast` rows)."
        ),
        plot: Plot::Chart(Figure {
            title: "Prandtl footing (phi = 0): capacity error under refinement".into(),
            x_label: "relative cell size (1 = validation mesh)".into(),
            y_label: "(q_u / c - N_c) / N_c".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                label: format!("T10, bracket midpoint: observed order {order:.2}"),
                points: conv.rows.iter().map(|r| (1.0 / r[0], r[3].abs())).collect(),
                style: SeriesStyle::LineMarkers,
            }],
        }),
    });
    out.quantity("observed_order_phi0", order, "1");
    out.tables.push(conv);
    out.figures.extend(p_delta_figures);

    // Locking: phi = 0 on ordinary T3, crossed T3, T6 and the scene's own T10 (the validation
    // run of phi = 0 above).
    let labels: Vec<(&str, &str)> = LOCKING
        .iter()
        .map(|&(_, _, label, tag)| (label, tag))
        .chain([("T10", "t10")])
        .collect();
    let mut lock = locking_runs;
    lock.push(tresca.ok_or_else(|| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: "the locking comparison needs phi = 0 in friction_angles".into(),
    }));
    let mut lock_fig = Figure {
        title: "Locking: phi = 0 footing on four element types".into(),
        x_label: "settlement delta / b".into(),
        y_label: "footing pressure q / c".into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
    };
    let mut panels = Vec::new();
    let mut lock_table = Table::new("locking", &["pattern", "settlement_over_b", "q_over_c"]);
    for (k, (r, (label, tag))) in lock.into_iter().zip(labels).enumerate() {
        let r = r?;
        for &(d, q) in &r.curve {
            lock_table.push(&[k as f64, d, q]);
        }
        out.quantity(&format!("locking_capacity_{tag}"), r.capacity, "1");
        lock_fig.series.push(Series {
            label: format!(
                "{label}, {} dofs: q_u / c = {:.3}",
                2 * r.mesh.nodes.len(),
                r.capacity
            ),
            points: lock_table.series(1, 2, Some((0, k as f64))),
            style: SeriesStyle::LineMarkers,
        });
        panels.push(mesh_plot(&r, label));
    }
    lock_fig.series.push(Series {
        label: "2 + pi".into(),
        points: vec![
            (0.0, prandtl_nc(0.0)),
            (
                scene.load.factors.last().copied().unwrap_or(1.0),
                prandtl_nc(0.0),
            ),
        ],
        style: SeriesStyle::Dashed,
    });
    out.figures.push(FigureOut {
        name: "locking".into(),
        caption: "The phi = 0 footing on four element types: T3 on the cells x 1.5 of the T10 \
                  validation mesh, T6 on its cells. Constant-strain triangles on the ordinary diagonal mesh lock under plastic \
                  incompressibility (Nagtegaal, Parks & Rice 1974): their curve keeps rising \
                  above 2 + pi. Crossed diagonals, T6 and T10 collapse. T10 comes closest to \
                  2 + pi, also against T6 on about its nodes (scene.toml: +0.30 % at 1,794 dofs \
                  against -0.04 % at 1,628, inscribed)."
            .into(),
        plot: Plot::Chart(lock_fig),
    });
    out.figures.push(FigureOut {
        name: "locking_plastic_zones".into(),
        caption: "Plastic zones at the last settlement for the four element types (logarithmic \
                  colour scale: the multipliers concentrate at the footing edge, the centre of \
                  Prandtl's fan; grey is elastic)."
            .into(),
        plot: Plot::Mesh(panels),
    });
    out.notes.push(
        "q_u is the plateau value: the load at the last settlement, far past collapse; \
         plateau_rise_* is its rise over the last increment. In bearing_capacity.csv the \
         nonassociated_psi0 and associated_twin columns are on the scene's nonassociated_mesh \
         (the former T6 mesh, see scene.toml) at the row's nonassociated_cell_scale, the \
         others on the validation mesh. Polygon codes in p_delta.csv: 0 = inscribed, 1 = circumscribed; \
         mesh codes in p_delta.csv: 0 = the validation mesh, 1 = nonassociated_mesh (at cell_scale); \
         pattern codes in locking.csv: 0 = ordinary T3, 1 = crossed T3, 2 = T6, 3 = T10."
            .into(),
    );
    for (&cells, r) in reach_scales.iter().zip(reach_runs) {
        let row = reach_row(phi_reach, cells, &r?, b);
        // Regression values of the scan (how far each mesh gets, and Newton where it runs).
        let tag = format!("phi{}_psi0_x{cells}", phi_reach as i64);
        out.quantity(&format!("settlement_over_first_yield_{tag}"), row[4], "1");
        if !row[7].is_nan() {
            out.quantity(
                &format!("newton_settlement_over_first_yield_{tag}"),
                row[7],
                "1",
            );
        }
        reach.push(&row);
    }
    reach.rows.sort_by(|a, c| a[1].total_cmp(&c[1]));
    if !reach.rows.is_empty() {
        let cells: Vec<String> = reach
            .rows
            .iter()
            .map(|r| {
                let newton = if r[7].is_nan() {
                    String::new()
                } else {
                    format!("; Newton {:.1}", r[7])
                };
                format!(
                    "x {} {:.1} ({}{newton})",
                    r[1],
                    r[4],
                    if r[6] > 0.0 { "ray" } else { "end" },
                )
            })
            .collect();
        out.notes.push(format!(
            "Reach of the psi = 0 run at phi = {phi_reach} on the non-associated mesh at several \
             cell scales (nonassociated_reach.csv), settlement at its last solved increment \
             over the first-yield settlement, and where the conventional Newton method with \
             increment cutting stops on the same mesh and schedule: {}. The point where Lemke \
             meets a ray of the non-PSD M does not move steadily with the mesh. Nothing tried passed \
             the ray: more increment cuts, all conditions in the LCP (no screening), other \
             covering vectors, a semismooth Newton method from 12 starts and plastic-multiplier \
             control all end there too (the doc of `RAY_CUTS` in src/benchmark/prandtl.rs gives \
             the measurements).",
            cells.join(", ")
        ));
    }
    out.tables.push(summary);
    out.tables.push(curves);
    out.tables.push(lock_table);
    out.tables.push(reach);
    Ok(out)
}

/// One row of the reach scan: (phi, cells, first yield / b, last solved settlement / b, their
/// ratio, q / c there, 1 if the run stopped on a failed increment, Newton's last converged
/// settlement over the first-yield one, NaN without a Newton run).
fn reach_row(phi: f64, cells: f64, r: &FootingRun, b: f64) -> [f64; 8] {
    let (d, q) = r.curve.last().copied().unwrap_or((0.0, 0.0));
    let newton = r.newton_reach(b).unwrap_or(f64::NAN);
    [
        phi,
        cells,
        r.first_yield / b,
        d,
        r.reach(b),
        q,
        if r.failure.is_some() { 1.0 } else { 0.0 },
        newton,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Params {
        toml::from_str(text).expect("parses")
    }

    const STUDY: &str = "half_width = 1.0\nfriction_angles = [0.0, 30.0]\n";

    /// The shortfall is 0 from the target on, the missing fraction below it, and NaN (a failed
    /// check) for a run whose reach could not be computed.
    #[test]
    fn reach_shortfall_is_zero_exactly_when_the_target_is_met() {
        assert_eq!(reach_shortfall(REACH_TARGET), 0.0);
        assert_eq!(reach_shortfall(267.2), 0.0);
        assert_eq!(reach_shortfall(0.75 * REACH_TARGET), 0.25);
        assert_eq!(reach_shortfall(0.0), 1.0);
        assert!(reach_shortfall(f64::NAN).is_nan());
    }

    /// The excess is 0 up to 1, the excess above it, and NaN (a failed check) for a NaN ratio.
    #[test]
    fn excess_over_one_is_zero_exactly_up_to_one() {
        assert_eq!(excess_over_one(1.0), 0.0);
        assert_eq!(excess_over_one(0.731), 0.0);
        assert_eq!(excess_over_one(1.25), 0.25);
        assert!(excess_over_one(f64::NAN).is_nan());
    }

    fn entry(phi: f64, cells: f64) -> String {
        // TOML spells the non-finite values nan and inf.
        let cells = match cells {
            c if c.is_nan() => "nan".to_string(),
            c if c.is_infinite() => "inf".to_string(),
            c => format!("{c:?}"),
        };
        format!("[[nonassociated]]\nfriction_angle = {phi:?}\ncell_scale = {cells}\n")
    }

    /// A psi = 0 entry names a friction angle of the study above 0, once, with a positive cell
    /// scale; the error names the entry and what is wrong with it.
    #[test]
    fn nonassociated_entries_are_checked() {
        let path = Path::new("scene.toml");
        let ok = read(&format!("{STUDY}{}", entry(30.0, 1.0)));
        assert!(ok.check(path).is_ok());
        assert_eq!(ok.nonassociated_scale(30.0), Some(1.0));
        assert_eq!(ok.nonassociated_scale(0.0), None);
        let bad = [
            (entry(20.0, 1.0), "[0]", "not one of friction_angles"),
            (entry(0.0, 1.0), "[0]", "above 0"),
            (entry(30.0, 0.0), "[0]", "positive finite"),
            (entry(30.0, f64::NAN), "[0]", "positive finite"),
            (entry(30.0, f64::INFINITY), "[0]", "positive finite"),
            (entry(30.0, 1.0) + &entry(30.0, 0.5), "[1]", "twice"),
        ];
        for (entries, index, says) in bad {
            let e = read(&format!("{STUDY}{entries}"))
                .check(path)
                .expect_err("refused")
                .to_string();
            assert!(
                e.contains(&format!("benchmark.nonassociated{index}")) && e.contains(says),
                "{e}"
            );
        }
    }
}
