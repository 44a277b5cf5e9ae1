//! Writing the report: per scene `reports/<scene>/` (CSV tables, PNG figures, `section.md`),
//! then `reports/validation.csv` and `reports/README.md`. Every number is rounded (no timings,
//! dates or paths), so two runs on the same machine leave the committed report unchanged.

use super::figure::{draw_panels_png, draw_png};
use super::format::{format_sig, write_atomic};
use crate::benchmark::{Outcome, Plot, RunCertificate, DIGITS};
use crate::reference::{Check, Kind, References, REGRESSION_REL};
use std::fmt::Write as _;
use std::path::Path;

/// The exact header of `reports/validation.csv` (a contract).
pub const VALIDATION_HEADER: &str =
    "scene,quantity,kind,reference,computed,rel_error,tolerance,status";

fn io(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Writes a table as CSV.
pub fn write_table(dir: &Path, t: &crate::benchmark::Table) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&t.header).map_err(|e| io(dir, e))?;
    for r in &t.rows {
        w.write_record(r.iter().map(|v| format_sig(*v, DIGITS)))
            .map_err(|e| io(dir, e))?;
    }
    let bytes = w.into_inner().map_err(|e| io(dir, e))?;
    let path = dir.join(format!("{}.csv", t.name));
    write_atomic(&path, &bytes).map_err(|e| io(&path, e))
}

fn status(pass: bool) -> &'static str {
    if pass {
        "pass"
    } else {
        "fail"
    }
}

