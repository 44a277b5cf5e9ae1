//! Lemke's method ([`super::lemke`]: covering vector, z0, complementary pivots, lexicographic
//! ratio test, the same warm start from a guessed active set) on a basis held as the sparse
//! factor of its bordered block ([`super::bordered`]) instead of a dense inverse, for the reduced
//! LCP of a symmetric condition system (C = Phi^T, U symmetric: associated flow, frictionless
//! contact).
//!
//! With Z the basic z's, the basis B (columns e_i for a basic w_i, -M_j for a basic z_j, -d for
//! z0) is solved as follows. Without z0 (a complementary basis) the rows that are not a basic
//! w are Z itself: M_ZZ x_Z = -a_Z, then x_i = a_i + M_iZ x_Z for a basic w_i. With z0 basic they
//! are Z and the one index p whose w and z are both nonbasic: x_Z = s - t x0 with
//! M_ZZ s = -a_Z and M_ZZ t = d_Z (d is fixed along the path, so t costs no solve of its own,
//! [`Updated::solve_fixed`], and its Schur step is made with s's, [`Updated::correct_with_fixed`]),
//! and row p gives x0. Every M_iZ x_Z is U_iZ x_Z + Phi_i^T y with
//! y = -K^-1 Phi_Z x_Z from the same solve. An entering z_j's column comes from the solve of its
//! border column, which is also what Z's update needs; an entering w_p's needs no solve. So a
//! pivot costs about one sparse solve (two when a condition of the reference leaves Z) and one
//! pass over the rows. The covering vector d = B 1 at the start and the final w = q + M z are
//! products with M, one refined solve with K each (`State::product`), and the final
//! certificate is that of the product form ([`Certificate::of_product`]): no column of M is
//! formed.
//!
//! The lexicographic ratio test reads columns of B^-1: those it computed for a tie and those
//! a leaving w frees, the [`LEX_COLUMNS`] of smallest index, are kept and updated by every
//! pivot (O(m) each); a tie of at most [`ROW_TIES`] rows that
//! needs a column not kept is decided on their rows of B^-1 instead (one solve each), since
//! two rows can stay tied for dozens of columns. Rounding scales: the dense path scales each
//! row's tests by max_k |(B^-1)_ik|, which is not available here; the tests use the largest
//! entry of the vector tested instead. Any end other than a `Solved` basis whose certificate
//! holds returns the pivots spent and why ([`Fallback`], [`FallbackReason`]: a factor that
//! fails, the pivot limit, a ray, a breakdown, a certificate that does not hold), and the
//! caller falls back to the dense path and records it
//! ([`crate::stepping::StepRecord::fallbacks`]). Measured on the footing study, the paths
//! match the dense one's pivot for pivot (the same counts at levels 3 to 6, the same errors).
//!
//! Where the time goes, profiled (perf at 250 Hz, a throwaway driver built as the study is,
//! with frame pointers added) on footing level 8 (24,143 dofs, 73,450 pivots, 482 s under
//! perf), with [`REFACTOR_CHANGES`] = 96, in per cent of the 120,452 samples, each counted once
//! by the first of these that is on its stack: the refactors 9.8; the lexicographic test 6.3
//! (its rows of B^-1 1.2); the entering columns' border solves 22.0; the removal solves of
//! conditions of the reference 15.4; the rest of Z's changes (Schur entries, relayout) 2.3; the
//! Schur corrections 19.7 (`correct_with_fixed` 12.5, `solve_fixed` 7.2, nearly all of it the
//! step w - G xi itself, copies of columns 0.3); the basis solves and products with M (q, d,
//! the final w) 0.5; the rows of the non-basic conditions (`State::m_row`) 7.9; the first
//! factor 0.6; the rest of Lemke's loop 8.2 (entries of U 1.3); everything outside Lemke
//! (screening, feasibility, assembly) 2.5; stacks that perf could not walk (faer's dense
//! kernels inside the factorizations, malloc) 5.0. So about 37 per cent of the run is the
//! sparse solves of the entering and leaving conditions and 30 per cent the refactors and the
//! Schur corrections that stand in for them, each O(n) per pivot. The fixed right-hand side's
//! column (`solve_fixed` and the second column of `correct_with_fixed`) is about 13 of the
//! 19.7. Before the Schur step was made by blocks of rows ([`Updated::correct`]), the same
//! profile (582 s under perf) gave the corrections 22.4, 6.9 of it copying their columns, and
//! every other share within 1.2 points of the above; the two binaries run at the same time took
//! 569 s before and 504 s after, with the same pivots in every increment. On level 8 the
//! factor of A_Z in the last increments (about 2.27 million entries, 18.1 MB) and 96 border
//! solves of its 35,500 rows (27 MB) do not fit the 32 MiB last-level cache together, where
//! level 7's do (984,000 entries, 7.9 MB, and 14 MB for 18,400 rows): which we took to be why
//! the time per pivot grew 2.7 times from level 7 to 8 in the study on `a6488bd` (3.3 times in
//! the one before, on the code before the blocked Schur step) for 2.0 times the dofs. The next
//! study, of the same solver code on a slower day of the machine (level 7 173 s against 86 s,
//! level 8 562 s against 535 s), measured 1.4 times: how much of the jump is the cache is not
//! settled by these timings; cache misses were not measured.

