//! The validation benchmarks: for each scene id, the code that runs the scene (and its
//! refinement series), computes the named quantities, and produces the tables and figures of the
//! report. One file per published benchmark.

pub mod hertz;
pub mod hill;
pub mod lame;
pub mod patch;
pub mod prandtl;
pub mod rock;

use crate::mesh::generate::Axis;
use crate::report::figure::{Figure, MeshPlot};
use crate::report::format::round_sig;
use crate::run::RunError;
use crate::scene::MeshSpec;
use crate::scene::{Scene, SceneError};
use crate::stepping::StepRecord;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Significant digits kept in every committed number (tables, figures, the validation CSV): the
/// regression tolerance (1e-8 relative) covers this rounding (5e-11) with room for the
/// run-to-run differences across CPUs (about 1e-12).
pub const DIGITS: u32 = 10;

/// A computed quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// Name (a contract: the reference files and the CSV use it).
    pub name: String,
    /// Value in SI units.
    pub value: f64,
    /// Its SI unit, `1` for a dimensionless value (what the report prints; an `expected.toml`
    /// entry must give the same).
    pub unit: &'static str,
}

/// A numeric table of the report (written as `reports/<scene>/<name>.csv`), rounded to [`DIGITS`].
#[derive(Debug, Clone)]
pub struct Table {
    /// File stem.
    pub name: String,
    /// Column names with units.
    pub header: Vec<String>,
    /// Rows, already rounded.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// A table; values are rounded on insertion so that figures drawn from it use the committed numbers.
    pub fn new(name: &str, header: &[&str]) -> Self {
        Table {
            name: name.to_string(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (rounded).
    pub fn push(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.header.len(),
            "table {}: row width",
            self.name
        );
        self.rows
            .push(row.iter().map(|&v| round_sig(v, DIGITS)).collect());
    }

    /// Points (x, y) of two columns, optionally filtered by a column value.
    pub fn series(&self, x: usize, y: usize, filter: Option<(usize, f64)>) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter(|r| filter.is_none_or(|(c, v)| r[c] == v))
            .map(|r| (r[x], r[y]))
            .collect()
    }
}

/// A figure of the report: a chart or a mesh plot, saved as `reports/<scene>/<name>.png`.
#[derive(Debug, Clone)]
pub enum Plot {
    /// A chart.
    Chart(Figure),
    /// Mesh plots side by side.
    Mesh(Vec<MeshPlot>),
}

/// A named figure with its caption.
#[derive(Debug, Clone)]
pub struct FigureOut {
    /// File stem.
    pub name: String,
    /// Caption: what the figure shows and what to look for.
    pub caption: String,
    /// The drawing.
    pub plot: Plot,
}

/// The certificate of one run of a benchmark (an analysis through its load schedule), summed
/// over its increments from their [`StepRecord`]s.
#[derive(Debug, Clone)]
pub struct RunCertificate {
    /// What the run is (e.g. "convergence: phi = 0, Inscribed, psi factor 1, T10, cells x 0.5").
    pub label: String,
    /// Increment records: every attempt, failed ones included.
    pub increments: usize,
    /// LCPs solved: screening passes over all increments.
    pub lcps: usize,
    /// Increments that are not solved and certified ([`StepRecord::ok`]).
    pub uncertified: usize,
    /// How the last increment ended when it is one of them (a run stopped at a ray, say).
    pub last_failed: Option<String>,
    /// Most pivots in one increment.
    pub max_pivots: usize,
    /// Over the certified increments: worst relative equilibrium residual, worst
    /// complementarity residual, smallest scaled condition value.
    pub worst: [f64; 3],
    /// LCPs that started on the bordered basis, and the fallbacks from it to the dense path.
    pub bordered: usize,
    /// See `bordered`.
    pub fallbacks: usize,
}

impl RunCertificate {
    /// The certificate of the run whose increments' records are `history`.
    pub fn of(label: impl Into<String>, history: &[StepRecord]) -> Self {
        let ok: Vec<&StepRecord> = history.iter().filter(|r| r.ok()).collect();
        let last_failed = history
            .last()
            .filter(|r| !r.ok())
            .map(|r| format!("{:?}", r.status));
        RunCertificate {
            label: label.into(),
            increments: history.len(),
            lcps: history.iter().map(|r| r.passes).sum(),
            uncertified: history.len() - ok.len(),
            last_failed,
            max_pivots: history.iter().map(|r| r.pivots).max().unwrap_or(0),
            worst: [
                ok.iter().map(|r| r.equilibrium).fold(0.0, f64::max),
                ok.iter().map(|r| r.complementarity).fold(0.0, f64::max),
                ok.iter()
                    .map(|r| r.feasibility)
                    .fold(f64::INFINITY, f64::min),
            ],
            bordered: history.iter().map(|r| r.bordered_passes).sum(),
            fallbacks: history.iter().map(|r| r.fallbacks.len()).sum(),
        }
    }

