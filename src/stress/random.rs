//! Sweep 9: random models (seeded SplitMix64, reproducible). Random rectangles (1-4 x 1-4 cells,
//! graded 1/5 .. 5, any pattern), random materials (E 1e3 .. 1e11, nu 0 .. 0.49, elastic or
//! Mohr-Coulomb with phi 0 / 10 / 30, psi 0 / 1, 3-24 planes, either polygon, with or without
//! hardening), a bottom that is supported or in penalty contact (mu 0, 0.3, 1) with the ground,
//! and a top loaded by a traction or a prescribed displacement through 3-5 increments with
//! unloading. What must hold for every increment: either it is not ok() (its status or its
//! certificate says why, and the run stops), or an independent check of the new state passes:
//! every condition of every point satisfied (a . s - k <= 1e-5 (|k| + |a| S), S the largest
//! stress of that kind of point, continuum or contact, with k rebuilt from the scene's material
//! and the point's accumulated multipliers, not the stored k) and the internal forces balance
//! the loads on the free dofs to 1e-6 of the largest force the model has carried. And the sweep
//! must not pass by failing: at least [`MIN_COMPLETED_SHARE`] of the cases built must reach
//! their last increment certified.

use super::{SplitMix, Sweep};
use crate::benchmark::Table;
use crate::lcp::LcpStatus;
use crate::material::{Material, MohrCoulomb, Polygon};
use crate::mesh::generate::{Axis, Pattern, Segment};
use crate::point::Origin;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::{ContactSpec, LoadSchedule, MeshSpec, Scene, Support, Traction};
use crate::stepping::{Analysis, SolverSettings};

/// Independent yield check tolerance (relative): what a certified increment promises
/// ([`crate::stepping::STATE_TOLERANCE`]), checked here with k rebuilt from the material and
/// the scale kept by the sweep. Measured worst of a certified increment: 9.3e-14 on seeds
/// 1-200, 1.4e-7 on seeds 1000-20999 (seed 19480, v at -2.5e-10 of its global scale).
pub const YIELD_TOL: f64 = crate::stepping::STATE_TOLERANCE;
/// Independent equilibrium tolerance (relative).
pub const BALANCE_TOL: f64 = 1e-6;
/// Least share of the built cases that must reach their last increment certified. Measured
/// (SolverSettings::default()): 9 of 15 (60 %) for the quick seeds 1-15, 153 of 199 built
/// (77 %) for seeds 1-200; the quick set may lose one completed case, not two.
pub const MIN_COMPLETED_SHARE: f64 = 0.5;

/// The yield right-hand sides k of a Mohr-Coulomb point, rebuilt from the material alone
/// (paper eq. 15 with the polygon of `MohrCoulomb::law`): k_a = 2 cos(phi) f (c + H sum_b dl_b)
/// for every plane a, f = cos(pi / planes) inscribed and 1 circumscribed, sum_b dl_b the point's
/// accumulated multipliers (its hardening matrix is 2 cos(phi) f H times all ones).
pub fn rebuilt_k(m: &MohrCoulomb, accumulated: &[f64]) -> Vec<f64> {
    let f = match m.polygon {
        Polygon::Inscribed => (std::f64::consts::PI / m.planes as f64).cos(),
        Polygon::Circumscribed => 1.0,
    };
    let c = 2.0 * m.friction_angle.to_radians().cos() * f;
    let sum: f64 = accumulated.iter().sum();
    vec![c * (m.cohesion + m.hardening * sum); m.planes]
}

