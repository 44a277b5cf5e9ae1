//! Contact elements (paper eq. 1-9) and exact (Signorini) contact.
//!
//! A penalty contact element joins a node of body 1 to body 2 (a node, a rigid body's dofs, or the
//! fixed ground). With n the outward normal of body 2 and t = (n_y, -n_x):
//! e = (u_t(1) - u_t(2), u_n(1) - u_n(2)) (eq. 2; the clearance a0 is the initial opening),
//! P = D (e - e_s), D = L diag(E_t, E_n) (eq. 7). Conditions (eq. 3, 2D): P_t + mu P_n <= 0,
//! -P_t + mu P_n <= 0, P_n <= 0, with the non-associated sliding potential: flows (1, 0), (-1, 0),
//! (0, 1). The opening is a total quantity so that an opened contact can close again.
//! Frictionless elements (mu = 0) carry no tangential stiffness and only the no-tension condition.

use crate::assembly::Conditions;
use crate::point::{Law, Origin, Point};
use nalgebra::{DMatrix, DVector};

/// Relative tolerance of the Coulomb limit |P_t| = mu |P_n| at which a contact counts as
/// sliding (the VTU `status` and the rock benchmark's sliding count).
pub const SLIP_TOLERANCE: f64 = 1e-9;

/// What body 2 of a contact is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counterpart {
    /// A fixed rigid obstacle (no dofs).
    Ground,
    /// Two global dofs (x, y): a node of another body, or a rigid body's translation dofs.
    Dofs(usize, usize),
}

/// A contact element between a node of body 1 and body 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactElement {
    /// Global dofs (x, y) of the body-1 node.
    pub dofs: (usize, usize),
    /// Body 2.
    pub counterpart: Counterpart,
    /// Outward unit normal of body 2.
    pub normal: [f64; 2],
    /// Tributary length L (m).
    pub length: f64,
    /// Normal stiffness per unit length E_n (Pa/m).
    pub normal_stiffness: f64,
    /// Tangential stiffness per unit length E_t (Pa/m).
    pub tangential_stiffness: f64,
    /// Coulomb friction coefficient mu.
    pub friction: f64,
    /// Initial clearance a0 (m): positive a gap, negative an interference.
    pub clearance: f64,
    /// Position of the body-1 node (for reporting).
    pub position: [f64; 2],
}

impl ContactElement {
    fn dofs_and_rows(&self) -> (Vec<usize>, [f64; 2], [f64; 2]) {
        let n = self.normal;
        let t = [n[1], -n[0]];
        let mut dofs = vec![self.dofs.0, self.dofs.1];
        if let Counterpart::Dofs(x, y) = self.counterpart {
            dofs.extend([x, y]);
        }
        (dofs, t, n)
    }

    /// The complementarity point of this element (index = its place in the contact list).
    pub fn point(&self, index: usize) -> Point {
        let (dofs, t, n) = self.dofs_and_rows();
        let nd = dofs.len();
        let frictional = self.friction > 0.0;
        let mut b = DMatrix::zeros(2, nd);
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            if 2 * side < nd {
                for j in 0..2 {
                    b[(0, 2 * side + j)] = sign * t[j];
                    b[(1, 2 * side + j)] = sign * n[j];
                }
            }
        }
        let et = if frictional {
            self.tangential_stiffness
        } else {
            0.0
        };
        let d = DMatrix::from_diagonal(&DVector::from_vec(vec![
            self.length * et,
            self.length * self.normal_stiffness,
        ]));
        let mu = self.friction;
        let (a, fl) = if frictional {
            (
                DMatrix::from_row_slice(3, 2, &[1.0, mu, -1.0, mu, 0.0, 1.0]),
                DMatrix::from_row_slice(3, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0]),
            )
        } else {
            (
                DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
                DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            )
        };
        let p = a.nrows();
        let mut total = vec![false; p];
        total[p - 1] = true;
        let mut accumulated = DVector::zeros(p);
        let mut stress = DVector::zeros(2);
        if self.clearance > 0.0 {
            accumulated[p - 1] = self.clearance;
        } else {
            stress[1] = self.length * self.normal_stiffness * self.clearance;
        }
        Point {
            dofs,
            b,
            d,
            weight: 1.0,
            stress,
            law: Some(Law {
                a,
                b: fl,
                k: DVector::zeros(p),
                t: DMatrix::zeros(p, p),
                total,
                accumulated,
            }),
            origin: Origin::Contact { index },
            position: self.position,
        }
    }
}

