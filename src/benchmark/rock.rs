//! `rock-specimen`: the paper's example 2, a square ("regular hexahedron") Mohr-Coulomb rock
//! specimen pressed between two rough rigid plates (phi = 40 deg, C = 0.2 Pa, E = 5e3 Pa,
//! nu = 0.25, P = 124 N/m in five increments). Quarter model: u_x = 0 on x = 0, u_y = 0 on y = 0,
//! 5 x 5 cells split into 50 T3 ("diagonal"), a rigid plate (x prescribed 0 by symmetry, loaded
//! by P/2 = 62 N/m downward) and six penalty contact elements on the top edge, element 1 on the
//! symmetry axis x = 0, element 6 at the free corner A = (L, L). Boundary AB is the free side
//! x = L from A (top) to B = (L, 0).
//!
//! The paper gives no dimensions: the scene chooses them (see its header and expected.toml).
//! The benchmark sweeps the friction coefficient mu and the dilatancy factor psi by cloning the
//! scene, one analysis per (mu, psi) case, in parallel.
//!
//! Quantities (names are contracts), for each case `<c>` = `mu<mu>_psi<psi>` (e.g. `mu0.1_psi0`):
//! - `normal_force_<c>_e1` .. `_e6`: the normal force P_n of contact element i (N/m, negative in
//!   compression, as in the paper's Table 2), element 1 at x = 0, element 6 at x = L;
//! - `total_normal_force_<c>`: their sum (equilibrium with the plate: -62 N/m);
//! - `sliding_elements_<c>`: elements that slide at the end (|P_t| = mu |P_n| within a relative
//!   [`crate::contact::SLIP_TOLERANCE`], or their slip multipliers grew in the last increment);
//! - `u_A_<c>`: horizontal displacement of A (m, positive outward);
//! - and across cases: `u_A_ratio_mu0.1_over_mu0.2_psi0` / `_psi1`, `elastic_stick_ratio_e1` .. `_e6`
//!   (|P_t / P_n| of the elastic, fully stuck specimen: the mu below which an element slides).

use super::{params, BenchmarkError, FigureOut, Outcome, Plot, Table};
use crate::contact::SLIP_TOLERANCE;
use crate::point::Origin;
use crate::report::figure::{Figure, MeshPlot, Series, SeriesStyle};
use crate::scene::Scene;
use crate::stepping::{Analysis, SolverSettings, StepRecord};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// Friction coefficients of the sweep.
    frictions: Vec<f64>,
    /// Dilatancy factors of the sweep.
    dilatancy: Vec<f64>,
    /// The paper's Table 2: rows [mu, psi, P_n e1 .. e6, total].
    paper_table: Vec<Vec<f64>>,
    /// Friction coefficients drawn in the Fig. 8 and Fig. 9 analogues.
    figure_frictions: Vec<f64>,
}

/// The result of one (mu, psi) case.
pub(crate) struct Case {
    mu: f64,
    psi: f64,
    /// (x, P_t, P_n, sliding) of each contact element, by increasing x.
    pub(crate) contacts: Vec<(f64, f64, f64, bool)>,
    /// Horizontal displacement of A.
    u_a: f64,
    /// (y, u_x, u_y) along AB by increasing y.
    pub(crate) ab: Vec<(f64, f64, f64)>,
    /// Sum of the accumulated plastic multipliers per element.
    plastic: Vec<f64>,
    /// Yielded integration points.
    plastic_points: usize,
    pub(crate) history: Vec<StepRecord>,
    /// The step that ended without a certified solution.
    pub(crate) failure: Option<StepRecord>,
}

impl Case {
    fn tag(&self) -> String {
        tag(self.mu, self.psi)
    }
}

fn tag(mu: f64, psi: f64) -> String {
    format!("mu{mu}_psi{psi}")
}