/// Writes one scene's directory: tables, figures and `section.md`.
pub fn write_scene(
    reports: &Path,
    scene: &str,
    title: &str,
    outcome: &Outcome,
    refs: &References,
    checks: &[Check],
) -> Result<(), String> {
    let dir = reports.join(scene);
    for t in &outcome.tables {
        write_table(&dir, t)?;
    }
    for f in &outcome.figures {
        let path = dir.join(format!("{}.png", f.name));
        match &f.plot {
            Plot::Chart(c) => draw_png(c, &path),
            Plot::Mesh(m) => draw_panels_png(m, &path),
        }
        .map_err(|e| e.to_string())?;
    }
    let mut md = String::new();
    let passed = checks.iter().filter(|c| c.pass).count();
    let _ = writeln!(md, "## `{scene}`: {title}\n");
    let _ = writeln!(md, "{passed} of {} checks pass.\n", checks.len());
    let _ = writeln!(
        md,
        "| quantity | kind | unit | reference | computed | rel. error | tolerance | status |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for c in checks {
        let expected = refs.expected.quantity.iter().find(|e| e.name == c.quantity);
        // The benchmark's unit (`References::check_units` holds it equal to expected.toml's); a
        // quantity no longer computed has only its expected.toml unit, if any.
        let unit = outcome
            .quantities
            .iter()
            .find(|q| q.name == c.quantity)
            .map(|q| q.unit)
            .or(expected.map(|e| e.unit.as_str()))
            .unwrap_or("");
        // Where an absolute floor governs (the tolerance is above the relative part: abs >
        // rel |ref|, for a physics reference or a regression value), the error and the
        // tolerance are shown absolute: the floor over a small reference would read as a
        // relative tolerance of hundreds. (max(abs, rel |ref|) / |ref| is rel to rounding when
        // the relative part governs.)
        let rel = match c.kind {
            Kind::Regression => Some(REGRESSION_REL),
            _ => expected.map(|e| e.rel),
        };
        let floor = rel
            .filter(|&rel| c.reference != 0.0 && c.tolerance > rel * (1.0 + 1e-12))
            .map(|_| c.tolerance * c.reference.abs());
        let (error, tolerance) = match floor {
            Some(abs) => (
                format!("abs {}", format_sig((c.computed - c.reference).abs(), 2)),
                format!("abs {}", format_sig(abs, 2)),
            ),
            _ => (format_sig(c.rel_error, 2), format_sig(c.tolerance, 2)),
        };
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {} | {} | {} | **{}** |",
            c.quantity,
            c.kind.name(),
            unit,
            format_sig(c.reference, 7),
            format_sig(c.computed, 7),
            error,
            tolerance,
            status(c.pass)
        );
    }
    if !refs.expected.quantity.is_empty() {
        let _ = writeln!(md, "\nWhy each physics tolerance, and what it verifies:\n");
        // Consecutive quantities with the same tolerance reason share one item (a requirement or
        // source that differs only by the quantity's case is given for the first).
        for group in refs.expected.quantity.chunk_by(|a, b| a.reason == b.reason) {
            let e = &group[0];
            let names: Vec<String> = group.iter().map(|q| format!("`{}`", q.name)).collect();
            let likewise = |same: bool| {
                if same {
                    ""
                } else {
                    " (likewise for each of the others)"
                }
            };
            let _ = writeln!(
                md,
                "- {}: {}{} *Tolerance:* {} *Source:* {}{}",
                names.join(", "),
                e.requirement,
                likewise(group.iter().all(|q| q.requirement == e.requirement)),
                e.reason,
                e.source,
                likewise(group.iter().all(|q| q.source == e.source)),
            );
        }
    }
    let h = &outcome.history;
    if !h.is_empty() {
        let max_piv = h.iter().map(|r| r.pivots).max().unwrap_or(0);
        let worst_eq = h.iter().map(|r| r.equilibrium).fold(0.0, f64::max);
        let worst_cp = h.iter().map(|r| r.complementarity).fold(0.0, f64::max);
        let worst_fe = h
            .iter()
            .map(|r| r.feasibility)
            .fold(f64::INFINITY, f64::min);
        let worst_state = h
            .iter()
            .filter(|r| r.status == crate::lcp::LcpStatus::Solved)
            .map(|r| r.state_excess)
            .fold(f64::NEG_INFINITY, crate::point::worst);
        let all_ok = h.iter().all(|r| r.ok());
        let _ = writeln!(
            md,
            "\nCertificate of the main run: {} increments, all {}; at most {} pivots per increment; \
             worst equilibrium residual {:.0e}, worst complementarity {:.0e}, smallest scaled condition value {:.0e}, \
             largest condition excess of a state {}.",
            h.len(),
            if all_ok { "solved and certified" } else { "NOT all certified" },
            max_piv,
            worst_eq,
            worst_cp,
            worst_fe,
            if worst_state == f64::NEG_INFINITY {
                "none (no conditions)".to_string()
            } else {
                format!("{worst_state:.0e} of the stress level (negative: slack)")
            }
        );
        let bordered: usize = h.iter().map(|r| r.bordered_passes).sum();
        let passes: usize = h.iter().map(|r| r.passes).sum();
        let fell: Vec<String> = h
            .iter()
            .flat_map(|r| {
                r.fallbacks
                    .iter()
                    .map(move |f| format!("increment {}, {f}", r.step))
            })
            .collect();
        let basis = if bordered == 0 && passes == 1 {
            "the dense inverse in its one LCP".to_string()
        } else if bordered == 0 {
            format!("the dense inverse in all {passes} LCPs")
        } else {
            let fallbacks = match fell.len() {
                0 => "none fell back to the dense path".to_string(),
                n => format!("{n} fell back to the dense path ({})", fell.join("; ")),
            };
            format!(
                "started on the sparse bordered factor in {bordered} of the {passes} LCPs, the \
                 dense inverse in the others; {fallbacks}"
            )
        };
        let _ = writeln!(md, "\nLemke's basis in the main run: {basis}.");
        if let Some(r) = h
            .iter()
            .filter(|r| r.out_of_plane_checked > 0)
            .max_by_key(|r| r.out_of_plane_outside)
        {
            let _ = writeln!(
                md,
                "\nOut-of-plane stress: s_z = nu (s_x + s_y) lies outside the in-plane principal \
                 stresses, where the planes' in-plane criterion is not the 3D Mohr-Coulomb \
                 criterion, at {} of {} yield points at most (increment {}, load factor {}).",
                r.out_of_plane_outside,
                r.out_of_plane_checked,
                r.step,
                format_sig(r.load_factor, 4)
            );
        }
    }
    if !outcome.runs.is_empty() {
        md.push_str(&runs_table(&outcome.runs));
    }
    for n in &outcome.notes {
        let _ = writeln!(md, "\n{n}");
    }
    for f in &outcome.figures {
        let _ = writeln!(md, "\n![{0}]({scene}/{0}.png)\n\n*{1}*", f.name, f.caption);
    }
    if !outcome.tables.is_empty() {
        let list: Vec<String> = outcome
            .tables
            .iter()
            .map(|t| format!("[`{0}.csv`]({scene}/{0}.csv)", t.name))
            .collect();
        let _ = writeln!(md, "\nData: {}.", list.join(", "));
    }
    let path = dir.join("section.md");
    write_atomic(&path, md.as_bytes()).map_err(|e| io(&path, e))
}

