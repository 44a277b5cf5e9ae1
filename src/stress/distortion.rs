//! Sweep 3: mesh distortion. (a) The Lame cylinder with its radial cells graded (first / last
//! cell = 1 ... 50: radially thin cells at the outer surface, long ones at the bore), (b) with
//! the radial cells refined at a fixed 4 angular cells (elements up to ~100 : 1), both T6 and
//! crossed T3; error against Lame's exact displacement. (c) The patch test (`patch-block`) with both axes graded
//! in opposite senses (ratio up to 1000): any mesh must carry the uniform stress exactly, so its
//! deviation measures only rounding and conditioning. (d) The Hill cylinder (plastic, to
//! collapse) with its radial cells graded up to 50 and (e) with its elements skewed by a map that
//! keeps r and the boundaries ([`hill_skew`]). What must hold: every solve certifies, the patch
//! test stays exact to 1e-8, and the Hill cylinder keeps its plastic radius (to the cells around
//! Hill's front) and collapse pressure within the benchmark's tolerances on every distorted mesh;
//! its u_b is measured against the benchmark's 1 %, not asserted.

use super::Sweep;
use crate::benchmark::lame::{l2_error, Lame};
use crate::benchmark::Table;
use crate::mesh::generate::{Axis, Pattern, Segment};
use crate::mesh::Mesh;
use crate::report::figure::{Figure, Series, SeriesStyle};
use crate::scene::{MeshSpec, Scene};

/// Patch-test accuracy that must hold on any mesh.
pub const PATCH_TOL: f64 = 1e-8;

/// Largest element aspect ratio L_max^2 / (2 A) (longest edge over the altitude onto it) of
/// the corner triangles.
pub fn max_aspect(mesh: &Mesh) -> f64 {
    mesh.elements
        .iter()
        .map(|e| {
            let x: Vec<[f64; 2]> = e.nodes[..3].iter().map(|&n| mesh.nodes[n]).collect();
            let l2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
            let lmax = l2(x[0], x[1]).max(l2(x[1], x[2])).max(l2(x[2], x[0]));
            let area = ((x[1][0] - x[0][0]) * (x[2][1] - x[0][1])
                - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]))
                .abs()
                / 2.0;
            lmax / (2.0 * area)
        })
        .fold(0.0, f64::max)
}

fn graded(from: f64, to: f64, cells: usize, ratio: f64) -> Axis {
    Axis {
        from,
        segments: vec![Segment { to, cells, ratio }],
    }
}

/// Lame on a given radial axis and angular cell count: (aspect, L2 error, certified, equilibrium).
pub fn lame_case(
    base: &Scene,
    radial: Axis,
    angular: usize,
    pattern: Pattern,
) -> Result<(f64, f64, bool, f64), String> {
    let mut sc = base.clone();
    sc.mesh = MeshSpec::Annulus {
        radius: radial,
        angle: Axis::uniform(0.0, 90.0, angular),
        pattern,
    };
    let path = super::reference_dir().join("lame-cylinder/scene.toml");
    let s = crate::run::solve(&sc, &path, &crate::stepping::SolverSettings::default())
        .map_err(|e| e.to_string())?;
    let mat = sc.material[0];
    let exact = Lame {
        a: 0.1,
        b: 0.2,
        p: sc.traction[0].pressure.unwrap_or(0.0),
        e: mat.young,
        nu: mat.poisson,
    };
    let ok = s.failure.is_none() && s.analysis.history.iter().all(|r| r.ok());
    let eq = s
        .analysis
        .history
        .iter()
        .map(|r| r.equilibrium)
        .fold(0.0, f64::max);
    Ok((
        max_aspect(&s.mesh),
        l2_error(&s.mesh, &s.analysis.u, &|x| exact.u(x)),
        ok,
        eq,
    ))
}

/// The patch test on a mesh graded by `ratio` in x and 1 / ratio in y: (aspect, max stress
/// deviation / p, certified).
pub fn patch_case(base: &Scene, ratio: f64, pattern: Pattern) -> Result<(f64, f64, bool), String> {
    let mut sc = base.clone();
    sc.mesh = MeshSpec::Rectangle {
        x: graded(0.0, 1.0, 5, ratio),
        y: graded(0.0, 0.5, 4, 1.0 / ratio),
        pattern,
    };
    let path = super::reference_dir().join("patch-block/scene.toml");
    let s = crate::run::solve(&sc, &path, &crate::stepping::SolverSettings::default())
        .map_err(|e| e.to_string())?;
    let p = -sc.traction[0].value.map_or(0.0, |v| v[1]);
    let dev = crate::benchmark::patch::uniform_stress(&s.analysis, p).2;
    let ok = s.failure.is_none() && s.analysis.history.iter().all(|r| r.ok());
    Ok((max_aspect(&s.mesh), dev, ok))
}

