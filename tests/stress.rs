//! The numerical-stability properties of `epcontact stress` (src/stress/), asserted at small
//! sizes. The full sweeps (`make stress`) write reports/stress/.

use epcontact::lcp::LcpStatus;
use epcontact::mesh::generate::{Axis, Pattern};
use epcontact::stepping::{SolverSettings, StepRecord};
use epcontact::stress::{
    degenerate, distortion, incompressible, loadstep, murty, penalty, random, ray, reference_scene,
    units,
};
use proptest::prelude::*;

#[test]
fn degenerate_lcps_never_cycle_and_certify_or_say_why() {
    for c in degenerate::cases(true) {
        assert!(c.pass, "{c:?}");
    }
    // The largest sizes of the full sweep, one each.
    let big = [
        degenerate::duplicated(12, false, 19),
        degenerate::duplicated(12, true, 19),
        degenerate::planes(96, 1, 0),
        degenerate::planes(64, 2, 3),
        degenerate::identical_points(8),
        degenerate::ties(96, 0),
        degenerate::ties(96, 1),
    ];
    for c in &big {
        assert!(c.pass, "{c:?}");
        assert_eq!(c.status, LcpStatus::Solved);
        assert!(c.pivots <= c.m + 1, "{c:?}");
    }
    // No solution: the status says so.
    assert_eq!(degenerate::ties(24, 2).status, LcpStatus::RayTermination);
}

#[test]
fn contact_point_with_high_friction_opening_ends_on_a_ray_not_a_wrong_answer() {
    // A solution exists (the contact opens), but M is not copositive-plus for mu > 0: Lemke
    // with d = 1 ends on a secondary ray from mu = 2 on (checked in exact arithmetic).
    let lo = degenerate::contact(1.0, 2);
    assert_eq!(lo.status, LcpStatus::Solved);
    assert!(lo.error <= degenerate::ANSWER_TOL, "{lo:?}");
    let hi = degenerate::contact(10.0, 2);
    assert_eq!(hi.status, LcpStatus::RayTermination, "{hi:?}");
    assert!(hi.pass);
}

#[test]
fn murty_family_is_exponential_and_the_limit_stops_it() {
    for r in murty::rows(12, &[30, 60]) {
        assert!(murty::row_holds(&r), "n = {}: {:?}", r.n, r.default);
    }
}

#[test]
fn units_do_not_change_dimensionless_results() {
    for (id, names, si, mm) in units::compare(true).unwrap() {
        for (k, name) in names.iter().enumerate() {
            let d = if *name == "l2_error" {
                (si[k] - mm[k]).abs()
            } else {
                epcontact::stress::rel_diff(si[k], mm[k])
            };
            assert!(
                d <= units::UNITS_TOL,
                "{id} {name}: {} vs {} ({d:e})",
                si[k],
                mm[k]
            );
        }
    }
}

#[test]
fn near_incompressibility_locks_t3_but_not_t6_and_always_certifies() {
    let (base, _) = reference_scene("lame-cylinder").unwrap();
    let t3 = incompressible::lame_mesh(&base, 4, Pattern::Diagonal);
    let t6 = incompressible::lame_mesh(&base, 4, Pattern::Quadratic);
    let (_, u3, ok3) = incompressible::lame_error(&t3, 0.4999).unwrap();
    let (_, u6, ok6) = incompressible::lame_error(&t6, 0.4999).unwrap();
    assert!(ok3 && ok6);
    assert!(u3 < 0.5, "T3 must show locking: u(a) / exact = {u3}");
    assert!((u6 - 1.0).abs() < 1e-2, "T6 u(a) / exact = {u6}");
}

#[test]
fn load_step_size_changes_the_final_state_by_less_than_the_facet_resolution() {
    let (scene, _) = reference_scene("hill-cylinder").unwrap();
    let one = loadstep::run_steps(&scene, 1).unwrap();
    let five = loadstep::run_steps(&scene, 5).unwrap();
    assert!(one.ok && five.ok);
    let k = 2.0e8;
    let facet = 1.0 - (std::f64::consts::PI / 64.0).cos();
    assert!(loadstep::stress_difference(&one, &five, k) <= 2.0 * facet);
    assert!(epcontact::stress::rel_diff(one.u_b, five.u_b) <= 1e-4);
    assert_eq!(one.rho, five.rho);
}

