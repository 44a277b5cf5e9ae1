//! The bordered sparse form of a principal block of the reduced LCP: what
//! [`super::lemke_bordered`] holds Lemke's basis in, instead of a dense inverse.
//!
//! For a symmetric condition system (C = Phi^T and U symmetric: associated flow, frictionless
//! contact), M_ZZ = U_ZZ - Phi_Z^T K^-1 Phi_Z (eq. 45 with du eliminated) is the Schur complement
//! of K in
//!
//! A_Z = [[K, Phi_Z], [Phi_Z^T, U_ZZ]].
//!
//! With K positive definite, A_Z is positive definite exactly when M_ZZ is, so one sparse
//! Cholesky of A_Z solves M_ZZ x = r: [y; x] = A_Z^-1 [0; r], where y = -K^-1 Phi_Z x is the
//! displacement x causes. The other rows of M Z x then cost one sparse product,
//! M_NZ x = U_NZ x + Phi_N^T y, instead of the O(m s) of a dense inverse.
//!
//! Measured on the footing's final basis (a throwaway driver, not kept):
//!
//! | level | dofs | basic z | numeric Cholesky of A_Z | one solve | pair of K solves | dense pivot |
//! |---|---|---|---|---|---|---|
//! | 5 | 3,041 | 1,648 | 3.8 to 6.3 ms | 0.42 ms | 0.32 ms | 1.4 ms |
//! | 7 | 11,846 | 5,799 | 12.2 ms (symbolic 15.4 ms) | 2.0 ms | 2.1 ms | 20.4 ms |
//!
//! (Level 7 was timed on the pattern of A_Z with U_ZZ replaced by a large diagonal; level 5 on
//! A_Z itself, whose Cholesky reproduced M_ZZ x = r to 8e-10 relative; both with faer's AMD
//! ordering of A_Z.) faer's general sparse LU of the bordered matrix is 2 to 5 times slower per
//! solve (level 7: numeric 153 ms, solve 11.1 ms), so the Cholesky is the factorization used.
//!
//! [`Bordered`] orders the conditions first and K's dofs after them in K's own AMD order, and
//! builds A_Z's columns directly (K's are already sorted). Timed over a whole footing run
//! against AMD on each A_Z and a triplet build (instrumented runs, not kept): on level 6
//! (6,023 dofs, 222 refactors) the symbolic factorizations took 1.09 s against 2.48 s, the
//! numeric ones 3.15 s against 2.80 s, and the 6,358 solves of entering columns 7.4 s against
//! 7.3 s; on level 7 the refactors took 21.9 s against 33.2 s before the direct build, of which
//! the triplets and their sort were 9.4 s.
//!
//! Z changes by one condition per pivot: [`Updated`] keeps a reference factor and solves through
//! the Schur complement of the added and removed conditions.

use crate::assembly::{dot_free, Conditions, Stiffness};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::supernodal::{
    SupernodalLltRef, SupernodeRef, SymbolicSupernodalCholesky,
};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::utils::{permute_self_adjoint_scratch, permute_self_adjoint_to_unsorted};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Mat, MatRef, Par, Side};

/// Why A_Z could not be formed or factored.
#[derive(Debug, Clone, thiserror::Error)]
pub enum BorderedError {
    /// A row of C is not the transpose of its column of Phi (non-associated flow, friction),
    /// or U is not symmetric on Z: A_Z is not symmetric.
    #[error("condition {0}: C is not Phi^T (or U not symmetric), so the bordered matrix is not symmetric")]
    NotSymmetric(usize),
    /// M_ZZ is not positive definite (a collapse mechanism among the basic conditions).
    #[error("the bordered matrix is not positive definite (M_ZZ is singular or indefinite): {0}")]
    NotPositiveDefinite(String),
    /// faer could not allocate the matrix or its factor.
    #[error("out of memory forming or factoring the bordered matrix: {0}")]
    OutOfMemory(String),
    /// No free dofs and no basic conditions: nothing to factor (the dense path takes it).
    #[error("the bordered matrix is empty (no free dofs and no basic conditions)")]
    Empty,
}

/// Relative asymmetry of U accepted as rounding: |U_ij - U_ji| <= U_SYMMETRY max |U| of the block.
pub const U_SYMMETRY: f64 = 1e-12;

/// True when condition c's row of U equals its column to [`U_SYMMETRY`].
pub fn u_symmetric(cs: &Conditions, block_of: &[usize], c: usize) -> bool {
    let b = &cs.blocks[block_of[c]];
    let scale = b.u.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    (b.start..b.start + b.len).all(|c2| {
        (cs.u_entry(block_of, c, c2) - cs.u_entry(block_of, c2, c)).abs() <= U_SYMMETRY * scale
    })
}

/// Err(NotSymmetric(c)) for the first condition c of `z` whose row of C is not its column of
/// Phi or whose row of U is not its column ([`u_symmetric`]).
pub fn check_symmetric(
    cs: &Conditions,
    block_of: &[usize],
    z: &[usize],
) -> Result<(), BorderedError> {
    match z
        .iter()
        .find(|&&c| cs.c[c] != cs.phi[c] || !u_symmetric(cs, block_of, c))
    {
        Some(&c) => Err(BorderedError::NotSymmetric(c)),
        None => Ok(()),
    }
}

/// A_Z for the conditions `z` (indices into the condition system), with its sparse Cholesky.
///
/// The elimination order puts the conditions first and K's dofs after them in K's own
/// fill-reducing order ([`Stiffness::fill_order`]). A yield condition's Phi couples the dofs of
/// one point's element, which K already couples, so eliminating the conditions first adds no
/// fill to K's part: what is left is K - Phi_Z U_ZZ^-1 Phi_Z^T on K's pattern (a contact
/// condition between two bodies adds the coupling of its pair of nodes). No ordering is
/// computed per factorization. In exact arithmetic the Cholesky succeeds exactly when A_Z is
/// positive definite, in any order, and it is backward stable in any order; near a collapse
/// (A_Z close to singular) whether it succeeds in rounding can depend on the order, and a
/// failure sends Lemke back to the dense path.
///
/// The factor is supernodal (forced, whatever faer's flop heuristic would pick), so that a
/// right-hand side with few nonzeros, as a border column is, is solved forward over the
/// supernodes it reaches only ([`Bordered::solve_sparse`]).
pub struct Bordered {
    n: usize,
    a: SparseColMat<usize, f64>,
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// Position in the elimination order of each row of A_Z.
    inv: Vec<usize>,
    /// The supernode of each column of the factor, and each supernode's parent in the
    /// elimination tree (NONE for a root).
    supernode_of: Vec<usize>,
    parent: Vec<usize>,
    /// U's diagonal entry of each condition, and where A_Z's diagonal entry of the condition is
    /// among the values of `a` ([`Bordered::set_diagonal`]).
    u_diagonal: Vec<f64>,
    diagonal_at: Vec<usize>,
}

/// No parent: a root of the elimination tree.
const NONE: usize = usize::MAX;

impl Bordered {
    /// Forms A_Z on the free dofs of `stiff` and factors it (`block_of`: the condition system's
    /// block index).
    pub fn new(
        stiff: &Stiffness,
        cs: &Conditions,
        block_of: &[usize],
        z: &[usize],
    ) -> Result<Self, BorderedError> {
        check_symmetric(cs, block_of, z)?;
        Self::factor(stiff, cs, block_of, z, &[])
    }

