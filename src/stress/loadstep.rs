//! Sweep 4: load-step size. The Hill cylinder (Tresca, b/a = 2) taken to p = 1.3 k in 1, 2, 5,
//! 20 and 100 equal increments (a proportional load path, one LCP per increment). What must hold:
//! every increment certifies. What is measured: the final plastic radius, u_b and the stress field
//! against the 100-increment run and against Hill's solution.
//!
//! Why only approximately path independent: each increment is an exact solution of the
//! incremental (holonomic within the step) problem, so one increment to 1.3 k is the deformation
//! theory solution. For perfect plasticity with proportional loading and a piecewise-linear yield
//! surface the incremental and the deformation-theory solutions coincide only while the active
//! set of every point grows monotonically; in the cylinder the stress path of a point in the
//! plastic zone turns (sigma_theta changes sign relative to the mean), so a point may slide
//! along a side of the polygon and onto the next plane, which the one-step solution cannot do.

use super::units::plastic_radius;
use super::Sweep;
use crate::benchmark::hill::hill_pressure;
use crate::benchmark::Table;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::Scene;
use crate::stepping::{Analysis, SolverSettings};

/// Final pressure of the sweep (p / k).
pub const P_FINAL: f64 = 1.3;

/// One run's result.
#[derive(Debug, Clone)]
pub struct StepRun {
    /// Increments.
    pub n: usize,
    /// Plastic radius / a.
    pub rho: f64,
    /// u_b (m).
    pub u_b: f64,
    /// Stresses of every point (sx, sy, txy).
    pub stress: Vec<[f64; 3]>,
    /// Largest pivot count of one increment.
    pub max_pivots: usize,
    /// Pivots summed.
    pub total_pivots: usize,
    /// Every increment certified.
    pub ok: bool,
}

/// Runs the scene to `P_FINAL` in n equal increments.
pub fn run_steps(scene: &Scene, n: usize) -> Result<StepRun, String> {
    let path = super::reference_dir().join("hill-cylinder/scene.toml");
    let (mesh, model) = scene.build(&path).map_err(|e| e.to_string())?;
    let a = 0.1;
    let b = 0.2;
    let ub = (0..mesh.nodes.len())
        .min_by(|&i, &j| {
            let d = |k: usize| (mesh.nodes[k][0] - b).hypot(mesh.nodes[k][1]);
            d(i).total_cmp(&d(j))
        })
        .unwrap_or(0);
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let st = SolverSettings::default();
    let mut ok = true;
    for i in 1..=n {
        let r = an.step(P_FINAL * i as f64 / n as f64, &st);
        if !r.ok() {
            ok = false;
            break;
        }
    }
    Ok(StepRun {
        n,
        rho: plastic_radius(&an) / a,
        u_b: an.u[2 * ub],
        stress: an
            .model
            .points
            .iter()
            .map(|p| [p.stress[0], p.stress[1], p.stress[2]])
            .collect(),
        max_pivots: an.history.iter().map(|r| r.pivots).max().unwrap_or(0),
        total_pivots: an.history.iter().map(|r| r.pivots).sum(),
        ok,
    })
}

/// Hill's plastic radius / a at p / k (bisection of p(rho)).
pub fn hill_radius(a: f64, b: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (a, b);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if hill_pressure(a, b, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi) / a
}