#[test]
fn penalty_results_are_honest_up_to_1e10() {
    let (scene, _) = reference_scene("patch-block-contact").unwrap();
    for &r in &penalty::ratios(true) {
        for mu in [0.0, 0.3] {
            let x = penalty::run(&scene, r, mu).unwrap();
            assert!(x.record.ok(), "E_n/E = {r:e}, mu = {mu}: {:?}", x.record);
            assert!(penalty::honest(&x), "E_n/E = {r:e}, mu = {mu}: {x:?}");
        }
    }
    // Convergence to the exact contact like 1 / E_n while conditioning allows.
    let a = penalty::run(&scene, 1.0, 0.0).unwrap();
    let b = penalty::run(&scene, 1e4, 0.0).unwrap();
    let ea = epcontact::stress::rel_diff(a.plate, a.plate_limit);
    let eb = epcontact::stress::rel_diff(b.plate, b.plate_limit);
    assert!(eb < ea * 1e-3, "{ea:e} -> {eb:e}");
}

/// Found by this sweep and fixed: `StepRecord::certified` ignored the equilibrium residual, so a
/// step wrong by 16 % (E_n / E = 1e16 per m, K ill-conditioned) reported ok().
#[test]
fn penalty_beyond_conditioning_must_not_be_certified() {
    let (scene, _) = reference_scene("patch-block-contact").unwrap();
    let x = penalty::run(&scene, 1e16, 0.0).unwrap();
    assert!(penalty::honest(&x), "{x:?}");
}

#[test]
fn distorted_meshes_keep_the_patch_test_and_certify() {
    let (patch, _) = reference_scene("patch-block").unwrap();
    for pat in [Pattern::Diagonal, Pattern::Crossed, Pattern::Quadratic] {
        let (asp, dev, ok) = distortion::patch_case(&patch, 1000.0, pat).unwrap();
        assert!(ok && asp > 1000.0);
        assert!(dev <= distortion::PATCH_TOL, "{pat:?}: {dev:e}");
    }
    let (lame, _) = reference_scene("lame-cylinder").unwrap();
    let radial = Axis {
        from: 0.1,
        segments: vec![epcontact::mesh::generate::Segment {
            to: 0.2,
            cells: 8,
            ratio: 1.0 / 50.0,
        }],
    };
    let (_, e, ok, _) = distortion::lame_case(&lame, radial, 16, Pattern::Quadratic).unwrap();
    assert!(ok && e < 1e-2, "{e:e}");
}

/// The plastic scene on distorted meshes: the Hill cylinder graded 50 : 1 and skewed by 15 deg
/// keeps its plastic front to one element and its collapse pressure to 0.5 % (+ the push step);
/// the skew map really skews (smallest angle below the undistorted mesh's) and keeps r.
#[test]
fn distorted_hill_cylinder_keeps_its_limit_state() {
    let (hill, _) = reference_scene("hill-cylinder").unwrap();
    let graded = distortion::hill_case(&hill, Some(50.0), 0.0).unwrap();
    assert!(graded.holds() && graded.aspect > 25.0, "{graded:?}");
    let plain = distortion::hill_case(&hill, None, 0.0).unwrap();
    let skewed = distortion::hill_case(&hill, None, 15.0).unwrap();
    assert!(
        skewed.holds() && skewed.min_angle < plain.min_angle - 5.0,
        "{skewed:?}"
    );
    let map = distortion::hill_skew(0.1, 0.2, 15.0);
    for x in [
        [0.15, 0.0],
        [0.0, 0.12],
        [0.13, 0.11],
        [0.2 * 0.6, 0.2 * 0.8],
    ] {
        let y = map(x);
        assert!((x[0].hypot(x[1]) - y[0].hypot(y[1])).abs() < 1e-15);
    }
    assert!(map([0.15, 0.0]) == [0.15, 0.0] && (map([0.13, 0.11])[1] - 0.11).abs() > 1e-3);
    // The symmetry line theta = 90 deg, the bore and the outer surface stay where they are.
    for x in [[0.0, 0.15], [0.2 * 0.6, 0.2 * 0.8], [0.1 * 0.8, 0.1 * 0.6]] {
        let y = map(x);
        assert!(
            (y[0] - x[0]).abs() < 1e-15 && (y[1] - x[1]).abs() < 1e-15,
            "{x:?} -> {y:?}"
        );
    }
}

