//! Materials: plane-strain elasticity, and Mohr-Coulomb plasticity linearized into p planes
//! (Sloan 1988; Tresca as phi = 0) with associated or non-associated flow (the paper's factor
//! psi, example 2) and linear isotropic hardening through the matrix t of eq. 15.

use crate::element::plane_strain_d;
use crate::point::Law;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Which polygon approximates the Mohr-Coulomb circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Polygon {
    /// Vertices on the circle (a lower bound of the strength).
    Inscribed,
    /// Sides tangent to the circle (an upper bound).
    Circumscribed,
}

/// Default number of yield planes: 24 keeps the Tresca radius error 1 - cos(pi/24) = 0.86 %
/// (inscribed) with 24 conditions per point; the bracket with the circumscribed polygon covers it.
pub const DEFAULT_PLANES: usize = 24;

/// Mohr-Coulomb plasticity in plane strain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MohrCoulomb {
    /// Cohesion c (Pa).
    pub cohesion: f64,
    /// Friction angle phi (degrees); 0 gives Tresca with shear strength c.
    #[serde(default)]
    pub friction_angle: f64,
    /// Dilatancy factor psi of the paper's example 2: tan(psi_a) = psi tan(phi); 1 = associated.
    #[serde(default = "one")]
    pub dilatancy_factor: f64,
    /// Number of planes p (>= 3).
    #[serde(default = "default_planes")]
    pub planes: usize,
    /// Inscribed or circumscribed polygon.
    #[serde(default = "default_polygon")]
    pub polygon: Polygon,
    /// Linear isotropic hardening modulus H (Pa): c = c0 + H kappa, kappa = sum dl (t of paper
    /// eq. 15: t_ab = 2 cos(phi) f H with f = cos(pi/p) for the inscribed polygon, 1 for the
    /// circumscribed). kappa is not a strain: on a Tresca face the flow b = (cos theta,
    /// -cos theta, 2 sin theta) gives the plastic engineering shear strain gamma_p = 2 kappa, so
    /// the shear yield stress rises as d tau_y / d gamma_p = f H / 2: enter twice the shear
    /// hardening modulus (over f).
    #[serde(default)]
    pub hardening: f64,
}

fn one() -> f64 {
    1.0
}
fn default_planes() -> usize {
    DEFAULT_PLANES
}
fn default_polygon() -> Polygon {
    Polygon::Inscribed
}

impl MohrCoulomb {
    /// The p linear conditions and flows (Sloan 1988):
    /// A_k sx + B_k sy + C_k txy <= E, theta_k = 2 pi k / p.
    pub fn law(&self) -> Law {
        let p = self.planes;
        let phi = self.friction_angle.to_radians();
        let psi_a = (self.dilatancy_factor * phi.tan()).atan();
        let f = match self.polygon {
            Polygon::Inscribed => (std::f64::consts::PI / p as f64).cos(),
            Polygon::Circumscribed => 1.0,
        };
        let mut a = DMatrix::zeros(p, 3);
        let mut b = DMatrix::zeros(p, 3);
        for k in 0..p {
            let th = 2.0 * std::f64::consts::PI * k as f64 / p as f64;
            let row = |s: f64| [th.cos() + s * f, s * f - th.cos(), 2.0 * th.sin()];
            for (j, v) in row(phi.sin()).into_iter().enumerate() {
                a[(k, j)] = v;
            }
            for (j, v) in row(psi_a.sin()).into_iter().enumerate() {
                b[(k, j)] = v;
            }
        }
        let e = 2.0 * self.cohesion * phi.cos() * f;
        let h = 2.0 * phi.cos() * f * self.hardening;
        Law {
            a,
            b,
            k: DVector::from_element(p, e),
            t: DMatrix::from_element(p, p, h),
            total: vec![false; p],
            accumulated: DVector::zeros(p),
        }
    }

    /// Checks the parameters, with a message naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.cohesion >= 0.0) {
            return Err(format!("cohesion must be >= 0, found {}", self.cohesion));
        }
        if !(0.0..90.0).contains(&self.friction_angle) {
            return Err(format!(
                "friction_angle must be in [0, 90) degrees, found {}",
                self.friction_angle
            ));
        }
        if !(0.0..=1.0).contains(&self.dilatancy_factor) {
            return Err(format!(
                "dilatancy_factor must be in [0, 1], found {}",
                self.dilatancy_factor
            ));
        }
        if self.planes < 3 {
            return Err(format!("planes must be >= 3, found {}", self.planes));
        }
        if !(self.hardening >= 0.0) {
            return Err(format!(
                "hardening must be >= 0 (t positive semidefinite), found {}",
                self.hardening
            ));
        }
        Ok(())
    }
}

/// An isotropic material: elastic constants and optional plasticity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson's ratio nu.
    pub poisson: f64,
    /// Mohr-Coulomb plasticity; absent for an elastic material.
    #[serde(default)]
    pub plastic: Option<MohrCoulomb>,
}

impl Material {
    /// Plane-strain D as a dense 3 x 3.
    pub fn d(&self) -> DMatrix<f64> {
        let d = plane_strain_d(self.young, self.poisson);
        DMatrix::from_fn(3, 3, |i, j| d[(i, j)])
    }

    /// Checks the parameters, with a message naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.young > 0.0) || !self.young.is_finite() {
            return Err(format!(
                "young must be a positive number, found {}",
                self.young
            ));
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(format!(
                "poisson must be in (-1, 0.5), found {}",
                self.poisson
            ));
        }
        self.plastic.as_ref().map_or(Ok(()), |p| p.validate())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mc(phi: f64, polygon: Polygon, p: usize) -> MohrCoulomb {
        MohrCoulomb {
            cohesion: 0.2,
            friction_angle: phi,
            dilatancy_factor: 1.0,
            planes: p,
            polygon,
            hardening: 0.0,
        }
    }

    /// Largest s such that the stress s * dir is inside every plane.
    fn strength(law: &Law, dir: [f64; 3]) -> f64 {
        (0..law.a.nrows())
            .filter_map(|k| {
                let g: f64 = (0..3).map(|j| law.a[(k, j)] * dir[j]).sum();
                (g > 0.0).then(|| law.k[k] / g)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn plane_strain_uniaxial_compression_matches_references() {
        // c = 0.2, phi = 40: exact 2 c cos(phi) / (1 - sin(phi)) = 0.857803; inscribed p = 24
        // side midpoint 0.837570.
        let s = strength(
            &mc(40.0, Polygon::Circumscribed, 24).law(),
            [0.0, -1.0, 0.0],
        );
        assert!((s - 0.857803).abs() < 5e-7, "{s}");
        let s = strength(&mc(40.0, Polygon::Inscribed, 24).law(), [0.0, -1.0, 0.0]);
        assert!((s - 0.837570).abs() < 5e-7, "{s}");
    }

    #[test]
    fn tresca_pure_shear_strength() {
        // phi = 0: txy <= c on a vertex direction (circumscribed touches the circle at theta = 90).
        let law = mc(0.0, Polygon::Circumscribed, 24).law();
        assert!((strength(&law, [0.0, 0.0, 1.0]) - 0.2).abs() < 1e-15);
        let law = mc(0.0, Polygon::Inscribed, 24).law();
        let s = strength(&law, [0.0, 0.0, 1.0]);
        assert!((s - 0.2 * (std::f64::consts::PI / 24.0).cos()).abs() < 1e-15);
    }

    #[test]
    fn associated_flow_equals_gradient() {
        let law = mc(30.0, Polygon::Inscribed, 12).law();
        assert!((&law.a - &law.b).abs().max() < 1e-15);
    }
}
