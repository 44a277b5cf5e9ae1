//! Sweep 7: non-associated flow. The Prandtl footing (smooth strip, displacement control) on a
//! small mesh with phi = 0, 10, 20, 30 deg and psi = 1 (associated) or 0 (no dilatancy). With
//! psi = 0 and phi > 0 the LCP matrix is non-symmetric with an indefinite symmetric part, and
//! Lemke may end on a secondary ray that proves nothing. What must hold: the run stops cleanly at
//! that increment with the status in its record (no hang, no silent wrong result), and every
//! increment before it certifies; associated runs and Tresca (psi has no effect) run through.

use super::Sweep;
use crate::benchmark::prandtl::{footing, prandtl_nc, FootingRun};
use crate::benchmark::Table;
use crate::lcp::LcpStatus;
use crate::mesh::generate::{Axis, Pattern, Segment};
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::{MeshSpec, Scene};

/// The small footing mesh: 4 + 3 cells across (graded to the footing edge), 5 down, T6.
pub fn small_footing(scene: &Scene, phi: f64, psi: f64) -> Scene {
    let mut s = scene.clone();
    s.mesh = MeshSpec::Rectangle {
        x: Axis {
            from: 0.0,
            segments: vec![
                Segment {
                    to: 1.0,
                    cells: 4,
                    ratio: 0.3,
                },
                Segment {
                    to: 5.0,
                    cells: 3,
                    ratio: 5.0,
                },
            ],
        },
        y: Axis {
            from: -5.0,
            segments: vec![Segment {
                to: 0.0,
                cells: 5,
                ratio: 0.12,
            }],
        },
        pattern: Pattern::Quadratic,
    };
    if let Some(pl) = s.material[0].plastic.as_mut() {
        pl.friction_angle = phi;
        pl.dilatancy_factor = psi;
    }
    let scale = prandtl_nc(phi) / prandtl_nc(0.0);
    for f in s.load.factors.iter_mut() {
        *f *= scale;
    }
    s
}

/// One variant's summary.
#[derive(Debug, Clone)]
pub struct RayCase {
    /// Friction angle (deg).
    pub phi: f64,
    /// Dilatancy factor.
    pub psi: f64,
    /// Increments scheduled.
    pub scheduled: usize,
    /// Increments solved.
    pub solved: usize,
    /// The failed increment's record, if any.
    pub failed: Option<crate::stepping::StepRecord>,
    /// Last q / c reached.
    pub last_q: f64,
    /// Yielded elements at the last solved state, and the deepest / widest centroid of them (m).
    pub plastic: (usize, f64, f64),
    /// Every solved increment certified.
    pub all_certified: bool,
}

fn summarize(phi: f64, psi: f64, scheduled: usize, r: &FootingRun) -> RayCase {
    let failed = r.history.iter().find(|h| !h.ok()).cloned();
    let mut cnt = 0;
    let (mut depth, mut width) = (0.0f64, 0.0f64);
    for (e, &v) in r.mesh.elements.iter().zip(&r.plastic) {
        if v > 0.0 {
            cnt += 1;
            let c = e.nodes[..3].iter().fold([0.0, 0.0], |a, &n| {
                [
                    a[0] + r.mesh.nodes[n][0] / 3.0,
                    a[1] + r.mesh.nodes[n][1] / 3.0,
                ]
            });
            depth = depth.max(-c[1]);
            width = width.max(c[0]);
        }
    }
    RayCase {
        phi,
        psi,
        scheduled,
        solved: r.curve.len(),
        all_certified: r
            .history
            .iter()
            .filter(|h| h.status == LcpStatus::Solved)
            .all(|h| h.certified)
            || failed.is_some(),
        failed,
        last_q: r.curve.last().map_or(0.0, |p| p.1),
        plastic: (cnt, depth, width),
    }
}

/// Runs the variants.
pub fn cases(quick: bool) -> Result<Vec<RayCase>, String> {
    let (scene, path) = super::reference_scene("prandtl-footing")?;
    let phis: &[f64] = if quick {
        &[0.0, 30.0]
    } else {
        &[0.0, 10.0, 20.0, 30.0]
    };
    let mut out = Vec::new();
    for &phi in phis {
        for psi in [1.0, 0.0] {
            let sc = small_footing(&scene, phi, psi);
            let r = footing(&sc, &path, 1.0).map_err(|e| e.to_string())?;
            out.push(summarize(phi, psi, sc.load.factors.len(), &r));
        }
    }
    Ok(out)
}