/// psi = 0, phi = 30 on a small footing: an increment that ends on a ray is retried in
/// sub-increments (`RAY_CUTS`); where none passes the ray the run stops cleanly. Every failed
/// attempt is a ray of a non-PSD M (no proof), the last record is one, and every record before
/// the first failure is certified.
#[test]
fn nonassociated_footing_stops_cleanly_on_a_ray() {
    let (scene, path) = reference_scene("prandtl-footing").unwrap();
    let sc = ray::small_footing(&scene, 30.0, 0.0);
    let r = epcontact::benchmark::prandtl::footing(&sc, &path, 1.0).unwrap();
    let last = r.history.last().unwrap();
    assert_eq!(last.status, LcpStatus::RayTermination);
    for h in r.history.iter().filter(|h| !h.ok()) {
        assert_eq!(h.status, LcpStatus::RayTermination, "{h:?}");
        assert!(!h.ray_proves_infeasible(), "{}", h.ray_meaning());
    }
    let first_failure = r.history.iter().position(|h| !h.ok()).unwrap();
    assert!(first_failure <= r.curve.len());
    assert!(r.history[..first_failure].iter().all(|h| h.ok()));
    assert!(r.failure.is_some());
}

#[test]
fn high_friction_model_runs_complete_or_stop_cleanly_with_their_history() {
    let cs = ray::friction_cases(true).unwrap();
    for c in &cs {
        assert!(ray::friction_holds(c), "{c:?}");
        if let Some(f) = &c.failed {
            assert_ne!(f.status, LcpStatus::Solved, "{f:?}");
            assert!(!f.involved.is_empty(), "the record names the points: {f:?}");
            assert_eq!(c.history.last().map(|h| h.step), Some(f.step));
        }
    }
    // The loop held mu = 0, 1 and 1e3 to a certified solve or a clean stop; frictionless, the
    // lift-off must solve, and mu = 1e3 must be in the quick set.
    assert!(cs.iter().any(|c| c.mu == 0.0 && c.failed.is_none()));
    assert!(cs.iter().any(|c| c.mu == 1e3));
}

#[test]
fn footing_limit_load_agrees_across_increment_counts() {
    let d = loadstep::footing_settlement().unwrap();
    let runs: Vec<_> = [1, 5, 20]
        .iter()
        .map(|&n| loadstep::footing_steps(n, d).unwrap())
        .collect();
    let facet = loadstep::footing_facet().unwrap();
    let finest = &runs[2];
    for r in &runs {
        assert!(
            loadstep::footing_agrees(r, finest, facet),
            "{r:?} vs {finest:?}, facet {facet}"
        );
    }
}

#[test]
fn hertz_penalty_is_honest_and_converges_to_exact_contact() {
    let (scene, path) = penalty::hertz_scene(true).unwrap();
    let exact = penalty::hertz_exact(&scene, &path).unwrap();
    let mut steps = Vec::new();
    for &r in &penalty::ratios(true) {
        steps.extend(penalty::hertz_run(&scene, &path, r).unwrap());
    }
    for s in &steps {
        assert!(s.record.ok(), "{s:?}");
        assert!(penalty::hertz_honest(s), "{s:?}");
    }
    for &(p, b, last) in &exact.loads {
        let at: Vec<_> = steps.iter().filter(|s| s.load == p).collect();
        let (conv, order) = penalty::hertz_converges(&at, (b, last), exact.h);
        assert!(conv, "P = {p}: order {order}, {at:?} vs b {b}, last {last}");
    }
}

/// Every certified increment passes the independent check (yield against k rebuilt from the
/// material and the accumulated multipliers, equilibrium), and the check is not passed by
/// failing: at least `random::MIN_COMPLETED_SHARE` of the cases reach their last increment
/// certified (measured: 9 of 15; the floor, 1/2, allows 8).
#[test]
fn random_models_certify_or_say_why() {
    let (all, bad) = random::run_cases(1, 15);
    assert!(bad.is_empty(), "{bad:?}");
    for c in &all {
        assert!(c.pass, "{c:?}");
    }
    let (cases, done) = random::completed(&all);
    assert_eq!(cases, 15);
    assert!(
        done as f64 >= random::MIN_COMPLETED_SHARE * cases as f64,
        "only {done} of {cases} random cases reached their last increment"
    );
    // Certified plastic increments are among the checked ones, so the rebuilt k is exercised
    // at yield (measured: seeds 2, 5, 6, 7 and 8, perfectly plastic).
    assert!(all.iter().any(|c| c.ok && c.yielded > 0), "no case yields");
}

