//! Contact elements and exact contact on problems small enough to solve by hand.
//!
//! Every one-node model is a node (dofs 0, 1) tied to the ground by a contact element and, where
//! needed, by plain elastic springs (points without a law). Stiffnesses are O(1e3) and the
//! systems have at most 4 unknowns with condition numbers below 10, so a solve is exact to a
//! few eps: tolerances are `TOL = 1e-12` relative (about 50 eps, room for the Lemke pivots and
//! the state update), never tuned to pass. Block tests (patch) use the same round-off argument
//! with cond(K) ~ 1e3 (E_n L / E ~ 100 and the mesh grading): 1e-11.

use epcontact::contact::{ContactElement, Counterpart, ExactContact};
use epcontact::lcp::LcpStatus;
use epcontact::model::Model;
use epcontact::point::{Origin, Point};
use epcontact::scene::Scene;
use epcontact::stepping::{Analysis, SolverSettings};
use rstest::rstest;
use std::path::Path;

const TOL: f64 = 1e-12;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL * scale
}

/// A linear spring of stiffness k on one dof (to the ground).
fn spring(dof: usize, k: f64) -> Point {
    Point::spring(vec![dof], &[1.0], k)
}

/// A contact element of node (0, 1) against the ground y = 0 (n = +y).
fn ground_contact(length: f64, en: f64, et: f64, mu: f64, clearance: f64) -> ContactElement {
    ContactElement {
        dofs: (0, 1),
        counterpart: Counterpart::Ground,
        normal: [0.0, 1.0],
        length,
        normal_stiffness: en,
        tangential_stiffness: et,
        friction: mu,
        clearance,
        position: [0.0, 0.0],
    }
}

fn model(ndof: usize, points: Vec<Point>, load: Vec<f64>, prescribed: Vec<(usize, f64)>) -> Model {
    Model {
        ndof,
        points,
        exact: Vec::new(),
        load,
        prescribed,
    }
}

/// The contact point of a model (the last point).
fn contact(an: &Analysis) -> &Point {
    an.model
        .points
        .iter()
        .find(|p| matches!(p.origin, Origin::Contact { .. }))
        .expect("a contact point")
}

fn step_ok(an: &mut Analysis, f: f64) {
    let r = an.step(f, &SolverSettings::default());
    assert!(r.ok(), "step to {f} failed: {r:?}");
}

/// Frictionless node on the ground with a spring k = 1e3 in y, L E_n = 2e3, x fixed.
/// Pressed by F = -10: u_y = -10 / 3e3, P_n = 2e3 u_y = -20/3 (compression is negative), the
/// spring carries the rest. Pulled by F = +10: the contact opens, u_y = 10 / 1e3, P_n = 0 and the
/// opening (a total quantity) equals u_y.
#[rstest]
#[case::press(-10.0, -10.0 / 3.0e3, -20.0 / 3.0)]
#[case::pull(10.0, 10.0 / 1.0e3, 0.0)]
fn normal_sign_press_and_pull(#[case] f: f64, #[case] uy: f64, #[case] pn: f64) {
    let c = ground_contact(2.0, 1.0e3, 1.0e3, 0.0, 0.0);
    let m = model(
        2,
        vec![spring(1, 1.0e3), c.point(0)],
        vec![0.0, f],
        vec![(0, 0.0)],
    );
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    assert!(close(an.u[1], uy, uy.abs()), "u_y = {}", an.u[1]);
    let p = contact(&an);
    assert!(close(p.stress[1], pn, 10.0), "P_n = {}", p.stress[1]);
    let opening = p.law.as_ref().unwrap().accumulated[0];
    let expected_opening = if f > 0.0 { uy } else { 0.0 };
    assert!(close(opening, expected_opening, 0.01), "opening {opening}");
    // Equilibrium of the node: spring + contact = load.
    assert!(close(1.0e3 * an.u[1] + p.stress[1], f, 10.0));
}

