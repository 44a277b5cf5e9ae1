//! Plasticity at the smallest scale the public API allows, each expected value derived by hand
//! from the code's own definitions (src/material.rs, src/point.rs; Sloan's planes as the paper uses them):
//!
//! ```text
//! plane k (theta_k = 2 pi k / p):  a_k = (cos th + s f, s f - cos th, 2 sin th),  s = sin(phi)
//! flow  k:                         b_k = the same with s = sin(psi_a), tan(psi_a) = psi tan(phi)
//! right-hand side:                 k_k = 2 c cos(phi) f,   f = cos(pi/p) inscribed, 1 circumscribed
//! hardening:                       t_kl = 2 cos(phi) f H for every k, l;   k += t dl
//! point blocks:                    U = w (a D b^T + t),  ds = D (B du - b^T dl)
//! ```
//!
//! For Tresca (phi = 0) the plane at theta = 90 deg (k = p/4) reads 2 txy <= 2 c f + 2 f H kappa,
//! kappa = sum of the point's multipliers, and its flow is b = (0, 0, 2): one unit of multiplier
//! is two units of plastic engineering shear strain. So H is the slope of c against kappa, not
//! against the plastic shear strain (d tau / d gamma_p = f H / 2).

use epcontact::assembly::Stiffness;
use epcontact::element::ElementKind;
use epcontact::material::{Material, MohrCoulomb, Polygon};
use epcontact::mesh::{Element, Mesh};
use epcontact::model::Model;
use epcontact::point::Point;
use epcontact::scene::Scene;
use epcontact::stepping::{Analysis, SolverSettings, StepRecord};
use nalgebra::DVector;
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------------------------------------
// 1. Linear hardening on one T3 element (one integration point, w = area = 0.3).
// ---------------------------------------------------------------------------------------------

const E: f64 = 1000.0;
const NU: f64 = 0.3;
const C: f64 = 1.0;
const H: f64 = 40.0;
const P: usize = 24;
/// The triangle (0, 0), (LX, 0), (0, LY): one Gauss point of weight 0.5 det J = LX LY / 2.
const LX: f64 = 1.2;
const LY: f64 = 0.5;
/// Index of the plane at theta = 90 deg: 2 pi k / 24 = pi / 2.
const SHEAR_PLANE: usize = P / 4;

/// Relative tolerance of test 1: three free dofs (one in the displacement-controlled case), O(1)
/// data, cond(K) = cond(B_f^T D B_f) < 1e2 and a one-condition LCP; the worst cancellation is
/// tau - c f (tau / (tau - c f) < 6). Round-off is below 1e2 * 6 * eps = 1.3e-13; 1e-12 leaves
/// a factor 8. A wrong definition moves the values by far more: dropping f moves kappa by
/// 4 %, dropping w from t by a factor 1 / w = 3.3, H measured in gamma_p by a factor 2.
const TOL: f64 = 1e-12;

fn tresca_hardening() -> Material {
    Material {
        young: E,
        poisson: NU,
        plastic: Some(MohrCoulomb {
            cohesion: C,
            friction_angle: 0.0,
            dilatancy_factor: 1.0,
            planes: P,
            polygon: Polygon::Inscribed,
            hardening: H,
        }),
    }
}

fn one_triangle() -> Mesh {
    Mesh {
        nodes: vec![[0.0, 0.0], [LX, 0.0], [0.0, LY]],
        elements: vec![Element {
            kind: ElementKind::T3,
            nodes: vec![0, 1, 2],
            material: 0,
        }],
        ..Mesh::default()
    }
}

fn shear_modulus() -> f64 {
    E / (2.0 * (1.0 + NU))
}

fn f_inscribed() -> f64 {
    (PI / P as f64).cos()
}

/// f of a polygon: cos(pi/p) inscribed, 1 circumscribed.
fn polygon_factor(polygon: Polygon) -> f64 {
    match polygon {
        Polygon::Inscribed => f_inscribed(),
        Polygon::Circumscribed => 1.0,
    }
}

fn point(an: &Analysis) -> &Point {
    &an.model.points[0]
}

fn multipliers(an: &Analysis) -> DVector<f64> {
    point(an).law.as_ref().unwrap().accumulated.clone()
}

/// Strain B u of the element (exx, eyy, gxy).
fn strain(an: &Analysis) -> DVector<f64> {
    let p = point(an);
    &p.b * p.gather(&an.u)
}

