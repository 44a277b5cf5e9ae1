//! A posteriori certificate of an LCP solution, computed from the ORIGINAL data (M, q).
//!
//! The certificate never trusts a pivoting tableau: complementarity and feasibility are those of z
//! and of w = q + M z recomputed from the original data, and the w a solver claims (for Lemke, its
//! basis's value of q + M z) enters only through `residual`, its distance from the recomputed one.
//! Every number but `residual` is what a reader can recompute from `(M, q, z)` alone (a solution
//! returns the recomputed w, not the solver's own).
//!
//! # Scaling
//! z and w carry different units (for an LCP in plastic multipliers, w is a yield-function value and
//! z a multiplier), so raw violations are measured against a scale of their own kind:
//!
//! * `w_scale = max(|q|_inf, |M|_inf |z|_inf)` (|M|_inf is the maximal row abs-sum). This bounds
//!   every term summed in `q + M z`, so a backward-stable computation of w has errors of order
//!   `m * eps * w_scale`. For an M whose columns are formed on demand ([`super::LazyColumns`]),
//!   |M|_inf is taken over the formed columns: they include every column with z_j != 0 (formed
//!   for `q + M z` first), so the bound on the terms of `q + M z` still holds, but the scales
//!   (and so the relative values) then depend on which other columns the solve formed; the raw
//!   values (complementarity, min z, min w, residual) do not.
//! * `z_scale = max(|z|_inf, |q|_inf / |M|_inf)`: the size of z itself, or, when z = 0, the size of
//!   z that would be needed to move w by |q|_inf. One scale for all of z: where z mixes kinds (plastic
//!   multipliers are dimensionless, contact openings lengths), the relative z values depend on the
//!   length unit; the raw ones and every w value do not.
//!
//! An M applied as a product without its columns (M = U - Phi^T K^-1 Phi on the bordered basis,
//! [`super::lemke_bordered`]) has no |M|_inf to hand: [`Certificate::of_product`] takes instead
//! the terms of its own evaluation of q + M z as `w_scale` and |z|_inf as `z_scale`.
//!
//! A scale that is exactly 0 (all data zero) is replaced by 1 so that the relative values stay
//! finite; in that case every raw value is itself 0 for a correct solution.
//!
//! Both scales are homogeneous: multiplying (M, q) by any alpha > 0 leaves z unchanged and
//! multiplies w by alpha, and the relative quantities below are exactly invariant (up to rounding).

use super::LcpView;

/// Residuals of a candidate solution (z, w) of the LCP (M, q), from the original M and q.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Certificate {
    /// max_i |min(z_i, w_i)| with w = q + M z, in raw (mixed) units: 0 exactly for a complementary
    /// solution.
    pub complementarity: f64,
    /// min_i z_i (0 for m = 0).
    pub min_z: f64,
    /// min_i w_i of w = q + M z (0 for m = 0).
    pub min_w: f64,
    /// max_i |w_i - (q + M z)_i| for the w that was passed in: the solver's own value of q + M z
    /// (for Lemke, that of its final basis, refined when solved), whose distance from the
    /// recomputed one measures the rounding accumulated in the pivots.
    pub residual: f64,
    /// The w scale max(|q|_inf, |M|_inf |z|_inf), or for M applied as a product the terms of
    /// that product ([`Certificate::of_product`]; see the module documentation).
    pub w_scale: f64,
    /// The z scale max(|z|_inf, |q|_inf / |M|_inf), or |z|_inf for M applied as a product
    /// (see the module documentation).
    pub z_scale: f64,
    /// max_i |min(z_i / z_scale, w_i / w_scale)|: the scale-free complementarity (natural residual).
    pub rel_complementarity: f64,
    /// min_z / z_scale.
    pub rel_min_z: f64,
    /// min_w / w_scale.
    pub rel_min_w: f64,
    /// residual / w_scale.
    pub rel_residual: f64,
}

/// max_i sum_j |M_ij| (the induced infinity norm; over the formed columns of a lazy M).
pub fn matrix_inf_norm<'a>(lcp: impl Into<LcpView<'a>>) -> f64 {
    let lcp = lcp.into();
    let n = lcp.q.len();
    // Row sums accumulated column by column (M is column-major).
    let mut rows = vec![0.0f64; n];
    for col in (0..n).filter_map(|j| lcp.m.formed(j)) {
        for (r, x) in rows.iter_mut().zip(col) {
            *r += x.abs();
        }
    }
    rows.into_iter().fold(0.0, f64::max)
}

fn vec_inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn nonzero_or_one(s: f64) -> f64 {
    if s > 0.0 && s.is_finite() {
        s
    } else if s == 0.0 {
        1.0
    } else {
        s // NaN or inf: propagate, `holds` will then fail
    }
}

/// w = q + M z, from the original data.
pub fn recompute_w<'a>(lcp: impl Into<LcpView<'a>>, z: &[f64]) -> Vec<f64> {
    let lcp = lcp.into();
    let n = lcp.q.len();
    assert_eq!(z.len(), n, "z has the wrong length");
    let mut w = lcp.q.to_vec();
    for (j, &zj) in z.iter().enumerate() {
        if zj != 0.0 {
            for (wi, mij) in w.iter_mut().zip(lcp.m.column(j)) {
                *wi += mij * zj;
            }
        }
    }
    w
}