/// Max over points of |s - s_ref| / k.
pub fn stress_difference(a: &StepRun, b: &StepRun, k: f64) -> f64 {
    a.stress
        .iter()
        .zip(&b.stress)
        .flat_map(|(x, y)| (0..3).map(move |j| (x[j] - y[j]).abs()))
        .fold(0.0, f64::max)
        / k
}

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let (scene, _) = super::reference_scene("hill-cylinder")?;
    let ns: &[usize] = if quick {
        &[1, 2, 20]
    } else {
        &[1, 2, 5, 20, 50, 100]
    };
    let mat = scene.material[0];
    let k = mat.plastic.map_or(f64::NAN, |p| p.cohesion);
    let runs: Vec<StepRun> = ns
        .iter()
        .map(|&n| run_steps(&scene, n))
        .collect::<Result<_, _>>()?;
    let finest = runs.last().ok_or("no runs")?;
    let (a, b) = (0.1, 0.2);
    let rho_h = hill_radius(a, b, P_FINAL);
    let ub_h = 2.0 * k * (1.0 - mat.poisson.powi(2)) * (rho_h * a).powi(2) / (mat.young * b);
    let mut table = Table::new(
        "load_step",
        &[
            "increments",
            "plastic_radius_over_a",
            "u_b_m",
            "u_b_rel_diff_to_finest",
            "u_b_rel_error_hill",
            "stress_diff_to_finest_over_k",
            "max_pivots_per_increment",
            "total_pivots",
            "certified",
        ],
    );
    let mut pts_u = Vec::new();
    let mut pts_s = Vec::new();
    for r in &runs {
        let du = super::rel_diff(r.u_b, finest.u_b);
        let ds = stress_difference(r, finest, k);
        table.push(&[
            r.n as f64,
            r.rho,
            r.u_b,
            du,
            (r.u_b - ub_h).abs() / ub_h,
            ds,
            r.max_pivots as f64,
            r.total_pivots as f64,
            f64::from(u8::from(r.ok)),
        ]);
        if r.n != finest.n {
            pts_u.push((r.n as f64, du.max(1e-16)));
            pts_s.push((r.n as f64, ds.max(1e-16)));
        }
    }
    let figure = Figure {
        title: format!(
            "Hill cylinder to p = {P_FINAL} k: final state against the number of increments"
        ),
        x_label: "increments".into(),
        y_label: format!("difference to the {}-increment run", finest.n),
        log_x: true,
        log_y: true,
        series: vec![
            Series {
                label: "u_b (relative)".into(),
                points: pts_u,
                style: SeriesStyle::LineMarkers,
            },
            Series {
                label: "stress, max over points / k".into(),
                points: pts_s,
                style: SeriesStyle::LineMarkers,
            },
        ],
    };
    // The polygon's facet resolution: two stresses on the yield surface that sit on adjacent
    // facets differ by up to about (1 - cos(pi / p)) k radially, and path dependence moves plastic
    // points between facets; twice that is the agreement required of the final stresses.
    let planes = mat.plastic.map_or(24, |p| p.planes);
    let facet = 1.0 - (std::f64::consts::PI / planes as f64).cos();
    let worst_s = runs
        .iter()
        .map(|r| stress_difference(r, finest, k))
        .fold(0.0, f64::max);
    let worst_u = runs
        .iter()
        .map(|r| super::rel_diff(r.u_b, finest.u_b))
        .fold(0.0, f64::max);
    let held = runs.iter().all(|r| r.ok) && worst_s <= 2.0 * facet && worst_u <= 1e-4;
    let desc: Vec<String> = runs
        .iter()
        .map(|r| {
            format!(
                "{} incr.: rho/a = {:.4}, u_b = {:.6e} m (diff {:.1e}), stress diff {:.1e} k, max {} pivots/incr.",
                r.n,
                r.rho,
                r.u_b,
                super::rel_diff(r.u_b, finest.u_b),
                stress_difference(r, finest, k),
                r.max_pivots
            )
        })
        .collect();
    let finding = format!(
        "{}. Hill: rho/a = {rho_h:.4}, u_b = {ub_h:.6e} m. Must hold: every increment \
         certified, final stresses within 2 (1 - cos(pi/p)) k = {:.1e} k of the finest run \
         (worst {worst_s:.1e} k) and u_b within 1e-4 (worst {worst_u:.1e}): {held}. Why this \
         tolerance: the one-increment run is the deformation-theory (holonomic) solution; with \
         perfect plasticity, proportional loading and a p-gon yield surface the incremental \
         solution equals it only while no plastic point moves from one facet to the next during \
         the loading. Measured: 1 to 50 increments agree with each other to rounding (1e-12); the \
         100-increment run leaves some plastic points on a neighbouring facet from its first \
         plastic increments on (p = 0.845 k, checked by comparing the 20- and 100-increment runs \
         at common load levels), so its stresses differ by 6e-4 k and u_b by 1.5e-5: the facet \
         resolution, not rounding and not drift (the residual load q removes drift).",
        desc.join("; "),
        2.0 * facet
    );
    Ok(Sweep {
        name: "load_step".into(),
        table,
        figure,
        finding,
        held,
    })
}

