//! Nodes, elements and tagged node and edge sets; structured generators live in [`generate`].

pub mod generate;
pub mod gmsh;

use crate::element::ElementKind;
use std::collections::BTreeMap;

/// One element: its kind, its node indices (see [`crate::element`] for the order) and its material.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Element family.
    pub kind: ElementKind,
    /// Node indices.
    pub nodes: Vec<usize>,
    /// Index into the scene's material list.
    pub material: usize,
}

impl Element {
    /// Reverses the orientation (counter-clockwise <-> clockwise): corners 1 and 2 swap, and the
    /// side nodes follow their sides.
    pub fn reverse(&mut self) {
        self.nodes.swap(1, 2);
        match self.kind {
            // mid-sides (0,1),(1,2),(2,0) become (0,2),(2,1),(1,0)
            ElementKind::T6 => self.nodes.swap(3, 5),
            // side pairs [3,4],[5,6],[7,8] become [8,7],[6,5],[4,3]
            ElementKind::T10 => {
                self.nodes.swap(3, 8);
                self.nodes.swap(4, 7);
                self.nodes.swap(5, 6);
            }
            ElementKind::T3 => {}
        }
    }
}

/// A boundary edge: its two end nodes, then its inner nodes (T6: the mid-side node; T10: the
/// two third-point nodes, the one nearer `a` first).
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// `[a, b]`, `[a, b, mid]` or `[a, b, m1, m2]`.
    pub nodes: Vec<usize>,
}

/// A finite element mesh with named node and edge sets.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 2]>,
    /// Elements.
    pub elements: Vec<Element>,
    /// Named node sets (sorted, unique).
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named boundary edge sets, ordered along the boundary.
    pub edge_sets: BTreeMap<String, Vec<Edge>>,
}

impl Mesh {
    /// Coordinates of an element's nodes.
    pub fn coords(&self, e: &Element) -> Vec<[f64; 2]> {
        e.nodes.iter().map(|&n| self.nodes[n]).collect()
    }

    /// The node set `name`, or an error listing the sets that exist.
    pub fn node_set(&self, name: &str) -> Result<&[usize], String> {
        self.node_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| {
                format!(
                    "no node set '{name}' in the mesh; it has: {}",
                    self.node_sets
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }

    /// The edge set `name`, or an error listing the sets that exist.
    pub fn edge_set(&self, name: &str) -> Result<&[Edge], String> {
        self.edge_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| {
                format!(
                    "no edge set '{name}' in the mesh; it has: {}",
                    self.edge_sets
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }

    /// Mesh checks: inverted or degenerate elements and unused nodes, as readable messages.
    pub fn check(&self) -> Result<(), String> {
        let mut used = vec![false; self.nodes.len()];
        for (i, e) in self.elements.iter().enumerate() {
            if e.nodes.len() != e.kind.nodes() {
                return Err(format!(
                    "element {i}: a {:?} needs {} nodes, found {}",
                    e.kind,
                    e.kind.nodes(),
                    e.nodes.len()
                ));
            }
            for &n in &e.nodes {
                if n >= self.nodes.len() {
                    return Err(format!("element {i}: node {n} does not exist"));
                }
                used[n] = true;
            }
            // det J > 0 at the stiffness rule's points and at the degree-5 rule's, with which
            // body forces and errors are integrated (a curved T6 / T10 can pass the one and not
            // the other).
            let coords = self.coords(e);
            let inverted = crate::element::gauss_points(e.kind, &coords).is_none()
                || crate::element::ElementKind::error_rule()
                    .iter()
                    .any(|&(xi, eta, _)| {
                        crate::element::evaluate(e.kind, &coords, xi, eta).is_none()
                    });
            if inverted {
                return Err(format!(
                    "element {i} (nodes {:?}) is inverted or degenerate: det J <= 0; list its corners counter-clockwise",
                    e.nodes
                ));
            }
        }
        if let Some(n) = used.iter().position(|u| !u) {
            return Err(format!("node {n} is not used by any element"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::{evaluate, gauss_points, ElementKind};

    /// A T6 on the reference triangle whose mid-side node 3 is pulled toward corner 0 along the
    /// side: det J = 0 moves from outside the element into it, first past the degree-5 rule's
    /// points near corner 0 (at 0.101) and only later past the stiffness rule's (at 1/6). Some
    /// pull in between passes the stiffness rule alone; `check` must still refuse it, since body
    /// forces are integrated with the degree-5 rule.
    #[test]
    fn check_refuses_an_element_inverted_only_at_the_degree_5_rule() {
        let mesh_with = |x3: f64| Mesh {
            nodes: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [0.0, 1.0],
                [x3, 0.0],
                [0.5, 0.5],
                [0.0, 0.5],
            ],
            elements: vec![Element {
                kind: ElementKind::T6,
                nodes: (0..6).collect(),
                material: 0,
            }],
            node_sets: BTreeMap::new(),
            edge_sets: BTreeMap::new(),
        };
        let found = (1..500).map(|k| 0.5 - 0.5 * k as f64 / 500.0).find(|&x3| {
            let m = mesh_with(x3);
            let c = m.coords(&m.elements[0]);
            gauss_points(ElementKind::T6, &c).is_some()
                && ElementKind::error_rule()
                    .iter()
                    .any(|&(xi, eta, _)| evaluate(ElementKind::T6, &c, xi, eta).is_none())
        });
        let x3 = found.expect("a pull between the two rules' thresholds exists");
        let err = mesh_with(x3).check().unwrap_err();
        assert!(err.contains("inverted or degenerate"), "{err}");
        assert!(mesh_with(0.5).check().is_ok());
    }
}
