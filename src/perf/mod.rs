//! `epcontact bench`: the work-precision study of the solver variants (issue 6).
//!
//! For `prandtl-footing` (phi = 0, inscribed, associated, T10; error of the polygon bracket's
//! midpoint, estimated from the inscribed plateau, against 2 + pi) and `hertz-tubes` (error of the half-width at P = 980 N/m against Hertz), over
//! mesh levels (every segment's cell count scaled), each variant ([`runs::Variant`]) runs the
//! scene's load schedule through the public API, timed with `Instant` (median of repeats). A
//! variant is skipped at a level when its dense M would not fit in memory or when the time
//! extrapolated from its previous levels exceeds the per-run budget; skipped levels are recorded.
//! The physical limit of every level (one factorization, (k + 1) block solves per increment) is
//! measured on the same model.
//!
//! Outputs: `reports/perf/` (`work_precision.csv`, `physical_limit.csv`, `skipped.csv`,
//! `screening.csv`, `path_events.csv` ([`path`]), two PNG figures, `README.md`); `--quick` writes the same to
//! `reports/perf-quick/` (gitignored) so a smoke run never overwrites the committed study.

pub mod path;
pub mod runs;

use crate::report::figure::{draw_png, Figure, Series, SeriesStyle};
use crate::report::format::write_atomic;
use crate::scene::Scene;
use crate::stepping::StepRecord;
use runs::{Limit, RunResult, Study, Variant};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Per-run time budget (s) of the comparison variants `paper` and `pdas`: a run predicted to
/// take longer is skipped. It keeps their share of the study to a few minutes (`pdas` stops
/// after the footing's level 5, 3,041 dofs: level 6 was predicted at 827 s in the committed
/// study).
pub const BUDGET_S: f64 = 400.0;
/// Per-run time budget (s) of `newton`, the conventional method of the comparison, set
/// so that it runs the footing up to the study's finest level (24,143 dofs, the issue's "at
/// least 20,000"), since its tangents are reassembled on K's sparsity (before, level 6 alone
/// took 326 to 362 s and level 7 was never run). Measured in the committed study: level 6
/// 165 s; levels 7 and 8 ran 341 s and 1,059 s until they stopped, both at load factor 0.054
/// (the iteration limit after the last halving, on the plateau).
pub const NEWTON_BUDGET_S: f64 = 3600.0;
/// Per-run time budget (s) of `fast`, the suite's own path, set so that its growth is measured
/// beyond the comparison variants' levels, up to the footing's level 8 (24,143 dofs, the
/// issue's "at least 20,000"). Measured in the committed study: level 7 (11,846 dofs) took
/// 31.9 s and level 8 175 s, with the interior-point start (173 s and 562 s in the study
/// before, without it). Before the bordered basis, level 7 took 511 to 786 s over five
/// studies and level 8, predicted at 3,637 to 8,828 s from levels 6 and 7 (see `predict`), was
/// skipped.
pub const FAST_BUDGET_S: f64 = 3600.0;

/// The per-run time budget of a variant.
fn budget_s(variant: Variant) -> f64 {
    match variant {
        Variant::Fast => FAST_BUDGET_S,
        Variant::Newton => NEWTON_BUDGET_S,
        Variant::Paper | Variant::Pdas => BUDGET_S,
    }
}
/// Memory budget for the paper variant's dense matrices (bytes): M, Lemke's column-major copy of
/// it and the stored columns of its basis inverse (at most 3 m^2 doubles) plus K^-1 Phi (n m
/// doubles).
pub const DENSE_BUDGET_BYTES: f64 = 4.0e9;
/// Runs shorter than this are repeated (3 in all) and the median is kept.
const REPEAT_BELOW_S: f64 = 2.0;

/// Mesh scale factors of each study (full and quick). The footing's start at 0.25: below it
/// every segment of its 12 x 7 cells rounds to one cell, the same mesh. Its finest, 4 (24,143
/// dofs), is the "at least 20,000 dofs": a variant that cannot finish it within the
/// budget is recorded as skipped there, with its reason.
fn levels(study: Study, quick: bool) -> Vec<f64> {
    match (study, quick) {
        (Study::Footing, false) => vec![0.25, 0.35, 0.5, 0.71, 1.0, 1.41, 2.0, 2.83, 4.0],
        (Study::Hertz, false) => vec![0.25, 0.35, 0.5, 0.71, 1.0, 1.41, 2.0, 2.83],
        (Study::Footing, true) => vec![0.25, 0.35],
        (Study::Hertz, true) => vec![0.15, 0.25],
    }
}

/// Footing levels of the load-path measurement ([`path`], every increment split into each of
/// [`path::SUBDIVISIONS`]): 16 sub-increments on level 5 (3,041 dofs) take about 22 s.
fn path_levels(quick: bool) -> std::ops::Range<usize> {
    if quick {
        0..2
    } else {
        3..6
    }
}

/// The footing error at which the issue compares `fast` with `newton` (issue 6: `fast` reaches
/// it in at most a third of `newton`'s time).
const FOOTING_TARGET_ERROR: f64 = 0.005;

/// The targets for `fast` on the footing's finest levels: at most this many times the
/// physical limit, and a log-log slope of its wall time against the dofs of at most
/// [`SLOPE_TARGET`].
const LIMIT_FACTOR_TARGET: f64 = 3.0;
const SLOPE_TARGET: f64 = 1.5;

struct Row {
    study: Study,
    variant: Variant,
    level: usize,
    scale: f64,
    result: RunResult,
    repeats: usize,
}

struct Skip {
    study: Study,
    variant: Variant,
    level: usize,
    scale: f64,
    dofs: usize,
    conditions: usize,
    reason: String,
}

struct LimitRow {
    study: Study,
    level: usize,
    dofs: usize,
    limit: Limit,
}

/// Progress output: a bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    t0: Instant,
}

impl Progress {
    fn new(total: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            if let Ok(s) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} {msg}",
            ) {
                b.set_style(s);
            }
            b
        });
        Progress {
            bar,
            t0: Instant::now(),
        }
    }
    fn line(&self, msg: &str) {
        let m = format!("[{:7.1} s] {msg}", self.t0.elapsed().as_secs_f64());
        match &self.bar {
            Some(b) => b.println(m),
            None => eprintln!("{m}"),
        }
    }
    fn tick(&self, msg: &str) {
        if let Some(b) = &self.bar {
            b.set_message(msg.to_string());
            b.inc(1);
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Least-squares slope of log y against log x.
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| **a > 0.0 && **b > 0.0 && a.is_finite() && b.is_finite())
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Log-log slopes of wall time against dofs: over all the levels fitted and over the finest
/// three (NaN with fewer), with the dofs they span.
#[derive(Debug, Clone, Copy)]
struct Fit {
    all: f64,
    fine: f64,
    /// Dofs of the first level, of the first of the finest three, and of the last.
    dofs: [f64; 3],
}

impl Fit {
    fn of(x: &[f64], y: &[f64]) -> Fit {
        let k = x.len();
        let fine = if k >= 3 {
            loglog_slope(&x[k - 3..], &y[k - 3..])
        } else {
            f64::NAN
        };
        let at = |i: usize| x.get(i).copied().unwrap_or(f64::NAN);
        Fit {
            all: loglog_slope(x, y),
            fine,
            dofs: [at(0), at(k.saturating_sub(3)), at(k.saturating_sub(1))],
        }
    }

    /// "S over `levels` (A to C dofs), F over the finest three (B to C)", without the second
    /// part when there are fewer than three levels.
    fn describe(&self, levels: &str) -> String {
        let [a, b, c] = self.dofs;
        let fine = if self.fine.is_finite() {
            format!(", {:.2} over the finest three ({b} to {c})", self.fine)
        } else {
            String::new()
        };
        format!("{:.2} over {levels} ({a} to {c} dofs){fine}", self.all)
    }
}

/// The largest least-squares log-log slope that a ratio y / y_ref between 1 and `c` can have
/// against x at these x: c' = ln c on the points above the mean of ln x and 0 below gives
/// ln c sum_(above) (ln x_i - mean) / sum (ln x_i - mean)^2, and no ratio in that band more.
/// So a y within a factor c of y_ref at every x has a slope, fitted at the same x, within this
/// of y_ref's.
fn ratio_slope_bound(x: &[f64], c: f64) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let mean = lx.iter().sum::<f64>() / lx.len() as f64;
    let sxx: f64 = lx.iter().map(|v| (v - mean).powi(2)).sum();
    let above: f64 = lx.iter().map(|v| (v - mean).max(0.0)).sum();
    c.ln() * above / sxx
}

