//! Sweep 8: units. The same scene in SI (m, N, Pa) and in mm-N-MPa (lengths x 1e3, stresses x
//! 1e-6, forces per unit thickness x 1e-3, penalty stiffness x 1e-9) must give the same
//! dimensionless results to 1e-9: the Lame cylinder's u/a and L2 error, the Hill cylinder's
//! plastic radius / a, u_b / b at p = 1.3 k and the last solved p / k of a push to collapse, and
//! the contact patch's plate displacement / H and sigma_yy / p. Every tolerance in the core must
//! be relative for this to hold.

use super::{reference_scene, rel_diff, Sweep};
use crate::benchmark::lame::{l2_error, Lame};
use crate::benchmark::Table;
use crate::mesh::generate::Axis;
use crate::mesh::Mesh;
use crate::point::Origin;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::{MeshSpec, Scene};
use crate::stepping::{Analysis, SolverSettings};
use std::path::Path;

/// Required agreement of the dimensionless results.
pub const UNITS_TOL: f64 = 1e-9;

fn scale_axis(a: &Axis, l: f64) -> Axis {
    let mut a = a.clone();
    a.from *= l;
    for s in &mut a.segments {
        s.to *= l;
    }
    a
}

/// The scene with lengths scaled by `l` and stresses by `s` (forces per unit thickness by s l,
/// penalty stiffnesses (Pa/m) by s / l). Gmsh meshes are left as they are (not supported).
pub fn scale_scene(scene: &Scene, l: f64, s: f64) -> Scene {
    let mut sc = scene.clone();
    match &mut sc.mesh {
        MeshSpec::Rectangle { x, y, .. } => {
            *x = scale_axis(x, l);
            *y = scale_axis(y, l);
        }
        MeshSpec::Annulus { radius, .. } => *radius = scale_axis(radius, l),
        MeshSpec::Gmsh { .. } => {}
    }
    for m in &mut sc.material {
        m.young *= s;
        if let Some(p) = m.plastic.as_mut() {
            p.cohesion *= s;
            p.hardening *= s;
        }
    }
    for sp in &mut sc.support {
        sp.x = sp.x.map(|v| v * l);
        sp.y = sp.y.map(|v| v * l);
    }
    for t in &mut sc.traction {
        t.value = t.value.map(|v| [v[0] * s, v[1] * s]);
        t.pressure = t.pressure.map(|v| v * s);
    }
    for f in &mut sc.nodal_force {
        f.value = [f.value[0] * s * l, f.value[1] * s * l];
    }
    for b in &mut sc.rigid_body {
        b.x = b.x.map(|v| v * l);
        b.y = b.y.map(|v| v * l);
        b.force = [b.force[0] * s * l, b.force[1] * s * l];
    }
    for c in &mut sc.contact {
        c.point = [c.point[0] * l, c.point[1] * l];
        c.normal_stiffness *= s / l;
        c.tangential_stiffness = c.tangential_stiffness.map(|v| v * s / l);
        c.max_clearance = c.max_clearance.map(|v| v * l);
    }
    sc
}

fn node_at(mesh: &Mesh, x: [f64; 2]) -> usize {
    (0..mesh.nodes.len())
        .min_by(|&i, &j| {
            let d = |k: usize| (mesh.nodes[k][0] - x[0]).hypot(mesh.nodes[k][1] - x[1]);
            d(i).total_cmp(&d(j))
        })
        .unwrap_or(0)
}

fn fail(scene: &Scene, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", scene.id)
}