/// A random scene.
pub fn random_scene(seed: u64) -> Scene {
    let mut r = SplitMix(seed);
    let h = r.range(0.3, 2.0);
    let axis = |r: &mut SplitMix, to: f64| Axis {
        from: 0.0,
        segments: vec![Segment {
            to,
            cells: r.int(1, 4),
            ratio: r.log_range(-0.7, 0.7),
        }],
    };
    let x = axis(&mut r, 1.0);
    let y = axis(&mut r, h);
    let pattern = [
        Pattern::Diagonal,
        Pattern::Crossed,
        Pattern::Quadratic,
        Pattern::QuadraticStraight,
    ][r.int(0, 3)];
    let e = r.log_range(3.0, 11.0);
    let nu = r.range(0.0, 0.49);
    let plastic = (r.unit() < 0.8).then(|| MohrCoulomb {
        cohesion: e * r.log_range(-4.0, -2.0),
        friction_angle: [0.0, 10.0, 30.0][r.int(0, 2)],
        dilatancy_factor: [0.0, 1.0][r.int(0, 1)],
        planes: r.int(3, 24),
        polygon: if r.unit() < 0.5 {
            Polygon::Inscribed
        } else {
            Polygon::Circumscribed
        },
        hardening: if r.unit() < 0.3 {
            e * r.log_range(-3.0, -1.0)
        } else {
            0.0
        },
    });
    let c = plastic.map_or(e * 1e-3, |p| p.cohesion);
    let mut support = vec![Support {
        set: "left".into(),
        x: Some(0.0),
        y: None,
    }];
    let mut contact = Vec::new();
    if r.unit() < 0.5 {
        support.push(Support {
            set: "bottom".into(),
            x: (r.unit() < 0.5).then_some(0.0),
            y: Some(0.0),
        });
    } else {
        let mu = [0.0, 0.3, 1.0][r.int(0, 2)];
        contact.push(ContactSpec {
            set: "bottom".into(),
            against: "ground".into(),
            point: [0.0, 0.0],
            normal: [0.0, 1.0],
            normal_stiffness: e * r.log_range(-1.0, 3.0),
            tangential_stiffness: None,
            friction: mu,
            max_clearance: None,
            exact: false,
        });
    }
    let mut traction = Vec::new();
    if r.unit() < 0.5 {
        let top_x = (r.unit() < 0.5).then(|| r.range(-1.0, 1.0) * h * c / e);
        if top_x.is_some() {
            // The top-left node is in both sets, and a dof takes one prescribed value (the
            // scene check refuses x = 0 and x = top_x on it): the prescribed top, x and y,
            // restrains the rigid-body modes without the left roller.
            support.retain(|s| s.set != "left");
        }
        support.push(Support {
            set: "top".into(),
            x: top_x,
            y: Some(-h * c / e * r.range(0.5, 5.0)),
        });
    } else {
        traction.push(Traction {
            set: "top".into(),
            value: Some([c * r.range(-1.0, 1.0), -c * r.range(0.3, 3.0)]),
            pressure: None,
        });
    }
    let n = r.int(3, 5);
    let mut factors = Vec::new();
    let mut f = 0.0;
    for _ in 0..n {
        f += r.range(0.2, 1.0);
        factors.push(f);
    }
    if r.unit() < 0.3 {
        factors.push(f * r.range(0.0, 0.8));
    }
    Scene {
        id: format!("random-{seed}"),
        title: "random model".into(),
        mesh: MeshSpec::Rectangle { x, y, pattern },
        material: vec![Material {
            young: e,
            poisson: nu,
            plastic,
        }],
        support,
        traction,
        nodal_force: Vec::new(),
        rigid_body: Vec::new(),
        contact,
        load: LoadSchedule { factors },
        benchmark: None,
    }
}

/// One increment's independent check.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Case seed.
    pub seed: u64,
    /// Increment.
    pub step: usize,
    /// Status.
    pub status: LcpStatus,
    /// ok().
    pub ok: bool,
    /// Pivots.
    pub pivots: usize,
    /// Conditions in the LCP.
    pub in_lcp: usize,
    /// Recorded feasibility.
    pub feasibility: f64,
    /// Worst relative condition violation of the new state (independent).
    pub yield_violation: f64,
    /// Force imbalance on the free dofs (independent).
    pub imbalance: f64,
    /// The property held for this increment.
    pub pass: bool,
    /// Continuum points with accumulated multipliers (plastic flow so far; 0 when not ok).
    pub yielded: usize,
    /// Increments in the case's schedule (`step == increments` and `ok`: the case completed).
    pub increments: usize,
}

/// Cases (distinct seeds) in `all` and those that reached their last increment certified.
pub fn completed(all: &[Checked]) -> (usize, usize) {
    let mut seeds: Vec<u64> = all.iter().map(|c| c.seed).collect();
    seeds.dedup();
    let done = all
        .iter()
        .filter(|c| c.ok && c.step == c.increments)
        .count();
    (seeds.len(), done)
}