/// Predicted wall time of the next level from the previous ones of the same variant.
fn predict(prev: &[(usize, f64)], dofs: usize, default_exponent: f64) -> Option<f64> {
    let &(d1, t1) = prev.last()?;
    let e = if prev.len() >= 2 {
        let (x, y): (Vec<f64>, Vec<f64>) = prev[prev.len() - 2..]
            .iter()
            .map(|&(d, t)| (d as f64, t))
            .unzip();
        loglog_slope(&x, &y).clamp(1.0, 4.0)
    } else {
        default_exponent
    };
    let e = if e.is_finite() { e } else { default_exponent };
    Some(t1 * (dofs as f64 / d1 as f64).powf(e))
}

/// Runs the benchmark study and writes `reports/perf/` (`reports/perf-quick/` when quick).
pub fn run(reports: &Path, quick: bool) -> Result<(), String> {
    let out = reports.join(if quick { "perf-quick" } else { "perf" });
    let reference = PathBuf::from("reference");
    let studies = [Study::Footing, Study::Hertz];
    let variants = Variant::ALL;
    let total: u64 = studies
        .iter()
        .map(|&s| (levels(s, quick).len() * (variants.len() + 1)) as u64)
        .sum::<u64>()
        + (path_levels(quick).len() * path::SUBDIVISIONS.len()) as u64;
    let pg = Progress::new(total);
    let t_study = Instant::now();
    let (mut rows, mut skips, mut limits) = (Vec::new(), Vec::new(), Vec::new());
    let mut kinds = Vec::new();
    for &study in &studies {
        let path = reference.join(study.id()).join("scene.toml");
        let base = Scene::read(&path).map_err(|e| e.to_string())?;
        let mut prev: Vec<Vec<(usize, f64)>> = vec![Vec::new(); variants.len()];
        let mut stopped: Vec<Option<String>> = vec![None; variants.len()];
        for (level, &s) in levels(study, quick).iter().enumerate() {
            let scene = runs::level_scene(&base, study, s);
            let (model, _) = runs::build(&scene, &path, study)?;
            let nfree = model.ndof - model.prescribed.len();
            let (ny, nc) = runs::condition_kinds(&model);
            let ncond = ny + nc;
            if level == 0 {
                kinds.push((study, ny, nc));
            }
            drop(model);
            let mut k_active: Option<Vec<usize>> = None;
            for (vi, &variant) in variants.iter().enumerate() {
                let tag = format!(
                    "{} {} level {level} ({nfree} dofs)",
                    study.id(),
                    variant.name()
                );
                let skip = |reason: String| Skip {
                    study,
                    variant,
                    level,
                    scale: s,
                    dofs: nfree,
                    conditions: ncond,
                    reason,
                };
                if let Some(r) = &stopped[vi] {
                    skips.push(skip(format!("a coarser level was skipped ({r})")));
                    pg.tick(&tag);
                    continue;
                }
                if variant == Variant::Paper {
                    let m = ncond as f64;
                    let bytes = 8.0 * (3.0 * m * m + nfree as f64 * m);
                    if bytes > DENSE_BUDGET_BYTES {
                        let r = format!(
                            "dense M of {ncond} conditions needs {:.1} GB (> {:.0} GB)",
                            bytes / 1e9,
                            DENSE_BUDGET_BYTES / 1e9
                        );
                        pg.line(&format!("skip {tag}: {r}"));
                        skips.push(skip(r.clone()));
                        stopped[vi] = Some("memory".into());
                        pg.tick(&tag);
                        continue;
                    }
                }
                let default_e = if variant == Variant::Paper { 3.0 } else { 2.0 };
                let budget = budget_s(variant);
                if let Some(t) = predict(&prev[vi], nfree, default_e) {
                    if t > budget {
                        let r = format!(
                            "predicted {t:.0} s from the coarser levels (> budget {budget:.0} s)"
                        );
                        pg.line(&format!("skip {tag}: {r}"));
                        skips.push(skip(r.clone()));
                        stopped[vi] = Some("time".into());
                        pg.tick(&tag);
                        continue;
                    }
                }
                let solver = variant.solver();
                let first = runs::run_once(&scene, &path, study, &solver)?;
                let mut walls = vec![first.wall];
                if first.wall < REPEAT_BELOW_S && first.failure.is_none() {
                    for _ in 0..2 {
                        walls.push(runs::run_once(&scene, &path, study, &solver)?.wall);
                    }
                }
                let mut result = first;
                result.wall = runs::median_of(&walls);
                pg.line(&format!(
                    "{tag}: {:.3} s (median of {}), {} increments, {} pivots, error {:.3e}{}",
                    result.wall,
                    walls.len(),
                    result.increments,
                    result.pivots,
                    result.error,
                    result
                        .failure
                        .as_ref()
                        .map_or(String::new(), |f| format!(", STOPPED: {f}"))
                ));
                // A stopped run's time (up to its failure) still predicts the next level's.
                prev[vi].push((nfree, result.wall));
                if result.failure.is_none() {
                    let lcp = !result.history.is_empty();
                    if lcp && (variant == Variant::Fast || k_active.is_none()) {
                        k_active = Some(result.history.iter().map(|r| r.active).collect());
                    }
                }
                if result.wall > budget {
                    stopped[vi] = Some(format!("level {level} took {:.0} s", result.wall));
                }
                rows.push(Row {
                    study,
                    variant,
                    level,
                    scale: s,
                    result,
                    repeats: walls.len(),
                });
                pg.tick(&tag);
            }
            if let Some(k) = k_active {
                // Like a run: measured once, and if that took under REPEAT_BELOW_S again with
                // every time the median of 3 (at the finest footing levels its block solves take
                // minutes).
                let mut limit = runs::physical_limit(&scene, &path, study, &k, 1)?;
                if limit.total() < REPEAT_BELOW_S {
                    limit = runs::physical_limit(&scene, &path, study, &k, 3)?;
                }
                pg.line(&format!(
                    "{} level {level}: physical limit {:.4} s (factorization {:.4} s + solves {:.4} s)",
                    study.id(),
                    limit.total(),
                    limit.factor,
                    limit.solves
                ));
                limits.push(LimitRow {
                    study,
                    level,
                    dofs: nfree,
                    limit,
                });
            }
            pg.tick("physical limit");
        }
    }
    let footing = reference.join(Study::Footing.id()).join("scene.toml");
    let base = Scene::read(&footing).map_err(|e| e.to_string())?;
    let mut paths = Vec::new();
    for level in path_levels(quick) {
        let scene = runs::level_scene(&base, Study::Footing, levels(Study::Footing, quick)[level]);
        for n in path::SUBDIVISIONS {
            let r = path::measure(&scene, &footing, level, n)?;
            pg.line(&format!(
                "path events level {level} ({} dofs), {n} sub-increments: {} pivots, {} changes, {:.1} s",
                r.dofs, r.pivots, r.changes, r.wall
            ));
            paths.push(r);
            pg.tick("path events");
        }
    }
    pg.finish();
    let checks = condition_checks(&reference)?;
    let elapsed = t_study.elapsed().as_secs_f64();
    write_all(
        &out, &rows, &skips, &limits, &paths, &kinds, &checks, elapsed, quick,
    )?;
    eprintln!("bench: wrote {} ({elapsed:.0} s)", out.display());
    Ok(())
}

