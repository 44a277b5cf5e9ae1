//! `lame-cylinder`: a thick elastic cylinder under internal pressure p (quarter model, plane
//! strain). Lame: sr = A - B/r^2, st = A + B/r^2, A = p a^2/(b^2 - a^2), B = A b^2, and
//! u_r = (1 + nu)/E [(1 - 2 nu) A r + B / r]. The refinement series measures the observed order of
//! the L2 displacement error: T3 about 2, T6 with mid-side nodes on the arcs about 3,
//! straight-sided T6 capped near 2 by the boundary approximation.

use super::{observed_order, params, solve_all, BenchmarkError, FigureOut, Outcome, Plot, Table};
use crate::element::{evaluate, ElementKind};
use crate::mesh::generate::{Axis, Pattern};
use crate::mesh::Mesh;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::{MeshSpec, Scene};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Internal pressure (Pa).
    pressure: f64,
    /// Radial cell counts of the refinement series (angular cells = 2 x radial).
    levels: Vec<usize>,
}

/// The exact solution.
#[derive(Debug, Clone, Copy)]
pub struct Lame {
    /// Inner radius (m).
    pub a: f64,
    /// Outer radius (m).
    pub b: f64,
    /// Pressure (Pa).
    pub p: f64,
    /// Young's modulus (Pa).
    pub e: f64,
    /// Poisson's ratio.
    pub nu: f64,
}

impl Lame {
    /// Radial displacement u_r(r).
    pub fn u_r(&self, r: f64) -> f64 {
        let aa = self.p * self.a * self.a / (self.b * self.b - self.a * self.a);
        let bb = aa * self.b * self.b;
        (1.0 + self.nu) / self.e * ((1.0 - 2.0 * self.nu) * aa * r + bb / r)
    }

    /// Cartesian displacement at x.
    pub fn u(&self, x: [f64; 2]) -> [f64; 2] {
        let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let ur = self.u_r(r);
        [ur * x[0] / r, ur * x[1] / r]
    }
}

/// Relative L2 displacement error ||u_h - u|| / ||u|| with the degree-5 rule on every element.
pub fn l2_error(mesh: &Mesh, u: &[f64], exact: &dyn Fn([f64; 2]) -> [f64; 2]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for e in &mesh.elements {
        let coords = mesh.coords(e);
        for &(xi, eta, w) in ElementKind::error_rule() {
            let (gp, det) = evaluate(e.kind, &coords, xi, eta).expect("mesh checked");
            let mut uh = [0.0; 2];
            for (k, &n) in e.nodes.iter().enumerate() {
                uh[0] += gp.n[k] * u[2 * n];
                uh[1] += gp.n[k] * u[2 * n + 1];
            }
            let ue = exact(gp.position);
            num += w * det * ((uh[0] - ue[0]).powi(2) + (uh[1] - ue[1]).powi(2));
            den += w * det * (ue[0].powi(2) + ue[1].powi(2));
        }
    }
    (num / den).sqrt()
}

fn with_mesh(scene: &Scene, cells: usize, pattern: Pattern) -> Scene {
    let mut s = scene.clone();
    if let MeshSpec::Annulus { radius, angle, .. } = &scene.mesh {
        let end = |a: &Axis| a.segments.last().map_or(a.from, |s| s.to);
        s.mesh = MeshSpec::Annulus {
            radius: Axis::uniform(radius.from, end(radius), cells),
            angle: Axis::uniform(angle.from, end(angle), 2 * cells),
            pattern,
        };
    }
    s
}

/// Runs the scene and its refinement series.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let prm: Params = params(scene, path)?;
    let MeshSpec::Annulus { radius, .. } = &scene.mesh else {
        return Err(BenchmarkError::Failed {
            scene: scene.id.clone(),
            message: "lame-cylinder needs an annulus mesh".into(),
        });
    };
    let mat = scene.material[0];
    let exact = Lame {
        a: radius.from,
        b: radius.segments.last().map_or(radius.from, |s| s.to),
        p: prm.pressure,
        e: mat.young,
        nu: mat.poisson,
    };
    let mut out = Outcome::default();
    let s = solve_all(scene, path)?;
    let node_at = |mesh: &Mesh, x: [f64; 2]| {
        (0..mesh.nodes.len())
            .min_by(|&i, &j| {
                let d = |k: usize| (mesh.nodes[k][0] - x[0]).hypot(mesh.nodes[k][1] - x[1]);
                d(i).total_cmp(&d(j))
            })
            .unwrap()
    };
    let ni = node_at(&s.mesh, [exact.a, 0.0]);
    let no = node_at(&s.mesh, [exact.b, 0.0]);
    out.quantity("u_inner", s.analysis.u[2 * ni], "m");
    out.quantity("u_outer", s.analysis.u[2 * no], "m");
    out.quantity(
        "l2_error",
        l2_error(&s.mesh, &s.analysis.u, &|x| exact.u(x)),
        "1",
    );
    out.main_run("the scene's mesh", s.analysis.history.clone());

    let mut table = Table::new("convergence", &["pattern", "h_over_a", "dofs", "l2_error"]);
    let mut chart = Figure {
        title: "Lame cylinder: L2 displacement error under refinement".into(),
        x_label: "element size h / (b - a)".into(),
        y_label: "relative L2 error of u".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let series = [
        ("t3-order", Pattern::Diagonal, "T3"),
        (
            "t6-order",
            Pattern::Quadratic,
            "T6, mid-side nodes on the arcs",
        ),
        (
            "t6-straight-order",
            Pattern::QuadraticStraight,
            "T6, straight sides",
        ),
    ];
    for (code, (name, pattern, label)) in series.iter().enumerate() {
        let (mut hs, mut es) = (Vec::new(), Vec::new());
        for &n in &prm.levels {
            let sc = with_mesh(scene, n, *pattern);
            let r = solve_all(&sc, path)?;
            let h = 1.0 / n as f64;
            let e = l2_error(&r.mesh, &r.analysis.u, &|x| exact.u(x));
            out.run(format!("{label}, {n} cells per side"), &r.analysis.history);
            table.push(&[code as f64, h, r.analysis.stiffness.map.nfree as f64, e]);
            hs.push(h);
            es.push(e);
        }
        let order = observed_order(&hs, &es);
        out.quantity(&format!("observed_{}", name.replace('-', "_")), order, "1");
        chart.series.push(Series {
            label: format!("{label}: observed order {order:.2}"),
            points: table.series(1, 3, Some((0, code as f64))),
            style: SeriesStyle::LineMarkers,
        });
    }
    out.notes.push(
        "Pattern codes in convergence.csv: 0 = T3, 1 = T6 with mid-side nodes on the arcs, \
         2 = straight-sided T6. The straight-sided T6 lose an order to the polygonal boundary."
            .into(),
    );
    out.tables.push(table);
    out.figures.push(FigureOut {
        name: "convergence".into(),
        caption: "L2 displacement error against element size (log-log) for the three element \
                  types; the legend gives the least-squares observed order."
            .into(),
        plot: Plot::Chart(chart),
    });
    Ok(out)
}
