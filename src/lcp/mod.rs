//! Linear complementarity problems: find z >= 0 with w = q + M z >= 0 and z . w = 0.
//!
//! Each load increment of the paper's method is one such problem (paper eq. 45-46, 50, 61-62;
//! [`crate::reduction`] forms it). This module owns the problem type, the certificate computed
//! from the original data (never from a tableau) and the solvers.

pub mod bordered;
pub mod certificate;
pub mod crossover;
pub mod interior;
pub mod lemke;
pub mod lemke_bordered;
pub mod pdas;

pub use certificate::Certificate;
pub use lemke::{
    restart_on_ray, solve_lemke, solve_lemke_continued, solve_lemke_warm, Basis, LemkeSettings,
    RayReport,
};

use faer::Mat;
use std::cell::OnceCell;

/// An LCP (M, q): find z >= 0 such that w = q + M z >= 0 and z^T w = 0.
#[derive(Debug, Clone)]
pub struct Lcp {
    /// The square matrix M (dense, m x m).
    pub m: Mat<f64>,
    /// The vector q (length m).
    pub q: Vec<f64>,
}

/// The matrix M of an LCP, read by columns.
///
/// Lemke's method reads only the columns of the variables that enter its basis (and, warm
/// started, those of the guessed active set), so a caller whose columns are expensive forms them
/// on first use ([`LazyColumns`]); a dense [`Mat`] has them all.
pub trait Columns {
    /// The order m of M.
    fn order(&self) -> usize;
    /// Column j of M (formed now if it is not yet).
    fn column(&self, j: usize) -> &[f64];
    /// Column j if it exists without being formed: always for a dense M.
    fn formed(&self, j: usize) -> Option<&[f64]>;
}

impl Columns for Mat<f64> {
    fn order(&self) -> usize {
        self.nrows()
    }
    fn column(&self, j: usize) -> &[f64] {
        self.col_as_slice(j)
    }
    fn formed(&self, j: usize) -> Option<&[f64]> {
        Some(self.col_as_slice(j))
    }
}

/// The columns of M formed on first use by a closure and kept (column j of M from `form(j)`).
pub struct LazyColumns<'f> {
    cols: Vec<OnceCell<Vec<f64>>>,
    form: Box<dyn Fn(usize) -> Vec<f64> + 'f>,
}

impl<'f> LazyColumns<'f> {
    /// M of order n, none of its columns formed yet.
    pub fn new(n: usize, form: impl Fn(usize) -> Vec<f64> + 'f) -> Self {
        LazyColumns {
            cols: (0..n).map(|_| OnceCell::new()).collect(),
            form: Box::new(form),
        }
    }

    /// Number of columns formed so far.
    pub fn formed_count(&self) -> usize {
        self.cols.iter().filter(|c| c.get().is_some()).count()
    }

    /// M in full (the columns not yet formed are formed now).
    pub fn to_dense(&self) -> Mat<f64> {
        let n = self.cols.len();
        Mat::from_fn(n, n, |i, j| self.column(j)[i])
    }
}

impl Columns for LazyColumns<'_> {
    fn order(&self) -> usize {
        self.cols.len()
    }
    fn column(&self, j: usize) -> &[f64] {
        self.cols[j].get_or_init(|| (self.form)(j))
    }
    fn formed(&self, j: usize) -> Option<&[f64]> {
        self.cols[j].get().map(Vec::as_slice)
    }
}

/// An LCP (M, q) whose M is read through [`Columns`]: what the solvers and the certificate take
/// (an `&Lcp` converts into it).
#[derive(Clone, Copy)]
pub struct LcpView<'a> {
    /// The matrix M.
    pub m: &'a dyn Columns,
    /// The vector q (length m).
    pub q: &'a [f64],
}

impl<'a> From<&'a Lcp> for LcpView<'a> {
    /// # Panics
    /// If M is not square.
    fn from(lcp: &'a Lcp) -> Self {
        assert_eq!(lcp.m.nrows(), lcp.m.ncols(), "M is not square");
        LcpView {
            m: &lcp.m,
            q: &lcp.q,
        }
    }
}

/// How a complementarity solve ended. Callers must handle every variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LcpStatus {
    /// A complementary solution was found (the artificial variable left the basis).
    Solved,
    /// Lemke's algorithm ended on a secondary ray: for copositive-plus M (every PSD M) this proves
    /// that no feasible point exists; for other M it is only a failure of the method.
    RayTermination,
    /// The pivot limit was reached before a solution or a ray.
    PivotLimit,
    /// A pivot was zero or not finite, a non-finite number appeared, or the final certificate
    /// failed at [`crate::lcp::lemke::ACCEPT_TOLERANCE`] (the basis was solved, the point it gives
    /// is not a solution to that accuracy). (Entries too small to pivot on are left out of the
    /// ratio test, which can end the path on a ray instead.)
    NumericalBreakdown,
}

