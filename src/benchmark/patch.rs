//! `patch-block`: an elastic block under uniform compression (bottom on rollers, left on
//! rollers, uniform pressure on top). Any mesh reproduces the uniform state exactly:
//! sy = -p, sx = txy = 0, top displacement -p (1 - nu^2) H / E (plane strain, sx = 0).

use super::{solve_all, BenchmarkError, Outcome, Table};
use crate::point::Origin;
use crate::scene::Scene;
use std::path::Path;

/// Runs the scene and computes `sigma_yy`, `max_stress_deviation` and `top_displacement`.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let s = solve_all(scene, path)?;
    let mat = scene.material[0];
    let p = -scene
        .traction
        .first()
        .and_then(|t| t.value)
        .map_or(0.0, |v| v[1]);
    let h = s.mesh.nodes.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    let mut out = Outcome::default();
    let (npts, mean_syy, dev) = uniform_stress(&s.analysis, p);
    let top = s.mesh.node_set("top").map_err(|e| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: e,
    })?;
    let uy: f64 = top.iter().map(|&n| s.analysis.u[2 * n + 1]).sum::<f64>() / top.len() as f64;
    out.quantity("sigma_yy", mean_syy, "Pa");
    out.quantity("max_stress_deviation", dev, "1");
    out.quantity("top_displacement", uy, "m");
    let exact_u = -p * (1.0 - mat.poisson.powi(2)) * h / mat.young;
    let mut t = Table::new("top_displacement", &["x_m", "uy_m", "uy_exact_m"]);
    let mut nodes: Vec<usize> = top.to_vec();
    nodes.sort_by(|a, b| s.mesh.nodes[*a][0].total_cmp(&s.mesh.nodes[*b][0]));
    for n in nodes {
        t.push(&[s.mesh.nodes[n][0], s.analysis.u[2 * n + 1], exact_u]);
    }
    out.tables.push(t);
    out.main_run("the scene's schedule", s.analysis.history.clone());
    out.notes.push(format!(
        "{} elements, {} integration points; every point carries the uniform stress to {:.1e} of p.",
        s.mesh.elements.len(),
        npts,
        dev
    ));
    Ok(out)
}