/// Lame: (u_inner / a, u_outer / b, L2 error).
pub fn lame_quantities(scene: &Scene, path: &Path) -> Result<Vec<f64>, String> {
    let MeshSpec::Annulus { radius, .. } = &scene.mesh else {
        return Err(fail(scene, "needs an annulus"));
    };
    let a = radius.from;
    let b = radius.segments.last().map_or(a, |s| s.to);
    let p = scene
        .traction
        .first()
        .and_then(|t| t.pressure)
        .unwrap_or(0.0);
    let mat = scene.material[0];
    let s = crate::benchmark::solve_all(scene, path).map_err(|e| fail(scene, e))?;
    let exact = Lame {
        a,
        b,
        p,
        e: mat.young,
        nu: mat.poisson,
    };
    let u = &s.analysis.u;
    Ok(vec![
        u[2 * node_at(&s.mesh, [a, 0.0])] / a,
        u[2 * node_at(&s.mesh, [b, 0.0])] / b,
        l2_error(&s.mesh, u, &|x| exact.u(x)),
    ])
}

/// The largest radius of a yielded integration point (the hill-cylinder benchmark's measure).
pub use crate::benchmark::hill::plastic_radius;

/// Hill: the schedule up to p = 1.3 k, then a push by 0.004 k per step until a step has no
/// solution (at most to 1.4 k). Returns (rho / a at 1.3, u_b / b at 1.3, last solved p / k,
/// total pivots).
pub fn hill_quantities(scene: &Scene, path: &Path) -> Result<Vec<f64>, String> {
    hill_quantities_mapped(scene, path, &|x| x)
}

/// [`hill_quantities`] on the scene's mesh with its nodes moved by `map`
/// ([`Scene::build_mapped`]).
pub fn hill_quantities_mapped(
    scene: &Scene,
    path: &Path,
    map: &dyn Fn([f64; 2]) -> [f64; 2],
) -> Result<Vec<f64>, String> {
    let MeshSpec::Annulus { radius, .. } = &scene.mesh else {
        return Err(fail(scene, "needs an annulus"));
    };
    let a = radius.from;
    let b = radius.segments.last().map_or(a, |s| s.to);
    let (mesh, model) = scene.build_mapped(path, map).map_err(|e| fail(scene, e))?;
    let ub = node_at(&mesh, [b, 0.0]);
    let mut an = Analysis::new(model).map_err(|e| fail(scene, e))?;
    let st = SolverSettings::default();
    for &f in scene.load.factors.iter().filter(|&&f| f <= 1.3) {
        let r = an.step(f, &st);
        if !r.ok() {
            return Err(fail(scene, format!("p = {f} k: {:?}", r.status)));
        }
    }
    let (rho, u_b) = (plastic_radius(&an) / a, an.u[2 * ub] / b);
    while an.factor < 1.4 {
        if !an.step(an.factor + 0.004, &st).ok() {
            break;
        }
    }
    let piv: usize = an.history.iter().map(|r| r.pivots).sum();
    Ok(vec![rho, u_b, an.factor, piv as f64])
}

/// Contact patch: (plate displacement / H, mean sigma_yy / p).
pub fn patch_quantities(scene: &Scene, path: &Path) -> Result<Vec<f64>, String> {
    let s = crate::benchmark::solve_all(scene, path).map_err(|e| fail(scene, e))?;
    let nn = s.mesh.nodes.len();
    let ys = s.mesh.nodes.iter().map(|x| x[1]);
    let h = ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min);
    let xs = s.mesh.nodes.iter().map(|x| x[0]);
    let w = xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min);
    let p = -scene.rigid_body.first().map_or(0.0, |b| b.force[1]) / w;
    let pts: Vec<_> = s
        .analysis
        .model
        .points
        .iter()
        .filter(|p| matches!(p.origin, Origin::Continuum { .. }))
        .collect();
    let syy = pts.iter().map(|p| p.stress[1]).sum::<f64>() / pts.len() as f64;
    Ok(vec![s.analysis.u[2 * nn + 1] / h, syy / p])
}

