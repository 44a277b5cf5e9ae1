//! Lemke's complementary pivoting algorithm with a covering vector and a lexicographic ratio test.
//!
//! The LCP (paper eq. 50) `w - M z = q, w >= 0, z >= 0, w^T z = 0` is augmented with the artificial
//! variable z0 and the covering vector d > 0 (paper eq. 61, where d = i_m, the vector of ones):
//!
//! ```text
//!     w - M z - d z0 = q,    w, z, z0 >= 0,    w^T z = 0.
//! ```
//!
//! Starting from the basis {w} and z0 = max_i(-q_i / d_i) (paper eq. 61: Z0 = -min q_i for d = 1),
//! the first pivot brings z0 into the basis in place of the w_r of the largest -q_r / d_r (the
//! most negative w_r for d = 1; lexicographic on ties), which gives the
//! almost complementary basic feasible solution of paper eq. 62, `w = q + d z0, z = 0`. Each later
//! pivot brings in the complement of the variable that just left, with a ratio test that keeps the
//! basic solution feasible, until z0 leaves (a solution, `Solved`) or the entering column has no
//! positive entry (a secondary ray, `RayTermination`).
//!
//! # Implementation
//! * Revised form with an explicit inverse `B^-1` (`Inverse`) and `b = B^-1 q`, updated by one
//!   Gauss-Jordan step per pivot (allocating only a new stored column and the list of the columns
//!   to update). Column c of B^-1 is a
//!   unit vector while w_c is basic, so only the columns of the nonbasic w's (one per basic z and
//!   z0) are stored: a pivot and an entering column `B^-1 A_e` (from the ORIGINAL M) cost
//!   O(m s) for s stored columns, not O(m^2). Since the start basis is the identity, B^-1 is also
//!   exactly what the lexicographic rule needs.
//! * Lexicographic ratio test (degeneracy resolution, which also excludes cycling): among the rows
//!   that block the entering variable, the leaving row is the lexicographic minimum of
//!   `(b_i, binv_i,:) / col_i`. The rows of `binv` are linearly independent, so the minimum is
//!   unique in exact arithmetic. Ties are decided with a rounding-level tolerance (see
//!   [`TIE_TOLERANCE`]); exact ties (many yield points reaching the same plane in one step) are the
//!   common case this resolves.
//! * An entry `col_i` only blocks if `col_i > pivot_tolerance * max_k |binv_ik| * |A_e|_1`, i.e. if
//!   it is clearly larger than the rounding error with which it was computed (an exact zero computed
//!   as 1e-17 must never be pivoted on). This is invariant under a uniform scaling of (M, q) and
//!   of a column (see the ratio test `lexmin` for the scope).
//! * After `Solved`, the basic solution is refined (fixed-precision iterative refinement with the
//!   current inverse against the residual computed from the original M, q), then `w = q + M z` is
//!   recomputed from the original data and the [`Certificate`] is filled in.
//!
//! Worst-case pivot counts grow exponentially with m (Murty 1978); the pivot limit is therefore a
//! real stop criterion, not a formality.

use super::{certificate, Certificate, Columns, LcpSolution, LcpStatus, LcpView};

/// Relative tolerance below which two lexicographic ratios count as tied.
///
/// Row i ties with the minimal ratio theta of a level if `v_i - theta col_i` (the value row i would
/// have after the step) is at most `TIE_TOLERANCE` times that row's rounding scale (see `lexmin`).
/// 2^-40 (about 1e-12) leaves a factor of about 1e4 over double rounding for error growth along the
/// pivot path and is far below any genuine difference of ratios in the problems we solve.
pub const TIE_TOLERANCE: f64 = 9.094947017729282e-13; // 2^-40

/// Relative acceptance level of the final certificate: if a `Solved` basis, after refinement, does not
/// satisfy [`Certificate::holds`] at this level, accuracy was lost and the status is reported as
/// `NumericalBreakdown` instead (z and w are still returned). sqrt(eps) is a very loose bar: passing
/// it does not mean the solution is accurate to it, failing it means the result is wrong.
pub const ACCEPT_TOLERANCE: f64 = 1.4901161193847656e-8; // sqrt(eps)

/// Settings of [`solve_lemke`].
#[derive(Debug, Clone, PartialEq)]
pub struct LemkeSettings {
    /// Maximum number of pivots (the initial z0 pivot included). `None` means `100 * (m + 1)`.
    pub max_pivots: Option<usize>,
    /// Relative pivot tolerance: an entry of the entering column blocks (may be pivoted on) only if
    /// it exceeds `pivot_tolerance` times its rounding scale `max_k |(B^-1)_ik| * |A_e|_1`
    /// (A_e the entering column of [I, -M, -d]). Default 1e-11.
    pub pivot_tolerance: f64,
    /// The covering vector d (paper eq. 61 uses d = (1, ..., 1)); `None` means all ones. Every
    /// entry must be positive and finite.
    pub covering: Option<Vec<f64>>,
}

impl Default for LemkeSettings {
    fn default() -> Self {
        LemkeSettings {
            max_pivots: None,
            pivot_tolerance: 1e-11,
            covering: None,
        }
    }
}

impl LemkeSettings {
    /// The pivot limit used for an LCP of size m.
    pub fn pivot_limit(&self, m: usize) -> usize {
        self.max_pivots.unwrap_or(100 * (m + 1))
    }
}

/// Marks a unit column of B^-1 (no slot) and a free slot.
const UNIT: usize = usize::MAX;

/// B^-1 in structured form.
///
/// Column c of B^-1 (c an original row of the LCP) is the unit vector e_r while w_c is basic in
/// row r: the start basis is the identity (or, warm, has unit columns for the unguessed rows),
/// and a Gauss-Jordan step on row r' != r leaves e_r unchanged. Only the other columns, those of
/// the nonbasic w's (one per basic z, plus one for z0), are stored densely, one "slot" each. Every
/// product with B^-1 and every pivot therefore costs O(m s) for s stored columns instead of
/// O(m^2): on the footing LCPs s is about half of m.
#[derive(Debug, Clone)]
struct Inverse {
    n: usize,
    /// Slot k holds column `slot_col[k]` of B^-1 in `g[k n..(k + 1) n]` (UNIT: the slot is free).
    g: Vec<f64>,
    slot_col: Vec<usize>,
    /// Slot of each column of B^-1, UNIT for a unit column.
    slot: Vec<usize>,
    free: Vec<usize>,
    /// Variable in each basis row: i < n is w_i, n + j is z_j, 2n is z0.
    basis: Vec<usize>,
}

impl Inverse {
    /// The inverse of the start basis {w} (B = I).
    fn identity(n: usize) -> Self {
        Inverse {
            n,
            g: Vec::new(),
            slot_col: Vec::new(),
            slot: vec![UNIT; n],
            free: Vec::new(),
            basis: (0..n).collect(),
        }
    }

    /// Stores column c of B^-1 in a slot (zero-filled) and returns the slot.
    fn alloc(&mut self, c: usize) -> usize {
        let n = self.n;
        let k = match self.free.pop() {
            Some(k) => {
                self.g[k * n..(k + 1) * n].fill(0.0);
                self.slot_col[k] = c;
                k
            }
            None => {
                self.g.resize(self.g.len() + n, 0.0);
                self.slot_col.push(c);
                self.slot_col.len() - 1
            }
        };
        self.slot[c] = k;
        k
    }

    /// Column c of B^-1 becomes a unit column again.
    fn release(&mut self, c: usize) {
        let k = self.slot[c];
        self.slot_col[k] = UNIT;
        self.free.push(k);
        self.slot[c] = UNIT;
    }