/// Runs one case; `plastic = false` replaces the material by its elastic part.
pub(crate) fn run_case(
    scene: &Scene,
    path: &Path,
    mu: f64,
    psi: f64,
    plastic: bool,
) -> Result<(crate::mesh::Mesh, Case), BenchmarkError> {
    let fail = |m: String| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: m,
    };
    let mut sc = scene.clone();
    for c in &mut sc.contact {
        c.friction = mu;
    }
    if let Some(p) = sc.material[0].plastic.as_mut() {
        p.dilatancy_factor = psi;
    }
    if !plastic {
        sc.material[0].plastic = None;
    }
    let (mesh, model) = sc.build(path).map_err(crate::run::RunError::from)?;
    let mut an = Analysis::new(model).map_err(|e| fail(e.to_string()))?;
    let settings = SolverSettings::default();
    let slips = |an: &Analysis| -> Vec<f64> {
        an.model
            .points
            .iter()
            .map(|p| match (&p.origin, &p.law) {
                (Origin::Contact { .. }, Some(l)) if l.accumulated.len() == 3 => {
                    l.accumulated[0] + l.accumulated[1]
                }
                _ => 0.0,
            })
            .collect()
    };
    let mut before = slips(&an);
    let mut failure = None;
    for &f in &sc.load.factors {
        before = slips(&an);
        let rec = an.step(f, &settings);
        if !rec.ok() {
            failure = Some(rec);
            break;
        }
    }
    let after = slips(&an);
    let mut contacts: Vec<(f64, f64, f64, bool)> = an
        .model
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p.origin, Origin::Contact { .. }))
        .map(|(i, p)| {
            let (pt, pn) = (p.stress[0], p.stress[1]);
            let grew =
                after[i] - before[i] > 1e-9 * mu * pn.abs() / p.d[(0, 0)].max(f64::MIN_POSITIVE);
            let at_limit =
                mu > 0.0 && pn < 0.0 && pt.abs() >= mu * pn.abs() * (1.0 - SLIP_TOLERANCE);
            (p.position[0], pt, pn, mu > 0.0 && (grew || at_limit))
        })
        .collect();
    contacts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let xmax = mesh.nodes.iter().map(|x| x[0]).fold(f64::MIN, f64::max);
    let ymax = mesh.nodes.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    let tol = 1e-9 * xmax.max(ymax);
    let mut ab: Vec<(f64, f64, f64)> = (0..mesh.nodes.len())
        .filter(|&n| (mesh.nodes[n][0] - xmax).abs() < tol)
        .map(|n| (mesh.nodes[n][1], an.u[2 * n], an.u[2 * n + 1]))
        .collect();
    ab.sort_by(|a, b| a.0.total_cmp(&b.0));
    let u_a = ab
        .last()
        .filter(|p| (p.0 - ymax).abs() < tol)
        .map(|p| p.1)
        .ok_or_else(|| fail("no node at the corner A".into()))?;
    let mut plastic_sum = vec![0.0; mesh.elements.len()];
    let mut plastic_points = 0;
    for p in &an.model.points {
        if let (Origin::Continuum { element, .. }, Some(l)) = (&p.origin, &p.law) {
            let s = l.accumulated.sum();
            plastic_sum[*element] += s;
            if s > 0.0 {
                plastic_points += 1;
            }
        }
    }
    let case = Case {
        mu,
        psi,
        contacts,
        u_a,
        ab,
        plastic: plastic_sum,
        plastic_points,
        history: an.history.clone(),
        failure,
    };
    Ok((mesh, case))
}

