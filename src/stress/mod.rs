//! `epcontact stress`: numerical stability sweeps (issue 7). Each sweep varies one thing that
//! strains the method (degenerate and adversarial LCPs, units, near-incompressibility, step size,
//! penalty stiffness, mesh distortion, non-associated flow, random models), checks the properties
//! that must hold, and records where the limits are. Every sweep writes
//! `reports/stress/<name>.csv` and `<name>.png` and one line of `reports/stress/README.md`.
//!
//! The sweeps are plain functions with a size argument so that `tests/stress.rs` can assert the
//! same properties at small sizes. Everything runs single-threaded.

pub mod degenerate;
pub mod distortion;
pub mod incompressible;
pub mod loadstep;
pub mod murty;
pub mod penalty;
pub mod random;
pub mod ray;
pub mod units;

use crate::benchmark::Table;
use crate::lcp::LcpStatus;
use crate::report::figure::{draw_png, Figure};
use crate::report::format::write_atomic;
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The outcome of one sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// File stem under `reports/stress/`.
    pub name: String,
    /// The numbers (written as CSV).
    pub table: Table,
    /// The figure drawn from them.
    pub figure: Figure,
    /// One paragraph for the README: what held, where the limits are (numbers included).
    pub finding: String,
    /// Whether every property that must hold did hold (limits that are documented effects, such
    /// as locking, are not failures).
    pub held: bool,
}

/// Numeric code of an LCP status in the CSV tables: 0 solved, 1 ray, 2 pivot limit,
/// 3 numerical breakdown.
pub fn status_code(s: LcpStatus) -> f64 {
    match s {
        LcpStatus::Solved => 0.0,
        LcpStatus::RayTermination => 1.0,
        LcpStatus::PivotLimit => 2.0,
        LcpStatus::NumericalBreakdown => 3.0,
    }
}

/// The reference scene directory of the crate.
pub fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference")
}

/// Reads `reference/<id>/scene.toml`; returns the scene and its path.
pub fn reference_scene(id: &str) -> Result<(Scene, PathBuf), String> {
    let path = reference_dir().join(id).join("scene.toml");
    let scene = Scene::read(&path).map_err(|e| e.to_string())?;
    Ok((scene, path))
}

/// A small deterministic generator (SplitMix64): the library has no `rand` dependency, and the
/// sweeps must be reproducible run to run.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform integer in [a, b] (inclusive).
    pub fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.next_u64() % (b - a + 1) as u64) as usize
    }

    /// 10^U(a, b).
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        10f64.powf(self.range(a, b))
    }
}

/// Relative difference |a - b| / max(|a|, |b|) (0 when both are 0).
pub fn rel_diff(a: f64, b: f64) -> f64 {
    let s = a.abs().max(b.abs());
    if s == 0.0 {
        0.0
    } else {
        (a - b).abs() / s
    }
}

/// Writes one sweep's CSV and PNG.
pub fn write_sweep(dir: &Path, s: &Sweep) -> Result<(), String> {
    crate::report::write::write_table(dir, &s.table)?;
    draw_png(&s.figure, &dir.join(format!("{}.png", s.name))).map_err(|e| e.to_string())
}

type SweepFn = fn(bool) -> Result<Sweep, String>;

/// The sweeps in the priority order, each with its full / quick size switch.
pub const SWEEPS: &[(&str, SweepFn)] = &[
    ("degenerate LCPs", degenerate::sweep),
    ("Murty's exponential family", murty::sweep),
    ("units", units::sweep),
    ("near-incompressibility", incompressible::sweep),
    ("load-step size", loadstep::sweep),
    (
        "load-step size (footing limit load)",
        loadstep::footing_sweep,
    ),
    ("penalty stiffness", penalty::sweep),
    ("penalty stiffness (Hertz tubes)", penalty::hertz_sweep),
    ("mesh distortion", distortion::sweep),
    ("non-associated flow", ray::sweep),
    ("high friction", ray::friction_sweep),
    ("random models", random::sweep),
];

/// Runs the stress sweeps and writes `reports/stress/`.
pub fn run(reports: &Path, quick: bool) -> Result<(), String> {
    let dir = reports.join("stress");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut md = String::new();
    let _ = writeln!(md, "# Numerical stability sweeps (`epcontact stress`)\n");
    let _ = writeln!(
        md,
        "Generated by `make stress` (src/stress/); the properties marked *must hold* are also \
         asserted at small sizes in `tests/stress.rs`. Status codes in the CSVs: 0 solved, 1 ray, \
         2 pivot limit, 3 numerical breakdown.{}\n",
        if quick { " Quick (small) sizes." } else { "" }
    );
    let mut failed = Vec::new();
    for (title, f) in SWEEPS {
        let t0 = Instant::now();
        let s = f(quick).map_err(|e| format!("stress sweep '{title}': {e}"))?;
        write_sweep(&dir, &s)?;
        eprintln!(
            "stress: {title}: {} in {:.1} s",
            if s.held { "held" } else { "FAILED" },
            t0.elapsed().as_secs_f64()
        );
        if !s.held {
            failed.push(*title);
        }
        let _ = writeln!(
            md,
            "* **{title}** ([`{n}.csv`]({n}.csv), [`{n}.png`]({n}.png)): {}{}\n",
            if s.held {
                ""
            } else {
                "**A must-hold property FAILED.** "
            },
            s.finding,
            n = s.name
        );
    }
    let path = dir.join("README.md");
    write_atomic(&path, md.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "must-hold properties failed in: {} (see {})",
            failed.join(", "),
            path.display()
        ))
    }
}