use super::bordered::{BorderedError, Updated};
use super::certificate::Certificate;
use super::lemke::{LemkeSettings, ACCEPT_TOLERANCE, TIE_TOLERANCE};
use super::{LcpSolution, LcpStatus};
use crate::assembly::{Conditions, Stiffness};
use faer::Mat;

/// Changes of Z after which the reference factor is made anew: a refactor costs one numeric
/// factorization, every change kept costs a Schur correction in each later solve, so the best
/// count balances the two. Measured on the footing in pairs of runs at the same time (the same
/// pivots and errors in all): level 7 (11,846 dofs) 95 s with 48 against 85 s with 96 (twice),
/// 96 and 144 within 2 %, 192 slower than 144; level 8 (24,143 dofs) 637 s with 48 against
/// 613 s with 96. With the Schur step made by blocks of rows ([`Updated::correct`]) 96 stayed
/// the faster on level 7: 81.3 s against 90.1 s with 144. The profile in the module doc was
/// taken with 96.
pub const REFACTOR_CHANGES: usize = 96;

/// Columns of B^-1 kept for the lexicographic ratio test (updated by every pivot).
pub const LEX_COLUMNS: usize = 16;

/// At most this many tied candidates are compared by their rows of B^-1 once a column is missing.
pub const ROW_TIES: usize = 3;

const NONE: usize = usize::MAX;

/// Why Lemke on the bordered basis handed its LCP back to the dense path.
#[derive(Debug, Clone, thiserror::Error)]
pub enum FallbackReason {
    /// A_Z of the guessed basis, or of a refactor along the path, could not be factored.
    #[error("{0}")]
    Factor(#[from] BorderedError),
    /// The pivot limit was reached.
    #[error("the pivot limit was reached")]
    PivotLimit,
    /// No entry of the entering column above the pivot tolerance: a ray (the dense path decides
    /// what it proves).
    #[error("ray: no entry of the entering column is above the pivot tolerance")]
    Ray,
    /// A zero or non-finite pivot, entering column or basic value.
    #[error("breakdown: a zero or non-finite pivot, entering column or basic value")]
    Breakdown,
    /// The final basis's certificate ([`Certificate::of_product`]) does not hold.
    #[error("the certificate of the final basis does not hold")]
    Certificate,
}

/// A bordered solve that did not end in a certified solution: the pivots it spent and why.
#[derive(Debug, Clone)]
pub struct Fallback {
    /// Pivots made before the fallback (counted in the dense path's total).
    pub pivots: usize,
    /// Why it fell back.
    pub reason: FallbackReason,
}

impl std::fmt::Display for Fallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "after {} pivots: {}", self.pivots, self.reason)
    }
}

/// The reduced LCP's structure: row i is condition `incl[i]` of `cs`, M = U - Phi^T K^-1 Phi.
pub struct Structure<'a> {
    /// K, factored.
    pub stiff: &'a Stiffness,
    /// The condition system.
    pub cs: &'a Conditions,
    /// The conditions of the LCP's rows.
    pub incl: &'a [usize],
    /// The condition system's block index ([`Conditions::block_index`]).
    pub block_of: &'a [usize],
}

impl Structure<'_> {
    /// True when every row's C is its Phi^T and U is symmetric on the included conditions to
    /// [`super::bordered::U_SYMMETRY`] (U = A D A^T per point is symmetric up to rounding).
    pub fn is_symmetric(&self) -> bool {
        super::bordered::check_symmetric(self.cs, self.block_of, self.incl).is_ok()
    }
}

/// The rows of the LCP in compressed form: Phi_i on the free dofs and U_ij over the rows j of
/// i's block (the LCP rows of its block's included conditions).
pub(super) struct Rows {
    phi_ptr: Vec<usize>,
    phi: Vec<(usize, f64)>,
    u_ptr: Vec<usize>,
    u: Vec<(usize, f64)>,
}

impl Rows {
    /// The rows of `s`, with `row_of` the LCP row of each condition (NONE outside).
    pub(super) fn new(s: &Structure, row_of: &[usize]) -> Self {
        let (cs, block_of) = (s.cs, s.block_of);
        let mut r = Rows {
            phi_ptr: vec![0],
            phi: Vec::new(),
            u_ptr: vec![0],
            u: Vec::new(),
        };
        for &c in s.incl {
            r.phi.extend(s.stiff.map.on_free(&cs.phi[c]));
            r.phi_ptr.push(r.phi.len());
            let b = &cs.blocks[block_of[c]];
            r.u.extend(
                (b.start..b.start + b.len)
                    .filter(|&c2| row_of[c2] != NONE)
                    .map(|c2| (row_of[c2], cs.u_entry(block_of, c, c2))),
            );
            r.u_ptr.push(r.u.len());
        }
        r
    }

    /// sum_k M_ik x_k = U_i x + Phi_i^T y for row i, from x by LCP row and y = -K^-1 Phi x on
    /// the free dofs.
    pub(super) fn m_row(&self, i: usize, x: &[f64], y: &[f64]) -> f64 {
        let u: f64 = self.u[self.u_ptr[i]..self.u_ptr[i + 1]]
            .iter()
            .map(|&(j, v)| v * x[j])
            .sum();
        let phi: f64 = self.phi[self.phi_ptr[i]..self.phi_ptr[i + 1]]
            .iter()
            .map(|&(f, v)| v * y[f])
            .sum();
        u + phi
    }

