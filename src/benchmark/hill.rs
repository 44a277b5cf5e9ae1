//! `hill-cylinder`: the Tresca thick-walled cylinder under internal pressure (Hill 1950, ch. V),
//! b/a = 2, plane strain, pressure-controlled to collapse. With shear yield stress k:
//! p_e = k (1 - a^2/b^2); plastic radius rho: p = k [1 - rho^2/b^2 + 2 ln(rho/a)];
//! p_c = 2 k ln(b/a); u_b = 2 k (1 - nu^2) rho^2 / (E b) while rho < b.
//!
//! The load factor is p / k (the scene's pressure is k per unit factor). Past the scheduled
//! factors the run pushes on and bisects the first step that has no solution: for associated
//! flow M is positive semidefinite and Lemke's ray proves that no solution exists, so the last
//! solved factor and the failed one bracket the discrete collapse pressure.

use super::{params, BenchmarkError, FigureOut, Outcome, Plot, Table};
use crate::lcp::LcpStatus;
use crate::point::Origin;
use crate::report::figure::{Figure, MeshPlot, Series, SeriesStyle};
use crate::run::solve;
use crate::scene::{MeshSpec, Scene};
use crate::stepping::{Analysis, SolverSettings, StepRecord};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Inner radius a (m).
    inner_radius: f64,
    /// Outer radius b (m).
    outer_radius: f64,
    /// Load factors (p / k) at which the plastic radius is measured: Hill's pressures for
    /// rho = 1.25 a, 1.5 a, 1.75 a.
    radius_checks: Vec<f64>,
    /// Step of the push beyond the schedule (in p / k).
    push_step: f64,
    /// Bisection stops when the next step would be at most this (in p / k): the last failed
    /// step is at most twice it.
    bracket: f64,
}

/// Hill's pressure for a plastic radius rho (in units of k).
pub fn hill_pressure(a: f64, b: f64, rho: f64) -> f64 {
    1.0 - rho * rho / (b * b) + 2.0 * (rho / a).ln()
}

/// Stresses D B u evaluated at every element node lying on the bore r = a.
fn bore_stresses(
    mesh: &crate::mesh::Mesh,
    u: &[f64],
    mat: &crate::material::Material,
    a: f64,
) -> Vec<nalgebra::DVector<f64>> {
    const NODES: [(f64, f64); 6] = [
        (0.0, 0.0),
        (1.0, 0.0),
        (0.0, 1.0),
        (0.5, 0.0),
        (0.5, 0.5),
        (0.0, 0.5),
    ];
    let d = mat.d();
    let mut out = Vec::new();
    for e in &mesh.elements {
        let coords = mesh.coords(e);
        for (k, &n) in e.nodes.iter().enumerate() {
            if (radius(mesh.nodes[n]) - a).abs() > 1e-9 * a {
                continue;
            }
            let (xi, eta) = NODES[k];
            if let Some((gp, _)) = crate::element::evaluate(e.kind, &coords, xi, eta) {
                let ue = nalgebra::DVector::from_iterator(
                    2 * e.nodes.len(),
                    e.nodes.iter().flat_map(|&m| [u[2 * m], u[2 * m + 1]]),
                );
                out.push(&d * (&gp.b * ue));
            }
        }
    }
    out
}

/// Radius of a point.
fn radius(x: [f64; 2]) -> f64 {
    x[0].hypot(x[1])
}

/// The largest radius of an integration point that has yielded (any multiplier > 0).
pub fn plastic_radius(an: &Analysis) -> f64 {
    an.model
        .points
        .iter()
        .filter(|p| matches!(p.origin, Origin::Continuum { .. }))
        .filter(|p| {
            p.law
                .as_ref()
                .is_some_and(|l| l.accumulated.iter().any(|&v| v > 0.0))
        })
        .map(|p| radius(p.position))
        .fold(0.0, f64::max)
}

/// Pushes the load on by `push_step` until an increment has no solution, halving the step on
/// each failure (the failed increment leaves the state unchanged) until it is at most
/// `bracket`. Returns that halved step, half the last failed one (so the failed step is between
/// `bracket` and twice it), and the failure's status; `each` sees every solved increment.
fn push_to_collapse(
    an: &mut Analysis,
    prm: &Params,
    each: &mut dyn FnMut(&Analysis, usize),
) -> (f64, Option<LcpStatus>) {
    let settings = SolverSettings::default();
    let mut step = prm.push_step;
    let mut failure_status = None;
    while step > prm.bracket && an.factor <= 10.0 {
        let rec = an.step(an.factor + step, &settings);
        if rec.ok() {
            each(an, rec.pivots);
        } else {
            failure_status = Some(rec.status);
            an.history.pop();
            step *= 0.5;
        }
    }
    (step, failure_status)
}