/// The hardening part of the rebuilt k (k = 2 cos(phi) f (c + H sum dl)), on random models
/// with hardening that yield and complete (seeds from 1-200; measured: 24, 13, 8 and 45
/// yielded points at their last increments).
#[test]
fn random_hardening_models_yield_on_k_from_the_material() {
    for seed in [16, 22, 30, 44] {
        let m = random::random_scene(seed).material[0].plastic.unwrap();
        assert!(m.hardening > 0.0, "seed {seed}");
        let steps = random::run_case(seed).unwrap();
        let last = steps.last().unwrap();
        assert!(last.ok && last.step == last.increments, "{last:?}");
        assert!(last.yielded > 0, "{last:?}");
        for c in &steps {
            assert!(c.pass, "{c:?}");
        }
    }
}

/// Found by the property below. 261447: a near-rigid motion (one roller and one frictional
/// contact) made max |du| so large against the strains that the global feasibility scale passed
/// a state whose recovered stresses violated a yield plane by half the stress scale; the local
/// check (`SolverSettings::local_feasibility_tolerance`) refuses it. 353377: 4 T3 loaded past
/// collapse ended an increment with multipliers 1e5 times the yield strain, and both scales of
/// v, made of those terms, passed a friction condition exceeded by 14 % of its bound; the
/// state check (`SolverSettings::state_tolerance`) refuses it.
#[rstest::rstest]
#[case(261447)]
#[case(353377)]
fn random_model_is_not_falsely_certified(#[case] seed: u64) {
    let steps = random::run_case(seed).unwrap();
    assert!(steps.iter().any(|c| !c.ok), "{steps:?}");
    for c in &steps {
        assert!(c.pass, "{c:?}");
    }
}

/// The gate runs the property on a fixed RNG seed, so that `make test` is reproducible;
/// `PROPTEST_RNG_SEED=<u64>` runs it on another, `PROPTEST_RNG_SEED=random` on a fresh one (and
/// `make stress` sweeps seeds 1-200).
fn property_seed() -> proptest::test_runner::RngSeed {
    match std::env::var_os("PROPTEST_RNG_SEED") {
        Some(_) => ProptestConfig::default().rng_seed,
        None => proptest::test_runner::RngSeed::Fixed(1),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, rng_seed: property_seed(), ..ProptestConfig::default() })]
    #[test]
    fn random_model_property(seed in 1000u64..1_000_000) {
        // A model that cannot be built (no free dof, singular K) is an input error, not a step.
        if let Ok(steps) = random::run_case(seed) {
            for c in steps {
                prop_assert!(c.pass, "{:?}", c);
            }
        }
    }
}

/// Found by this sweep and fixed: a crossed annulus cell thinner than the arc's sagitta put its
/// centre node (the map of the parameter midpoint) beyond the outer chord; the inverted triangle
/// was silently reversed, the elements overlapped and `Mesh::check` passed. The centre is now the
/// corners' centroid and inversions are no longer reversed.
#[test]
fn crossed_annulus_cells_must_not_overlap() {
    use epcontact::mesh::generate::annular_sector;
    let m = annular_sector(
        &Axis::uniform(0.1, 0.2, 64),
        &Axis::uniform(0.0, 90.0, 4),
        Pattern::Crossed,
    )
    .unwrap();
    let area: f64 = m
        .elements
        .iter()
        .map(|e| {
            let x: Vec<[f64; 2]> = e.nodes.iter().map(|&n| m.nodes[n]).collect();
            ((x[1][0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]))
                .abs()
                / 2.0
        })
        .sum();
    let exact = std::f64::consts::FRAC_PI_4 * (0.2f64.powi(2) - 0.1f64.powi(2));
    // The chords cut off a little: the mesh area must be slightly below the annulus's.
    assert!(
        area <= exact,
        "mesh area {area} > annulus {exact}: elements overlap"
    );
}