/// What must hold for one variant: every solved increment certified, the run stops at the first
/// failed increment (nothing solved after it), and associated / Tresca runs complete.
pub fn case_holds(c: &RayCase) -> bool {
    let stops = c.failed.as_ref().is_none_or(|f| f.step == c.solved + 1);
    let must_complete = c.psi == 1.0 || c.phi == 0.0;
    let complete = c.solved == c.scheduled;
    stops && c.all_certified && (!must_complete || complete)
}

/// CSV columns shared by the run tables of the non-associated and high-friction sweeps.
const RUN_COLUMNS: [&str; 7] = [
    "psi",
    "increments_scheduled",
    "increments_solved",
    "failed_increment",
    "failed_status",
    "failed_pivots",
    "failed_in_lcp",
];

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let cs = cases(quick)?;
    let mut table = Table::new(
        "nonassociated",
        &[
            &["phi_deg"][..],
            &RUN_COLUMNS,
            &[
                "last_q_over_c",
                "plastic_elements",
                "plastic_depth_m",
                "plastic_width_m",
            ][..],
        ]
        .concat(),
    );
    let mut pts1 = Vec::new();
    let mut pts0 = Vec::new();
    let mut lines = Vec::new();
    for c in &cs {
        let f = c.failed.as_ref();
        table.push(&[
            c.phi,
            c.psi,
            c.scheduled as f64,
            c.solved as f64,
            f.map_or(0.0, |r| r.step as f64),
            f.map_or(0.0, |r| super::status_code(r.status)),
            f.map_or(0.0, |r| r.pivots as f64),
            f.map_or(0.0, |r| r.in_lcp as f64),
            c.last_q,
            c.plastic.0 as f64,
            c.plastic.1,
            c.plastic.2,
        ]);
        let pt = (c.phi, c.solved as f64);
        if c.psi == 1.0 {
            pts1.push(pt);
        } else {
            pts0.push(pt);
        }
        lines.push(match f {
            Some(r) => format!(
                "phi = {}, psi = {}: increment {} of {} (settlement {:.4} b) ended as {:?} after {} \
                 pivots ({} covering restarts) with {} of {} conditions in the LCP, {} active \
                 ({}); last solved q/c = {:.3}, plastic zone {} elements to depth {:.2} m and \
                 x = {:.2} m",
                c.phi,
                c.psi,
                r.step,
                c.scheduled,
                r.load_factor,
                r.status,
                r.pivots,
                r.restarts,
                r.in_lcp,
                r.conditions,
                r.active,
                r.ray_meaning(),
                c.last_q,
                c.plastic.0,
                c.plastic.1,
                c.plastic.2
            ),
            None => format!(
                "phi = {}, psi = {}: all {} increments solved (q/c = {:.3})",
                c.phi, c.psi, c.scheduled, c.last_q
            ),
        });
    }
    let figure = Figure {
        title: "Prandtl footing (small T6 mesh): increments solved before the run stopped".into(),
        x_label: "friction angle phi (deg)".into(),
        y_label: "increments solved".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series {
                label: "psi = 1 (associated)".into(),
                points: pts1,
                style: SeriesStyle::LineMarkers,
            },
            Series {
                label: "psi = 0 (non-associated)".into(),
                points: pts0,
                style: SeriesStyle::LineMarkers,
            },
        ],
    };
    let held = cs.iter().all(case_holds);
    let finding = format!(
        "{}. Must hold (clean stop at the failed increment with its status, every earlier \
         increment certified, associated and Tresca runs complete): {held}. The record names the \
         increment, the status, the pivots, the LCP size and (StepRecord::involved) the points \
         whose conditions are basic in Lemke's last basis; the plastic zone of the last solved \
         state is given too.",
        lines.join("; ")
    );
    Ok(Sweep {
        name: "nonassociated".into(),
        table,
        figure,
        finding,
        held,
    })
}

/// Friction coefficients of the high-friction sweep ([`friction_sweep`]).
pub const FRICTIONS: &[f64] = &[0.0, 0.01, 0.1, 0.3, 0.5, 1.0, 2.0, 10.0, 1e3];

/// The displacement path of the plate, in units of the force-controlled press's settlement:
/// the scene's press schedule, then back to 0.5, 0 and -0.5 (lifted).
pub fn friction_path(scene: &Scene) -> Vec<f64> {
    let mut f = scene.load.factors.clone();
    f.extend([0.5, 0.0, -0.5]);
    f
}