/// The discrete collapse pressure (in units of k) on a uniform-ratio annulus of the given cells,
/// loaded along the scene's schedule and then pushed to collapse, with the run's records.
fn collapse_on_mesh(
    scene: &Scene,
    path: &Path,
    prm: &Params,
    radial: usize,
    angular: usize,
) -> Result<(f64, Vec<StepRecord>), BenchmarkError> {
    let mut s = scene.clone();
    if let MeshSpec::Annulus { radius, angle, .. } = &mut s.mesh {
        for seg in radius.segments.iter_mut() {
            seg.cells = radial;
        }
        for seg in angle.segments.iter_mut() {
            seg.cells = angular;
        }
    }
    let (_, model) = s.build(path).map_err(crate::run::RunError::from)?;
    let mut an = Analysis::new(model).map_err(|e| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e.to_string(),
    })?;
    let settings = SolverSettings::default();
    for &f in &s.load.factors {
        if !an.step(f, &settings).ok() {
            break;
        }
    }
    push_to_collapse(&mut an, prm, &mut |_, _| {});
    Ok((an.factor, an.history))
}

/// Runs the scene, the push to collapse, and the bisection of the collapse pressure.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let prm: Params = params(scene, path)?;
    let (a, b) = (prm.inner_radius, prm.outer_radius);
    let mat = scene.material[0];
    let k = mat.plastic.map_or(f64::NAN, |p| p.cohesion);
    let settings = SolverSettings::default();
    let mut out = Outcome::default();
    // The elastic limit: from the elastic solution at the first factor, the stress recovered at
    // the bore nodes (B evaluated at the element's node, not at its Gauss points, which sit
    // inside the wall where the stress is lower by O(h)), and min over planes of k_a / (a_a . s).
    let mut first = scene.clone();
    first.load.factors = vec![scene.load.factors[0]];
    let s = solve(&first, path, &settings)?;
    let law = mat
        .plastic
        .map(|p| p.law())
        .ok_or_else(|| BenchmarkError::Failed {
            scene: scene.id.clone(),
            message: "hill-cylinder needs a plastic material".into(),
        })?;
    let lam_e = bore_stresses(&s.mesh, &s.analysis.u, &mat, a)
        .iter()
        .flat_map(|sig| {
            let g = &law.a * sig;
            (0..g.len())
                .filter(|&i| g[i] > 0.0)
                .map(|i| law.k[i] / g[i])
                .collect::<Vec<_>>()
        })
        .fold(f64::INFINITY, f64::min)
        * scene.load.factors[0];
    out.quantity("elastic_limit_pressure", lam_e * k, "Pa");

    let (mesh, model) = scene.build(path).map_err(crate::run::RunError::from)?;
    let mut an = Analysis::new(model).map_err(|e| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e.to_string(),
    })?;
    let mut curve = Table::new(
        "pressure_curve",
        &["p_over_k", "plastic_radius_over_a", "u_b_m", "pivots"],
    );
    let ub_node = (0..mesh.nodes.len())
        .min_by(|&i, &j| {
            let d = |n: usize| (mesh.nodes[n][0] - b).hypot(mesh.nodes[n][1]);
            d(i).total_cmp(&d(j))
        })
        .unwrap();
    for &f in &scene.load.factors {
        let rec = an.step(f, &settings);
        if !rec.ok() {
            return Err(BenchmarkError::Failed {
                scene: scene.id.clone(),
                message: format!("the scheduled pressure {f} k must solve: {:?}", rec.status),
            });
        }
        let rho = plastic_radius(&an);
        curve.push(&[f, rho / a, an.u[2 * ub_node], rec.pivots as f64]);
        if let Some(i) = prm.radius_checks.iter().position(|&c| c == f) {
            let name = ["125", "150", "175"].get(i).copied().unwrap_or("x");
            out.quantity(&format!("plastic_radius_{name}"), rho, "m");
            if name == "150" {
                out.quantity("outer_displacement_150", an.u[2 * ub_node], "m");
            }
        }
    }
    // Push on until a step has no solution, then bisect the bracket.
    let (step, failure_status) = push_to_collapse(&mut an, &prm, &mut |an, pivots| {
        curve.push(&[
            an.factor,
            plastic_radius(an) / a,
            an.u[2 * ub_node],
            pivots as f64,
        ]);
    });
    out.quantity("collapse_pressure", an.factor * k, "Pa");
    out.notes.push(format!(
        "Collapse: the last solved pressure is {:.6} k; the step {:.1e} k beyond it ends as {} \
         (for associated flow Lemke's ray proves that no solution exists). Hill: 2 ln 2 = {:.6} k.",
        an.factor,
        step * 2.0,
        failure_status.map_or("no failure".to_string(), |st| format!("{st:?}")),
        2.0 * (b / a).ln()
    ));
    let max_piv = an.history.iter().map(|r| r.pivots).max().unwrap_or(0);
    let max_active = an.history.iter().map(|r| r.active).max().unwrap_or(0);
    out.notes.push(format!(
        "Pivots per increment (all screening passes summed): at most {max_piv} with at most \
         {max_active} active conditions; the paper's bound L + l + 2 (sec. 4.2, L = yield \
         points, l = 0 contacts) is {}.",
        an.model.points.iter().filter(|p| p.law.is_some()).count() + 2
    ));
    out.main_run(
        "the scene's mesh, to the collapse (failed pushes dropped)",
        an.history.clone(),
    );

    // Convergence of the collapse pressure under refinement (coarser meshes than the scene's,
    // which is the finest level); its floor is the inscribed polygon's own loss.
    let exact_c = 2.0 * (b / a).ln();
    let (nr, nt) = match &scene.mesh {
        MeshSpec::Annulus { radius, angle, .. } => {
            (radius.segments[0].cells, angle.segments[0].cells)
        }
        _ => (8, 6),
    };
    let mut conv = Table::new(
        "collapse_convergence",
        &[
            "radial_cells",
            "h_over_wall",
            "collapse_over_k",
            "rel_error",
        ],
    );
    for (cr, ct) in [(nr / 4, nt / 4), (nr / 2, nt / 2)] {
        let (pc, hist) = collapse_on_mesh(scene, path, &prm, cr.max(1), ct.max(1))?;
        out.run(
            format!("{cr} x {ct} cells, to the collapse (failed pushes dropped)"),
            &hist,
        );
        conv.push(&[
            cr as f64,
            1.0 / cr as f64,
            pc,
            (pc - exact_c).abs() / exact_c,
        ]);
    }
    conv.push(&[
        nr as f64,
        1.0 / nr as f64,
        an.factor,
        (an.factor - exact_c).abs() / exact_c,
    ]);
    let hs: Vec<f64> = conv.rows.iter().map(|r| r[1]).collect();
    let es: Vec<f64> = conv.rows.iter().map(|r| r[3]).collect();
    let order = super::observed_order(&hs, &es);
    out.figures.push(FigureOut {
        name: "collapse_convergence".into(),
        caption: format!(
            "Relative error of the collapse pressure against element size (log-log); observed \
             order {order:.2}. The floor is the inscribed 64-gon's own loss (at most 0.12 %)."
        ),
        plot: Plot::Chart(Figure {
            title: "Hill cylinder: collapse pressure error under refinement".into(),
            x_label: "radial element size h / (b - a) (graded cells: mean size)".into(),
            y_label: "|p_c - 2 k ln 2| / (2 k ln 2)".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                label: format!("T6, 64-gon inscribed: observed order {order:.2}"),
                points: conv.series(1, 3, None),
                style: SeriesStyle::LineMarkers,
            }],
        }),
    });
    out.tables.push(conv);

    // Figures: the pressure-radius curve against Hill, and the plastic zone at the end.
    let hill: Vec<(f64, f64)> = (0..=40)
        .map(|i| {
            let rho = a + (b - a) * i as f64 / 40.0;
            (hill_pressure(a, b, rho), rho / a)
        })
        .collect();
    let chart = Figure {
        title: "Hill cylinder (Tresca, b/a = 2): plastic radius against pressure".into(),
        x_label: "internal pressure p / k".into(),
        y_label: "plastic radius rho / a".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series {
                label: "Hill (1950)".into(),
                points: hill,
                style: SeriesStyle::Line,
            },
            Series {
                label: "epcontact (outermost yielded Gauss point)".into(),
                points: curve
                    .series(0, 1, None)
                    .into_iter()
                    .filter(|p| p.1 > 0.0)
                    .collect(),
                style: SeriesStyle::Markers,
            },
        ],
    };
    out.figures.push(FigureOut {
        name: "plastic_radius".into(),
        caption: "Plastic radius against internal pressure; the FE radius is quantized by the \
                  Gauss-point spacing and must follow Hill's curve up to collapse at 2 ln 2 k."
            .into(),
        plot: Plot::Chart(chart),
    });
    let mut tri = Vec::new();
    let mut val = Vec::new();
    for (ei, e) in mesh.elements.iter().enumerate() {
        let lam: f64 = an
            .model
            .points
            .iter()
            .filter(|p| matches!(p.origin, Origin::Continuum { element, .. } if element == ei))
            .filter_map(|p| p.law.as_ref().map(|l| l.accumulated.sum()))
            .sum();
        // Corners only; T6 drawn by their corner triangles.
        tri.push([e.nodes[0], e.nodes[1], e.nodes[2]]);
        val.push(lam);
    }
    out.figures.push(FigureOut {
        name: "plastic_zone".into(),
        caption: "Accumulated plastic multipliers per element at the last solved pressure (grey: elastic)."
            .into(),
        plot: Plot::Mesh(vec![MeshPlot {
            title: format!("plastic zone at p = {:.4} k", an.factor),
            nodes: mesh.nodes.clone(),
            triangles: tri,
            value: val,
            value_label: "sum of plastic multipliers".into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            log_scale: false,
        }]),
    });
    out.tables.push(curve);
    Ok(out)
}