    /// M v over all rows, M = U - Phi^T K^-1 Phi applied without forming a column (one refined
    /// solve with K), and per row the sum of the magnitudes of its terms,
    /// |U_i| |v| + |Phi_i|^T |K^-1 Phi v| (the rounding scale of the product).
    pub(super) fn product(&self, s: &Structure, v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let rows = self.u_ptr.len() - 1;
        let mut f = vec![0.0; s.stiff.map.nfree];
        for (i, &vi) in v.iter().enumerate().filter(|(_, &vi)| vi != 0.0) {
            for &(dof, p) in &self.phi[self.phi_ptr[i]..self.phi_ptr[i + 1]] {
                f[dof] += p * vi;
            }
        }
        let y: Vec<f64> = s.stiff.solve(&f).iter().map(|x| -x).collect();
        let terms = (0..rows)
            .map(|i| {
                let u: f64 = self.u[self.u_ptr[i]..self.u_ptr[i + 1]]
                    .iter()
                    .map(|&(j, x)| (x * v[j]).abs())
                    .sum();
                let phi: f64 = self.phi[self.phi_ptr[i]..self.phi_ptr[i + 1]]
                    .iter()
                    .map(|&(dof, p)| (p * y[dof]).abs())
                    .sum();
                u + phi
            })
            .collect();
        ((0..rows).map(|i| self.m_row(i, v, &y)).collect(), terms)
    }
}

struct State<'a> {
    s: &'a Structure<'a>,
    m: usize,
    /// Variable of each row: i < m is w_i, m + j is z_j, 2 m is z0.
    basis: Vec<usize>,
    w_row: Vec<usize>,
    z_row: Vec<usize>,
    z0_row: usize,
    upd: Updated<'a>,
    /// LCP row of each condition (NONE outside).
    row_of: Vec<usize>,
    /// Phi and U by LCP row.
    rows: Rows,
    d: Vec<f64>,
    b: Vec<f64>,
    /// Columns of B^-1 (by index, ascending) for the lexicographic test.
    lex: Vec<(usize, Vec<f64>)>,
}