/// Frictional node (mu = 0.5, L E_t = L E_n = 1e3) pressed by N = 10 and pushed sideways by T,
/// with a spring k_x = 1e3 in x. Stick while L E_t T / (L E_t + k_x) = T/2 <= mu N = 5, i.e.
/// |T| <= 10: P_t = T/2, u_x = T / 2e3. Beyond, slip: P_t = mu N sign(T) (the friction force on the
/// node resists T), u_x = (T - P_t) / k_x, slip = u_x - P_t / (L E_t).
#[rstest]
#[case::stick_positive(2.0, 1.0, 1.0e-3)]
#[case::stick_negative(-8.0, -4.0, -4.0e-3)]
#[case::slip_positive(16.0, 5.0, 11.0e-3)]
#[case::slip_negative(-16.0, -5.0, -11.0e-3)]
fn friction_direction_stick_and_slip(#[case] t: f64, #[case] pt: f64, #[case] ux: f64) {
    let c = ground_contact(1.0, 1.0e3, 1.0e3, 0.5, 0.0);
    let m = model(
        2,
        vec![spring(0, 1.0e3), c.point(0)],
        vec![t, -10.0],
        vec![],
    );
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    let p = contact(&an);
    assert!(close(p.stress[1], -10.0, 10.0), "P_n = {}", p.stress[1]);
    assert!(
        close(p.stress[0], pt, 10.0),
        "P_t = {} (expected {pt})",
        p.stress[0]
    );
    assert!(
        close(an.u[0], ux, 0.01),
        "u_x = {} (expected {ux})",
        an.u[0]
    );
    assert!(close(an.u[1], -0.01, 0.01));
    // Coulomb: |P_t| <= mu |P_n|; the slip multipliers are zero when sticking.
    assert!(p.stress[0].abs() <= 0.5 * 10.0 * (1.0 + TOL));
    let acc = &p.law.as_ref().unwrap().accumulated;
    let slip = acc[0] - acc[1];
    let expected_slip = ux - pt / 1.0e3;
    assert!(
        close(slip, expected_slip, 0.01),
        "slip {slip}, expected {expected_slip}"
    );
}

/// The total-opening trap: press (F = -10), lift (F = +10, open by 0.01), come back part of
/// the way (F = +5, still open by 0.005: the force must stay zero, an incremental opening would
/// grab in mid-air), re-press (F = -10): the state must be the first press's.
#[test]
fn lift_and_repress_reproduces_the_first_press() {
    let c = ground_contact(2.0, 1.0e3, 1.0e3, 0.0, 0.0);
    let m = model(
        2,
        vec![spring(1, 1.0e3), c.point(0)],
        vec![0.0, -10.0],
        vec![(0, 0.0)],
    );
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    let first = (an.u[1], contact(&an).stress[1]);
    assert!(close(first.1, -20.0 / 3.0, 10.0));
    step_ok(&mut an, -1.0);
    assert!(close(an.u[1], 0.01, 0.01));
    assert!(contact(&an).stress[1].abs() <= TOL * 10.0);
    step_ok(&mut an, -0.5);
    assert!(close(an.u[1], 0.005, 0.01), "u_y = {}", an.u[1]);
    assert!(
        contact(&an).stress[1].abs() <= TOL * 10.0,
        "an open contact carries {} (mid-air grab)",
        contact(&an).stress[1]
    );
    assert!(close(
        contact(&an).law.as_ref().unwrap().accumulated[0],
        0.005,
        0.01
    ));
    step_ok(&mut an, 1.0);
    assert!(close(an.u[1], first.0, first.0.abs()), "u_y {}", an.u[1]);
    assert!(
        close(contact(&an).stress[1], first.1, 10.0),
        "re-press force {} against {}",
        contact(&an).stress[1],
        first.1
    );
}

/// Node against a rigid body's dofs (2, 3) above it; the body's outward normal is -y. The body
/// is pushed down by 10: P_n = -10 (compression); the node (spring k = 1e3) moves down by
/// 10 / k, the body by that plus the penalty penetration 10 / (L E_n).
#[test]
fn contact_with_a_rigid_body_has_the_right_sign() {
    let c = ContactElement {
        dofs: (0, 1),
        counterpart: Counterpart::Dofs(2, 3),
        normal: [0.0, -1.0],
        length: 1.0,
        normal_stiffness: 2.0e3,
        tangential_stiffness: 2.0e3,
        friction: 0.0,
        clearance: 0.0,
        position: [0.0, 0.0],
    };
    let m = model(
        4,
        vec![spring(1, 1.0e3), c.point(0)],
        vec![0.0, 0.0, 0.0, -10.0],
        vec![(0, 0.0), (2, 0.0)],
    );
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    assert!(close(contact(&an).stress[1], -10.0, 10.0));
    assert!(close(an.u[1], -0.01, 0.01));
    assert!(close(an.u[3], -0.01 - 10.0 / 2.0e3, 0.015));
    // Pulling the body up opens the contact: no equilibrium for the body is possible, and for
    // a frictionless contact (M positive semidefinite) Lemke's ray proves it.
    let r = an.step(-1.0, &SolverSettings::default());
    assert_eq!(r.status, LcpStatus::RayTermination, "{r:?}");
}

