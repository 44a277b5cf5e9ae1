//! Golden reference data of a scene: `reference/<scene>/expected.toml` (analytic and paper
//! references, written by hand with their tolerance, its reason, the source and the requirement)
//! and `reference/<scene>/regression.toml` (values written only by `epcontact bless`), and the
//! comparison |x - ref| <= max(abs, rel |ref|).

use crate::benchmark::{Quantity, DIGITS};
use crate::report::format::{format_sig, round_sig, write_atomic};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Relative tolerance of every regression value: far above the run-to-run differences across
/// CPUs (about 1e-12, faer picks SIMD paths at run time) and the rounding to [`DIGITS`] digits,
/// far below any change of the method or the discretization.
pub const REGRESSION_REL: f64 = 1e-8;

/// The kind of a reference value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A closed-form solution.
    Analytic,
    /// A number published in the paper.
    Paper,
    /// A value produced by this code (`epcontact bless`), guarding against silent change.
    Regression,
}

impl Kind {
    /// The name used in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Analytic => "analytic",
            Kind::Paper => "paper",
            Kind::Regression => "regression",
        }
    }
}

/// One hand-written reference value with its metadata.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// Quantity name.
    pub name: String,
    /// Unit (SI), `1` for dimensionless.
    pub unit: String,
    /// `analytic` or `paper`.
    pub kind: Kind,
    /// Reference value.
    pub reference: f64,
    /// Relative tolerance.
    pub rel: f64,
    /// Absolute floor of the tolerance.
    #[serde(default)]
    pub abs: f64,
    /// Absolute floor of the regression check where the default does not fit. The default is
    /// `abs` for a quantity whose reference is zero (its digits are round-off, such as a patch
    /// test's error) and 0 otherwise (a physics floor such as a force tolerance in N/m says
    /// nothing about reproducibility). Set it to 0 for a reference-zero quantity whose value is
    /// physical, far above round-off.
    #[serde(default)]
    pub regression_abs: Option<f64>,
    /// Why this tolerance (from the discretization or the arithmetic).
    pub reason: String,
    /// Citation.
    pub source: String,
    /// The one-sentence requirement this check verifies.
    pub requirement: String,
}

/// `expected.toml`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectedFile {
    /// The references.
    #[serde(default)]
    pub quantity: Vec<Expected>,
}

/// One regression value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regression {
    /// Quantity name.
    pub name: String,
    /// The blessed value (rounded to [`DIGITS`] digits).
    pub value: f64,
    /// Absolute floor: the analytic check's floor (the round-off level of a quantity whose
    /// reference is zero), 0 otherwise.
    pub abs: f64,
}

/// `regression.toml`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegressionFile {
    /// The values.
    #[serde(default)]
    pub quantity: Vec<Regression>,
}

/// A scene's reference directory.
#[derive(Debug, Clone)]
pub struct References {
    /// `reference/<scene>`.
    pub dir: PathBuf,
    /// The hand-written references.
    pub expected: ExpectedFile,
    /// The blessed regression values.
    pub regression: RegressionFile,
}

/// One comparison, a row of `validation.csv`.
#[derive(Debug, Clone)]
pub struct Check {
    /// Scene id.
    pub scene: String,
    /// Quantity name.
    pub quantity: String,
    /// Reference kind.
    pub kind: Kind,
    /// Reference value.
    pub reference: f64,
    /// Computed value (rounded to [`DIGITS`]); NaN when the quantity was not produced.
    pub computed: f64,
    /// |x - ref| / |ref| (absolute when ref = 0).
    pub rel_error: f64,
    /// max(abs, rel |ref|) / |ref| (absolute when ref = 0).
    pub tolerance: f64,
    /// Passed.
    pub pass: bool,
}

fn read_toml<T: for<'de> Deserialize<'de> + Default>(
    path: &Path,
    required: bool,
) -> Result<T, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display())),
        Err(_) if !required => Ok(T::default()),
        Err(e) => Err(format!("{}: cannot read: {e}", path.display())),
    }
}