    /// The inverse of this basis extended to a larger LCP (M of its order) whose rows `old_rows`
    /// are this basis's rows with the same entries of M and q, with w basic in every other row.
    /// In the order (old rows, new rows) the new basis is [[B, 0], [X, I]], X the new rows of the
    /// old basic columns (X_ir = -M_ij for z_j basic in row r, 0 for a basic w), so its inverse
    /// is [[B^-1, 0], [-X B^-1, I]]: every unit column stays one, and a stored column c gains the
    /// new entries sum_r M_ij(r) (B^-1)_rc over the rows r with a basic z_j(r), one product.
    /// None if z0 is basic (a basis that did not end solved).
    fn extended(&self, m: &dyn Columns, old_rows: &[usize]) -> Option<Inverse> {
        let (n0, n) = (self.n, m.order());
        assert_eq!(old_rows.len(), n0, "one new row per old row");
        if self.basis.contains(&(2 * n0)) {
            return None;
        }
        let mut out = Inverse::identity(n);
        let mut is_old = vec![false; n];
        for (r, &v) in self.basis.iter().enumerate() {
            out.basis[old_rows[r]] = if v < n0 {
                old_rows[v]
            } else {
                n + old_rows[v - n0]
            };
            is_old[old_rows[r]] = true;
        }
        let new_rows: Vec<usize> = (0..n).filter(|&i| !is_old[i]).collect();
        let z_rows: Vec<(usize, usize)> = (0..n0)
            .filter(|&r| self.basis[r] >= n0)
            .map(|r| (r, old_rows[self.basis[r] - n0]))
            .collect();
        let cols: Vec<(usize, &[f64])> = self.columns().collect();
        let z_cols: Vec<&[f64]> = z_rows.iter().map(|&(_, j)| m.column(j)).collect();
        let x = faer::Mat::from_fn(new_rows.len(), z_rows.len(), |a, b| z_cols[b][new_rows[a]]);
        let g = faer::Mat::from_fn(z_rows.len(), cols.len(), |a, b| cols[b].1[z_rows[a].0]);
        let xg = &x * &g;
        for (b, &(c, col)) in cols.iter().enumerate() {
            let k = out.alloc(old_rows[c]);
            let dst = &mut out.g[k * n..(k + 1) * n];
            for (&r, &v) in old_rows.iter().zip(col) {
                dst[r] = v;
            }
            for (a, &i) in new_rows.iter().enumerate() {
                dst[i] = xg[(a, b)];
            }
        }
        Some(out)
    }

    /// The stored columns: (column index, values).
    fn columns(&self) -> impl Iterator<Item = (usize, &[f64])> {
        self.slot_col
            .iter()
            .zip(self.g.chunks_exact(self.n.max(1)))
            .filter(|(&c, _)| c != UNIT)
            .map(|(&c, g)| (c, g))
    }

    /// (B^-1)_ic.
    fn entry(&self, i: usize, c: usize) -> f64 {
        match self.slot[c] {
            UNIT => f64::from(u8::from(self.basis[i] == c)),
            k => self.g[k * self.n + i],
        }
    }

    /// sum_k |(B^-1)_ik| |v_k|.
    fn row_abs_dot(&self, i: usize, v: &[f64]) -> f64 {
        let unit = self
            .basis
            .get(i)
            .filter(|&&c| c < self.n)
            .map_or(0.0, |&c| v[c].abs());
        self.columns()
            .fold(unit, |a, (c, g)| a + (g[i] * v[c]).abs())
    }

    /// out = B^-1 v and rownorm_i = max_k |(B^-1)_ik|, one pass over the stored columns.
    fn apply(&self, v: &[f64], out: &mut [f64], rownorm: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let c = self.basis[i];
            (out[i], rownorm[i]) = if c < n { (v[c], 1.0) } else { (0.0, 0.0) };
        }
        for (c, g) in self.columns() {
            let f = v[c];
            for ((o, r), x) in out.iter_mut().zip(rownorm.iter_mut()).zip(g) {
                *o += f * x;
                *r = r.max(x.abs());
            }
        }
    }

    /// Gauss-Jordan step on row r for the entering variable e with entering column `col`
    /// (= B^-1 A_e), on B^-1 and on the basic values b. With `next = Some((a, out, rownorm))` the
    /// same sweep over the stored columns also forms `out = B'^-1 a` and the row norms of the new
    /// inverse B'^-1 (what [`Inverse::apply`] would give after the step, in one pass over memory
    /// instead of two). Returns false on a zero or non-finite pivot or a non-finite value.
    fn pivot(
        &mut self,
        r: usize,
        e: usize,
        col: &[f64],
        b: &mut [f64],
        next: Option<(&[f64], &mut [f64], &mut [f64])>,
    ) -> bool {
        let n = self.n;
        let p = col[r];
        if !p.is_finite() || p == 0.0 {
            return false;
        }
        let inv = 1.0 / p;
        let leaving = self.basis[r];
        self.basis[r] = e;
        // An entering w_e makes column e the unit column of row r: its slot is freed, not updated.
        let entering = if e < n { self.slot[e] } else { UNIT };
        let mut next = next.map(|(a, out, rownorm)| {
            for i in 0..n {
                let c = self.basis[i];
                (out[i], rownorm[i]) = if c < n { (a[c], 1.0) } else { (0.0, 0.0) };
            }
            (a, out, rownorm)
        });
        // The stored columns to update, with v = g_r / p and (fused) the weight a_c of the next
        // entering column.
        let mut work: Vec<(&mut [f64], f64, f64)> = Vec::with_capacity(self.slot_col.len());
        for (k, g) in self.g.chunks_exact_mut(n).enumerate() {
            let c = self.slot_col[k];
            if c == UNIT || k == entering {
                continue;
            }
            let v = g[r] * inv;
            let f = next.as_ref().map_or(0.0, |(a, ..)| a[c]);
            work.push((g, v, f));
        }
        match next.as_mut() {
            // One pass: update the columns (row r apart: it becomes v) and add them to the next
            // entering column, COLUMN_GROUP columns per sweep over the rows (each column's
            // terms are added in the same order as one at a time: the same rounding).
            Some((_, out, rownorm)) => {
                for group in work.chunks_mut(COLUMN_GROUP) {
                    for range in [0..r, r + 1..n] {
                        let (c, o, rn) = (
                            &col[range.clone()],
                            &mut out[range.clone()],
                            &mut rownorm[range.clone()],
                        );
                        match <&mut [_; COLUMN_GROUP]>::try_from(&mut *group) {
                            Ok(full) => {
                                let v = full.each_ref().map(|t| t.1);
                                let f = full.each_ref().map(|t| t.2);
                                let gs = full.each_mut().map(|t| &mut t.0[range.clone()]);
                                update_columns(gs, v, f, c, o, rn);
                            }
                            Err(_) => {
                                for (g, v, f) in group.iter_mut() {
                                    update_columns([&mut g[range.clone()]], [*v], [*f], c, o, rn);
                                }
                            }
                        }
                    }
                    for (g, v, f) in group.iter_mut() {
                        g[r] = *v;
                        out[r] += *f * *v;
                        rownorm[r] = rownorm[r].max(v.abs());
                    }
                }
            }
            None => {
                for (g, v, _) in work {
                    if v != 0.0 {
                        for (x, cv) in g.iter_mut().zip(col) {
                            *x -= cv * v;
                        }
                    }
                    g[r] = v;
                }
            }
        }
        if leaving < n {
            // Column `leaving` was e_r: it becomes e_r / p - (col - p e_r) / p.
            let k = self.alloc(leaving);
            let g = &mut self.g[k * n..(k + 1) * n];
            for (x, cv) in g.iter_mut().zip(col) {
                *x = -cv * inv;
            }
            g[r] = inv;
            if let Some((a, out, rownorm)) = next.as_mut() {
                let f = a[leaving];
                for ((o, rn), x) in out.iter_mut().zip(rownorm.iter_mut()).zip(g) {
                    *o += f * *x;
                    *rn = rn.max(x.abs());
                }
            }
        }
        if e < n {
            self.release(e);
        }
        b[r] *= inv;
        let br = b[r];
        for (i, (bi, cv)) in b.iter_mut().zip(col).enumerate() {
            if i != r {
                *bi -= cv * br;
            }
        }
        b.iter().all(|x| x.is_finite())
    }
}

/// Stored columns updated together in one sweep over the rows by [`Inverse::pivot`]: the
/// next entering column and the row norms are read and written once per group instead of once
/// per column.
const COLUMN_GROUP: usize = 4;

/// The fused Gauss-Jordan update of N stored columns `gs` over some rows: x = x - col v_j, then
/// out += f_j x and rownorm = max(rownorm, |x|), column by column in order for every row.
fn update_columns<const N: usize>(
    gs: [&mut [f64]; N],
    v: [f64; N],
    f: [f64; N],
    col: &[f64],
    out: &mut [f64],
    rownorm: &mut [f64],
) {
    let len = col.len();
    assert!(out.len() == len && rownorm.len() == len && gs.iter().all(|g| g.len() == len));
    for i in 0..len {
        let cv = col[i];
        let (mut o, mut rn) = (out[i], rownorm[i]);
        for j in 0..N {
            let x = gs[j][i] - cv * v[j];
            gs[j][i] = x;
            o += f[j] * x;
            rn = rn.max(x.abs());
        }
        out[i] = o;
        rownorm[i] = rn;
    }
}