fn step_ok(an: &mut Analysis, to: f64) -> StepRecord {
    step_with(an, to, &SolverSettings::default())
}

fn step_with(an: &mut Analysis, to: f64, settings: &SolverSettings) -> StepRecord {
    let r = an.step(to, settings);
    assert!(r.ok(), "step to {to} failed: {r:?}");
    r
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The common checks after a plastic state: only the 90 deg plane carries a multiplier, equal
/// to `kappa`, and every plane's k has grown by t kappa = 2 f H kappa (isotropic hardening: t is
/// full).
fn assert_hardened(an: &Analysis, kappa: f64) {
    let f = f_inscribed();
    let law = point(an).law.as_ref().unwrap();
    assert!(
        law.a[(SHEAR_PLANE, 0)].abs() < 1e-15 && law.a[(SHEAR_PLANE, 2)] == 2.0,
        "plane {SHEAR_PLANE} is not the pure-shear plane: {:?}",
        law.a.row(SHEAR_PLANE)
    );
    let dl = &law.accumulated;
    eprintln!(
        "kappa = {:.16e}, expected {kappa:.16e}, rel {:.1e}",
        dl[SHEAR_PLANE],
        rel(dl[SHEAR_PLANE], kappa)
    );
    assert!(
        rel(dl[SHEAR_PLANE], kappa) <= TOL,
        "kappa = {:.16e}, expected {kappa:.16e} (rel {:.1e})",
        dl[SHEAR_PLANE],
        rel(dl[SHEAR_PLANE], kappa)
    );
    for (j, &l) in dl.iter().enumerate() {
        if j != SHEAR_PLANE {
            assert_eq!(l, 0.0, "plane {j} is active: {l:e}");
        }
    }
    let k = 2.0 * C * f + 2.0 * f * H * kappa;
    for (j, &kj) in law.k.iter().enumerate() {
        assert!(rel(kj, k) <= TOL, "k[{j}] = {kj:.16e}, expected {k:.16e}");
    }
}

/// Pure shear under stress control, w = 0.3.
///
/// Model: the T3 (0, 0), (1.2, 0), (0, 0.5) (w = 1.2 * 0.5 / 2 = 0.3), node 0 fixed, node 1
/// fixed in y. Free dofs u1x, u2x, u2y; there B_f = [[1/LX, 0, 0], [0, 0, 1/LY], [0, 1/LY, 0]]
/// (columns; rows exx, eyy, gxy), so the internal force is w B_f^T s = (sx LY/2, txy LX/2,
/// sy LX/2). A force LX/2 per unit factor on u2x (zero on the others) gives, whatever the
/// plastic state (B_f is invertible: statically determinate), s = (0, 0, lambda): the load
/// factor is tau.
///
/// Hand values (E = 1000, nu = 0.3: G = 384.615...; c = 1, H = 40, p = 24, f = cos(pi/24) =
/// 0.991445, c f = 0.991445, f H = 39.657794):
/// - tau1 = 1.2 > c f: only plane 6 (theta = 90 deg) reaches 2 tau = k_6 (its neighbours at 75
///   and 105 deg see 2 sin(75 deg) tau = 1.93 tau < 2 tau = k). From 2 tau1 = 2 c f + 2 f H kappa:
///   kappa1 = (tau1 - c f) / (f H) = 5.258869e-3.
///   gxy = tau1 / G + 2 kappa1 = 1.3637738e-2; every k_j = 2 c f + 2 f H kappa1 = 2 tau1.
/// - unload to 0: s = 0, no multiplier (StepRecord.active = 0, kappa unchanged bit for bit), and
///   the plastic strain stays: B u = (0, 0, 2 kappa1) (b_x = cos(90 deg) f = 6e-17: negligible).
/// - reload to tau1: the plane is met exactly at the end, so only round-off enters:
///   |d kappa| <= TOL kappa1.
/// - tau2 = 1.5: d kappa = (tau2 - tau1) / (f H) = 7.564717e-3, kappa2 = (tau2 - c f) / (f H).
#[test]
fn linear_hardening_in_pure_shear_under_stress_control() {
    let (f, g) = (f_inscribed(), shear_modulus());
    let mut model = Model::new(&one_triangle(), &[tresca_hardening()], 0).unwrap();
    assert_eq!(model.points.len(), 1);
    assert!((model.points[0].weight - 0.3).abs() < 1e-15);
    model.prescribed = vec![(0, 0.0), (1, 0.0), (3, 0.0)];
    model.load[4] = LX / 2.0;
    let mut an = Analysis::new(model).unwrap();
    let pure_shear = |an: &Analysis, tau: f64| {
        let s = &point(an).stress;
        assert!(
            s[0].abs() <= TOL * tau.abs().max(1.0) && s[1].abs() <= TOL * tau.abs().max(1.0),
            "not pure shear: {s:?}"
        );
        assert!(
            (s[2] - tau).abs() <= TOL * tau.abs().max(1.0),
            "txy = {}, expected {tau}",
            s[2]
        );
    };

    // Load past first yield.
    let tau1 = 1.2;
    let kappa1 = (tau1 - C * f) / (f * H);
    let r = step_ok(&mut an, tau1);
    assert_eq!(r.active, 1, "{r:?}");
    pure_shear(&an, tau1);
    assert_hardened(&an, kappa1);
    let e = strain(&an);
    let gxy1 = tau1 / g + 2.0 * kappa1;
    assert!(
        rel(e[2], gxy1) <= TOL,
        "gxy = {:e}, expected {gxy1:e}",
        e[2]
    );

    // Unload to zero: elastic, the plastic shear strain stays.
    let before = multipliers(&an);
    let r = step_ok(&mut an, 0.0);
    assert_eq!(r.active, 0, "{r:?}");
    assert_eq!(multipliers(&an), before);
    pure_shear(&an, 0.0);
    let e = strain(&an);
    assert!(
        rel(e[2], 2.0 * kappa1) <= TOL,
        "plastic gxy = {:e}, expected {:e}",
        e[2],
        2.0 * kappa1
    );
    assert!(
        e[0].abs() <= TOL * kappa1 && e[1].abs() <= TOL * kappa1,
        "{e:?}"
    );

    // Reload to tau1: no new multiplier beyond round-off.
    step_ok(&mut an, tau1);
    pure_shear(&an, tau1);
    let dk = (multipliers(&an) - &before).abs().max();
    assert!(dk <= TOL * kappa1, "reload added {dk:e}");
    assert_hardened(&an, kappa1);

    // Beyond: the added multiplier follows the hardening slope.
    let tau2 = 1.5;
    let before = multipliers(&an);
    let r = step_ok(&mut an, tau2);
    assert_eq!(r.active, 1, "{r:?}");
    pure_shear(&an, tau2);
    let added = multipliers(&an)[SHEAR_PLANE] - before[SHEAR_PLANE];
    let expected = (tau2 - tau1) / (f * H);
    eprintln!("stress control: added {added:.16e}, expected {expected:.16e}, reload {dk:.1e}");
    assert!(
        rel(added, expected) <= TOL,
        "added {added:.16e}, expected {expected:.16e}"
    );
    assert_hardened(&an, (tau2 - C * f) / (f * H));
}

/// The displacement-controlled triangle: u0 = u1 = 0, u2x = gamma LY (gamma = the load factor),
/// u2y free and unloaded.
fn simple_shear_model() -> Model {
    let mut model = Model::new(&one_triangle(), &[tresca_hardening()], 0).unwrap();
    model.prescribed = vec![(0, 0.0), (1, 0.0), (2, 0.0), (3, 0.0), (4, LY)];
    model
}

/// Simple shear under displacement control on the same triangle (w = 0.3).
///
/// Prescribed: u0 = u1 = 0, u2x = gamma LY (gamma = the load factor); free: u2y, unloaded. Then
/// exx = u1x / LX = 0, gxy = u2x / LY + u1y / LX = gamma, eyy = u2y / LY, and equilibrium of u2y
/// gives w sy / LY = 0: sy = 0, so eyy = 0 elastically and, the flow b_6 = (0, 0, 2) having no
/// normal part, plastically too: sx = sy = 0, pure shear. With tau = G (gamma - 2 kappa) and the
/// hardened plane tau = c f + f H kappa:
///
/// ```text
/// kappa = (G gamma - c f) / (2 G + f H)
/// ```
///
/// (not the stress-controlled (tau - c f) / (f H): here tau itself drops with the plastic strain).
/// - gamma1 = 0.004: kappa1 = (1.538462 - 0.991445) / 808.888 = 6.762572e-4, tau1 = c f +
///   f H kappa1 = 1.0182637.
/// - unload to gamma0 = 2 kappa1: tau = G (gamma0 - 2 kappa1) = 0, no multiplier.
/// - reload to gamma1: tau = tau1 again, no new multiplier beyond round-off.
/// - gamma2 = 0.006: d kappa = G (gamma2 - gamma1) / (2 G + f H) = 9.509725e-4.
#[test]
fn linear_hardening_in_simple_shear_under_displacement_control() {
    let (f, g) = (f_inscribed(), shear_modulus());
    let mut an = Analysis::new(simple_shear_model()).unwrap();
    let settings = SolverSettings::default();
    let check_stress = |an: &Analysis, tau: f64, scale: f64| {
        let s = &point(an).stress;
        assert!(
            s[0].abs() <= TOL * scale && s[1].abs() <= TOL * scale,
            "not pure shear: {s:?}"
        );
        assert!(
            (s[2] - tau).abs() <= TOL * scale,
            "txy = {:.16e}, expected {tau:.16e}",
            s[2]
        );
        // Equilibrium of the free dof u2y: its internal force w sy / LY (the load is zero),
        // against the force scale w tau1 / LY of the shear.
        let fy = an.internal_force()[5];
        assert!(fy.abs() <= TOL * 0.3 * scale / LY, "out of balance {fy:e}");
    };

    let gamma1 = 0.004;
    let kappa1 = (g * gamma1 - C * f) / (2.0 * g + f * H);
    let tau1 = C * f + f * H * kappa1;
    assert!(rel(tau1, g * (gamma1 - 2.0 * kappa1)) < 1e-14);
    let r = step_with(&mut an, gamma1, &settings);
    assert_eq!(r.active, 1, "{r:?}");
    check_stress(&an, tau1, tau1);
    assert_hardened(&an, kappa1);

    let before = multipliers(&an);
    let r = step_with(&mut an, 2.0 * kappa1, &settings);
    assert_eq!(r.active, 0, "{r:?}");
    assert_eq!(multipliers(&an), before);
    check_stress(&an, 0.0, tau1);

    step_with(&mut an, gamma1, &settings);
    check_stress(&an, tau1, tau1);
    let dk = (multipliers(&an) - &before).abs().max();
    assert!(dk <= TOL * kappa1, "reload added {dk:e}");

    let gamma2 = 0.006;
    let r = step_with(&mut an, gamma2, &settings);
    assert_eq!(r.active, 1, "{r:?}");
    let added = multipliers(&an)[SHEAR_PLANE] - before[SHEAR_PLANE];
    let expected = g * (gamma2 - gamma1) / (2.0 * g + f * H);
    eprintln!(
        "displacement control: added {added:.16e}, expected {expected:.16e}, reload {dk:.1e}"
    );
    assert!(
        rel(added, expected) <= TOL,
        "added {added:.16e}, expected {expected:.16e}"
    );
    let kappa2 = kappa1 + expected;
    check_stress(&an, C * f + f * H * kappa2, tau1);
    assert_hardened(&an, kappa2);
}

/// Found by the test above: the fourth increment of the simple shear model (gamma 0.004 ->
/// 0.006, the plane active again) solves and is correct to 1e-12 (checked above), but it ended
/// as `NumericalBreakdown` with `equilibrium = 1.0` while the certificate divided
/// |K du - Phi dl - q| by |q| alone (src/reduction.rs `equilibrium_residual`); here the
/// free dof u2y carries no load and the prescribed shear does not couple to it (K_fc du_c = 0:
/// D has no normal-shear coupling), so q = -F_int(u2y) = 4.6e-65 is pure round-off (from
/// b_x = cos(90 deg) = 6e-17) and so is the residual: 0 / 0 in effect. A scale that includes
/// |Phi dl| or |K_fc du_c| (or the internal forces) certifies it: the scale now includes the
/// increment's forces at every dof, reactions included.
#[test]
fn displacement_controlled_increment_with_unloaded_free_dofs_certifies() {
    let (f, g) = (f_inscribed(), shear_modulus());
    let kappa1 = (g * 0.004 - C * f) / (2.0 * g + f * H);
    let mut an = Analysis::new(simple_shear_model()).unwrap();
    for to in [0.004, 2.0 * kappa1, 0.004, 0.006] {
        step_ok(&mut an, to);
    }
}

// ---------------------------------------------------------------------------------------------
// 2. The Hill cylinder unloads elastically.
// ---------------------------------------------------------------------------------------------

/// Unloading from p = 1.3 k is elastic, on the scene's own mesh.
///
/// Scene data (reference/hill-cylinder/scene.toml): Tresca k = 2e8 Pa, a = 0.1, b = 0.2, the load
/// factor is p / k. Elastic limit p_e = k (1 - a^2/b^2) = 0.75 k, collapse p_c = 2 k ln 2 =
/// 1.386 k. The scheduled factor 1.3 lies between them (plastic radius between 1.5 a and 1.75 a).
/// The elastic unloading by -p changes (s_theta - s_r)/2 by -(p/3)(b/r)^2, at the bore by
/// -(4/3) p; the loaded bore sits at +k, so reverse yielding needs (4/3) p - k > k, p > 1.5 k =
/// 2 p_e. At 1.3 k the bore's residual is k - 1.733 k = -0.733 k against the inscribed 64-gon's
/// strength k cos(pi/64) = 0.9988 k: a margin of 0.265 k (20 % of the load, far above the polygon
/// and T6 errors), and the Gauss points, inside the wall, have more.
///
/// So the step 1.3 -> 0 must (a) leave every condition inactive (StepRecord.active = 0, the
/// multipliers bit-for-bit unchanged), (b) change every point's stress by exactly the same mesh's
/// elastic response to -1.3 (the same model with `law = None`, one step to -1.3).
///
/// Tolerance of (b): the unloading solves K du = q with q = -F_int(1.3), the elastic model
/// K du_e = -1.3 F_ref with the same K. They differ by r = F_int(1.3) - 1.3 F_ref, the out-of-
/// balance left by the 9 loading increments (round-off: each is certified and solved with
/// iterative refinement; asserted below 1e-12 relative, measured 5.2e-14), and by each solve's
/// own round-off (a few eps). Perturbation theory bounds the relative change of du by
/// cond(K) (|r| / |F| + 10 eps); the stresses D B du follow with the same factor on the elastic
/// stress scale max |s_e|. cond(K) is estimated by 200 power and inverse iterations (measured
/// 2.7e4 on this graded T6 mesh), so the tolerance is 3e-9 k (measured error 1.6e-13 k), while any plastic
/// correction in the unloading would be a fraction of k.
#[test]
fn hill_cylinder_unloads_elastically() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/hill-cylinder/scene.toml");
    let scene = Scene::read(&path).unwrap();
    let bench = scene.benchmark.as_ref().unwrap();
    let get = |name: &str| bench.get(name).and_then(|v| v.as_float()).unwrap();
    let (a, b) = (get("inner_radius"), get("outer_radius"));
    let k = scene.material[0].plastic.unwrap().cohesion;
    let p_e = 1.0 - a * a / (b * b);
    let p_c = 2.0 * (b / a).ln();
    let load = 1.3;
    assert!(p_e < load && load < p_c && load < 2.0 * p_e);
    assert!(scene.load.factors.contains(&load));

    let (_, model) = scene.build(&path).unwrap();
    let mut elastic = model.clone();
    for p in &mut elastic.points {
        p.law = None;
    }
    let settings = SolverSettings::default();
    let mut an = Analysis::new(model).unwrap();
    for &f in scene.load.factors.iter().filter(|&&f| f <= load) {
        let r = an.step(f, &settings);
        assert!(r.ok(), "{r:?}");
    }
    assert_eq!(an.factor, load);
    let yielded = an
        .model
        .points
        .iter()
        .filter(|p| p.law.as_ref().unwrap().accumulated.iter().any(|&l| l > 0.0))
        .count();
    assert!(yielded > 0, "no point yielded at p = {load} k");
    // The loading's out-of-balance on the free dofs (relative to the load).
    let fint = an.internal_force();
    let map = &an.stiffness.map;
    let (mut res, mut mag) = (0.0f64, 0.0f64);
    for (g, fr) in map.free.iter().enumerate() {
        if fr.is_some() {
            res += (fint[g] - load * an.model.load[g]).powi(2);
            mag += (load * an.model.load[g]).powi(2);
        }
    }
    let (res, mag) = (res.sqrt(), mag.sqrt());
    let cond = condition_estimate(&an.stiffness);
    let before: Vec<DVector<f64>> = an.model.points.iter().map(|p| p.stress.clone()).collect();
    let kappa: Vec<DVector<f64>> = an
        .model
        .points
        .iter()
        .map(|p| p.law.as_ref().unwrap().accumulated.clone())
        .collect();

    let r = an.step(0.0, &settings);
    assert!(r.ok(), "{r:?}");
    assert_eq!(r.active, 0, "the unloading step yielded: {r:?}");
    for (p, k0) in an.model.points.iter().zip(&kappa) {
        assert_eq!(&p.law.as_ref().unwrap().accumulated, k0);
    }

    let mut ea = Analysis::new(elastic).unwrap();
    let r = ea.step(-load, &settings);
    assert!(r.ok() && r.conditions == 0, "{r:?}");
    let (mut worst, mut residual, mut scale) = (0.0f64, 0.0f64, 0.0f64);
    for ((p, s0), pe) in an.model.points.iter().zip(&before).zip(&ea.model.points) {
        let ds = &p.stress - s0;
        worst = worst.max((&ds - &pe.stress).abs().max());
        residual = residual.max(p.stress.abs().max());
        scale = scale.max(pe.stress.abs().max());
    }
    // The largest yield value after unloading, in units of 2 k (a . s = 2 tau for Tresca).
    let margin = an
        .model
        .points
        .iter()
        .map(|p| p.yield_values().unwrap().max() / (2.0 * k))
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "hill unloading: {yielded} yielded points, out-of-balance {:.2e} of the load, cond(K) \
         {cond:.3e}, elastic stress scale {:.3} k, |ds - ds_elastic| / k = {:.2e}, max \
         residual stress / k = {:.3}, max f / 2k = {:.4}",
        res / mag,
        scale / k,
        worst / k,
        residual / k,
        margin
    );
    assert!(res / mag <= 1e-12, "out-of-balance {:e}", res / mag);
    let tol = cond * (res / mag + 10.0 * f64::EPSILON) * scale;
    assert!(
        worst <= tol,
        "|ds - ds_elastic| = {worst:e} Pa, tolerance {tol:e} Pa"
    );
    // Not a trivial comparison: the residual stresses are a sizeable fraction of k.
    assert!(residual > 0.3 * k, "residual stress {residual:e}");
    // Hill's margin at the bore, 0.265 k, is a lower bound for the Gauss points inside the wall.
    assert!(margin < -0.25, "largest yield value {margin} (2 k)");
}