/// Runs one random case; a scene that cannot be built (e.g. a singular K) returns Err.
pub fn run_case(seed: u64) -> Result<Vec<Checked>, String> {
    let sc = random_scene(seed);
    let path = std::path::Path::new("random.toml");
    let (_, model) = sc.build(path).map_err(|e| e.to_string())?;
    let free: Vec<bool> = {
        let mut f = vec![true; model.ndof];
        for &(d, _) in &model.prescribed {
            f[d] = false;
        }
        f
    };
    let mut an = Analysis::new(model).map_err(|e| e.to_string())?;
    let st = SolverSettings::default();
    let mut out = Vec::new();
    // Scales: the largest force the model has carried so far, and per kind of point (continuum,
    // contact) the largest stress: a rounding-level tension of 1e-12 N in an open contact is no
    // violation when the contacts carry 1e4 N.
    let mut force_scale = f64::MIN_POSITIVE;
    let mut stress_scale = [f64::MIN_POSITIVE; 2];
    let kind = |p: &crate::point::Point| usize::from(matches!(p.origin, Origin::Contact { .. }));
    let plastic = sc.material[0].plastic;
    // k from the material (continuum) or 0 (a contact's conditions have k = 0: no separation
    // before opening, no friction before slip), not the stored k the solver updated.
    let k_of = |p: &crate::point::Point, acc: &[f64], p_len: usize| -> Vec<f64> {
        match (p.origin, plastic.as_ref()) {
            (Origin::Contact { .. }, _) => vec![0.0; p_len],
            (_, Some(m)) => rebuilt_k(m, acc),
            (_, None) => panic!("a continuum point with a law in an elastic random model"),
        }
    };
    for &f in &sc.load.factors {
        let rec = an.step(f, &st);
        let (mut yv, mut imb, mut yielded) = (0.0f64, 0.0f64, 0);
        if rec.ok() {
            for p in &an.model.points {
                let k = kind(p);
                stress_scale[k] = stress_scale[k].max(p.stress.amax());
            }
            for p in &an.model.points {
                if let Some(l) = p.law.as_ref() {
                    let k = k_of(p, l.accumulated.as_slice(), l.a.nrows());
                    if kind(p) == 0 && l.accumulated.sum() > 0.0 {
                        yielded += 1;
                    }
                    assert_eq!(k.len(), l.a.nrows(), "{}: planes of the law", sc.id);
                    let snorm = p.stress.amax().max(stress_scale[kind(p)]);
                    let v = &l.a * &p.stress;
                    for i in 0..v.len() {
                        let a: f64 = l.a.row(i).iter().map(|x| x.abs()).sum();
                        let scale = k[i].abs() + a * snorm;
                        yv = yv.max((v[i] - k[i]) / scale);
                    }
                }
            }
            let reac = an.reactions();
            force_scale = reac
                .iter()
                .chain(
                    an.model
                        .load
                        .iter()
                        .map(|l| l * f)
                        .collect::<Vec<_>>()
                        .iter(),
                )
                .fold(force_scale, |a, v| a.max(v.abs()));
            imb = reac
                .iter()
                .zip(&free)
                .filter(|(_, &fr)| fr)
                .fold(0.0f64, |a, (r, _)| a.max(r.abs()))
                / force_scale;
        }
        let ok = rec.ok();
        out.push(Checked {
            seed,
            step: rec.step,
            status: rec.status,
            ok,
            pivots: rec.pivots,
            in_lcp: rec.in_lcp,
            feasibility: rec.feasibility,
            yield_violation: yv,
            imbalance: imb,
            pass: !ok || (yv <= YIELD_TOL && imb <= BALANCE_TOL),
            yielded,
            increments: sc.load.factors.len(),
        });
        if !ok {
            break;
        }
    }
    Ok(out)
}

