//! The complementarity point: one abstraction for a yield condition at an integration point and
//! for a friction / no-tension condition at a contact element (paper sec. 2).
//!
//! A point has a strain-like vector e = B u over its dofs, an elastic law s = D (e - e_p), linear
//! conditions f_a = a_a . s - k_a <= 0, flow directions b_a, a hardening matrix t (eq. 15) and
//! multipliers dl_a >= 0. Within a step (eq. 8-9, 16-18):
//!
//! ```text
//! ds = D (B du - sum_a b_a dl_a),   f_a^0 + a_a . ds - sum_b t_ab dl_b <= 0
//! ```

use nalgebra::{DMatrix, DVector};

/// The linear conditions of a point (yield planes or friction faces and no-tension).
#[derive(Debug, Clone)]
pub struct Law {
    /// Condition gradients a_a (p x ns): f_a = a_a . s - k_a.
    pub a: DMatrix<f64>,
    /// Flow directions b_a (p x ns): de_p = sum_a b_a dl_a.
    pub b: DMatrix<f64>,
    /// Current right-hand sides k_a (they grow with hardening: k_a += sum_b t_ab dl_b).
    pub k: DVector<f64>,
    /// Hardening matrix t (p x p, symmetric positive semidefinite; zero for perfect plasticity).
    pub t: DMatrix<f64>,
    /// Conditions whose complementarity variable is a *total* quantity (the contact opening):
    /// z = accumulated + dl (so that a contact that opened can close again: an incremental opening would grab in mid-air).
    pub total: Vec<bool>,
    /// Accumulated multipliers sum dl_a (for a total condition: the current opening).
    pub accumulated: DVector<f64>,
}

/// What a point belongs to, for reporting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Integration point `gauss` of element `element`.
    Continuum {
        /// Element index.
        element: usize,
        /// Gauss point index within the element.
        gauss: usize,
    },
    /// Contact element `index` of the scene's contact list.
    Contact {
        /// Contact element index.
        index: usize,
    },
}

/// A complementarity point with its state.
#[derive(Debug, Clone)]
pub struct Point {
    /// Global dofs that B acts on.
    pub dofs: Vec<usize>,
    /// B (ns x dofs.len()): e = B u.
    pub b: DMatrix<f64>,
    /// D (ns x ns).
    pub d: DMatrix<f64>,
    /// Weight w (area times quadrature weight; 1 for a contact, whose D carries the length).
    pub weight: f64,
    /// Current stress (or contact force) s.
    pub stress: DVector<f64>,
    /// Linear conditions, if the point can yield or slip.
    pub law: Option<Law>,
    /// What the point belongs to.
    pub origin: Origin,
    /// Position (m).
    pub position: [f64; 2],
}

impl Point {
    /// A linear elastic point with one strain component e = b . u over `dofs` and s = k e, weight
    /// 1, without a law: a spring between two dofs (b = (-1, 1)) or from one dof to the ground
    /// (b = (1)), the one-line models of the unit tests.
    pub fn spring(dofs: Vec<usize>, b: &[f64], k: f64) -> Point {
        Point {
            b: DMatrix::from_row_slice(1, b.len(), b),
            dofs,
            d: DMatrix::from_element(1, 1, k),
            weight: 1.0,
            stress: DVector::zeros(1),
            law: None,
            origin: Origin::Continuum {
                element: 0,
                gauss: 0,
            },
            position: [0.0, 0.0],
        }
    }

    /// Number of conditions the point emits.
    pub fn conditions(&self) -> usize {
        self.law.as_ref().map_or(0, |l| l.a.nrows())
    }

