//! `hertz-tubes`: the paper's example 1, two identical thick tubes (E = 9.8e8 Pa, nu = 0.3,
//! R = 0.16 m, r = 0.10 m) pressed together by P per unit length. Two identical cylinders give
//! the same contact half-width as one of them on a rigid frictionless plane (R*/E* unchanged,
//! Johnson 1985, sec. 4.3), and the tube is symmetric about its vertical diameter: the model is
//! the right half of one tube (annulus from -90 to +90 deg, u_x = 0 on both radial edges), loaded
//! by P/2 as a uniform vertical traction on its top radial edge, in penalty contact at the bottom
//! with the rigid plane y = -R.
//!
//! Hertz (plane strain): b = sqrt(4 P R (1 - nu^2) / (pi E)), p(x) = p0 sqrt(1 - x^2/b^2),
//! p0 = 2 P / (pi b).
//!
//! Recovery from the nodal contact forces F_i at x_i (half model, the axis node carries half a
//! tributary length):
//! - half-width: b^2 = 4 sum F_i x_i^2 / sum F_i (the second moment of an elliptical pressure is
//!   b^2/4; the sum is a quadrature of it with O(h^2) error);
//! - peak pressure: p0 = F_0 / L_0, the force of the node on the axis over its tributary length
//!   (a one-node average of p over [0, L_0], error O((L_0/b)^2) plus the FE error); it does not use
//!   the estimated b, so it is an independent check of the pressure level;
//! - total contact force: 2 sum F_i equals the applied P (equilibrium, round-off only).
//!
//! Exact (Signorini) contact adds nothing to K, so under force control the tube's vertical rigid
//! mode is unrestrained. The exact run removes it without changing the problem: the contact node
//! on the axis starts at zero clearance and is in contact at every load, so its Signorini
//! condition is gap = 0; it is replaced by the support u_y = 0, whose reaction is its contact
//! force, and the run checks that this reaction is compressive. Then every Signorini condition
//! holds and the state is the (unique) exact solution under the same force control and load.
//!
use super::{observed_order, params, BenchmarkError, FigureOut, Outcome, Plot, Table};
use crate::mesh::Mesh;
use crate::point::Origin;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::run::RunError;
use crate::scene::Scene;
use crate::stepping::{Analysis, SolverSettings, StepRecord};
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Outer radius R (m).
    outer_radius: f64,
    /// The full load P (N/m) at load factor 1 (the half model carries P/2).
    load_per_factor: f64,
    /// Scale factors of the mesh's cell counts for the refinement series.
    refinement: Vec<f64>,
    /// Penalty stiffnesses E_n (Pa/m) of the penalty-to-exact study.
    penalty_study: Vec<f64>,
}

/// Hertz half-width for a tube of radius `r` on a rigid plane (or two identical tubes).
pub fn hertz_half_width(p: f64, r: f64, e: f64, nu: f64) -> f64 {
    (4.0 * p * r * (1.0 - nu * nu) / (PI * e)).sqrt()
}

/// One contact node of a solution: horizontal position, tributary length and compressive force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub(crate) x: f64,
    pub(crate) length: f64,
    pub(crate) force: f64,
}

/// What the recovery gives for one solution.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Recovered {
    /// Second-moment half-width estimate (m).
    pub(crate) b: f64,
    /// Peak pressure F_0 / L_0 (Pa).
    pub(crate) p0: f64,
    /// 2 sum F_i (N/m), the full-model contact force.
    pub(crate) total: f64,
    /// Position of the outermost node with a compressive force (m).
    pub(crate) last: f64,
    /// 2 sum F_i before the equilibrium correction (N/m).
    uncorrected: f64,
}