    /// [`Bordered::new`] for conditions already known to be symmetric ([`check_symmetric`]),
    /// with `diagonal[a]` added to U's diagonal entry of condition `z[a]` (empty: none):
    /// [[K, Phi_Z], [Phi_Z^T, U_ZZ + diag]], whose Schur complement is M_ZZ + diag, the Newton
    /// matrix of an interior-point step ([`super::interior`]).
    pub fn factor(
        stiff: &Stiffness,
        cs: &Conditions,
        block_of: &[usize],
        z: &[usize],
        diagonal: &[f64],
    ) -> Result<Self, BorderedError> {
        assert!(
            diagonal.is_empty() || diagonal.len() == z.len(),
            "one diagonal entry per condition"
        );
        let map = &stiff.map;
        let n = map.nfree;
        let size = n + z.len();
        if size == 0 {
            // faer's flop ratio of an empty matrix is 0 / 0, not above the forced threshold: it
            // would come out simplicial.
            return Err(BorderedError::Empty);
        }
        let oom = |e: String| BorderedError::OutOfMemory(e);
        let mut pos = vec![usize::MAX; cs.len()];
        for (a, &c) in z.iter().enumerate() {
            pos[c] = a;
        }
        // Per condition of Z: Phi on the free dofs (by dof, repeated dofs summed) and U over Z
        // (by position, symmetrized).
        let mut phi: Vec<Vec<(usize, f64)>> = Vec::with_capacity(z.len());
        let mut u: Vec<Vec<(usize, f64)>> = Vec::with_capacity(z.len());
        for (a, &c) in z.iter().enumerate() {
            let mut col: Vec<(usize, f64)> = map.on_free(&cs.phi[c]).collect();
            col.sort_by_key(|e| e.0);
            col.dedup_by(|later, kept| {
                let same = later.0 == kept.0;
                if same {
                    kept.1 += later.1;
                }
                same
            });
            phi.push(col);
            let b = &cs.blocks[block_of[c]];
            let mut row: Vec<(usize, f64)> = (b.start..b.start + b.len)
                .filter(|&c2| pos[c2] != usize::MAX)
                .map(|c2| {
                    let v = 0.5 * (cs.u_entry(block_of, c, c2) + cs.u_entry(block_of, c2, c));
                    let extra = if c2 == c { diagonal.get(a) } else { None };
                    (n + pos[c2], v + extra.unwrap_or(&0.0))
                })
                .collect();
            row.sort_by_key(|e| e.0);
            u.push(row);
        }
        // Phi_Z^T by dof: the rows n + a of each dof's column, a ascending.
        let mut start = vec![0usize; n + 1];
        for &(f, _) in phi.iter().flatten() {
            start[f + 1] += 1;
        }
        for f in 0..n {
            start[f + 1] += start[f];
        }
        let mut fill = start.clone();
        let mut by_dof = vec![(0usize, 0.0f64); start[n]];
        for (a, col) in phi.iter().enumerate() {
            for &(f, x) in col {
                by_dof[fill[f]] = (n + a, x);
                fill[f] += 1;
            }
        }
        // A_Z column by column, rows ascending: K's column and Phi_Z^T's for a dof, Phi and U
        // for a condition.
        let k = stiff.k.as_ref();
        let (cp, ri, kv) = (k.col_ptr(), k.row_idx(), k.val());
        let nnz = cp[n] + 2 * by_dof.len() + u.iter().map(Vec::len).sum::<usize>();
        let (mut col_ptr, mut rows, mut vals) = (
            Vec::with_capacity(size + 1),
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
        );
        col_ptr.push(0);
        for j in 0..n {
            rows.extend_from_slice(&ri[cp[j]..cp[j + 1]]);
            vals.extend_from_slice(&kv[cp[j]..cp[j + 1]]);
            rows.extend(by_dof[start[j]..start[j + 1]].iter().map(|e| e.0));
            vals.extend(by_dof[start[j]..start[j + 1]].iter().map(|e| e.1));
            col_ptr.push(rows.len());
        }
        for (col, row) in phi.iter().zip(&u) {
            for &(r, x) in col.iter().chain(row) {
                rows.push(r);
                vals.push(x);
            }
            col_ptr.push(rows.len());
        }
        let a = SparseColMat::new(
            SymbolicSparseColMat::new_checked(size, size, col_ptr, None, rows),
            vals,
        );
        let order = stiff.fill_order().map_err(|e| oom(e.to_string()))?;
        let fwd: Vec<usize> = (n..size).chain(order.iter().copied()).collect();
        let mut inv = vec![0; size];
        for (i, &f) in fwd.iter().enumerate() {
            inv[f] = i;
        }
        // A_Z in the elimination order, once: the symbolic factor is made on its upper triangle
        // and every numeric one (an interior-point iteration, a refactor of Lemke's basis) reads
        // its lower triangle as it is, where a factor with the ordering inside would permute A_Z
        // again each time (measured 5.6 % of footing level 8's run). The same matrix reaches the
        // numeric factorization either way, so the factors are the same to the last bit.
        let perm = PermRef::new_checked(&fwd, &inv, size);
        let upper = permuted(a.as_ref(), perm, Side::Upper).map_err(oom)?;
        let symbolic = factorize_symbolic_cholesky(
            upper.symbolic(),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| oom(format!("{e:?}")))?;
        drop(upper);
        let a = permuted(a.as_ref(), perm, Side::Lower).map_err(oom)?;
        // Each condition's diagonal entry of A_Z among the permuted values, and U's part of it.
        let diagonal_at: Vec<usize> = (0..z.len())
            .map(|at| {
                let c = inv[n + at];
                let (lo, hi) = (a.col_ptr()[c], a.col_ptr()[c + 1]);
                lo + a.row_idx()[lo..hi]
                    .iter()
                    .position(|&r| r == c)
                    .expect("every condition has its diagonal entry in U")
            })
            .collect();
        let u_diagonal: Vec<f64> = (0..z.len())
            .map(|at| a.val()[diagonal_at[at]] - diagonal.get(at).unwrap_or(&0.0))
            .collect();
        let (supernode_of, parent) = elimination_tree(supernodal(&symbolic));
        let mut values = Vec::new();
        values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|e| oom(e.to_string()))?;
        values.resize(symbolic.len_val(), 0.0);
        let mut b = Bordered {
            n,
            a,
            symbolic,
            values,
            inv,
            supernode_of,
            parent,
            u_diagonal,
            diagonal_at,
        };
        b.numeric()?;
        Ok(b)
    }

    /// Sets U_ZZ + diag as the condition block's diagonal (as [`Bordered::factor`]) and
    /// factors A_Z anew on the same symbolic factor.
    pub fn set_diagonal(&mut self, diagonal: &[f64]) -> Result<(), BorderedError> {
        assert_eq!(
            diagonal.len(),
            self.u_diagonal.len(),
            "one entry per condition"
        );
        let vals = self.a.val_mut();
        for ((&at, u), d) in self.diagonal_at.iter().zip(&self.u_diagonal).zip(diagonal) {
            vals[at] = u + d;
        }
        self.numeric()
    }

    /// The numeric Cholesky of A_Z into `values`.
    fn numeric(&mut self) -> Result<(), BorderedError> {
        let scratch = self
            .symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let mut mem = MemBuffer::try_new(scratch)
            .map_err(|e| BorderedError::OutOfMemory(format!("{e:?}")))?;
        self.symbolic
            .factorize_numeric_llt(
                &mut self.values,
                self.a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| BorderedError::NotPositiveDefinite(format!("{e:?}")))?;
        Ok(())
    }

    /// The supernodes on the paths from the given rows of A_Z to the roots of the elimination
    /// tree, ascending (a parent's index is larger than its children's: a topological order).
    fn reach(&self, rows: impl Iterator<Item = usize>) -> Vec<usize> {
        let mut reached = vec![false; self.parent.len()];
        let mut path = Vec::new();
        for i in rows {
            let mut s = self.supernode_of[self.inv[i]];
            while s != NONE && !reached[s] {
                reached[s] = true;
                path.push(s);
                s = self.parent[s];
            }
        }
        path.sort_unstable();
        path
    }

    /// A_Z^-1 b for a b given by its nonzeros (row, value; repeated rows summed), from the
    /// factor alone. The forward solve L y = P b visits only the supernodes on the paths from
    /// b's nonzeros to the roots of the elimination tree, the only ones where y can be nonzero
    /// (measured on the footing's K: 14 to 21 % of the factor for the dofs of one element);
    /// the backward solve L^T x = y is a full one. (Lemke reads a solution only on the LCP rows'
    /// dofs and on the conditions, but a backward pass restricted to the supernodes these
    /// depend on was measured, on footing level 6's LCPs from 2,000 rows, to keep 71 to 92 % of
    /// the factor, and no faster within the machine's noise: not kept.)
    pub fn solve_sparse(&self, b: &[(usize, f64)]) -> Mat<f64> {
        let size = self.a.nrows();
        if b.is_empty() {
            return Mat::zeros(size, 1);
        }
        let l = SupernodalLltRef::new(supernodal(&self.symbolic), &self.values);
        let mut x = vec![0.0; size];
        for &(i, v) in b {
            x[self.inv[i]] += v;
        }
        let mut below = Vec::new();
        for s in self.reach(b.iter().map(|e| e.0)) {
            forward(l.supernode(s), &mut x, &mut below);
        }
        for s in (0..self.parent.len()).rev() {
            backward(l.supernode(s), &mut x, &mut below);
        }
        let mut out = Mat::zeros(size, 1);
        for (o, &at) in out.col_as_slice_mut(0).iter_mut().zip(&self.inv) {
            *o = x[at];
        }
        out
    }

    /// x with M_ZZ x = r and y = -K^-1 Phi_Z x, after one step of iterative refinement on A_Z. (the tests' check of the solve paths).
    #[cfg(test)]
    pub fn solve(&self, r: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let size = self.a.nrows();
        let x = self.solve_full(self.on_conditions(one_column(r)));
        let y = (0..self.n).map(|i| x[(i, 0)]).collect();
        let xz = (self.n..size).map(|i| x[(i, 0)]).collect();
        (xz, y)
    }

    /// A_Z^-1 rhs, after one step of iterative refinement. (the tests' check of the solve paths).
    #[cfg(test)]
    fn solve_full(&self, rhs: Mat<f64>) -> Mat<f64> {
        let x = self.solve_unrefined(rhs.clone());
        let res = self.solve_unrefined(&rhs - self.product(&x));
        x + res
    }

    /// x with (M_ZZ + diag) x = r (diag of [`Bordered::factor`] or [`Bordered::set_diagonal`],
    /// none for [`Bordered::new`]), from the factor alone: one full forward and backward solve,
    /// no refinement.
    pub fn solve_conditions(&self, r: &[f64]) -> Vec<f64> {
        self.solve_conditions_cols(one_column(r))
            .col_as_slice(0)
            .to_vec()
    }

    /// [`Bordered::solve_conditions`] for the columns of `r` at once (one row per condition).
    pub fn solve_conditions_cols(&self, r: MatRef<'_, f64>) -> Mat<f64> {
        let x = self.solve_unrefined(self.on_conditions(r));
        Mat::from_fn(r.nrows(), r.ncols(), |i, j| x[(self.n + i, j)])
    }

    /// The right-hand sides [0; r] of A_Z: 0 on the dofs, r on the conditions.
    fn on_conditions(&self, r: MatRef<'_, f64>) -> Mat<f64> {
        Mat::from_fn(self.a.nrows(), r.ncols(), |i, j| {
            if i < self.n {
                0.0
            } else {
                r[(i - self.n, j)]
            }
        })
    }

    /// A_Z^-1 rhs from the factor alone, by faer's full solve.
    fn solve_unrefined(&self, rhs: Mat<f64>) -> Mat<f64> {
        let scratch = self
            .symbolic
            .solve_in_place_scratch::<f64>(rhs.ncols(), Par::Seq);
        let mut x = self.to_elimination_order(&rhs);
        faer::sparse::linalg::cholesky::LltRef::new(&self.symbolic, &self.values)
            .solve_in_place_with_conj(
                faer::Conj::No,
                x.as_mut(),
                Par::Seq,
                MemStack::new(&mut MemBuffer::new(scratch)),
            );
        Mat::from_fn(rhs.nrows(), rhs.ncols(), |i, j| x[(self.inv[i], j)])
    }

    /// The rows of `v` (by row of A_Z) moved to their places in the elimination order.
    fn to_elimination_order(&self, v: &Mat<f64>) -> Mat<f64> {
        let mut x = Mat::zeros(v.nrows(), v.ncols());
        for (i, &at) in self.inv.iter().enumerate() {
            for j in 0..v.ncols() {
                x[(at, j)] = v[(i, j)];
            }
        }
        x
    }

    /// A_Z x from its stored lower triangle (in the elimination order). (the tests' refinement.)
    #[cfg(test)]
    fn product(&self, x: &Mat<f64>) -> Mat<f64> {
        let xp = self.to_elimination_order(x);
        let mut yp = Mat::zeros(x.nrows(), x.ncols());
        let (cp, ri, v) = (self.a.col_ptr(), self.a.row_idx(), self.a.val());
        for c in 0..self.a.ncols() {
            for (&r, &a) in ri[cp[c]..cp[c + 1]].iter().zip(&v[cp[c]..cp[c + 1]]) {
                for j in 0..x.ncols() {
                    yp[(r, j)] += a * xp[(c, j)];
                    if r != c {
                        yp[(c, j)] += a * xp[(r, j)];
                    }
                }
            }
        }
        Mat::from_fn(x.nrows(), x.ncols(), |i, j| yp[(self.inv[i], j)])
    }
}

