//! Lemke's path against the load path: how many basis changes the loading itself makes.
//!
//! Each increment of the footing's schedule is split into N equal sub-increments, each solved
//! by `fast`, and the changes of the active set (conditions whose z > 0 differs from the last
//! sub-increment's) are summed. As N grows the sum approaches the number of events of the
//! time-resolved loading: a plane that becomes active, or stops being active, as a point's
//! stress slides from facet to facet of its polygon. At N = 1 it is the net change of each
//! increment, the fewest one-variable basis changes from the warm start to the solution.
//! Lemke's path from the warm start is a homotopy too (in the covering parameter z0), so its
//! pivots at N = 1 against both counts say whether it detours (pivots far above the events) or
//! makes about as many basis changes as the loading does, which a method that follows the load
//! path one basis change at a time (a parametric LCP in the load factor) cannot avoid either.

use super::runs::{self, Study, Variant};
use crate::scene::Scene;
use crate::stepping::Analysis;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Sub-increments per increment of the measurement.
pub const SUBDIVISIONS: [usize; 3] = [1, 4, 16];

/// One footing level with every increment split into `subdivisions` sub-increments.
#[derive(Debug, Clone)]
pub struct PathRow {
    /// Study level (index into the footing's scales).
    pub level: usize,
    /// Free dofs.
    pub dofs: usize,
    /// Sub-increments per increment.
    pub subdivisions: usize,
    /// Increments solved (the schedule's times `subdivisions`).
    pub increments: usize,
    /// Lemke's pivots over all of them.
    pub pivots: usize,
    /// Sum over them of the active-set changes against the previous sub-increment.
    pub changes: usize,
    /// Wall time of the run, s.
    pub wall: f64,
}

/// `fast` on the study scene `scene` (level `level`) with every increment of its schedule split
/// into `subdivisions` equal sub-increments. Err if an increment fails or the model cannot be
/// built.
pub fn measure(
    scene: &Scene,
    path: &Path,
    level: usize,
    subdivisions: usize,
) -> Result<PathRow, String> {
    let t0 = Instant::now();
    let (model, _) = runs::build(scene, path, Study::Footing)?;
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let solver = Variant::Fast.solver();
    let mut last: Vec<bool> = Vec::new();
    let (mut from, mut pivots, mut changes) = (0.0, 0, 0);
    for &f in &scene.load.factors {
        for k in 1..=subdivisions {
            let to = from + (f - from) * k as f64 / subdivisions as f64;
            if let Some(why) = runs::increment(&mut an, to, &solver) {
                return Err(format!(
                    "path events, level {level}, {subdivisions} sub-increments: {why}"
                ));
            }
            pivots += an.history.last().map_or(0, |r| r.pivots);
            let now = &an.active;
            let was = |i: usize| last.get(i).copied().unwrap_or(false);
            changes += (0..now.len()).filter(|&i| now[i] != was(i)).count();
            last.clone_from(now);
        }
        from = f;
    }
    Ok(PathRow {
        level,
        dofs: an.stiffness.map.nfree,
        subdivisions,
        increments: an.history.len(),
        pivots,
        changes,
        wall: t0.elapsed().as_secs_f64(),
    })
}

/// `path_events.csv`.
pub fn csv(rows: &[PathRow]) -> String {
    let mut out = String::from("level,dofs,subdivisions,increments,pivots,changes,wall_s\n");
    for r in rows {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.6e}",
            r.level, r.dofs, r.subdivisions, r.increments, r.pivots, r.changes, r.wall
        );
    }
    out
}