/// Exact (Signorini) contact: pressed, the gap stays zero and the force carries the load;
/// pulled, the gap opens by F / k and the force is zero.
#[rstest]
#[case::press(-10.0, 0.0, 10.0)]
#[case::pull(10.0, 0.01, 0.0)]
fn exact_contact_signs(#[case] f: f64, #[case] gap: f64, #[case] lambda: f64) {
    let mut m = model(2, vec![spring(1, 1.0e3)], vec![0.0, f], vec![(0, 0.0)]);
    m.exact
        .push(ExactContact::new(ground_contact(1.0, 0.0, 0.0, 0.0, 0.0)));
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    let c = &an.model.exact[0];
    assert!(
        c.gap.abs() - gap.abs() <= TOL * 0.01 && close(c.gap, gap, 0.01),
        "gap {}",
        c.gap
    );
    assert!(close(c.force, lambda, 10.0), "force {}", c.force);
    assert!(close(an.u[1], gap, 0.01));
}

/// A block on penalty contacts against the ground under a uniform top traction p: the bottom
/// contact forces sum to p W (equilibrium) and split as 1/2 : 1 : ... : 1 : 1/2 of p h (linear
/// edges) or 1/6 : 2/3 : 1/3 : ... (quadratic edges, the consistent weights); cond(K) ~ 1e3.
#[rstest]
#[case::t3("diagonal", 4)]
#[case::t3_crossed("crossed", 3)]
#[case::t6("quadratic", 2)]
fn block_contact_forces_balance_the_load(#[case] pattern: &str, #[case] cells: usize) {
    let text = format!(
        r#"
id = "t"
title = "t"
[mesh]
generator = "rectangle"
pattern = "{pattern}"
x = {{ from = 0.0, segments = [{{ to = 2.0, cells = {cells} }}] }}
y = {{ from = 0.0, segments = [{{ to = 1.0, cells = 2, ratio = 2.0 }}] }}
[[material]]
young = 1.0e9
poisson = 0.25
[[support]]
set = "left"
x = 0.0
[[traction]]
set = "top"
value = [0.0, -3.0e5]
[[contact]]
set = "bottom"
against = "ground"
point = [0.0, 0.0]
normal = [0.0, 1.0]
normal_stiffness = 1.0e11
[load]
factors = [1.0, 2.0]
"#
    );
    let scene = Scene::parse(&text, Path::new("inline.toml")).unwrap();
    let solved =
        epcontact::run::solve(&scene, Path::new("inline.toml"), &Default::default()).unwrap();
    assert!(solved.failure.is_none());
    let p = 2.0 * 3.0e5;
    let forces: Vec<(f64, f64)> = solved
        .analysis
        .model
        .points
        .iter()
        .filter(|pt| matches!(pt.origin, Origin::Contact { .. }))
        .map(|pt| (pt.position[0], -pt.stress[1]))
        .collect();
    let total: f64 = forces.iter().map(|f| f.1).sum();
    assert!(
        (total - p * 2.0).abs() <= 1e-11 * p * 2.0,
        "total {total} against {}",
        p * 2.0
    );
    // Each node's force over p is its tributary length (uniform stress, exact for any mesh).
    let lengths =
        epcontact::scene::tributary_lengths(&solved.mesh, solved.mesh.edge_set("bottom").unwrap());
    for (node, l) in lengths {
        let x = solved.mesh.nodes[node][0];
        let f = forces.iter().find(|f| f.0 == x).unwrap().1;
        assert!(
            (f - p * l).abs() <= 1e-11 * p,
            "node at x = {x}: {f} against {}",
            p * l
        );
    }
}

/// Steps to load factor `factor` with the external load F = (fx, fy) at that factor (the load
/// vector is set to F / factor; factors are powers of two, so F is reproduced exactly).
fn step_to_load(an: &mut Analysis, factor: f64, fx: f64, fy: f64) {
    an.model.load = vec![fx / factor, fy / factor];
    step_ok(an, factor);
}

