//! The solver variants of the work-precision study (`epcontact bench`, src/perf/) solve the same
//! discrete conditions: `fast` (screening, lazy columns of M, cached K^-1 Phi, warm starts,
//! continued passes) must give the displacements and stresses of `paper` (every condition, M in
//! full, cold Lemke) to 1e-9 relative (issue #6). Both are exact solutions of the same LCPs, so
//! the measured difference is round-off (footing 1.2e-14 in u, 2.5e-14 in stress; Hertz, whose
//! penalty springs make K ill-conditioned, 1.6e-11 and 3.2e-11); 1e-9 is the bar.

use epcontact::perf::runs::{build, level_scene, Solver, Study, Variant};
use epcontact::scene::Scene;
use epcontact::stepping::{Analysis, SolverSettings, StepRecord};
use std::path::Path;

/// The state after the study scene's schedule at cell scale `s` with `variant`: displacements
/// and the stress of every point, one after the other.
fn final_state(study: Study, s: f64, variant: Variant) -> (Vec<f64>, Vec<f64>) {
    let Solver::Lcp(settings) = variant.solver() else {
        panic!("{} is not an LCP variant", variant.name());
    };
    let (u, stress, _) = final_state_with(study, s, &settings);
    (u, stress)
}

/// [`final_state`] with the given settings, and the increments' records.
fn final_state_with(
    study: Study,
    s: f64,
    settings: &SolverSettings,
) -> (Vec<f64>, Vec<f64>, Vec<StepRecord>) {
    let path = Path::new("reference").join(study.id()).join("scene.toml");
    let scene = level_scene(&Scene::read(&path).expect("scene"), study, s);
    let (model, _) = build(&scene, &path, study).expect("model");
    let mut an = Analysis::new(model).expect("analysis");
    for &f in &scene.load.factors {
        let rec = an.step(f, settings);
        assert!(rec.ok(), "{}: {rec:?}", study.id());
    }
    let stress = an
        .model
        .points
        .iter()
        .flat_map(|p| p.stress.iter().copied())
        .collect();
    (an.u, stress, an.history)
}

/// max |a - b| / max |a|.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Asserts that `settings` give `paper`'s final displacements and stresses to 1e-9; returns
/// the increments' records.
fn assert_as_paper(study: Study, s: f64, settings: &SolverSettings) -> Vec<StepRecord> {
    assert_as(&final_state(study, s, Variant::Paper), study, s, settings)
}

/// [`assert_as_paper`] against `paper`'s final state already computed.
fn assert_as(
    (u_paper, s_paper): &(Vec<f64>, Vec<f64>),
    study: Study,
    s: f64,
    settings: &SolverSettings,
) -> Vec<StepRecord> {
    let (u, stress, history) = final_state_with(study, s, settings);
    let du = relative_difference(u_paper, &u);
    let ds = relative_difference(s_paper, &stress);
    assert!(
        du <= 1e-9 && ds <= 1e-9,
        "{} x{s}: u {du:e}, stress {ds:e}",
        study.id()
    );
    history
}

#[test]
fn fast_gives_the_paper_variants_displacements_and_stresses() {
    let Solver::Lcp(fast) = Variant::Fast.solver() else {
        panic!("fast is an LCP variant");
    };
    // The study's coarsest footing (104 dofs, plastic to collapse) and Hertz level (contact).
    for (study, s) in [(Study::Footing, 0.25), (Study::Hertz, 0.25)] {
        assert_as_paper(study, s, &fast);
    }
}

/// `fast` with Lemke's basis held as the sparse factor of its bordered block on every LCP
/// (`bordered_basis_from` = 0; the default uses it from 500 rows, above the LCPs of these
/// coarse levels) gives `paper`'s displacements and stresses to the same 1e-9 on the footing
/// (associated flow, C = Phi^T, so every LCP is offered that path, `lcp::lemke_bordered`), and
/// every pass solved on it: none fell back to the dense path, which would give the same
/// answer and hide a failure of the path (checked pivot for pivot by that module's tests).
///
/// The same with Lemke's start predicted by the interior-point iteration on every LCP
/// (`interior_prediction_from` = 0; the default from 2,000 rows): the same answers, and the
/// prediction was Lemke's start in most of the passes (it runs in the first pass and in a later
/// one that added more than 0.5 % of its rows, and is dropped only when its set does not
/// factor or Lemke's path from it does not end in a certified solution).
#[test]
fn the_bordered_basis_gives_the_paper_variants_displacements_and_stresses() {
    for s in [0.25, 0.5] {
        let paper = final_state(Study::Footing, s, Variant::Paper);
        for interior in [None, Some(0)] {
            let bordered = SolverSettings {
                bordered_basis_from: Some(0),
                interior_prediction_from: interior,
                ..SolverSettings::default()
            };
            let history = assert_as(&paper, Study::Footing, s, &bordered);
            for r in &history {
                assert_eq!(r.bordered_passes, r.passes, "x{s} increment {}", r.step);
                assert!(r.fallbacks.is_empty(), "x{s}: {:?}", r.fallbacks);
            }
            let passes: usize = history.iter().map(|r| r.passes).sum();
            let predicted: usize = history.iter().map(|r| r.interior_passes).sum();
            let iterations: usize = history.iter().map(|r| r.interior_iterations).sum();
            if interior.is_none() {
                assert_eq!((predicted, iterations), (0, 0), "x{s}");
            } else {
                assert!(
                    2 * predicted > passes && iterations >= predicted,
                    "x{s}: {predicted} of {passes} passes predicted, {iterations} iterations"
                );
            }
        }
    }
}
