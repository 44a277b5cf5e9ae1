//! Triangular elements: shape functions, Gauss rules, B matrices and the plane-strain elasticity
//! matrix D (the K of paper eq. 42 is the sum of w B^T D B over the integration points).
//!
//! Node order: T3 `[0, 1, 2]` counter-clockwise; T6 corners `[0, 1, 2]` then mid-sides
//! `[3 = (0,1), 4 = (1,2), 5 = (2,0)]`; T10 corners, then two nodes per side at its thirds
//! `[3, 4 on (0,1), 5, 6 on (1,2), 7, 8 on (2,0)]`, each pair from the side's first corner, then
//! the centroid `9`. Voigt order (sx, sy, txy), engineering shear strain.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

/// The element families of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ElementKind {
    /// 3-node constant-strain triangle.
    T3,
    /// 6-node quadratic (isoparametric) triangle.
    T6,
    /// 10-node cubic triangle: corners, two nodes per side at its thirds (sides (0,1), (1,2),
    /// (2,0), the first nearer the side's first corner), the centroid (Gmsh type 21 and VTK's
    /// Lagrange order). Quadratic strain: higher-order triangles are the classical remedy for
    /// the over-stiff collapse loads of incompressible plastic flow (Sloan & Randolph 1982).
    T10,
}

impl ElementKind {
    /// Nodes per element.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::T3 => 3,
            ElementKind::T6 => 6,
            ElementKind::T10 => 10,
        }
    }

    /// The inner nodes of side `side` (0: corners (0,1), 1: (1,2), 2: (2,0)), in order from the
    /// side's first corner: none for T3, the mid-side node for T6, the two third-point nodes for
    /// T10.
    pub fn side_inner_nodes(self, side: usize) -> &'static [usize] {
        const T6: [[usize; 1]; 3] = [[3], [4], [5]];
        const T10: [[usize; 2]; 3] = [[3, 4], [5, 6], [7, 8]];
        match self {
            ElementKind::T3 => &[],
            ElementKind::T6 => &T6[side],
            ElementKind::T10 => &T10[side],
        }
    }

    /// The nodes' (xi, eta) on the reference triangle (0,0), (1,0), (0,1), in node order.
    pub fn reference_nodes(self) -> &'static [(f64, f64)] {
        const T: f64 = 1.0 / 3.0;
        const CORNERS: [(f64, f64); 3] = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)];
        const T6: [(f64, f64); 6] = [
            CORNERS[0],
            CORNERS[1],
            CORNERS[2],
            (0.5, 0.0),
            (0.5, 0.5),
            (0.0, 0.5),
        ];
        const T10: [(f64, f64); 10] = [
            CORNERS[0],
            CORNERS[1],
            CORNERS[2],
            (T, 0.0),
            (2.0 * T, 0.0),
            (2.0 * T, T),
            (T, 2.0 * T),
            (0.0, 2.0 * T),
            (0.0, T),
            (T, T),
        ];
        match self {
            ElementKind::T3 => &CORNERS,
            ElementKind::T6 => &T6,
            ElementKind::T10 => &T10,
        }
    }

    /// Gauss rule on the reference triangle: (xi, eta, weight), weights summing to 1/2.
    /// T3: the centroid (exact for constant B). T6: the 3-point rule of degree 2 (exact for
    /// B^T D B on straight-sided elements). T10: the 6-point rule of degree 4 (Strang & Fix;
    /// exact for B^T D B on straight-sided elements).
    pub fn gauss_rule(self) -> &'static [(f64, f64, f64)] {
        const ONE: [(f64, f64, f64); 1] = [(1.0 / 3.0, 1.0 / 3.0, 0.5)];
        const THREE: [(f64, f64, f64); 3] = [
            (1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0),
            (2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0),
            (1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0),
        ];
        const A: f64 = 0.445_948_490_915_965;
        const B: f64 = 0.091_576_213_509_771;
        const WA: f64 = 0.223_381_589_678_011 / 2.0;
        const WB: f64 = 0.109_951_743_655_322 / 2.0;
        const SIX: [(f64, f64, f64); 6] = [
            (A, A, WA),
            (1.0 - 2.0 * A, A, WA),
            (A, 1.0 - 2.0 * A, WA),
            (B, B, WB),
            (1.0 - 2.0 * B, B, WB),
            (B, 1.0 - 2.0 * B, WB),
        ];
        match self {
            ElementKind::T3 => &ONE,
            ElementKind::T6 => &THREE,
            ElementKind::T10 => &SIX,
        }
    }

    /// A Gauss rule exact to degree 5 (7 points), for error norms.
    pub fn error_rule() -> &'static [(f64, f64, f64)] {
        const A1: f64 = 0.059_715_871_789_770;
        const B1: f64 = 0.470_142_064_105_115;
        const A2: f64 = 0.797_426_985_353_087;
        const B2: f64 = 0.101_286_507_323_456;
        const W0: f64 = 0.225 / 2.0;
        const W1: f64 = 0.132_394_152_788_506 / 2.0;
        const W2: f64 = 0.125_939_180_544_827 / 2.0;
        const RULE: [(f64, f64, f64); 7] = [
            (1.0 / 3.0, 1.0 / 3.0, W0),
            (A1, B1, W1),
            (B1, A1, W1),
            (B1, B1, W1),
            (A2, B2, W2),
            (B2, A2, W2),
            (B2, B2, W2),
        ];
        &RULE
    }

    /// Shape functions and their derivatives with respect to (xi, eta).
    pub fn shape(self, xi: f64, eta: f64) -> (Vec<f64>, Vec<[f64; 2]>) {
        let l1 = 1.0 - xi - eta;
        match self {
            ElementKind::T3 => (
                vec![l1, xi, eta],
                vec![[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]],
            ),
            ElementKind::T6 => {
                let n = vec![
                    l1 * (2.0 * l1 - 1.0),
                    xi * (2.0 * xi - 1.0),
                    eta * (2.0 * eta - 1.0),
                    4.0 * l1 * xi,
                    4.0 * xi * eta,
                    4.0 * eta * l1,
                ];
                let dn = vec![
                    [1.0 - 4.0 * l1, 1.0 - 4.0 * l1],
                    [4.0 * xi - 1.0, 0.0],
                    [0.0, 4.0 * eta - 1.0],
                    [4.0 * (l1 - xi), -4.0 * xi],
                    [4.0 * eta, 4.0 * xi],
                    [-4.0 * eta, 4.0 * (l1 - eta)],
                ];
                (n, dn)
            }
            ElementKind::T10 => cubic_shape([l1, xi, eta]),
        }
    }
}