/// P A P^T of the symmetric `a` (both triangles stored) in the order `perm`, one triangle of it
/// (rows unsorted within a column), as faer's factorization would permute it.
fn permuted(
    a: SparseColMatRef<'_, usize, f64>,
    perm: PermRef<'_, usize>,
    side: Side,
) -> Result<SparseColMat<usize, f64>, String> {
    let size = a.nrows();
    let nnz = a.compute_nnz();
    let mut col_ptr = vec![0usize; size + 1];
    let mut rows = vec![0usize; nnz];
    let mut vals = vec![0.0f64; nnz];
    let mut mem = MemBuffer::try_new(permute_self_adjoint_scratch::<usize>(size))
        .map_err(|e| format!("{e:?}"))?;
    permute_self_adjoint_to_unsorted(
        &mut vals,
        &mut col_ptr,
        &mut rows,
        a,
        perm,
        Side::Lower,
        side,
        MemStack::new(&mut mem),
    );
    let len = col_ptr[size];
    rows.truncate(len);
    vals.truncate(len);
    Ok(SparseColMat::new(
        SymbolicSparseColMat::new_unsorted_checked(size, size, col_ptr, None, rows),
        vals,
    ))
}

/// `r` as a matrix of one column.
fn one_column(r: &[f64]) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(r, r.len(), 1)
}

/// The supernodal part of a symbolic factor made with [`SupernodalThreshold::FORCE_SUPERNODAL`].
fn supernodal(symbolic: &SymbolicCholesky<usize>) -> &SymbolicSupernodalCholesky<usize> {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => s,
        SymbolicCholeskyRaw::Simplicial(_) => unreachable!("the factor is forced supernodal"),
    }
}