/// Smallest interior angle (degrees) of the corner triangles: 45 for a square cell split in two,
/// less for elongated or skewed cells.
pub fn min_angle(mesh: &Mesh) -> f64 {
    mesh.elements
        .iter()
        .flat_map(|e| {
            let x: Vec<[f64; 2]> = e.nodes[..3].iter().map(|&n| mesh.nodes[n]).collect();
            (0..3).map(move |i| {
                let (p, q, r) = (x[i], x[(i + 1) % 3], x[(i + 2) % 3]);
                let (u, v) = ([q[0] - p[0], q[1] - p[1]], [r[0] - p[0], r[1] - p[1]]);
                (u[0] * v[1] - u[1] * v[0])
                    .abs()
                    .atan2(u[0] * v[0] + u[1] * v[1])
                    .to_degrees()
            })
        })
        .fold(180.0, f64::min)
}

/// The skew map of the Hill cylinder (bore a, outer radius b): every node turned about the axis
/// by `amplitude` sin(pi (r - a) / (b - a)) sin(2 theta). It keeps r, so Hill's solution and the
/// plastic front are unchanged, and it keeps the bore, the outer surface and both symmetry
/// lines, so the boundary conditions are too; only the elements skew.
pub fn hill_skew(a: f64, b: f64, amplitude_deg: f64) -> impl Fn([f64; 2]) -> [f64; 2] {
    move |x| {
        let (r, t) = (x[0].hypot(x[1]), x[1].atan2(x[0]));
        let t = t + amplitude_deg.to_radians()
            * (std::f64::consts::PI * (r - a) / (b - a)).sin()
            * (2.0 * t).sin();
        [r * t.cos(), r * t.sin()]
    }
}

/// One distorted Hill cylinder (T6, the scene's 64-gon) against Hill's solution.
#[derive(Debug, Clone, Copy)]
pub struct HillCase {
    /// Largest aspect ratio.
    pub aspect: f64,
    /// Smallest interior angle (degrees).
    pub min_angle: f64,
    /// |rho - rho_Hill| / a at p = 1.3 k.
    pub rho_error: f64,
    /// The radial size / a of the cell that holds Hill's front and of the one before it: the
    /// plastic front is seen only at Gauss points, so it is resolved to an element on either
    /// side.
    pub rho_tolerance: f64,
    /// u_b / u_b,Hill - 1 at p = 1.3 k.
    pub ub_error: f64,
    /// Last solved p / k of the push to collapse (steps of 0.004 k) / (2 ln 2) - 1.
    pub collapse_error: f64,
    /// Every increment up to 1.3 k certified (the push to collapse stops at its first
    /// unsolved step).
    pub certified: bool,
}

/// Collapse-pressure tolerance of the distorted Hill cylinders: the 0.5 % plus the push's
/// step 0.004 k over p_c = 2 ln 2 k.
pub const HILL_COLLAPSE_TOL: f64 = 0.005 + 0.004 / (2.0 * std::f64::consts::LN_2);

/// The hill-cylinder benchmark's u_b tolerance (the 1 %): measured against, not
/// asserted, on distorted meshes (the discretization error of u_b grows with the distortion).
pub const HILL_UB_TOL: f64 = 0.01;

impl HillCase {
    /// What must hold on every distorted mesh: certified, and the two limit-state measures (the
    /// plastic front to one element, the collapse pressure) within the benchmark's tolerances.
    pub fn holds(&self) -> bool {
        self.certified
            && self.rho_error <= self.rho_tolerance
            && self.collapse_error.abs() <= HILL_COLLAPSE_TOL
    }
}