    /// "all", or which increments are not certified: failed attempts that later, smaller steps
    /// replaced (increment cutting, a bisection), and a failed last increment.
    pub fn certified(&self) -> String {
        let retried = self.uncertified - usize::from(self.last_failed.is_some());
        let mut parts = Vec::new();
        if retried > 0 {
            let s = if retried == 1 { "" } else { "s" };
            parts.push(format!(
                "{retried} failed attempt{s} retried in smaller steps"
            ));
        }
        if let Some(end) = &self.last_failed {
            parts.push(format!("the last ended as {end}"));
        }
        if parts.is_empty() {
            "all".to_string()
        } else {
            format!("all others; {}", parts.join("; "))
        }
    }
}

/// Everything a benchmark produces.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// The quantities compared with the references.
    pub quantities: Vec<Quantity>,
    /// Step records of the main run.
    pub history: Vec<StepRecord>,
    /// The certificate of every LCP run of the benchmark, the main one included.
    pub runs: Vec<RunCertificate>,
    /// Tables of the report.
    pub tables: Vec<Table>,
    /// Figures of the report.
    pub figures: Vec<FigureOut>,
    /// Paragraphs of the report (findings, assumptions, deviations from the paper).
    pub notes: Vec<String>,
}

impl Outcome {
    /// Keeps `history` as the main run's and records its certificate.
    pub fn main_run(&mut self, label: impl Into<String>, history: Vec<StepRecord>) {
        self.run(label, &history);
        self.history = history;
    }

    /// Records the certificate of a run ([`RunCertificate::of`]).
    pub fn run(&mut self, label: impl Into<String>, history: &[StepRecord]) {
        self.runs.push(RunCertificate::of(label, history));
    }

    /// Records a quantity in its SI unit (`1` for a dimensionless one).
    pub fn quantity(&mut self, name: &str, value: f64, unit: &'static str) {
        self.quantities.push(Quantity {
            name: name.to_string(),
            value,
            unit,
        });
    }
}

/// Why a benchmark could not produce its quantities.
#[derive(Debug, thiserror::Error)]
pub enum BenchmarkError {
    /// The scene could not be run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A scene id with no benchmark code.
    #[error("scene '{0}' has no benchmark: known ids are {1}")]
    Unknown(String, String),
    /// A step of a run that must solve ended without a solution.
    #[error("{scene}: {message}")]
    Failed {
        /// Scene id.
        scene: String,
        /// What failed.
        message: String,
    },
}

/// A benchmark's runner.
pub type Runner = fn(&Scene, &Path) -> Result<Outcome, BenchmarkError>;

/// The benchmark ids and their runners.
pub const BENCHMARKS: &[(&str, Runner)] = &[
    ("patch-block", patch::run),
    ("lame-cylinder", lame::run),
    ("hill-cylinder", hill::run),
    ("hertz-tubes", hertz::run),
    ("rock-specimen", rock::run),
    ("patch-block-contact", patch::run_contact),
    ("prandtl-footing", prandtl::run),
];

/// Runs the benchmark of a scene.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let ids: Vec<&str> = BENCHMARKS.iter().map(|b| b.0).collect();
    let (_, f) = BENCHMARKS
        .iter()
        .find(|b| b.0 == scene.id)
        .ok_or_else(|| BenchmarkError::Unknown(scene.id.clone(), ids.join(", ")))?;
    f(scene, path)
}