/// The supernode of each column, and each supernode's parent in the elimination tree: the
/// supernode of the first row of its pattern below the diagonal block (NONE if it has none).
fn elimination_tree(sn: &SymbolicSupernodalCholesky<usize>) -> (Vec<usize>, Vec<usize>) {
    let count = sn.n_supernodes();
    let mut supernode_of = vec![NONE; sn.nrows()];
    for (s, (&a, &b)) in sn
        .supernode_begin()
        .iter()
        .zip(sn.supernode_end())
        .enumerate()
    {
        supernode_of[a..b].fill(s);
    }
    let parent = (0..count)
        .map(|s| {
            sn.supernode(s)
                .pattern()
                .first()
                .map_or(NONE, |&r| supernode_of[r])
        })
        .collect();
    (supernode_of, parent)
}

/// The forward step of one supernode: x_d = L_dd^-1 x_d on its diagonal block d, then
/// x_p -= L_pd x_d on the rows p of its pattern (`below` a scratch buffer).
fn forward(node: SupernodeRef<'_, usize, f64>, x: &mut [f64], below: &mut Vec<f64>) {
    let (start, pattern, l) = (node.start(), node.pattern(), node.val());
    let w = l.ncols();
    below.clear();
    below.resize(pattern.len(), 0.0);
    for c in 0..w {
        let col = column(l, c);
        let xc = x[start + c] / col[c];
        x[start + c] = xc;
        for (xr, lr) in x[start + c + 1..start + w].iter_mut().zip(&col[c + 1..w]) {
            *xr -= lr * xc;
        }
        for (t, lr) in below.iter_mut().zip(&col[w..]) {
            *t += lr * xc;
        }
    }
    for (&r, t) in pattern.iter().zip(below.iter()) {
        x[r] -= t;
    }
}

/// The backward step of one supernode: x_d = L_dd^-T (x_d - L_pd^T x_p).
fn backward(node: SupernodeRef<'_, usize, f64>, x: &mut [f64], below: &mut Vec<f64>) {
    let (start, pattern, l) = (node.start(), node.pattern(), node.val());
    let w = l.ncols();
    below.clear();
    below.extend(pattern.iter().map(|&r| x[r]));
    for c in (0..w).rev() {
        let col = column(l, c);
        let inner = dot(&x[start + c + 1..start + w], &col[c + 1..w]);
        x[start + c] = (x[start + c] - inner - dot(&col[w..], below)) / col[c];
    }
}

/// Column c of a supernode's values (stored column-major).
fn column(l: faer::MatRef<'_, f64>, c: usize) -> &[f64] {
    l.col(c)
        .try_as_col_major()
        .expect("supernode values are column-major")
        .as_slice()
}

/// a . b with four partial sums (so that it vectorizes).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// Rows per block of [`Updated::correct`]'s Schur step: 4 KiB of each column, so that the
/// blocks of the columns corrected together stay in the first-level cache while the changes'
/// border solves stream past. On footing level 6, in pairs of runs at the same time, 512 rows
/// took 18.2 and 15.8 s against 20.5 and 16.4 s with 2,048.
pub const CORRECTION_ROWS: usize = 512;

/// One change of Z against the factored reference Z0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Change {
    /// A condition outside Z0 entered Z.
    Added(usize),
    /// A condition of Z0 left Z.
    Removed(usize),
}

impl Change {
    fn added(self) -> Option<usize> {
        match self {
            Change::Added(j) => Some(j),
            Change::Removed(_) => None,
        }
    }
}

/// A_Z for a set Z that differs from a factored reference Z0 by added and removed conditions,
/// solved through the Schur complement of the changes (a Lemke pivot changes Z by one
/// condition; refactor when the changes pile up). The changes border A0 = A_Z0 with V:
/// an added condition j by its column (Phi_j on the dofs, U_ij on the rows of Z0 in j's block),
/// a removed condition i by e_i (a multiplier that frees row i, so its right-hand side does not
/// matter, and the equation x_i = 0), and C holds U among the added ones. Then
/// [y; x] = w - G xi with w = A0^-1 b, G = A0^-1 V and (C - V^T G) xi = c - V^T w: one solve
/// with A0 per call and one per change when it is made. A fixed right-hand side (Lemke's
/// covering vector) has its w solved once per reference factor.
pub struct Updated<'a> {
    stiff: &'a Stiffness,
    cs: &'a Conditions,
    block_of: &'a [usize],
    base: Bordered,
    z0: Vec<usize>,
    /// Position of a condition in Z0 (usize::MAX outside).
    pos0: Vec<usize>,
    /// The changes with A0^-1 of their border column.
    changes: Vec<(Change, Mat<f64>)>,
    /// Their Schur complement C - V^T G ([`Updated::correct`]), kept along with them.
    schur: Mat<f64>,
    /// The current Z and the position in it of every condition (usize::MAX outside).
    current: Vec<usize>,
    at: Vec<usize>,
    /// The fixed right-hand side per condition and its w for the current reference.
    fixed: Option<(Vec<f64>, Mat<f64>)>,
}

impl<'a> Updated<'a> {
    /// The reference Z0 = `z0`, factored; `block_of` is the condition system's block index.
    pub fn new(
        stiff: &'a Stiffness,
        cs: &'a Conditions,
        block_of: &'a [usize],
        z0: &[usize],
    ) -> Result<Self, BorderedError> {
        let base = Bordered::new(stiff, cs, block_of, z0)?;
        Ok(Self::on(stiff, cs, block_of, z0, base))
    }

    /// The reference Z0 = `z0` with its factor `base`.
    fn on(
        stiff: &'a Stiffness,
        cs: &'a Conditions,
        block_of: &'a [usize],
        z0: &[usize],
        base: Bordered,
    ) -> Self {
        let mut pos0 = vec![usize::MAX; cs.len()];
        for (a, &c) in z0.iter().enumerate() {
            pos0[c] = a;
        }
        let at = pos0.clone();
        Updated {
            stiff,
            cs,
            block_of,
            base,
            z0: z0.to_vec(),
            pos0,
            changes: Vec::new(),
            schur: Mat::zeros(0, 0),
            current: z0.to_vec(),
            at,
            fixed: None,
        }
    }

    /// Factors the current Z as the new reference (no changes left). Only the added conditions
    /// are checked for symmetry: those of Z0 were when it was factored.
    pub fn refactor(&mut self) -> Result<(), BorderedError> {
        let added: Vec<usize> = self
            .changes
            .iter()
            .filter_map(|(ch, _)| ch.added())
            .collect();
        check_symmetric(self.cs, self.block_of, &added)?;
        let base = Bordered::factor(self.stiff, self.cs, self.block_of, &self.current, &[])?;
        let fixed = self.fixed.take().map(|(v, _)| v);
        *self = Updated::on(self.stiff, self.cs, self.block_of, &self.current, base);
        if let Some(v) = fixed {
            self.set_fixed(v);
        }
        Ok(())
    }

    /// Number of changes since the reference was factored.
    pub fn changes(&self) -> usize {
        self.changes.len()
    }

    /// The current Z: Z0 without the removed conditions, then the added ones in order.
    pub fn current(&self) -> &[usize] {
        &self.current
    }

    /// Position of condition c in [`Updated::current`], if it is in Z.
    pub fn position(&self, c: usize) -> Option<usize> {
        Some(self.at[c]).filter(|&a| a != usize::MAX)
    }

    fn relayout(&mut self) {
        for &c in &self.current {
            self.at[c] = usize::MAX;
        }
        let removed: Vec<usize> = self
            .changes
            .iter()
            .filter_map(|(ch, _)| match ch {
                Change::Removed(c) => Some(*c),
                Change::Added(_) => None,
            })
            .collect();
        for &c in &removed {
            self.at[c] = 0;
        }
        let mut z: Vec<usize> = self
            .z0
            .iter()
            .copied()
            .filter(|&c| self.at[c] == usize::MAX)
            .collect();
        for &c in &removed {
            self.at[c] = usize::MAX;
        }
        z.extend(self.changes.iter().filter_map(|(ch, _)| ch.added()));
        for (a, &c) in z.iter().enumerate() {
            self.at[c] = a;
        }
        self.current = z;
    }