/// Runs the (mu, psi) sweep and compares with Table 2 and the paper's claims.
pub fn run(scene: &Scene, path: &Path) -> Result<Outcome, BenchmarkError> {
    let prm: Params = params(scene, path)?;
    let fail = |m: String| BenchmarkError::Failed {
        scene: scene.id.clone(),
        message: m,
    };
    let jobs: Vec<(f64, f64)> = prm
        .dilatancy
        .iter()
        .flat_map(|&psi| prm.frictions.iter().map(move |&mu| (mu, psi)))
        .collect();
    let results: Vec<Result<(crate::mesh::Mesh, Case), BenchmarkError>> = jobs
        .par_iter()
        .map(|&(mu, psi)| run_case(scene, path, mu, psi, true))
        .collect();
    let mut cases = Vec::new();
    let mut mesh = None;
    for r in results {
        let (m, c) = r?;
        mesh.get_or_insert(m);
        cases.push(c);
    }
    let mesh = mesh.ok_or_else(|| fail("empty sweep".into()))?;
    // The elastic, fully stuck specimen (mu large, no plasticity): |P_t / P_n| per element.
    let (_, stick) = run_case(scene, path, 100.0, 1.0, false)?;
    let width = mesh.nodes.iter().map(|x| x[0]).fold(f64::MIN, f64::max);
    let height = mesh.nodes.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    let force = -scene.rigid_body.first().map_or(f64::NAN, |b| b.force[1]);
    let c0 = scene
        .contact
        .first()
        .ok_or_else(|| fail("no contact".into()))?;
    let en = c0.normal_stiffness;
    let et = c0.tangential_stiffness.unwrap_or(en);
    let mat = scene.material[0];
    let mc = mat
        .plastic
        .ok_or_else(|| fail("needs a plastic material".into()))?;

    let mut out = Outcome::default();
    let ne = cases[0].contacts.len();
    out.notes.push(format!(
        "Assumed geometry (the paper gives none): the quarter of the square specimen is \
         L x L = {width} m x {height} m (half-width x half-height; the full specimen is {} m wide), \
         5 x 5 equal cells split along one diagonal into {} T3 (1 Gauss point each), {ne} contact \
         elements on the top edge against a rigid plate (its x prescribed 0 by symmetry, its y \
         loaded by P/2 = {force} N/m per unit factor, factors 0.2 .. 1.0 in five increments), \
         tributary lengths L/10 at the two end elements and L/5 inside. The mean plate pressure \
         is P/(2L) = {:.4} Pa against the plane-strain uniaxial strength 2c cos(phi)/(1 - sin(phi)) \
         = {:.4} Pa ({} inscribed planes: {:.4} Pa), so the specimen is loaded beyond its \
         unconfined strength and only the plate friction holds it (with a smaller L the last \
         increment at mu = 0.1 ends on a Lemke ray, which with friction suggests collapse but \
         does not prove it). Penalty contact: E_n = {en:.1e} Pa/m, \
         E_t = {et:.1e} Pa/m ({:.0} times E/h of an element, h = L/5). Element 1 lies on the \
         symmetry axis x = 0, element 6 at the free corner A = (L, L); boundary AB is the free \
         side x = L from A down to B = (L, 0).",
        2.0 * width,
        mesh.elements.len(),
        force / width,
        2.0 * mc.cohesion * mc.friction_angle.to_radians().cos()
            / (1.0 - mc.friction_angle.to_radians().sin()),
        mc.planes,
        {
            let (s, c) = mc.friction_angle.to_radians().sin_cos();
            let k = (std::f64::consts::PI / mc.planes as f64).cos();
            2.0 * mc.cohesion * c * k / (1.0 - s * k)
        },
        en / (mat.young / (width / 5.0)),
    ));
    out.notes.push(format!(
        "Quantity names: for each case <c> = mu<mu>_psi<psi> (e.g. mu0.1_psi0), \
         normal_force_<c>_e1 .. _e6 (P_n of contact element i in N/m, negative in compression \
         as in Table 2; e1 on the axis, e6 at the corner A), total_normal_force_<c> (their sum), \
         sliding_elements_<c> (count of elements with |P_t| = mu |P_n| within {SLIP_TOLERANCE:e} relative or \
         slip multipliers that grew in the last increment), u_A_<c> (horizontal displacement \
         of A in m, positive outward); u_A_ratio_mu0.1_over_mu0.2_psi<psi>, elastic_stick_ratio_e1 .. _e6 \
         (|P_t/P_n| of the elastic fully stuck specimen)."
    ));

    // Per-case quantities.
    let mut cases_t = Table::new(
        "cases",
        &[
            "mu",
            "psi",
            "solved",
            "failed_increment",
            "total_normal_force_N_per_m",
            "sliding_elements",
            "u_A_m",
            "plastic_points",
            "max_pivots",
        ],
    );
    let mut table2 = Table::new(
        "table2",
        &[
            "mu",
            "psi",
            "source_0_ours_1_paper",
            "Pn_e1_N_per_m",
            "Pn_e2_N_per_m",
            "Pn_e3_N_per_m",
            "Pn_e4_N_per_m",
            "Pn_e5_N_per_m",
            "Pn_e6_N_per_m",
            "total_N_per_m",
        ],
    );
    let mut totals = Vec::new();
    let mut sliding_summary = Vec::new();
    for c in &cases {
        let t = c.tag();
        let max_piv = c.history.iter().map(|r| r.pivots).max().unwrap_or(0) as f64;
        if let Some(f) = &c.failure {
            out.notes.push(format!(
                "Case mu = {}, psi = {}: increment {} (load factor {}) ended as {:?} (certified: \
                 {}) after {} pivots with {} conditions in the LCP. {} Its quantities are not \
                 reported, so its Table 2 checks fail by design (a missing value, not a loosened \
                 tolerance).",
                c.mu,
                c.psi,
                f.step,
                f.load_factor,
                f.status,
                f.certified,
                f.pivots,
                f.in_lcp,
                if c.psi < 1.0 {
                    "psi < 1 and mu > 0 make M nonsymmetric: the ray does not prove collapse."
                } else {
                    "Associated flow, but the friction makes M nonsymmetric: the ray does not \
                     prove collapse."
                }
            ));
            cases_t.push(&[
                c.mu,
                c.psi,
                0.0,
                f.step as f64,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                c.plastic_points as f64,
                max_piv,
            ]);
            continue;
        }
        let total: f64 = c.contacts.iter().map(|e| e.2).sum();
        let sliding = c.contacts.iter().filter(|e| e.3).count();
        for (i, e) in c.contacts.iter().enumerate() {
            out.quantity(&format!("normal_force_{t}_e{}", i + 1), e.2, "N/m");
        }
        out.quantity(&format!("total_normal_force_{t}"), total, "N/m");
        out.quantity(&format!("sliding_elements_{t}"), sliding as f64, "1");
        out.quantity(&format!("u_A_{t}"), c.u_a, "m");
        totals.push(total);
        let which: Vec<String> = c
            .contacts
            .iter()
            .enumerate()
            .filter(|(_, e)| e.3)
            .map(|(i, _)| (i + 1).to_string())
            .collect();
        sliding_summary.push(format!(
            "mu = {}, psi = {}: {} [{}]",
            c.mu,
            c.psi,
            sliding,
            which.join(", ")
        ));
        cases_t.push(&[
            c.mu,
            c.psi,
            1.0,
            0.0,
            total,
            sliding as f64,
            c.u_a,
            c.plastic_points as f64,
            max_piv,
        ]);
        let mut row = vec![c.mu, c.psi, 0.0];
        row.extend(c.contacts.iter().map(|e| e.2));
        row.push(total);
        if row.len() == table2.header.len() {
            table2.push(&row);
        }
        if let Some(p) = prm
            .paper_table
            .iter()
            .find(|r| r.len() == 9 && r[0] == c.mu && r[1] == c.psi)
        {
            let mut row = vec![c.mu, c.psi, 1.0];
            row.extend(&p[2..]);
            table2.push(&row);
        }
    }
    // Table 2 against the paper, per case: the largest |ours - paper| and where.
    let mut diffs = Vec::new();
    let mut worst: f64 = 0.0;
    for c in cases.iter().filter(|c| c.failure.is_none()) {
        if let Some(p) = prm
            .paper_table
            .iter()
            .find(|r| r.len() == 9 && r[0] == c.mu && r[1] == c.psi)
        {
            let d: Vec<f64> = c
                .contacts
                .iter()
                .zip(&p[2..8])
                .map(|(e, r)| e.2 - r)
                .collect();
            let (imax, dmax) = d.iter().enumerate().fold((0, 0.0f64), |a, (i, v)| {
                if v.abs() > a.1.abs() {
                    (i, *v)
                } else {
                    a
                }
            });
            let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
            worst = worst.max(dmax.abs());
            diffs.push(format!(
                "mu = {}, psi = {}: rms {rms:.2}, worst {dmax:+.2} at element {}",
                c.mu,
                c.psi,
                imax + 1
            ));
        }
    }
    out.notes.push(format!(
        "Table 2, ours - paper (N/m): {}. Largest deviation {worst:.2} N/m = {:.0} % of the \
         uniform interior share {:.1} N/m. The totals agree (equilibrium); the distribution \
         agrees in shape at mu = 0.1 and 0.2 (interior elements near 12 N/m, the end elements \
         near half) but our corner element 6 carries 1.0 - 1.7 N/m less than the paper's at \
         mu = 0.4 and 0.5 and element 1 at mu = 0.1 about 1.3 - 1.6 N/m more: the paper's \
         specimen concentrates more force at the rough plate's edge, the same deficit the \
         elastic stick ratios below show. The paper checks use abs = 1.86 N/m (15 % of the \
         interior share), a tolerance for the unknown geometry, not a confirmation of the \
         distribution.",
        diffs.join("; "),
        100.0 * worst / (force / 5.0),
        force / 5.0
    ));
    let spread = totals.iter().copied().fold(f64::MIN, f64::max)
        - totals.iter().copied().fold(f64::MAX, f64::min);
    let ua = |mu: f64, psi: f64| {
        cases
            .iter()
            .find(|c| c.mu == mu && c.psi == psi && c.failure.is_none())
            .map_or(f64::NAN, |c| c.u_a)
    };
    let mut ratios = Vec::new();
    for &psi in &prm.dilatancy {
        let r = ua(0.1, psi) / ua(0.2, psi);
        out.quantity(&format!("u_A_ratio_mu0.1_over_mu0.2_psi{psi}"), r, "1");
        ratios.push(format!("{r:.2} at psi = {psi}"));
    }
    out.notes.push(
        "The u_A ratio measures how close the mu = 0.1 specimen is to collapse, which the \
         unknown size sets: while the scene was designed (same mesh and penalties, L varied, \
         not re-run here) the ratio was 2.8 / 3.8 (psi = 0 / 1) at L = 62 m, 3.0 / 5.3 at \
         60 m, 6.1 / 7.3 at 59 m, and at L <= 58 m the last increment of mu = 0.1 ends on a \
         Lemke ray for both psi (with friction M is nonsymmetric, so the ray suggests the \
         discrete limit load but does not prove it). The paper's 25 / 36 needs a load even \
         closer to the mu = 0.1 limit; we keep L = 62 m (mean pressure 1 Pa) rather than tune \
         L to it. Not reproduced quantitatively; the trend (u_A falls steeply with mu, more \
         for psi = 1) is."
            .into(),
    );
    for (i, e) in stick.contacts.iter().enumerate() {
        out.quantity(
            &format!("elastic_stick_ratio_e{}", i + 1),
            (e.1 / e.2).abs(),
            "1",
        );
    }
    let stick_list: Vec<String> = stick
        .contacts
        .iter()
        .map(|e| format!("{:.3}", (e.1 / e.2).abs()))
        .collect();
    out.notes.push(format!(
        "Paper's claims. (1) The total force does not depend on mu: the totals of all solved \
         cases spread by {spread:.2e} N/m around -{force} N/m (equilibrium of the plate; the \
         paper's -61.9 .. -62.1 are its rounding). (2) Sliding elements (count [which]) at the \
         end of the load: {}. The paper: elements 3-6 for mu <= 0.4, 5-6 at mu = 0.5, one at \
         0.6, none beyond. (3) u_A(mu = 0.1) / u_A(mu = 0.2) = {} (paper: 25 at psi = 0, 36 at \
         psi = 1).",
        sliding_summary.join("; "),
        ratios.join(", ")
    ));
    out.notes.push(format!(
        "Why the sliding pattern differs: in the elastic, fully stuck specimen the ratio \
         |P_t/P_n| of elements 1..6 is [{}]; an element can only slide when mu is below its \
         ratio (plasticity at the corner raises it somewhat). These ratios are fixed by the \
         geometry (square quarter, nu = 0.25), the mesh and E_t / E_n, none of which the paper \
         gives; its pattern (sliding up to mu = 0.6) needs ratios above 0.6 at the corner, a \
         stiffer tangential restraint or a different aspect ratio than ours. The paper also says \
         the load level has no influence on sliding, which holds for the elastic part only.",
        stick_list.join(", ")
    ));

    // Figures. Table 2: P_n per element, ours (lines) and the paper (markers), per psi.
    for &psi in &prm.dilatancy {
        let mut series = Vec::new();
        for c in cases.iter().filter(|c| c.psi == psi && c.failure.is_none()) {
            let paper = prm
                .paper_table
                .iter()
                .find(|r| r.len() == 9 && r[0] == c.mu && r[1] == psi);
            if paper.is_none() {
                continue;
            }
            series.push(Series {
                label: format!("mu = {} epcontact", c.mu),
                points: c
                    .contacts
                    .iter()
                    .enumerate()
                    .map(|(i, e)| ((i + 1) as f64, e.2))
                    .collect(),
                style: SeriesStyle::LineMarkers,
            });
        }
        for p in prm
            .paper_table
            .iter()
            .filter(|r| r.len() == 9 && r[1] == psi)
        {
            series.push(Series {
                label: format!("mu = {} paper (Table 2)", p[0]),
                points: (0..6).map(|i| ((i + 1) as f64, p[2 + i])).collect(),
                style: SeriesStyle::Dashed,
            });
        }
        out.figures.push(FigureOut {
            name: format!("table2_psi{psi}"),
            caption: format!(
                "Table 2, psi = {psi}: normal force P_n of contact elements 1 (axis) .. 6 \
                 (corner A) for each mu, epcontact (solid, markers) against the paper (dashed). \
                 Interior elements carry P/(2*5) = 12.4 N/m under uniform pressure, the end \
                 elements half of it."
            ),
            plot: Plot::Chart(Figure {
                title: format!("Contact normal forces, psi = {psi} (Table 2)"),
                x_label: "contact element (1 = axis, 6 = corner A)".into(),
                y_label: "P_n [N/m] (compression < 0)".into(),
                log_x: false,
                log_y: false,
                series,
            }),
        });
    }
    // Fig. 8: displacements along AB.
    for (comp, name, label) in [
        (1usize, "fig8_horizontal", "u_x [m]"),
        (2, "fig8_vertical", "u_y [m]"),
    ] {
        let mut series = Vec::new();
        for c in cases
            .iter()
            .filter(|c| prm.figure_frictions.contains(&c.mu) && c.failure.is_none())
        {
            series.push(Series {
                label: format!("mu = {}, psi = {}", c.mu, c.psi),
                points: c
                    .ab
                    .iter()
                    .map(|p| (if comp == 1 { p.1 } else { p.2 }, p.0))
                    .collect(),
                style: if c.psi == 0.0 {
                    SeriesStyle::LineMarkers
                } else {
                    SeriesStyle::Dashed
                },
            });
        }
        out.figures.push(FigureOut {
            name: name.into(),
            caption: format!(
                "Fig. 8 analogue: {} displacement of the free side AB (x = L; A at the top) \
                 under P = 124 N/m, for each mu (solid: psi = 0, dashed: psi = 1).",
                if comp == 1 { "horizontal" } else { "vertical" }
            ),
            plot: Plot::Chart(Figure {
                title: format!(
                    "{} displacement along AB",
                    if comp == 1 { "Horizontal" } else { "Vertical" }
                ),
                x_label: label.into(),
                y_label: "y along AB [m] (B = 0, A = L)".into(),
                log_x: comp == 1,
                log_y: false,
                series,
            }),
        });
    }
    // Fig. 9: plastic zones.
    let tri: Vec<[usize; 3]> = mesh
        .elements
        .iter()
        .map(|e| [e.nodes[0], e.nodes[1], e.nodes[2]])
        .collect();
    for &psi in &prm.dilatancy {
        let panels: Vec<MeshPlot> = cases
            .iter()
            .filter(|c| c.psi == psi && prm.figure_frictions.contains(&c.mu))
            .map(|c| MeshPlot {
                title: format!(
                    "mu = {}, psi = {psi}{}",
                    c.mu,
                    if c.failure.is_some() {
                        " (no solution)"
                    } else {
                        ""
                    }
                ),
                nodes: mesh.nodes.clone(),
                triangles: tri.clone(),
                value: c.plastic.clone(),
                value_label: "sum of plastic multipliers".into(),
                x_label: "x [m]".into(),
                y_label: "y [m]".into(),
                log_scale: false,
            })
            .collect();
        out.figures.push(FigureOut {
            name: format!("fig9_plastic_zones_psi{psi}"),
            caption: format!(
                "Fig. 9 analogue, psi = {psi}: accumulated plastic multipliers per element at \
                 P = 124 N/m (grey: elastic). The plate is on the top edge, the free side on \
                 the right; the plastic zone must shrink as mu grows."
            ),
            plot: Plot::Mesh(panels),
        });
    }
    out.tables.push(table2);
    out.tables.push(cases_t);
    let mut ab_t = Table::new("boundary_ab", &["mu", "psi", "y_m", "u_x_m", "u_y_m"]);
    for c in cases.iter().filter(|c| c.failure.is_none()) {
        for p in &c.ab {
            ab_t.push(&[c.mu, c.psi, p.0, p.1, p.2]);
        }
    }
    out.tables.push(ab_t);
    let max_piv = cases
        .iter()
        .flat_map(|c| c.history.iter().map(|r| r.pivots))
        .max()
        .unwrap_or(0);
    out.notes.push(format!(
        "Lemke pivots per increment: at most {max_piv} over all cases ({} conditions per \
         increment before screening).",
        cases[0].history.first().map_or(0, |r| r.conditions)
    ));
    for c in &cases {
        out.run(format!("mu = {}, psi = {}", c.mu, c.psi), &c.history);
    }
    out.run("elastic, fully stuck", &stick.history);
    out.history = cases
        .iter()
        .find(|c| c.mu == 0.1 && c.psi == 0.0)
        .map_or_else(Vec::new, |c| c.history.clone());
    Ok(out)
}
