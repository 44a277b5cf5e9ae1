//! The discrete model: the points (integration points and contact elements), exact contacts,
//! the reference load vector and the prescribed displacements, all on one global dof numbering
//! (node i has dofs 2i, 2i + 1; rigid bodies' translation dofs follow the nodes).

use crate::contact::ExactContact;
use crate::element::{gauss_points, ElementKind};
use crate::material::Material;
use crate::mesh::{Edge, Mesh};
use crate::point::{Origin, Point};
use nalgebra::DVector;

/// Everything the increments act on.
#[derive(Debug, Clone)]
pub struct Model {
    /// Number of global dofs.
    pub ndof: usize,
    /// Complementarity points: integration points first, then contact elements.
    pub points: Vec<Point>,
    /// Exact (Signorini) contacts.
    pub exact: Vec<ExactContact>,
    /// External load per unit load factor (N per unit thickness).
    pub load: Vec<f64>,
    /// Prescribed displacements: (dof, displacement per unit load factor).
    pub prescribed: Vec<(usize, f64)>,
}

impl Model {
    /// A model with the mesh's integration points and `extra_dofs` further dofs (rigid bodies).
    pub fn new(mesh: &Mesh, materials: &[Material], extra_dofs: usize) -> Result<Self, String> {
        let mut points = Vec::new();
        for (ei, e) in mesh.elements.iter().enumerate() {
            let mat = materials.get(e.material).ok_or_else(|| {
                format!(
                    "element {ei} uses material {} but only {} are defined",
                    e.material,
                    materials.len()
                )
            })?;
            let gps = gauss_points(e.kind, &mesh.coords(e)).ok_or_else(|| {
                format!(
                    "element {ei} (nodes {:?}) is inverted or degenerate",
                    e.nodes
                )
            })?;
            let dofs: Vec<usize> = e.nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
            let d = mat.d();
            for (g, gp) in gps.into_iter().enumerate() {
                points.push(Point {
                    dofs: dofs.clone(),
                    b: gp.b,
                    d: d.clone(),
                    weight: gp.weight,
                    stress: DVector::zeros(3),
                    law: mat.plastic.map(|p| p.law()),
                    origin: Origin::Continuum {
                        element: ei,
                        gauss: g,
                    },
                    position: gp.position,
                });
            }
        }
        let ndof = 2 * mesh.nodes.len() + extra_dofs;
        Ok(Model {
            ndof,
            points,
            exact: Vec::new(),
            load: vec![0.0; ndof],
            prescribed: Vec::new(),
        })
    }

    /// Adds the consistent nodal loads of a traction on an edge set: `traction(x, n)` gives the
    /// traction vector (Pa) at point x, where n is the unit right-hand normal of the edge's node
    /// order (outward for a counter-clockwise boundary), integrated with 3-point Gauss on the
    /// (isoparametric) edge.
    pub fn add_edge_load(
        &mut self,
        mesh: &Mesh,
        edges: &[Edge],
        traction: &dyn Fn([f64; 2], [f64; 2]) -> [f64; 2],
    ) {
        const G: [(f64, f64); 3] = [
            (-0.774_596_669_241_483_4, 5.0 / 9.0),
            (0.0, 8.0 / 9.0),
            (0.774_596_669_241_483_4, 5.0 / 9.0),
        ];
        for e in edges {
            let x: Vec<[f64; 2]> = e.nodes.iter().map(|&n| mesh.nodes[n]).collect();
            for &(s, w) in &G {
                let (n, dn) = edge_shape(e.nodes.len(), s);
                let mut p = [0.0; 2];
                let mut t = [0.0; 2];
                for k in 0..x.len() {
                    for j in 0..2 {
                        p[j] += n[k] * x[k][j];
                        t[j] += dn[k] * x[k][j];
                    }
                }
                let jac = (t[0] * t[0] + t[1] * t[1]).sqrt();
                let normal = [t[1] / jac, -t[0] / jac];
                let tr = traction(p, normal);
                for (k, &node) in e.nodes.iter().enumerate() {
                    for (j, t) in tr.iter().enumerate() {
                        self.load[2 * node + j] += w * jac * n[k] * t;
                    }
                }
            }
        }
    }
}