/// One high-friction run.
#[derive(Debug, Clone)]
pub struct FrictionCase {
    /// Friction coefficient.
    pub mu: f64,
    /// Dilatancy factor.
    pub psi: f64,
    /// Increments scheduled.
    pub scheduled: usize,
    /// The force-controlled press (the scene's schedule): its failed increment, if any (the
    /// displacement path then goes to the settlement of its last solved state).
    pub press_failed: Option<crate::stepping::StepRecord>,
    /// Its top-corner settlement (m), the unit of the displacement path.
    pub settlement: f64,
    /// The history of the displacement-controlled path (the failed increment last).
    pub history: Vec<crate::stepping::StepRecord>,
    /// The failed increment's record, if any.
    pub failed: Option<crate::stepping::StepRecord>,
    /// Contact elements sliding at the last solved state.
    pub sliding: usize,
    /// Contact elements open (P_n = 0) at the last solved state.
    pub open: usize,
}

/// Runs the high-friction cases (psi = 1 and 0 in the full sweep, psi = 1 in the quick one).
pub fn friction_cases(quick: bool) -> Result<Vec<FrictionCase>, String> {
    let (scene, path) = super::reference_scene("rock-specimen")?;
    let psis: &[f64] = if quick { &[1.0] } else { &[1.0, 0.0] };
    let mus: &[f64] = if quick { &[0.0, 1.0, 1e3] } else { FRICTIONS };
    let mut out = Vec::new();
    for &psi in psis {
        for &mu in mus {
            let run = |s: &Scene| {
                crate::benchmark::rock::run_case(s, &path, mu, psi, true)
                    .map(|x| x.1)
                    .map_err(|e| e.to_string())
            };
            // An open contact keeps a round-off force (~1e-11 N/m here, either sign): below
            // EQUILIBRIUM_TOL of the plate force it is open, and not sliding.
            let plate = scene.rigid_body.first().map_or(0.0, |b| b.force[1].abs());
            let open = |pn: f64| pn.abs() <= super::penalty::EQUILIBRIUM_TOL * plate;
            let press = run(&scene)?;
            let settlement = press.ab.last().map_or(f64::NAN, |p| p.2);
            let mut sc = scene.clone();
            sc.load.factors = friction_path(&scene);
            for b in &mut sc.rigid_body {
                b.y = Some(settlement);
                b.force = [0.0, 0.0];
            }
            let c = run(&sc)?;
            out.push(FrictionCase {
                mu,
                psi,
                press_failed: press.failure.clone(),
                settlement,
                scheduled: sc.load.factors.len(),
                history: c.history.clone(),
                failed: c.failure.clone(),
                sliding: c.contacts.iter().filter(|x| x.3 && !open(x.2)).count(),
                open: c.contacts.iter().filter(|x| open(x.2)).count(),
            });
        }
    }
    Ok(out)
}

/// The clean-stop property: every increment before the failed one (or every increment) is
/// certified, the failed one is the last in the history and its record names a status other than
/// Solved or a failed certificate, and a complete run has the whole schedule; without friction
/// (nothing for the trap to bite on) the run must complete.
pub fn friction_holds(c: &FrictionCase) -> bool {
    let n = c.history.len();
    if c.mu == 0.0 && c.failed.is_some() {
        return false;
    }
    let earlier = c.history[..n.saturating_sub(1)].iter().all(|h| h.ok());
    match &c.failed {
        None => n == c.scheduled && c.history.iter().all(|h| h.ok()),
        Some(f) => earlier && f.step == n && c.history.last().is_some_and(|h| !h.ok()),
    }
}

