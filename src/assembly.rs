//! The dof map, the stiffness K (assembled once from per-point matrices, factorized once with
//! faer's sparse Cholesky; a Newton tangent is assembled on K's sparsity and symbolic
//! factorization, a nonsymmetric one factored by sparse LU) and the condition system C, Phi, U,
//! d of one increment (paper eq. 42-46).

use crate::point::Point;
use faer::prelude::*;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use nalgebra::DMatrix;
use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

/// Global dofs split into free ones (unknowns) and constrained ones (prescribed).
#[derive(Debug, Clone)]
pub struct DofMap {
    /// For each global dof, its index among the free dofs, or `None` when it is constrained.
    pub free: Vec<Option<usize>>,
    /// Number of free dofs.
    pub nfree: usize,
}

impl DofMap {
    /// A map with the given dofs constrained.
    pub fn new(ndof: usize, constrained: &[usize]) -> Self {
        let mut is_c = vec![false; ndof];
        for &c in constrained {
            is_c[c] = true;
        }
        let mut nfree = 0;
        let free = is_c
            .iter()
            .map(|&c| {
                if c {
                    None
                } else {
                    nfree += 1;
                    Some(nfree - 1)
                }
            })
            .collect();
        DofMap { free, nfree }
    }

    /// The entries of a sparse vector over the global dofs (a column of Phi, a row of C) that
    /// lie on free dofs, as (free index, value).
    pub fn on_free<'a>(&'a self, v: &'a [(usize, f64)]) -> impl Iterator<Item = (usize, f64)> + 'a {
        v.iter().filter_map(|&(g, x)| self.free[g].map(|f| (f, x)))
    }

    /// Restricts a global vector to the free dofs.
    pub fn restrict(&self, v: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; self.nfree];
        for (g, f) in self.free.iter().enumerate() {
            if let Some(f) = f {
                r[*f] = v[g];
            }
        }
        r
    }

    /// Extends a free vector to the global dofs with `fill` on the constrained ones.
    pub fn extend(&self, vf: &[f64], fill: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .enumerate()
            .map(|(g, f)| f.map_or(fill[g], |f| vf[f]))
            .collect()
    }
}

/// Why the stiffness could not be factorized.
#[derive(Debug, thiserror::Error)]
pub enum StiffnessError {
    /// K is not positive definite on the free dofs: a rigid-body mode is not restrained.
    #[error("the stiffness is not positive definite on the free dofs: the model has an unrestrained rigid-body mode (add supports, or contact elements that carry it) [{0}]")]
    NotPositiveDefinite(String),
    /// A nonsymmetric matrix ([`Stiffness::reassemble`]) is singular.
    #[error("the matrix is singular on the free dofs [{0}]")]
    Singular(String),
    /// No free dofs.
    #[error("the model has no free degrees of freedom")]
    Empty,
    /// faer could not allocate the sparse matrix or its symbolic factorization (the only error
    /// of these steps: the indices are in range by construction).
    #[error("out of memory building the sparse stiffness on the free dofs [{0}]")]
    OutOfMemory(String),
}

/// The factor of K: Cholesky for a symmetric K, LU for a nonsymmetric one.
enum Factor {
    Llt(Llt<usize, f64>),
    Lu(Box<Lu<usize, f64>>),
}

/// K on the free dofs with its factor: Cholesky (symbolic once, numeric once), or the sparse LU
/// of a nonsymmetric Newton tangent ([`Stiffness::reassemble`]).
pub struct Stiffness {
    /// The dof map.
    pub map: DofMap,
    /// K_ff, both triangles stored.
    pub k: SparseColMat<usize, f64>,
    factor: Factor,
    /// The sparsity of K_ff and its symbolic factorizations, shared with every matrix assembled
    /// on the same points ([`Stiffness::reassemble`]).
    pattern: Arc<Pattern>,
}