impl Model {
    /// Adds the consistent nodal loads of a body force b(x) (N/m^3), integrated with the
    /// degree-5 rule on each (isoparametric) element (paper eq. 42's load vector).
    ///
    /// # Panics
    /// On an element with det J <= 0 at a point of that rule, which a mesh that passed
    /// [`Mesh::check`] does not have.
    pub fn add_body_force(&mut self, mesh: &Mesh, force: &dyn Fn([f64; 2]) -> [f64; 2]) {
        for e in &mesh.elements {
            let coords = mesh.coords(e);
            for &(xi, eta, w) in ElementKind::error_rule() {
                let (gp, det) = crate::element::evaluate(e.kind, &coords, xi, eta)
                    .expect("Mesh::check ensures det J > 0 at the degree-5 rule's points");
                let b = force(gp.position);
                for (k, &node) in e.nodes.iter().enumerate() {
                    for (j, bj) in b.iter().enumerate() {
                        self.load[2 * node + j] += w * det * gp.n[k] * bj;
                    }
                }
            }
        }
    }
}

/// 1D edge shape functions on s in [-1, 1]: linear `[a, b]`, quadratic `[a, b, mid]` or cubic
/// `[a, b, m1, m2]` (m1 at s = -1/3, m2 at 1/3).
pub fn edge_shape(nodes: usize, s: f64) -> (Vec<f64>, Vec<f64>) {
    match nodes {
        2 => (vec![0.5 * (1.0 - s), 0.5 * (1.0 + s)], vec![-0.5, 0.5]),
        3 => (
            vec![0.5 * s * (s - 1.0), 0.5 * s * (s + 1.0), 1.0 - s * s],
            vec![s - 0.5, s + 0.5, -2.0 * s],
        ),
        _ => {
            let (a, b) = (9.0 / 16.0, 27.0 / 16.0);
            let ninth = 1.0 / 9.0;
            (
                vec![
                    -a * (s * s - ninth) * (s - 1.0),
                    a * (s * s - ninth) * (s + 1.0),
                    b * (s * s - 1.0) * (s - 1.0 / 3.0),
                    -b * (s * s - 1.0) * (s + 1.0 / 3.0),
                ],
                vec![
                    -a * (3.0 * s * s - 2.0 * s - ninth),
                    a * (3.0 * s * s + 2.0 * s - ninth),
                    b * (3.0 * s * s - 2.0 * s / 3.0 - 1.0),
                    -b * (3.0 * s * s + 2.0 * s / 3.0 - 1.0),
                ],
            )
        }
    }
}

/// The element kind of a mesh, if uniform.
pub fn uniform_kind(mesh: &Mesh) -> Option<ElementKind> {
    let k = mesh.elements.first()?.kind;
    mesh.elements.iter().all(|e| e.kind == k).then_some(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{rectangle, Axis, Pattern};
    use crate::scene::tributary_lengths;

    /// Each edge family interpolates at its nodes (s = -1, 1, then the inner ones) and sums to 1.
    #[test]
    fn edge_shapes_are_nodal() {
        let inner: [&[f64]; 3] = [&[], &[0.0], &[-1.0 / 3.0, 1.0 / 3.0]];
        for (k, inner) in inner.iter().enumerate() {
            let at: Vec<f64> = [-1.0, 1.0].iter().chain(inner.iter()).copied().collect();
            for (a, &s) in at.iter().enumerate() {
                let (n, dn) = edge_shape(k + 2, s);
                for (b, v) in n.iter().enumerate() {
                    assert!((v - f64::from(u8::from(a == b))).abs() < 1e-15);
                }
                assert!(dn.iter().sum::<f64>().abs() < 1e-14);
            }
        }
    }

    /// A uniform pressure on the cubic edges of a T10 rectangle gives each node the consistent
    /// weights 1/8, 3/8, 3/8, 1/8 of its edges' lengths: the traction integration and the
    /// tributary lengths agree.
    #[test]
    fn cubic_edge_load_has_consistent_weights() {
        let mesh = rectangle(
            &Axis::uniform(0.0, 3.0, 3),
            &Axis::uniform(0.0, 1.0, 1),
            Pattern::Cubic,
        )
        .unwrap();
        let mut model = Model {
            ndof: 2 * mesh.nodes.len(),
            points: Vec::new(),
            exact: Vec::new(),
            load: vec![0.0; 2 * mesh.nodes.len()],
            prescribed: Vec::new(),
        };
        let top = mesh.edge_set("top").unwrap();
        model.add_edge_load(&mesh, top, &|_, _| [0.0, -1.0]);
        let tributary = tributary_lengths(&mesh, top);
        assert_eq!(tributary.len(), 10);
        for (n, len) in tributary {
            assert!((model.load[2 * n + 1] + len).abs() < 1e-14, "node {n}");
        }
        assert!((model.load.iter().sum::<f64>() + 3.0).abs() < 1e-13);
    }
}