/// (P_t, P_n, net slip acc_+ - acc_-, opening) of the frictional contact.
fn friction_state(an: &Analysis) -> (f64, f64, f64, f64) {
    let p = contact(an);
    let acc = &p.law.as_ref().unwrap().accumulated;
    (p.stress[0], p.stress[1], acc[0] - acc[1], acc[2])
}

/// Press - lift - re-press with the tangential load T held, on the friction test's contact
/// (L = 1, L E_t = L E_n = 1e3, mu = 0.5) and x spring k_x = 1e3, plus a y spring k_y = 1e3 so
/// that a lift has an equilibrium (without it only the contact holds y: any pull is a ray and
/// F_y = 0 leaves the opening undetermined, see the next test). K = diag(2e3, 2e3) throughout.
///
/// Normal and tangential decouple: the flows are (+-1, 0) and (0, 1), so u_y, P_n and the
/// opening depend on F_y only, and P_n fixes the friction capacity mu |P_n|.
/// 1. Press, F = (T, -20): u_y = -20 / 2e3 = -0.01, P_n = L E_n u_y = -10, capacity 5, as in
///    the friction test. Stick if |T| / 2 <= 5: P_t = T / 2, u_x = T / 2e3, slip 0. Otherwise
///    P_t = 5 sign T, u_x = (T - P_t) / k_x, slip = u_x - P_t / (L E_t).
/// 2. Lift, F = (T, +10): open, u_y = 10 / k_y = 0.01 = opening (total), P_n = 0, so the
///    capacity is 0 and P_t = 0: u_x = T / k_x, and P_t = L E_t (u_x - slip) = 0 gives
///    slip = T / k_x (the spring pulls the free node to its rest point; the split of the two
///    slip multipliers is not unique there, their difference is).
/// 3. Re-press, F = (T, -20): normal as in 1 (u_y = -0.01, P_n = -10, opening 0). Tangential:
///    F_x is unchanged, so q_x = T - (k_x u_x + P_t) = 0 and the stick trial has du_x = 0,
///    P_t = 0, which satisfies |P_t| <= 5 with both friction multipliers 0. It is the only
///    solution: slip dl_+ > 0 needs P_t = +5, but x equilibrium (k_x + L E_t) du_x = L E_t dl_+
///    gives P_t = L E_t (du_x - dl_+) = -dl_+ / 2 < 0 (and symmetrically for dl_-). So the
///    re-press sticks with P_t = 0, u_x = T / k_x and slip = T / k_x unchanged: it does NOT
///    repeat the first press's tangential state (history dependence), only its normal one.
/// Round-off as in the file's header: 2x2 systems, cond 1, TOL relative.
#[rstest]
#[case::stick_positive(2.0)]
#[case::stick_negative(-8.0)]
#[case::slip_positive(16.0)]
#[case::slip_negative(-16.0)]
fn friction_press_lift_repress_cycle(#[case] t: f64) {
    let (kx, ket, cap) = (1.0e3, 1.0e3, 5.0);
    let c = ground_contact(1.0, 1.0e3, 1.0e3, 0.5, 0.0);
    let m = model(
        2,
        vec![spring(0, kx), spring(1, 1.0e3), c.point(0)],
        vec![0.0, 0.0],
        vec![],
    );
    let mut an = Analysis::new(m).unwrap();
    // 1. press
    step_to_load(&mut an, 1.0, t, -20.0);
    let (pt1, ux1) = if t.abs() / 2.0 <= cap {
        (t / 2.0, t / 2.0e3)
    } else {
        let pt = cap * t.signum();
        (pt, (t - pt) / kx)
    };
    let slip1 = ux1 - pt1 / ket;
    let (pt, pn, slip, open) = friction_state(&an);
    assert!(close(pn, -10.0, 10.0), "press P_n = {pn}");
    assert!(close(pt, pt1, 10.0), "press P_t = {pt} (expected {pt1})");
    assert!(close(an.u[0], ux1, 0.01), "press u_x = {}", an.u[0]);
    assert!(close(an.u[1], -0.01, 0.01), "press u_y = {}", an.u[1]);
    assert!(
        close(slip, slip1, 0.01),
        "press slip {slip} (expected {slip1})"
    );
    assert!(open.abs() <= TOL * 0.01, "press opening {open}");
    // 2. lift, T held
    step_to_load(&mut an, 2.0, t, 10.0);
    let (pt, pn, slip, open) = friction_state(&an);
    assert!(pn.abs() <= TOL * 10.0, "lifted P_n = {pn}");
    assert!(pt.abs() <= TOL * 10.0, "lifted P_t = {pt}");
    assert!(
        close(an.u[0], t / kx, 0.01),
        "lifted u_x = {} (expected {})",
        an.u[0],
        t / kx
    );
    assert!(close(an.u[1], 0.01, 0.01), "lifted u_y = {}", an.u[1]);
    assert!(close(open, 0.01, 0.01), "lifted opening {open}");
    assert!(close(slip, t / kx, 0.01), "lifted slip {slip}");
    // 3. re-press, T held
    step_to_load(&mut an, 4.0, t, -20.0);
    let (pt, pn, slip, open) = friction_state(&an);
    assert!(close(pn, -10.0, 10.0), "re-press P_n = {pn}");
    assert!(close(an.u[1], -0.01, 0.01), "re-press u_y = {}", an.u[1]);
    assert!(open.abs() <= TOL * 0.01, "re-press opening {open}");
    assert!(
        pt.abs() <= TOL * 10.0,
        "re-press P_t = {pt} (expected 0: stick where it landed)"
    );
    assert!(
        close(an.u[0], t / kx, 0.01),
        "re-press u_x = {} (expected {})",
        an.u[0],
        t / kx
    );
    assert!(close(slip, t / kx, 0.01), "re-press slip {slip}");
    // Equilibrium of the node in x and y.
    assert!(close(kx * an.u[0] + pt, t, 10.0));
    assert!(close(1.0e3 * an.u[1] + pn, -20.0, 10.0));
}