/// One scene's skip check: what the model can emit and what the increments emitted.
struct ConditionCheck {
    scene: String,
    yield_possible: usize,
    contact_possible: usize,
    emitted_first: usize,
    emitted_max: usize,
    pivots: usize,
    ok: bool,
}

/// A scene without plastic materials emits no yield conditions, one without contact no contact
/// conditions: the emitted count of every increment must equal the model's possible count.
fn condition_checks(reference: &Path) -> Result<Vec<ConditionCheck>, String> {
    let mut out = Vec::new();
    for (id, study) in [
        ("hertz-tubes", Study::Hertz),
        ("prandtl-footing", Study::Footing),
        ("lame-cylinder", Study::Hertz),
    ] {
        let path = reference.join(id).join("scene.toml");
        let base = Scene::read(&path).map_err(|e| e.to_string())?;
        let scene = if id == "prandtl-footing" {
            runs::level_scene(&base, Study::Footing, 0.5)
        } else if id == "hertz-tubes" {
            crate::benchmark::refined(&base, 0.5)
        } else {
            base
        };
        let (model, _) = runs::build(&scene, &path, study)?;
        let (y, c) = runs::condition_kinds(&model);
        let r = runs::run_once(&scene, &path, study, &Variant::Fast.solver())?;
        let emitted: Vec<usize> = r.history.iter().map(|h| h.conditions).collect();
        out.push(ConditionCheck {
            scene: id.to_string(),
            yield_possible: y,
            contact_possible: c,
            emitted_first: emitted.first().copied().unwrap_or(0),
            emitted_max: emitted.iter().copied().max().unwrap_or(0),
            pivots: r.pivots,
            ok: emitted.iter().all(|&e| e == y + c),
        });
    }
    Ok(out)
}

fn g(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6e}")
    } else {
        String::new()
    }
}