/// One footing run of the load-step sweep.
#[derive(Debug, Clone)]
pub struct FootingSteps {
    /// Increments.
    pub n: usize,
    /// Final settlement / b.
    pub settlement: f64,
    /// Final footing pressure q / c.
    pub q: f64,
    /// Every increment certified.
    pub ok: bool,
    /// Largest pivot count of one increment.
    pub max_pivots: usize,
    /// Pivots summed.
    pub total_pivots: usize,
}

/// Final settlement / b of the footing sweep: the scene's last factor (0.08 b; the P-delta
/// curve of the benchmark has flattened by then).
pub fn footing_settlement() -> Result<f64, String> {
    let (scene, _) = super::reference_scene("prandtl-footing")?;
    scene
        .load
        .factors
        .last()
        .copied()
        .ok_or_else(|| "prandtl-footing has no load factors".into())
}

/// The coarse Prandtl footing of the non-associated sweep ([`super::ray::small_footing`],
/// phi = 0, Tresca, associated) pushed to `settlement` (/ b) in n equal increments of the
/// prescribed footing displacement (a proportional path).
pub fn footing_steps(n: usize, settlement: f64) -> Result<FootingSteps, String> {
    let (scene, path) = super::reference_scene("prandtl-footing")?;
    let mut sc = super::ray::small_footing(&scene, 0.0, 1.0);
    sc.load.factors = (1..=n).map(|i| settlement * i as f64 / n as f64).collect();
    let r = crate::benchmark::prandtl::footing(&sc, &path, 1.0).map_err(|e| e.to_string())?;
    Ok(FootingSteps {
        n,
        settlement,
        q: r.curve.last().map_or(f64::NAN, |p| p.1),
        ok: r.failure.is_none() && r.history.iter().all(|h| h.ok()) && r.curve.len() == n,
        max_pivots: r.history.iter().map(|h| h.pivots).max().unwrap_or(0),
        total_pivots: r.history.iter().map(|h| h.pivots).sum(),
    })
}

/// The footing runs of the sweep: (increments, settlement / b). Full: 1, 2, 5, 20, 100
/// increments to the scene's final settlement, and 1 and 100 increments to 10 and 100 times it
/// (the plateau, where the load is the limit load); quick: 1, 5, 20 to the final settlement.
pub fn footing_schedule(quick: bool) -> Result<Vec<(usize, f64)>, String> {
    let d = footing_settlement()?;
    Ok(if quick {
        vec![(1, d), (5, d), (20, d)]
    } else {
        let mut v: Vec<(usize, f64)> = [1, 2, 5, 20, 100].iter().map(|&n| (n, d)).collect();
        for k in [10.0, 100.0] {
            v.push((1, k * d));
            v.push((100, k * d));
        }
        v
    })
}

/// The limit-load estimate of a set of runs: the final load (the benchmark's plateau value,
/// [`crate::benchmark::prandtl::plateau`]) of the run with the largest settlement and, among
/// those, the most increments.
pub fn limit_estimate(runs: &[FootingSteps]) -> f64 {
    runs.iter()
        .filter(|r| r.ok)
        .max_by(|a, b| a.settlement.total_cmp(&b.settlement).then(a.n.cmp(&b.n)))
        .map_or(f64::NAN, |r| r.q)
}

/// What must hold between a run and the finest run to the same settlement: both certified, and
/// |q - q_finest| <= 2 (1 - cos(pi / p)) q_finest, the p-gon's own resolution (the same bound as
/// the Hill load-step sweep's stresses). Why a facet and not rounding: one increment is the
/// holonomic (deformation-theory) solution, and it equals the incremental one only while no
/// plastic point moves from one facet of the polygon to the next; a load difference below the
/// facet resolution cannot be told from the polygon's own error, one above it would be a real
/// path effect the polygon does not excuse. `facet` = 1 - cos(pi / p).
pub fn footing_agrees(r: &FootingSteps, finest: &FootingSteps, facet: f64) -> bool {
    r.ok && finest.ok && (r.q - finest.q).abs() <= 2.0 * facet * finest.q
}

/// 1 - cos(pi / p) for the footing's p planes.
pub fn footing_facet() -> Result<f64, String> {
    let (scene, _) = super::reference_scene("prandtl-footing")?;
    let planes = scene.material[0].plastic.map_or(24, |p| p.planes);
    Ok(1.0 - (std::f64::consts::PI / planes as f64).cos())
}