/// Relative level below which an eigenvalue of (M + M^T) / 2 counts as negative: an eigenvalue
/// under -1e-6 max|lambda| is far beyond the rounding with which M = U - C K^-1 Phi is formed
/// (about eps cond(K) relative, below 1e-8 on our meshes: associated M is PSD up to that), and far
/// above the negative eigenvalues that non-associated flow and friction produce (measured
/// -1.4e-3 .. -1.9e-5 of the largest).
pub const PSD_TOLERANCE: f64 = 1e-6;

/// Largest LCP whose symmetric-part spectrum is computed after a ray (a dense eigensolve,
/// O(m^3): about a second at this size).
pub const SPECTRUM_MAX_CONDITIONS: usize = 2000;

/// The extreme eigenvalues of the symmetric part (M + M^T) / 2 of an LCP matrix.
///
/// A positive semidefinite M is copositive-plus, and for copositive-plus M Lemke's secondary ray
/// (with any covering vector d > 0) proves that the LCP has no solution (Cottle, Pang & Stone
/// 1992, Thm. 4.4.13). A negative eigenvalue (`negative > 0`) means M is not PSD: non-associated
/// flow or friction can make it so, and then a ray proves nothing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SymmetricSpectrum {
    /// Smallest eigenvalue.
    pub min: f64,
    /// Largest eigenvalue.
    pub max: f64,
    /// Eigenvalues below -[`PSD_TOLERANCE`] max|lambda|.
    pub negative: usize,
}

impl SymmetricSpectrum {
    /// The spectrum of (M + M^T) / 2, or `None` for an empty or non-finite M or one larger than
    /// [`SPECTRUM_MAX_CONDITIONS`].
    /// Every column of a [`LazyColumns`] M is formed for it.
    pub fn of(m: &dyn Columns) -> Option<Self> {
        let n = m.order();
        if n == 0 || n > SPECTRUM_MAX_CONDITIONS {
            return None;
        }
        let sym = Mat::from_fn(n, n, |i, j| 0.5 * (m.column(j)[i] + m.column(i)[j]));
        let ev = sym.self_adjoint_eigenvalues(faer::Side::Lower).ok()?;
        let (min, max) = ev
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| {
                (a.min(e), b.max(e))
            });
        if !min.is_finite() || !max.is_finite() {
            return None;
        }
        let tol = PSD_TOLERANCE * min.abs().max(max.abs());
        let negative = ev.iter().filter(|&&e| e < -tol).count();
        Some(SymmetricSpectrum { min, max, negative })
    }

    /// M is positive semidefinite up to [`PSD_TOLERANCE`].
    pub fn is_psd(&self) -> bool {
        self.negative == 0
    }
}

/// The result of a complementarity solve.
#[derive(Debug, Clone)]
pub struct LcpSolution {
    /// The unknowns z (length m); meaningful only when `status == Solved`.
    pub z: Vec<f64>,
    /// w = q + M z, recomputed from the original M and q.
    pub w: Vec<f64>,
    /// How the solve ended.
    pub status: LcpStatus,
    /// Number of basis exchanges (pivots), the initial artificial pivot included.
    pub pivots: usize,
    /// Residuals computed from the original M and q.
    pub certificate: Certificate,
    /// Lemke's final basis when it solved (what a later screening pass continues from), else
    /// None.
    pub basis: Option<lemke::Basis>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand example: M = [[2, 3], [-1, 2]] has symmetric part [[2, 1], [1, 2]], eigenvalues 1 and
    /// 3 (PSD although M is not symmetric); [[1, 3], [3, 1]] has eigenvalues -2 and 4.
    #[test]
    fn symmetric_spectrum_hand_examples() {
        let a = Mat::from_fn(2, 2, |i, j| [[2.0, 3.0], [-1.0, 2.0]][i][j]);
        let s = SymmetricSpectrum::of(&a).unwrap();
        assert!((s.min - 1.0).abs() < 1e-14 && (s.max - 3.0).abs() < 1e-14);
        assert_eq!(s.negative, 0);
        let b = Mat::from_fn(2, 2, |i, j| [[1.0, 3.0], [3.0, 1.0]][i][j]);
        let s = SymmetricSpectrum::of(&b).unwrap();
        assert!((s.min + 2.0).abs() < 1e-14 && (s.max - 4.0).abs() < 1e-14);
        assert_eq!(s.negative, 1);
        // A PSD rank-deficient matrix: the zero eigenvalue is not counted as negative.
        let c = Mat::from_fn(2, 2, |_, _| 1.0);
        assert_eq!(SymmetricSpectrum::of(&c).unwrap().negative, 0);
        assert!(SymmetricSpectrum::of(&Mat::<f64>::zeros(0, 0)).is_none());
    }
}