#[allow(clippy::too_many_arguments)]
fn write_all(
    out: &Path,
    rows: &[Row],
    skips: &[Skip],
    limits: &[LimitRow],
    paths: &[path::PathRow],
    kinds: &[(Study, usize, usize)],
    checks: &[ConditionCheck],
    elapsed: f64,
    quick: bool,
) -> Result<(), String> {
    let io = |e: std::io::Error| e.to_string();
    // work_precision.csv
    let mut csv =
        String::from("scene,variant,level,dofs,conditions,active,increments,pivots,wall_s,error\n");
    for r in rows {
        let x = &r.result;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            r.study.id(),
            r.variant.name(),
            r.level,
            x.dofs,
            x.conditions,
            x.active,
            x.increments,
            x.pivots,
            g(x.wall),
            g(x.error)
        );
    }
    write_atomic(&out.join("work_precision.csv"), csv.as_bytes()).map_err(io)?;
    let mut sk = String::from("scene,variant,level,scale,dofs,conditions,reason\n");
    for s in skips {
        let _ = writeln!(
            sk,
            "{},{},{},{},{},{},\"{}\"",
            s.study.id(),
            s.variant.name(),
            s.level,
            s.scale,
            s.dofs,
            s.conditions,
            s.reason
        );
    }
    write_atomic(&out.join("skipped.csv"), sk.as_bytes()).map_err(io)?;
    let mut lc = String::from("scene,level,dofs,increments,factorization_s,solves_s,limit_s");
    for v in Variant::ALL {
        let _ = write!(lc, ",{}_over_limit", v.name());
    }
    lc.push('\n');
    let wall_of = |st: Study, v: Variant, level: usize| {
        rows.iter()
            .find(|r| {
                r.study == st && r.variant == v && r.level == level && r.result.failure.is_none()
            })
            .map_or(f64::NAN, |r| r.result.wall)
    };
    // "lo to hi": the range of `fast`'s wall time over the physical limit on a study's levels.
    let fast_over_limit = |st: Study| {
        let (lo, hi) = limits
            .iter()
            .filter(|l| l.study == st)
            .map(|l| wall_of(st, Variant::Fast, l.level) / l.limit.total())
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        format!("{lo:.2} to {hi:.2}")
    };
    for l in limits {
        let t = l.limit.total();
        let _ = write!(
            lc,
            "{},{},{},{},{},{},{}",
            l.study.id(),
            l.level,
            l.dofs,
            l.limit.increments,
            g(l.limit.factor),
            g(l.limit.solves),
            g(t)
        );
        for v in Variant::ALL {
            let _ = write!(lc, ",{}", g(wall_of(l.study, v, l.level) / t));
        }
        lc.push('\n');
    }
    write_atomic(&out.join("physical_limit.csv"), lc.as_bytes()).map_err(io)?;
    write_atomic(&out.join("path_events.csv"), path::csv(paths).as_bytes()).map_err(io)?;

    // Screening on the finest level fast completed, per increment.
    let mut sc = String::from(
        "scene,level,step,conditions,in_lcp,formed_columns,screened_out,passes,bordered_passes,interior_passes,interior_iterations,interior_dropped,interior_crossovers,fallbacks,active,pivots,feasibility,tolerance,certified\n",
    );
    // `fast` runs the default settings.
    let tol = crate::stepping::SolverSettings::default().feasibility_tolerance;
    let mut screen_rows = Vec::new();
    for st in [Study::Footing, Study::Hertz] {
        if let Some(r) = rows
            .iter()
            .filter(|r| r.study == st && r.variant == Variant::Fast && r.result.failure.is_none())
            .max_by_key(|r| r.level)
        {
            for h in &r.result.history {
                let _ = writeln!(
                    sc,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    st.id(),
                    r.level,
                    h.step,
                    h.conditions,
                    h.in_lcp,
                    h.formed_columns,
                    h.screened_out,
                    h.passes,
                    h.bordered_passes,
                    h.interior_passes,
                    h.interior_iterations,
                    h.interior_dropped,
                    h.interior_crossovers,
                    h.fallbacks.len(),
                    h.active,
                    h.pivots,
                    g(h.feasibility),
                    tol,
                    h.certified
                );
            }
            screen_rows.push(r);
        }
    }
    write_atomic(&out.join("screening.csv"), sc.as_bytes()).map_err(io)?;

    // Figures.
    let mut f1 = Figure {
        title: "Work-precision: error against wall time".into(),
        x_label: "wall time (s)".into(),
        y_label: "relative error of the study quantity".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut f2 = Figure {
        title: "Wall time against free dofs".into(),
        x_label: "free dofs".into(),
        y_label: "wall time (s)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut slopes = Vec::new();
    for st in [Study::Footing, Study::Hertz] {
        for v in Variant::ALL {
            let sel: Vec<&Row> = rows
                .iter()
                .filter(|r| r.study == st && r.variant == v && r.result.failure.is_none())
                .collect();
            if sel.is_empty() {
                continue;
            }
            let label = format!("{} {}", st.id(), v.name());
            f1.series.push(Series {
                label: label.clone(),
                points: sel
                    .iter()
                    .map(|r| (r.result.wall, r.result.error))
                    .collect(),
                style: SeriesStyle::LineMarkers,
            });
            let d: Vec<f64> = sel.iter().map(|r| r.result.dofs as f64).collect();
            let t: Vec<f64> = sel.iter().map(|r| r.result.wall).collect();
            let fit = Fit::of(&d, &t);
            slopes.push((st, v, fit));
            f2.series.push(Series {
                label: format!("{label}: slope {:.2}", fit.all),
                points: d.into_iter().zip(t).collect(),
                style: SeriesStyle::LineMarkers,
            });
        }
    }
    let mut limit_slopes = Vec::new();
    for st in [Study::Footing, Study::Hertz] {
        let sel: Vec<&LimitRow> = limits.iter().filter(|l| l.study == st).collect();
        let d: Vec<f64> = sel.iter().map(|l| l.dofs as f64).collect();
        let t: Vec<f64> = sel.iter().map(|l| l.limit.total()).collect();
        if !sel.is_empty() {
            let fit = Fit::of(&d, &t);
            limit_slopes.push((st, fit, ratio_slope_bound(&d, LIMIT_FACTOR_TARGET)));
            f2.series.push(Series {
                label: format!("{} physical limit: slope {:.2}", st.id(), fit.all),
                points: d.into_iter().zip(t).collect(),
                style: SeriesStyle::Dashed,
            });
        }
    }
    draw_png(&f1, &out.join("error_vs_time.png")).map_err(|e| e.to_string())?;
    draw_png(&f2, &out.join("time_vs_dofs.png")).map_err(|e| e.to_string())?;

    // README.
    let newton = crate::newton::NewtonSettings::default();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Work-precision study (`epcontact bench`{})\n",
        if quick { " --quick" } else { "" }
    );
    let _ = writeln!(
        md,
        "Generated by `target/ci/epcontact bench` (src/perf/); `make validate` never writes here. \
         Whole study: {elapsed:.0} s of wall time.\n"
    );
    let _ = writeln!(md, "## Machine\n\n{}\n", machine());
    let _ = writeln!(
        md,
        "## Method\n\n\
         - Variants, all on the same discrete conditions (the same points, planes and contact \
           elements; `runs::Variant::solver`): `paper` = `screening: false, warm_start: false, \
           cache_columns: false, lazy_columns: false` (every condition in M, M formed in full \
           with K^-1 Phi solved again in every increment, cold Lemke each increment: the paper \
           as written); `fast` = the defaults (screening by the margins of the state \
           extrapolated from the last increment's multipliers, so only the conditions that can \
           become active enter the LCP; a column of M formed only when \
           Lemke reads it, i.e. for the guessed set and the variables that enter the basis \
           (`formed_columns` in `screening.csv`); K^-1 Phi columns kept across passes and \
           increments (on the bordered basis, see below, solved only for a shifted condition or a \
           fallback to the dense path); warm start from the last active set; a later screening pass continues \
           Lemke from the last pass's final basis, extended by the added conditions; from \
           {bordered} rows on, an LCP of a symmetric condition system, C = Phi^T as on this \
           footing, holds Lemke's basis as the sparse Cholesky of K bordered by the basic \
           conditions (the conditions eliminated first, K's dofs after them in K's own \
           ordering; a supernodal factor), updated by Schur complements and refactored every \
           {refactor} changes, so that a pivot costs about one sparse solve (the forward pass \
           only over the supernodes the entering column's nonzeros reach), and forms no \
           column of M (the \
           covering vector and the certificate's q + M z are products with M, one solve with K \
           each): `lcp::lemke_bordered`); from {interior} rows on, such an LCP starts Lemke \
           from the set that a primal-dual interior-point iteration predicts (Mehrotra's \
           predictor-corrector on the same LCP, each iteration one sparse Cholesky of K \
           bordered by all the LCP's conditions with w / z added to U's diagonal, at most \
           {interior_max} iterations, until z . w / m and |w - M z - q| have both fallen by \
           {reduction:e}; the set {{z_i U_ii > {ratio} w_i}}; `lcp::interior`), in \
           the first pass and in a later one that added more than {repeat} of its rows, and from \
           the warm start when the iteration did not converge; where the set's M_ZZ does not \
           factor (singular: a mechanism) Lemke starts from the vertex that a crossover reaches \
           from the last iterate, dropping one condition per direction of the null space of \
           M_ZZ + {shift:e} diag U (`lcp::crossover`), and from the warm start if that fails: \
           `pivots` counts Lemke's pivots, and the iterations are in `screening.csv`). Below that \
           (and in `paper`) Lemke stores only the \
           columns of B^-1 that are not unit vectors (those of the basic z's and z0), so a pivot \
           costs O(m s) for s stored columns; `pdas` = `fast` with \
           `predictor_iterations: {pdas}`: each screened LCP is first solved by the primal-dual \
           active-set iteration (a semismooth Newton method on min(z, w / diag M) = 0, from the \
           warm-start guess, at most {pdas} iterations), and Lemke starts from its set, with 0 \
           pivots when that set is the solution's and pivots from there (or a cold restart) \
           when PDAS did not converge: every increment is still a certified LCP solution, and \
           `pivots` counts Lemke's corrections of PDAS, not PDAS iterations; `newton` = \
           incremental-iterative Newton-Raphson (`src/newton.rs`): at every iterate a return \
           mapping per point (its own small LCP, solved by Lemke: the closest-point projection \
           onto its planes, vertices as two active planes), the consistent tangent \
           D_t = D - D b_A^T (a_A D b_A^T + t_AA)^-1 a_A D of the active planes A assembled and \
           factored (one assembly and sparse Cholesky per iteration; the first from the \
           converged state, with the prescribed increment linearized), a line search on the \
           slope of the incremental energy; converged when |R|_inf <= {ntol:e} \
           max(|F_ext|_inf, |reactions|_inf), at most {nmax} iterations per increment; a tangent \
           that is not positive definite, the iteration limit or a non-finite residual fails the \
           increment, which is then retried from the last converged state in 2, 4, ..., \
           {ncuts_pieces} equal sub-increments (conventional increment cutting, \
           `NewtonSettings::cuts` = {ncuts}); a failure after the last halving stops the run, \
           which is recorded as stopped (no error). For `newton` the `increments` column counts \
           every attempt (sub-increments and failed attempts included), the `pivots` column is \
           the total number of Newton iterations (tangent solves) of all of them; the pivots of \
           its return mappings are not counted.\n\
         - `prandtl-footing`: phi = 0, inscribed polygon, associated, T10 (the scene's mesh), the \
           scene's displacement-controlled schedule ({} increments to settlement 0.08 b); error = \
           |q_mid / c - (2 + pi)| / (2 + pi) of the midpoint of the inscribed and circumscribed \
           24-gons, q_mid = q_u (1 + 1 / cos(pi/24)) / 2 from the inscribed plateau q_u (last \
           increment): the circumscribed Tresca polygon is the inscribed one scaled by \
           1 / cos(pi/24), and the footing's validation checks that its load scales so to 1e-4 \
           (`polygon_scaling_deviation_phi0`, measured 1.8e-5). The inscribed load alone would \
           cross 2 + pi on its way to its own polygon's limit, below 2 + pi. `hertz-tubes`: penalty contact, the scene's two load factors (no \
           equilibrium-correction increments); error = |b / b_Hertz - 1| of the second-moment \
           half-width at P = 980 N/m (b_Hertz = 4.30562e-4 m). Below about 1e-4 that error is \
           no longer the mesh's: the penalty contact itself (E_n = 1e16 Pa/m) differs from \
           exact contact by about 1e-4 in b (`reports/hertz-tubes/penalty_study.csv`), so the \
           finest Hertz levels stop improving.\n\
         - Levels: every segment's cell count of the scene's mesh scaled by the level's factor \
           (rounded, at least 1): footing {:?}, Hertz {:?}.\n\
         - Wall time (`std::time::Instant`) covers model build, assembly and factorization of K \
           and all increments. Runs under {REPEAT_BELOW_S} s are repeated 3 times and the median \
           is kept; longer runs are timed once. Single-threaded (`faer::Par::Seq`, one run at a \
           time) on a 2-core machine shared with other work: timings are +-30 %.\n\
         - Per-run budget {BUDGET_S} s for `paper` and `pdas`, {FAST_BUDGET_S} s for `fast` and \
           {NEWTON_BUDGET_S} s for `newton`, whose growth the study measures up to the finest \
           footing level: a variant is skipped at a level when the time \
           extrapolated from its two previous levels (log-log; a stopped run counts with its \
           time up to the failure) exceeds it, or (paper) when its \
           dense matrices (3 m^2 + n m doubles) exceed {:.0} GB; once skipped, every finer level \
           is skipped too. The extrapolation can undershoot: a run that completes over the \
           budget is kept and stops its variant's refinement.\n\
         - Physical limit of a level: the time of one `Stiffness::assemble` (assembly, \
           symbolic and numeric Cholesky), amortized over the increments, plus per increment one \
           block solve of (k + 1) right-hand sides (k = active conditions of that increment in \
           the `fast` run; +1 for the load vector); when the whole limit takes under \
           {REPEAT_BELOW_S} s, each of its times is the median of 3.\n",
        runs_count(rows, Study::Footing),
        levels(Study::Footing, quick),
        levels(Study::Hertz, quick),
        DENSE_BUDGET_BYTES / 1e9,
        pdas = runs::PDAS_ITERATIONS,
        bordered = crate::stepping::BORDERED_BASIS_FROM,
        refactor = crate::lcp::lemke_bordered::REFACTOR_CHANGES,
        interior = crate::stepping::INTERIOR_PREDICTION_FROM,
        interior_max = crate::lcp::interior::MAX_ITERATIONS,
        reduction = crate::lcp::interior::REDUCTION,
        ratio = crate::lcp::interior::RATIO,
        repeat = crate::reduction::INTERIOR_REPEAT,
        shift = crate::lcp::crossover::SHIFT,
        ntol = newton.tolerance,
        nmax = newton.max_iterations,
        ncuts = newton.cuts,
        ncuts_pieces = 1usize << newton.cuts,
    );
    let _ = writeln!(md, "## Results (`work_precision.csv`)\n");
    let _ = writeln!(
        md,
        "| scene | variant | level | dofs | conditions | active | increments | pivots | wall (s) | repeats | error |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let x = &r.result;
        let _ = writeln!(
            md,
            "| {} | {} | {} (x{}) | {} | {} | {} | {} | {} | {:.4} | {} | {} |",
            r.study.id(),
            r.variant.name(),
            r.level,
            r.scale,
            x.dofs,
            x.conditions,
            x.active,
            x.increments,
            x.pivots,
            x.wall,
            r.repeats,
            x.failure
                .as_ref()
                .map_or(format!("{:.3e}", x.error), |f| format!("stopped: {f}"))
        );
    }
    let _ = writeln!(md, "\n### Skipped (`skipped.csv`)\n");
    if skips.is_empty() {
        let _ = writeln!(md, "None.");
    } else {
        let _ = writeln!(
            md,
            "| scene | variant | level | dofs | conditions | reason |\n|---|---|---|---|---|---|"
        );
        for s in skips {
            let _ = writeln!(
                md,
                "| {} | {} | {} (x{}) | {} | {} | {} |",
                s.study.id(),
                s.variant.name(),
                s.level,
                s.scale,
                s.dofs,
                s.conditions,
                s.reason
            );
        }
    }
    let _ = writeln!(md, "\n## Measured ratios\n");
    for st in [Study::Footing, Study::Hertz] {
        let finest_paper = rows
            .iter()
            .filter(|r| r.study == st && r.variant == Variant::Paper && r.result.failure.is_none())
            .max_by_key(|r| r.level);
        if let Some(p) = finest_paper {
            let f = wall_of(st, Variant::Fast, p.level);
            let _ = writeln!(
                md,
                "- {}: `fast` vs `paper` on the finest level `paper` completes (level {}, {} dofs, {} conditions): {:.4} s vs {:.4} s, speed-up **{:.1}x**; pivots {} vs {}.",
                st.id(),
                p.level,
                p.result.dofs,
                p.result.conditions,
                f,
                p.result.wall,
                p.result.wall / f,
                rows.iter()
                    .find(|r| r.study == st && r.variant == Variant::Fast && r.level == p.level)
                    .map_or(0, |r| r.result.pivots),
                p.result.pivots
            );
        }
        let mut diff = 0.0f64;
        for p in rows
            .iter()
            .filter(|r| r.study == st && r.variant == Variant::Paper)
        {
            if let Some(f) = rows
                .iter()
                .find(|r| r.study == st && r.variant == Variant::Fast && r.level == p.level)
            {
                diff = diff.max((p.result.error - f.result.error).abs());
            }
        }
        let _ = writeln!(
            md,
            "- {}: largest |error(paper) - error(fast)| on the levels both completed: {diff:.1e} (same discrete conditions, same solution).",
            st.id()
        );
        for v in [Variant::Newton, Variant::Pdas] {
            let _ = writeln!(md, "{}", versus_fast(rows, st, v));
        }
        let retried: Vec<String> = rows
            .iter()
            .filter(|r| r.study == st && r.variant == Variant::Newton)
            .map(|r| {
                let failed = r.result.newton.iter().filter(|x| !x.ok()).count();
                format!("level {} {failed} of {}", r.level, r.result.newton.len())
            })
            .collect();
        if !retried.is_empty() {
            let _ = writeln!(
                md,
                "- {} `newton`: failed attempts (each retried in smaller sub-increments) of all attempts: {}.",
                st.id(),
                retried.join(", ")
            );
        }
        if st == Study::Footing {
            let _ = writeln!(md, "{}", finest_level(rows, skips));
            let first = |v: Variant| {
                rows.iter()
                    .filter(|r| r.study == st && r.variant == v)
                    .filter(|r| r.result.error <= FOOTING_TARGET_ERROR)
                    .min_by_key(|r| r.level)
            };
            let reached: Vec<String> = Variant::ALL
                .iter()
                .map(|&v| match first(v) {
                    Some(r) => format!(
                        "`{}` at level {} ({} dofs) in {:.4} s",
                        v.name(),
                        r.level,
                        r.result.dofs,
                        r.result.wall
                    ),
                    None => format!("`{}` on no level", v.name()),
                })
                .collect();
            let _ = writeln!(
                md,
                "- {}: error <= {} % first reached by {}.",
                st.id(),
                100.0 * FOOTING_TARGET_ERROR,
                reached.join(", ")
            );
            if let (Some(f), Some(n)) = (first(Variant::Fast), first(Variant::Newton)) {
                let _ = writeln!(
                    md,
                    "- {}: to reach that error `fast` takes {:.4} s, `newton` {:.4} s: `fast` needs {:.2} of `newton`'s time ({:.1}x faster).",
                    st.id(),
                    f.result.wall,
                    n.result.wall,
                    f.result.wall / n.result.wall,
                    n.result.wall / f.result.wall
                );
            }
        }
        for &(s2, v, fit) in &slopes {
            if s2 == st && fit.all.is_finite() {
                let _ = writeln!(
                    md,
                    "- {} `{}`: log-log slope of wall time against dofs {}.",
                    st.id(),
                    v.name(),
                    fit.describe("the levels it completed")
                );
            }
        }
        for &(s2, fit, _) in &limit_slopes {
            if s2 == st && fit.all.is_finite() {
                let _ = writeln!(
                    md,
                    "- {}: the physical limit's log-log slope against dofs {}.",
                    st.id(),
                    fit.describe("all levels")
                );
            }
        }
    }
    let _ = writeln!(md, "\n## Physical limit (`physical_limit.csv`)\n");
    let _ = write!(
        md,
        "| scene | level | dofs | increments | factorization (s) | solves (s) | limit (s) |"
    );
    for v in Variant::ALL {
        let _ = write!(md, " {} / limit |", v.name());
    }
    let _ = writeln!(
        md,
        "\n|---|---|---|---|---|---|---|{}",
        "---|".repeat(Variant::ALL.len())
    );
    for l in limits {
        let t = l.limit.total();
        let r = |v| {
            let x = wall_of(l.study, v, l.level) / t;
            if x.is_finite() {
                format!("{x:.1}")
            } else {
                "-".into()
            }
        };
        let _ = write!(
            md,
            "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} |",
            l.study.id(),
            l.level,
            l.dofs,
            l.limit.increments,
            l.limit.factor,
            l.limit.solves,
            t
        );
        for v in Variant::ALL {
            let _ = write!(md, " {} |", r(v));
        }
        let _ = writeln!(md);
    }
    md.push_str(&path::section(paths));
    let _ = writeln!(md, "\n## What a scene does not need\n");
    let _ = writeln!(md, "Conditions a model can emit (yield = planes of continuum points with a plastic law, contact = contact points' conditions and exact contacts) against what every increment's `StepRecord.conditions` reported (`fast` runs: the footing and Hertz at the study's x0.5 level, `lame-cylinder` on its scene mesh):\n");
    let _ = writeln!(md, "| scene | yield conditions possible | contact conditions possible | emitted (first increment) | emitted (max) | pivots | every increment = possible |\n|---|---|---|---|---|---|---|");
    for c in checks {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            c.scene,
            c.yield_possible,
            c.contact_possible,
            c.emitted_first,
            c.emitted_max,
            c.pivots,
            c.ok
        );
    }
    for &(st, y, c) in kinds {
        let _ = writeln!(
            md,
            "\nStudy scene {} at level 0: {y} yield and {c} contact conditions possible.",
            st.id()
        );
    }
    let _ = writeln!(md, "\nScreening per increment on the finest level `fast` completed (`screening.csv`); a condition screened out of the LCP is checked after the solve: `feasibility` is the smallest v / scale over ALL conditions, screened ones included, and the increment is certified only if it is >= -tol = -{tol:e}. `on the bordered basis` counts the passes whose Lemke started on the sparse bordered basis, `predicted` those of them whose Lemke started from the interior-point prediction, `IPM iterations` that prediction's iterations (one sparse Cholesky of the bordered matrix each, over all the passes that ran it; `interior_dropped` in the CSV counts the predictions that were dropped, a bordered matrix of the iteration or the predicted set's M_ZZ not factoring or Lemke's path from the set ending other than in a certified solution, after which Lemke started (again) from the warm start), `crossovers` those of them whose predicted set's M_ZZ did not factor and whose Lemke started from the vertex that the crossover reached from the interior point (`lcp::crossover`), `fallbacks` the passes handed to the dense path (listed under the table with their reasons). `active` counts the conditions with z > 0: for a yield plane a plastic multiplier, for a no-tension contact an opening (an open contact element), so Hertz's count falls as the contact widens:\n");
    for r in &screen_rows {
        let _ = writeln!(
            md,
            "{} level {} ({} dofs):\n",
            r.study.id(),
            r.level,
            r.result.dofs
        );
        let _ = writeln!(md, "| step | conditions | in LCP | columns of M formed | screened out | passes | on the bordered basis | predicted | IPM iterations | crossovers | fallbacks | active | pivots | feasibility | certified |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for h in &r.result.history {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3e} | {} |",
                h.step,
                h.conditions,
                h.in_lcp,
                h.formed_columns,
                h.screened_out,
                h.passes,
                h.bordered_passes,
                h.interior_passes,
                h.interior_iterations,
                h.interior_crossovers,
                h.fallbacks.len(),
                h.active,
                h.pivots,
                h.feasibility,
                h.certified
            );
        }
        for h in &r.result.history {
            for f in &h.fallbacks {
                let _ = writeln!(md, "\n- fallback in step {}, {f}", h.step);
            }
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Figures\n\n- `error_vs_time.png`: error against wall time (log-log), per scene and variant.\n- `time_vs_dofs.png`: wall time against free dofs (log-log), fitted slopes in the labels, with the physical limit dashed.\n");
    let _ = writeln!(
        md,
        "## Not done\n\n\
         - `pdas` is not a stand-alone PDAS solver: PDAS chooses Lemke's start and Lemke's answer \
           (certified) is the one kept; its iteration counts are not recorded (`StepRecord` has \
           Lemke's pivots only). A stand-alone PDAS would rarely finish: from the cold start \
           (z_i > 0 where q_i < 0) the iteration converged on 4 of the 51 non-empty LCPs of the \
           footing's level 2 within 100 iterations, none with more than 53 conditions \
           (measured; M is singular wherever a point has more active planes than its stress has \
           components, so the sets PDAS tries often give a singular M_AA). It runs on the \
           study's associated phi = 0 footing and \
           frictionless Hertz only; on the phi = 30 footing a wrong PDAS set made the cold \
           fallback end on numerically false rays (why `predictor_iterations` is off by \
           default).\n\
         - `newton` runs the study's associated footing and frictionless Hertz with the sparse \
           Cholesky of its symmetric tangent (non-associated flow and friction give a \
           nonsymmetric one, factored by sparse LU: the footing report compares the two methods \
           on the psi = 0 runs; exact contacts are refused, having no return mapping), and a \
           singular tangent is a failure (no regularization, no fallback to another stiffness): increment cutting is its \
           only remedy. Without it (`cuts` = 0, the LCP path's schedule alone) it stopped near \
           collapse on every footing level of the T10 mesh, graded toward the footing edge, and \
           never reached the footing's 0.5 % error.\n\
         - {reach} {collapse} Where Lemke walks from the last increment's set (below \
           {interior} rows, in a later pass that added few rows, and where the prediction is no \
           basis) its path has about as many pivots as the time-resolved loading has changes of \
           its active set (`path_events.csv`, above). With the dense inverse each pivot costs \
           O(m s) (m conditions in the LCP, s basic multipliers, both growing with the plastic \
           zone); with the bordered sparse basis it costs about one sparse solve with K bordered \
           by the s basic conditions (a tie in its ratio test a few more); an interior-point \
           iteration costs one numeric sparse Cholesky of K bordered by all the LCP's conditions \
           and two solves. The physical limit pays one pair of triangular solves per active \
           condition and increment in blocks: `fast` is {footing_range} times it over the \
           footing levels; on Hertz (a few dozen conditions, no prediction) it is {hertz_range} \
           times it (the limit's own time varies with the state of the machine about as much as \
           the runs' do).\n\
         - {slope_target}\n",
        reach = fast_reach(rows, skips),
        collapse = fast_collapse(rows),
        interior = crate::stepping::INTERIOR_PREDICTION_FROM,
        slope_target = slope_target(&limit_slopes, &slopes),
        footing_range = fast_over_limit(Study::Footing),
        hertz_range = fast_over_limit(Study::Hertz),
    );
    write_atomic(&out.join("README.md"), md.as_bytes()).map_err(io)?;
    Ok(())
}