/// Associated flow past collapse: the Hill cylinder pushed from 1.0 k to 1.5 k (above 2 ln 2 k)
/// ends on a ray whose M is positive semidefinite, so the record calls the ray a proof and no
/// covering restart is spent on it; the state stays at the last solved load.
#[test]
fn associated_collapse_ray_is_a_proof() {
    let (scene, path) = reference_scene("hill-cylinder").unwrap();
    let (_, model) = scene.build(&path).unwrap();
    let mut an = epcontact::stepping::Analysis::new(model).unwrap();
    let st = SolverSettings::default();
    assert!(an.step(1.0, &st).ok());
    let r = an.step(1.5, &st);
    assert_eq!(r.status, LcpStatus::RayTermination);
    let s = r.spectrum.expect("spectrum of a small LCP");
    assert!(s.is_psd(), "{s:?}");
    assert_eq!(r.restarts, 0);
    assert!(r.ray_meaning().contains("proves"), "{}", r.ray_meaning());
    assert!(r.ray_proves_infeasible());
    assert_eq!(an.factor, 1.0);
    // Increment cutting is for rays that prove nothing: this one is not cut.
    let cutting = SolverSettings { ray_cuts: 4, ..st };
    let history = an.history.len();
    let (r, cuts) = an.step_cutting(1.5, &cutting);
    assert_eq!((r.status, cuts), (LcpStatus::RayTermination, 0));
    assert_eq!(an.history.len(), history + 1);
    assert_eq!(an.factor, 1.0);
}

/// The Hill cylinder to 1.3 k with `a` and with `b`: the same displacements to round-off (the
/// same LCPs, solved along other paths), and at least one increment of `a` with more than one
/// screening pass (where the continuation of the passes acts). Returns both histories.
fn same_hill_path(a: &SolverSettings, b: &SolverSettings) -> [Vec<StepRecord>; 2] {
    let (scene, path) = reference_scene("hill-cylinder").unwrap();
    let run = |st: &SolverSettings| {
        let (_, model) = scene.build(&path).unwrap();
        let mut an = epcontact::stepping::Analysis::new(model).unwrap();
        for f in [0.8, 1.0, 1.2, 1.3] {
            assert!(an.step(f, st).ok(), "{st:?}, factor {f}");
        }
        (an.u, an.history)
    };
    let ((ua, ha), (ub, hb)) = (run(a), run(b));
    let passes = ha.iter().map(|h| h.passes).max().unwrap_or(0);
    assert!(passes > 1, "{passes}");
    let scale = ua.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = ua
        .iter()
        .zip(&ub)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(
        scale > 0.0 && diff <= 1e-12 * scale,
        "diff {diff:e} of {scale:e}"
    );
    [ha, hb]
}

/// Each shortcut of the default (`fast`) path, switched off, changes no result:
/// * the column cache: K^-1 Phi reused across passes and increments, or solved again in each
///   increment (only the columns' source differs);
/// * the extrapolated screening: the state predicted from the last increment, or the elastic
///   trial (only which conditions enter the first pass);
/// * lazy columns: M's columns formed when Lemke reads them, or M in full (the same entries by
///   the same arithmetic);
/// * the continuation of the screening passes from the last pass's basis, or a warm start of
///   every pass from the last pass's active set.
///
/// Where the increment records show it (`witness`), the shortcut must have acted: the LCP rows
/// or the formed columns differ between the two runs. The column cache and the continuation
/// change only how K^-1 Phi and the start basis are computed (here even the pivots agree: the
/// continued basis is the one the warm start factors when no basic multiplier is zero).
type Witness = Option<fn(&StepRecord) -> usize>;
const ROWS: Witness = Some(|h| h.in_lcp);
const FORMED: Witness = Some(|h| h.formed_columns);
#[rstest::rstest]
#[case::column_cache(|s: &mut SolverSettings| s.cache_columns = false, None)]
#[case::extrapolated_screening(|s: &mut SolverSettings| s.extrapolated_screening = false, ROWS)]
#[case::lazy_columns(|s: &mut SolverSettings| s.lazy_columns = false, FORMED)]
#[case::pass_continuation(|s: &mut SolverSettings| s.continue_passes = false, None)]
fn shortcut_changes_no_result(#[case] off: fn(&mut SolverSettings), #[case] witness: Witness) {
    let on = SolverSettings::default();
    let mut other = on.clone();
    off(&mut other);
    let [a, b] = same_hill_path(&on, &other);
    if let Some(w) = witness {
        let (wa, wb): (Vec<usize>, Vec<usize>) =
            (a.iter().map(w).collect(), b.iter().map(w).collect());
        assert_ne!(wa, wb, "the shortcut did not act");
    }
}