/// M (borrowed, column-major), B^-1 and the scratch vectors of one solve (allocated once).
struct Work<'m> {
    n: usize,
    m: &'m dyn Columns,
    d: Vec<f64>,
    inv: Inverse,
    /// B^-1 q.
    b: Vec<f64>,
    /// Entering column B^-1 A_e and its rounding scale max_k |binv_ik| |A_e|_1.
    col: Vec<f64>,
    col_scale: Vec<f64>,
    /// The next entering column, formed during a pivot; a unit vector's scratch.
    next_col: Vec<f64>,
    unit: Vec<f64>,
    /// Candidate rows of the ratio test.
    cand: Vec<usize>,
    cand2: Vec<usize>,
    /// max_k |binv_ik| for each row (set by `entering_column`).
    rownorm: Vec<f64>,
}

impl<'m> Work<'m> {
    /// The state of a path from the basis `inv` with basic values `b` and row norms `rownorm`.
    fn new(m: &'m dyn Columns, d: Vec<f64>, inv: Inverse, b: Vec<f64>, rownorm: Vec<f64>) -> Self {
        let n = d.len();
        Work {
            n,
            m,
            d,
            inv,
            b,
            col: vec![0.0; n],
            col_scale: vec![0.0; n],
            next_col: vec![0.0; n],
            unit: vec![0.0; n],
            cand: Vec::with_capacity(n),
            cand2: Vec::with_capacity(n),
            rownorm,
        }
    }

    /// The column a of A = [I, -M, -d] of variable e up to its sign: (a, sign) with A_e = sign a
    /// (a = e_e for w_e, written into the scratch `unit`).
    fn a_column<'a>(
        m: &'a dyn Columns,
        d: &'a [f64],
        unit: &'a mut [f64],
        e: usize,
    ) -> (&'a [f64], f64) {
        let n = d.len();
        if e < n {
            unit.fill(0.0);
            unit[e] = 1.0;
            (unit, 1.0)
        } else if e < 2 * n {
            (m.column(e - n), -1.0)
        } else {
            (d, -1.0)
        }
    }

    /// Fills `col` with B^-1 A_e for variable `e`, where A = [I, -M, -d], and `col_scale` with the
    /// rounding scale of each entry, `max_k |binv_ik| * |A_e|_1`. This bounds the dot product's own
    /// terms and also the effect of the (accumulated) errors of row i of B^-1 on it; an entry that
    /// is small against it is indistinguishable from zero.
    fn entering_column(&mut self, e: usize) {
        let (a, _) = Self::a_column(self.m, &self.d, &mut self.unit, e);
        self.inv.apply(a, &mut self.col, &mut self.rownorm);
        self.scale_column(e);
    }

    /// Applies the sign of A_e to `col` (= B^-1 a) and sets `col_scale` from `rownorm`.
    fn scale_column(&mut self, e: usize) {
        let (a, sign) = Self::a_column(self.m, &self.d, &mut self.unit, e);
        let a_norm: f64 = a.iter().map(|x| x.abs()).sum();
        for ((c, s), r) in self
            .col
            .iter_mut()
            .zip(&mut self.col_scale)
            .zip(&self.rownorm)
        {
            *c *= sign;
            *s = r * a_norm;
        }
    }

    /// Gauss-Jordan step on row r with the current entering column. With `next`, the entering
    /// column of that variable for the new basis is formed in the same sweep. Returns false on a
    /// non-finite pivot.
    fn pivot(&mut self, r: usize, e: usize, next: Option<usize>) -> bool {
        let Work {
            m,
            d,
            unit,
            inv,
            b,
            col,
            next_col,
            rownorm,
            ..
        } = self;
        let ok = match next {
            Some(ne) => {
                let (a, _) = Self::a_column(*m, d, unit, ne);
                inv.pivot(
                    r,
                    e,
                    col,
                    b,
                    Some((a, next_col.as_mut_slice(), rownorm.as_mut_slice())),
                )
            }
            None => inv.pivot(r, e, col, b, None),
        };
        if let (true, Some(ne)) = (ok, next) {
            std::mem::swap(&mut self.col, &mut self.next_col);
            self.scale_column(ne);
        }
        ok
    }

    /// The basis's point: the basic values of z, nonbasic ones 0, and the basis's value of
    /// q + M z, which is w - d z0 (the basic values of w, nonbasic ones 0, less d times a basic
    /// z0: A_B x_B = q reads w - M z - d z0 = q).
    fn point(&self) -> Point {
        let n = self.n;
        let (mut z, mut w) = (vec![0.0; n], vec![0.0; n]);
        let mut z0 = 0.0;
        for (r, &v) in self.inv.basis.iter().enumerate() {
            if v < n {
                w[v] = self.b[r];
            } else if v < 2 * n {
                z[v - n] = self.b[r];
            } else {
                z0 = self.b[r];
            }
        }
        if z0 != 0.0 {
            for (wi, di) in w.iter_mut().zip(&self.d) {
                *wi -= di * z0;
            }
        }
        (z, w)
    }

    /// Fixed-precision iterative refinement of the basic solution of `A_B x_B = q` (z0 basic or not),
    /// with the residual from the original data. Keeps a correction only if it reduces the residual.
    fn refine(&mut self, q: &[f64], sweeps: usize) {
        let n = self.n;
        let mut res = vec![0.0; n];
        let mut delta = vec![0.0; n];
        let mut scratch = vec![0.0; n];
        let residual = |w: &Work, res: &mut [f64]| -> f64 {
            res.copy_from_slice(q);
            for (r, &v) in w.inv.basis.iter().enumerate() {
                let x = w.b[r];
                if v < n {
                    res[v] -= x;
                } else if v < 2 * n {
                    let c = w.m.column(v - n);
                    for (ri, mi) in res.iter_mut().zip(c) {
                        *ri += mi * x;
                    }
                } else {
                    for (ri, di) in res.iter_mut().zip(&w.d) {
                        *ri += di * x;
                    }
                }
            }
            res.iter().fold(0.0, |a, x| a.max(x.abs()))
        };
        let mut norm = residual(self, &mut res);
        for _ in 0..sweeps {
            if norm == 0.0 || !norm.is_finite() {
                return;
            }
            self.inv.apply(&res, &mut delta, &mut scratch);
            let old = self.b.clone();
            for (bi, di) in self.b.iter_mut().zip(&delta) {
                *bi += di;
            }
            let new_norm = residual(self, &mut res);
            if new_norm.is_finite() && new_norm < norm {
                norm = new_norm;
            } else {
                self.b = old;
                return;
            }
        }
    }
}

/// The lexicographic ratio test: the row i in `cand` that minimizes `(b_i, binv_i,:) / col_i`
/// lexicographically (all `col_i > 0` for i in `cand`). `cand` is overwritten.
///
/// Level 0 compares the basic values b, level j >= 1 column j - 1 of B^-1. At each level with
/// minimal ratio theta, row i stays a candidate (is tied) if the value it would have after a step
/// theta, `v_i - theta col_i`, is within `TIE_TOLERANCE` of zero relative to the rounding scale of
/// that row: `bs_i + |theta| cs_i` at level 0, with `bs_i = sum_k |binv_ik| |q_k|` (the terms that
/// make up b_i) and `cs_i = max_k |binv_ik| |A_e|_1` (that of col_i); `max_k |binv_ik| + |theta| cs_i`
/// at the other levels. Each scale carries the units of row i's basic variable, so the test is
/// invariant under a uniform scaling of (M, q) and under rescaling one z_j (column j of M). It
/// is not under rescaling one condition (row i of M and q_i): max_k |binv_ik| and |A_e|_1 then
/// mix the units of different rows, and with d = 1 the path itself changes. A unit column e_r of B^-1
/// (w basic in row r) removes row r if it is a candidate and changes nothing else: the others
/// tie at theta = 0.
#[allow(clippy::too_many_arguments)]
fn lexmin(
    inv: &Inverse,
    b: &[f64],
    q: &[f64],
    col: &[f64],
    cs: &[f64],
    rownorm: &[f64],
    cand: &mut Vec<usize>,
    cand2: &mut Vec<usize>,
) -> usize {
    debug_assert!(!cand.is_empty());
    let n = inv.n;
    let q_l1: f64 = q.iter().map(|x| x.abs()).sum();
    for level in 0..=n {
        if cand.len() == 1 {
            return cand[0];
        }
        if level > 0 && inv.slot[level - 1] == UNIT {
            cand.retain(|&i| inv.basis[i] != level - 1);
            continue;
        }
        let val = |i: usize| {
            if level == 0 {
                b[i]
            } else {
                inv.entry(i, level - 1)
            }
        };
        let theta = cand
            .iter()
            .map(|&i| val(i) / col[i])
            .fold(f64::INFINITY, f64::min);
        cand2.clear();
        for &i in cand.iter() {
            let slack = val(i) - theta * col[i];
            let step = theta.abs() * cs[i];
            let tied = if level == 0 {
                // max_k |binv_ik| |q|_1 bounds sum_k |binv_ik q_k|: the O(m) exact scale is only
                // computed for the rows that pass the cheap bound.
                slack <= TIE_TOLERANCE * (rownorm[i] * q_l1 + step)
                    && slack <= TIE_TOLERANCE * (inv.row_abs_dot(i, q) + step)
            } else {
                slack <= TIE_TOLERANCE * (rownorm[i] + step)
            };
            if tied {
                cand2.push(i);
            }
        }
        if cand2.is_empty() {
            // Only through NaN; keep the previous candidates.
            break;
        }
        // z0 among the rows tied at the minimal ratio leaves (the usual rule of Lemke's method,
        // Cottle, Pang & Stone 1992): the step ends at a complementary solution, where preferring another tied row
        // would leave z0 basic at 0 and walk on, possibly to a ray (M = [[2, 0], [1, 0]], q =
        // (-2, -1) did). z0 is basic only during the complementary pivots, so the start's tests
        // are unaffected.
        if level == 0 {
            if let Some(&r) = cand2.iter().find(|&&i| inv.basis[i] == 2 * n) {
                return r;
            }
        }
        std::mem::swap(cand, cand2);
    }
    // Still tied after all levels (only possible through rounding): take the relatively largest
    // pivot.
    let mut best = cand[0];
    for &i in &cand[1..] {
        if col[i] / cs[i] > col[best] / cs[best] {
            best = i;
        }
    }
    best
}

