//! Structured mesh generators: a mapped grid of cells, each split into triangles, with graded
//! spacing along each axis. Rectangles and annular sectors (tube quarters) are maps of it.

use super::{Edge, Element, Mesh};
use crate::element::ElementKind;
use serde::{Deserialize, Serialize};

/// How each grid cell is split into triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pattern {
    /// Two T3 per cell along one diagonal (the ordinary mesh that locks under plastic
    /// incompressibility, Nagtegaal, Parks & Rice 1974).
    Diagonal,
    /// Four T3 per cell around a centre node (crossed diagonals: free of that locking).
    Crossed,
    /// Two T6 per cell, mid-side nodes placed by the map (on the arcs of an annulus).
    Quadratic,
    /// Two T6 per cell with straight sides (mid-side nodes at the chord midpoints).
    QuadraticStraight,
    /// Two T10 per cell, side and centroid nodes placed by the map at the cell's thirds.
    Cubic,
}

impl Pattern {
    /// Grid points per cell side: 1 for T3, 2 for T6, 3 for T10.
    fn order(self) -> usize {
        match self {
            Pattern::Diagonal | Pattern::Crossed => 1,
            Pattern::Quadratic | Pattern::QuadraticStraight => 2,
            Pattern::Cubic => 3,
        }
    }
}

/// One graded segment of an axis: from the previous end to `to`, in `cells` cells whose sizes
/// grow geometrically so that last / first = `ratio`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// End coordinate of the segment.
    pub to: f64,
    /// Number of cells (>= 1).
    pub cells: usize,
    /// Size of the last cell over the size of the first (1 = uniform).
    #[serde(default = "unit_ratio")]
    pub ratio: f64,
}

fn unit_ratio() -> f64 {
    1.0
}

/// A graded axis: a start coordinate and segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Start coordinate.
    pub from: f64,
    /// Segments in increasing order of coordinate.
    pub segments: Vec<Segment>,
}

impl Axis {
    /// A uniform axis of `cells` cells from `from` to `to`.
    pub fn uniform(from: f64, to: f64, cells: usize) -> Self {
        Axis {
            from,
            segments: vec![Segment {
                to,
                cells,
                ratio: 1.0,
            }],
        }
    }

    /// The grid coordinates (cells + 1 values), or a message saying what is wrong.
    pub fn values(&self) -> Result<Vec<f64>, String> {
        let mut v = vec![self.from];
        for (i, s) in self.segments.iter().enumerate() {
            let a = *v.last().unwrap();
            if s.cells == 0 || !(s.to > a) || !(s.ratio > 0.0) || !s.to.is_finite() {
                return Err(format!(
                    "axis segment {i}: needs to > {a}, cells >= 1 and ratio > 0 (found to = {}, cells = {}, ratio = {})",
                    s.to, s.cells, s.ratio
                ));
            }
            let n = s.cells;
            let g = if n > 1 {
                s.ratio.powf(1.0 / (n as f64 - 1.0))
            } else {
                1.0
            };
            let sizes: Vec<f64> = (0..n).map(|k| g.powi(k as i32)).collect();
            let total: f64 = sizes.iter().sum();
            let mut acc = 0.0;
            for (k, h) in sizes.iter().enumerate() {
                acc += h;
                v.push(if k + 1 == n {
                    s.to
                } else {
                    a + (s.to - a) * acc / total
                });
            }
        }
        Ok(v)
    }
}