impl State<'_> {
    /// sum_k M_i,Z[k] x_k = U_iZ x + Phi_i^T y (y = -K^-1 Phi_Z x), from x by LCP row
    /// ([`State::by_row`]).
    fn m_row(&self, i: usize, x: &[f64], y: &[f64]) -> f64 {
        self.rows.m_row(i, x, y)
    }

    /// x over the current Z, put on the LCP rows (0 elsewhere).
    fn by_row(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.m];
        for (&c, &v) in self.upd.current().iter().zip(x) {
            out[self.row_of[c]] = v;
        }
        out
    }

    /// M v over all rows and the rounding scale of each ([`Rows::product`]).
    fn product(&self, v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        self.rows.product(self.s, v)
    }

    /// B^-1 a, by basis row.
    fn solve(&self, a: &[f64]) -> Vec<f64> {
        let r: Vec<f64> = self
            .upd
            .current()
            .iter()
            .map(|&c| -a[self.row_of[c]])
            .collect();
        let sol = if self.z0_row == NONE {
            self.upd.solve_cols(&Mat::from_fn(r.len(), 1, |k, _| r[k]))
        } else {
            self.upd.solve_with_fixed(&r)
        };
        self.assemble(sol, |i, s, y| a[i] + self.m_row(i, s, y))
    }

    /// B^-1 A_e for the entering variable e, with z_j's solved border column (for
    /// [`Updated::add_solved`]). A w_e enters only with z0 basic and e the index p, so A_e = e_p
    /// has no part on Z; a z_j's column comes from its border solve
    /// ([`Updated::border_solve`]): A_e = -M_j, and no column of M is formed.
    fn entering(&self, e: usize) -> (Vec<f64>, Option<Mat<f64>>) {
        let m = self.m;
        if e < m {
            let t = self.upd.solve_fixed();
            let sol = Mat::from_fn(
                t.nrows(),
                2,
                |i, col| if col == 0 { 0.0 } else { t[(i, 0)] },
            );
            return (
                self.assemble(sol, |i, _, _| f64::from(u8::from(i == e))),
                None,
            );
        }
        let cj = self.s.incl[e - m];
        let g = self.upd.border_solve(cj);
        let sol = if self.z0_row == NONE {
            self.upd
                .correct(&[g.col_as_slice(0)], |c, _| self.upd.u(c, cj))
        } else {
            self.upd
                .correct_with_fixed(g.col_as_slice(0), |c| self.upd.u(c, cj))
        };
        // a_i + (M s)_i with a = -M_j: -U_ij + U_iZ s + Phi_i^T y, y = K^-1 (Phi_j - Phi_Z s).
        let col = self.assemble(sol, |i, s, y| {
            self.m_row(i, s, y) - self.upd.u(self.s.incl[i], cj)
        });
        (col, Some(g))
    }

    /// The basic values from [y_s; s] over Z (the first column of `sol`), with
    /// h(i, s, y_s) = a_i + (M s)_i for a row i (s by LCP row, [`State::by_row`]):
    /// x_Z = s - t x0 with t the covering vector's fixed solve (the second column of `sol`,
    /// present when z0 is basic) and x0 from row p when z0 is basic, then
    /// x_i = a_i + M_iZ x_Z + d_i x0 for the basic w's.
    fn assemble(&self, sol: Mat<f64>, h: impl Fn(usize, &[f64], &[f64]) -> f64) -> Vec<f64> {
        let n = self.s.stiff.map.nfree;
        let (ys, s) = sol.col_as_slice(0).split_at(n);
        let zj: Vec<usize> = self.upd.current().iter().map(|&c| self.row_of[c]).collect();
        let sr = self.by_row(s);
        let mut out = vec![0.0; self.m];
        if self.z0_row == NONE {
            for (k, &j) in zj.iter().enumerate() {
                out[self.z_row[j]] = s[k];
            }
            for i in 0..self.m {
                if self.w_row[i] != NONE {
                    out[self.w_row[i]] = h(i, &sr, ys);
                }
            }
            return out;
        }
        let p = (0..self.m)
            .find(|&i| self.w_row[i] == NONE && self.z_row[i] == NONE)
            .expect("z0 basic leaves one index with w and z nonbasic");
        let (yt, t) = sol.col_as_slice(1).split_at(n);
        let tr = self.by_row(t);
        let x0 = -h(p, &sr, ys) / (self.d[p] - self.m_row(p, &tr, yt));
        for (k, &j) in zj.iter().enumerate() {
            out[self.z_row[j]] = s[k] - t[k] * x0;
        }
        out[self.z0_row] = x0;
        for i in 0..self.m {
            if self.w_row[i] != NONE {
                out[self.w_row[i]] = h(i, &sr, ys) - x0 * (self.m_row(i, &tr, yt) - self.d[i]);
            }
        }
        out
    }

    /// The lexicographic test from column `from` of B^-1 on for a few candidates, by their rows
    /// of B^-1 (two solves each with z0 basic, [`State::inverse_row`]) instead of by columns
    /// (one solve per column not kept: a tie of two rows can last dozens of columns).
    // The loop walks the columns across the candidates' rows.
    #[allow(clippy::needless_range_loop)]
    fn by_rows(&self, col: &[f64], mut cand: Vec<usize>, from: usize) -> usize {
        let rows: Vec<Vec<f64>> = cand.iter().map(|&r| self.inverse_row(r)).collect();
        let col_scale = col.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut alive: Vec<usize> = (0..cand.len()).collect();
        for c in from..self.m {
            if alive.len() == 1 {
                break;
            }
            let theta = alive
                .iter()
                .map(|&k| rows[k][c] / col[cand[k]])
                .fold(f64::INFINITY, f64::min);
            let v_scale = alive.iter().fold(0.0f64, |a, &k| a.max(rows[k][c].abs()));
            let tol = TIE_TOLERANCE * (v_scale + theta.abs() * col_scale);
            let tied: Vec<usize> = alive
                .iter()
                .copied()
                .filter(|&k| rows[k][c] - theta * col[cand[k]] <= tol)
                .collect();
            if tied.is_empty() {
                // Only through NaN: keep the previous candidates.
                break;
            }
            alive = tied;
        }
        cand = alive.iter().map(|&k| cand[k]).collect();
        *cand
            .iter()
            .max_by(|&&i, &&j| col[i].total_cmp(&col[j]))
            .expect("candidates")
    }

    /// Row r of B^-1 (entries by column index), from B^T rho = e_r: rho is e_i on the basic w's
    /// if w_i is basic in row r (else 0); on Z (and, with z0 basic, on the index p)
    /// M_ZZ rho_Z + M_Zp rho_p = -M_Zi (or -e_j if z_j is basic in row r) and
    /// d_Z rho_Z + d_p rho_p = -d_i (0 if z_j is, -1 if z0 is), without the p terms and the d
    /// equation for a complementary basis.
    fn inverse_row(&self, r: usize) -> Vec<f64> {
        let (m, n) = (self.m, self.s.stiff.map.nfree);
        let z = self.upd.current();
        // sigma_k = M_ZZ^-1 M_Zk.
        let sigma = |k: usize| {
            let ck = self.s.incl[k];
            let g = self.upd.border_solve(ck);
            let sol = self
                .upd
                .correct(&[g.col_as_slice(0)], |c, _| self.upd.u(c, ck));
            sol.col_as_slice(0)[n..].to_vec()
        };
        let v = self.basis[r];
        let (base, d_rhs): (Vec<f64>, f64) = if v < m {
            (sigma(v).iter().map(|x| -x).collect(), -self.d[v])
        } else if v < 2 * m {
            let at = self
                .upd
                .position(self.s.incl[v - m])
                .expect("a basic z is in Z");
            let e = Mat::from_fn(z.len(), 1, |k, _| if k == at { -1.0 } else { 0.0 });
            (self.upd.solve_cols(&e).col_as_slice(0)[n..].to_vec(), 0.0)
        } else {
            (vec![0.0; z.len()], -1.0)
        };
        let mut row = vec![0.0; m];
        let p = (self.z0_row != NONE).then(|| {
            (0..m)
                .find(|&i| self.w_row[i] == NONE && self.z_row[i] == NONE)
                .expect("z0 basic leaves one index with w and z nonbasic")
        });
        let (sp, rho_p) = match p {
            None => (vec![0.0; z.len()], 0.0),
            Some(p) => {
                let dz = |x: &[f64]| -> f64 {
                    z.iter()
                        .zip(x)
                        .map(|(&c, xi)| self.d[self.row_of[c]] * xi)
                        .sum()
                };
                let sp = sigma(p);
                // rho_Z = base - sp rho_p, d_Z rho_Z + d_p rho_p = d_rhs.
                let rho_p = (d_rhs - dz(&base)) / (self.d[p] - dz(&sp));
                row[p] = rho_p;
                (sp, rho_p)
            }
        };
        for (k, &c) in z.iter().enumerate() {
            row[self.row_of[c]] = base[k] - sp[k] * rho_p;
        }
        if v < m {
            row[v] = 1.0;
        }
        row
    }

    /// Keeps column c of B^-1 for the lexicographic test, the [`LEX_COLUMNS`] of the smallest
    /// indices at most.
    fn remember(&mut self, c: usize, v: Vec<f64>) {
        let at = self.lex.partition_point(|(k, _)| *k < c);
        self.lex.insert(at, (c, v));
        self.lex.truncate(LEX_COLUMNS);
    }

    /// The leaving row among `cand` for the entering column `col`: the lexicographic minimum
    /// of (b_i, (B^-1)_i,:) / col_i, z0's row first among the rows tied at level 0.
    fn leaving_row(&mut self, col: &[f64], mut cand: Vec<usize>) -> usize {
        let col_scale = col.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for level in 0..=self.m {
            if cand.len() == 1 {
                return cand[0];
            }
            let v: Vec<f64> = if level == 0 {
                self.b.clone()
            } else {
                let c = level - 1;
                if self.w_row[c] != NONE {
                    // Column c of B^-1 is the unit vector of w_c's row.
                    let r = self.w_row[c];
                    if cand.len() > 1 {
                        cand.retain(|&i| i != r);
                    }
                    continue;
                }
                match self.lex.iter().position(|(k, _)| *k == c) {
                    Some(at) => self.lex[at].1.clone(),
                    None if cand.len() <= ROW_TIES => return self.by_rows(col, cand, c),
                    None => {
                        let mut e = vec![0.0; self.m];
                        e[c] = 1.0;
                        let v = self.solve(&e);
                        self.remember(c, v.clone());
                        v
                    }
                }
            };
            let theta = cand
                .iter()
                .map(|&i| v[i] / col[i])
                .fold(f64::INFINITY, f64::min);
            let v_scale = cand.iter().fold(0.0f64, |a, &i| a.max(v[i].abs()));
            let tol = TIE_TOLERANCE * (v_scale + theta.abs() * col_scale);
            let tied: Vec<usize> = cand
                .iter()
                .copied()
                .filter(|&i| v[i] - theta * col[i] <= tol)
                .collect();
            if tied.is_empty() {
                break;
            }
            if level == 0 {
                if let Some(&r) = tied.iter().find(|&&i| i == self.z0_row) {
                    return r;
                }
            }
            cand = tied;
        }
        *cand
            .iter()
            .max_by(|&&i, &&j| col[i].total_cmp(&col[j]))
            .expect("candidates")
    }

    /// Exchanges the variable of row r for `e`, with e's column `col`. Err on a zero or
    /// non-finite pivot or basic value (`Breakdown`) or a failed refactor (`Factor`).
    fn pivot(
        &mut self,
        r: usize,
        e: usize,
        col: &[f64],
        g: Option<Mat<f64>>,
    ) -> Result<(), FallbackReason> {
        let m = self.m;
        let p = col[r];
        if p == 0.0 || !p.is_finite() {
            return Err(FallbackReason::Breakdown);
        }
        let theta = self.b[r] / p;
        for (bi, ci) in self.b.iter_mut().zip(col) {
            *bi -= theta * ci;
        }
        self.b[r] = theta;
        // The kept columns of B^-1 follow the same Gauss-Jordan step.
        for (_, v) in self.lex.iter_mut() {
            let vr = v[r] / p;
            for (vi, ci) in v.iter_mut().zip(col) {
                *vi -= vr * ci;
            }
            v[r] = vr;
        }
        let left = self.basis[r];
        if e < m {
            // Column e becomes the unit vector of row r.
            self.lex.retain(|(k, _)| *k != e);
        }
        if left < m {
            // Column `left` was e_r: it becomes -col / p with 1 / p in row r.
            let mut v: Vec<f64> = col.iter().map(|ci| -ci / p).collect();
            v[r] = 1.0 / p;
            if self.lex.len() < LEX_COLUMNS || self.lex.last().is_some_and(|(k, _)| left < *k) {
                self.remember(left, v);
            }
        }
        self.basis[r] = e;
        if left < m {
            self.w_row[left] = NONE;
        } else if left < 2 * m {
            self.z_row[left - m] = NONE;
            self.upd.remove(self.s.incl[left - m]);
        } else {
            self.z0_row = NONE;
        }
        if e < m {
            self.w_row[e] = r;
        } else if e < 2 * m {
            self.z_row[e - m] = r;
            let c = self.s.incl[e - m];
            self.upd.add_solved(c, g);
        } else {
            self.z0_row = r;
        }
        if self.upd.changes() >= REFACTOR_CHANGES {
            self.upd.refactor()?;
        }
        if self.b.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(FallbackReason::Breakdown)
        }
    }

    /// (z, w) of the basic solution.
    fn point(&self) -> (Vec<f64>, Vec<f64>) {
        let m = self.m;
        let (mut z, mut w) = (vec![0.0; m], vec![0.0; m]);
        for (r, &v) in self.basis.iter().enumerate() {
            if v < m {
                w[v] = self.b[r];
            } else if v < 2 * m {
                z[v - m] = self.b[r];
            }
        }
        (z, w)
    }
}