/// A basis's (z, w): the basic values, nonbasic ones 0.
type Point = (Vec<f64>, Vec<f64>);

/// The point of the start basis {w} (B = I): z = 0, w = q.
fn start_point(q: &[f64]) -> Point {
    (vec![0.0; q.len()], q.to_vec())
}

/// The solution for the point a path ended at: w recomputed as q + M z, the certificate of z and
/// of the basis's own w (its `residual` is how far the basis's w has drifted from q + M z: the
/// rounding of the pivots, after refinement when solved), `Solved` only if the certificate holds.
fn finish(lcp: LcpView, (z, w_basis): Point, status: LcpStatus, pivots: usize) -> LcpSolution {
    let w = certificate::recompute_w(lcp, &z);
    let cert = Certificate::compute(lcp, &z, &w_basis);
    let status = if status == LcpStatus::Solved && !cert.holds(ACCEPT_TOLERANCE) {
        LcpStatus::NumericalBreakdown
    } else {
        status
    };
    LcpSolution {
        z,
        w,
        status,
        pivots,
        certificate: cert,
        basis: None,
    }
}

/// [`finish`] for a path that ended with the basis of `wk`, kept in the solution if it is solved.
fn finish_basis(lcp: LcpView, wk: &mut Work, status: LcpStatus, pivots: usize) -> LcpSolution {
    let mut sol = finish(lcp, wk.point(), status, pivots);
    if sol.status == LcpStatus::Solved {
        sol.basis = Some(Basis(std::mem::replace(&mut wk.inv, Inverse::identity(0))));
    }
    sol
}

/// The final basis of a solved Lemke path, B^-1 in the structured form of its pivots: what a
/// larger LCP that contains this one's rows (the same entries of M and q) continues from
/// ([`solve_lemke_continued`]).
#[derive(Debug, Clone)]
pub struct Basis(Inverse);

/// Solves the LCP (M, q) by Lemke's method with covering vector d (paper eq. 50, 61-62).
///
/// * q >= 0: z = 0 is returned with 0 pivots (paper: "if d' >= 0 ... the solution is found simply").
/// * Otherwise the artificial variable z0 enters first (paper eq. 61-62), then complementary pivots
///   with a lexicographic ratio test follow until z0 leaves the basis (`Solved`), the entering
///   column does not block (`RayTermination`), the pivot limit is reached (`PivotLimit`), or a
///   non-finite value appears / the final certificate fails (`NumericalBreakdown`).
///
/// `w` is always recomputed as `q + M z` from the original data; the certificate's
/// complementarity and feasibility are those of z and that w, its `residual` the distance of the
/// final basis's own value of q + M z from it. `pivots` counts basis exchanges including the
/// initial z0 pivot.
///
/// # Panics
/// If M is not square of the size of q, or the covering vector has the wrong length or a
/// non-positive or non-finite entry.
pub fn solve_lemke<'a>(lcp: impl Into<LcpView<'a>>, settings: &LemkeSettings) -> LcpSolution {
    let lcp = lcp.into();
    let n = lcp.q.len();
    assert_eq!(lcp.m.order(), n, "M is not of the order of q");
    let d = match &settings.covering {
        Some(d) => {
            assert_eq!(d.len(), n, "covering vector has the wrong length");
            assert!(
                d.iter().all(|&x| x > 0.0 && x.is_finite()),
                "covering vector entries must be positive and finite"
            );
            d.clone()
        }
        None => vec![1.0; n],
    };
    // The columns that exist (all of a dense M); a lazy M's columns are checked as they enter
    // (a non-finite entering column or basic value is a breakdown).
    let finite = lcp.q.iter().all(|x| x.is_finite())
        && (0..n)
            .filter_map(|j| lcp.m.formed(j))
            .all(|c| c.iter().all(|x| x.is_finite()));
    if !finite {
        return finish(lcp, start_point(lcp.q), LcpStatus::NumericalBreakdown, 0);
    }
    // Trivial case (q >= 0): z = 0.
    if lcp.q.iter().all(|&x| x >= 0.0) {
        let mut sol = finish(lcp, start_point(lcp.q), LcpStatus::Solved, 0);
        if sol.status == LcpStatus::Solved {
            sol.basis = Some(Basis(Inverse::identity(n)));
        }
        return sol;
    }

    let mut wk = Work::new(lcp.m, d, Inverse::identity(n), lcp.q.to_vec(), vec![1.0; n]);
    let limit = settings.pivot_limit(n);
    let z0 = 2 * n;

    // Initial pivot (paper eq. 61-62): z0 enters; the leaving row is the lexicographic minimum of
    // (q_i, e_i) / d_i over all rows, which makes z0 = max_i(-q_i / d_i) and every w_i >= 0.
    if limit == 0 {
        return finish(lcp, start_point(lcp.q), LcpStatus::PivotLimit, 0);
    }
    // With B = I, (b, col, cs) = (q, d, d) is the test for the column +d of a step that decreases z0
    // from infinity: the same lexicographic rule.
    wk.cand.clear();
    wk.cand.extend(0..n);
    wk.col.copy_from_slice(&wk.d);
    wk.col_scale.copy_from_slice(&wk.d);
    let r = lexmin(
        &wk.inv,
        lcp.q,
        lcp.q,
        &wk.col,
        &wk.col_scale,
        &wk.rownorm,
        &mut wk.cand,
        &mut wk.cand2,
    );
    wk.entering_column(z0); // col = -d
    if !wk.pivot(r, z0, Some(complement(n, r))) {
        return finish(lcp, wk.point(), LcpStatus::NumericalBreakdown, 1);
    }
    complementary_pivots(&mut wk, lcp, settings, limit, r, 1)
}

/// The complement of variable v (w_i <-> z_i; v is not z0).
fn complement(n: usize, v: usize) -> usize {
    if v < n {
        v + n
    } else {
        v - n
    }
}

/// The complementary pivots after z0 has entered and `leaving_var` has left, with the entering
/// column of its complement already formed: the complement of the variable that left enters,
/// until z0 leaves (`Solved`), nothing blocks (`RayTermination`), the limit is reached or a
/// non-finite value appears.
fn complementary_pivots(
    wk: &mut Work,
    lcp: LcpView,
    settings: &LemkeSettings,
    limit: usize,
    leaving_var: usize,
    start_pivots: usize,
) -> LcpSolution {
    let n = wk.n;
    let z0 = 2 * n;
    let mut pivots = start_pivots;
    let mut entering = complement(n, leaving_var);
    loop {
        if pivots >= limit {
            return complementary_or(lcp, wk, LcpStatus::PivotLimit, pivots);
        }
        if wk.col.iter().any(|x| !x.is_finite()) {
            return finish(lcp, wk.point(), LcpStatus::NumericalBreakdown, pivots);
        }
        wk.cand.clear();
        for i in 0..n {
            if wk.col[i] > settings.pivot_tolerance * wk.col_scale[i] {
                wk.cand.push(i);
            }
        }
        if wk.cand.is_empty() {
            return complementary_or(lcp, wk, LcpStatus::RayTermination, pivots);
        }
        // If z0 is among the blocking rows with the minimal ratio, the lexicographic rule picks
        // whichever row is the unique minimum; z0 leaving ends the method.
        let r = lexmin(
            &wk.inv,
            &wk.b,
            lcp.q,
            &wk.col,
            &wk.col_scale,
            &wk.rownorm,
            &mut wk.cand,
            &mut wk.cand2,
        );
        let left = wk.inv.basis[r];
        let next = (left != z0).then(|| complement(n, left));
        if !wk.pivot(r, entering, next) {
            return finish(lcp, wk.point(), LcpStatus::NumericalBreakdown, pivots + 1);
        }
        pivots += 1;
        match next {
            None => {
                wk.refine(lcp.q, 3);
                return finish_basis(lcp, wk, LcpStatus::Solved, pivots);
            }
            Some(e) => entering = e,
        }
    }
}