/// The friction test's model exactly (no y spring: only the contact holds y, K = diag(2e3,
/// 1e3)): press F = (T, -10) as there, remove the normal force (F = (T, 0)), re-press
/// F = (T, -10).
/// Unloaded: y equilibrium gives P_n = F_y = 0, so the capacity is 0, P_t = 0, u_x = T / k_x
/// and slip = T / k_x. u_y is not determined: P_n = L E_n (u_y - opening) = 0 holds for every
/// opening >= 0 (v_n = -P_n = 0 whatever z_n), so only u_y = opening >= 0 is asserted.
/// Re-press: as in the previous test's step 3 (q_x = 0, stick trial P_t = 0 inside the
/// capacity 5, unique): P_n = -10, u_y = -10 / (L E_n) = -0.01 whatever the opening was,
/// P_t = 0, u_x = T / k_x.
#[rstest]
#[case::stick(2.0)]
#[case::slip(16.0)]
fn friction_unload_to_zero_normal_force_then_repress(#[case] t: f64) {
    let kx = 1.0e3;
    let c = ground_contact(1.0, 1.0e3, 1.0e3, 0.5, 0.0);
    let m = model(2, vec![spring(0, kx), c.point(0)], vec![0.0, 0.0], vec![]);
    let mut an = Analysis::new(m).unwrap();
    step_to_load(&mut an, 1.0, t, -10.0);
    assert!(close(friction_state(&an).1, -10.0, 10.0));
    step_to_load(&mut an, 2.0, t, 0.0);
    let (pt, pn, slip, open) = friction_state(&an);
    assert!(pn.abs() <= TOL * 10.0, "unloaded P_n = {pn}");
    assert!(pt.abs() <= TOL * 10.0, "unloaded P_t = {pt}");
    assert!(close(an.u[0], t / kx, 0.01), "unloaded u_x = {}", an.u[0]);
    assert!(close(slip, t / kx, 0.01), "unloaded slip {slip}");
    assert!(
        open >= -TOL * 0.01 && close(an.u[1], open, 0.01),
        "u_y {} opening {open}",
        an.u[1]
    );
    step_to_load(&mut an, 4.0, t, -10.0);
    let (pt, pn, _, open) = friction_state(&an);
    assert!(close(pn, -10.0, 10.0), "re-press P_n = {pn}");
    assert!(close(an.u[1], -0.01, 0.01), "re-press u_y = {}", an.u[1]);
    assert!(open.abs() <= TOL * 0.01, "re-press opening {open}");
    assert!(pt.abs() <= TOL * 10.0, "re-press P_t = {pt}");
    assert!(close(an.u[0], t / kx, 0.01), "re-press u_x = {}", an.u[0]);
}