    /// Condition `c` enters Z (it must not be in it). (the tests' check of the solve paths).
    #[cfg(test)]
    pub fn add(&mut self, c: usize) {
        let g = (self.pos0[c] == usize::MAX).then(|| self.border_solve(c));
        self.add_solved(c, g);
    }

    /// Condition `c` enters Z as in the tests' `Updated::add`, with `g` =
    /// [`Updated::border_solve`] of c already made (None if c is in Z0: a removal is undone).
    pub fn add_solved(&mut self, c: usize, g: Option<Mat<f64>>) {
        self.apply(Change::Removed(c), Change::Added(c), g);
    }

    /// Undoes the change `undo` if it is recorded, else records `change` with its border solve
    /// (`g` if already made).
    fn apply(&mut self, undo: Change, change: Change, g: Option<Mat<f64>>) {
        let p = self.changes.len();
        if let Some(k) = self.changes.iter().position(|(ch, _)| *ch == undo) {
            self.changes.remove(k);
            let skip = |i: usize| i + usize::from(i >= k);
            self.schur = Mat::from_fn(p - 1, p - 1, |l, m| self.schur[(skip(l), skip(m))]);
        } else {
            let g = g.unwrap_or_else(|| self.base.solve_sparse(&self.border(change)));
            self.changes.push((change, g));
            self.schur = Mat::from_fn(p + 1, p + 1, |l, m| {
                if l < p && m < p {
                    self.schur[(l, m)]
                } else {
                    self.schur_entry(l, m)
                }
            });
        }
        self.relayout();
    }

    /// Entry (l, m) of the changes' Schur complement: U among added conditions, minus
    /// v_l^T A0^-1 v_m.
    fn schur_entry(&self, l: usize, m: usize) -> f64 {
        let (chl, chm) = (self.changes[l].0, self.changes[m].0);
        let u = match (chl.added(), chm.added()) {
            (Some(i), Some(j)) => self.cs.u_entry(self.block_of, i, j),
            _ => 0.0,
        };
        u - self.border_dot(chl, self.changes[m].1.col_as_slice(0))
    }

    /// A0^-1 [Phi_j; U_Z0,j]: the border column of condition j solved with the reference. Its
    /// [`Updated::correct`] with the right-hand side U_cj of the added conditions c is
    /// [y; x] with M_ZZ x = M_Zj and y = K^-1 (Phi_j - Phi_Z x): the entering column of z_j.
    pub fn border_solve(&self, j: usize) -> Mat<f64> {
        self.base.solve_sparse(&self.border(Change::Added(j)))
    }

    /// U_ij (0 outside one block).
    pub fn u(&self, i: usize, j: usize) -> f64 {
        self.cs.u_entry(self.block_of, i, j)
    }

    /// Condition `c` leaves Z (it must be in it).
    pub fn remove(&mut self, c: usize) {
        self.apply(Change::Added(c), Change::Removed(c), None);
    }

    /// Sets the fixed right-hand side (a value per condition) of [`Updated::solve_fixed`].
    pub fn set_fixed(&mut self, values: Vec<f64>) {
        let w = self.reference_column(|a| values[self.z0[a]]);
        self.fixed = Some((values, w));
    }

    /// The border column of a change over the rows of A0, by its nonzeros (a dof repeated in
    /// Phi_j is summed by [`Bordered::solve_sparse`]).
    fn border(&self, ch: Change) -> Vec<(usize, f64)> {
        let n = self.base.n;
        match ch {
            Change::Added(j) => {
                let b = &self.cs.blocks[self.block_of[j]];
                self.stiff
                    .map
                    .on_free(&self.cs.phi[j])
                    .chain(
                        (b.start..b.start + b.len)
                            .filter(|&i| self.pos0[i] != usize::MAX)
                            .map(|i| (n + self.pos0[i], self.cs.u_entry(self.block_of, i, j))),
                    )
                    .collect()
            }
            Change::Removed(i) => vec![(n + self.pos0[i], 1.0)],
        }
    }

    /// v_l^T x for the border column of change l, without forming it.
    fn border_dot(&self, ch: Change, x: &[f64]) -> f64 {
        let n = self.base.n;
        match ch {
            Change::Added(j) => {
                let dofs = dot_free(&self.cs.phi[j], &self.stiff.map, x);
                let b = &self.cs.blocks[self.block_of[j]];
                let block: f64 = (b.start..b.start + b.len)
                    .filter(|&i| self.pos0[i] != usize::MAX)
                    .map(|i| self.cs.u_entry(self.block_of, i, j) * x[n + self.pos0[i]])
                    .sum();
                dofs + block
            }
            Change::Removed(i) => x[n + self.pos0[i]],
        }
    }

    /// x with M_ZZ x = r over the current Z ([`Updated::current`]'s order) and y = -K^-1 Phi_Z x. (the tests' check of the solve paths).
    #[cfg(test)]
    pub fn solve(&self, r: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.base.n;
        let x = self.solve_cols(&Mat::from_fn(r.len(), 1, |i, _| r[i]));
        let y = (0..n).map(|i| x[(i, 0)]).collect();
        let xz = (n..x.nrows()).map(|i| x[(i, 0)]).collect();
        (xz, y)
    }

    /// x with M_ZZ x = r and y = -K^-1 Phi_Z x for each column of `r` (|Z| x k, over the
    /// current Z): the columns [y; x] (y on the free dofs, then x over the current Z).
    pub fn solve_cols(&self, r: &Mat<f64>) -> Mat<f64> {
        let w = self.reference_solve(r);
        let cols: Vec<&[f64]> = (0..w.ncols()).map(|col| w.col_as_slice(col)).collect();
        self.correct(&cols, |c, col| r[(self.at[c], col)])
    }

    /// [`Updated::solve_cols`] for one right-hand side `r`, with the fixed one's solve
    /// ([`Updated::solve_fixed`]) as the second column.
    ///
    /// # Panics
    /// If no fixed right-hand side is set.
    pub fn solve_with_fixed(&self, r: &[f64]) -> Mat<f64> {
        let w = self.reference_solve(&Mat::from_fn(r.len(), 1, |i, _| r[i]));
        self.correct_with_fixed(w.col_as_slice(0), |c| r[self.at[c]])
    }

    /// A0^-1 of the right-hand sides `r` over the current Z, put on the rows of Z0 (0 on the
    /// dofs and on the removed conditions), one column at a time ([`Updated::reference_column`]).
    fn reference_solve(&self, r: &Mat<f64>) -> Mat<f64> {
        let cols: Vec<Mat<f64>> = (0..r.ncols())
            .map(|col| {
                self.reference_column(|a| match self.at[self.z0[a]] {
                    usize::MAX => 0.0,
                    at => r[(at, col)],
                })
            })
            .collect();
        Mat::from_fn(self.base.a.nrows(), r.ncols(), |i, col| cols[col][(i, 0)])
    }