/// The end of a path that stopped with z0 basic (`status`: a ray or the pivot limit), unless
/// the point reached is already a solution: z0 basic at 0 (within `TIE_TOLERANCE` of the
/// rounding scale of its row, as a tie of [`lexmin`]) leaves w = q + M z complementary to z, and
/// the certificate of [`finish`] (after refinement, as for any solved basis) must hold too. Such
/// a path is `Solved`, without a basis to continue from.
fn complementary_or(lcp: LcpView, wk: &mut Work, status: LcpStatus, pivots: usize) -> LcpSolution {
    let z0_row = wk.inv.basis.iter().position(|&v| v == 2 * wk.n);
    let z0_is_zero =
        z0_row.is_some_and(|r| wk.b[r].abs() <= TIE_TOLERANCE * wk.inv.row_abs_dot(r, lcp.q));
    if z0_is_zero {
        wk.refine(lcp.q, 3);
    }
    let sol = finish(lcp, wk.point(), LcpStatus::Solved, pivots);
    if z0_is_zero && sol.status == LcpStatus::Solved {
        return sol;
    }
    LcpSolution { status, ..sol }
}

/// Lemke's method warm-started from the complementary basis in which z_i is basic exactly for
/// the `guess`ed conditions (the active set of the last increment), w_i for the others.
///
/// With G the guessed set, B^-1 has the blocks [[-M_GG^-1, 0], [-M_NG M_GG^-1, I]]. If that basic
/// solution is feasible it is the answer (no pivot). Otherwise the covering vector d = B 1 makes
/// the transformed covering column all ones, z0 enters as in the cold start (eq. 61-62, now from
/// B), and the complementary pivots follow. That d is not positive in general, so a ray from the
/// warm start proves nothing: any end other than `Solved` (or a singular M_GG) falls back to the
/// cold start with d = 1, whose ray is the proof for copositive-plus M. Pivots of both are counted.
pub fn solve_lemke_warm<'a>(
    lcp: impl Into<LcpView<'a>>,
    settings: &LemkeSettings,
    guess: &[bool],
) -> LcpSolution {
    let lcp = lcp.into();
    let n = lcp.q.len();
    assert_eq!(guess.len(), n, "guess has the wrong length");
    let g: Vec<usize> = (0..n).filter(|&i| guess[i]).collect();
    if g.is_empty() || settings.covering.is_some() {
        return solve_lemke(lcp, settings);
    }
    or_cold(lcp, settings, warm(lcp, settings, &g))
}

/// A warm or continued start's solution if it solved, else the cold start (pivots of both).
fn or_cold(lcp: LcpView, settings: &LemkeSettings, start: Option<LcpSolution>) -> LcpSolution {
    match start {
        Some(sol) if sol.status == LcpStatus::Solved => sol,
        other => {
            let mut cold = solve_lemke(lcp, settings);
            cold.pivots += other.map_or(0, |s| s.pivots);
            cold
        }
    }
}

/// Lemke's method continued from `prev`, the final basis of a solved LCP whose rows are the rows
/// `old_rows` of `lcp` with the same entries of M and q: a later screening pass of the same
/// increment, which added the conditions in the other rows. The start basis is `prev` with w
/// basic in the new rows (`Inverse::extended`: one product instead of the warm start's LU of
/// M_GG); from there the method goes on as [`solve_lemke_warm`] does from its guess. If that
/// path does not solve within m + 1 pivots (its covering vector B 1 need not be positive, so it
/// can end on a ray that proves nothing), the warm start from `guess` follows, with its cold fallback; the
/// pivots of every attempt are counted.
///
/// # Panics
/// If `old_rows` does not have one entry per row of `prev`.
pub fn solve_lemke_continued<'a>(
    lcp: impl Into<LcpView<'a>>,
    settings: &LemkeSettings,
    prev: &Basis,
    old_rows: &[usize],
    guess: &[bool],
) -> LcpSolution {
    let lcp = lcp.into();
    if settings.covering.is_some() {
        return solve_lemke(lcp, settings);
    }
    // Capped at m + 1 pivots. The lexicographic rule excludes cycling here as from the cold
    // start (z0 enters with B^-1 d = 1 on the lexicographic minimum r of the rows of [b, B^-1],
    // after which every row is lexicographically positive), but the path can be long: d = B 1
    // need not be positive, and on the Hill cylinder's collapse bisection three such paths ran
    // into the 100 (m + 1) limit, where the warm and the cold start are cheaper. Measured: the
    // solved continuations took at most 0.67 (m + 1) pivots (Hill, rock, Hertz, the phi = 30
    // footing).
    let capped = LemkeSettings {
        max_pivots: Some(settings.pivot_limit(lcp.q.len()).min(lcp.q.len() + 1)),
        ..settings.clone()
    };
    let start = prev
        .0
        .extended(lcp.m, old_rows)
        .and_then(|inv| from_basis(lcp, &capped, inv));
    match start {
        Some(sol) if sol.status == LcpStatus::Solved => sol,
        other => {
            let mut warm = solve_lemke_warm(lcp, settings, guess);
            warm.pivots += other.map_or(0, |s| s.pivots);
            warm
        }
    }
}

/// The covering vector of restart `k` of [`restart_on_ray`]: entries in [0.25, 1.75)
/// from a fixed-seed generator, so that every run is reproducible.
fn restart_covering(n: usize, k: usize) -> Vec<f64> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k as u64 + 1);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            0.25 + 1.5 * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// What [`restart_on_ray`] found out about a ray.
#[derive(Debug, Clone, Copy, Default)]
pub struct RayReport {
    /// Covering-vector restarts tried.
    pub restarts: usize,
    /// The spectrum of M's symmetric part (computed after a ray, up to
    /// [`super::SPECTRUM_MAX_CONDITIONS`] conditions).
    pub spectrum: Option<super::SymmetricSpectrum>,
}

/// Restarts after a ray: if `first` (a solve of `lcp` from Lemke's start with the covering vector
/// of `settings`, d = 1 by default, cold or warm) ended on a ray and M is not positive
/// semidefinite, up to `restarts` cold solves with other positive covering vectors (paper eq. 61
/// takes d = 1; any d > 0 is a valid start of Lemke's method), each capped at 10 (m + 1) pivots.
///
/// A PSD M (associated flow, frictionless contact; [`super::SymmetricSpectrum::is_psd`]) is
/// copositive-plus, and its ray already proves that this LCP has no solution: no restart is
/// tried. Otherwise (non-associated flow, friction; or M too large for the spectrum check) a ray
/// depends on d and proves nothing, and another d can reach a solution (measured on the psi = 0
/// footing, where d = 1 rays and a random d solves). A `Solved` answer carries its own
/// certificate whatever d led to it; for such M the LCP may have several solutions, and another
/// d may pick another one. If no restart solves, `first` is returned. Pivots of every attempt are
/// summed into the returned solution.
pub fn restart_on_ray<'a>(
    lcp: impl Into<LcpView<'a>>,
    settings: &LemkeSettings,
    mut first: LcpSolution,
    restarts: usize,
) -> (LcpSolution, RayReport) {
    let lcp = lcp.into();
    if first.status != LcpStatus::RayTermination {
        return (first, RayReport::default());
    }
    let spectrum = super::SymmetricSpectrum::of(lcp.m);
    let mut report = RayReport {
        restarts: 0,
        spectrum,
    };
    if restarts == 0 || spectrum.is_some_and(|s| s.is_psd()) {
        return (first, report);
    }
    let n = lcp.q.len();
    let mut pivots = first.pivots;
    for k in 0..restarts {
        report.restarts = k + 1;
        let s = LemkeSettings {
            covering: Some(restart_covering(n, k)),
            max_pivots: Some(settings.pivot_limit(n).min(10 * (n + 1))),
            ..settings.clone()
        };
        let mut sol = solve_lemke(lcp, &s);
        pivots += sol.pivots;
        if sol.status == LcpStatus::Solved {
            sol.pivots = pivots;
            return (sol, report);
        }
    }
    first.pivots = pivots;
    (first, report)
}

