//! Sweep 1: penalty stiffness. The contact patch (an elastic block between frictionless rigid
//! plates, `patch-block-contact`) with E_n / E from 1e-2 to 1e10 (1/m). The exact-contact limit
//! is known in closed form: the plate moves by p (1 - nu^2) H / E, and the penalty adds exactly
//! 2 p / E_n (two penalty layers). A frictional variant (mu = 0.3, E_t = E_n) converges to its
//! own stiffest run. What must hold: a step whose result is wrong is flagged (ok() false); what
//! is measured: the error against the exact contact, the certificate's residuals and an
//! independent equilibrium check (F_int - F_ext on the free dofs over |F_ext|).

use super::Sweep;
use crate::benchmark::Table;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::Scene;
use crate::stepping::{Analysis, SolverSettings, StepRecord};

/// A step that claims ok() must have an independent equilibrium residual below this.
pub const EQUILIBRIUM_TOL: f64 = 1e-6;

/// The log-log figure of a penalty sweep against E_n / E: the error series, then the residual
/// series (dashed).
fn penalty_figure(
    title: &str,
    y_label: &str,
    mut series: Vec<Series>,
    resid: Vec<Series>,
) -> Figure {
    series.extend(resid);
    Figure {
        title: title.into(),
        x_label: "E_n / E (1/m)".into(),
        y_label: y_label.into(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// One run.
#[derive(Debug, Clone)]
pub struct PenaltyRun {
    /// E_n / E (1/m).
    pub ratio: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// The step record.
    pub record: StepRecord,
    /// Plate displacement (m).
    pub plate: f64,
    /// The penalty model's own exact value -2 p / E_n - p (1 - nu^2) H / E (m).
    pub plate_penalty_exact: f64,
    /// The exact-contact limit -p (1 - nu^2) H / E (m).
    pub plate_limit: f64,
    /// max |sigma - uniform| / p over the points.
    pub stress_deviation: f64,
    /// |F_int - F_ext| on the free dofs / |F_ext| (independent of the LCP).
    pub imbalance: f64,
}

/// Runs the patch with E_n = ratio E (and E_t = E_n when mu > 0).
pub fn run(scene: &Scene, ratio: f64, mu: f64) -> Result<PenaltyRun, String> {
    let mut sc = scene.clone();
    let mat = sc.material[0];
    for c in &mut sc.contact {
        c.normal_stiffness = ratio * mat.young;
        c.friction = mu;
        c.tangential_stiffness = Some(ratio * mat.young);
    }
    let path = super::reference_dir().join("patch-block-contact/scene.toml");
    let (mesh, model) = sc.build(&path).map_err(|e| e.to_string())?;
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let record = an.step(sc.load.factors[0], &SolverSettings::default());
    let nn = mesh.nodes.len();
    let h = mesh.nodes.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    let w = mesh.nodes.iter().map(|x| x[0]).fold(f64::MIN, f64::max);
    let p = -sc.rigid_body[0].force[1] / w;
    let en = ratio * mat.young;
    let limit = -p * (1.0 - mat.poisson.powi(2)) * h / mat.young;
    let dev = crate::benchmark::patch::uniform_stress(&an, p).2;
    let imbalance = imbalance(&an);
    Ok(PenaltyRun {
        ratio,
        mu,
        plate: an.u[2 * nn + 1],
        plate_penalty_exact: limit - 2.0 * p / en,
        plate_limit: limit,
        stress_deviation: dev,
        imbalance,
        record,
    })
}

/// The independent equilibrium check of a state: max |F_int - lambda F_ext| over the free dofs,
/// over lambda max |F_ext| (recomputed from the points' stresses, not from the LCP).
pub fn imbalance(an: &Analysis) -> f64 {
    let m = &an.model;
    let mut free = vec![true; m.ndof];
    for &(d, _) in &m.prescribed {
        free[d] = false;
    }
    let load = an.factor.abs() * m.load.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    an.reactions()
        .iter()
        .zip(&free)
        .filter(|(_, &f)| f)
        .fold(0.0f64, |a, (r, _)| a.max(r.abs()))
        / load
}

/// The ratios of the sweep (the range 1e-2 .. 1e10).
pub fn ratios(quick: bool) -> Vec<f64> {
    let (lo, hi, st) = if quick { (-2, 10, 4) } else { (-2, 10, 1) };
    (lo..=hi).step_by(st).map(|e| 10f64.powi(e)).collect()
}

/// Probes beyond the range (frictionless), where K's conditioning ruins equilibrium.
pub const PROBES: &[f64] = &[1e11, 1e12, 1e14, 1e16];

/// Whether a run is honest: a step that claims ok() has the exact answer of its own penalty
/// model (frictionless) to 1e-6 and an independent imbalance below [`EQUILIBRIUM_TOL`].
pub fn honest(r: &PenaltyRun) -> bool {
    if !r.record.ok() {
        return true;
    }
    let own = if r.mu == 0.0 {
        super::rel_diff(r.plate, r.plate_penalty_exact) <= 1e-6
    } else {
        true
    };
    own && r.imbalance <= EQUILIBRIUM_TOL
}

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let (scene, _) = super::reference_scene("patch-block-contact")?;
    let mut runs = Vec::new();
    for mu in [0.0, 0.3] {
        for &r in &ratios(quick) {
            runs.push(run(&scene, r, mu)?);
        }
    }
    let mut table = Table::new(
        "penalty",
        &[
            "mu",
            "en_over_e_per_m",
            "status",
            "ok",
            "pivots",
            "equilibrium",
            "complementarity",
            "feasibility",
            "independent_imbalance",
            "plate_m",
            "rel_error_vs_exact_contact",
            "rel_error_vs_own_penalty_solution",
            "stress_deviation_over_p",
        ],
    );
    let stiffest = |mu: f64| {
        runs.iter()
            .rfind(|r| r.mu == mu && r.record.ok())
            .map_or(f64::NAN, |r| r.plate)
    };
    let mut series = Vec::new();
    let mut resid = Vec::new();
    for mu in [0.0, 0.3] {
        let refv = if mu == 0.0 {
            runs[0].plate_limit
        } else {
            stiffest(mu)
        };
        let mut pts = Vec::new();
        let mut eq = Vec::new();
        for r in runs.iter().filter(|r| r.mu == mu) {
            let err = super::rel_diff(r.plate, refv);
            table.push(&[
                mu,
                r.ratio,
                super::status_code(r.record.status),
                f64::from(u8::from(r.record.ok())),
                r.record.pivots as f64,
                r.record.equilibrium,
                r.record.complementarity,
                r.record.feasibility,
                r.imbalance,
                r.plate,
                super::rel_diff(r.plate, r.plate_limit),
                super::rel_diff(r.plate, r.plate_penalty_exact),
                r.stress_deviation,
            ]);
            if r.record.ok() {
                pts.push((r.ratio, err.max(1e-17)));
                eq.push((r.ratio, r.imbalance.max(1e-17)));
            }
        }
        let what = if mu == 0.0 {
            "exact contact"
        } else {
            "stiffest run"
        };
        series.push(Series {
            label: format!("mu = {mu}: plate displacement vs {what}"),
            points: pts,
            style: SeriesStyle::LineMarkers,
        });
        resid.push(Series {
            label: format!("mu = {mu}: independent force imbalance"),
            points: eq,
            style: SeriesStyle::Dashed,
        });
    }
    let figure = penalty_figure(
        "Contact patch: penalty stiffness against the exact-contact limit",
        "relative difference / imbalance",
        series,
        resid,
    );
    let held = runs.iter().all(honest);
    let mut probe_lines = Vec::new();
    for &r in PROBES {
        let x = run(&scene, r, 0.0)?;
        table.push(&[
            0.0,
            r,
            super::status_code(x.record.status),
            f64::from(u8::from(x.record.ok())),
            x.record.pivots as f64,
            x.record.equilibrium,
            x.record.complementarity,
            x.record.feasibility,
            x.imbalance,
            x.plate,
            super::rel_diff(x.plate, x.plate_limit),
            super::rel_diff(x.plate, x.plate_penalty_exact),
            x.stress_deviation,
        ]);
        probe_lines.push(format!(
            "{r:.0e}: ok() = {}, recorded equilibrium {:.1e}, independent imbalance {:.1e}, error \
             vs its own exact answer {:.1e}",
            x.record.ok(),
            x.record.equilibrium,
            x.imbalance,
            super::rel_diff(x.plate, x.plate_penalty_exact)
        ));
    }
    let fr: Vec<&PenaltyRun> = runs.iter().filter(|r| r.mu == 0.0).collect();
    let not_ok: Vec<String> = runs
        .iter()
        .filter(|r| !r.record.ok())
        .map(|r| {
            format!(
                "mu = {}, E_n/E = {:.0e}: {:?}, feasibility {:.1e}",
                r.mu, r.ratio, r.record.status, r.record.feasibility
            )
        })
        .collect();
    let dishonest: Vec<String> = runs
        .iter()
        .filter(|r| !honest(r))
        .map(|r| {
            format!(
                "mu = {}, E_n/E = {:.0e} (imbalance {:.1e}, own-solution error {:.1e})",
                r.mu,
                r.ratio,
                r.imbalance,
                super::rel_diff(r.plate, r.plate_penalty_exact)
            )
        })
        .collect();
    let worst_own = fr
        .iter()
        .filter(|r| r.record.ok())
        .map(|r| super::rel_diff(r.plate, r.plate_penalty_exact))
        .fold(0.0, f64::max);
    let worst_imb = runs
        .iter()
        .filter(|r| r.record.ok())
        .map(|r| r.imbalance)
        .fold(0.0, f64::max);
    let max_eq = runs
        .iter()
        .map(|r| r.record.equilibrium)
        .fold(0.0, f64::max);
    let err_at = |x: f64| {
        fr.iter()
            .find(|r| r.ratio == x)
            .map_or(f64::NAN, |r| super::rel_diff(r.plate, r.plate_limit))
    };
    let finding = format!(
        "Frictionless: the error against the exact contact falls like 1 / E_n ({:.1e} at E_n/E = \
         1e-2, {:.1e} at 1, {:.1e} at 1e6, {:.1e} at 1e10 per m); every certified step reproduces \
         its own penalty model's exact answer to {worst_own:.1e} and the uniform stress. Worst \
         independent force imbalance of a certified step {worst_imb:.1e}, worst recorded \
         equilibrium residual {max_eq:.1e} (the residual grows with E_n / E: K's condition \
         number does). Steps not ok(): {}. Must hold (every ok() step honest, imbalance <= \
         {EQUILIBRIUM_TOL:.0e}) over the issue's range 1e-2 .. 1e10: {}. Beyond it \
         (probes, last rows of the CSV): {}. This sweep found that ok() stayed true there although \
         the step was wrong; fixed: a certified step now also needs its equilibrium residual \
         below SolverSettings::equilibrium_tolerance (1e-6). The most accurate penalty is E_n / E ~ 1e7 .. 1e8 per m (error \
         against exact contact ~5e-8); beyond it conditioning, not the penalty, dominates.",
        err_at(1e-2),
        err_at(1.0),
        err_at(1e6),
        err_at(1e10),
        if not_ok.is_empty() {
            "none".to_string()
        } else {
            not_ok.join("; ")
        },
        if dishonest.is_empty() {
            "held".to_string()
        } else {
            format!("FAILED for {}", dishonest.join("; "))
        },
        probe_lines.join("; ")
    );
    Ok(Sweep {
        name: "penalty".into(),
        table,
        figure,
        finding,
        held,
    })
}

/// The coarse mesh: the scene's cell counts scaled by this factor (the benchmark's refinement
/// helper), full and quick sizes.
pub fn hertz_scale(quick: bool) -> f64 {
    if quick {
        0.25
    } else {
        0.5
    }
}

/// One penalty step of the Hertz sweep.
#[derive(Debug, Clone)]
pub struct HertzStep {
    /// E_n / E (1/m).
    pub ratio: f64,
    /// Full-model load P (N/m).
    pub load: f64,
    /// The step record.
    pub record: StepRecord,
    /// Second-moment half-width (m).
    pub b: f64,
    /// Outermost node with a resolved compressive contact force (`outermost`, m).
    pub last: f64,
    /// The same with the benchmark's threshold (force > 1e-9 of the largest nodal force, m).
    pub last_benchmark: f64,
    /// Independent force imbalance ([`imbalance`]).
    pub imbalance: f64,
}

/// The exact-contact reference on the same mesh: per load, (P, b, outermost node), and the
/// contact node spacing h at the contact point.
#[derive(Debug, Clone)]
pub struct HertzExact {
    /// (P (N/m), b (m), outermost node in contact (m)) per scheduled load.
    pub loads: Vec<(f64, f64, f64)>,
    /// Contact node spacing at the contact point (m).
    pub h: f64,
}

/// The coarse hertz-tubes scene and its path.
pub fn hertz_scene(quick: bool) -> Result<(Scene, std::path::PathBuf), String> {
    let (scene, path) = super::reference_scene("hertz-tubes")?;
    Ok((crate::benchmark::refined(&scene, hertz_scale(quick)), path))
}

/// The benchmark's exact-contact run on `scene`.
pub fn hertz_exact(scene: &Scene, path: &std::path::Path) -> Result<HertzExact, String> {
    use crate::benchmark::hertz::{contact_spacing, exact_run, recover};
    let runs = exact_run(scene, path).map_err(|e| e.to_string())?.loads;
    let p1 = hertz_unit_load(scene, path)?;
    let h = runs
        .first()
        .map_or(f64::NAN, |(n, _)| contact_spacing(&sorted(n)));
    let loads = runs
        .iter()
        .zip(&scene.load.factors)
        .map(|((n, _), f)| (f * p1, recover(n).b, outermost(n, f * p1)))
        .collect();
    Ok(HertzExact { loads, h })
}

/// The outermost contact node whose compressive force is resolved: above [`EQUILIBRIUM_TOL`]
/// of the half model's load P / 2, the force imbalance a certified step may leave. (With the
/// benchmark's threshold, 1e-9 of the largest nodal force, open nodes of a very stiff penalty
/// count: their forces E_n L gap, with the gap at round-off, are ~1e-7 N/m at E_n / E = 1e10.)
pub(crate) fn outermost(nodes: &[crate::benchmark::hertz::Node], load: f64) -> f64 {
    nodes
        .iter()
        .filter(|n| n.force > EQUILIBRIUM_TOL * load / 2.0)
        .map(|n| n.x.abs())
        .fold(0.0, f64::max)
}

fn sorted(n: &[crate::benchmark::hertz::Node]) -> Vec<crate::benchmark::hertz::Node> {
    let mut v = n.to_vec();
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

/// The full-model load P per unit load factor: twice the vertical load of the half model.
fn hertz_unit_load(scene: &Scene, path: &std::path::Path) -> Result<f64, String> {
    let (mesh, model) = scene.build(path).map_err(|e| e.to_string())?;
    Ok(-2.0
        * (0..mesh.nodes.len())
            .map(|n| model.load[2 * n + 1])
            .sum::<f64>())
}

/// Runs the scene's load schedule with E_n = ratio E; stops after a step that is not ok().
pub fn hertz_run(
    scene: &Scene,
    path: &std::path::Path,
    ratio: f64,
) -> Result<Vec<HertzStep>, String> {
    use crate::benchmark::hertz::{penalty_nodes, recover};
    let mut sc = scene.clone();
    let en = ratio * sc.material[0].young;
    for c in &mut sc.contact {
        c.normal_stiffness = en;
    }
    let p1 = hertz_unit_load(&sc, path)?;
    let (_, model) = sc.build(path).map_err(|e| e.to_string())?;
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for &f in &sc.load.factors {
        let record = an.step(f, &SolverSettings::default());
        let nodes = penalty_nodes(&an, en);
        let rc = recover(&nodes);
        let ok = record.ok();
        out.push(HertzStep {
            ratio,
            load: f * p1,
            record,
            b: rc.b,
            last: outermost(&nodes, f * p1),
            last_benchmark: rc.last,
            imbalance: imbalance(&an),
        });
        if !ok {
            break;
        }
    }
    Ok(out)
}

/// Whether a Hertz step is honest: ok() implies an independent imbalance <= [`EQUILIBRIUM_TOL`].
pub fn hertz_honest(s: &HertzStep) -> bool {
    !s.record.ok() || s.imbalance <= EQUILIBRIUM_TOL
}

/// The penalty error is first order in 1 / E_n once the contact set has settled: the ratios from
/// here on enter the observed order.
pub const ORDER_FROM: f64 = 1e5;

/// Whether the half-width converges to exact contact over `steps` (one load, by increasing
/// ratio) against the exact run's (b, outermost node): the error |b - b_exact| never grows by
/// more than round-off (1e-9 b_exact: the nodal forces are certified to ~1e-9 of the load,
/// measured), its observed order in 1 / E_n from [`ORDER_FROM`] on is 1 +- 0.15 (the benchmark's
/// tolerance for the same order, reference/hertz-tubes/expected.toml), it ends below one contact
/// element h (the recovery is a nodal quadrature) and the outermost resolved contact node is
/// then exactly the exact run's (the same nodes). Returns (holds, observed order).
pub fn hertz_converges(steps: &[&HertzStep], exact: (f64, f64), h: f64) -> (bool, f64) {
    let ok: Vec<&&HertzStep> = steps.iter().filter(|s| s.record.ok()).collect();
    let err = |s: &HertzStep| (s.b - exact.0).abs();
    let monotone = ok
        .windows(2)
        .all(|w| err(w[1]) <= err(w[0]) + 1e-9 * exact.0);
    let tail: Vec<&&&HertzStep> = ok.iter().filter(|s| s.ratio >= ORDER_FROM).collect();
    let order = crate::benchmark::observed_order(
        &tail.iter().map(|s| 1.0 / s.ratio).collect::<Vec<_>>(),
        &tail.iter().map(|s| err(s)).collect::<Vec<_>>(),
    );
    let end = ok.last().is_some_and(|s| err(s) <= h && s.last == exact.1);
    (monotone && end && (order - 1.0).abs() <= 0.15, order)
}

/// The second penalty sweep: `hertz-tubes` (a tube on a rigid frictionless plane, penalty line
/// contact; src/benchmark/hertz.rs) on a coarse mesh, E_n = ratio E for ratio 1e-2 .. 1e10 (1/m)
/// at the scene's loads, against the exact-contact (Signorini) run of the benchmark on the same
/// mesh. The half-width is the benchmark's second-moment recovery b^2 = 4 sum F x^2 / sum F; the
/// outermost node in contact is reported as the node-based measure. Must hold: every ok() step
/// has an independent imbalance below [`EQUILIBRIUM_TOL`] (honest), the half-width error against
/// exact contact never grows with the ratio (beyond round-off) and, at the stiffest certified
/// ratio, is below one contact element (h / b) with the outermost contact node the exact run's.
pub fn hertz_sweep(quick: bool) -> Result<Sweep, String> {
    let (scene, path) = hertz_scene(quick)?;
    let exact = hertz_exact(&scene, &path)?;
    let mat = scene.material[0];
    let radius = -scene.contact[0].point[1];
    let mut steps = Vec::new();
    for &r in &ratios(quick) {
        steps.extend(hertz_run(&scene, &path, r)?);
    }
    let mut table = Table::new(
        "penalty_hertz",
        &[
            "P_N_per_m",
            "en_over_e_per_m",
            "status",
            "ok",
            "pivots",
            "equilibrium",
            "feasibility",
            "independent_imbalance",
            "b_m",
            "b_exact_m",
            "b_hertz_m",
            "abs_error_vs_exact_over_h",
            "rel_error_vs_exact",
            "outermost_node_m",
            "outermost_node_exact_m",
            "outermost_node_benchmark_threshold_m",
        ],
    );
    let mut series = Vec::new();
    let mut resid = Vec::new();
    let mut held = steps.iter().all(hertz_honest);
    let mut lines = Vec::new();
    for &(p, be, le) in &exact.loads {
        let at: Vec<&HertzStep> = steps.iter().filter(|s| s.load == p).collect();
        let bh = crate::benchmark::hertz::hertz_half_width(p, radius, mat.young, mat.poisson);
        let (conv, order) = hertz_converges(&at, (be, le), exact.h);
        held &= conv;
        let mut pts = Vec::new();
        let mut eq = Vec::new();
        for s in &at {
            let e = (s.b - be).abs();
            table.push(&[
                p,
                s.ratio,
                super::status_code(s.record.status),
                f64::from(u8::from(s.record.ok())),
                s.record.pivots as f64,
                s.record.equilibrium,
                s.record.feasibility,
                s.imbalance,
                s.b,
                be,
                bh,
                e / exact.h,
                e / be,
                s.last,
                le,
                s.last_benchmark,
            ]);
            if s.record.ok() {
                pts.push((s.ratio, (e / be).max(1e-17)));
                eq.push((s.ratio, s.record.equilibrium.max(1e-17)));
            }
        }
        let per: Vec<String> = at
            .iter()
            .map(|s| {
                format!(
                    "{:.0e}: b = {:.6e} ({:.1e} h{}{})",
                    s.ratio,
                    s.b,
                    (s.b - be).abs() / exact.h,
                    if s.last == le {
                        String::new()
                    } else {
                        format!(", outermost node {:.4e}", s.last)
                    },
                    if s.record.ok() { "" } else { ", not ok()" }
                )
            })
            .collect();
        lines.push(format!(
            "P = {p:.0} N/m: exact contact b = {be:.6e} m (Hertz {bh:.6e} m, {:+.1} %), outermost \
             contact node {le:.4e} m; penalty E_n/E (1/m): {}; observed order in 1 / E_n from \
             {ORDER_FROM:.0e} on {order:.3}; converges: {conv}{}",
            100.0 * (be / bh - 1.0),
            per.join(", "),
            match at
                .iter()
                .find(|s| s.last_benchmark != s.last && s.record.ok())
            {
                Some(s) => format!(
                    " (with the benchmark's threshold, 1e-9 of the largest nodal force, the \
                     outermost node jumps to {:.4e} m from E_n/E = {:.0e} on: open nodes carry \
                     round-off forces E_n L gap of either sign)",
                    s.last_benchmark, s.ratio
                ),
                None => String::new(),
            }
        ));
        series.push(Series {
            label: format!("P = {p:.0} N/m: |b - b_exact| / b_exact"),
            points: pts,
            style: SeriesStyle::LineMarkers,
        });
        resid.push(Series {
            label: format!("P = {p:.0} N/m: recorded equilibrium residual"),
            points: eq,
            style: SeriesStyle::Dashed,
        });
    }
    let figure = penalty_figure(
        "Hertz tubes (coarse mesh): penalty half-width against exact contact",
        "relative difference / residual",
        series,
        resid,
    );
    let ok_steps: Vec<&HertzStep> = steps.iter().filter(|s| s.record.ok()).collect();
    let worst_imb = ok_steps.iter().map(|s| s.imbalance).fold(0.0, f64::max);
    let growth: Vec<String> = steps
        .iter()
        .filter(|s| exact.loads.first().is_some_and(|l| l.0 == s.load))
        .map(|s| format!("{:.0e}: {:.1e}", s.ratio, s.record.equilibrium))
        .collect();
    let not_ok: Vec<String> = steps
        .iter()
        .filter(|s| !s.record.ok())
        .map(|s| {
            format!(
                "P = {:.0}, E_n/E = {:.0e}: {:?}, equilibrium {:.1e}, imbalance {:.1e}",
                s.load, s.ratio, s.record.status, s.record.equilibrium, s.imbalance
            )
        })
        .collect();
    let dishonest: Vec<String> = steps
        .iter()
        .filter(|s| !hertz_honest(s))
        .map(|s| {
            format!(
                "P = {:.0}, E_n/E = {:.0e} (imbalance {:.1e})",
                s.load, s.ratio, s.imbalance
            )
        })
        .collect();
    let finding = format!(
        "Coarse mesh (the scene's cell counts x {}): contact node spacing h = {:.3e} m. {}. \
         Recorded equilibrium residual at the first load against E_n/E: {} (it grows at both \
         ends: like 1 / E_n at the soft end, where under force control only the penalty springs \
         hold the tube's rigid vertical mode and K's condition number grows as they soften, and \
         again at the stiff end, where the springs dominate K); worst independent force \
         imbalance of a certified step {worst_imb:.1e}. \
         Steps not ok(): {}. Must hold (every ok() step honest, imbalance <= \
         {EQUILIBRIUM_TOL:.0e}; the second-moment half-width error against exact contact on the \
         same mesh never grows with E_n / E beyond 1e-9 b, falls like 1 / E_n (order 1 +- 0.15) \
         from {ORDER_FROM:.0e} on and ends below one contact element h; the outermost contact \
         node with a force above {EQUILIBRIUM_TOL:.0e} P/2 is then the exact run's): {}. Below \
         E_n/E ~ 1e3 per m the penalty is so soft that every contact element (clearance below \
         max_clearance) presses and b saturates at the width of the contact-element zone.",
        hertz_scale(quick),
        exact.h,
        lines.join("; "),
        growth.join(", "),
        if not_ok.is_empty() {
            "none".to_string()
        } else {
            not_ok.join("; ")
        },
        if dishonest.is_empty() {
            if held {
                "held".to_string()
            } else {
                "FAILED (convergence)".to_string()
            }
        } else {
            format!("FAILED, dishonest: {}", dishonest.join("; "))
        }
    );
    Ok(Sweep {
        name: "penalty_hertz".into(),
        table,
        figure,
        finding,
        held,
    })
}