    /// A0^-1 b for the b with `value(a)` on the row of Z0's condition a and 0 on the dofs,
    /// solved by [`Bordered::solve_sparse`] from b's nonzeros. A unit b (a column or row of
    /// B^-1 for the lexicographic test) is solved forward only over the supernodes it reaches,
    /// and even a dense one (Lemke's q, the covering vector) was measured 1.8 to 2.3 times
    /// faster than faer's full solve, which allocates and permutes (the footing's K of 6,023 to
    /// 24,143 dofs: 0.51 against 1.18 ms, 4.3 against 7.8 ms), a unit one 2.4 to 4.7 times. On
    /// footing level 8, where the lexicographic test's column solves were 16.7 % of the run,
    /// `fast` took 846 s against 908 s with only the unit right-hand sides solved so (the two
    /// binaries run at the same time, the same pivots and error; indistinguishable within the
    /// noise on level 6); the dense ones, two per LCP and one per refactor, were not timed
    /// there.
    fn reference_column(&self, value: impl Fn(usize) -> f64) -> Mat<f64> {
        let n = self.base.n;
        let nonzeros: Vec<(usize, f64)> = (0..self.z0.len())
            .map(|a| (n + a, value(a)))
            .filter(|e| e.1 != 0.0)
            .collect();
        self.base.solve_sparse(&nonzeros)
    }

    /// [`Updated::correct`] of w (one column, `r(c)` the right-hand side of an added condition
    /// c) together with the fixed right-hand side's w, in one pass over the changes: the
    /// columns [y; x] of both.
    ///
    /// # Panics
    /// If no fixed right-hand side is set.
    pub fn correct_with_fixed(&self, w: &[f64], r: impl Fn(usize) -> f64) -> Mat<f64> {
        let (values, fw) = self.fixed.as_ref().expect("a fixed right-hand side");
        self.correct(&[w, fw.col_as_slice(0)], |c, col| {
            if col == 0 {
                r(c)
            } else {
                values[c]
            }
        })
    }

    /// [`Updated::solve_cols`] for the fixed right-hand side (over the current Z) of
    /// [`Updated::set_fixed`].
    ///
    /// # Panics
    /// If none is set.
    pub fn solve_fixed(&self) -> Mat<f64> {
        let (values, w) = self.fixed.as_ref().expect("a fixed right-hand side");
        self.correct(&[w.col_as_slice(0)], |c, _| values[c])
    }

    /// [y; x] over the current Z from the columns w = A0^-1 b (each over the rows of A0): the
    /// Schur complement step of the changes, `r(c, col)` the right-hand side of an added
    /// condition c. The step w - G xi is made block of rows by block of rows
    /// ([`CORRECTION_ROWS`]), so that each border solve of G is read from memory once for all
    /// the columns and the columns' blocks stay in the first-level cache.
    pub fn correct(&self, w: &[&[f64]], r: impl Fn(usize, usize) -> f64) -> Mat<f64> {
        let (n, k) = (self.base.n, w.len());
        let p = self.changes.len();
        let mut xi = Mat::<f64>::zeros(p, k);
        let mut x: Vec<Vec<f64>> = w.iter().map(|c| c.to_vec()).collect();
        if p > 0 {
            xi = Mat::from_fn(p, k, |l, col| {
                let ch = self.changes[l].0;
                ch.added().map_or(0.0, |j| r(j, col)) - self.border_dot(ch, w[col])
            });
            faer::linalg::solvers::Solve::solve_in_place(&self.schur.partial_piv_lu(), xi.as_mut());
            let len = self.base.a.nrows();
            for start in (0..len).step_by(CORRECTION_ROWS) {
                let rows = start..(start + CORRECTION_ROWS).min(len);
                for (l, (_, g)) in self.changes.iter().enumerate() {
                    let g = &g.col_as_slice(0)[rows.clone()];
                    for (col, xc) in x.iter_mut().enumerate() {
                        let f = xi[(l, col)];
                        for (xv, gv) in xc[rows.clone()].iter_mut().zip(g) {
                            *xv -= gv * f;
                        }
                    }
                }
            }
        }
        // Each condition of the current Z: its row of A0 (in Z0) or its change (added).
        let slot: Vec<Result<usize, usize>> = self
            .current
            .iter()
            .map(|&c| match self.pos0[c] {
                p0 if p0 != usize::MAX => Ok(n + p0),
                _ => Err(self
                    .changes
                    .iter()
                    .position(|(ch, _)| *ch == Change::Added(c))
                    .expect("an added condition")),
            })
            .collect();
        let mut out = Mat::<f64>::zeros(n + slot.len(), k);
        for (col, xc) in x.iter().enumerate() {
            let oc = out.col_as_slice_mut(col);
            oc[..n].copy_from_slice(&xc[..n]);
            for (o, sl) in oc[n..].iter_mut().zip(&slot) {
                *o = match *sl {
                    Ok(row) => xc[row],
                    Err(l) => xi[(l, col)],
                };
            }
        }
        out
    }
}