fn warm(lcp: LcpView, settings: &LemkeSettings, g: &[usize]) -> Option<LcpSolution> {
    let n = lcp.q.len();
    let k = g.len();
    let g_cols: Vec<&[f64]> = g.iter().map(|&j| lcp.m.column(j)).collect();
    let mgg = faer::Mat::from_fn(k, k, |a, b| g_cols[b][g[a]]);
    // Triangular inverses and one product (about k^3), not k solves with the identity (2 k^3).
    let inv = faer::linalg::solvers::DenseSolveCore::inverse(&mgg.partial_piv_lu());
    // Reject a (numerically) singular M_GG: M_GG (M_GG^-1 v) must reproduce v to 1e-8 |v|_inf
    // (the bar the entry-wise check M_GG M_GG^-1 = I had) for two probe vectors, all ones and
    // alternating signs of varying size: O(k^2), where the entry-wise check is another k^3
    // product.
    let probes = faer::Mat::from_fn(k, 2, |a, p| match p {
        0 => 1.0,
        _ => (if a % 2 == 0 { 1.0 } else { -1.0 }) * (1.0 + (a % 7) as f64 / 7.0),
    });
    let back = &mgg * (&inv * &probes);
    for p in 0..2 {
        let (v, w) = (probes.col_as_slice(p), back.col_as_slice(p));
        let v_max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let ok = v.iter().zip(w).all(|(x, y)| (x - y).abs() <= 1e-8 * v_max);
        if !ok {
            return None;
        }
    }
    let mut in_g = vec![usize::MAX; n];
    for (a, &i) in g.iter().enumerate() {
        in_g[i] = a;
    }
    // The rows outside G: -M_NG M_GG^-1, one dense product.
    let rest: Vec<usize> = (0..n).filter(|&i| in_g[i] == usize::MAX).collect();
    let mng = faer::Mat::from_fn(rest.len(), k, |a, b| g_cols[b][rest[a]]);
    let prod_ng = &mng * &inv;
    // B^-1 has the stored columns G: [-M_GG^-1; -M_NG M_GG^-1] in the rows (G, N).
    let mut binv = Inverse::identity(n);
    for &i in g {
        binv.basis[i] = n + i;
    }
    for (b, &j) in g.iter().enumerate() {
        let k = binv.alloc(j);
        let col = &mut binv.g[k * n..(k + 1) * n];
        for (a, &i) in g.iter().enumerate() {
            col[i] = -inv[(a, b)];
        }
        for (a, &i) in rest.iter().enumerate() {
            col[i] = -prod_ng[(a, b)];
        }
    }
    from_basis(lcp, settings, binv)
}