    /// Local values of a global vector on the point's dofs.
    pub fn gather(&self, u: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.dofs.len(), self.dofs.iter().map(|&i| u[i]))
    }

    /// The point's stiffness w B^T D B (dofs x dofs).
    pub fn stiffness(&self) -> DMatrix<f64> {
        self.stiffness_with(&self.d)
    }

    /// w B^T D' B for another material matrix D' (e.g. a consistent tangent).
    pub fn stiffness_with(&self, d: &DMatrix<f64>) -> DMatrix<f64> {
        self.b.transpose() * d * &self.b * self.weight
    }

    /// Adds w B^T s to the global internal force vector (the stress term of the virtual work
    /// equation, paper eq. 27-28).
    pub fn add_internal_force(&self, f: &mut [f64]) {
        self.add_internal_force_of(&self.stress, f);
    }

    /// Adds w B^T s for a stress s other than the stored one (e.g. a Newton iterate's).
    pub fn add_internal_force_of(&self, stress: &DVector<f64>, f: &mut [f64]) {
        let fl = self.b.transpose() * stress * self.weight;
        for (k, &i) in self.dofs.iter().enumerate() {
            f[i] += fl[k];
        }
    }

    /// Condition values f_a(s) = a_a . s - k_a at the current state.
    pub fn yield_values(&self) -> Option<DVector<f64>> {
        self.law.as_ref().map(|l| &l.a * &self.stress - &l.k)
    }

    /// The condition blocks of this point (eq. 42-43): C rows w a D B, Phi columns w B^T D b^T,
    /// U = w (a D b^T + t), d = -w f^0, and the shift of total conditions (a, b: p x ns).
    pub fn emit(&self) -> Option<PointBlock> {
        let law = self.law.as_ref()?;
        let w = self.weight;
        let ad = &law.a * &self.d; // p x ns
        let c = &ad * &self.b * w; // p x nd
        let phi = (&law.b * &self.d * &self.b).transpose() * w; // nd x p
        let u = (&ad * law.b.transpose() + &law.t) * w;
        let f0 = &law.a * &self.stress - &law.k;
        let d = -f0 * w;
        let shift = DVector::from_iterator(
            law.total.len(),
            law.total
                .iter()
                .zip(law.accumulated.iter())
                .map(|(&t, &acc)| if t { acc } else { 0.0 }),
        );
        Some(PointBlock {
            c,
            phi,
            u,
            d,
            shift,
        })
    }

    /// The stress after a step, s + D (B du - sum b dl), without changing the state (eq. 7 and
    /// 12-13: the elastic part of the strain increment, the plastic part from the flow of eq. 6
    /// and 11).
    pub fn stress_after(&self, du: &[f64], dl: Option<&DVector<f64>>) -> DVector<f64> {
        let mut e = &self.b * self.gather(du);
        if let (Some(law), Some(dl)) = (self.law.as_ref(), dl) {
            e -= law.b.transpose() * dl;
        }
        &self.stress + &self.d * e
    }

    /// The worst violation of the point's conditions by a state: max_a (a_a . s - k_a) / (|k_a| +
    /// |a_a|_1 max(|s|_inf, `stress_scale`)) for a stress s and right-hand sides k (eq. 2 and 15,
    /// on the stress they give, not on the increment's terms); None without a law.
    pub fn condition_excess(
        &self,
        s: &DVector<f64>,
        k: &DVector<f64>,
        stress_scale: f64,
    ) -> Option<f64> {
        let law = self.law.as_ref()?;
        let level = s.amax().max(stress_scale);
        let f = &law.a * s - k;
        Some(
            f.iter()
                .zip(law.a.row_iter())
                .zip(k.iter())
                .map(|((f, a), k)| f / (k.abs() + a.abs().sum() * level + f64::MIN_POSITIVE))
                .fold(f64::NEG_INFINITY, worst),
        )
    }

    /// Applies the step: ds = D (B du - sum b dl), k += t dl, accumulated += dl.
    pub fn update(&mut self, du: &[f64], dl: Option<&DVector<f64>>) {
        self.stress = self.stress_after(du, dl);
        if let (Some(law), Some(dl)) = (self.law.as_mut(), dl) {
            law.k += &law.t * dl;
            law.accumulated += dl;
        }
    }

    /// For a continuum point with a yield law: whether the out-of-plane stress
    /// s_z = nu (s_x + s_y) lies between the in-plane principal stresses, where the in-plane
    /// Mohr-Coulomb criterion of the planes equals the 3D one. Plane strain keeps e_z = 0, and the
    /// flow (b, no z component) leaves e_z^p = 0, so s_z = nu (s_x + s_y) elastically and
    /// plastically; nu = D_01 / (D_00 + D_01) of the plane-strain D (lambda / (2 (lambda + mu))).
    /// The bounds have a slack of 1e-12 of the stress magnitude (round-off of a point at a
    /// hydrostatic state). None for contact points and points without a law.
    pub fn out_of_plane_is_intermediate(&self) -> Option<bool> {
        if !matches!(self.origin, Origin::Continuum { .. }) || self.law.is_none() {
            return None;
        }
        let s = &self.stress;
        let nu = self.d[(0, 1)] / (self.d[(0, 0)] + self.d[(0, 1)]);
        let (mean, r) = (
            0.5 * (s[0] + s[1]),
            (0.25 * (s[0] - s[1]).powi(2) + s[2] * s[2]).sqrt(),
        );
        let sz = nu * (s[0] + s[1]);
        let slack = 1e-12 * (mean.abs() + r);
        Some(mean - r - slack <= sz && sz <= mean + r + slack)
    }
}