/// Whether the slope target ([`SLOPE_TARGET`]) and its target of at most
/// [`LIMIT_FACTOR_TARGET`] times the physical limit can both hold on the footing's levels: the
/// limit itself, (k + 1) solves per increment for k active conditions (about proportional to the
/// dofs), grows faster. `limits`: per study the limit's slopes and [`ratio_slope_bound`] of its
/// levels for [`LIMIT_FACTOR_TARGET`]; `variants`: each variant's slopes over its completed
/// levels.
fn slope_target(limits: &[(Study, Fit, f64)], variants: &[(Study, Variant, Fit)]) -> String {
    let Some(&(_, limit, gap)) = limits.iter().find(|l| l.0 == Study::Footing) else {
        return "The physical limit of the footing was not measured.".to_string();
    };
    let newton = variants
        .iter()
        .find(|v| v.0 == Study::Footing && v.1 == Variant::Newton)
        .map_or(String::new(), |v| {
            format!(
                " ({}, not the same levels)",
                v.2.describe("the levels it completed")
            )
        });
    let bound = limit.all - gap;
    let verdict = if bound > SLOPE_TARGET {
        format!(
            ": such a variant cannot meet the target \"slope at most {SLOPE_TARGET}\" on these \
             levels, one that falls below the limit can"
        )
    } else {
        format!(", which does not exclude a slope of {SLOPE_TARGET} on these levels")
    };
    format!(
        "The physical limit of the footing grows with slope {}: its k + 1 solves per increment \
         grow with the active conditions k, about proportional to the dofs, times the cost of \
         one solve, which grows with the dofs too. A variant between 1 and \
         {LIMIT_FACTOR_TARGET} times the limit on each of these levels has a least-squares \
         slope over them within {gap:.2} of the limit's (the steepest ratio that stays in that \
         band at these dofs), so at least {bound:.2}{verdict}. A Lemke path from the last \
         increment's set pays at least one solve with K, or with K bordered by the basic \
         conditions, per pivot, and its pivots grow with the active conditions as the load \
         path's own changes do (`path_events.csv`): such paths keep a variant above the limit. \
         `fast`'s interior-point prediction replaces most of them by a few dozen sparse \
         factorizations of the bordered matrix per increment, whose cost does not scale with \
         the active set times a solve, except where its set is no basis or far from one (at \
         collapse, above); \
         `newton` factors a sparse tangent per iteration instead{newton}.",
        limit.describe("all levels")
    )
}