/// A chain of three dofs (K = [[2, -1, 0], [-1, 2, -1], [0, -1, 1]],
/// K^-1 = [[1, 1, 1], [1, 2, 2], [1, 2, 3]]) with a block of two conditions
/// (Phi = C^T = [e0 + e1, e2], U = [[10, 1], [1, 10]]), one of Phi = e1 - e2 (U = 10) and one of
/// Phi = e0 (U = 8): M = U - Phi^T K^-1 Phi is positive definite on every subset.
#[cfg(test)]
pub(crate) fn chain() -> (Stiffness, Conditions) {
    use crate::assembly::DofMap;
    use crate::point::Point;
    let points = [
        Point::spring(vec![0], &[1.0], 1.0),
        Point::spring(vec![0, 1], &[-1.0, 1.0], 1.0),
        Point::spring(vec![1, 2], &[-1.0, 1.0], 1.0),
    ];
    let stiff = Stiffness::assemble(&points, DofMap::new(3, &[])).unwrap();
    let mut cs = Conditions::default();
    let phi_a = [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let t = |f: [[f64; 2]; 3]| move |a: usize, k: usize| f[k][a];
    cs.push_block(
        0,
        &[0, 1, 2],
        t(phi_a),
        |k, a| phi_a[k][a],
        vec![10.0, 1.0, 1.0, 10.0],
        &[0.0; 2],
        &[0.0; 2],
    );
    let phi_b = [[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]];
    cs.push_block(
        1,
        &[0, 1, 2],
        |_, k| phi_b[k][0],
        |k, _| phi_b[k][0],
        vec![10.0],
        &[0.0],
        &[0.0],
    );
    cs.push_block(2, &[0], |_, _| 1.0, |_, _| 1.0, vec![8.0], &[0.0], &[0.0]);
    (stiff, cs)
}

/// A 12 x 12 lattice of unit springs between neighbours (one dof per node, each also grounded
/// by a spring of 0.1), with a block of two conditions (Phi = C^T, U = [[20, 1], [1, 20]]) on
/// each of five 2 x 2 cells, which touch 20 of the 144 dofs.
#[cfg(test)]
pub(crate) fn lattice() -> (Stiffness, Conditions) {
    lattice_of(12)
}

/// [`lattice`] with `side` x `side` dofs (at least 12), the same five blocks of conditions.
#[cfg(test)]
fn lattice_of(side: usize) -> (Stiffness, Conditions) {
    use crate::assembly::DofMap;
    use crate::point::Point;
    let node = |i: usize, j: usize| i * side + j;
    let mut points = Vec::new();
    for i in 0..side {
        for j in 0..side {
            points.push(Point::spring(vec![node(i, j)], &[1.0], 0.1));
            if i + 1 < side {
                points.push(Point::spring(
                    vec![node(i, j), node(i + 1, j)],
                    &[-1.0, 1.0],
                    1.0,
                ));
            }
            if j + 1 < side {
                points.push(Point::spring(
                    vec![node(i, j), node(i, j + 1)],
                    &[-1.0, 1.0],
                    1.0,
                ));
            }
        }
    }
    let stiff = Stiffness::assemble(&points, DofMap::new(side * side, &[])).unwrap();
    let mut cs = Conditions::default();
    for (owner, &(i, j)) in [(0, 0), (5, 7), (10, 2), (3, 10), (7, 4)]
        .iter()
        .enumerate()
    {
        let dofs = [
            node(i, j),
            node(i + 1, j),
            node(i, j + 1),
            node(i + 1, j + 1),
        ];
        let g = [[1.0, -0.5], [0.5, 1.0], [-1.0, 0.25], [0.25, 0.75]];
        cs.push_block(
            owner,
            &dofs,
            |a, k| g[k][a],
            |k, a| g[k][a],
            vec![20.0, 1.0, 1.0, 20.0],
            &[0.0; 2],
            &[0.0; 2],
        );
    }
    (stiff, cs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::DofMap;
    use crate::point::Point;

    /// K = [[2, -1], [-1, 1]] (K^-1 = [[1, 1], [1, 2]]) and one block of two conditions with
    /// Phi = C^T = I and the given U.
    fn system(u: [f64; 4], c1: [f64; 2]) -> (Stiffness, Conditions) {
        let points = [
            Point::spring(vec![0], &[1.0], 1.0),
            Point::spring(vec![0, 1], &[-1.0, 1.0], 1.0),
        ];
        let stiff = Stiffness::assemble(&points, DofMap::new(2, &[])).unwrap();
        let mut cs = Conditions::default();
        let c = |a: usize, k: usize| if a == 0 { [1.0, 0.0][k] } else { c1[k] };
        let phi = |k: usize, a: usize| f64::from(u8::from(k == a));
        cs.push_block(0, &[0, 1], c, phi, u.to_vec(), &[0.0; 2], &[0.0; 2]);
        (stiff, cs)
    }

    /// U = [[3, 0.5], [0.5, 4]]: M = U - K^-1 = [[2, -0.5], [-0.5, 2]], so M x = (1, 2) has
    /// x = (0.8, 1.2) and y = -K^-1 x = -(2, 3.2), by hand.
    #[test]
    fn solves_the_schur_complement_and_gives_the_displacement() {
        let (stiff, cs) = system([3.0, 0.5, 0.5, 4.0], [0.0, 1.0]);
        let b = Bordered::new(&stiff, &cs, &cs.block_index(), &[0, 1]).unwrap();
        let (x, y) = b.solve(&[1.0, 2.0]);
        let close = |v: &[f64], e: [f64; 2]| v.iter().zip(e).all(|(a, b)| (a - b).abs() < 1e-14);
        assert!(close(&x, [0.8, 1.2]), "{x:?}");
        assert!(close(&y, [-2.0, -3.2]), "{y:?}");
        // One condition alone: M_00 = 2, x = 1 / 2, y = -K^-1 e_0 / 2.
        let (x, y) = Bordered::new(&stiff, &cs, &cs.block_index(), &[0])
            .unwrap()
            .solve(&[1.0]);
        assert!(
            (x[0] - 0.5).abs() < 1e-15 && close(&y, [-0.5, -0.5]),
            "{x:?} {y:?}"
        );
    }

    /// The chain's M = U - Phi^T K^-1 Phi by hand (K^-1 = [[1, 1, 1], [1, 2, 2], [1, 2, 3]];
    /// Phi columns e0 + e1, e2, e1 - e2, e0): (M + D) x = r from the factor with D and from
    /// one whose diagonal was set to D afterwards ([`Bordered::set_diagonal`]), against faer's
    /// dense LU of M + D.
    #[test]
    fn the_diagonal_shifted_factor_solves_m_plus_d() {
        let (stiff, cs) = chain();
        let block_of = cs.block_index();
        let z: Vec<usize> = (0..cs.len()).collect();
        let k_inv = [[1.0, 1.0, 1.0], [1.0, 2.0, 2.0], [1.0, 2.0, 3.0]];
        let phi = [
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 1.0, -1.0],
            [1.0, 0.0, 0.0],
        ];
        let u = [
            [10.0, 1.0, 0.0, 0.0],
            [1.0, 10.0, 0.0, 0.0],
            [0.0, 0.0, 10.0, 0.0],
            [0.0, 0.0, 0.0, 8.0],
        ];
        let d = [0.5, 3.0, 1e-3, 40.0];
        let m_plus_d = Mat::from_fn(4, 4, |i, j| {
            let coupling: f64 = (0..3)
                .flat_map(|a| (0..3).map(move |b| (a, b)))
                .map(|(a, b)| phi[i][a] * k_inv[a][b] * phi[j][b])
                .sum();
            u[i][j] - coupling + if i == j { d[i] } else { 0.0 }
        });
        let r = [1.0, -2.0, 0.5, 3.0];
        let mut expected = Mat::from_fn(4, 1, |i, _| r[i]);
        faer::linalg::solvers::Solve::solve_in_place(&m_plus_d.partial_piv_lu(), expected.as_mut());
        let fresh = Bordered::factor(&stiff, &cs, &block_of, &z, &d).unwrap();
        let mut reset = Bordered::factor(&stiff, &cs, &block_of, &z, &[7.0; 4]).unwrap();
        reset.set_diagonal(&d).unwrap();
        for (what, b) in [("fresh", &fresh), ("reset", &reset)] {
            let x = b.solve_conditions(&r);
            for (i, xi) in x.iter().enumerate() {
                let e = expected[(i, 0)];
                assert!(
                    (xi - e).abs() <= 1e-12 * e.abs().max(1.0),
                    "{what} {i}: {xi} vs {e}"
                );
            }
        }
    }

    /// On [`lattice`] with one condition of Z0 removed and one added: right-hand sides from a
    /// unit vector (on a condition of Z0, and on the added one, with no nonzero on Z0) to every
    /// entry nonzero, one at a time and as a block, give the [y; x] of a fresh factorization of
    /// the same Z solved by faer.
    #[test]
    fn single_and_block_reference_solves_agree() {
        let (stiff, cs) = lattice();
        let block_of = cs.block_index();
        let z0: Vec<usize> = (0..cs.len() - 1).collect();
        let mut up = Updated::new(&stiff, &cs, &block_of, &z0).unwrap();
        up.remove(2);
        up.add(cs.len() - 1);
        let z = up.current().to_vec();
        let fresh = Bordered::new(&stiff, &cs, &block_of, &z).unwrap();
        // A unit vector on a condition of Z0, one on the added condition, and a dense one.
        let mut r = Mat::<f64>::zeros(z.len(), 3);
        r[(0, 0)] = 1.0;
        r[(z.len() - 1, 1)] = 1.0;
        for i in 0..z.len() {
            r[(i, 2)] = 1.0 + i as f64;
        }
        let block = up.solve_cols(&r);
        for col in 0..3 {
            let one: Vec<f64> = r.col_as_slice(col).to_vec();
            let single = up.solve_cols(&Mat::from_fn(z.len(), 1, |i, _| one[i]));
            let (xe, ye) = fresh.solve(&one);
            let expected: Vec<f64> = ye.into_iter().chain(xe).collect();
            let scale = expected.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (what, got) in [
                ("single", single.col_as_slice(0)),
                ("block", block.col_as_slice(col)),
            ] {
                let err = got
                    .iter()
                    .zip(&expected)
                    .fold(0.0f64, |a, (g, e)| a.max((g - e).abs()));
                assert!(
                    err <= 1e-13 * scale,
                    "column {col}, {what}: {err:e} of {scale:e}"
                );
            }
        }
    }

    /// On [`chain`], along a sequence of additions and removals (a removed condition added back, an
    /// added one removed), the updated solve matches a fresh factorization of the same Z.
    #[test]
    fn schur_updates_match_a_fresh_factorization() {
        let (stiff, cs) = chain();
        let block_of = cs.block_index();
        let mut up = Updated::new(&stiff, &cs, &block_of, &[0, 1, 2]).unwrap();
        let steps: [(bool, usize); 5] = [(false, 1), (true, 3), (false, 0), (true, 1), (false, 3)];
        for (k, &(add, c)) in steps.iter().enumerate() {
            if add {
                up.add(c);
            } else {
                up.remove(c);
            }
            let z = up.current().to_vec();
            let r: Vec<f64> = (0..z.len()).map(|i| 1.0 + i as f64).collect();
            let (x, y) = up.solve(&r);
            let (xe, ye) = Bordered::new(&stiff, &cs, &cs.block_index(), &z)
                .unwrap()
                .solve(&r);
            let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-13);
            assert!(
                close(&x, &xe) && close(&y, &ye),
                "step {k}, Z = {z:?}: {x:?} {xe:?}"
            );
        }
        // Removed 1, added 3, removed 0, added 1 back, removed 3 again: Z = {2, 1}, and the
        // changes left are the removal of 0 only.
        assert_eq!(up.current(), [1, 2]);
        assert_eq!(up.changes(), 1);
        // The fixed right-hand side gives what a solve with it gives, and survives a refactor.
        up.set_fixed((0..cs.len()).map(|c| 0.5 + c as f64).collect());
        let r = [1.5, 2.5];
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-13);
        let (x, _) = up.solve(&r);
        let f = up.solve_fixed();
        assert!(close(&x, &[f[(3, 0)], f[(4, 0)]]), "{x:?} {f:?}");
        // Both at once: the columns of the two separate solves.
        let both = up.solve_with_fixed(&r);
        let one = up.solve_cols(&Mat::from_fn(2, 1, |i, _| r[i]));
        assert!(
            close(both.col_as_slice(0), one.col_as_slice(0)),
            "{both:?} {one:?}"
        );
        assert!(
            close(both.col_as_slice(1), f.col_as_slice(0)),
            "{both:?} {f:?}"
        );
        up.add(3);
        let (x, _) = up.solve(&[1.5, 2.5, 3.5]);
        up.refactor().unwrap();
        assert_eq!(up.changes(), 0);
        let f = up.solve_fixed();
        assert!(close(&x, &[f[(3, 0)], f[(4, 0)], f[(5, 0)]]), "{x:?} {f:?}");
    }

    /// On a lattice of 24 x 24 dofs, whose A0 (586 rows) spans two blocks of the Schur step
    /// ([`CORRECTION_ROWS`]), with two conditions of Z0 removed and two added: both columns of
    /// [`Updated::solve_with_fixed`] (a right-hand side and the fixed one, corrected together)
    /// are the solves of a fresh factorization of the same Z.
    #[test]
    fn the_schur_step_by_blocks_matches_a_fresh_factorization() {
        let (stiff, cs) = lattice_of(24);
        let block_of = cs.block_index();
        let z0: Vec<usize> = (0..6).collect();
        let mut up = Updated::new(&stiff, &cs, &block_of, &z0).unwrap();
        assert!(up.base.a.nrows() > CORRECTION_ROWS);
        let fixed: Vec<f64> = (0..cs.len()).map(|c| 0.5 + c as f64).collect();
        up.set_fixed(fixed.clone());
        up.remove(1);
        up.add(7);
        up.remove(4);
        up.add(9);
        let z = up.current().to_vec();
        let r: Vec<f64> = (0..z.len()).map(|i| 1.0 - 0.25 * i as f64).collect();
        let both = up.solve_with_fixed(&r);
        let fresh = Bordered::new(&stiff, &cs, &block_of, &z).unwrap();
        let values: Vec<f64> = z.iter().map(|&c| fixed[c]).collect();
        for (col, rhs) in [r, values].iter().enumerate() {
            let (xe, ye) = fresh.solve(rhs);
            let expected: Vec<f64> = ye.into_iter().chain(xe).collect();
            let scale = expected.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let err = both
                .col_as_slice(col)
                .iter()
                .zip(&expected)
                .fold(0.0f64, |a, (g, e)| a.max((g - e).abs()));
            assert!(err <= 1e-13 * scale, "column {col}: {err:e} of {scale:e}");
        }
    }

    /// On [`lattice`]: the sparse solve of every border column, added or removed, is the full
    /// solve's, on a factor with supernodes of several columns and forward passes that skip some.
    #[test]
    fn sparse_solves_are_the_full_solves() {
        let (stiff, cs) = lattice();
        let block_of = cs.block_index();
        let z0 = [0, 3, 4, 6, 7, 9];
        let up = Updated::new(&stiff, &cs, &block_of, &z0).unwrap();
        let b = &up.base;
        let sn = supernodal(&b.symbolic);
        // A supernode of several columns with rows below its diagonal block (the forward step's
        // scatter of a wide supernode), to be reached by some change.
        let wide = |s: usize| {
            sn.supernode_end()[s] - sn.supernode_begin()[s] > 1
                && !sn.supernode(s).pattern().is_empty()
        };
        let size = b.a.nrows();
        let full_solve = |b: &Bordered, v: &[(usize, f64)]| {
            let mut dense = Mat::zeros(size, 1);
            for &(i, x) in v {
                dense[(i, 0)] += x;
            }
            b.solve_unrefined(dense)
        };
        let changes = (0..cs.len())
            .filter(|c| !z0.contains(c))
            .map(Change::Added)
            .chain(z0.iter().map(|&c| Change::Removed(c)));
        let (mut skipped, mut wide_reached) = (false, false);
        for ch in changes {
            let v = up.border(ch);
            let reach = b.reach(v.iter().map(|e| e.0));
            skipped |= reach.len() < sn.n_supernodes();
            wide_reached |= reach.iter().any(|&s| wide(s));
            let full = full_solve(b, &v);
            let sparse = b.solve_sparse(&v);
            let scale = full
                .col_as_slice(0)
                .iter()
                .fold(0.0f64, |a, x| a.max(x.abs()));
            let err = (0..size).fold(0.0f64, |a, i| a.max((full[(i, 0)] - sparse[(i, 0)]).abs()));
            // The same factor's two triangular solves, summed in another order: a difference of
            // order cond(A_Z) times 1e-16 (A_Z is diagonally dominant here: cond of order 100).
            assert!(err <= 1e-13 * scale, "{ch:?}: {err:e} of {scale:e}");
        }
        assert!(skipped, "no forward pass skipped a supernode");
        assert!(
            wide_reached,
            "no change reached a wide supernode with rows below it"
        );
    }

    /// U = [[3, 0.5], [0.5, 2]]: M = [[2, -0.5], [-0.5, 0]] is indefinite; C != Phi^T is not
    /// symmetric. Both are refused.
    #[test]
    fn refuses_an_indefinite_or_unsymmetric_block() {
        let (stiff, cs) = system([3.0, 0.5, 0.5, 2.0], [0.0, 1.0]);
        let e = Bordered::new(&stiff, &cs, &cs.block_index(), &[0, 1])
            .err()
            .unwrap();
        assert!(matches!(e, BorderedError::NotPositiveDefinite(_)), "{e}");
        let (stiff, cs) = system([3.0, 0.5, 0.5, 4.0], [0.5, 1.0]);
        let e = Bordered::new(&stiff, &cs, &cs.block_index(), &[0, 1])
            .err()
            .unwrap();
        assert!(matches!(e, BorderedError::NotSymmetric(1)), "{e}");
        // Without condition 1 the block is symmetric again.
        assert!(Bordered::new(&stiff, &cs, &cs.block_index(), &[0]).is_ok());
        // Added after the reference was factored, condition 1 is refused by the refactor.
        let block_of = cs.block_index();
        let mut up = Updated::new(&stiff, &cs, &block_of, &[0]).unwrap();
        up.add(1);
        let e = up.refactor().err().unwrap();
        assert!(matches!(e, BorderedError::NotSymmetric(1)), "{e}");
    }
}