/// Lemke's method from the complementary basis with z basic exactly for the `guess`ed rows (as
/// [`super::lemke::solve_lemke_warm`]: the answer if feasible, otherwise z0 enters with the
/// covering vector d = B 1), on the bordered factor. `Ok` only for a `Solved` solution whose
/// certificate holds; `Err` with the pivots spent and the reason ([`FallbackReason`]) for any
/// other end, after which the caller runs the dense warm start (which walks the same path
/// again with its own rounding scales, then its cold start).
///
/// A path that ends in a complementary basis whose certificate does not hold starts once more
/// from that basis, and the pivots of both count. Near a collapse the last basis can be so
/// ill-conditioned that its solve leaves a degenerate basic z negative: on the footing's level
/// 8 (24,143 dofs), in the increment into collapse, the path from the interior-point
/// prediction ended after 1,437 pivots with min z = -1.8e-6 (-1.3e-7 of its scale, beyond the
/// acceptance tolerance sqrt(eps)); from that basis Lemke was certified after 3 more pivots,
/// and the increment took 9,806 pivots in all instead of 16,228 (a pair of runs at the same
/// time: the increment 99 s against 156 s, the whole run 187 s against 242 s). No unit test
/// reproduces such a basis; the answer is certified either way, and the run's time is the
/// measure.
pub fn solve_lemke_bordered(
    s: &Structure,
    q: &[f64],
    settings: &LemkeSettings,
    guess: &[bool],
) -> Result<LcpSolution, Fallback> {
    match lemke_path(s, q, settings, guess) {
        Err((f, Some(last))) => match lemke_path(s, q, settings, &last) {
            Ok(mut sol) => {
                sol.pivots += f.pivots;
                Ok(sol)
            }
            Err((mut g, _)) => {
                g.pivots += f.pivots;
                Err(g)
            }
        },
        other => other.map_err(|(f, _)| f),
    }
}