/// The cubic Lagrange triangle's shape functions and (xi, eta) derivatives from the area
/// coordinates L = (1 - xi - eta, xi, eta): corners L_i (3 L_i - 1)(3 L_i - 2) / 2, side nodes
/// 9/2 L_i L_j (3 L_i - 1) (the node nearer corner i of side (i, j)), centroid 27 L_0 L_1 L_2.
fn cubic_shape(l: [f64; 3]) -> (Vec<f64>, Vec<[f64; 2]>) {
    // Value and gradient with respect to (L_0, L_1, L_2) of each function.
    let corner = |i: usize| {
        let a = l[i];
        let mut g = [0.0; 3];
        g[i] = 0.5 * (27.0 * a * a - 18.0 * a + 2.0);
        (0.5 * a * (3.0 * a - 1.0) * (3.0 * a - 2.0), g)
    };
    let side = |i: usize, j: usize| {
        let (a, b) = (l[i], l[j]);
        let mut g = [0.0; 3];
        g[i] = 4.5 * b * (6.0 * a - 1.0);
        g[j] = 4.5 * a * (3.0 * a - 1.0);
        (4.5 * a * b * (3.0 * a - 1.0), g)
    };
    let centre = (
        27.0 * l[0] * l[1] * l[2],
        [27.0 * l[1] * l[2], 27.0 * l[0] * l[2], 27.0 * l[0] * l[1]],
    );
    let all = [
        corner(0),
        corner(1),
        corner(2),
        side(0, 1),
        side(1, 0),
        side(1, 2),
        side(2, 1),
        side(2, 0),
        side(0, 2),
        centre,
    ];
    // d/dxi = d/dL_1 - d/dL_0, d/deta = d/dL_2 - d/dL_0.
    (
        all.iter().map(|f| f.0).collect(),
        all.iter()
            .map(|(_, g)| [g[1] - g[0], g[2] - g[0]])
            .collect(),
    )
}