/// `patch-block-contact`: an elastic block (width W, height H) between frictionless rigid
/// plates. Bottom: penalty contacts against the fixed ground; top: penalty contacts against a
/// rigid plate (its x prescribed to 0, loaded by a downward force F); x = 0 on the left edge
/// (symmetry). Exact for any mesh: sy = -F/W, sx = txy = 0; every contact on the uniform edge
/// carries p L_i, i.e. the ratio 1/2 : 1 : ... : 1 : 1/2; the plate moves down by
/// 2 p / E_n (both penalty layers) + p (1 - nu^2) H / E.
///
/// The load / unload / reload cycle runs under displacement control of the plate (a plate
/// pulled up under force control has no equilibrium: nothing holds it). The plate displacement
/// per unit factor is the force-controlled press's, so factor 1 is the same state; the schedule
/// press (1) -> lift (-1, the plate above the block, every top contact open) -> partial return
/// (-0.5, still open) -> re-press (1) must give zero contact force while open and reproduce the
/// first press (the opening is a total quantity, [`crate::point`]). While lifted, the unloaded
/// block would float (no unique position); a pin at its bottom-left node, prescribed to the
/// pressed state's own displacement, holds it without carrying load when pressed.
pub fn run_contact(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let fail = |m: String| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: m,
    };
    let s = solve_all(scene, path)?;
    let mat = scene.material[0];
    let force = -scene.rigid_body.first().map_or(0.0, |b| b.force[1]);
    let xs: Vec<f64> = s.mesh.nodes.iter().map(|x| x[0]).collect();
    let ys: Vec<f64> = s.mesh.nodes.iter().map(|x| x[1]).collect();
    let width =
        xs.iter().copied().fold(f64::MIN, f64::max) - xs.iter().copied().fold(f64::MAX, f64::min);
    let height =
        ys.iter().copied().fold(f64::MIN, f64::max) - ys.iter().copied().fold(f64::MAX, f64::min);
    let p = force / width;
    let en = scene
        .contact
        .first()
        .map_or(f64::NAN, |c| c.normal_stiffness);
    let an = &s.analysis;
    let nn = s.mesh.nodes.len();
    let mut out = Outcome::default();
    let (npts, mean_syy, dev) = uniform_stress(an, p);
    let (bottom, top) = contact_forces(an, en);
    if bottom.is_empty() || top.is_empty() {
        return Err(fail(
            "patch-block-contact needs contacts at the bottom and the top".into(),
        ));
    }
    // Expected share of each node on a uniform edge: 1/2 at the two ends, 1 inside.
    let h = width / (bottom.len() - 1) as f64;
    let ratio_error = bottom
        .iter()
        .chain(&top)
        .map(|c| {
            let end = c.x.abs() < 1e-12 * width || (c.x - width).abs() < 1e-12 * width;
            let w = if end { 0.5 } else { 1.0 };
            (c.force / (p * h) - w).abs()
        })
        .fold(0.0, f64::max);
    let total_bottom: f64 = bottom.iter().map(|c| c.force).sum();
    let total_top: f64 = top.iter().map(|c| c.force).sum();
    let plate = an.u[2 * nn + 1];
    out.quantity("sigma_yy", mean_syy, "Pa");
    out.quantity("max_stress_deviation", dev, "1");
    out.quantity("contact_force_ratio_error", ratio_error, "1");
    out.quantity("total_contact_force", total_bottom, "N/m");
    out.quantity("total_contact_force_top", total_top, "N/m");
    out.quantity("plate_displacement", plate, "m");
    let mut t = Table::new(
        "contact_forces",
        &[
            "edge_0_bottom_1_top",
            "x_m",
            "force_N_per_m",
            "force_over_p_h",
        ],
    );
    for (k, side) in [&bottom, &top].into_iter().enumerate() {
        for c in side {
            t.push(&[k as f64, c.x, c.force, c.force / (p * h)]);
        }
    }
    out.tables.push(t);
    out.main_run("pressed between the plates", an.history.clone());
    out.notes.push(format!(
        "{} elements, {} integration points, {} + {} contact elements (uniform edge, h = {} m), \
         E_n = {:.1e} Pa/m. Every point carries the uniform stress to {:.1e} of p; the nodal \
         contact forces follow 1/2 : 1 : ... : 1 : 1/2 to {:.1e}; the plate moves {:.9e} m \
         (exact {:.9e} m).",
        s.mesh.elements.len(),
        npts,
        bottom.len(),
        top.len(),
        h,
        en,
        dev,
        ratio_error,
        plate,
        -2.0 * p / en - p * (1.0 - mat.poisson.powi(2)) * height / mat.young
    ));

    // The cycle under displacement control of the plate.
    let mut cyc = scene.clone();
    if let Some(b) = cyc.rigid_body.first_mut() {
        b.y = Some(plate);
        b.force = [0.0, 0.0];
    }
    let (cmesh, mut model) = cyc.build(path).map_err(crate::run::RunError::from)?;
    // An unloaded block with open contacts has no unique vertical position (it floats): the
    // bottom-left node gets the prescribed u_y of the uniform pressed state, -p / E_n per unit
    // factor. Pressed, that is the solution's own value and the pin carries nothing; lifted
    // (factor < 0), it holds the unloaded block above the ground by |factor| p / E_n.
    let corner = (0..cmesh.nodes.len())
        .min_by(|&a, &b| {
            let d = |n: usize| cmesh.nodes[n][0].hypot(cmesh.nodes[n][1]);
            d(a).total_cmp(&d(b))
        })
        .ok_or_else(|| fail("empty mesh".into()))?;
    model.prescribed.push((2 * corner + 1, -p / en));
    let mut ca = crate::stepping::Analysis::new(model).map_err(|e| fail(e.to_string()))?;
    let settings = crate::stepping::SolverSettings::default();
    let schedule = [1.0, -1.0, -0.5, 1.0];
    let mut states = Vec::new();
    let mut pins = Vec::new();
    let mut ct = Table::new(
        "cycle",
        &[
            "step",
            "plate_displacement_m",
            "total_top_force_N_per_m",
            "max_top_force_N_per_m",
            "min_top_opening_m",
            "total_bottom_force_N_per_m",
        ],
    );
    for (i, &f) in schedule.iter().enumerate() {
        let r = ca.step(f, &settings);
        if !r.ok() {
            return Err(fail(format!(
                "cycle step {} (factor {f}) ended as {:?} ({r:?})",
                i + 1,
                r.status
            )));
        }
        let (b, tp) = contact_forces(&ca, en);
        let bottom_total: f64 = b.iter().map(|c| c.force).sum();
        let opening = ca
            .model
            .points
            .iter()
            .filter(|pt| pt.dofs.len() == 4)
            .filter_map(|pt| {
                pt.law
                    .as_ref()
                    .map(|l| l.accumulated[l.accumulated.len() - 1])
            })
            .fold(f64::INFINITY, f64::min);
        ct.push(&[
            (i + 1) as f64,
            ca.u[2 * nn + 1],
            tp.iter().map(|c| c.force).sum(),
            tp.iter().map(|c| c.force.abs()).fold(0.0, f64::max),
            opening,
            bottom_total,
        ]);
        let stresses: Vec<f64> = ca
            .model
            .points
            .iter()
            .flat_map(|pt| pt.stress.iter().copied().collect::<Vec<_>>())
            .collect();
        pins.push(ca.reactions()[2 * corner + 1]);
        states.push((tp, stresses, ca.u.clone(), b));
    }
    out.run("press, lift, re-press cycle", &ca.history);
    // Forces while the top is open (steps 2 and 3) and the re-press against the first press.
    let lifted = states[1..3]
        .iter()
        .flat_map(|s| s.0.iter().chain(&s.3).map(|c| c.force.abs()))
        .fold(0.0, f64::max)
        / force;
    let fscale = states[0]
        .0
        .iter()
        .map(|c| c.force.abs())
        .fold(0.0, f64::max);
    let repress_force = states[0]
        .0
        .iter()
        .zip(&states[3].0)
        .map(|(a, b)| (a.force - b.force).abs())
        .fold(0.0, f64::max)
        / fscale;
    let sscale = states[0].1.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let repress_stress = states[0]
        .1
        .iter()
        .zip(&states[3].1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / sscale;
    let first_vs_force = states[0]
        .0
        .iter()
        .zip(&top)
        .map(|(a, b)| (a.force - b.force).abs())
        .fold(0.0, f64::max)
        / fscale;
    let pin = pins.iter().fold(0.0f64, |a, v| a.max(v.abs())) / force;
    out.quantity("pin_reaction", pin, "1");
    out.quantity("lifted_max_contact_force", lifted, "1");
    out.quantity("repress_force_difference", repress_force, "1");
    out.quantity("repress_stress_difference", repress_stress, "1");
    out.quantity("displacement_control_force_difference", first_vs_force, "1");
    out.notes.push(format!(
        "Cycle under displacement control of the plate (factors {schedule:?} of the \
         force-controlled plate displacement): the press reproduces the force-controlled \
         contact forces to {first_vs_force:.1e}; while lifted (factors -1 and -0.5) the largest \
         contact force (top and bottom, all open) is {lifted:.1e} of F (open contacts carry nothing, no mid-air grab); \
         the re-press reproduces the first press to {repress_force:.1e} in the contact forces \
         and {repress_stress:.1e} in every stress. The pin that holds the lifted block (u_y of \
         the bottom-left node, prescribed to the pressed solution's -p/E_n per unit factor) \
         carries at most {pin:.1e} of F over the cycle."
    ));
    out.tables.push(ct);
    Ok(out)
}