/// The sparsity of sum_i ke_i over a set of points on a dof map (both triangles, one entry per
/// pair of free dofs of a point), the order in which the points' entries are summed into its
/// values, and its symbolic factorizations (Cholesky at once, LU when first asked for). It
/// depends only on the points' dofs, so a Newton tangent on the same points reuses it: no
/// triplet sort and no fill-reducing ordering per iteration. It costs one index per free-dof
/// pair of every point (the argsort) besides the symbolic factors, whether or not a tangent is
/// ever assembled.
struct Pattern {
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    llt: SymbolicLlt<usize>,
    lu: OnceLock<SymbolicLu<usize>>,
    order: OnceLock<Vec<usize>>,
}

/// The free-dof pairs of a point's matrix in the order of assembly: (a, b) its local dofs and
/// (fa, fb) their free indices.
fn free_pairs<'a>(
    p: &'a Point,
    map: &'a DofMap,
) -> impl Iterator<Item = ((usize, usize), Pair<usize, usize>)> + 'a {
    let free = |(a, &g): (usize, &usize)| map.free[g].map(|f| (a, f));
    p.dofs
        .iter()
        .enumerate()
        .filter_map(free)
        .flat_map(move |(a, fa)| {
            p.dofs
                .iter()
                .enumerate()
                .filter_map(free)
                .map(move |(b, fb)| ((a, b), Pair::new(fa, fb)))
        })
}

/// The entries ke(i, point_i)(a, b) over the free-dof pairs of every point, in the order of
/// the pattern's pairs ([`free_pairs`]; duplicates are summed by the pattern).
fn entries<'a>(
    points: &'a [Point],
    map: &DofMap,
    ke: impl Fn(usize, &'a Point) -> Cow<'a, DMatrix<f64>>,
) -> Vec<f64> {
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let ke = ke(i, p);
        out.extend(free_pairs(p, map).map(|((a, b), _)| ke[(a, b)]));
    }
    out
}

impl Pattern {
    /// The pattern of the points on the map, with its symbolic Cholesky.
    fn new(points: &[Point], map: &DofMap) -> Result<Self, StiffnessError> {
        if map.nfree == 0 {
            return Err(StiffnessError::Empty);
        }
        let n = map.nfree;
        let pairs: Vec<Pair<usize, usize>> = points
            .iter()
            .flat_map(|p| free_pairs(p, map).map(|(_, pair)| pair))
            .collect();
        let oom = |e: String| StiffnessError::OutOfMemory(e);
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .map_err(|e| oom(format!("{e:?}")))?;
        let llt = SymbolicLlt::try_new(symbolic.as_ref(), Side::Lower)
            .map_err(|e| oom(format!("{e:?}")))?;
        Ok(Pattern {
            symbolic,
            argsort,
            llt,
            lu: OnceLock::new(),
            order: OnceLock::new(),
        })
    }

    /// The matrix with these summed entries ([`entries`]): the one `try_new_from_triplets`
    /// builds from the same triplets, bit for bit. Fails only when out of memory.
    fn matrix(&self, entries: &[f64]) -> Result<SparseColMat<usize, f64>, StiffnessError> {
        SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, entries)
            .map_err(|e| StiffnessError::OutOfMemory(format!("{e:?}")))
    }

    /// K's fill-reducing order (AMD, position to dof), made on first use (the one `llt` holds,
    /// with the same defaults: faer's `SymbolicLlt` does not give it out).
    fn order(&self) -> Result<&[usize], StiffnessError> {
        if let Some(o) = self.order.get() {
            return Ok(o);
        }
        let s = factorize_symbolic_cholesky(
            self.symbolic.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| StiffnessError::OutOfMemory(format!("{e:?}")))?;
        let order = s.perm().map_or_else(
            || (0..self.symbolic.nrows()).collect(),
            |p| p.arrays().0.to_vec(),
        );
        Ok(self.order.get_or_init(|| order))
    }

    /// The symbolic LU, made on first use.
    fn lu(&self) -> Result<SymbolicLu<usize>, StiffnessError> {
        if let Some(s) = self.lu.get() {
            return Ok(s.clone());
        }
        let s = SymbolicLu::try_new(self.symbolic.as_ref())
            .map_err(|e| StiffnessError::OutOfMemory(format!("{e:?}")))?;
        Ok(self.lu.get_or_init(|| s).clone())
    }
}

