//! `epcontact validate`: run the selected scenes of `reference/` (all by default, in parallel),
//! compare every quantity with its references, and regenerate the report.

use crate::benchmark::{self, Outcome};
use crate::reference::{Check, Kind, References};
use crate::report::write::{write_scene, write_summary};
use crate::scene::Scene;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The scene ids under a reference directory (folders with a `scene.toml`), sorted.
pub fn scene_ids(reference: &Path) -> Result<Vec<String>, String> {
    let rd = std::fs::read_dir(reference).map_err(|e| format!("{}: {e}", reference.display()))?;
    let mut ids: Vec<String> = rd
        .flatten()
        .filter(|e| e.path().join("scene.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    ids.sort();
    Ok(ids)
}

/// The result of one scene: its outcome (or why it could not be run) and its checks.
pub struct SceneResult {
    /// Scene id.
    pub id: String,
    /// Title from the scene file.
    pub title: String,
    /// The benchmark's outcome; `Err` with the message when it could not run.
    pub outcome: Result<Outcome, String>,
    /// The references.
    pub refs: Option<References>,
    /// The comparisons (a failed run gives one failing `run` check).
    pub checks: Vec<Check>,
}

/// Runs one scene of the reference directory and compares it.
pub fn run_scene(reference: &Path, id: &str) -> SceneResult {
    let dir = reference.join(id);
    let path = dir.join("scene.toml");
    let failed = |title: String, msg: String| SceneResult {
        id: id.to_string(),
        title,
        outcome: Err(msg),
        refs: None,
        checks: vec![Check {
            scene: id.to_string(),
            quantity: "run".into(),
            kind: Kind::Regression,
            reference: f64::NAN,
            computed: f64::NAN,
            rel_error: f64::NAN,
            tolerance: f64::NAN,
            pass: false,
        }],
    };
    let scene = match Scene::read(&path) {
        Ok(s) => s,
        Err(e) => return failed(String::new(), e.to_string()),
    };
    if scene.id != id {
        return failed(
            scene.title,
            format!(
                "{}: id '{}' differs from its folder '{id}'",
                path.display(),
                scene.id
            ),
        );
    }
    let refs = match References::read(&dir) {
        Ok(r) => r,
        Err(e) => return failed(scene.title, e),
    };
    match benchmark::run(&scene, &path) {
        Ok(outcome) => {
            if let Err(e) = refs.check_units(&outcome.quantities) {
                return failed(scene.title, e);
            }
            let checks = refs.compare(id, &outcome.quantities);
            SceneResult {
                id: id.to_string(),
                title: scene.title,
                outcome: Ok(outcome),
                refs: Some(refs),
                checks,
            }
        }
        Err(e) => failed(scene.title, e.to_string()),
    }
}

/// Runs the scenes (all when `selected` is empty) in parallel, writes the report and returns
/// the results in scene order.
pub fn validate(
    reference: &Path,
    reports: &Path,
    selected: &[String],
) -> Result<Vec<SceneResult>, String> {
    let all = scene_ids(reference)?;
    if all.is_empty() {
        return Err(format!(
            "no scenes in {}: a scene is a folder holding scene.toml and expected.toml; \
             pass --reference the suite's reference folder",
            reference.display()
        ));
    }
    for s in selected {
        if !all.contains(s) {
            return Err(format!(
                "no scene '{s}' in {}; the scenes are: {}",
                reference.display(),
                all.join(", ")
            ));
        }
    }
    // In the scene order, each once (`validate a b a` runs a and b).
    let ids: Vec<String> = all
        .iter()
        .filter(|id| selected.is_empty() || selected.contains(id))
        .cloned()
        .collect();
    let results: Vec<SceneResult> = ids.par_iter().map(|id| run_scene(reference, id)).collect();
    for r in &results {
        match (&r.outcome, &r.refs) {
            (Ok(o), Some(refs)) => write_scene(reports, &r.id, &r.title, o, refs, &r.checks)?,
            (Err(msg), _) => {
                // The data and figures of an earlier run would sit next to this section as if
                // they were its own.
                let dir = reports.join(&r.id);
                for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                    let p = entry.path();
                    if p.extension().is_some_and(|e| e == "csv" || e == "png") {
                        std::fs::remove_file(&p).map_err(|e| format!("{}: {e}", p.display()))?;
                    }
                }
                let path: PathBuf = dir.join("section.md");
                let text = format!(
                    "## `{}`: {}\n\n**The scene could not be run:** {msg}\n",
                    r.id, r.title
                );
                crate::report::format::write_atomic(&path, text.as_bytes())
                    .map_err(|e| format!("{}: {e}", path.display()))?;
            }
            _ => {}
        }
    }
    let checks: Vec<Check> = results.iter().flat_map(|r| r.checks.clone()).collect();
    write_summary(reports, &ids, &checks, &all)?;
    Ok(results)
}
