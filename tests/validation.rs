//! The gate itself is tested: validation fails, naming the scene and the quantity, when a value
//! moves; and snapshots (insta) of each fast scene's summary, rounded to what the physics
//! tolerance allows (no timings), so a change to the numbers is never silent.

use epcontact::benchmark::Quantity;
use epcontact::reference::{Kind, References};
use epcontact::validate::run_scene;
use rstest::rstest;
use std::path::Path;

fn reference() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/reference"))
}

/// A perturbation of one computed value by 1e-6 relative (well above the 1e-8 regression
/// tolerance) fails the checks of exactly that quantity, and the check names the scene and the
/// quantity.
#[test]
fn a_perturbed_value_fails_validation() {
    let r = run_scene(reference(), "patch-block");
    let outcome = r.outcome.expect("patch-block runs");
    let refs = References::read(&reference().join("patch-block")).unwrap();
    assert!(refs
        .compare("patch-block", &outcome.quantities)
        .iter()
        .all(|c| c.pass));
    let perturbed: Vec<Quantity> = outcome
        .quantities
        .iter()
        .map(|q| Quantity {
            name: q.name.clone(),
            unit: q.unit,
            value: if q.name == "top_displacement" {
                q.value * (1.0 + 1e-6)
            } else {
                q.value
            },
        })
        .collect();
    let failed: Vec<_> = refs
        .compare("patch-block", &perturbed)
        .into_iter()
        .filter(|c| !c.pass)
        .collect();
    // Both checks of that quantity fail (its analytic tolerance is round-off, 1e-12), and
    // nothing else does.
    assert!(!failed.is_empty());
    for c in &failed {
        assert_eq!(
            (c.scene.as_str(), c.quantity.as_str()),
            ("patch-block", "top_displacement")
        );
    }
    assert!(failed.iter().any(|c| c.kind == Kind::Regression));
}

/// A quantity that disappears is a failure, never a silent skip.
#[test]
fn a_missing_quantity_fails() {
    let refs = References::read(&reference().join("patch-block")).unwrap();
    let checks = refs.compare("patch-block", &[]);
    assert!(!checks.is_empty() && checks.iter().all(|c| !c.pass));
}

/// Significant digits a relative tolerance allows: a value is stable to about -log10(tol).
fn digits(rel: f64) -> usize {
    if rel <= 0.0 {
        return 12;
    }
    ((-rel.log10()).floor() as usize).clamp(1, 12)
}

#[rstest]
#[case("patch-block")]
#[case("lame-cylinder")]
#[case("hill-cylinder")]
#[case("hertz-tubes")]
#[case("patch-block-contact")]
#[case("rock-specimen")]
#[case("prandtl-footing")]
fn scene_summary_snapshot(#[case] scene: &str) {
    let r = run_scene(reference(), scene);
    let outcome = r.outcome.expect("scene runs");
    let refs = References::read(&reference().join(scene)).unwrap();
    let mut lines = Vec::new();
    for e in &refs.expected.quantity {
        let q = outcome
            .quantities
            .iter()
            .find(|q| q.name == e.name)
            .expect("quantity computed");
        let text = if e.reference == 0.0 || q.value.abs() <= e.abs {
            format!("{}: within {:e} of {}", e.name, e.abs, e.reference)
        } else {
            format!(
                "{}: {:.*e} {}",
                e.name,
                digits(e.rel.max(e.abs / e.reference.abs())),
                q.value,
                e.unit
            )
        };
        lines.push(text);
    }
    lines.push(format!(
        "increments: {}, all certified: {}",
        outcome.history.len(),
        outcome.history.iter().all(|h| h.ok())
    ));
    insta::assert_yaml_snapshot!(scene, lines);
}