/// Where the finest completed `fast` footing run spent its pivots: over the run, and in the
/// increment with the most of them, with the passes that started from the interior-point
/// prediction in each.
fn fast_collapse(rows: &[Row]) -> String {
    let Some(r) = rows
        .iter()
        .filter(|r| r.study == Study::Footing && r.variant == Variant::Fast)
        .filter(|r| r.result.failure.is_none())
        .max_by_key(|r| r.level)
    else {
        return String::new();
    };
    let h = &r.result.history;
    let sum = |f: fn(&StepRecord) -> usize| h.iter().map(f).sum::<usize>();
    let Some(top) = h.iter().max_by_key(|x| x.pivots) else {
        return String::new();
    };
    format!(
        "On its finest completed level ({} dofs) `fast` made {} pivots and {} interior-point \
         iterations, and {} of its {} passes on the bordered basis were answered from the \
         predicted set ({} of them through the crossover; {} predictions dropped); step {} \
         alone made {} of the pivots ({:.0} %), with {} of its {} passes answered from the \
         prediction ({} through the crossover) and {} predictions dropped.{}",
        r.result.dofs,
        sum(|x| x.pivots),
        sum(|x| x.interior_iterations),
        sum(|x| x.interior_passes),
        sum(|x| x.bordered_passes),
        sum(|x| x.interior_crossovers),
        sum(|x| x.interior_dropped),
        top.step,
        top.pivots,
        100.0 * top.pivots as f64 / sum(|x| x.pivots).max(1) as f64,
        top.interior_passes,
        top.passes,
        top.interior_crossovers,
        top.interior_dropped,
        if top.interior_dropped + top.interior_crossovers > 0 {
            " There the plastic flow is a mechanism whose multipliers are not unique (the \
             increment into collapse): the interior point ends inside their set, whose M_ZZ is \
             then singular, or nearly. A singular one does not factor: the crossover \
             (`lcp::crossover`) moves z along each direction of its null space until a \
             condition's z reaches zero, drops that condition, and Lemke starts from the vertex \
             so reached (where that fails, the prediction is dropped and Lemke walks from the \
             pass's guess: the last increment's set in the first pass, the previous pass's \
             solution in a later one). A nearly singular one factors, but its basic solution is \
             far from feasible, and the path from it can end on a basis whose certificate \
             fails, from which Lemke starts once more \
             (`lcp::lemke_bordered::solve_lemke_bordered`)."
        } else {
            ""
        }
    )
}