/// A grid of (u, v) coordinates mapped to the plane and split into triangles. The four sides are
/// named `[v = v0, u = u1, v = v1, u = u0]` by `sides`; each becomes a node set and an edge set
/// ordered by increasing parameter.
pub fn mapped_grid(
    u: &[f64],
    v: &[f64],
    map: &dyn Fn(f64, f64) -> [f64; 2],
    pattern: Pattern,
    sides: [&str; 4],
) -> Mesh {
    let (nu, nv) = (u.len() - 1, v.len() - 1);
    // Parameter grid: every cell side divided into `order` parts (corners plus centres for
    // crossed).
    let order = pattern.order();
    let (fu, fv) = (subdivide(u, order), subdivide(v, order));
    let mut mesh = Mesh::default();
    let (cu, cv) = (fu.len(), fv.len());
    let id = |i: usize, j: usize| j * cu + i;
    for &vj in &fv {
        for &ui in &fu {
            mesh.nodes.push(map(ui, vj));
        }
    }
    let mut centre = Vec::new();
    if pattern == Pattern::Crossed {
        for j in 0..nv {
            for i in 0..nu {
                // The centroid of the four mapped corners: always inside the (convex) cell, where
                // the map's image of the parameter midpoint may lie beyond a chord.
                centre.push(mesh.nodes.len());
                let c: Vec<[f64; 2]> = [
                    (u[i], v[j]),
                    (u[i + 1], v[j]),
                    (u[i + 1], v[j + 1]),
                    (u[i], v[j + 1]),
                ]
                .iter()
                .map(|&(a, b)| map(a, b))
                .collect();
                mesh.nodes.push([
                    0.25 * c.iter().map(|p| p[0]).sum::<f64>(),
                    0.25 * c.iter().map(|p| p[1]).sum::<f64>(),
                ]);
            }
        }
    }
    let s = order;
    for j in 0..nv {
        for i in 0..nu {
            let (i0, j0, i1, j1) = (s * i, s * j, s * (i + 1), s * (j + 1));
            let (p00, p10, p11, p01) = (id(i0, j0), id(i1, j0), id(i1, j1), id(i0, j1));
            match pattern {
                Pattern::Diagonal => {
                    push(&mut mesh, ElementKind::T3, vec![p00, p10, p11]);
                    push(&mut mesh, ElementKind::T3, vec![p00, p11, p01]);
                }
                Pattern::Crossed => {
                    let c = centre[j * nu + i];
                    for (a, b) in [(p00, p10), (p10, p11), (p11, p01), (p01, p00)] {
                        push(&mut mesh, ElementKind::T3, vec![a, b, c]);
                    }
                }
                Pattern::Quadratic | Pattern::QuadraticStraight => {
                    let (im, jm) = (i0 + 1, j0 + 1);
                    push(
                        &mut mesh,
                        ElementKind::T6,
                        vec![p00, p10, p11, id(im, j0), id(i1, jm), id(im, jm)],
                    );
                    push(
                        &mut mesh,
                        ElementKind::T6,
                        vec![p00, p11, p01, id(im, jm), id(im, j1), id(i0, jm)],
                    );
                }
                Pattern::Cubic => {
                    let at = |a: usize, b: usize| id(i0 + a, j0 + b);
                    push(
                        &mut mesh,
                        ElementKind::T10,
                        vec![
                            p00,
                            p10,
                            p11,
                            at(1, 0),
                            at(2, 0),
                            at(3, 1),
                            at(3, 2),
                            at(2, 2),
                            at(1, 1),
                            at(2, 1),
                        ],
                    );
                    push(
                        &mut mesh,
                        ElementKind::T10,
                        vec![
                            p00,
                            p11,
                            p01,
                            at(1, 1),
                            at(2, 2),
                            at(2, 3),
                            at(1, 3),
                            at(0, 2),
                            at(0, 1),
                            at(1, 2),
                        ],
                    );
                }
            }
        }
    }
    if pattern == Pattern::QuadraticStraight {
        straighten(&mut mesh);
    }
    // Sides, each ordered by increasing parameter.
    let side_nodes: [Vec<usize>; 4] = [
        (0..cu).map(|i| id(i, 0)).collect(),
        (0..cv).map(|j| id(cu - 1, j)).collect(),
        (0..cu).map(|i| id(i, cv - 1)).collect(),
        (0..cv).map(|j| id(0, j)).collect(),
    ];
    for (name, nodes) in sides.iter().zip(side_nodes) {
        // Each edge: its two ends, then its inner nodes in order.
        let edges = nodes
            .windows(s + 1)
            .step_by(s)
            .map(|w| Edge {
                nodes: [w[0], w[s]]
                    .into_iter()
                    .chain(w[1..s].iter().copied())
                    .collect(),
            })
            .collect();
        let mut sorted = nodes.clone();
        sorted.sort_unstable();
        mesh.node_sets.insert(name.to_string(), sorted);
        mesh.edge_sets.insert(name.to_string(), edges);
    }
    mesh.node_sets
        .insert("all".to_string(), (0..mesh.nodes.len()).collect());
    mesh
}

/// The coordinates with every interval divided into `parts` equal parts.
fn subdivide(u: &[f64], parts: usize) -> Vec<f64> {
    let mut f = Vec::with_capacity(parts * (u.len() - 1) + 1);
    for w in u.windows(2) {
        f.extend((0..parts).map(|k| w[0] + (w[1] - w[0]) * k as f64 / parts as f64));
    }
    f.push(*u.last().unwrap());
    f
}

fn push(mesh: &mut Mesh, kind: ElementKind, nodes: Vec<usize>) {
    mesh.elements.push(Element {
        kind,
        nodes,
        material: 0,
    });
}

/// Makes every element straight-sided: each node that is not a corner goes to the image of its
/// reference position under the corners' affine map (T6 mid-sides to chord midpoints, T10 side
/// nodes to the chords' thirds and the centre node to the centroid).
pub fn straighten(mesh: &mut Mesh) {
    for e in &mesh.elements {
        let c: [[f64; 2]; 3] = std::array::from_fn(|k| mesh.nodes[e.nodes[k]]);
        for (k, &(xi, eta)) in e.kind.reference_nodes().iter().enumerate().skip(3) {
            mesh.nodes[e.nodes[k]] = std::array::from_fn(|j| {
                c[0][j] + xi * (c[1][j] - c[0][j]) + eta * (c[2][j] - c[0][j])
            });
        }
    }
}

/// Most cells of a generated grid: 2e6 cells are 4e6 to 1.8e7 nodes, beyond any problem the
/// solver takes (its LCP holds the conditions of the yielding and contact points densely) and
/// several GB of mesh; the check comes before anything is allocated.
pub const MAX_GRID_CELLS: usize = 2_000_000;