/// Reads the scene's `[benchmark]` table into a benchmark's parameter struct.
pub fn params<T: DeserializeOwned>(scene: &Scene, path: &Path) -> Result<T, BenchmarkError> {
    let table = scene.benchmark.clone().unwrap_or_default();
    T::deserialize(toml::Value::Table(table)).map_err(|e| {
        BenchmarkError::Run(RunError::Scene(SceneError::Invalid {
            path: path.to_path_buf(),
            field: "benchmark".to_string(),
            message: e.to_string(),
        }))
    })
}

/// `job(i)` for i in 0..n on the rayon pool, longest first: as many workers as the pool has
/// threads each take the next job in order of decreasing `cost` (greedy LPT scheduling: runs that
/// differ by a factor 50 in cost finish within about the longest run of the ideal split).
/// Results come back in index order.
pub fn run_longest_first<T: Send>(
    n: usize,
    cost: impl Fn(usize) -> f64,
    job: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| cost(b).total_cmp(&cost(a)));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads().min(n) {
            s.spawn(|_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let r = job(i);
                results.lock().expect("a job panicked")[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("a job panicked")
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// A copy of `scene` with every segment's cell count scaled by `s` (at least one cell).
pub fn refined(scene: &Scene, s: f64) -> Scene {
    let scale = |a: &Axis| Axis {
        from: a.from,
        segments: a
            .segments
            .iter()
            .map(|g| {
                let mut g = *g;
                g.cells = ((g.cells as f64 * s).round() as usize).max(1);
                g
            })
            .collect(),
    };
    let mut sc = scene.clone();
    sc.mesh = match &scene.mesh {
        MeshSpec::Rectangle { x, y, pattern } => MeshSpec::Rectangle {
            x: scale(x),
            y: scale(y),
            pattern: *pattern,
        },
        MeshSpec::Annulus {
            radius,
            angle,
            pattern,
        } => MeshSpec::Annulus {
            radius: scale(radius),
            angle: scale(angle),
            pattern: *pattern,
        },
        other => other.clone(),
    };
    sc
}

/// Observed order of convergence: least-squares slope of log(error) against log(h).
pub fn observed_order(h: &[f64], err: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// Runs a scene whose every step must solve (elastic benchmarks, reference runs).
pub fn solve_all(scene: &Scene, path: &Path) -> Result<crate::run::Solved, BenchmarkError> {
    let solved = crate::run::solve(scene, path, &crate::stepping::SolverSettings::default())?;
    if let Some(f) = &solved.failure {
        return Err(BenchmarkError::Failed {
            scene: scene.id.clone(),
            message: f.to_string(),
        });
    }
    Ok(solved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcp::LcpStatus;
    use crate::perf::runs::{coarsest_footing, run_once, Study, Variant};

    /// A run's certificate sums its increments, names a failed attempt that later steps
    /// replaced and a failed last increment, and takes its residuals from the certified
    /// increments only.
    #[test]
    fn a_run_certificate_names_its_failed_attempts() {
        let (scene, path) = coarsest_footing();
        let h = run_once(&scene, path, Study::Footing, &Variant::Fast.solver())
            .unwrap()
            .history;
        let clean = RunCertificate::of("footing", &h);
        assert_eq!(clean.certified(), "all");
        assert_eq!(clean.increments, h.len());
        assert_eq!(clean.lcps, h.iter().map(|r| r.passes).sum::<usize>());
        assert!(
            clean.lcps > clean.increments,
            "screening passes: {}",
            clean.lcps
        );
        let mut failed = h.clone();
        failed[3].status = LcpStatus::RayTermination;
        failed[3].equilibrium = 1.0;
        failed.last_mut().unwrap().status = LcpStatus::PivotLimit;
        let cert = RunCertificate::of("footing", &failed);
        assert_eq!(
            cert.certified(),
            "all others; 1 failed attempt retried in smaller steps; the last ended as PivotLimit"
        );
        assert!(cert.worst[0] < 1.0 && cert.worst[0] <= clean.worst[0]);
    }
}