/// cond_2(K) from 200 power iterations (largest eigenvalue) and 200 inverse iterations (smallest),
/// Rayleigh quotients of a deterministic start vector.
fn condition_estimate(k: &Stiffness) -> f64 {
    let n = k.map.nfree;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let start: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 * 0.37).collect();
    let iterate = |op: &dyn Fn(&[f64]) -> Vec<f64>| {
        let mut x = start.clone();
        let mut rayleigh = 0.0;
        for _ in 0..200 {
            let nx = dot(&x, &x).sqrt();
            x.iter_mut().for_each(|v| *v /= nx);
            let y = op(&x);
            rayleigh = dot(&x, &y);
            x = y;
        }
        rayleigh
    };
    let largest = iterate(&|x| k.apply(x));
    let inverse_largest = iterate(&|x| k.solve(x));
    largest * inverse_largest
}

// ---------------------------------------------------------------------------------------------
// 3. Flow rule and hardening matrix at material level.
// ---------------------------------------------------------------------------------------------

fn mc(phi: f64, psi: f64, polygon: Polygon, hardening: f64) -> MohrCoulomb {
    MohrCoulomb {
        cohesion: 0.2,
        friction_angle: phi,
        dilatancy_factor: psi,
        planes: P,
        polygon,
        hardening,
    }
}