/// The dofs of the study's finest footing level (run or skipped).
fn footing_finest_dofs(rows: &[Row], skips: &[Skip]) -> usize {
    skips
        .iter()
        .filter(|k| k.study == Study::Footing)
        .map(|k| k.dofs)
        .chain(
            rows.iter()
                .filter(|r| r.study == Study::Footing)
                .map(|r| r.result.dofs),
        )
        .max()
        .unwrap_or(0)
}

/// Which variants completed the study's finest footing level (the at least 20,000
/// dofs), with their time and error.
fn finest_level(rows: &[Row], skips: &[Skip]) -> String {
    let dofs = footing_finest_dofs(rows, skips);
    let done: Vec<String> = rows
        .iter()
        .filter(|r| r.study == Study::Footing && r.result.dofs == dofs)
        .filter(|r| r.result.failure.is_none())
        .map(|r| {
            format!(
                "`{}` in {:.1} s (error {:.3e})",
                r.variant.name(),
                r.result.wall,
                r.result.error
            )
        })
        .collect();
    let done = if done.is_empty() {
        "no variant".to_string()
    } else {
        done.join(", ")
    };
    format!("- prandtl-footing: the study's finest level ({dofs} dofs) completed by {done}.")
}

/// How far `fast` got on the footing's levels, against the study's finest level (the issue's
/// at least 20,000 dofs).
fn fast_reach(rows: &[Row], skips: &[Skip]) -> String {
    let finest = rows
        .iter()
        .filter(|r| r.study == Study::Footing && r.variant == Variant::Fast)
        .filter(|r| r.result.failure.is_none())
        .map(|r| (r.result.dofs, r.result.wall))
        .max_by_key(|r| r.0);
    let study_finest = footing_finest_dofs(rows, skips);
    match finest {
        Some((dofs, wall)) if dofs == study_finest => format!(
            "`fast` finishes the footing's finest level ({dofs} free dofs) in {wall:.0} s (its \
             budget is {FAST_BUDGET_S} s)."
        ),
        Some((dofs, _)) => {
            // Why the next level has no completed run: its skip, or the run that stopped.
            let skip = skips
                .iter()
                .find(|k| k.study == Study::Footing && k.variant == Variant::Fast);
            let stopped = rows
                .iter()
                .filter(|r| r.study == Study::Footing && r.variant == Variant::Fast)
                .filter(|r| r.result.dofs > dofs)
                .find_map(|r| Some((r.result.dofs, r.result.failure.as_ref()?)));
            let head = format!(
                "The footing's finest `fast` level has {dofs} free dofs, not the study's finest \
                 ({study_finest} dofs"
            );
            match (stopped, skip) {
                (Some((d, f)), _) => format!("{head}): its run on {d} dofs stopped ({f})."),
                (None, Some(k)) if k.reason.starts_with("predicted") => format!(
                    "{head}, in `skipped.csv`), whose predicted time was over the \
                     {FAST_BUDGET_S} s budget."
                ),
                (None, Some(k)) => format!("{head}, in `skipped.csv`: {}).", k.reason),
                (None, None) => format!("{head}), which it did not run."),
            }
        }
        None => "`fast` finished no footing level.".to_string(),
    }
}