/// A contact node's position and compressive force.
struct ContactForce {
    x: f64,
    force: f64,
}

/// The compressive forces -P_n of the ground contacts (2 dofs) and of the plate contacts (4 dofs),
/// each sorted by x.
fn contact_forces(
    an: &crate::stepping::Analysis,
    _en: f64,
) -> (Vec<ContactForce>, Vec<ContactForce>) {
    let (mut bottom, mut top) = (Vec::new(), Vec::new());
    for pt in &an.model.points {
        if matches!(pt.origin, Origin::Contact { .. }) {
            let c = ContactForce {
                x: pt.position[0],
                force: -pt.stress[1],
            };
            if pt.dofs.len() == 2 {
                bottom.push(c);
            } else {
                top.push(c);
            }
        }
    }
    bottom.sort_by(|a, b| a.x.total_cmp(&b.x));
    top.sort_by(|a, b| a.x.total_cmp(&b.x));
    (bottom, top)
}

/// (integration points, mean sy, max over points of |s - (0, -p, 0)| / p): the uniform state
/// sx = txy = 0, sy = -p that every patch must carry.
pub fn uniform_stress(an: &crate::stepping::Analysis, p: f64) -> (usize, f64, f64) {
    let pts: Vec<_> = an
        .model
        .points
        .iter()
        .filter(|pt| matches!(pt.origin, Origin::Continuum { .. }))
        .collect();
    let mean_syy = pts.iter().map(|pt| pt.stress[1]).sum::<f64>() / pts.len() as f64;
    let dev = pts
        .iter()
        .map(|pt| {
            let e = [pt.stress[0], pt.stress[1] + p, pt.stress[2]];
            e.iter().fold(0.0f64, |a, v| a.max(v.abs()))
        })
        .fold(0.0, f64::max)
        / p;
    (pts.len(), mean_syy, dev)
}