/// Lemke's method from a complementary start basis `binv` (z0 not basic): the answer if its
/// basic solution is feasible, otherwise z0 enters with the covering vector d = B 1 (so that
/// B^-1 d = 1) and the complementary pivots follow. None on a non-finite first pivot.
fn from_basis(lcp: LcpView, settings: &LemkeSettings, binv: Inverse) -> Option<LcpSolution> {
    let n = lcp.q.len();
    // d = B 1: the columns of the basic variables summed.
    let mut d = vec![0.0; n];
    for &v in &binv.basis {
        if v < n {
            d[v] += 1.0;
        } else {
            for (dr, mv) in d.iter_mut().zip(lcp.m.column(v - n)) {
                *dr -= mv;
            }
        }
    }
    let (mut b, mut rownorm) = (vec![0.0; n], vec![0.0; n]);
    binv.apply(lcp.q, &mut b, &mut rownorm);
    let mut wk = Work::new(lcp.m, d, binv, b, rownorm);
    let limit = settings.pivot_limit(n);
    // Feasible already: the start basis is the answer.
    let q_scale = lcp.q.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if wk.b.iter().all(|&x| x >= -1e-14 * q_scale) {
        for x in wk.b.iter_mut() {
            *x = x.max(0.0);
        }
        wk.refine(lcp.q, 3);
        let sol = finish_basis(lcp, &mut wk, LcpStatus::Solved, 0);
        return (sol.status == LcpStatus::Solved).then_some(sol);
    }
    if limit == 0 {
        return Some(finish(lcp, wk.point(), LcpStatus::PivotLimit, 0));
    }
    // z0 enters with the transformed covering column B^-1 d = 1.
    let z0 = 2 * n;
    wk.entering_column(z0); // col = -B^-1 d
    let pos: Vec<f64> = wk.col.iter().map(|x| -x).collect();
    wk.cand.clear();
    wk.cand.extend(0..n);
    let r = lexmin(
        &wk.inv,
        &wk.b,
        lcp.q,
        &pos,
        &wk.col_scale,
        &wk.rownorm,
        &mut wk.cand,
        &mut wk.cand2,
    );
    let left = wk.inv.basis[r];
    if !wk.pivot(r, z0, Some(complement(n, left))) {
        return None;
    }
    Some(complementary_pivots(&mut wk, lcp, settings, limit, left, 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lcp::Lcp;
    use faer::Mat;

    fn lcp(m: &[&[f64]], q: &[f64]) -> Lcp {
        let n = q.len();
        Lcp {
            m: Mat::from_fn(n, n, |i, j| m[i][j]),
            q: q.to_vec(),
        }
    }

    /// One-pivot-pair hand example: M = [[2]], q = [-4].
    /// Pivot 1 (eq. 61-62): z0 = 4 replaces w; pivot 2: z enters, ratio test 4/2 -> z0 leaves,
    /// z = 2, w = 0.
    #[test]
    fn hand_example_1x1() {
        let s = solve_lemke(&lcp(&[&[2.0]], &[-4.0]), &LemkeSettings::default());
        assert_eq!(s.status, LcpStatus::Solved);
        assert_eq!(s.pivots, 2);
        assert_eq!(s.z, vec![2.0]);
        assert_eq!(s.w, vec![0.0]);
        assert_eq!(s.certificate.complementarity, 0.0);
    }

    /// 2 x 2 by hand: M = [[2,1],[1,2]], q = (-1, 1). Pivot 1: z0 = 1 replaces w1 (w2 = 2).
    /// Pivot 2: z1 enters; the column of z1 in the basis {z0, w2} is (2, 1) in z0's row and
    /// -1 + 2 = 1 in w2's row; ratios 1/2 (z0) and 2/1 (w2): z0 leaves, z = (1/2, 0), w = (0, 3/2).
    #[test]
    fn hand_example_2x2_two_pivots() {
        let s = solve_lemke(
            &lcp(&[&[2.0, 1.0], &[1.0, 2.0]], &[-1.0, 1.0]),
            &LemkeSettings::default(),
        );
        assert_eq!(s.status, LcpStatus::Solved);
        assert_eq!(s.pivots, 2);
        assert_eq!(s.z, vec![0.5, 0.0]);
        assert_eq!(s.w, vec![0.0, 1.5]);
    }

    /// The trivial case q >= 0 takes no pivot.
    /// M = [[2, 0], [1, 0]], q = (-2, -1), d = 1, by hand: z0 = 2 enters on row 0 (w0 leaves),
    /// so z_0 enters with B^-1 A = (2, 1): rows 0 (z0 = 2) and 1 (w1 = 1) tie at ratio 1, and
    /// the lexicographic level 1 (B^-1 column 0 = (-1, -1)) would pick row 1, leaving z0 basic
    /// at 0; z_1's column is then 0 and the path ends on a ray at the solution z = (1, 0),
    /// w = (0, 0). z0 leaving on the tie ends it there, with its basis.
    #[test]
    fn z0_leaves_on_a_tie() {
        let s = solve_lemke(
            &lcp(&[&[2.0, 0.0], &[1.0, 0.0]], &[-2.0, -1.0]),
            &LemkeSettings::default(),
        );
        assert_eq!(s.status, LcpStatus::Solved, "{s:?}");
        assert_eq!((s.z.as_slice(), s.pivots), ([1.0, 0.0].as_slice(), 2));
        assert!(s.basis.is_some());
    }

    /// The start basis {w} of `p` with d = 1 (unit row norms).
    fn start_work<'a>(p: &LcpView<'a>) -> Work<'a> {
        let n = p.q.len();
        Work::new(
            p.m,
            vec![1.0; n],
            Inverse::identity(n),
            p.q.to_vec(),
            vec![1.0; n],
        )
    }

    /// The path of [`z0_leaves_on_a_tie`] with the other tied row leaving (w1): z0 stays basic
    /// at 0, z_1's column does not block, and the end is reported `Solved` (the point is
    /// complementary), not as a ray, but without a basis to continue from.
    #[test]
    fn a_ray_at_a_complementary_point_is_solved() {
        let p = lcp(&[&[2.0, 0.0], &[1.0, 0.0]], &[-2.0, -1.0]);
        let view = LcpView::from(&p);
        let mut wk = start_work(&view);
        let (z0, z_0, z_1) = (4, 2, 3);
        wk.entering_column(z0);
        assert!(wk.pivot(0, z0, Some(z_0)));
        assert_eq!(wk.col, [2.0, 1.0]);
        assert!(wk.pivot(1, z_0, Some(z_1)));
        let s = complementary_pivots(&mut wk, view, &LemkeSettings::default(), 10, 1, 2);
        assert_eq!(s.status, LcpStatus::Solved, "{s:?}");
        assert_eq!((s.z.as_slice(), s.pivots), ([1.0, 0.0].as_slice(), 2));
        assert!(s.basis.is_none());
        assert!(s.certificate.holds(1e-15));
    }

    /// The basis's value of q + M z with z0 basic: after z0 enters (row 0, z0 = 2, w_1 = 1) the
    /// basis holds z = 0 and w = (0, 1), whose q + M z is w - d z0 = (-2, -1) = q, so the
    /// certificate's residual is 0, not |d z0| = 2.
    #[test]
    fn the_point_of_a_basis_with_z0_is_w_less_d_z0() {
        let p = lcp(&[&[2.0, 0.0], &[1.0, 0.0]], &[-2.0, -1.0]);
        let view = LcpView::from(&p);
        let mut wk = start_work(&view);
        wk.entering_column(4);
        assert!(wk.pivot(0, 4, None));
        assert_eq!(wk.b, [2.0, 1.0]);
        assert_eq!(wk.point(), (vec![0.0; 2], p.q.clone()));
        let s = finish(view, wk.point(), LcpStatus::RayTermination, 1);
        assert_eq!(s.certificate.residual, 0.0);
    }

    #[test]
    fn trivial_case() {
        let s = solve_lemke(&lcp(&[&[-1.0]], &[0.0]), &LemkeSettings::default());
        assert_eq!(s.status, LcpStatus::Solved);
        assert_eq!(s.pivots, 0);
        assert_eq!(s.z, vec![0.0]);
    }

    /// A negative column with q < 0: z1 enters and nothing blocks, a ray after the first pivot.
    #[test]
    fn immediate_ray() {
        let s = solve_lemke(&lcp(&[&[-1.0]], &[-1.0]), &LemkeSettings::default());
        assert_eq!(s.status, LcpStatus::RayTermination);
        assert_eq!(s.pivots, 1);
    }

    /// I (3x3), q = -1: every ratio test ties. The initial lexicographic choice is row 3
    /// ((q_i, e_i) / d_i is smallest for the last row), then each z_k enters against the tied
    /// degenerate rows; z0 leaves at the fourth pivot with z = (1, 1, 1).
    #[test]
    fn all_ties_identity() {
        let s = solve_lemke(
            &lcp(
                &[&[1.0, 0.0, 0.0], &[0.0, 1.0, 0.0], &[0.0, 0.0, 1.0]],
                &[-1.0, -1.0, -1.0],
            ),
            &LemkeSettings::default(),
        );
        assert_eq!(s.status, LcpStatus::Solved);
        assert_eq!(s.pivots, 4);
        assert_eq!(s.z, vec![1.0, 1.0, 1.0]);
        assert_eq!(s.w, vec![0.0, 0.0, 0.0]);
    }

    /// The lexicographic rule on an exact initial tie picks the last row.
    #[test]
    fn lexmin_initial_tie_picks_last_row() {
        let n = 3;
        let binv = Inverse::identity(n);
        let one = [1.0; 3];
        for (q, expect) in [
            ([-1.0, -1.0, -1.0], 2),
            ([-1.0, -2.0, -1.0], 1),
            ([-3.0, -1.0, -3.0], 2),
        ] {
            let (mut c, mut c2) = ((0..n).collect(), Vec::new());
            let r = lexmin(&binv, &q, &q, &one, &one, &one, &mut c, &mut c2);
            assert_eq!(r, expect, "q = {q:?}");
        }
    }

    /// Pivot limit 0 returns immediately.
    #[test]
    fn zero_limit() {
        let s = solve_lemke(
            &lcp(&[&[1.0]], &[-1.0]),
            &LemkeSettings {
                max_pivots: Some(0),
                ..Default::default()
            },
        );
        assert_eq!(s.status, LcpStatus::PivotLimit);
        assert_eq!(s.pivots, 0);
        // Nor does the warm start from a guess whose basic solution is infeasible (z_0 = 1,
        // w_1 = -1), where z0 would enter next.
        let warm = solve_lemke_warm(
            &lcp(&[&[2.0, 0.0], &[0.0, 1.0]], &[-2.0, -1.0]),
            &LemkeSettings {
                max_pivots: Some(0),
                ..Default::default()
            },
            &[true, false],
        );
        assert_eq!((warm.status, warm.pivots), (LcpStatus::PivotLimit, 0));
    }

    /// A non-symmetric LCP on which Lemke with d = 1 ends on a ray although z = (1, 0, 0) solves
    /// it (w = q + M z = (0, 0, 4), checked by hand): its symmetric part is indefinite, and a
    /// restart with another covering vector must find a certified solution. A PSD M gets no
    /// restart, its ray being a proof; a symmetric indefinite M does get them.
    #[test]
    fn restart_after_ray_of_indefinite_m() {
        let p = lcp(
            &[&[-2.0, -1.0, 1.0], &[2.0, -2.0, 1.0], &[3.0, 2.0, 3.0]],
            &[2.0, -2.0, 1.0],
        );
        let first = solve_lemke(&p, &LemkeSettings::default());
        assert_eq!(first.status, LcpStatus::RayTermination);
        let (sol, rep) = restart_on_ray(&p, &LemkeSettings::default(), first.clone(), 3);
        assert_eq!(
            sol.status,
            LcpStatus::Solved,
            "after {} restarts",
            rep.restarts
        );
        assert!(rep.restarts >= 1 && sol.pivots > first.pivots);
        assert!(rep.spectrum.is_some_and(|s| !s.is_psd()));
        assert!(sol.certificate.holds(1e-12));
        assert!(sol
            .w
            .iter()
            .zip(&sol.z)
            .all(|(w, z)| *w >= -1e-12 && *z >= 0.0));
        // M = [[1, 0], [0, 0]] (PSD), q = (-1, -1): no solution (w_2 = -1); the ray is a proof.
        let z = lcp(&[&[1.0, 0.0], &[0.0, 0.0]], &[-1.0, -1.0]);
        let ray = solve_lemke(&z, &LemkeSettings::default());
        let (again, rep) = restart_on_ray(&z, &LemkeSettings::default(), ray, 3);
        assert_eq!((again.status, rep.restarts), (LcpStatus::RayTermination, 0));
        // M = [[0, 1], [1, 0]] (symmetric, eigenvalues -1 and 1), q = (-1, -1): z = (1, 1) gives
        // w = (0, 0); whatever d = 1 does, an indefinite M must not be declared a proof.
        let ind = lcp(&[&[0.0, 1.0], &[1.0, 0.0]], &[-1.0, -1.0]);
        let s = solve_lemke(&ind, &LemkeSettings::default());
        // Any d > 0: the row of max 1/d_i leaves, z_i enters, z0 = 1/d_i stays, w_j grows: a ray.
        assert_eq!((s.status, s.pivots), (LcpStatus::RayTermination, 1));
        let (again, rep) = restart_on_ray(&ind, &LemkeSettings::default(), s, 3);
        assert_eq!((again.status, rep.restarts), (LcpStatus::RayTermination, 3));
        assert!(rep.spectrum.is_some_and(|s| !s.is_psd()));
    }

    /// The structured B^-1 (unit columns implicit) is the inverse of the basis matrix after a
    /// path of pivots that enters z's, z0 and w's again (every kind of slot change), and
    /// `b = B^-1 q` follows it.
    #[test]
    fn structured_inverse_is_the_basis_inverse() {
        let n = 4;
        let m = Mat::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 1.5 + if i == j { 4.0 } else { 0.0 }
        });
        let q = vec![-1.0, 2.0, -3.0, 0.5];
        let mut wk = Work {
            n,
            m: &m,
            d: vec![1.0, 2.0, 0.5, 1.5],
            inv: Inverse::identity(n),
            b: q.clone(),
            col: vec![0.0; n],
            col_scale: vec![0.0; n],
            next_col: vec![0.0; n],
            unit: vec![0.0; n],
            cand: Vec::new(),
            cand2: Vec::new(),
            rownorm: vec![0.0; n],
        };
        // (entering variable, row): z0, z_1, z_3, w_1 back (frees a slot), z_0, w_3 back. Each
        // pivot but the last also forms the next entering column in its sweep, which must equal
        // the column formed afresh from the new inverse.
        let path = [(2 * n, 0), (n + 1, 1), (n + 3, 3), (1, 0), (n, 2), (3, 3)];
        wk.entering_column(path[0].0);
        for (step, &(e, r)) in path.iter().enumerate() {
            if step > 0 {
                let (fused, fused_scale) = (wk.col.clone(), wk.col_scale.clone());
                wk.entering_column(e);
                for i in 0..n {
                    assert!(
                        (fused[i] - wk.col[i]).abs() < 1e-12,
                        "column of {e}, row {i}"
                    );
                    assert!(
                        (fused_scale[i] - wk.col_scale[i]).abs() < 1e-12,
                        "scale of {e}"
                    );
                }
            }
            let next = path.get(step + 1).map(|p| p.0);
            assert!(wk.pivot(r, e, next), "pivot ({e}, {r})");
            let basis = &wk.inv.basis;
            let bm = Mat::from_fn(n, n, |i, k| match basis[k] {
                v if v < n => f64::from(u8::from(i == v)),
                v if v < 2 * n => -m[(i, v - n)],
                _ => -wk.d[i],
            });
            let mut dense = Mat::<f64>::identity(n, n);
            faer::linalg::solvers::Solve::solve_in_place(&bm.partial_piv_lu(), dense.as_mut());
            for i in 0..n {
                for c in 0..n {
                    let diff = (wk.inv.entry(i, c) - dense[(i, c)]).abs();
                    assert!(diff < 1e-12, "B^-1[{i},{c}] after ({e}, {r}): {diff}");
                }
                let bi: f64 = (0..n).map(|c| dense[(i, c)] * q[c]).sum();
                assert!((wk.b[i] - bi).abs() < 1e-12, "b[{i}]");
            }
        }
        // Stored columns: those of the nonbasic w's only.
        let stored = wk.inv.columns().count();
        let nonbasic_w = (0..n).filter(|c| !wk.inv.basis.contains(c)).count();
        assert_eq!(stored, nonbasic_w);
    }

    /// With more stored columns than one group of the pivot kernel ([`COLUMN_GROUP`]), full
    /// groups and a remainder, B^-1 stays the inverse of its basis: every q_i < 0 of a strictly
    /// diagonally dominant M makes all 12 z's basic, and B B^-1 = I to rounding (B of
    /// condition about 1, 12 pivots).
    #[test]
    fn grouped_pivot_kernel_keeps_the_inverse_exact() {
        let n = 12;
        let m = Mat::from_fn(n, n, |i, j| {
            if i == j {
                6.0
            } else {
                0.1 * (((i * 5 + j * 3) % 7) as f64 - 3.0)
            }
        });
        let q: Vec<f64> = (0..n).map(|i| -1.0 - 0.1 * i as f64).collect();
        let sol = solve_lemke(&Lcp { m: m.clone(), q }, &LemkeSettings::default());
        assert_eq!(sol.status, LcpStatus::Solved);
        let inv = &sol.basis.as_ref().expect("a solved basis").0;
        assert!(inv.columns().count() > COLUMN_GROUP);
        // Column r of B: e_v for a basic w_v, -M_j for a basic z_j (z0 is not basic).
        let b = |i: usize, r: usize| match inv.basis[r] {
            v if v < n => f64::from(u8::from(v == i)),
            v => -m[(i, v - n)],
        };
        for c in 0..n {
            for i in 0..n {
                let bb: f64 = (0..n).map(|r| b(i, r) * inv.entry(r, c)).sum();
                let unit = f64::from(u8::from(i == c));
                assert!((bb - unit).abs() < 1e-13, "(B B^-1)_{i}{c} = {bb}");
            }
        }
    }

    /// A screening pass adds rows 1 and 3 (violated) to a solved LCP of rows 0, 2, 4: the extended
    /// basis inverse equals the dense inverse of its basis matrix, and the continued path ends at
    /// the cold start's solution (unique: M is a P-matrix, strictly diagonally dominant).
    #[test]
    fn continued_basis_extends_the_inverse_and_solves() {
        let n = 5;
        let m = Mat::from_fn(n, n, |i, j| {
            if i == j {
                5.0
            } else {
                (((i + j) * 3 + i * j) % 4) as f64 * 0.5 - 0.75
            }
        });
        let q = vec![-1.0, -2.0, 0.5, -0.7, -3.0];
        let old_rows = [0, 2, 4];
        let small = Lcp {
            m: Mat::from_fn(3, 3, |a, b| m[(old_rows[a], old_rows[b])]),
            q: old_rows.iter().map(|&i| q[i]).collect(),
        };
        let first = solve_lemke(&small, &LemkeSettings::default());
        assert_eq!(first.status, LcpStatus::Solved);
        let basis = first.basis.expect("a solved path keeps its basis");
        let inv = basis.0.extended(&m, &old_rows).expect("z0 is not basic");
        let bm = Mat::from_fn(n, n, |i, k| match inv.basis[k] {
            v if v < n => f64::from(u8::from(i == v)),
            v => -m[(i, v - n)],
        });
        let mut dense = Mat::<f64>::identity(n, n);
        faer::linalg::solvers::Solve::solve_in_place(&bm.partial_piv_lu(), dense.as_mut());
        for i in 0..n {
            for c in 0..n {
                let diff = (inv.entry(i, c) - dense[(i, c)]).abs();
                assert!(diff < 1e-12, "B^-1[{i},{c}]: {diff}");
            }
        }
        let lcp = Lcp { m, q };
        let cold = solve_lemke(&lcp, &LemkeSettings::default());
        let cont = solve_lemke_continued(
            &lcp,
            &LemkeSettings::default(),
            &basis,
            &old_rows,
            &[false; 5],
        );
        assert_eq!(cont.status, LcpStatus::Solved);
        for (a, b) in cont.z.iter().zip(&cold.z) {
            assert!((a - b).abs() < 1e-12, "{:?} vs {:?}", cont.z, cold.z);
        }
    }

    /// Lemke on an M whose columns are formed on first use reads only the columns of the z's that
    /// enter its basis: here the two of the violated rows (rows 0 and 3 of a diagonally dominant M,
    /// the others far from binding), and gives the dense solve's z and pivots exactly.
    #[test]
    fn lazy_columns_are_formed_only_for_entering_variables() {
        let n = 6;
        let m = Mat::from_fn(n, n, |i, j| {
            if i == j {
                4.0
            } else {
                0.3 + 0.1 * (i + 2 * j) as f64
            }
        });
        let q = vec![-1.0, 20.0, 10.0, -3.0, 40.0, 50.0];
        let dense = Lcp {
            m: m.clone(),
            q: q.clone(),
        };
        let lazy = crate::lcp::LazyColumns::new(n, |j| m.col_as_slice(j).to_vec());
        let view = LcpView { m: &lazy, q: &q };
        let (a, b) = (
            solve_lemke(&dense, &LemkeSettings::default()),
            solve_lemke(view, &LemkeSettings::default()),
        );
        assert_eq!(a.status, LcpStatus::Solved);
        assert_eq!((a.z.clone(), a.pivots), (b.z.clone(), b.pivots));
        assert!(b.z[0] > 0.0 && b.z[3] > 0.0, "{:?}", b.z);
        assert_eq!(lazy.formed_count(), 2);
        assert!((0..n).all(|j| (lazy.formed(j).is_some()) == (b.z[j] > 0.0)));
        assert!(b.certificate.holds(1e-14), "{:?}", b.certificate);
    }

    /// Warm starts from every guess of the active set give the cold start's (unique) solution
    /// of a P-matrix LCP; the right guess takes no pivot.
    #[test]
    fn warm_start_matches_cold_for_every_guess() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.5], [0.5, -0.5, 2.0]];
        let q = [-1.0, 2.0, -3.0];
        let p = lcp(&[&m[0], &m[1], &m[2]], &q);
        let cold = solve_lemke(&p, &LemkeSettings::default());
        assert_eq!(cold.status, LcpStatus::Solved);
        for mask in 0..8u32 {
            let guess: Vec<bool> = (0..3).map(|i| mask & (1 << i) != 0).collect();
            let warm = solve_lemke_warm(&p, &LemkeSettings::default(), &guess);
            assert_eq!(warm.status, LcpStatus::Solved, "guess {guess:?}");
            for (a, b) in warm.z.iter().zip(&cold.z) {
                assert!((a - b).abs() <= 1e-14 * 4.0, "guess {guess:?}: {a} vs {b}");
            }
        }
        let exact: Vec<bool> = cold.z.iter().map(|&z| z > 0.0).collect();
        assert_eq!(
            solve_lemke_warm(&p, &LemkeSettings::default(), &exact).pivots,
            0
        );
    }
}