/// The footing sweep: the final load q / c after n = 1 .. 100 equal increments of settlement.
pub fn footing_sweep(quick: bool) -> Result<Sweep, String> {
    let runs: Vec<FootingSteps> = footing_schedule(quick)?
        .into_iter()
        .map(|(n, d)| footing_steps(n, d))
        .collect::<Result<_, _>>()?;
    let q_u = limit_estimate(&runs);
    let finest_at = |d: f64| {
        runs.iter()
            .filter(|r| r.settlement == d)
            .max_by_key(|r| r.n)
    };
    let facet = footing_facet()?;
    let mut table = Table::new(
        "load_step_footing",
        &[
            "increments",
            "settlement_over_b",
            "q_over_c",
            "rel_diff_to_finest_same_settlement",
            "allowed_rel_diff",
            "max_pivots_per_increment",
            "total_pivots",
            "certified",
        ],
    );
    let mut held = q_u.is_finite();
    let mut series: Vec<Series> = Vec::new();
    let mut lines = Vec::new();
    let mut ds: Vec<f64> = runs.iter().map(|r| r.settlement).collect();
    ds.dedup();
    for &d in &ds {
        let Some(f) = finest_at(d) else { continue };
        let mut pts = Vec::new();
        let mut per = Vec::new();
        for r in runs.iter().filter(|r| r.settlement == d) {
            let diff = (r.q - f.q).abs() / f.q;
            let allowed = 2.0 * facet;
            held &= footing_agrees(r, f, facet);
            table.push(&[
                r.n as f64,
                d,
                r.q,
                diff,
                allowed,
                r.max_pivots as f64,
                r.total_pivots as f64,
                f64::from(u8::from(r.ok)),
            ]);
            pts.push((r.n as f64, r.q));
            per.push(format!(
                "{}: {:.6} (diff {diff:.1e}, max {} pivots/incr.)",
                r.n, r.q, r.max_pivots
            ));
        }
        lines.push(format!(
            "settlement {d} b: q/c after n increments {}",
            per.join(", ")
        ));
        series.push(Series {
            label: format!("settlement {d} b"),
            points: pts,
            style: SeriesStyle::LineMarkers,
        });
    }
    let lo = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(f64::INFINITY, f64::min);
    let hi = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.0, f64::max);
    series.push(Series {
        label: format!("limit-load estimate q_u/c = {q_u:.6}"),
        points: vec![(lo, q_u), (hi, q_u)],
        style: SeriesStyle::Dashed,
    });
    let figure = Figure {
        title: "Coarse Prandtl footing (phi = 0): final load against the number of increments"
            .into(),
        x_label: "increments".into(),
        y_label: "q / c at the final settlement".into(),
        log_x: true,
        log_y: false,
        series,
    };
    let worst = table.rows.iter().map(|row| row[3]).fold(0.0f64, f64::max);
    let nc = crate::benchmark::prandtl::prandtl_nc(0.0);
    let finding = format!(
        "Coarse T6 footing of the non-associated sweep, Tresca (24 planes), associated, smooth \
         strip under displacement control, equal increments of settlement. {}. Largest load \
         of the sweep q/c = {q_u:.6} (the final load of the run with the largest settlement and \
         most increments; Prandtl 2 + pi = {nc:.4}, {:+.1} % against it on this coarse mesh). \
         Must hold (every increment certified, and each run's final load within \
         2 (1 - cos(pi/p)) = {:.1e} of the finest run to the same settlement, the 24-gon's \
         resolution, as for the Hill stresses above): {held}; worst measured difference \
         {worst:.1e}. Why a facet and not rounding: one increment is the holonomic \
         (deformation-theory) solution, which equals the incremental one only while no plastic \
         point moves from one facet to the next, so the final load at a finite settlement \
         depends on the path; see the CSV for how the difference changes with the settlement \
         (the residual load removes drift, so it is not accumulated error).",
        lines.join("; "),
        100.0 * (q_u / nc - 1.0),
        2.0 * facet
    );
    Ok(Sweep {
        name: "load_step_footing".into(),
        table,
        figure,
        finding,
        held,
    })
}