/// An exact (rigid, Signorini) frictionless contact: gap g = g0 + n . (u1 - u2) >= 0, contact
/// force lambda >= 0 pushing body 1 along n, g lambda = 0 (the pure inequality of eq. 51-52, U = 0).
#[derive(Debug, Clone)]
pub struct ExactContact {
    /// The element's geometry (its stiffnesses are unused).
    pub element: ContactElement,
    /// Current gap (m).
    pub gap: f64,
    /// Current contact force lambda (N per unit thickness).
    pub force: f64,
}

impl ExactContact {
    /// A new exact contact with the element's clearance as the initial gap.
    pub fn new(element: ContactElement) -> Self {
        ExactContact {
            gap: element.clearance,
            force: 0.0,
            element,
        }
    }

    fn gradient(&self) -> (Vec<usize>, Vec<f64>) {
        let (dofs, _, n) = self.element.dofs_and_rows();
        let mut g = vec![n[0], n[1]];
        if dofs.len() == 4 {
            g.extend([-n[0], -n[1]]);
        }
        (dofs, g)
    }

    /// Emits the condition v = g0 + G du >= 0: d = gap, C = -G, Phi = G^T, U = 0, total
    /// variable z = lambda (shift = current force).
    pub fn emit(&self, owner: usize, cs: &mut Conditions) {
        let (dofs, g) = self.gradient();
        cs.push_block(
            owner,
            &dofs,
            |_, k| -g[k],
            |k, _| g[k],
            vec![0.0],
            &[self.gap],
            &[self.force],
        );
    }

    /// Subtracts the contact force from the internal force (it acts on the body from outside).
    pub fn add_internal_force(&self, f: &mut [f64]) {
        let (dofs, g) = self.gradient();
        for (&i, gi) in dofs.iter().zip(g) {
            f[i] -= gi * self.force;
        }
    }

    /// Applies the step: gap += G du, force += dl.
    pub fn update(&mut self, du: &[f64], dl: f64) {
        let (dofs, g) = self.gradient();
        self.gap += dofs.iter().zip(g).map(|(&i, gi)| gi * du[i]).sum::<f64>();
        self.force += dl;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn element(friction: f64, clearance: f64) -> ContactElement {
        ContactElement {
            dofs: (0, 1),
            counterpart: Counterpart::Ground,
            normal: [0.0, 1.0],
            length: 2.0,
            normal_stiffness: 10.0,
            tangential_stiffness: 5.0,
            friction,
            clearance,
            position: [0.0, 0.0],
        }
    }

    /// Node above the ground (n = +y) moving down by 0.1: e_n = -0.1, P_n = 2 * 10 * (-0.1) = -2
    /// (compression), and the internal force on the node is P_n along n (the ground pushes up).
    #[test]
    fn penetration_is_compression() {
        let mut p = element(0.5, 0.0).point(0);
        p.update(&[0.0, -0.1], None);
        assert!((p.stress[1] + 2.0).abs() < 1e-15);
        let mut f = vec![0.0; 2];
        p.add_internal_force(&mut f);
        assert!((f[1] + 2.0).abs() < 1e-15);
        // no-tension and friction values at this state: P_n <= 0 holds, |P_t| <= mu |P_n|
        let y = p.yield_values().unwrap();
        assert!(y.iter().all(|&v| v <= 0.0));
    }

    #[test]
    fn clearance_starts_as_opening_without_force() {
        let p = element(0.0, 0.01).point(0);
        assert_eq!(p.stress[1], 0.0);
        assert_eq!(p.law.as_ref().unwrap().accumulated[0], 0.01);
        let blk = p.emit().unwrap();
        assert_eq!(blk.shift[0], 0.01);
    }
}