/// One Lemke path of [`solve_lemke_bordered`]; a complementary basis whose certificate does not
/// hold comes back with its basic set (z basic per LCP row).
fn lemke_path(
    s: &Structure,
    q: &[f64],
    settings: &LemkeSettings,
    guess: &[bool],
) -> Result<LcpSolution, (Fallback, Option<Vec<bool>>)> {
    let fallback = |pivots, reason| Err((Fallback { pivots, reason }, None));
    let m = q.len();
    let g: Vec<usize> = (0..m).filter(|&i| guess[i]).collect();
    let z0: Vec<usize> = g.iter().map(|&i| s.incl[i]).collect();
    let upd = match Updated::new(s.stiff, s.cs, s.block_of, &z0) {
        Ok(upd) => upd,
        Err(e) => return fallback(0, e.into()),
    };
    let mut row_of = vec![NONE; s.cs.len()];
    for (i, &c) in s.incl.iter().enumerate() {
        row_of[c] = i;
    }
    let rows = Rows::new(s, &row_of);
    let mut st = State {
        s,
        m,
        basis: (0..m).map(|i| if guess[i] { m + i } else { i }).collect(),
        w_row: (0..m).map(|i| if guess[i] { NONE } else { i }).collect(),
        z_row: (0..m).map(|i| if guess[i] { i } else { NONE }).collect(),
        z0_row: NONE,
        upd,
        row_of,
        rows,
        d: vec![0.0; m],
        b: Vec::new(),
        lex: Vec::new(),
    };
    st.b = st.solve(q);
    let q_scale = q.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let done = |st: &State, pivots: usize| {
        let (z, w_basis) = st.point();
        let (mz, terms) = st.product(&z);
        let w: Vec<f64> = q.iter().zip(&mz).map(|(q, v)| q + v).collect();
        let q_terms = q
            .iter()
            .zip(&terms)
            .fold(0.0f64, |a, (q, t)| a.max(q.abs()).max(*t));
        let certificate = Certificate::of_product(&z, &w, &w_basis, q_terms);
        if certificate.holds(ACCEPT_TOLERANCE) {
            Ok(LcpSolution {
                z,
                w,
                status: LcpStatus::Solved,
                pivots,
                certificate,
                basis: None,
            })
        } else {
            let basic: Vec<bool> = st.z_row.iter().map(|&r| r != NONE).collect();
            Err((
                Fallback {
                    pivots,
                    reason: FallbackReason::Certificate,
                },
                Some(basic),
            ))
        }
    };
    if st.b.iter().all(|&x| x >= -1e-14 * q_scale) {
        for x in st.b.iter_mut() {
            *x = x.max(0.0);
        }
        return done(&st, 0);
    }
    // d = B 1: 1 on the basic w's rows, minus the sum of the basic z's columns. A covering
    // vector on the infeasible rows only (B^-1 d = 1 where b < 0, 0 elsewhere, so that z0
    // leaves the feasible basic values alone) was measured worse on the footing (a throwaway
    // driver): level 7 5,669 pivots against 4,957 (the increment into collapse 2,608 against
    // 2,118), and on level 8 the fourth pass of step 14 had not ended after three minutes (308
    // pivots with B 1).
    let in_g: Vec<f64> = guess.iter().map(|&a| f64::from(u8::from(a))).collect();
    st.d = if g.is_empty() {
        vec![0.0; m]
    } else {
        st.product(&in_g).0
    };
    for (di, &a) in st.d.iter_mut().zip(&in_g) {
        *di = 1.0 - a - *di;
    }
    let mut fixed = vec![0.0; s.cs.len()];
    for (i, &c) in s.incl.iter().enumerate() {
        fixed[c] = st.d[i];
    }
    st.upd.set_fixed(fixed);
    let limit = settings.pivot_limit(m);
    if limit == 0 {
        return fallback(0, FallbackReason::PivotLimit);
    }
    // z0 enters with B^-1 (-d) = -1: the row of the most negative b leaves.
    let col = vec![-1.0; m];
    let pos: Vec<f64> = vec![1.0; m];
    let r = st.leaving_row(&pos, (0..m).collect());
    let mut left = st.basis[r];
    if let Err(reason) = st.pivot(r, 2 * m, &col, None) {
        return fallback(1, reason);
    }
    let mut pivots = 1;
    loop {
        if pivots >= limit {
            return fallback(pivots, FallbackReason::PivotLimit);
        }
        let entering = if left < m { left + m } else { left - m };
        let (col, g) = st.entering(entering);
        let col_scale = col.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let cand: Vec<usize> = (0..m)
            .filter(|&i| col[i] > settings.pivot_tolerance * col_scale)
            .collect();
        if col.iter().any(|x| !x.is_finite()) {
            return fallback(pivots, FallbackReason::Breakdown);
        }
        if cand.is_empty() {
            return fallback(pivots, FallbackReason::Ray);
        }
        let r = st.leaving_row(&col, cand);
        left = st.basis[r];
        if let Err(reason) = st.pivot(r, entering, &col, g) {
            return fallback(pivots + 1, reason);
        }
        pivots += 1;
        if left == 2 * m {
            // Refinement: the basic values from the final basis afresh.
            st.b = st.solve(q);
            return done(&st, pivots);
        }
    }
}