/// The Hill cylinder with its radial cells graded by `ratio` (last / first; `None` keeps the
/// scene's axis) and skewed by `skew_deg` ([`hill_skew`]).
pub fn hill_case(base: &Scene, ratio: Option<f64>, skew_deg: f64) -> Result<HillCase, String> {
    let mut sc = base.clone();
    let MeshSpec::Annulus { radius, .. } = &mut sc.mesh else {
        return Err("hill-cylinder: the distortion study needs its annulus mesh".into());
    };
    let (a, b) = (radius.from, radius.segments.last().map_or(0.0, |s| s.to));
    if let Some(ratio) = ratio {
        let cells = radius.segments.iter().map(|s| s.cells).sum();
        *radius = graded(a, b, cells, ratio);
    }
    let grid = radius.values()?;
    let path = super::reference_dir().join("hill-cylinder/scene.toml");
    let map = hill_skew(a, b, skew_deg);
    let (mesh, _) = sc.build_mapped(&path, &map).map_err(|e| e.to_string())?;
    let q = super::units::hill_quantities_mapped(&sc, &path, &map);
    let mat = sc.material[0];
    let k = mat.plastic.map_or(f64::NAN, |p| p.cohesion);
    let rho = super::loadstep::hill_radius(a, b, super::loadstep::P_FINAL) * a;
    let ub_hill = 2.0 * k * (1.0 - mat.poisson.powi(2)) * rho * rho / (mat.young * b);
    // The front is seen only at Gauss points: the outermost yielded one can lie in the cell
    // before the one holding Hill's front, so the tolerance is those two cells.
    let k = grid.windows(2).position(|w| w[0] <= rho && rho <= w[1]);
    let cell = k.map_or(f64::NAN, |k| grid[k + 1] - grid[k.saturating_sub(1)]);
    let pc = 2.0 * (b / a).ln();
    let (certified, q) = match q {
        Ok(q) => (true, q),
        Err(_) => (false, vec![f64::NAN; 3]),
    };
    Ok(HillCase {
        aspect: max_aspect(&mesh),
        min_angle: min_angle(&mesh),
        rho_error: (q[0] - rho / a).abs(),
        rho_tolerance: cell / a,
        ub_error: q[1] * b / ub_hill - 1.0,
        collapse_error: q[2] / pc - 1.0,
        certified,
    })
}