impl Certificate {
    /// Computes the certificate of z, and of the solver's claimed w, for the LCP `lcp`, using only
    /// the original M and q (complementarity and feasibility of z and q + M z; `residual` of w).
    ///
    /// # Panics
    /// If `z` or `w` do not have the length of `lcp.q`, or M is not square of that size.
    pub fn compute<'a>(lcp: impl Into<LcpView<'a>>, z: &[f64], w: &[f64]) -> Self {
        let lcp = lcp.into();
        let n = lcp.q.len();
        assert_eq!(lcp.m.order(), n, "M is not of the order of q");
        assert_eq!(z.len(), n, "z has the wrong length");
        assert_eq!(w.len(), n, "w has the wrong length");

        let w_exact = recompute_w(lcp, z);
        let norm_m = matrix_inf_norm(lcp);
        let qmax = vec_inf_norm(lcp.q);
        let zmax = vec_inf_norm(z);
        let w_scale = qmax.max(norm_m * zmax);
        let z_scale = if norm_m > 0.0 {
            zmax.max(qmax / norm_m)
        } else {
            zmax
        };
        Self::of_w(z, &w_exact, w, w_scale, z_scale)
    }

    /// The certificate of z from w = q + M z evaluated without forming M's columns, for
    /// an M = U - Phi^T K^-1 Phi applied as a product ([`super::lemke_bordered`]): `w_exact` is
    /// that w, and `terms` bounds the terms it summed, max(|q|_inf, max_i (|U_i| |z| +
    /// |Phi_i|^T |K^-1 Phi z|)), which is its `w_scale`: the rounding scale of that
    /// evaluation, where the dense one's is |M|_inf |z|_inf. The two are not ordered: this one
    /// is smaller when z is sparse, and larger when the terms of a row cancel (a gap between
    /// two nodes in a near-rigid motion; U close to Phi^T K^-1 Phi near collapse), where the
    /// dense columns carry the same cancellation. `z_scale` is |z|_inf, no larger than the
    /// dense max(|z|_inf, |q|_inf / |M|_inf), so the relative z values are no more lenient
    /// (with z = 0 they are 0 in both); a z made of rounding noise beside a q of much larger
    /// entries fails here where the dense certificate may pass it, and the bordered path then
    /// falls back to the dense one.
    pub fn of_product(z: &[f64], w_exact: &[f64], w: &[f64], terms: f64) -> Self {
        Self::of_w(z, w_exact, w, terms, vec_inf_norm(z))
    }

    /// The certificate from the recomputed w and the two scales (0 replaced by 1).
    fn of_w(z: &[f64], w_exact: &[f64], w: &[f64], w_scale: f64, z_scale: f64) -> Self {
        let n = z.len();
        assert_eq!(w_exact.len(), n, "the recomputed w has the wrong length");
        assert_eq!(w.len(), n, "w has the wrong length");
        let (w_scale, z_scale) = (nonzero_or_one(w_scale), nonzero_or_one(z_scale));

        let mut complementarity = 0.0f64;
        let mut rel_complementarity = 0.0f64;
        let mut residual = 0.0f64;
        let mut min_z = if n == 0 { 0.0 } else { f64::INFINITY };
        let mut min_w = min_z;
        let mut non_finite = false;
        for i in 0..n {
            let (zi, wi) = (z[i], w_exact[i]);
            non_finite |= !zi.is_finite() || !wi.is_finite() || !w[i].is_finite();
            complementarity = complementarity.max(zi.min(wi).abs());
            rel_complementarity = rel_complementarity.max((zi / z_scale).min(wi / w_scale).abs());
            residual = residual.max((w[i] - wi).abs());
            min_z = min_z.min(zi);
            min_w = min_w.min(wi);
        }
        if non_finite {
            // f64::max/min ignore NaN: make the failure visible instead.
            complementarity = f64::NAN;
            rel_complementarity = f64::NAN;
            residual = f64::NAN;
        }
        Certificate {
            complementarity,
            min_z,
            min_w,
            residual,
            w_scale,
            z_scale,
            rel_complementarity,
            rel_min_z: min_z / z_scale,
            rel_min_w: min_w / w_scale,
            rel_residual: residual / w_scale,
        }
    }

    /// The largest scale-free violation: max(rel_complementarity, rel_residual, -rel_min_z, -rel_min_w)
    /// (NaN if anything is not finite).
    pub fn worst(&self) -> f64 {
        let vals = [
            self.rel_complementarity,
            self.rel_residual,
            -self.rel_min_z,
            -self.rel_min_w,
        ];
        if vals.iter().any(|v| v.is_nan()) {
            return f64::NAN;
        }
        vals.iter().fold(0.0, |a, &v| a.max(v))
    }

    /// True when every relative violation is at most `tol` (and everything is finite):
    /// `rel_complementarity <= tol`, `rel_residual <= tol`, `rel_min_z >= -tol`, `rel_min_w >= -tol`.
    ///
    /// A backward-stable solve gives `rel_residual` and the w part of `rel_complementarity` of order
    /// `m * eps`; the z part can be larger, up to `cond(M_JJ) * m * eps` on the basic block J, when
    /// a basic z is degenerate (exactly 0 in exact arithmetic).
    pub fn holds(&self, tol: f64) -> bool {
        let w = self.worst();
        w.is_finite() && w <= tol
    }
}