/// The README's section on the measurement: the table, and per level `fast`'s pivots on the
/// schedule against the events counted with the most sub-increments.
pub fn section(rows: &[PathRow]) -> String {
    let finest = SUBDIVISIONS[SUBDIVISIONS.len() - 1];
    let mut md = String::from(
        "\n## Lemke's path against the load path (`path_events.csv`)\n\n\
         `fast` on the footing with every increment of its schedule split into N equal \
         sub-increments (`src/perf/path.rs`): `changes` sums, over all the sub-increments, the \
         conditions whose activity differs from the previous sub-increment's. At N = 1 it is the \
         net change of each increment, the fewest one-variable basis changes from the warm \
         start to the solution; as N grows it approaches the events of the time-resolved \
         loading (a plane that becomes active or inactive within an increment, as a point's \
         stress slides over its polygon), which a method that follows the load path one basis \
         change at a time makes at least. Lemke's covering path is such a homotopy in z0, not in \
         the load.\n\n\
         | level | dofs | sub-increments | increments | pivots | active-set changes | wall (s) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.2} |",
            r.level, r.dofs, r.subdivisions, r.increments, r.pivots, r.changes, r.wall
        );
    }
    md.push('\n');
    let mut levels: Vec<usize> = rows.iter().map(|r| r.level).collect();
    levels.dedup();
    let mut events = Vec::new();
    for level in levels {
        let at = |n: usize| {
            rows.iter()
                .find(|r| r.level == level && r.subdivisions == n)
        };
        if let (Some(one), Some(fine)) = (at(1), at(finest)) {
            let _ = writeln!(
                md,
                "- level {level} ({} dofs): `fast`'s {} pivots on the schedule's increments \
                 against {} net changes, and {} events with {finest} sub-increments per \
                 increment: the pivots are {:.2} times the events counted so, {:.2} times the \
                 net changes.",
                one.dofs,
                one.pivots,
                one.changes,
                fine.changes,
                one.pivots as f64 / fine.changes as f64,
                one.pivots as f64 / one.changes as f64,
            );
            events.push((one.dofs as f64, fine.changes as f64));
        }
    }
    if events.len() >= 2 {
        let (x, y): (Vec<f64>, Vec<f64>) = events.into_iter().unzip();
        let _ = writeln!(
            md,
            "- The events with {finest} sub-increments grow with slope {:.2} against the dofs \
             over these levels; each pivot costs at least one pass over the LCP's rows, which \
             grow with the dofs too.",
            super::loglog_slope(&x, &y)
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unsplit, the measurement is the study's `fast` run (the same pivots) and counts at most
    /// one change per condition and increment; split in two, it solves twice the increments.
    #[test]
    fn one_sub_increment_is_the_study_run() {
        let (scene, path) = runs::coarsest_footing();
        let run = runs::run_once(&scene, path, Study::Footing, &Variant::Fast.solver()).unwrap();
        let one = measure(&scene, path, 0, 1).unwrap();
        assert_eq!(one.pivots, run.pivots);
        assert_eq!(one.increments, scene.load.factors.len());
        assert!(one.changes > 0 && one.changes <= one.increments * run.conditions);
        // The active set ends as the run's: its last increment's active count is reached.
        assert!(one.changes >= run.active);
        let two = measure(&scene, path, 0, 2).unwrap();
        assert_eq!(two.increments, 2 * one.increments);
    }

    /// The section compares each level's unsplit pivots with its finest count and fits the
    /// growth of the events over the levels.
    #[test]
    fn the_section_gives_the_ratios_and_the_growth() {
        let row = |level, dofs, subdivisions, pivots, changes| PathRow {
            level,
            dofs,
            subdivisions,
            increments: 15 * subdivisions,
            pivots,
            changes,
            wall: 1.0,
        };
        let rows = [
            row(3, 100, 1, 300, 100),
            row(3, 100, 16, 350, 250),
            row(4, 400, 1, 1200, 400),
            row(4, 400, 16, 1400, 1000),
        ];
        let md = section(&rows);
        assert!(
            md.contains("| 3 | 100 | 16 | 240 | 350 | 250 | 1.00 |"),
            "{md}"
        );
        assert!(
            md.contains("pivots are 1.20 times the events counted so, 3.00 times the net changes"),
            "{md}"
        );
        // Events 250 to 1000 for dofs 100 to 400: slope 1.
        assert!(md.contains("grow with slope 1.00 against the dofs"), "{md}");
        assert_eq!(csv(&rows).lines().count(), 5);
    }
}