impl References {
    /// Reads `expected.toml` (required) and `regression.toml` (absent before the first bless).
    pub fn read(dir: &Path) -> Result<Self, String> {
        let expected: ExpectedFile = read_toml(&dir.join("expected.toml"), true)?;
        for q in &expected.quantity {
            if q.kind == Kind::Regression {
                return Err(format!(
                    "{}: quantity '{}': regression values live in regression.toml (written by `epcontact bless`)",
                    dir.join("expected.toml").display(),
                    q.name
                ));
            }
        }
        let regression = read_toml(&dir.join("regression.toml"), false)?;
        Ok(References {
            dir: dir.to_path_buf(),
            expected,
            regression,
        })
    }

    /// Checks that every hand-written reference gives its quantity in the unit the benchmark
    /// computes it in (a reference value in the wrong unit would be compared as if it were right).
    pub fn check_units(&self, computed: &[Quantity]) -> Result<(), String> {
        for e in &self.expected.quantity {
            if let Some(q) = computed
                .iter()
                .find(|q| q.name == e.name && q.unit != e.unit)
            {
                return Err(format!(
                    "{}: quantity '{}': unit '{}', but the benchmark computes it in '{}'; \
                     give the reference in '{}'",
                    self.dir.join("expected.toml").display(),
                    e.name,
                    e.unit,
                    q.unit,
                    q.unit
                ));
            }
        }
        Ok(())
    }

    /// Compares computed quantities with every reference. A reference whose quantity was not
    /// computed fails (never silently skipped); a computed quantity with no regression value
    /// fails too (run `epcontact bless`).
    pub fn compare(&self, scene: &str, computed: &[Quantity]) -> Vec<Check> {
        let value = |n: &str| {
            computed
                .iter()
                .find(|q| q.name == n)
                .map(|q| round_sig(q.value, DIGITS))
        };
        let mut out = Vec::new();
        for e in &self.expected.quantity {
            out.push(check(
                scene,
                &e.name,
                e.kind,
                e.reference,
                value(&e.name),
                e.rel,
                e.abs,
            ));
        }
        for q in computed {
            match self.regression.quantity.iter().find(|r| r.name == q.name) {
                Some(r) => out.push(check(
                    scene,
                    &r.name,
                    Kind::Regression,
                    r.value,
                    value(&r.name),
                    REGRESSION_REL,
                    r.abs,
                )),
                None => out.push(check(
                    scene,
                    &q.name,
                    Kind::Regression,
                    f64::NAN,
                    value(&q.name),
                    REGRESSION_REL,
                    0.0,
                )),
            }
        }
        for r in &self.regression.quantity {
            if !computed.iter().any(|q| q.name == r.name) {
                out.push(check(
                    scene,
                    &r.name,
                    Kind::Regression,
                    r.value,
                    None,
                    REGRESSION_REL,
                    r.abs,
                ));
            }
        }
        out
    }

    /// Rewrites `regression.toml` from the computed values (never touches `expected.toml`);
    /// returns a line per change.
    pub fn bless(&self, computed: &[Quantity]) -> Result<Vec<String>, String> {
        let mut changes = Vec::new();
        let mut file = RegressionFile::default();
        for q in computed {
            let value = round_sig(q.value, DIGITS);
            let abs = self
                .expected
                .quantity
                .iter()
                .find(|e| e.name == q.name)
                .map_or(0.0, |e| {
                    e.regression_abs
                        .unwrap_or(if e.reference == 0.0 { e.abs } else { 0.0 })
                });
            match self.regression.quantity.iter().find(|r| r.name == q.name) {
                Some(old) if old.value == value => {}
                Some(old) => changes.push(format!(
                    "{}: {} -> {}",
                    q.name,
                    format_sig(old.value, DIGITS),
                    format_sig(value, DIGITS)
                )),
                None => changes.push(format!("{}: new {}", q.name, format_sig(value, DIGITS))),
            }
            file.quantity.push(Regression {
                name: q.name.clone(),
                value,
                abs,
            });
        }
        for old in &self.regression.quantity {
            if !computed.iter().any(|q| q.name == old.name) {
                changes.push(format!("{}: removed", old.name));
            }
        }
        let text = format!(
            "# Regression values of this scene, written by `epcontact bless` (never by hand, never in CI).\n\
             # Checked at {REGRESSION_REL:e} relative with the absolute floor `abs`.\n\n{}",
            toml::to_string(&file).map_err(|e| e.to_string())?
        );
        let path = self.dir.join("regression.toml");
        write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(changes)
    }
}