pub(crate) fn recover(nodes: &[Node]) -> Recovered {
    let f: f64 = nodes.iter().map(|n| n.force).sum();
    let m2: f64 = nodes.iter().map(|n| n.force * n.x * n.x).sum();
    let fmax = nodes.iter().map(|n| n.force).fold(0.0, f64::max);
    let axis = nodes
        .iter()
        .min_by(|a, b| a.x.abs().total_cmp(&b.x.abs()))
        .copied()
        .unwrap_or(Node {
            x: 0.0,
            length: 1.0,
            force: f64::NAN,
        });
    let last = nodes
        .iter()
        .filter(|n| n.force > 1e-9 * fmax)
        .map(|n| n.x.abs())
        .fold(0.0, f64::max);
    Recovered {
        b: (4.0 * m2 / f).sqrt(),
        p0: axis.force / axis.length,
        total: 2.0 * f,
        last,
        uncorrected: f64::NAN,
    }
}

/// Contact nodes of a penalty model (compressive force = -P_n, L = D_nn / E_n).
pub(crate) fn penalty_nodes(an: &Analysis, en: f64) -> Vec<Node> {
    let mut v: Vec<Node> = an
        .model
        .points
        .iter()
        .filter(|p| matches!(p.origin, Origin::Contact { .. }))
        .map(|p| Node {
            x: p.position[0],
            length: p.d[(1, 1)] / en,
            force: -p.stress[1],
        })
        .collect();
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

/// Contact nodes of an exact model.
fn exact_nodes(an: &Analysis) -> Vec<Node> {
    let mut v: Vec<Node> = an
        .model
        .exact
        .iter()
        .map(|c| Node {
            x: c.element.position[0],
            length: c.element.length,
            force: c.force,
        })
        .collect();
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

fn failed(scene: &Scene, message: String) -> BenchmarkError {
    BenchmarkError::Failed {
        scene: scene.id.clone(),
        message,
    }
}

/// One equilibrium-correction increment at the same load factor: q = F_ext - F_int is then the
/// residual of the last increment only, and the LCP re-solves the contact state for it. It acts as
/// one step of iterative refinement of the sparse Cholesky solve, whose backward error on this
/// strongly graded mesh leaves a force imbalance of ~1e-7 N (3e-10 of P/2); the core has no
/// refinement of its own. A correction that does not certify is dropped (state unchanged).
///
/// The certificate scales each condition's value by the increment's own terms (|d|, |C| |du|),
/// which for a correction are round-off sized, so its relative feasibility tolerance is loosened
/// to 1e-5 for this increment only: that is 1e-5 of a ~1e-7 N residual, far below any physical
/// force of the problem. The local check (each condition against its own terms) is off for it:
/// those terms are round-off of the corrected state (measured 1e-22 m against 1e-15 m).
fn correct(an: &mut Analysis, f: f64, settings: &SolverSettings) {
    let loose = SolverSettings {
        feasibility_tolerance: 1e-5,
        local_feasibility_tolerance: f64::INFINITY,
        ..settings.clone()
    };
    let r = an.step(f, &loose);
    if !r.ok() {
        an.history.pop();
    }
}

/// Spacing of the contact nodes at the contact point (m).
pub(crate) fn contact_spacing(nodes: &[Node]) -> f64 {
    nodes
        .windows(2)
        .map(|w| (w[1].x - w[0].x).abs())
        .fold(f64::INFINITY, f64::min)
}

/// Runs the scene's load schedule with penalty contact; returns the recovered values per factor,
/// the contact nodes per factor, the history and the mesh.
#[allow(clippy::type_complexity)]
fn penalty_run(
    scene: &Scene,
    path: &Path,
) -> Result<(Vec<Recovered>, Vec<Vec<Node>>, Vec<StepRecord>, Mesh, f64), BenchmarkError> {
    let en = scene
        .contact
        .first()
        .map(|c| c.normal_stiffness)
        .ok_or_else(|| failed(scene, "hertz-tubes needs a [[contact]]".into()))?;
    let (mesh, model) = scene.build(path).map_err(RunError::from)?;
    let load_y: f64 = (0..mesh.nodes.len()).map(|n| model.load[2 * n + 1]).sum();
    let mut an = Analysis::new(model).map_err(|e| failed(scene, e.to_string()))?;
    let settings = SolverSettings::default();
    let (mut rec, mut all) = (Vec::new(), Vec::new());
    for &f in &scene.load.factors {
        let r = an.step(f, &settings);
        if !r.ok() {
            return Err(failed(
                scene,
                format!("penalty run: load factor {f} ended as {:?}", r.status),
            ));
        }
        let uncorrected = recover(&penalty_nodes(&an, en)).total;
        correct(&mut an, f, &settings);
        let nodes = penalty_nodes(&an, en);
        let mut rc = recover(&nodes);
        rc.uncorrected = uncorrected;
        rec.push(rc);
        all.push(nodes);
    }
    Ok((rec, all, an.history.clone(), mesh, -load_y))
}

/// The exact-contact run ([`exact_run`]).
pub(crate) struct ExactRun {
    /// Per load factor, the contact nodes (the axis node first) and the axis node's reaction.
    pub loads: Vec<(Vec<Node>, f64)>,
    /// Its increments' records.
    pub history: Vec<StepRecord>,
}

/// The exact-contact (Signorini) solution at every scheduled load factor. The contact node on
/// the axis (x = 0) is in contact at every load with a compressive force, so there the Signorini
/// condition is gap = 0 (it starts at zero clearance): its exact contact is replaced by the
/// support u_y = 0, which removes the rigid mode, and its force is the support's reaction. The
/// run checks afterwards that this reaction is compressive (lambda >= 0): then the state satisfies
/// every Signorini condition, and it is the unique solution.
pub(crate) fn exact_run(scene: &Scene, path: &Path) -> Result<ExactRun, BenchmarkError> {
    let mut sc = scene.clone();
    for c in &mut sc.contact {
        c.exact = true;
    }
    let (_, mut model) = sc.build(path).map_err(RunError::from)?;
    let k = model
        .exact
        .iter()
        .position(|c| c.element.position[0].abs() < 1e-12 && c.element.clearance.abs() < 1e-15)
        .ok_or_else(|| failed(scene, "exact run: no contact node on the axis".into()))?;
    let axis = model.exact.remove(k);
    let dof = axis.element.dofs.1;
    model.prescribed.push((dof, 0.0));
    let mut an = Analysis::new(model).map_err(|e| failed(scene, e.to_string()))?;
    let settings = SolverSettings::default();
    let mut res = Vec::new();
    for &f in &scene.load.factors {
        let r = an.step(f, &settings);
        if !r.ok() {
            return Err(failed(
                scene,
                format!("exact run: load factor {f} ended as {:?}", r.status),
            ));
        }
        correct(&mut an, f, &settings);
        let reaction = an.reactions()[dof];
        let mut nodes = vec![Node {
            x: axis.element.position[0],
            length: axis.element.length,
            force: reaction,
        }];
        nodes.extend(exact_nodes(&an));
        if reaction < 0.0 {
            return Err(failed(
                scene,
                format!("exact run: the axis node pulls ({reaction:e} N/m): not in contact"),
            ));
        }
        res.push((nodes, reaction));
    }
    Ok(ExactRun {
        loads: res,
        history: an.history,
    })
}

/// Runs the benchmark: the main penalty run at both loads, the refinement series, the penalty
/// study and the exact-contact runs.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let prm: Params = params(scene, path)?;
    let mat = scene.material[0];
    let (e, nu, r) = (mat.young, mat.poisson, prm.outer_radius);
    let mut out = Outcome::default();
    let loads: Vec<f64> = scene
        .load
        .factors
        .iter()
        .map(|f| f * prm.load_per_factor)
        .collect();
    let hertz: Vec<f64> = loads
        .iter()
        .map(|&p| hertz_half_width(p, r, e, nu))
        .collect();
    let name = |p: f64| format!("P{}", p.round() as i64);

    // Main run.
    let (rec, nodes, history, mesh, half_load) = penalty_run(scene, path)?;
    let h = contact_spacing(&nodes[0]);
    for (k, (&p, rc)) in loads.iter().zip(&rec).enumerate() {
        out.quantity(&format!("half_width_{}", name(p)), rc.b, "m");
        out.quantity(&format!("peak_pressure_{}", name(p)), rc.p0, "Pa");
        out.quantity(&format!("total_contact_force_{}", name(p)), rc.total, "N/m");
        let applied = 2.0 * half_load * scene.load.factors[k];
        out.notes.push(format!(
            "P = {p} N/m: b = {:.6e} m (Hertz {:.6e}, error {:+.3} %), outermost node in \
             contact at x = {:.4e} m (|x - b| = {:.2} h), p0 = F_0 / L_0 = {:.6e} Pa (Hertz \
             2P/(pi b) = {:.6e}, error {:+.3} %; the ellipse through the estimated b gives \
             2P/(pi b_FE) = {:.6e}), total contact force 2 sum F_i = {:.12e} N/m against the \
             applied {:.12e} (relative difference {:.1e}; {:.1e} before the equilibrium \
             correction increment).",
            rc.b,
            hertz[k],
            100.0 * (rc.b / hertz[k] - 1.0),
            rc.last,
            (rc.last - hertz[k]).abs() / h,
            rc.p0,
            2.0 * p / (PI * hertz[k]),
            100.0 * (rc.p0 / (2.0 * p / (PI * hertz[k])) - 1.0),
            2.0 * p / (PI * rc.b),
            rc.total,
            applied,
            (rc.total / applied - 1.0).abs(),
            (rc.uncorrected / applied - 1.0).abs()
        ));
    }
    out.main_run("penalty contact, the scene's mesh", history);
    out.notes.insert(
        0,
        format!(
            "Mesh: {} T3 elements, {} nodes, {} contact elements (nodes with clearance below \
             max_clearance); contact node spacing h = {:.3e} m at the contact point, b/h = {:.1} \
             at P = {} N/m and {:.1} at P = {} N/m. Penalty E_n = {:.1e} Pa/m.",
            mesh.elements.len(),
            mesh.nodes.len(),
            nodes[0].len(),
            h,
            hertz[0] / h,
            loads[0],
            hertz.last().copied().unwrap_or(f64::NAN) / h,
            loads.last().copied().unwrap_or(f64::NAN),
            scene.contact[0].normal_stiffness
        ),
    );

    // Table 1 side by side with the paper.
    let paper_hertz = [0.0434e-2, 0.061e-2];
    let paper_fe = [0.04e-2, 0.06e-2];
    let mut t1 = Table::new(
        "table1",
        &[
            "P_N_per_m",
            "b_hertz_exact_cm",
            "b_paper_hertz_cm",
            "b_paper_fe_cm",
            "b_paper_fe_error_pct",
            "b_epcontact_cm",
            "b_epcontact_error_pct",
            "p0_hertz_Pa",
            "p0_epcontact_Pa",
            "p0_epcontact_error_pct",
        ],
    );
    let mut rows = Vec::new();
    for (k, &p) in loads.iter().enumerate() {
        let p0h = 2.0 * p / (PI * hertz[k]);
        let cm = |b: f64| b * 100.0;
        let pct = |b: f64| 100.0 * (b / hertz[k] - 1.0);
        let (ph, pf) = (paper_hertz.get(k).copied(), paper_fe.get(k).copied());
        let ours = rec[k].b;
        if let (Some(ph), Some(pf)) = (ph, pf) {
            rows.push(format!(
                "P = {p} N/m: Hertz b = {:.5} cm (the paper's Hertz value {:.4} cm), the paper's FE \
                 {:.2} cm ({:+.1} %), ours {:.5} cm ({:+.3} %)",
                cm(hertz[k]),
                cm(ph),
                cm(pf),
                pct(pf),
                cm(ours),
                pct(ours)
            ));
        }
        t1.push(&[
            p,
            cm(hertz[k]),
            ph.map_or(f64::NAN, cm),
            pf.map_or(f64::NAN, cm),
            pf.map_or(f64::NAN, pct),
            cm(ours),
            pct(ours),
            p0h,
            rec[k].p0,
            100.0 * (rec[k].p0 / p0h - 1.0),
        ]);
    }
    out.tables.push(t1);
    out.notes.push(format!(
        "Table 1 of the paper against this run (`table1.csv`; the paper gives b to two or three \
         digits): {}.",
        rows.join("; ")
    ));

    // Fig. 5: contact pressure against x with the Hertz ellipse.
    let mut pt = Table::new(
        "pressure",
        &["P_N_per_m", "x_m", "tributary_m", "force_N_per_m", "p_Pa"],
    );
    let mut fig5 = Figure {
        title: "Hertz tubes: contact pressure (Fig. 5)".into(),
        x_label: "x (mm)".into(),
        y_label: "contact pressure p (MPa)".into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
    };
    for (k, &p) in loads.iter().enumerate() {
        for n in &nodes[k] {
            pt.push(&[p, n.x, n.length, n.force, n.force / n.length]);
        }
        let p0 = 2.0 * p / (PI * hertz[k]);
        let xmax = nodes[k].last().map_or(hertz[k], |n| n.x);
        fig5.series.push(Series {
            label: format!("Hertz, P = {p} N/m (b = {:.4} mm)", hertz[k] * 1e3),
            points: (0..=200)
                .map(|i| {
                    let x = xmax * i as f64 / 200.0;
                    let s = (1.0 - (x / hertz[k]).powi(2)).max(0.0).sqrt();
                    (x * 1e3, p0 * s * 1e-6)
                })
                .collect(),
            style: SeriesStyle::Line,
        });
        fig5.series.push(Series {
            label: format!("epcontact F_i / L_i, P = {p} N/m"),
            points: nodes[k]
                .iter()
                .map(|n| (n.x * 1e3, n.force / n.length * 1e-6))
                .collect(),
            style: SeriesStyle::Markers,
        });
    }
    out.tables.push(pt);
    out.figures.push(FigureOut {
        name: "pressure".into(),
        caption: "Contact pressure F_i / L_i at the contact nodes (half model, x >= 0) against \
                  the Hertz ellipse p0 sqrt(1 - x^2/b^2), at both loads (the paper's Fig. 5)."
            .into(),
        plot: Plot::Chart(fig5),
    });

    // Refinement series.
    let mut conv = Table::new(
        "convergence",
        &[
            "scale",
            "h_m",
            "b_P1_m",
            "b_P2_m",
            "error_P1",
            "error_P2",
            "dofs_free",
        ],
    );
    let (mut hs, mut e1, mut e2) = (Vec::new(), Vec::new(), Vec::new());
    for &s in &prm.refinement {
        let sc = super::refined(scene, s);
        let (rc, nd, hist, m, _) = penalty_run(&sc, path)?;
        out.run(format!("penalty contact, cells x {s}"), &hist);
        let hh = contact_spacing(&nd[0]);
        let err: Vec<f64> = rc
            .iter()
            .zip(&hertz)
            .map(|(x, hz)| (x.b / hz - 1.0).abs())
            .collect();
        conv.push(&[
            s,
            hh,
            rc[0].b,
            rc.get(1).map_or(f64::NAN, |x| x.b),
            err[0],
            err.get(1).copied().unwrap_or(f64::NAN),
            (2 * m.nodes.len()) as f64,
        ]);
        hs.push(hh);
        e1.push(err[0]);
        e2.push(err.get(1).copied().unwrap_or(f64::NAN));
    }
    let o1 = observed_order(&hs, &e1);
    let o2 = observed_order(&hs, &e2);
    out.quantity("observed_order_half_width_P980", o1, "1");
    out.quantity("observed_order_half_width_P1960", o2, "1");
    out.figures.push(FigureOut {
        name: "convergence".into(),
        caption: "Relative error of the second-moment half-width against the contact node \
                  spacing h (log-log), with the least-squares observed order."
            .into(),
        plot: Plot::Chart(Figure {
            title: "Hertz tubes: half-width error under mesh refinement".into(),
            x_label: "contact node spacing h (m)".into(),
            y_label: "|b_FE - b_Hertz| / b_Hertz".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series {
                    label: format!("P = {} N/m: observed order {o1:.2}", loads[0]),
                    points: conv.series(1, 4, None),
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: format!(
                        "P = {} N/m: observed order {o2:.2}",
                        loads.get(1).copied().unwrap_or(f64::NAN)
                    ),
                    points: conv.series(1, 5, None),
                    style: SeriesStyle::LineMarkers,
                },
            ],
        }),
    });
    out.tables.push(conv);

    // Exact contact at both loads.
    let mut exact = Vec::new();
    let exact_contact = exact_run(scene, path)?;
    out.run("exact (Signorini) contact", &exact_contact.history);
    for (k, (nd, reaction)) in exact_contact.loads.into_iter().enumerate() {
        let rc = recover(&nd);
        out.quantity(&format!("half_width_exact_{}", name(loads[k])), rc.b, "m");
        out.quantity(
            &format!("total_contact_force_exact_{}", name(loads[k])),
            rc.total,
            "N/m",
        );
        out.notes.push(format!(
            "Exact (Signorini) contact at P = {} N/m: b = {:.6e} m (Hertz error {:+.3} %), \
             p0 = F_0 / L_0 = {:.6e} Pa; the axis node, held by u_y = 0, carries the \
             compressive reaction {:.4e} N/m, so the Signorini conditions hold there too.",
            loads[k],
            rc.b,
            100.0 * (rc.b / hertz[k] - 1.0),
            rc.p0,
            reaction
        ));
        exact.push(rc);
    }

    // Penalty-to-exact study.
    let mut pen = Table::new(
        "penalty_study",
        &[
            "E_n_Pa_per_m",
            "E_n_b_over_Estar",
            "b_P1_m",
            "b_P2_m",
            "diff_to_exact_P1",
            "diff_to_exact_P2",
            "total_force_error_P1",
            "total_force_error_P2",
        ],
    );
    let estar = e / (1.0 - nu * nu);
    for &en in &prm.penalty_study {
        let mut sc = scene.clone();
        for c in &mut sc.contact {
            c.normal_stiffness = en;
        }
        let (rc, _, hist, _, _) = penalty_run(&sc, path)?;
        out.run(format!("penalty contact, E_n = {en:e} Pa/m"), &hist);
        pen.push(&[
            en,
            en * hertz[0] / estar,
            rc[0].b,
            rc.get(1).map_or(f64::NAN, |x| x.b),
            (rc[0].b / exact[0].b - 1.0).abs(),
            rc.get(1)
                .zip(exact.get(1))
                .map_or(f64::NAN, |(x, y)| (x.b / y.b - 1.0).abs()),
            (rc[0].total / loads[0] - 1.0).abs(),
            rc.get(1)
                .zip(loads.get(1))
                .map_or(f64::NAN, |(x, p)| (x.total / p - 1.0).abs()),
        ]);
    }
    let po = observed_order(
        &pen.rows.iter().map(|r| 1.0 / r[0]).collect::<Vec<_>>(),
        &pen.rows.iter().map(|r| r[4]).collect::<Vec<_>>(),
    );
    out.quantity("penalty_order_P980", po, "1");
    out.figures.push(FigureOut {
        name: "penalty_study".into(),
        caption: "Relative difference between the penalty half-width and the exact (Signorini) \
                  one on the same mesh, against the penalty stiffness E_n (log-log): the penalty \
                  result converges to the exact one as E_n grows."
            .into(),
        plot: Plot::Chart(Figure {
            title: "Hertz tubes: penalty contact converging to exact contact".into(),
            x_label: "penalty stiffness E_n (Pa/m)".into(),
            y_label: "|b_penalty - b_exact| / b_exact".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series {
                    label: format!("P = {} N/m (slope against 1/E_n: {po:.2})", loads[0]),
                    points: pen.series(0, 4, None),
                    style: SeriesStyle::LineMarkers,
                },
                Series {
                    label: format!("P = {} N/m", loads.get(1).copied().unwrap_or(f64::NAN)),
                    points: pen.series(0, 5, None),
                    style: SeriesStyle::LineMarkers,
                },
            ],
        }),
    });
    out.tables.push(pen);
    Ok(out)
}