/// (scene id, quantity names, SI values, mm-N-MPa values).
pub type Comparison = (String, Vec<&'static str>, Vec<f64>, Vec<f64>);

/// Runs the three scenes in both unit systems.
pub fn compare(quick: bool) -> Result<Vec<Comparison>, String> {
    let mut out = Vec::new();
    let (lame, lp) = reference_scene("lame-cylinder")?;
    let (hill, hp) = reference_scene("hill-cylinder")?;
    let (patch, pp) = reference_scene("patch-block-contact")?;
    let lame = if quick {
        crate::stress::incompressible::lame_mesh(
            &lame,
            4,
            crate::mesh::generate::Pattern::Quadratic,
        )
    } else {
        lame
    };
    let mm = |s: &Scene| scale_scene(s, 1e3, 1e-6);
    out.push((
        "lame-cylinder".to_string(),
        vec!["u_inner_over_a", "u_outer_over_b", "l2_error"],
        lame_quantities(&lame, &lp)?,
        lame_quantities(&mm(&lame), &lp)?,
    ));
    if !quick {
        out.push((
            "hill-cylinder".to_string(),
            vec![
                "plastic_radius_over_a_at_1.3k",
                "u_b_over_b_at_1.3k",
                "last_solved_p_over_k",
                "total_pivots",
            ],
            hill_quantities(&hill, &hp)?,
            hill_quantities(&mm(&hill), &hp)?,
        ));
    }
    out.push((
        "patch-block-contact".to_string(),
        vec!["plate_displacement_over_h", "sigma_yy_over_p"],
        patch_quantities(&patch, &pp)?,
        patch_quantities(&mm(&patch), &pp)?,
    ));
    Ok(out)
}

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let cmp = compare(quick)?;
    let mut table = Table::new(
        "units",
        &["scene", "quantity", "si", "mm_n_mpa", "rel_difference"],
    );
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    let mut worst = 0.0f64;
    let mut k = 0;
    let mut pivots = Vec::new();
    for (si, (id, names, a, b)) in cmp.iter().enumerate() {
        for (qi, name) in names.iter().enumerate() {
            // The L2 error is already a fraction of |u|: compare it absolutely (its own relative
            // difference is rounding of u amplified by 1 / error). Pivot counts are no result.
            let d = match *name {
                "l2_error" => (a[qi] - b[qi]).abs(),
                _ => rel_diff(a[qi], b[qi]),
            };
            if *name == "total_pivots" {
                pivots.push(format!("{id}: {} vs {}", a[qi], b[qi]));
            } else {
                worst = worst.max(d);
            }
            table.push(&[si as f64, qi as f64, a[qi], b[qi], d]);
            k += 1;
            pts.push((k as f64, d.max(1e-17)));
            lines.push(format!(
                "{id} {name}: {:.10e} vs {:.10e} ({d:.1e})",
                a[qi], b[qi]
            ));
        }
    }
    let figure = Figure {
        title: "Units: SI against mm-N-MPa, relative difference of dimensionless results".into(),
        x_label: "quantity index (see units.csv / README)".into(),
        y_label: "relative difference (0 plotted as 1e-17)".into(),
        log_x: false,
        log_y: true,
        series: vec![
            Series {
                label: "SI vs mm-N-MPa".into(),
                points: pts.clone(),
                style: SeriesStyle::Markers,
            },
            Series {
                label: format!("tolerance {UNITS_TOL:.0e}"),
                points: vec![(1.0, UNITS_TOL), (k as f64, UNITS_TOL)],
                style: SeriesStyle::Dashed,
            },
        ],
    };
    let held = worst <= UNITS_TOL;
    let finding = format!(
        "Worst relative difference {worst:.1e} (must hold: <= {UNITS_TOL:.0e}; the L2 error, \
         a fraction of |u|, compared absolutely). Lemke's path is not exactly scale invariant: \
         total pivots {} (same results; decimal scaling is inexact in binary, so rounding-level \
         ties can break differently). Scene codes: {}; quantities in order: {}.",
        if pivots.is_empty() {
            "not compared".to_string()
        } else {
            pivots.join(", ")
        },
        cmp.iter()
            .enumerate()
            .map(|(i, c)| format!("{i} = {}", c.0))
            .collect::<Vec<_>>()
            .join(", "),
        lines.join("; ")
    );
    Ok(Sweep {
        name: "units".into(),
        table,
        figure,
        finding,
        held,
    })
}