impl Stiffness {
    /// Assembles K_ff = sum w B^T D B over the points and factorizes it.
    pub fn assemble(points: &[Point], map: DofMap) -> Result<Self, StiffnessError> {
        let pattern = Arc::new(Pattern::new(points, &map)?);
        Self::factorize(pattern, map, points, |_, p| Cow::Owned(p.stiffness()), true)
    }

    /// Assembles and factorizes sum_i ke(i, point_i) over the points K was assembled from, each
    /// a matrix on the point's dofs (e.g. a tangent w B^T D_t B, [`crate::newton`]), on K's map
    /// and with K's sparsity and symbolic factorizations: Cholesky when the matrices are
    /// `symmetric`, else faer's sparse LU with partial pivoting (the consistent tangent of
    /// non-associated flow or friction).
    ///
    /// `points` must be those K was assembled from (the Newton path passes
    /// `Analysis::model.points`): the entries are summed into K's pattern in K's order.
    ///
    /// # Panics
    /// If `points` have another number of free-dof pairs than K's points (faer's check).
    pub fn reassemble<'a>(
        &self,
        points: &'a [Point],
        ke: impl Fn(usize, &'a Point) -> Cow<'a, DMatrix<f64>>,
        symmetric: bool,
    ) -> Result<Self, StiffnessError> {
        Self::factorize(
            self.pattern.clone(),
            self.map.clone(),
            points,
            ke,
            symmetric,
        )
    }

    fn factorize<'a>(
        pattern: Arc<Pattern>,
        map: DofMap,
        points: &'a [Point],
        ke: impl Fn(usize, &'a Point) -> Cow<'a, DMatrix<f64>>,
        symmetric: bool,
    ) -> Result<Self, StiffnessError> {
        let k = pattern.matrix(&entries(points, &map, ke))?;
        let factor = if symmetric {
            Factor::Llt(
                Llt::try_new_with_symbolic(pattern.llt.clone(), k.as_ref(), Side::Lower)
                    .map_err(|e| StiffnessError::NotPositiveDefinite(format!("{e:?}")))?,
            )
        } else {
            Factor::Lu(Box::new(
                Lu::try_new_with_symbolic(pattern.lu()?, k.as_ref())
                    .map_err(|e| StiffnessError::Singular(format!("{e:?}")))?,
            ))
        };
        Ok(Stiffness {
            map,
            k,
            factor,
            pattern,
        })
    }

    /// K's fill-reducing order (AMD): the free dof at each position of the elimination,
    /// computed on first use and kept. [`crate::lcp::bordered`] eliminates the conditions that
    /// border K first and K's dofs in this order after them.
    pub fn fill_order(&self) -> Result<&[usize], StiffnessError> {
        self.pattern.order()
    }

    /// Solves K X = B in place for a block of right-hand sides (columns of `rhs`).
    pub fn solve_in_place(&self, rhs: &mut Mat<f64>) {
        match &self.factor {
            Factor::Llt(f) => f.solve_in_place(rhs.as_mut()),
            Factor::Lu(f) => f.solve_in_place(rhs.as_mut()),
        }
    }

    /// Solves K x = b for one right-hand side, with one step of iterative refinement
    /// (x += K^-1 (b - K x)): on strongly graded meshes with stiff contact springs the backward
    /// error of the factor alone leaves a force imbalance of order 1e-10 |b|.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let mut m = Mat::from_fn(n, 1, |i, _| b[i]);
        self.solve_in_place(&mut m);
        let mut x: Vec<f64> = (0..n).map(|i| m[(i, 0)]).collect();
        let kx = self.apply(&x);
        let mut r = Mat::from_fn(n, 1, |i, _| b[i] - kx[i]);
        self.solve_in_place(&mut r);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += r[(i, 0)];
        }
        x
    }

    /// Solves K^T x = b (the same as [`Stiffness::solve`] for a symmetric K, without
    /// refinement): what a condition estimate of a nonsymmetric K needs.
    pub fn solve_transpose(&self, b: &[f64]) -> Vec<f64> {
        let mut m = Mat::from_fn(b.len(), 1, |i, _| b[i]);
        match &self.factor {
            Factor::Llt(f) => f.solve_in_place(m.as_mut()),
            Factor::Lu(f) => f.solve_transpose_in_place(m.as_mut()),
        }
        (0..b.len()).map(|i| m[(i, 0)]).collect()
    }

    /// y = K x on the free dofs.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let k = self.k.as_ref();
        let (cp, ri, v) = (k.col_ptr(), k.row_idx(), k.val());
        let mut y = vec![0.0; x.len()];
        for j in 0..x.len() {
            for p in cp[j]..cp[j + 1] {
                y[ri[p]] += v[p] * x[j];
            }
        }
        y
    }
}