fn check(
    scene: &str,
    quantity: &str,
    kind: Kind,
    reference: f64,
    computed: Option<f64>,
    rel: f64,
    abs: f64,
) -> Check {
    let computed = computed.unwrap_or(f64::NAN);
    let (rel_error, tolerance) = if reference == 0.0 {
        ((computed - reference).abs(), abs)
    } else {
        (
            (computed - reference).abs() / reference.abs(),
            abs.max(rel * reference.abs()) / reference.abs(),
        )
    };
    let pass = rel_error.is_finite() && rel_error <= tolerance;
    Check {
        scene: scene.to_string(),
        quantity: quantity.to_string(),
        kind,
        reference,
        computed,
        rel_error,
        tolerance,
        pass,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An analytic reference with no tolerance and no metadata.
    fn analytic(name: &str, unit: &str, reference: f64) -> Expected {
        Expected {
            name: name.into(),
            unit: unit.into(),
            kind: Kind::Analytic,
            reference,
            rel: 0.0,
            abs: 0.0,
            regression_abs: None,
            reason: String::new(),
            source: String::new(),
            requirement: String::new(),
        }
    }

    #[test]
    fn tolerance_rule() {
        let c = check("s", "q", Kind::Analytic, 2.0, Some(2.01), 0.01, 0.0);
        assert!(c.pass);
        let c = check("s", "q", Kind::Analytic, 2.0, Some(2.03), 0.01, 0.0);
        assert!(!c.pass);
        let c = check("s", "q", Kind::Analytic, 0.0, Some(1e-13), 0.0, 1e-12);
        assert!(c.pass);
        let c = check("s", "q", Kind::Analytic, 1.0, None, 1.0, 1.0);
        assert!(!c.pass, "a missing quantity never passes");
    }

    /// The regression floor: the analytic `abs` only for a zero reference (round-off digits),
    /// 0 for a physics floor of a nonzero reference, and `regression_abs` where it is given.
    #[test]
    fn bless_floor_rule() {
        let dir = std::env::temp_dir().join(format!("epcontact-bless-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let expected =
            |name: &str, reference: f64, abs: f64, regression_abs: Option<f64>| Expected {
                abs,
                regression_abs,
                ..analytic(name, "1", reference)
            };
        let refs = References {
            dir: dir.clone(),
            expected: ExpectedFile {
                quantity: vec![
                    expected("patch_error", 0.0, 1e-12, None),
                    expected("force", -5.0, 1.86, None),
                    expected("rise", 0.0, 0.005, Some(0.0)),
                ],
            },
            regression: RegressionFile::default(),
        };
        let computed: Vec<Quantity> = [("patch_error", 3e-16), ("force", -6.5), ("rise", 2.7e-3)]
            .iter()
            .map(|&(name, value)| Quantity {
                name: name.into(),
                value,
                unit: "1",
            })
            .collect();
        refs.bless(&computed).unwrap();
        let text = std::fs::read_to_string(dir.join("regression.toml")).unwrap();
        let file: RegressionFile = toml::from_str(&text).unwrap();
        let floors: Vec<f64> = file.quantity.iter().map(|r| r.abs).collect();
        assert_eq!(floors, [1e-12, 0.0, 0.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A reference in another unit than the benchmark's is an error that names both units; a
    /// quantity without a hand-written reference needs none.
    #[test]
    fn reference_units_must_match() {
        let refs = References {
            dir: PathBuf::from("reference/s"),
            expected: ExpectedFile {
                quantity: vec![analytic("force", "Pa", 1.0)],
            },
            regression: RegressionFile::default(),
        };
        let q = |name: &str, unit| Quantity {
            name: name.into(),
            value: 1.0,
            unit,
        };
        assert!(refs
            .check_units(&[q("force", "Pa"), q("other", "m")])
            .is_ok());
        let e = refs.check_units(&[q("force", "N/m")]).unwrap_err();
        assert!(
            e.contains("'force': unit 'Pa'") && e.contains("computes it in 'N/m'"),
            "{e}"
        );
    }
}