/// One README line comparing variant `v` with `fast` on a study: the wall times on the levels
/// both completed, the largest difference of their errors, and the levels where `v` stopped.
fn versus_fast(rows: &[Row], st: Study, v: Variant) -> String {
    let of = |var: Variant| {
        rows.iter()
            .filter(move |r| r.study == st && r.variant == var)
    };
    let mut diff = 0.0f64;
    let mut both = Vec::new();
    for r in of(v).filter(|r| r.result.failure.is_none()) {
        if let Some(f) =
            of(Variant::Fast).find(|f| f.level == r.level && f.result.failure.is_none())
        {
            diff = diff.max((r.result.error - f.result.error).abs());
            both.push(format!(
                "level {} {:.4} s vs {:.4} s (x{:.2})",
                r.level,
                r.result.wall,
                f.result.wall,
                f.result.wall / r.result.wall
            ));
        }
    }
    let stopped: Vec<&Row> = of(v).filter(|r| r.result.failure.is_some()).collect();
    let mut line = format!("- {} `{}` vs `fast`: ", st.id(), v.name());
    if both.is_empty() {
        line.push_str("no level completed by both");
    } else {
        let _ = write!(
            line,
            "wall time (speed-up of `{}`) {}; largest |error({}) - error(fast)| {diff:.1e}",
            v.name(),
            both.join(", "),
            v.name()
        );
    }
    if let Some(last) = stopped.last() {
        let levels: Vec<String> = stopped.iter().map(|r| r.level.to_string()).collect();
        let _ = write!(
            line,
            "; stopped at level(s) {} (finest: {})",
            levels.join(", "),
            last.result.failure.as_deref().unwrap_or("")
        );
    }
    line.push('.');
    line
}

fn runs_count(rows: &[Row], st: Study) -> usize {
    rows.iter()
        .find(|r| r.study == st)
        .map_or(0, |r| r.result.increments)
}

/// nproc, CPU model and memory of this machine.
fn machine() -> String {
    let nproc = std::thread::available_parallelism().map_or(0, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|x| x.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or("unknown".into(), |kb| {
            format!("{:.1} GiB", kb / 1024.0 / 1024.0)
        });
    format!("- nproc: {nproc}\n- CPU: {cpu}\n- memory: {mem}\n- build: `cargo build --profile ci` (release + debug assertions + overflow checks), `target-cpu=native` (`.cargo/config.toml`)")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fast_row(dofs: usize, failure: Option<&str>) -> Row {
        Row {
            study: Study::Footing,
            variant: Variant::Fast,
            level: 0,
            scale: 1.0,
            result: RunResult {
                dofs,
                conditions: 0,
                active: 0,
                increments: 1,
                pivots: 0,
                wall: 12.0,
                error: 0.0,
                history: Vec::new(),
                newton: Vec::new(),
                failure: failure.map(str::to_string),
            },
            repeats: 1,
        }
    }

    fn fast_skip(dofs: usize, reason: &str) -> Skip {
        Skip {
            study: Study::Footing,
            variant: Variant::Fast,
            level: 1,
            scale: 2.0,
            dofs,
            conditions: 0,
            reason: reason.to_string(),
        }
    }

    /// The steepest ratio between 1 and c is the step at the mean of ln x; a steady ratio from 1
    /// to c is less steep.
    #[test]
    fn ratio_slope_bound_is_the_steepest_band_limited_ratio() {
        // ln x = 0, 1, 2, 3 (mean 1.5, sum of squares 5): the step ln c above the mean has
        // slope ln c (0.5 + 1.5) / 5, and a straight ratio from 1 to c has the smaller ln c / 3.
        let x: Vec<f64> = (0..4).map(|k| (k as f64).exp()).collect();
        let c: f64 = 3.0;
        let bound = ratio_slope_bound(&x, c);
        assert!((bound - c.ln() * 2.0 / 5.0).abs() < 1e-14, "{bound}");
        let step: Vec<f64> = [1.0, 1.0, c, c].to_vec();
        assert!((loglog_slope(&x, &step) - bound).abs() < 1e-14);
        let straight: Vec<f64> = (0..4).map(|k| c.powf(k as f64 / 3.0)).collect();
        assert!(loglog_slope(&x, &straight) < bound);
    }

    /// The verdict on a variant within the limit's band follows the bound: the slope target is
    /// excluded when the limit's slope less the band's steepest ratio is above it, not excluded
    /// otherwise; each slope names the dofs it spans.
    #[test]
    fn slope_target_says_whether_the_targets_exclude_each_other() {
        let fit = |all, fine, dofs| Fit { all, fine, dofs };
        let newton = [(
            Study::Footing,
            Variant::Newton,
            fit(1.88, 1.37, [100.0, 400.0, 1600.0]),
        )];
        let limit = fit(2.12, 1.97, [100.0, 800.0, 3200.0]);
        let steep = slope_target(&[(Study::Footing, limit, 0.31)], &newton);
        assert!(
            steep.contains("so at least 1.81: such a variant"),
            "{steep}"
        );
        assert!(steep.contains("cannot meet the target"), "{steep}");
        assert!(
            steep.contains("with slope 2.12 over all levels (100 to 3200 dofs), 1.97 over the finest three (800 to 3200)"),
            "{steep}"
        );
        assert!(
            steep.contains("1.88 over the levels it completed (100 to 1600 dofs), 1.37 over"),
            "{steep}"
        );
        let flat = slope_target(
            &[(
                Study::Footing,
                fit(1.8, f64::NAN, [100.0, 100.0, 200.0]),
                1.0,
            )],
            &[],
        );
        assert!(
            flat.contains("so at least 0.80, which does not exclude"),
            "{flat}"
        );
        assert!(!flat.contains("NaN"), "{flat}");
        assert!(slope_target(&[], &newton).contains("not measured"));
    }

    /// The finest level's line lists the variants that completed it, and says so when none did
    /// (a stopped run and a run on a coarser level do not count).
    #[test]
    fn finest_level_lists_the_variants_that_completed_it() {
        let mut newton = fast_row(200, None);
        newton.variant = Variant::Newton;
        let rows = [fast_row(100, None), fast_row(200, Some("ray")), newton];
        assert_eq!(
            finest_level(&rows, &[fast_skip(150, "predicted")]),
            "- prandtl-footing: the study's finest level (200 dofs) completed by `newton` in 12.0 s \
             (error 0.000e0)."
        );
        assert_eq!(
            finest_level(&rows[..2], &[fast_skip(300, "predicted")]),
            "- prandtl-footing: the study's finest level (300 dofs) completed by no variant."
        );
    }

    /// The README's sentence on how far `fast` got names the real reason it stopped short of the
    /// study's finest footing level: reached, predicted over budget, another skip, or a run that
    /// stopped (a stopped run on a coarser level does not count).
    #[test]
    fn fast_reach_names_why_the_finest_level_is_missing() {
        let reached = fast_reach(&[fast_row(100, None), fast_row(200, None)], &[]);
        assert!(
            reached
                .starts_with("`fast` finishes the footing's finest level (200 free dofs) in 12 s"),
            "{reached}"
        );
        let head = "The footing's finest `fast` level has 100 free dofs, not the study's finest \
                    (200 dofs";
        let rows = [fast_row(50, Some("ray")), fast_row(100, None)];
        let predicted = fast_reach(&rows, &[fast_skip(200, "predicted 3637 s (> budget)")]);
        assert_eq!(
            predicted,
            format!("{head}, in `skipped.csv`), whose predicted time was over the 3600 s budget.")
        );
        let cascade = fast_reach(
            &rows,
            &[fast_skip(200, "a coarser level was skipped (time)")],
        );
        assert_eq!(
            cascade,
            format!("{head}, in `skipped.csv`: a coarser level was skipped (time)).")
        );
        let stopped = fast_reach(&[fast_row(100, None), fast_row(200, Some("ray"))], &[]);
        assert_eq!(
            stopped,
            format!("{head}): its run on 200 dofs stopped (ray).")
        );
    }
}