/// f += sum_i ke(i, point_i) u_i over the points, u_i the values of the global vector u on point
/// i's dofs (e.g. K du_c for prescribed increments du_c); points where u_i = 0 are skipped.
pub fn add_products<'a>(
    points: &'a [Point],
    ke: impl Fn(usize, &'a Point) -> Cow<'a, DMatrix<f64>>,
    u: &[f64],
    f: &mut [f64],
) {
    for (i, p) in points.iter().enumerate() {
        let ul = p.gather(u);
        if ul.iter().all(|&x| x == 0.0) {
            continue;
        }
        let ku = ke(i, p).as_ref() * ul;
        for (k, &g) in p.dofs.iter().enumerate() {
            f[g] += ku[k];
        }
    }
}

/// A sparse vector over global dofs.
pub type SparseVec = Vec<(usize, f64)>;

/// The condition system of one increment (eq. 43-46): rows of C, columns of Phi, the
/// block-diagonal U, d, and the shift of total conditions; conditions come in blocks, one block
/// per emitting point.
#[derive(Debug, Clone, Default)]
pub struct Conditions {
    /// C rows over global dofs.
    pub c: Vec<SparseVec>,
    /// Phi columns over global dofs.
    pub phi: Vec<SparseVec>,
    /// d (with the prescribed-displacement term -C_c du_c already included).
    pub d: Vec<f64>,
    /// z = dl + shift (nonzero for total conditions only).
    pub shift: Vec<f64>,
    /// The blocks: condition range and U block (row-major, len x len), with the emitter's index.
    pub blocks: Vec<ConditionBlock>,
}

/// One emitter's conditions.
#[derive(Debug, Clone)]
pub struct ConditionBlock {
    /// First condition index.
    pub start: usize,
    /// Number of conditions.
    pub len: usize,
    /// U block, row-major.
    pub u: Vec<f64>,
    /// Index of the emitter (a point, or an exact contact after the points).
    pub owner: usize,
}

impl Conditions {
    /// Number of conditions.
    pub fn len(&self) -> usize {
        self.d.len()
    }

    /// True when there are no conditions.
    pub fn is_empty(&self) -> bool {
        self.d.is_empty()
    }

    /// Appends a block of conditions on the given dofs: C (p x nd, row-major by closure), Phi (nd x p).
    #[allow(clippy::too_many_arguments)]
    pub fn push_block(
        &mut self,
        owner: usize,
        dofs: &[usize],
        c: impl Fn(usize, usize) -> f64,
        phi: impl Fn(usize, usize) -> f64,
        u: Vec<f64>,
        d: &[f64],
        shift: &[f64],
    ) {
        let p = d.len();
        let start = self.len();
        for a in 0..p {
            self.c.push(
                dofs.iter()
                    .enumerate()
                    .map(|(k, &g)| (g, c(a, k)))
                    .collect(),
            );
            self.phi.push(
                dofs.iter()
                    .enumerate()
                    .map(|(k, &g)| (g, phi(k, a)))
                    .collect(),
            );
        }
        self.d.extend_from_slice(d);
        self.shift.extend_from_slice(shift);
        self.blocks.push(ConditionBlock {
            start,
            len: p,
            u,
            owner,
        });
    }