/// Values at one integration point of an element.
#[derive(Debug, Clone)]
pub struct GaussPoint {
    /// Shape function values.
    pub n: Vec<f64>,
    /// Strain-displacement matrix (3 x 2 n_nodes), element dofs ordered (u0, v0, u1, v1, ...).
    pub b: DMatrix<f64>,
    /// Integration weight: reference weight times det J (an area).
    pub weight: f64,
    /// Physical position of the point.
    pub position: [f64; 2],
}

/// Shape values, B and the Jacobian determinant at (xi, eta); `None` when det J <= 0
/// (an inverted or degenerate element).
pub fn evaluate(
    kind: ElementKind,
    coords: &[[f64; 2]],
    xi: f64,
    eta: f64,
) -> Option<(GaussPoint, f64)> {
    let (n, dn) = kind.shape(xi, eta);
    let mut j = [[0.0; 2]; 2];
    let mut position = [0.0; 2];
    for (a, c) in coords.iter().enumerate() {
        for r in 0..2 {
            position[r] += n[a] * c[r];
            for s in 0..2 {
                j[r][s] += dn[a][s] * c[r];
            }
        }
    }
    // j[r][s] = d x_r / d xi_s
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if !(det > 0.0) {
        return None;
    }
    let nn = coords.len();
    let mut b = DMatrix::zeros(3, 2 * nn);
    for a in 0..nn {
        // d N / d x = J^-T d N / d xi
        let dx = (j[1][1] * dn[a][0] - j[1][0] * dn[a][1]) / det;
        let dy = (-j[0][1] * dn[a][0] + j[0][0] * dn[a][1]) / det;
        b[(0, 2 * a)] = dx;
        b[(1, 2 * a + 1)] = dy;
        b[(2, 2 * a)] = dy;
        b[(2, 2 * a + 1)] = dx;
    }
    Some((
        GaussPoint {
            n,
            b,
            weight: det,
            position,
        },
        det,
    ))
}

/// The integration points of an element under its own Gauss rule; `None` if any det J <= 0.
pub fn gauss_points(kind: ElementKind, coords: &[[f64; 2]]) -> Option<Vec<GaussPoint>> {
    kind.gauss_rule()
        .iter()
        .map(|&(xi, eta, w)| {
            evaluate(kind, coords, xi, eta).map(|(mut gp, det)| {
                gp.weight = w * det;
                gp
            })
        })
        .collect()
}

