//! Patch tests: T3 reproduces every linear displacement field, T6 and T10 every quadratic one
//! (with the matching constant body force) on distorted meshes, to round-off.

use epcontact::element::{plane_strain_d, ElementKind};
use epcontact::material::Material;
use epcontact::mesh::generate::{rectangle, straighten, Axis, Pattern};
use epcontact::mesh::Mesh;
use epcontact::model::Model;
use epcontact::stepping::{Analysis, SolverSettings};
use rstest::rstest;

const E: f64 = 7.0e10;
const NU: f64 = 0.3;

/// A displacement field u = sum c_k m_k(x) with monomials up to degree 2 and its body force.
struct Field {
    /// Coefficients of (1, x, y, x^2, xy, y^2) for ux and uy.
    cx: [f64; 6],
    cy: [f64; 6],
}

impl Field {
    fn u(&self, p: [f64; 2]) -> [f64; 2] {
        let m = [1.0, p[0], p[1], p[0] * p[0], p[0] * p[1], p[1] * p[1]];
        let dot = |c: &[f64; 6]| c.iter().zip(m).map(|(a, b)| a * b).sum::<f64>();
        [dot(&self.cx), dot(&self.cy)]
    }

    /// Body force b = -div(D eps(u)), constant for a quadratic field.
    fn body_force(&self) -> [f64; 2] {
        let d = plane_strain_d(E, NU);
        // Second derivatives: u_xx = 2 c3, u_xy = c4, u_yy = 2 c5.
        let (ax, ay) = (&self.cx, &self.cy);
        // d eps / dx and d eps / dy (eps = (ux_x, uy_y, ux_y + uy_x))
        let deps_dx = [2.0 * ax[3], ay[4], ax[4] + 2.0 * ay[3]];
        let deps_dy = [ax[4], 2.0 * ay[5], 2.0 * ax[5] + ay[4]];
        let ds = |de: [f64; 3]| {
            let mut s = [0.0; 3];
            for i in 0..3 {
                for j in 0..3 {
                    s[i] += d[(i, j)] * de[j];
                }
            }
            s
        };
        let (sx, sy) = (ds(deps_dx), ds(deps_dy));
        [-(sx[0] + sy[2]), -(sx[2] + sy[1])]
    }
}

/// A graded rectangle with interior nodes moved pseudo-randomly (straight-sided for T6 and T10).
fn distorted(pattern: Pattern) -> Mesh {
    let ax = |n| Axis {
        from: 0.0,
        segments: vec![epcontact::mesh::generate::Segment {
            to: 2.0,
            cells: n,
            ratio: 3.0,
        }],
    };
    let mut m = rectangle(&ax(4), &ax(3), pattern).unwrap();
    let boundary: std::collections::BTreeSet<usize> = ["bottom", "right", "top", "left"]
        .iter()
        .flat_map(|s| m.node_sets[*s].clone())
        .collect();
    for (i, p) in m.nodes.iter_mut().enumerate() {
        if !boundary.contains(&i) {
            let k = i as f64;
            p[0] += 0.08 * (1.7 * k).sin();
            p[1] += 0.08 * (2.3 * k).cos();
        }
    }
    if matches!(pattern, Pattern::QuadraticStraight | Pattern::Cubic) {
        straighten(&mut m);
    }
    m.check().unwrap();
    m
}