    /// Emits the conditions of every point with a law (eq. 42).
    pub fn from_points(points: &[Point]) -> Self {
        let mut cs = Conditions::default();
        for (i, p) in points.iter().enumerate() {
            if let Some(b) = p.emit() {
                let p_len = b.d.len();
                let u = (0..p_len * p_len)
                    .map(|k| b.u[(k / p_len, k % p_len)])
                    .collect();
                cs.push_block(
                    i,
                    &p.dofs,
                    |a, k| b.c[(a, k)],
                    |k, a| b.phi[(k, a)],
                    u,
                    b.d.as_slice(),
                    b.shift.as_slice(),
                );
            }
        }
        cs
    }

    /// d <- d - C du_c for prescribed increments du_c on the constrained dofs.
    pub fn apply_prescribed(&mut self, map: &DofMap, du_c: &[f64]) {
        for (row, d) in self.c.iter().zip(self.d.iter_mut()) {
            for &(g, v) in row {
                if map.free[g].is_none() {
                    *d -= v * du_c[g];
                }
            }
        }
    }

    /// U_ij for i, j in the same block (0 otherwise); `block_of` maps a condition to its block.
    pub fn u_entry(&self, block_of: &[usize], i: usize, j: usize) -> f64 {
        let b = &self.blocks[block_of[i]];
        if block_of[j] != block_of[i] {
            return 0.0;
        }
        b.u[(i - b.start) * b.len + (j - b.start)]
    }

    /// The block index of every condition.
    pub fn block_index(&self) -> Vec<usize> {
        let mut idx = vec![0; self.len()];
        for (bi, b) in self.blocks.iter().enumerate() {
            idx[b.start..b.start + b.len].fill(bi);
        }
        idx
    }
}

/// Dot product of a sparse global row with a free-dof vector.
pub fn dot_free(row: &SparseVec, map: &DofMap, x: &[f64]) -> f64 {
    map.on_free(row).map(|(f, v)| v * x[f]).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two 1D springs, dof 0 grounded and 0-1: K = [[2k, -k], [-k, k]] with k = 3.
    fn springs() -> Vec<Point> {
        vec![
            Point::spring(vec![0], &[1.0], 3.0),
            Point::spring(vec![0, 1], &[-1.0, 1.0], 3.0),
        ]
    }

    /// K's columns K e_0, K e_1, one after the other.
    fn dense(s: &Stiffness) -> Vec<f64> {
        [[1.0, 0.0], [0.0, 1.0]]
            .iter()
            .flat_map(|e| s.apply(e))
            .collect()
    }

    /// A matrix reassembled on K's pattern is K's own (same entries, same solve); a tangent
    /// that halves the second spring gives [[4.5, -1.5], [-1.5, 1.5]] by hand, solved by
    /// Cholesky and by LU alike: x = K_t^-1 (1, 0) = (1/3, 1/3).
    #[test]
    fn reassembly_reuses_the_pattern_and_factors_both_ways() {
        let points = springs();
        let k = Stiffness::assemble(&points, DofMap::new(2, &[])).unwrap();
        assert_eq!(dense(&k), [6.0, -3.0, -3.0, 3.0]);
        let same = k
            .reassemble(&points, |_, p| Cow::Owned(p.stiffness()), true)
            .unwrap();
        assert_eq!(dense(&same), dense(&k));
        assert_eq!(same.solve(&[1.0, 0.0]), k.solve(&[1.0, 0.0]));
        let half = DMatrix::from_element(1, 1, 1.5);
        let tangent = |i: usize, p: &Point| {
            if i == 1 {
                Cow::Owned(p.stiffness_with(&half))
            } else {
                Cow::Owned(p.stiffness())
            }
        };
        for symmetric in [true, false] {
            let kt = k.reassemble(&points, tangent, symmetric).unwrap();
            assert_eq!(dense(&kt), [4.5, -1.5, -1.5, 1.5]);
            let x = kt.solve(&[1.0, 0.0]);
            assert!(
                x.iter().all(|v| (v - 1.0 / 3.0).abs() < 1e-15),
                "{x:?} ({symmetric})"
            );
        }
    }
}