/// Rewrites `validation.csv` (replacing the rows of the scenes just run, keeping the others)
/// and `README.md` from every scene section present.
pub fn write_summary(
    reports: &Path,
    scenes_run: &[String],
    checks: &[Check],
    all_scenes: &[String],
) -> Result<(), String> {
    let csv_path = reports.join("validation.csv");
    let mut rows: Vec<Vec<String>> = Vec::new();
    if let Ok(mut r) = csv::Reader::from_path(&csv_path) {
        for rec in r.records().flatten() {
            let scene = rec.get(0).unwrap_or("").to_string();
            if !scenes_run.contains(&scene) && all_scenes.contains(&scene) {
                rows.push(rec.iter().map(String::from).collect());
            }
        }
    }
    for c in checks {
        rows.push(vec![
            c.scene.clone(),
            c.quantity.clone(),
            c.kind.name().to_string(),
            format_sig(c.reference, DIGITS),
            format_sig(c.computed, DIGITS),
            format_sig(c.rel_error, 3),
            format_sig(c.tolerance, 3),
            status(c.pass).to_string(),
        ]);
    }
    let order = |s: &str| all_scenes.iter().position(|x| x == s).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| order(&r[0]));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(VALIDATION_HEADER.split(','))
        .map_err(|e| io(&csv_path, e))?;
    for r in &rows {
        w.write_record(r).map_err(|e| io(&csv_path, e))?;
    }
    write_atomic(&csv_path, &w.into_inner().map_err(|e| io(&csv_path, e))?)
        .map_err(|e| io(&csv_path, e))?;

    let mut md = String::from(include_str!("readme_head.md"));
    let _ = writeln!(
        md,
        "\n## Summary\n\n| scene | checks | passed | failed |\n|---|---|---|---|"
    );
    for s in all_scenes {
        let n = rows.iter().filter(|r| &r[0] == s).count();
        let p = rows.iter().filter(|r| &r[0] == s && r[7] == "pass").count();
        let _ = writeln!(md, "| [`{s}`](#{s}) | {n} | {p} | {} |", n - p);
    }
    for s in all_scenes {
        if let Ok(sec) = std::fs::read_to_string(reports.join(s).join("section.md")) {
            let _ = writeln!(md, "\n<a id=\"{s}\"></a>\n\n{sec}");
        }
    }
    let path = reports.join("README.md");
    write_atomic(&path, md.as_bytes()).map_err(|e| io(&path, e))
}

/// The certificates of every run of a scene, one row each, after a line that counts them.
fn runs_table(runs: &[RunCertificate]) -> String {
    let clean = runs.iter().filter(|r| r.uncertified == 0).count();
    let mut md = format!(
        "\nCertificates of every run of the scene ({} run{}, {clean} of them certified in every \
         increment). An increment counts once per attempt: one that failed and was retried in \
         smaller steps (increment cutting after a ray of a non-PSD M, a bisection toward a \
         collapse) is named in its run's row, as is a last increment that ended the run; the \
         residuals are the worst over the certified increments:\n\n\
         | run | increments | LCPs | certified | max pivots | equilibrium | complementarity | \
         smallest condition value | LCPs on the bordered basis | fallbacks |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        runs.len(),
        if runs.len() == 1 { "" } else { "s" }
    );
    for r in runs {
        let [eq, cp, fe] = r.worst;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {eq:.0e} | {cp:.0e} | {fe:.0e} | {} | {} |",
            r.label,
            r.increments,
            r.lcps,
            r.certified(),
            r.max_pivots,
            r.bordered,
            r.fallbacks
        );
    }
    md
}
