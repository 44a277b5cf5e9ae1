//! The `epcontact` command line. Exit codes: 0 success, 1 validation failure, 2 bad input,
//! 3 a solve that ended without a solution.

use clap::{Parser, Subcommand};
use epcontact::benchmark::DIGITS;
use epcontact::reference::References;
use epcontact::report::format::format_sig;
use epcontact::scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit code: validation failure.
const EXIT_FAIL: u8 = 1;
/// Exit code: bad input (scene file, mesh, options).
const EXIT_INPUT: u8 = 2;
/// Exit code: a solve ended without a solution.
const EXIT_UNSOLVED: u8 = 3;

#[derive(Parser)]
#[command(
    name = "epcontact",
    version,
    about = "Elastoplastic contact FE analysis as linear complementarity problems (Lemke), with its V&V suite"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve the scenes of reference/ (all, or those named), compare with their references,
    /// regenerate reports/, and exit 1 on any failure.
    Validate {
        /// Scene ids (default: all).
        scenes: Vec<String>,
        /// Reference directory.
        #[arg(long, default_value = "reference")]
        reference: PathBuf,
        /// Report directory.
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
    },
    /// Rewrite the regression values of a scene from a fresh run (never the analytic or paper
    /// references), printing what changed. Never run in CI.
    Bless {
        /// Scene id.
        scene: String,
        /// Reference directory.
        #[arg(long, default_value = "reference")]
        reference: PathBuf,
    },
    /// The work-precision study of the solver variants (writes reports/perf/; never run by
    /// `make validate`).
    Bench {
        /// Report directory.
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        /// Fewer mesh levels (a smoke run).
        #[arg(long)]
        quick: bool,
    },
    /// The numerical stability sweeps (writes reports/stress/).
    Stress {
        /// Report directory.
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        /// Small sizes only (as in `make test`).
        #[arg(long)]
        quick: bool,
    },
    /// Run any scene file and print its step records; optionally write a ParaView series.
    Run {
        /// The scene file.
        scene: PathBuf,
        /// Write DIR/<id>_NNNN.vtu per increment (0000: the initial state), contact files
        /// DIR/<id>_contact_NNNN.vtu and the series DIR/<id>.pvd.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Export each increment's LCP (M, q, z, w) as Matrix Market files into DIR.
        #[arg(long, value_name = "DIR")]
        export_lcp: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    faer::set_global_parallelism(faer::Par::Seq);
    let cli = Cli::parse();
    match cli.command {
        Command::Validate {
            scenes,
            reference,
            reports,
        } => validate(&reference, &reports, &scenes),
        Command::Bless { scene, reference } => bless(&reference, &scene),
        Command::Bench { reports, quick } => study(epcontact::perf::run(&reports, quick)),
        Command::Stress { reports, quick } => study(epcontact::stress::run(&reports, quick)),
        Command::Run {
            scene,
            out,
            export_lcp,
        } => run(&scene, out.as_deref(), export_lcp.as_deref()),
    }
}

fn validate(reference: &std::path::Path, reports: &std::path::Path, scenes: &[String]) -> ExitCode {
    let results = match epcontact::validate::validate(reference, reports, scenes) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    // The quantity column as wide as its longest name, so that the columns stay aligned.
    let width = results
        .iter()
        .flat_map(|r| &r.checks)
        .map(|c| c.quantity.len())
        .fold("quantity".len(), usize::max);
    println!(
        "{:<19} {:<width$} {:<10} {:>14} {:>14} {:>9} {:>9}  status",
        "scene", "quantity", "kind", "reference", "computed", "rel_err", "tol"
    );
    let (mut passed, mut failed) = (0, 0);
    for r in &results {
        if let Err(msg) = &r.outcome {
            eprintln!("{}: could not run: {msg}", r.id);
        }
        for c in &r.checks {
            if c.pass {
                passed += 1;
            } else {
                failed += 1;
            }
            println!(
                "{:<19} {:<width$} {:<10} {:>14} {:>14} {:>9} {:>9}  {}",
                c.scene,
                c.quantity,
                c.kind.name(),
                format_sig(c.reference, 8),
                format_sig(c.computed, 8),
                format_sig(c.rel_error, 2),
                format_sig(c.tolerance, 2),
                if c.pass { "pass" } else { "FAIL" }
            );
        }
    }
    for r in &results {
        if let Err(msg) = &r.outcome {
            eprintln!("FAIL {} / run: the scene could not be run: {msg}", r.id);
            continue;
        }
        for c in r.checks.iter().filter(|c| !c.pass) {
            eprintln!(
                "FAIL {} / {} ({}): computed {} against {} (rel. error {} > tolerance {})",
                c.scene,
                c.quantity,
                c.kind.name(),
                format_sig(c.computed, DIGITS),
                format_sig(c.reference, DIGITS),
                format_sig(c.rel_error, 3),
                format_sig(c.tolerance, 3)
            );
        }
    }
    println!("{passed} passed, {failed} failed");
    if failed > 0 {
        ExitCode::from(EXIT_FAIL)
    } else {
        ExitCode::SUCCESS
    }
}