/// `f` on the structure whose LCP rows are all of `cs`'s conditions in order (the tests' LCPs).
#[cfg(test)]
pub(crate) fn on_all_rows<T>(
    stiff: &Stiffness,
    cs: &Conditions,
    f: impl FnOnce(&Structure) -> T,
) -> T {
    let incl: Vec<usize> = (0..cs.len()).collect();
    let block_of = cs.block_index();
    f(&Structure {
        stiff,
        cs,
        incl: &incl,
        block_of: &block_of,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcp::lemke::solve_lemke_warm;
    use crate::lcp::Lcp;

    /// M = U - Phi^T K^-1 Phi of a condition system (no constrained dofs) in full, column by
    /// column.
    fn dense_lcp(stiff: &Stiffness, cs: &Conditions, q: &[f64]) -> Lcp {
        let block_of = cs.block_index();
        let x: Vec<Vec<f64>> = (0..cs.len())
            .map(|j| {
                let mut f = vec![0.0; stiff.map.nfree];
                for &(g, v) in &cs.phi[j] {
                    f[g] += v;
                }
                stiff.solve(&f)
            })
            .collect();
        let m = Mat::from_fn(cs.len(), cs.len(), |i, j| {
            let phi_kx: f64 = cs.phi[i].iter().map(|&(g, v)| v * x[j][g]).sum();
            cs.u_entry(&block_of, i, j) - phi_kx
        });
        Lcp { m, q: q.to_vec() }
    }

    /// Lemke on the bordered basis of all of `cs`'s conditions against the dense path on
    /// [`dense_lcp`]: the same pivots, z and w (entries of order 0.1 to 10, so rounding of
    /// order 1e-15) and a certificate that holds; returns the pivots.
    fn assert_as_dense(stiff: &Stiffness, cs: &Conditions, q: &[f64], guess: &[bool]) -> usize {
        on_all_rows(stiff, cs, |s| assert_as_dense_on(s, q, guess))
    }

    fn assert_as_dense_on(s: &Structure, q: &[f64], guess: &[bool]) -> usize {
        let lcp = dense_lcp(s.stiff, s.cs, q);
        assert!(s.is_symmetric());
        let settings = LemkeSettings::default();
        let at = format!("q {q:?} guess {guess:?}");
        let dense = solve_lemke_warm(&lcp, &settings, guess);
        let sparse = solve_lemke_bordered(s, q, &settings, guess)
            .unwrap_or_else(|f| panic!("{at}: no solution {f}"));
        assert_eq!(dense.status, LcpStatus::Solved, "{at}");
        assert_eq!(sparse.pivots, dense.pivots, "{at}");
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(
            close(&sparse.z, &dense.z),
            "{at}: {:?} {:?}",
            sparse.z,
            dense.z
        );
        assert!(
            sparse.certificate.holds(1e-12),
            "{at}: {:?}",
            sparse.certificate
        );
        // Its w = q + M z, from one solve with K instead of M's columns, is the dense path's.
        assert!(
            close(&sparse.w, &dense.w),
            "{at}: {:?} {:?}",
            sparse.w,
            dense.w
        );
        dense.pivots
    }

    /// On [`super::super::bordered::lattice`], whose factor has wide supernodes and border
    /// solves whose forward passes skip some: the dense path's pivots, from the cold start and
    /// from a guess.
    #[test]
    fn matches_the_dense_path_on_a_lattice() {
        let (stiff, cs) = super::super::bordered::lattice();
        let q = [-1.0, 0.5, -2.0, -0.3, 0.2, -1.5, -0.7, -0.1, 1.0, -2.5];
        let mut guess = [false; 10];
        let cold = assert_as_dense(&stiff, &cs, &q, &guess);
        assert!(cold > 3, "{cold} pivots");
        for i in [0, 2, 5] {
            guess[i] = true;
        }
        assert_as_dense(&stiff, &cs, &q, &guess);
    }

    /// A path long enough to refactor the reference factor on the way ([`REFACTOR_CHANGES`]):
    /// a chain of n dofs (neighbours and ground joined by unit springs) with one condition per
    /// dof, Phi = e_i and U = 10. K (a Laplacian plus I) is an M-matrix with eigenvalues at least
    /// 1, so K^-1 is entrywise positive with eigenvalues at most 1, M = 10 I - K^-1 is a Z-matrix
    /// with eigenvalues at least 9, hence M^-1 >= 0 without a zero row, and q < 0 makes
    /// z = -M^-1 q > 0: every condition active. From the cold start Z grows from empty to all
    /// n > REFACTOR_CHANGES conditions while the reference is the empty set, so its changes
    /// reach the threshold and the factor is made anew at least once before the dense path's
    /// pivots end.
    #[test]
    fn a_path_that_refactors_matches_the_dense_path() {
        use crate::assembly::DofMap;
        use crate::point::Point;
        let n = REFACTOR_CHANGES + 34;
        let mut points: Vec<Point> = (0..n)
            .map(|i| Point::spring(vec![i], &[1.0], 1.0))
            .collect();
        points.extend((1..n).map(|i| Point::spring(vec![i - 1, i], &[-1.0, 1.0], 1.0)));
        let stiff = Stiffness::assemble(&points, DofMap::new(n, &[])).unwrap();
        let mut cs = Conditions::default();
        for i in 0..n {
            cs.push_block(i, &[i], |_, _| 1.0, |_, _| 1.0, vec![10.0], &[0.0], &[0.0]);
        }
        // Distinct entries, so no ratio test ties.
        let q: Vec<f64> = (0..n).map(|i| -1.0 - 0.01 * i as f64).collect();
        let pivots = assert_as_dense(&stiff, &cs, &q, &vec![false; n]);
        assert!(pivots > n, "{pivots} pivots for {n} active conditions");
    }

    /// Lemke on the bordered factor walks the dense path's pivots to the same solution: from
    /// the cold start and from guesses (feasible at once, and not), on right-hand sides with
    /// ties (equal and zero entries of q).
    #[test]
    fn matches_the_dense_path() {
        let (stiff, cs) = super::super::bordered::chain();
        for q in [
            [-1.0, -2.0, 0.5, -0.3],
            [-1.0, -1.0, -1.0, -1.0],
            [0.0, -3.0, 0.0, -1.0],
            [2.0, -0.5, -4.0, 0.0],
        ] {
            for guess in [
                [false; 4],
                [true, false, false, false],
                [true, true, true, false],
            ] {
                assert_as_dense(&stiff, &cs, &q, &guess);
            }
        }
    }

    /// Lemke's path on an LCP without solution ends on a ray: the bordered path reports it as
    /// no solution (the caller falls back to the dense path, whose ray is the proof), and a
    /// guessed basis whose A_Z is indefinite as a failed factor before any pivot.
    #[test]
    fn a_ray_is_not_a_solution() {
        // -M has no solution with q < 0 along a direction M does not reach: with M positive
        // definite every q has one, so take M's negative through U: U = 0 makes M = -Phi^T K^-1 Phi.
        let (stiff, mut cs) = super::super::bordered::chain();
        for b in cs.blocks.iter_mut() {
            b.u.iter_mut().for_each(|u| *u = 0.0);
        }
        let incl = [3];
        let block_of = cs.block_index();
        let s = Structure {
            stiff: &stiff,
            cs: &cs,
            incl: &incl,
            block_of: &block_of,
        };
        // M = -1 (Phi = e0, K^-1_00 = 1), q = -1: w = -z - 1 >= 0 has no z >= 0.
        let lcp = Lcp {
            m: Mat::from_fn(1, 1, |_, _| -1.0),
            q: vec![-1.0],
        };
        let f = solve_lemke_bordered(&s, &lcp.q, &LemkeSettings::default(), &[false])
            .expect_err("a ray is no solution");
        assert!(matches!(f.reason, FallbackReason::Ray), "{f}");
        // Guessed basic, M_ZZ = -1 is not positive definite: A_Z has no Cholesky factor.
        let f = solve_lemke_bordered(&s, &lcp.q, &LemkeSettings::default(), &[true])
            .expect_err("no factor of an indefinite A_Z");
        assert!(
            matches!(
                f.reason,
                FallbackReason::Factor(BorderedError::NotPositiveDefinite(_))
            ) && f.pivots == 0,
            "{f}"
        );
    }
}