/// The sweep.
pub fn sweep(quick: bool) -> Result<Sweep, String> {
    let (lame, _) = super::reference_scene("lame-cylinder")?;
    let (patch, _) = super::reference_scene("patch-block")?;
    let gradings: &[f64] = if quick {
        &[1.0, 50.0]
    } else {
        &[1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
    };
    let radial: &[usize] = if quick {
        &[4, 32]
    } else {
        &[4, 8, 16, 32, 64, 128]
    };
    let patch_ratios: &[f64] = if quick {
        &[1.0, 1000.0]
    } else {
        &[1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0]
    };
    let pats = [(Pattern::Quadratic, "T6"), (Pattern::Crossed, "T3 crossed")];
    let mut table = Table::new(
        "distortion",
        &[
            "study",
            "pattern",
            "parameter",
            "max_aspect",
            "error",
            "equilibrium",
            "certified",
        ],
    );
    let mut series = Vec::new();
    let mut all_ok = true;
    let mut notes = Vec::new();
    for (pc, (pat, label)) in pats.iter().enumerate() {
        let studies = [
            (
                gradings
                    .iter()
                    .map(|&g| (g, graded(0.1, 0.2, 8, 1.0 / g), 16))
                    .collect::<Vec<_>>(),
                "radial grading 1..50 (thin cells at the outer surface)",
            ),
            (
                radial
                    .iter()
                    .map(|&nr| (nr as f64, Axis::uniform(0.1, 0.2, nr), 4))
                    .collect(),
                "n_r x 4 cells (thin in r)",
            ),
        ];
        for (code, (cases, what)) in studies.into_iter().enumerate() {
            let mut pts = Vec::new();
            for (param, axis, angular) in cases.iter().cloned() {
                let (asp, e, ok, eq) = lame_case(&lame, axis, angular, *pat)?;
                all_ok &= ok;
                table.push(&[
                    code as f64,
                    pc as f64,
                    param,
                    asp,
                    e,
                    eq,
                    f64::from(u8::from(ok)),
                ]);
                pts.push((param, asp, e));
            }
            let (f, l) = (pts[0], pts[pts.len() - 1]);
            notes.push(format!(
                "Lame {label} {what}: parameter {} -> {}: aspect {:.1} -> {:.1}, L2 error \
                 {:.2e} -> {:.2e}",
                f.0, l.0, f.1, l.1, f.2, l.2
            ));
            series.push(Series {
                label: format!("Lame, {what}, {label}"),
                points: pts.iter().map(|p| (p.1, p.2)).collect(),
                style: SeriesStyle::LineMarkers,
            });
        }
    }
    let mut patch_ok = true;
    for (pc, pat) in [Pattern::Diagonal, Pattern::Crossed, Pattern::Quadratic]
        .iter()
        .enumerate()
    {
        let mut pts = Vec::new();
        let mut worst = (0.0, 0.0f64);
        for &r in patch_ratios {
            let (asp, dev, ok) = patch_case(&patch, r, *pat)?;
            all_ok &= ok;
            patch_ok &= dev <= PATCH_TOL;
            table.push(&[2.0, pc as f64, r, asp, dev, 0.0, f64::from(u8::from(ok))]);
            pts.push((asp, dev.max(1e-17)));
            if asp > worst.0 {
                worst = (asp, dev);
            }
        }
        let name = ["T3 diagonal", "T3 crossed", "T6"][pc];
        notes.push(format!(
            "patch test {name}: deviation {:.1e} of p at aspect {:.0}",
            worst.1, worst.0
        ));
        series.push(Series {
            label: format!("patch test (exact for any mesh), {name}"),
            points: pts,
            style: SeriesStyle::Markers,
        });
    }
    let (hill, _) = super::reference_scene("hill-cylinder")?;
    let hill_gradings: &[f64] = if quick {
        &[50.0]
    } else {
        &[1.0, 5.0, 20.0, 50.0]
    };
    let skews: &[f64] = if quick {
        &[15.0]
    } else {
        &[0.0, 5.0, 10.0, 15.0]
    };
    let mut hill_ok = true;
    let mut ub_limits = Vec::new();
    for (study, params) in [(3.0, hill_gradings), (4.0, skews)] {
        let mut within = Vec::new();
        let mut pts = Vec::new();
        let mut per = Vec::new();
        for &v in params {
            let c = if study == 3.0 {
                hill_case(&hill, Some(v), 0.0)?
            } else {
                hill_case(&hill, None, v)?
            };
            hill_ok &= c.holds();
            all_ok &= c.certified;
            if c.ub_error.abs() <= HILL_UB_TOL {
                within.push(v);
            }
            table.push(&[
                study,
                0.0,
                v,
                c.aspect,
                c.ub_error.abs(),
                0.0,
                f64::from(u8::from(c.certified)),
            ]);
            pts.push((c.aspect, c.ub_error.abs().max(1e-17)));
            per.push(format!(
                "{v}: aspect {:.1}, min angle {:.1} deg, rho off by {:.4} a (allowed {:.4} a, two cells), \
                 u_b {:+.2} %, collapse {:+.2} %",
                c.aspect,
                c.min_angle,
                c.rho_error,
                c.rho_tolerance,
                100.0 * c.ub_error,
                100.0 * c.collapse_error
            ));
        }
        let what = if study == 3.0 {
            "Hill T6 8 x 6, radial grading last / first (thin at the bore)"
        } else {
            "Hill T6 8 x 6, skewed by the angle map (amplitude, deg)"
        };
        notes.push(format!("{what}: {}", per.join("; ")));
        ub_limits.push(format!(
            "{}: u_b within {} % of Hill's for {:?} of {:?}",
            ["radial grading", "skew amplitude"][usize::from(study == 4.0)],
            100.0 * HILL_UB_TOL,
            within,
            params
        ));
        series.push(Series {
            label: format!("{what}: |u_b / Hill - 1|"),
            points: pts,
            style: SeriesStyle::Dashed,
        });
    }
    let figure = Figure {
        title: "Mesh distortion: error against the largest element aspect ratio".into(),
        x_label: "max element aspect L_max^2 / (2 A)".into(),
        y_label: "relative L2 error (Lame) / stress deviation over p (patch)".into(),
        log_x: true,
        log_y: true,
        series,
    };
    let held = all_ok && patch_ok && hill_ok;
    let finding = format!(
        "{}. Must hold: every solve certified ({all_ok}), patch test exact to {PATCH_TOL:.0e} on \
         every mesh ({patch_ok}), and on every distorted Hill cylinder (plastic) the plastic \
         radius at 1.3 k within the radial cells around Hill's front and the collapse \
         pressure within {HILL_COLLAPSE_TOL:.4} of 2 ln 2 k (the issue's 0.5 % plus the push's \
         0.004 k step) ({hill_ok}). Where it stops being trustworthy: u_b, a displacement of the \
         elastic ring that depends on the plastic zone's extent squared, is measured against \
         the benchmark's 1 %, not asserted: {}; on this coarse 8 x 6 mesh, skewed elements \
         degrade it first, while the limit-state measures hold. Study codes: \
         0 = Lame graded (parameter = first/last cell ratio), 1 = Lame n_r x 4 cells \
         (parameter = n_r), 2 = patch test graded (parameter = ratio), 3 = Hill graded \
         (parameter = last/first radial cell), 4 = Hill skewed (parameter = amplitude in \
         degrees); error = |u_b / Hill - 1| for the Hill studies; equilibrium 0 = not \
         recorded (patch, Hill); pattern codes 0 = T6, 1 = T3 crossed for the Lame studies, 0 = T3 diagonal, \
         1 = T3 crossed, 2 = T6 for the patch. T6 copes with every distortion here (the error even falls as \
         the thin cells refine r). This sweep found a defect in the crossed pattern on an annulus, now fixed: the centre node \
         was the map of the cell's parameter midpoint, which lies beyond the outer chord once the \
         radial cell size drops below the arc's sagitta; the inverted triangle was silently \
         reversed and elements overlapped. The centre is now the corners' centroid and an \
         inverted element is rejected by Mesh::check.",
        notes.join("; "),
        ub_limits.join("; ")
    );
    Ok(Sweep {
        name: "distortion".into(),
        table,
        figure,
        finding,
        held,
    })
}