/// Interference: frictionless ground contact (L = 2, E_n = 1e3: L E_n = 2e3) with clearance
/// a0 = -delta, delta = 3e-3, a spring k = 1e3 in y, x fixed, vertical load F. Code convention
/// (src/contact.rs): e_n = u_y + a0, P_n = L E_n (e_n - opening), compression
/// negative, F_int,y = P_n; the prestress P_n(0) = L E_n a0 = -6 is in F_int(0).
/// Closed: k u_y + L E_n (u_y - delta) = F, so
///   u_y = (L E_n delta + F) / (k + L E_n),   P_n = L E_n (u_y - delta) = (L E_n F - k L E_n delta) / (k + L E_n).
/// F = 0: u_y = +6 / 3e3 = +2e-3 (pushed out, up along n), P_n = -k L E_n delta / (k + L E_n)
/// = -2: the brief's formulas with these signs (P_n negative = compression, as the code).
/// F = -10: u_y = -4 / 3e3, P_n = (-2e4 - 6e3) / 3e3 = -26 / 3. Opening 0 in both; the spring
/// and the contact balance F: k u_y + P_n = F.
#[rstest]
#[case::unloaded(0.0, 2.0e-3, -2.0)]
#[case::pressed(-10.0, -4.0 / 3.0e3, -26.0 / 3.0)]
fn interference_pushes_the_node_out(#[case] f: f64, #[case] uy: f64, #[case] pn: f64) {
    let (k, len, en, delta) = (1.0e3, 2.0, 1.0e3, 3.0e-3);
    let c = ground_contact(len, en, 1.0e3, 0.0, -delta);
    let p0 = c.point(0);
    assert!(
        close(p0.stress[1], -len * en * delta, 10.0),
        "prestress {}",
        p0.stress[1]
    );
    let m = model(2, vec![spring(1, k), p0], vec![0.0, f], vec![(0, 0.0)]);
    let mut an = Analysis::new(m).unwrap();
    step_ok(&mut an, 1.0);
    let p = contact(&an);
    assert!(
        close(an.u[1], uy, 0.01),
        "u_y = {} (expected {uy})",
        an.u[1]
    );
    assert!(
        close(p.stress[1], pn, 10.0),
        "P_n = {} (expected {pn})",
        p.stress[1]
    );
    let opening = p.law.as_ref().unwrap().accumulated[0];
    assert!(opening.abs() <= TOL * 0.01, "opening {opening}");
    assert!(close(k * an.u[1] + p.stress[1], f, 10.0));
}

/// Interference that opens and closes again (same model, delta = 3e-3): unloaded
/// (u_y = 2e-3, P_n = -2, previous test), pulled by F = +10: the spring alone would put the node
/// at 10 / k = 0.01 > delta, so the contact opens: u_y = 0.01, P_n = 0, opening (total)
/// = e_n = u_y - delta = 7e-3. Unloaded again: it must close and give the first state back
/// (u_y = 2e-3, P_n = -2, opening 0), not an open or a doubled-force state.
#[test]
fn interference_opens_and_closes_again() {
    let (k, delta) = (1.0e3, 3.0e-3);
    let c = ground_contact(2.0, 1.0e3, 1.0e3, 0.0, -delta);
    let m = model(
        2,
        vec![spring(1, k), c.point(0)],
        vec![0.0, 0.0],
        vec![(0, 0.0)],
    );
    let mut an = Analysis::new(m).unwrap();
    let state = |an: &Analysis| {
        let p = contact(an);
        (an.u[1], p.stress[1], p.law.as_ref().unwrap().accumulated[0])
    };
    step_to_load(&mut an, 1.0, 0.0, 0.0);
    let (uy, pn, open) = state(&an);
    assert!(close(uy, 2.0e-3, 0.01) && close(pn, -2.0, 10.0) && open.abs() <= TOL * 0.01);
    step_to_load(&mut an, 2.0, 0.0, 10.0);
    let (uy, pn, open) = state(&an);
    assert!(close(uy, 0.01, 0.01), "pulled u_y = {uy}");
    assert!(pn.abs() <= TOL * 10.0, "pulled P_n = {pn}");
    assert!(close(open, 0.01 - delta, 0.01), "pulled opening {open}");
    step_to_load(&mut an, 4.0, 0.0, 0.0);
    let (uy, pn, open) = state(&an);
    assert!(close(uy, 2.0e-3, 0.01), "re-closed u_y = {uy}");
    assert!(close(pn, -2.0, 10.0), "re-closed P_n = {pn}");
    assert!(open.abs() <= TOL * 0.01, "re-closed opening {open}");
}