/// psi = 0 at phi = 30 deg: tan(psi_a) = 0, sin(psi_a) = 0, so b_x + b_y = (cos th + 0) +
/// (0 - cos th) = 0 on every plane, exactly (the same double cos th added and subtracted: 1e-16
/// allows one rounding of |cos th| <= 1), while the yield planes keep a_x + a_y = 2 f sin 30 =
/// f (dilatant: the check can fail).
#[test]
fn zero_dilatancy_flow_has_no_volume_change() {
    for polygon in [Polygon::Inscribed, Polygon::Circumscribed] {
        let law = mc(30.0, 0.0, polygon, 0.0).law();
        let f = polygon_factor(polygon);
        for k in 0..P {
            let vol = law.b[(k, 0)] + law.b[(k, 1)];
            assert!(
                vol.abs() <= 1e-16,
                "{polygon:?} plane {k}: b_x + b_y = {vol:e}"
            );
            let ga = law.a[(k, 0)] + law.a[(k, 1)];
            assert!((ga - f).abs() <= 1e-15, "{polygon:?} plane {k}: {ga}");
        }
    }
}

/// psi = 0.5 at phi = 30 deg: tan(psi_a) = 0.5 tan 30 = 1 / (2 sqrt 3), so sin(psi_a) =
/// x / sqrt(1 + x^2) = 1 / sqrt(13) = 0.2773501, and (b_x + b_y)/2 = f / sqrt(13): 0.2749773
/// inscribed (f = cos(pi/24), the same factor as the yield planes in src/material.rs), 0.2773501 circumscribed. The deviatoric part of b is a's: b_x - b_y =
/// a_x - a_y = 2 cos th, b_xy = a_xy = 2 sin th. Tolerance 1e-15: the sum (cos th + s f) + (s f -
/// cos th) rounds twice on numbers <= 1.3 (3e-16), sin(atan(.)) vs 1/sqrt(13) one more ulp.
#[test]
fn partial_dilatancy_has_the_reduced_mean_flow() {
    for polygon in [Polygon::Inscribed, Polygon::Circumscribed] {
        let law = mc(30.0, 0.5, polygon, 0.0).law();
        let f = polygon_factor(polygon);
        let expected = f / 13f64.sqrt();
        for k in 0..P {
            let mean = 0.5 * (law.b[(k, 0)] + law.b[(k, 1)]);
            assert!(
                (mean - expected).abs() <= 1e-15,
                "{polygon:?} plane {k}: (b_x + b_y)/2 = {mean:.16}, expected {expected:.16}"
            );
            let dev_b = law.b[(k, 0)] - law.b[(k, 1)];
            let dev_a = law.a[(k, 0)] - law.a[(k, 1)];
            assert!((dev_b - dev_a).abs() <= 1e-15, "plane {k}");
            assert_eq!(law.b[(k, 2)], law.a[(k, 2)], "plane {k}");
        }
    }
}