/// The high-friction part: `rock-specimen` (src/benchmark/rock.rs, a Mohr-Coulomb specimen
/// between rough rigid plates, penalty contact with E_t = E_n) with mu = 1, 2, 10, 1e3 (and
/// 0 .. 0.5 for contrast), first
/// pressed by the scene's force P (force control), then under displacement control of the plate
/// pressed to that run's final top-corner settlement and lifted off again (the plate above the
/// specimen), so that contacts that stuck with a tangential force while pressing must open. A single contact point whose trial
/// opens while it slides ends Lemke on a secondary ray from mu = 2 on (the degenerate sweep: its
/// M is copositive but not copositive-plus); here the whole model is at stake. What must hold:
/// the run either solves every increment or stops at the first failed one with its status and
/// StepRecord::involved in the record, every earlier increment certified and the history kept.
/// Measured: from mu = 0.3 on the lift-off increment ends on a ray (the contacts that open still
/// carry the stuck tangential force of the press); whether the model has a solution there is not
/// proven (the single-point sweep shows that Lemke can end on a ray although one exists).
pub fn friction_sweep(quick: bool) -> Result<Sweep, String> {
    let cs = friction_cases(quick)?;
    let mut table = Table::new(
        "high_friction",
        &[
            &["mu"][..],
            &RUN_COLUMNS,
            &[
                "involved_points",
                "sliding_contacts_last_solved",
                "open_contacts_last_solved",
                "max_pivots",
            ][..],
        ]
        .concat(),
    );
    let mut pts = [Vec::new(), Vec::new()];
    let mut lines = Vec::new();
    for c in &cs {
        let f = c.failed.as_ref();
        let solved = c.history.iter().filter(|h| h.ok()).count();
        table.push(&[
            c.mu,
            c.psi,
            c.scheduled as f64,
            solved as f64,
            f.map_or(0.0, |r| r.step as f64),
            f.map_or(0.0, |r| super::status_code(r.status)),
            f.map_or(0.0, |r| r.pivots as f64),
            f.map_or(0.0, |r| r.in_lcp as f64),
            f.map_or(0.0, |r| r.involved.len() as f64),
            c.sliding as f64,
            c.open as f64,
            c.history.iter().map(|h| h.pivots).max().unwrap_or(0) as f64,
        ]);
        if c.mu > 0.0 {
            pts[usize::from(c.psi == 0.0)].push((c.mu, solved as f64));
        }
        lines.push(match f {
            Some(r) => format!(
                "mu = {}, psi = {}: increment {} of {} (plate load factor {}) ended as {:?} \
                 (certified {}) after {} pivots ({} covering restarts) with {} conditions in \
                 the LCP ({}); points involved: {}; {} increments kept in the history",
                c.mu,
                c.psi,
                r.step,
                c.scheduled,
                r.load_factor,
                r.status,
                r.certified,
                r.pivots,
                r.restarts,
                r.in_lcp,
                r.ray_meaning(),
                if r.involved.is_empty() {
                    "none listed".to_string()
                } else {
                    r.involved.join(", ")
                },
                c.history.len()
            ),
            None => format!(
                "mu = {}, psi = {}: all {} increments solved ({} contacts sliding, {} open at \
                 the end)",
                c.mu, c.psi, c.scheduled, c.sliding, c.open
            ),
        });
    }
    let figure = Figure {
        title: "Rock specimen, press and lift-off: increments solved against the friction".into(),
        x_label: "friction coefficient mu".into(),
        y_label: "increments solved".into(),
        log_x: true,
        log_y: false,
        series: vec![
            Series {
                label: "psi = 1 (associated)".into(),
                points: pts[0].clone(),
                style: SeriesStyle::LineMarkers,
            },
            Series {
                label: "psi = 0 (non-associated)".into(),
                points: pts[1].clone(),
                style: SeriesStyle::LineMarkers,
            },
        ],
    };
    let held = cs.iter().all(friction_holds);
    let finding = format!(
        "Load path: the plate under displacement control, pressed in the scene's five steps to \
         the settlement of the force-controlled press by P (presses certified: {}; a frictionless associated press \
         that ends on a ray is past its limit load, the plates no longer confine the specimen, \
         and the path then uses its last solved settlement), then back to 0.5 and 0 of it and lifted to -0.5 (the plate above the \
         specimen); contacts sliding / open counted at the last solved state (open: |P_n| below \
         1e-6 of the plate force; an open penalty contact keeps a round-off force of either \
         sign). {}. Must hold (complete, or a clean stop at the failed increment with its status \
         and involved points, every earlier increment certified, the history kept): {held}. \
         Where the run stops it is at the lift-off, the point named is the contact whose \
         stuck tangential force must vanish as it opens: the single-point trap of the \
         degenerate sweep (M copositive, not copositive-plus) at model level, where it bites \
         from mu = 0.3 on rather than 2. Whether a solution exists at those increments is not \
         proven here; the run reports the ray and stops, it does not return a state.",
        {
            let f: Vec<String> = cs
                .iter()
                .filter_map(|c| {
                    c.press_failed.as_ref().map(|r| {
                        format!(
                            "mu = {}, psi = {} stopped at its increment {} as {:?}, involved {}",
                            c.mu,
                            c.psi,
                            r.step,
                            r.status,
                            r.involved.join(", ")
                        )
                    })
                })
                .collect();
            if f.is_empty() {
                "all".to_string()
            } else {
                format!("all but {}", f.join("; "))
            }
        },
        lines.join("; ")
    );
    Ok(Sweep {
        name: "high_friction".into(),
        table,
        figure,
        finding,
        held,
    })
}