/// Runs `n` cases from seed `first`; returns the increments and the cases that could not be
/// built (with the reason).
pub fn run_cases(first: u64, n: usize) -> (Vec<Checked>, Vec<(u64, String)>) {
    let mut all = Vec::new();
    let mut bad = Vec::new();
    for s in first..first + n as u64 {
        match run_case(s) {
            Ok(v) => all.extend(v),
            Err(e) => bad.push((s, e)),
        }
    }
    (all, bad)
}

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let n = if quick { 15 } else { 200 };
    let (all, bad) = run_cases(1, n);
    let mut table = Table::new(
        "random",
        &[
            "seed",
            "step",
            "status",
            "ok",
            "pivots",
            "in_lcp",
            "feasibility",
            "independent_yield_violation",
            "independent_imbalance",
            "pass",
        ],
    );
    for c in &all {
        table.push(&[
            c.seed as f64,
            c.step as f64,
            super::status_code(c.status),
            f64::from(u8::from(c.ok)),
            c.pivots as f64,
            c.in_lcp as f64,
            c.feasibility,
            c.yield_violation,
            c.imbalance,
            f64::from(u8::from(c.pass)),
        ]);
    }
    let okp: Vec<&Checked> = all.iter().filter(|c| c.ok).collect();
    let figure = Figure {
        title: format!("{n} random models: independent checks of every certified increment"),
        x_label: "case seed".into(),
        y_label: "relative violation (0 plotted as 1e-17)".into(),
        log_x: false,
        log_y: true,
        series: vec![
            Series {
                label: "force imbalance on free dofs".into(),
                points: okp
                    .iter()
                    .map(|c| (c.seed as f64, c.imbalance.max(1e-17)))
                    .collect(),
                style: SeriesStyle::Markers,
            },
            Series {
                label: "worst condition value a.s - k (relative, > 0 violated)".into(),
                points: okp
                    .iter()
                    .map(|c| (c.seed as f64, c.yield_violation.max(1e-17)))
                    .collect(),
                style: SeriesStyle::Markers,
            },
        ],
    };
    let count = |s: LcpStatus| all.iter().filter(|c| c.status == s).count();
    let not_cert = all
        .iter()
        .filter(|c| c.status == LcpStatus::Solved && !c.ok)
        .count();
    let failing: Vec<String> = all
        .iter()
        .filter(|c| !c.pass)
        .map(|c| {
            format!(
                "seed {} step {} (yield {:.1e}, imbalance {:.1e})",
                c.seed, c.step, c.yield_violation, c.imbalance
            )
        })
        .collect();
    let (cases, done) = completed(&all);
    let share = done as f64 / cases.max(1) as f64;
    let held = failing.is_empty() && share >= MIN_COMPLETED_SHARE;
    let finding = format!(
        "{n} cases, {} increments: {} solved and certified, {} solved but not certified (flagged), \
         {} rays, {} pivot limits, {} breakdowns; {} cases could not be built{}; {done} of {cases} \
         cases reached their last increment ({:.0} %, at least {:.0} % required). Worst independent \
         check of a certified increment: condition value {:.1e} (tolerance {YIELD_TOL:.0e}), force \
         imbalance {:.1e} (tolerance {BALANCE_TOL:.0e}); max {} pivots in one increment. Must hold \
         (every ok() increment passes the independent check, enough cases complete): {}.",
        all.len(),
        okp.len(),
        not_cert,
        count(LcpStatus::RayTermination),
        count(LcpStatus::PivotLimit),
        count(LcpStatus::NumericalBreakdown),
        bad.len(),
        if bad.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                bad.iter()
                    .map(|(s, e)| format!("seed {s}: {e}"))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        },
        100.0 * share,
        100.0 * MIN_COMPLETED_SHARE,
        okp.iter().map(|c| c.yield_violation).fold(f64::MIN, f64::max),
        okp.iter().map(|c| c.imbalance).fold(0.0, f64::max),
        all.iter().map(|c| c.pivots).max().unwrap_or(0),
        if held {
            "held".to_string()
        } else if failing.is_empty() {
            format!("FAILED: only {done} of {cases} cases completed")
        } else {
            format!("FAILED for {}", failing.join("; "))
        }
    );
    Ok(Sweep {
        name: "random".into(),
        table,
        figure,
        finding,
        held,
    })
}