/// The larger of two excesses, NaN if either is: a state that is NaN anywhere is no state.
pub(crate) fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The dense blocks one point contributes to the condition system.
#[derive(Debug, Clone)]
pub struct PointBlock {
    /// C rows (p x nd) on the point's dofs.
    pub c: DMatrix<f64>,
    /// Phi columns (nd x p) on the point's dofs.
    pub phi: DMatrix<f64>,
    /// U block (p x p).
    pub u: DMatrix<f64>,
    /// d = -w f^0 (p).
    pub d: DVector<f64>,
    /// Shift of total conditions (p): z = dl + shift.
    pub shift: DVector<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example of a point that the in-plane criterion misjudges: s_x = s_y = -1, nu = 0.25
    /// gives s_z = -0.5 above both in-plane principal stresses (-1, -1), so the Tresca circle in
    /// the plane (radius 0 < c = 0.2) says elastic while 3D Tresca has (s_z - s_min) / 2 = 0.25
    /// > c. A shear state s = (-1, -1, 0.6) has principal -0.4 and -1.6 around s_z = -0.5.
    #[test]
    fn out_of_plane_stress_is_flagged_outside_the_in_plane_range() {
        let d = crate::element::plane_strain_d(1.0, 0.25);
        let point = |s: [f64; 3]| Point {
            dofs: vec![],
            b: DMatrix::zeros(3, 0),
            d: DMatrix::from_fn(3, 3, |i, j| d[(i, j)]),
            weight: 1.0,
            stress: DVector::from_row_slice(&s),
            law: Some(
                crate::material::MohrCoulomb {
                    cohesion: 0.2,
                    friction_angle: 0.0,
                    dilatancy_factor: 1.0,
                    planes: 24,
                    polygon: crate::material::Polygon::Inscribed,
                    hardening: 0.0,
                }
                .law(),
            ),
            origin: Origin::Continuum {
                element: 0,
                gauss: 0,
            },
            position: [0.0, 0.0],
        };
        assert_eq!(
            point([-1.0, -1.0, 0.0]).out_of_plane_is_intermediate(),
            Some(false)
        );
        assert_eq!(
            point([-1.0, -1.0, 0.6]).out_of_plane_is_intermediate(),
            Some(true)
        );
        let mut no_law = point([-1.0, -1.0, 0.0]);
        no_law.law = None;
        assert_eq!(no_law.out_of_plane_is_intermediate(), None);
    }

    /// A 1D bar point: e = u, D = E, one condition s <= k (associated). Hand values:
    /// C = w E, Phi = w E, U = w E, d = -w (s - k).
    #[test]
    fn one_dimensional_blocks_by_hand() {
        let p = Point {
            dofs: vec![0],
            b: DMatrix::from_element(1, 1, 1.0),
            d: DMatrix::from_element(1, 1, 10.0),
            weight: 2.0,
            stress: DVector::from_element(1, 3.0),
            law: Some(Law {
                a: DMatrix::from_element(1, 1, 1.0),
                b: DMatrix::from_element(1, 1, 1.0),
                k: DVector::from_element(1, 5.0),
                t: DMatrix::zeros(1, 1),
                total: vec![false],
                accumulated: DVector::zeros(1),
            }),
            origin: Origin::Contact { index: 0 },
            position: [0.0, 0.0],
        };
        let blk = p.emit().unwrap();
        assert_eq!(blk.c[(0, 0)], 20.0);
        assert_eq!(blk.phi[(0, 0)], 20.0);
        assert_eq!(blk.u[(0, 0)], 20.0);
        assert_eq!(blk.d[0], 4.0); // -2 * (3 - 5)
                                   // Step: du = 0.5, dl = 0.3 -> ds = 10 (0.5 - 0.3) = 2
        let mut p = p;
        p.update(&[0.5], Some(&DVector::from_element(1, 0.3)));
        assert!((p.stress[0] - 5.0).abs() < 1e-14);
    }

    /// A frictional contact (mu = 0.3, conditions P_t + mu P_n, -P_t + mu P_n, P_n <= 0) with
    /// (P_t, P_n) = (2, -5) exceeds the first by 2 - 1.5 = 0.5, on |a|_1 = 1.3 times the larger
    /// of |P|_inf = 5 and the scale: 0.5 / 6.5, and 0.5 / 13 on a scale of 10. A sticking state
    /// (1, -5) has the worst condition 1 - 1.5 over 6.5 (a negative excess is slack), and a NaN
    /// stress gives NaN, not the largest of the numbers.
    #[test]
    fn condition_excess_by_hand() {
        let c = crate::contact::ContactElement {
            dofs: (0, 1),
            counterpart: crate::contact::Counterpart::Ground,
            normal: [0.0, 1.0],
            length: 1.0,
            normal_stiffness: 1.0,
            tangential_stiffness: 1.0,
            friction: 0.3,
            clearance: 0.0,
            position: [0.0, 0.0],
        }
        .point(0);
        let k = DVector::zeros(3);
        let at = |s: [f64; 2], scale| c.condition_excess(&DVector::from_row_slice(&s), &k, scale);
        let close = |a: Option<f64>, b: f64| (a.unwrap() - b).abs() <= 1e-15;
        assert!(close(at([2.0, -5.0], 0.0), 0.5 / 6.5));
        assert!(close(at([2.0, -5.0], 10.0), 0.5 / 13.0));
        assert!(close(at([1.0, -5.0], 0.0), (1.0 - 1.5) / 6.5));
        assert!(at([f64::NAN, -5.0], 0.0).unwrap().is_nan());
        assert!(worst(1.0, f64::NAN).is_nan() && worst(f64::NAN, 1.0).is_nan());
    }
}