fn study(result: Result<(), String>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_FAIL)
        }
    }
}

fn bless(reference: &std::path::Path, id: &str) -> ExitCode {
    // The scene and its references are checked before the (possibly long) run.
    match epcontact::validate::scene_ids(reference) {
        Ok(all) if !all.iter().any(|s| s == id) => {
            eprintln!(
                "error: no scene '{id}' in {}; the scenes are: {}",
                reference.display(),
                all.join(", ")
            );
            return ExitCode::from(EXIT_INPUT);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
        Ok(_) => {}
    }
    let refs = match References::read(&reference.join(id)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    let r = epcontact::validate::run_scene(reference, id);
    let outcome = match r.outcome {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    match refs.bless(&outcome.quantities) {
        Ok(changes) if changes.is_empty() => println!("{id}: no regression value changed"),
        Ok(changes) => {
            for c in changes {
                println!("{id}: {c}");
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    }
    ExitCode::SUCCESS
}

fn run(
    path: &std::path::Path,
    out: Option<&std::path::Path>,
    export_lcp: Option<&std::path::Path>,
) -> ExitCode {
    use epcontact::stepping::{Analysis, SolverSettings};
    use std::io::IsTerminal;
    let scene = match Scene::read(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    let (mesh, model) = match scene.build(path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    let mut analysis = match Analysis::new(model) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::from(EXIT_INPUT);
        }
    };
    let settings = SolverSettings::default();
    let mut series = out.map(|dir| epcontact::output::VtuSeries::new(dir, &scene.id, &analysis));
    if let Some(s) = series.as_mut() {
        if let Err(e) = s.write(0, &mesh, &analysis) {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    }
    let factors = &scene.load.factors;
    let bar = (factors.len() > 1 && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(factors.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} increments {msg}",
        ) {
            b.set_style(style.progress_chars("=> "));
        }
        b
    });
    let mut failure = None;
    for &f in factors {
        if let Some(b) = &bar {
            b.set_message(format!("load factor {f}"));
        }
        let step = analysis.history.len() + 1;
        let mut export_error = None;
        let rec = match export_lcp {
            Some(dir) => analysis.step_with(
                f,
                &settings,
                Some(&mut |pass, lcp, sol| {
                    let prefix = format!("step_{step:04}_pass_{pass}");
                    if let Err(e) =
                        epcontact::output::lcp_export::export_lcp(dir, &prefix, lcp, Some(sol))
                    {
                        export_error.get_or_insert(e.to_string());
                    }
                }),
            ),
            None => analysis.step(f, &settings),
        };
        if let Some(e) = export_error {
            eprintln!("error: --export-lcp: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
        if !rec.ok() {
            failure = Some(epcontact::stepping::StepFailure(Box::new(rec)));
            break;
        }
        if let Some(s) = series.as_mut() {
            if let Err(e) = s.write(rec.step, &mesh, &analysis) {
                if let Some(b) = &bar {
                    b.abandon();
                }
                eprintln!("error: {e}");
                return ExitCode::from(EXIT_INPUT);
            }
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    println!("step,load_factor,status,pivots,conditions,in_lcp,active,equilibrium,complementarity,feasibility,passes,bordered_passes,fallbacks");
    for r in &analysis.history {
        println!(
            "{},{},{:?},{},{},{},{},{:.1e},{:.1e},{:.1e},{},{},{}",
            r.step,
            format_sig(r.load_factor, 15),
            r.status,
            r.pivots,
            r.conditions,
            r.in_lcp,
            r.active,
            r.equilibrium,
            r.complementarity,
            r.feasibility,
            r.passes,
            r.bordered_passes,
            r.fallbacks.len()
        );
    }
    if let Some(s) = &series {
        eprintln!("wrote {}", s.pvd_path().display());
    }
    if let Some(f) = failure {
        eprintln!("{}: {f}", path.display());
        return ExitCode::from(EXIT_UNSOLVED);
    }
    ExitCode::SUCCESS
}