/// The grid coordinates of two axes named `names`, checked against [`MAX_GRID_CELLS`].
fn grid_values(axes: [&Axis; 2], names: [&str; 2]) -> Result<[Vec<f64>; 2], String> {
    let cells: Vec<usize> = axes
        .iter()
        .map(|a| a.segments.iter().map(|s| s.cells).sum())
        .collect();
    let total = cells[0].saturating_mul(cells[1]);
    if total > MAX_GRID_CELLS {
        return Err(format!(
            "the {} and {} axes give {} x {} = {total} cells, more than the generator's \
             limit of {MAX_GRID_CELLS}: use fewer cells per segment",
            names[0], names[1], cells[0], cells[1]
        ));
    }
    let values = |k: usize| axes[k].values().map_err(|e| format!("{}: {e}", names[k]));
    Ok([values(0)?, values(1)?])
}

/// A rectangle with sides `bottom`, `right`, `top`, `left`.
pub fn rectangle(x: &Axis, y: &Axis, pattern: Pattern) -> Result<Mesh, String> {
    let [u, v] = grid_values([x, y], ["x", "y"])?;
    Ok(mapped_grid(
        &u,
        &v,
        &|a, b| [a, b],
        pattern,
        ["bottom", "right", "top", "left"],
    ))
}

/// An annular sector: `radius` is the radial axis (m), `angle` the angular axis (degrees,
/// counter-clockwise from +x). Sides `inner`, `end` (the last angle), `outer`, `start`.
pub fn annular_sector(radius: &Axis, angle: &Axis, pattern: Pattern) -> Result<Mesh, String> {
    let [r, t] = grid_values([radius, angle], ["radius", "angle"])?;
    if r[0] <= 0.0 {
        return Err(format!(
            "annulus: the inner radius must be positive, found {}",
            r[0]
        ));
    }
    // u = angle, v = radius keeps the cells counter-clockwise.
    let mesh = mapped_grid(
        &t,
        &r,
        &|th, rr| {
            let a = th.to_radians();
            [rr * a.cos(), rr * a.sin()]
        },
        pattern,
        ["inner", "end", "outer", "start"],
    );
    Ok(reverse_orientation(mesh))
}

/// Reverses the node order of every element: the (angle, radius) map reverses orientation
/// (its Jacobian determinant is -r), so every cell comes out clockwise. An element that is
/// inverted for another reason stays inverted and `Mesh::check` rejects it.
fn reverse_orientation(mut mesh: Mesh) -> Mesh {
    for e in mesh.elements.iter_mut() {
        e.reverse();
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graded_axis_hits_its_ends_and_ratio() {
        let a = Axis {
            from: 0.0,
            segments: vec![Segment {
                to: 2.0,
                cells: 4,
                ratio: 8.0,
            }],
        };
        let v = a.values().unwrap();
        assert_eq!(v.len(), 5);
        assert_eq!(v[4], 2.0);
        let h: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
        assert!((h[3] / h[0] - 8.0).abs() < 1e-12);
    }

    #[test]
    fn element_counts_and_orientation() {
        let x = Axis::uniform(0.0, 1.0, 3);
        let y = Axis::uniform(0.0, 2.0, 2);
        for (p, ne, nn) in [
            (Pattern::Diagonal, 12, 12),
            (Pattern::Crossed, 24, 18),
            (Pattern::Quadratic, 12, 35),
            (Pattern::Cubic, 12, 70),
        ] {
            let m = rectangle(&x, &y, p).unwrap();
            assert_eq!(m.elements.len(), ne);
            assert_eq!(m.nodes.len(), nn);
            m.check().unwrap();
        }
        let annulus = |p| {
            let m = annular_sector(
                &Axis::uniform(1.0, 2.0, 2),
                &Axis::uniform(-90.0, 0.0, 4),
                p,
            )
            .unwrap();
            m.check().unwrap();
            m
        };
        // T6 mid-side nodes of the outer edge lie on the arc
        let m = annulus(Pattern::Quadratic);
        for e in m.edge_set("outer").unwrap() {
            let p = m.nodes[e.nodes[2]];
            assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 2.0).abs() < 1e-14);
        }
        // T10 on an annulus: counter-clockwise after the reversal, side nodes on the arc at the
        // thirds of the angle, the one nearer the edge's first end first.
        let m = annulus(Pattern::Cubic);
        for e in m.edge_set("outer").unwrap() {
            let angle = |k: usize| m.nodes[e.nodes[k]][1].atan2(m.nodes[e.nodes[k]][0]);
            let (a, b) = (angle(0), angle(1));
            assert!((angle(2) - (a + (b - a) / 3.0)).abs() < 1e-12);
            assert!((angle(3) - (a + 2.0 * (b - a) / 3.0)).abs() < 1e-12);
            let p = m.nodes[e.nodes[3]];
            assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 2.0).abs() < 1e-14);
        }
    }
}