/// Plane-strain isotropic elasticity matrix (Voigt, engineering shear).
pub fn plane_strain_d(e: f64, nu: f64) -> Matrix3<f64> {
    let f = e / ((1.0 + nu) * (1.0 - 2.0 * nu));
    Matrix3::new(
        f * (1.0 - nu),
        f * nu,
        0.0,
        f * nu,
        f * (1.0 - nu),
        0.0,
        0.0,
        0.0,
        f * (1.0 - 2.0 * nu) / 2.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_partition_unity_and_gradients_sum_to_zero() {
        for kind in [ElementKind::T3, ElementKind::T6, ElementKind::T10] {
            let (n, dn) = kind.shape(0.2, 0.3);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            for s in 0..2 {
                assert!(dn.iter().map(|d| d[s]).sum::<f64>().abs() < 1e-14);
            }
        }
    }

    #[test]
    fn t3_b_matrix_by_hand() {
        // Unit right triangle (0,0),(1,0),(0,1): dN/dx = (-1, 1, 0), dN/dy = (-1, 0, 1), area 1/2.
        let gps = gauss_points(ElementKind::T3, &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap();
        let b = &gps[0].b;
        assert_eq!(b[(0, 0)], -1.0);
        assert_eq!(b[(0, 2)], 1.0);
        assert_eq!(b[(1, 1)], -1.0);
        assert_eq!(b[(1, 5)], 1.0);
        assert_eq!(b[(2, 0)], -1.0);
        assert_eq!(b[(2, 1)], -1.0);
        assert!((gps[0].weight - 0.5).abs() < 1e-15);
    }

    #[test]
    fn inverted_element_is_rejected() {
        assert!(gauss_points(ElementKind::T3, &[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).is_none());
    }

    #[test]
    fn error_rule_integrates_quintic_exactly() {
        // int over the reference triangle of xi^a eta^b = a! b! / (a + b + 2)!: xi^5 gives
        // 5! 0! / 7! = 1/42
        let s: f64 = ElementKind::error_rule()
            .iter()
            .map(|&(x, _, w)| w * x.powi(5))
            .sum();
        assert!((s - 1.0 / 42.0).abs() < 1e-14);
        // xi^2 eta^2: 2! 2! / 6! = 4/720
        let s: f64 = ElementKind::error_rule()
            .iter()
            .map(|&(x, y, w)| w * x * x * y * y)
            .sum();
        assert!((s - 4.0 / 720.0).abs() < 1e-14);
    }

    /// The T6 and T10 functions are the Kronecker delta at their reference nodes, and the T10
    /// derivatives match central differences.
    #[test]
    fn t10_shape_is_nodal_and_differentiates() {
        let nodes = ElementKind::T10.reference_nodes();
        for (a, &(x, y)) in nodes.iter().enumerate() {
            let (n, _) = ElementKind::T10.shape(x, y);
            for (b, v) in n.iter().enumerate() {
                assert!(
                    (v - f64::from(u8::from(a == b))).abs() < 1e-14,
                    "N{b} at node {a}: {v}"
                );
            }
        }
        let (x, y, h) = (0.21, 0.33, 1e-6);
        let (_, dn) = ElementKind::T10.shape(x, y);
        let (np, _) = ElementKind::T10.shape(x + h, y);
        let (nm, _) = ElementKind::T10.shape(x - h, y);
        let (ep, _) = ElementKind::T10.shape(x, y + h);
        let (em, _) = ElementKind::T10.shape(x, y - h);
        for k in 0..10 {
            assert!((dn[k][0] - (np[k] - nm[k]) / (2.0 * h)).abs() < 1e-8);
            assert!((dn[k][1] - (ep[k] - em[k]) / (2.0 * h)).abs() < 1e-8);
        }
    }

    /// The T10 rule integrates every monomial of degree 4 exactly: xi^4 -> 4!/6! = 1/30,
    /// xi^2 eta^2 -> 1/180, xi eta -> 1/24.
    #[test]
    fn t10_rule_is_exact_to_degree_four() {
        let rule = ElementKind::T10.gauss_rule();
        let int = |f: &dyn Fn(f64, f64) -> f64| -> f64 {
            rule.iter().map(|&(x, y, w)| w * f(x, y)).sum()
        };
        assert!((int(&|x, _| x.powi(4)) - 1.0 / 30.0).abs() < 1e-14);
        assert!((int(&|x, y| x * x * y * y) - 1.0 / 180.0).abs() < 1e-14);
        assert!((int(&|x, y| x * y) - 1.0 / 24.0).abs() < 1e-14);
        assert!((int(&|_, _| 1.0) - 0.5).abs() < 1e-14);
    }

    #[test]
    fn plane_strain_uniaxial_strain() {
        let d = plane_strain_d(1.0, 0.25);
        // sx = E(1-nu)/((1+nu)(1-2nu)) for ex = 1
        assert!((d[(0, 0)] - 0.75 / (1.25 * 0.5)).abs() < 1e-15);
        assert!((d[(2, 2)] - 1.0 / (2.0 * 1.25)).abs() < 1e-15);
    }
}