/// phi = 0: tan(psi_a) = psi tan 0 = 0 = tan(phi), so b = a exactly for every psi (and M stays
/// symmetric).
#[test]
fn tresca_flow_is_associated_for_any_psi() {
    for psi in [0.0, 0.25, 0.5, 1.0] {
        for polygon in [Polygon::Inscribed, Polygon::Circumscribed] {
            let law = mc(0.0, psi, polygon, 0.0).law();
            assert_eq!(law.a, law.b, "psi = {psi}, {polygon:?}");
        }
    }
}

/// Hardening: t_kl = 2 cos(phi) f H for all k, l (isotropic: a multiplier on any plane raises
/// every plane's k by the same amount), p x p; t = 0 without hardening; and k_j = 2 c cos(phi) f.
/// At phi = 30 deg, H = 1e3: 2 cos 30 = sqrt 3, so t = sqrt(3) f 1e3 = 1717.2546 inscribed,
/// 1732.0508 circumscribed; at phi = 0: 2 f H. Tolerance 4 eps relative (cos of a converted
/// angle and two products, each one rounding).
#[test]
fn hardening_matrix_is_uniform() {
    let h = 1.0e3;
    for (phi, two_cos) in [
        (30.0, 3f64.sqrt()),
        (0.0, 2.0),
        (40.0, 2.0 * 0.766_044_443_118_978),
    ] {
        for polygon in [Polygon::Inscribed, Polygon::Circumscribed] {
            let f = polygon_factor(polygon);
            let law = mc(phi, 1.0, polygon, h).law();
            assert_eq!((law.t.nrows(), law.t.ncols()), (P, P));
            let expected = two_cos * f * h;
            for v in law.t.iter() {
                assert!(
                    rel(*v, expected) <= 4.0 * f64::EPSILON,
                    "phi = {phi}, {polygon:?}: t = {v:.16e}, expected {expected:.16e}"
                );
            }
            let k_expected = 0.2 * two_cos * f;
            for v in law.k.iter() {
                assert!(rel(*v, k_expected) <= 4.0 * f64::EPSILON, "k = {v}");
            }
            let none = mc(phi, 1.0, polygon, 0.0).law();
            assert!(none.t.iter().all(|&v| v == 0.0));
        }
    }
}