fn solve_patch(mesh: &Mesh, field: &Field) -> f64 {
    let mat = Material {
        young: E,
        poisson: NU,
        plastic: None,
    };
    let mut model = Model::new(mesh, &[mat], 0).unwrap();
    let boundary: std::collections::BTreeSet<usize> = ["bottom", "right", "top", "left"]
        .iter()
        .flat_map(|s| mesh.node_sets[*s].clone())
        .collect();
    for &n in &boundary {
        let u = field.u(mesh.nodes[n]);
        model.prescribed.push((2 * n, u[0]));
        model.prescribed.push((2 * n + 1, u[1]));
    }
    let b = field.body_force();
    model.add_body_force(mesh, &|_| b);
    let mut a = Analysis::new(model).unwrap();
    a.run(&[1.0], &SolverSettings::default()).unwrap();
    let scale = mesh
        .nodes
        .iter()
        .map(|&p| field.u(p).iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .fold(0.0, f64::max);
    mesh.nodes
        .iter()
        .enumerate()
        .map(|(n, &p)| {
            let u = field.u(p);
            (a.u[2 * n] - u[0]).abs().max((a.u[2 * n + 1] - u[1]).abs())
        })
        .fold(0.0, f64::max)
        / scale
}

const LINEAR: Field = Field {
    cx: [1e-3, 2e-3, -1e-3, 0.0, 0.0, 0.0],
    cy: [-2e-3, 0.5e-3, 3e-3, 0.0, 0.0, 0.0],
};
const QUADRATIC: Field = Field {
    cx: [1e-3, 2e-3, -1e-3, 1e-3, -2e-3, 0.5e-3],
    cy: [-2e-3, 0.5e-3, 3e-3, -1e-3, 1.5e-3, 2e-3],
};

/// Tolerance: round-off of a sparse Cholesky solve, a few hundred eps times cond(K) ~ 1e3 here.
const TOL: f64 = 1e-11;

#[rstest]
#[case::t3_diagonal(Pattern::Diagonal)]
#[case::t3_crossed(Pattern::Crossed)]
#[case::t6(Pattern::QuadraticStraight)]
#[case::t10(Pattern::Cubic)]
fn linear_patch_is_exact(#[case] pattern: Pattern) {
    let err = solve_patch(&distorted(pattern), &LINEAR);
    eprintln!("linear patch {pattern:?}: max nodal error {err:.2e}");
    assert!(err < TOL, "{err}");
}

#[rstest]
#[case::t6(Pattern::QuadraticStraight)]
#[case::t10(Pattern::Cubic)]
fn quadratic_patch_is_exact(#[case] pattern: Pattern) {
    let err = solve_patch(&distorted(pattern), &QUADRATIC);
    eprintln!("quadratic patch {pattern:?}: max nodal error {err:.2e}");
    assert!(err < TOL, "{err}");
}

/// The quadratic field is NOT reproduced by T3: the patch test can fail.
#[test]
fn quadratic_patch_fails_for_t3() {
    let err = solve_patch(&distorted(Pattern::Diagonal), &QUADRATIC);
    assert!(err > 1e-4, "{err}");
}

/// int over the reference triangle of x^a y^b = a! b! / (a + b + 2)!, by hand for degree <= 3:
/// 1 -> 1/2; x, y -> 1/6; x^2, y^2 -> 2/24 = 1/12; xy -> 1/24; x^3, y^3 -> 6/120 = 1/20;
/// x^2 y, x y^2 -> 2/120 = 1/60.
const MONOMIALS: [(i32, i32, f64); 10] = [
    (0, 0, 1.0 / 2.0),
    (1, 0, 1.0 / 6.0),
    (0, 1, 1.0 / 6.0),
    (2, 0, 1.0 / 12.0),
    (1, 1, 1.0 / 24.0),
    (0, 2, 1.0 / 12.0),
    (3, 0, 1.0 / 20.0),
    (2, 1, 1.0 / 60.0),
    (1, 2, 1.0 / 60.0),
    (0, 3, 1.0 / 20.0),
];

/// The rule's sum of w x^a y^b.
fn quadrature(kind: ElementKind, a: i32, b: i32) -> f64 {
    kind.gauss_rule()
        .iter()
        .map(|&(x, y, w)| w * x.powi(a) * y.powi(b))
        .sum()
}

/// The T3 rule (the centroid) is exact to degree 1 and the T6 rule (3 points) to degree 2, on
/// every monomial x^a y^b of that degree, and neither is exact one degree higher (the degrees
/// the element code relies on, B^T D B constant for T3 and quadratic for straight T6).
/// Tolerance: the points and weights (1/3, 1/2; 1/6, 2/3) are rounded to f64 with relative
/// error eps/2 each, a + b + 1 of them enter a term and a + b + 1 more products round it, and
/// the n positive terms are summed with n - 1 roundings, so the relative error of the sum is at
/// most (2 (a + b) + 1 + n) eps/2; allowed: (2 (a + b) + 1 + n) eps times the integral. The
/// misses one degree up are at least 1e-2 of the integral (centroid on x^2: 1/18 against
/// 1/12; 3 points on x^3: 11/216 against 1/20).
#[test]
fn t3_and_t6_rules_are_exact_to_their_degree() {
    for (kind, degree) in [(ElementKind::T3, 1), (ElementKind::T6, 2)] {
        let n = kind.gauss_rule().len() as f64;
        for &(a, b, exact) in &MONOMIALS {
            let q = quadrature(kind, a, b);
            let err = (q - exact).abs();
            if a + b <= degree {
                let tol = (2.0 * f64::from(a + b) + 1.0 + n) * f64::EPSILON * exact;
                assert!(
                    err <= tol,
                    "{kind:?} on x^{a} y^{b}: {q} vs {exact}, error {err:e} > {tol:e}"
                );
            } else if a + b == degree + 1 && (a == 0 || b == 0) {
                assert!(
                    err >= 1e-2 * exact,
                    "{kind:?} on x^{a} y^{b}: exact beyond its degree?"
                );
            }
        }
    }
    // Hand values of the misses.
    assert!((quadrature(ElementKind::T3, 2, 0) - 1.0 / 18.0).abs() <= 8.0 * f64::EPSILON);
    assert!((quadrature(ElementKind::T6, 3, 0) - 11.0 / 216.0).abs() <= 8.0 * f64::EPSILON);
    assert_eq!(ElementKind::T6.gauss_rule().len(), 3);
}
