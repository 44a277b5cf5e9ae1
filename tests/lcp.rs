//! Integration tests of the LCP solver (Lemke with covering vector, lexicographic ratio test).
//!
//! Tolerances. Let eps = f64::EPSILON, m the size, J the set of basic z of the solution and
//! kappa = cond_inf(M_JJ) (from an explicit inverse). A backward-stable solve of M_JJ z_J = -q_J has
//! a forward error |dz|_inf <= ~ m eps kappa |z|_inf; the reference solutions below are computed by
//! Gaussian elimination with partial pivoting, Lemke's by Gauss-Jordan updates plus refinement, so
//! two such solutions differ by at most about 2 m eps kappa z_scale. The tests allow
//! `K_FWD * m * eps * kappa * z_scale` with K_FWD = 16 (a factor 8 for the constants of the
//! elimination bounds) and report the worst ratio err / (m eps kappa z_scale) actually seen.
//! Certificates are checked at `K_CERT * m * eps * kappa` relative (see `Certificate::holds`).

use epcontact::lcp::{solve_lemke, Certificate, Lcp, LcpSolution, LcpStatus, LemkeSettings};
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rstest::rstest;

const EPS: f64 = f64::EPSILON;
/// Forward-error constant, see the module documentation.
const K_FWD: f64 = 16.0;
/// Certificate constant, see the module documentation.
const K_CERT: f64 = 16.0;

// ------------------------------------------------------------------------------------------------
// Dense helpers (independent of the crate).

fn lcp_from_rows(rows: &[Vec<f64>], q: &[f64]) -> Lcp {
    let n = q.len();
    Lcp {
        m: Mat::from_fn(n, n, |i, j| rows[i][j]),
        q: q.to_vec(),
    }
}

fn lcp_from_dense(a: &[f64], n: usize, q: &[f64]) -> Lcp {
    Lcp {
        m: Mat::from_fn(n, n, |i, j| a[i * n + j]),
        q: q.to_vec(),
    }
}

fn dense(lcp: &Lcp) -> Vec<f64> {
    let n = lcp.q.len();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = lcp.m[(i, j)];
        }
    }
    a
}

/// LU with partial pivoting; solves A X = B for k right-hand sides (B row-major n x k).
/// None if a pivot is exactly zero.
fn solve_dense(a: &[f64], n: usize, b: &[f64], k: usize) -> Option<Vec<f64>> {
    let mut a = a.to_vec();
    let mut x = b.to_vec();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))?;
        if a[p * n + c] == 0.0 {
            return None;
        }
        if p != c {
            for j in 0..n {
                a.swap(p * n + j, c * n + j);
            }
            for j in 0..k {
                x.swap(p * k + j, c * k + j);
            }
        }
        for i in c + 1..n {
            let f = a[i * n + c] / a[c * n + c];
            if f != 0.0 {
                for j in c..n {
                    a[i * n + j] -= f * a[c * n + j];
                }
                for j in 0..k {
                    x[i * k + j] -= f * x[c * k + j];
                }
            }
        }
    }
    for c in (0..n).rev() {
        for j in 0..k {
            let mut s = x[c * k + j];
            for i in c + 1..n {
                s -= a[c * n + i] * x[i * k + j];
            }
            x[c * k + j] = s / a[c * n + c];
        }
    }
    Some(x)
}

fn norm_inf_mat(a: &[f64], n: usize) -> f64 {
    (0..n)
        .map(|i| a[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// cond_inf(A) = |A|_inf |A^-1|_inf (1 for the empty matrix, inf if singular).
fn cond_inf(a: &[f64], n: usize) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let mut id = vec![0.0; n * n];
    for i in 0..n {
        id[i * n + i] = 1.0;
    }
    match solve_dense(a, n, &id, n) {
        Some(inv) if inv.iter().all(|x| x.is_finite()) => {
            norm_inf_mat(a, n) * norm_inf_mat(&inv, n)
        }
        _ => f64::INFINITY,
    }
}

fn principal(a: &[f64], n: usize, idx: &[usize]) -> Vec<f64> {
    let k = idx.len();
    let mut s = vec![0.0; k * k];
    for (r, &i) in idx.iter().enumerate() {
        for (c, &j) in idx.iter().enumerate() {
            s[r * k + c] = a[i * n + j];
        }
    }
    s
}

fn det(a: &[f64], n: usize) -> f64 {
    let mut a = a.to_vec();
    let mut d = 1.0;
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .unwrap();
        if a[p * n + c] == 0.0 {
            return 0.0;
        }
        if p != c {
            for j in 0..n {
                a.swap(p * n + j, c * n + j);
            }
            d = -d;
        }
        d *= a[c * n + c];
        for i in c + 1..n {
            let f = a[i * n + c] / a[c * n + c];
            for j in c..n {
                a[i * n + j] -= f * a[c * n + j];
            }
        }
    }
    d
}

fn w_of(a: &[f64], n: usize, q: &[f64], z: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|i| q[i] + (0..n).map(|j| a[i * n + j] * z[j]).sum::<f64>())
        .collect()
}

/// z scale of the certificate module, recomputed here: max(|z|_inf, |q|_inf / |M|_inf).
fn z_scale(a: &[f64], n: usize, q: &[f64], z: &[f64]) -> f64 {
    let nm = norm_inf_mat(a, n);
    let s = if nm > 0.0 {
        norm_inf(z).max(norm_inf(q) / nm)
    } else {
        norm_inf(z)
    };
    if s > 0.0 {
        s
    } else {
        1.0
    }
}

fn w_scale(a: &[f64], n: usize, q: &[f64], z: &[f64]) -> f64 {
    let s = norm_inf(q).max(norm_inf_mat(a, n) * norm_inf(z));
    if s > 0.0 {
        s
    } else {
        1.0
    }
}

/// A solution found by enumerating the complementary bases.
#[derive(Debug, Clone)]
struct EnumSol {
    z: Vec<f64>,
    w: Vec<f64>,
    /// cond_inf(M_JJ) of its basis.
    kappa: f64,
}

/// Largest cond_inf(M_JJ) for which a principal block counts as nonsingular in the enumeration.
const KAPPA_SINGULAR: f64 = 1e10;

/// All complementary basic solutions: for each J with cond(M_JJ) < KAPPA_SINGULAR, z_J solves
/// M_JJ z_J = -q_J, z_rest = 0; accepted if z >= -tol z_scale and w >= -tol w_scale with
/// tol = K_FWD m eps kappa (rounding of this very solve).
fn enumerate(lcp: &Lcp) -> Vec<EnumSol> {
    let n = lcp.q.len();
    let a = dense(lcp);
    let q = &lcp.q;
    let mut out = Vec::new();
    for mask in 0u32..(1u32 << n) {
        let idx: Vec<usize> = (0..n).filter(|&i| mask & (1 << i) != 0).collect();
        let k = idx.len();
        let sub = principal(&a, n, &idx);
        let kappa = cond_inf(&sub, k);
        if kappa >= KAPPA_SINGULAR {
            continue;
        }
        let rhs: Vec<f64> = idx.iter().map(|&i| -q[i]).collect();
        let zj = solve_dense(&sub, k, &rhs, 1).unwrap();
        let mut z = vec![0.0; n];
        for (r, &i) in idx.iter().enumerate() {
            z[i] = zj[r];
        }
        let w = w_of(&a, n, q, &z);
        let tol = K_FWD * (n as f64) * EPS * kappa;
        let zs = z_scale(&a, n, q, &z);
        let ws = w_scale(&a, n, q, &z);
        let ok = (0..n).all(|i| z[i] >= -tol * zs && w[i] >= -tol * ws);
        if ok {
            out.push(EnumSol { z, w, kappa });
        }
    }
    out
}

// ------------------------------------------------------------------------------------------------
// Random generators.

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

fn random_q(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| uniform(rng, -1.0, 1.0)).collect()
}

/// B B^T for a random n x r matrix B (entries uniform in [-1, 1]).
fn gram(rng: &mut ChaCha8Rng, n: usize, r: usize) -> Vec<f64> {
    let b: Vec<f64> = (0..n * r).map(|_| uniform(rng, -1.0, 1.0)).collect();
    gram_of(&b, n, r)
}

fn gram_of(b: &[f64], n: usize, r: usize) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = (0..r).map(|k| b[i * r + k] * b[j * r + k]).sum();
        }
    }
    a
}

fn is_p_matrix(a: &[f64], n: usize, min_minor: f64) -> bool {
    (1u32..(1u32 << n)).all(|mask| {
        let idx: Vec<usize> = (0..n).filter(|&i| mask & (1 << i) != 0).collect();
        det(&principal(a, n, &idx), idx.len()) > min_minor
    })
}

/// x^T A x > 0 for all x != 0 (Cholesky of the symmetric part succeeds).
fn is_positive_definite(a: &[f64], n: usize) -> bool {
    let mut s = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            s[i * n + j] = 0.5 * (a[i * n + j] + a[j * n + i]);
        }
    }
    for c in 0..n {
        let d = s[c * n + c] - (0..c).map(|k| s[c * n + k] * s[c * n + k]).sum::<f64>();
        if d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        s[c * n + c] = d;
        for i in c + 1..n {
            let v = s[i * n + c] - (0..c).map(|k| s[i * n + k] * s[c * n + k]).sum::<f64>();
            s[i * n + c] = v / d;
        }
    }
    true
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PClass {
    /// B B^T + 0.1 I.
    Spd,
    /// B B^T + 0.1 I + S, S skew-symmetric: positive definite, nonsymmetric.
    PdNonsymmetric,
    /// Strictly row diagonally dominant with positive diagonal, nonsymmetric.
    DiagDominant,
    /// P-matrices whose symmetric part is indefinite (all principal minors checked > 1e-3).
    NotPd,
}

fn random_p_matrix(rng: &mut ChaCha8Rng, n: usize, class: PClass) -> Vec<f64> {
    match class {
        PClass::Spd => {
            let mut a = gram(rng, n, n);
            for i in 0..n {
                a[i * n + i] += 0.1;
            }
            a
        }
        PClass::PdNonsymmetric => {
            let mut a = gram(rng, n, n);
            for i in 0..n {
                a[i * n + i] += 0.1;
                for j in 0..i {
                    let s = uniform(rng, -1.0, 1.0);
                    a[i * n + j] += s;
                    a[j * n + i] -= s;
                }
            }
            a
        }
        PClass::DiagDominant => {
            let mut a: Vec<f64> = (0..n * n).map(|_| uniform(rng, -1.0, 1.0)).collect();
            for i in 0..n {
                let off: f64 = (0..n).filter(|&j| j != i).map(|j| a[i * n + j].abs()).sum();
                a[i * n + i] = off + uniform(rng, 0.1, 1.0);
            }
            a
        }
        PClass::NotPd => loop {
            // Unit upper part with large entries, small lower part: P-matrices that are not PD.
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = match i.cmp(&j) {
                        std::cmp::Ordering::Equal => uniform(rng, 0.5, 1.5),
                        std::cmp::Ordering::Less => uniform(rng, -3.0, 3.0),
                        std::cmp::Ordering::Greater => uniform(rng, -0.3, 0.3),
                    };
                }
            }
            if is_p_matrix(&a, n, 1e-3) && (n == 1 || !is_positive_definite(&a, n)) {
                return a;
            }
        },
    }
}

// ------------------------------------------------------------------------------------------------
// Statistics for the summary.

#[derive(Debug, Default, Clone)]
struct Stats {
    count: usize,
    solved: usize,
    rays: usize,
    /// Worst `Certificate::worst()` over the solved cases.
    worst_cert: f64,
    /// Worst err / (m eps kappa scale) of the compared quantity (z or w).
    worst_err_ratio: f64,
    max_pivots: usize,
    total_pivots: usize,
    /// Cases with more than m + 1 pivots.
    above_m_plus_1: usize,
}

impl Stats {
    fn add(&mut self, s: &LcpSolution, m: usize) {
        self.count += 1;
        self.max_pivots = self.max_pivots.max(s.pivots);
        self.total_pivots += s.pivots;
        if s.pivots > m + 1 {
            self.above_m_plus_1 += 1;
        }
        match s.status {
            LcpStatus::Solved => {
                self.solved += 1;
                self.worst_cert = self.worst_cert.max(s.certificate.worst());
            }
            LcpStatus::RayTermination => self.rays += 1,
            _ => {}
        }
    }

    fn line(&self, name: &str) -> String {
        format!(
            "{name:<28} n={:>4} solved={:>4} rays={:>4} worst_cert={:.2e} worst_err/(m eps kappa)={:.2} pivots max={} mean={:.2} (>m+1: {})",
            self.count,
            self.solved,
            self.rays,
            self.worst_cert,
            self.worst_err_ratio,
            self.max_pivots,
            self.total_pivots as f64 / self.count.max(1) as f64,
            self.above_m_plus_1,
        )
    }
}

/// Cases per size m = 1..=6 in the random cross-checks.
const PER_SIZE: usize = 60;

/// Lemke vs. enumeration on random P-matrix LCPs: always Solved, z equal to the unique solution.
fn run_p_class(class: PClass, seed: u64) -> Stats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats::default();
    for n in 1..=6 {
        for case in 0..PER_SIZE {
            let a = random_p_matrix(&mut rng, n, class);
            let q = random_q(&mut rng, n);
            let lcp = lcp_from_dense(&a, n, &q);
            let sols = enumerate(&lcp);
            assert!(
                !sols.is_empty(),
                "{class:?} n={n} case={case}: enumeration found no solution of a P-matrix LCP"
            );
            // A P-matrix LCP has one solution; several accepted bases must agree (degenerate case).
            let e = &sols[0];
            let s = solve_lemke(&lcp, &LemkeSettings::default());
            st.add(&s, n);
            assert_eq!(
                s.status,
                LcpStatus::Solved,
                "{class:?} n={n} case={case}: {s:?}"
            );
            let kappa = sols.iter().map(|e| e.kappa).fold(1.0, f64::max);
            let zs = z_scale(&a, n, &q, &e.z);
            let err =
                s.z.iter()
                    .zip(&e.z)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            let unit = n as f64 * EPS * kappa * zs;
            st.worst_err_ratio = st.worst_err_ratio.max(err / unit);
            assert!(
                err <= K_FWD * unit,
                "{class:?} n={n} case={case}: |z - z_enum| = {err:e} > {:e} (kappa {kappa:e})",
                K_FWD * unit
            );
            let tol = K_CERT * n as f64 * EPS * kappa;
            assert!(
                s.certificate.holds(tol),
                "{class:?} n={n} case={case}: certificate {:?} fails at {tol:e}",
                s.certificate
            );
        }
    }
    st
}

/// Degenerate P-matrix LCPs (exact ties everywhere): `k` identical copies of a random SPD block
/// coupled symmetrically, `M = I_k (x) A + c 1 1^T (x) A'` (SPD), with `q` repeated over the copies,
/// so that every ratio test ties exactly between the copies (many yield points reaching the same
/// plane in one step); and small-integer diagonally dominant M with small-integer q (zeros in q give
/// degenerate basic solutions). Compared with enumeration like `run_p_class`.
fn run_degenerate(seed: u64) -> Stats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats::default();
    for case in 0..6 * PER_SIZE {
        let (a, q, n) = if case % 2 == 0 {
            let s = rng.random_range(1..=3usize);
            let k = rng.random_range(2..=(6 / s));
            let n = s * k;
            let mut blk = gram(&mut rng, s, s);
            for i in 0..s {
                blk[i * s + i] += 0.1;
            }
            let cpl = gram(&mut rng, s, s);
            let c = if rng.random_bool(0.5) {
                0.0
            } else {
                uniform(&mut rng, 0.0, 1.0)
            };
            let qs = random_q(&mut rng, s);
            let mut a = vec![0.0; n * n];
            for (bi, bj) in (0..k).flat_map(|bi| (0..k).map(move |bj| (bi, bj))) {
                for i in 0..s {
                    for j in 0..s {
                        let diag = if bi == bj { blk[i * s + j] } else { 0.0 };
                        a[(bi * s + i) * n + bj * s + j] = diag + c * cpl[i * s + j];
                    }
                }
            }
            let q: Vec<f64> = (0..n).map(|i| qs[i % s]).collect();
            (a, q, n)
        } else {
            let n = rng.random_range(1..=6usize);
            let mut a: Vec<f64> = (0..n * n)
                .map(|_| rng.random_range(-2..=2) as f64)
                .collect();
            for i in 0..n {
                let off: f64 = (0..n).filter(|&j| j != i).map(|j| a[i * n + j].abs()).sum();
                a[i * n + i] = off + rng.random_range(1..=2) as f64;
            }
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3..=3) as f64).collect();
            (a, q, n)
        };
        let lcp = lcp_from_dense(&a, n, &q);
        let sols = enumerate(&lcp);
        assert!(
            !sols.is_empty(),
            "degenerate case {case}: no solution by enumeration"
        );
        let s = solve_lemke(&lcp, &LemkeSettings::default());
        st.add(&s, n);
        assert_eq!(s.status, LcpStatus::Solved, "degenerate case {case}: {s:?}");
        let kappa = sols.iter().map(|e| e.kappa).fold(1.0, f64::max);
        let unit = n as f64 * EPS * kappa * z_scale(&a, n, &q, &sols[0].z);
        for e in &sols {
            let err =
                s.z.iter()
                    .zip(&e.z)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            st.worst_err_ratio = st.worst_err_ratio.max(err / unit);
            assert!(
                err <= K_FWD * unit,
                "degenerate case {case}: |z - z_enum| = {err:e} > {:e}",
                K_FWD * unit
            );
        }
        let tol = K_CERT * n as f64 * EPS * kappa;
        assert!(
            s.certificate.holds(tol),
            "degenerate case {case}: {:?}",
            s.certificate
        );
    }
    st
}

/// Symmetric PSD, rank deficient (M = B B^T, rank(B) < m, some rows of B opposite multiples of
/// others, which creates nonnegative null vectors and hence infeasible q): Lemke ends on a ray
/// exactly when the enumeration finds no solution; otherwise w (unique for symmetric PSD M) agrees.
fn run_psd_class(seed: u64) -> Stats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats::default();
    for n in 1..=6usize {
        for case in 0..PER_SIZE {
            let r = rng.random_range(0..n);
            let mut b: Vec<f64> = (0..n * r).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
            if n >= 2 && r > 0 && rng.random_bool(0.5) {
                let i = rng.random_range(0..n);
                let j = (i + 1 + rng.random_range(0..n - 1)) % n;
                let c = uniform(&mut rng, 0.5, 2.0);
                for k in 0..r {
                    b[j * r + k] = -c * b[i * r + k];
                }
            }
            let a = gram_of(&b, n, r);
            let q = random_q(&mut rng, n);
            let lcp = lcp_from_dense(&a, n, &q);
            let sols = enumerate(&lcp);
            let s = solve_lemke(&lcp, &LemkeSettings::default());
            st.add(&s, n);
            if sols.is_empty() {
                assert_eq!(
                    s.status,
                    LcpStatus::RayTermination,
                    "PSD n={n} case={case}: no solution by enumeration, Lemke says {s:?}"
                );
                continue;
            }
            assert_eq!(
                s.status,
                LcpStatus::Solved,
                "PSD n={n} case={case}: {s:?} vs {sols:?}"
            );
            let kappa = sols.iter().map(|e| e.kappa).fold(1.0, f64::max);
            let e = &sols[0];
            let ws = w_scale(&a, n, &q, &e.z);
            let unit = n as f64 * EPS * kappa * ws;
            for e in &sols {
                // All enumerated solutions share w (symmetric PSD): a check of the reference itself.
                let d =
                    e.w.iter()
                        .zip(&sols[0].w)
                        .map(|(x, y)| (x - y).abs())
                        .fold(0.0, f64::max);
                assert!(
                    d <= 2.0 * K_FWD * unit,
                    "PSD n={n} case={case}: reference w not unique"
                );
            }
            let err =
                s.w.iter()
                    .zip(&e.w)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            st.worst_err_ratio = st.worst_err_ratio.max(err / unit);
            assert!(
                err <= K_FWD * unit,
                "PSD n={n} case={case}: |w - w_enum| = {err:e} > {:e}",
                K_FWD * unit
            );
            let tol = K_CERT * n as f64 * EPS * kappa;
            assert!(
                s.certificate.holds(tol),
                "PSD n={n} case={case}: certificate {:?} fails at {tol:e}",
                s.certificate
            );
        }
    }
    st
}

// ------------------------------------------------------------------------------------------------
// Independent QP solver: primal active set for min 1/2 x^T A x + b^T x, x >= 0, A SPD.

/// Returns x and the free set F (x_F solves A_FF x_F = -b_F exactly up to rounding).
fn qp_active_set(a: &[f64], n: usize, b: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut x = vec![0.0; n];
    let mut free = vec![false; n];
    let scale = norm_inf(b).max(1e-300);
    for _ in 0..(10 * (n + 1) * (n + 1)) {
        let f: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        let sub = principal(a, n, &f);
        let rhs: Vec<f64> = f.iter().map(|&i| -b[i]).collect();
        let yf = solve_dense(&sub, f.len(), &rhs, 1).expect("A_FF singular");
        let mut y = vec![0.0; n];
        for (r, &i) in f.iter().enumerate() {
            y[i] = yf[r];
        }
        if f.iter().all(|&i| y[i] > 0.0) {
            x = y;
            // Multipliers of the bounds: the gradient on the fixed set.
            let g = w_of(a, n, b, &x);
            let worst = (0..n)
                .filter(|&i| !free[i])
                .min_by(|&i, &j| g[i].total_cmp(&g[j]));
            match worst {
                Some(i) if g[i] < -1e-14 * scale => free[i] = true,
                _ => return (x, f),
            }
        } else {
            // Step toward y until the first free variable hits its bound.
            let mut alpha = 1.0;
            let mut block = usize::MAX;
            for &i in &f {
                if y[i] <= 0.0 {
                    let t = x[i] / (x[i] - y[i]);
                    if t < alpha {
                        alpha = t;
                        block = i;
                    }
                }
            }
            for &i in &f {
                x[i] += alpha * (y[i] - x[i]);
            }
            if block == usize::MAX {
                // y_i = 0 exactly with x_i = 0: fix it.
                block = *f.iter().find(|&&i| y[i] <= 0.0).unwrap();
            }
            x[block] = 0.0;
            free[block] = false;
        }
    }
    panic!("active-set QP did not terminate");
}

// ------------------------------------------------------------------------------------------------
// Murty's family (Murty 1978; Murty, "Linear Complementarity, Linear and Nonlinear Programming",
// ch. 6): M lower triangular with 1 on the diagonal and 2 below, q_i = -sum_{k=n-i}^{n} 2^k
// (i = 0..n-1). Lemke with d = (1, ..., 1) takes exactly 2^n pivots.

fn murty(n: usize) -> Lcp {
    Lcp {
        m: Mat::from_fn(n, n, |i, j| match i.cmp(&j) {
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Greater => 2.0,
            std::cmp::Ordering::Less => 0.0,
        }),
        q: (0..n)
            .map(|i| -((n - i)..=n).map(|k| 2f64.powi(k as i32)).sum::<f64>())
            .collect(),
    }
}

// ================================================================================================
// (1) The table of small LCPs with known answers (shared/notes/references.md).

fn r(v: &[f64]) -> Vec<f64> {
    v.to_vec()
}

#[rstest]
#[case::pd_interior(vec![r(&[2.0, 1.0]), r(&[1.0, 2.0])], r(&[-5.0, -6.0]), Some(r(&[4.0 / 3.0, 7.0 / 3.0])), r(&[0.0, 0.0]))]
#[case::pd_one_active(vec![r(&[2.0, 1.0]), r(&[1.0, 2.0])], r(&[-1.0, 1.0]), Some(r(&[0.5, 0.0])), r(&[0.0, 1.5]))]
#[case::triangular(vec![r(&[1.0, 2.0]), r(&[0.0, 1.0])], r(&[-1.0, -1.0]), Some(r(&[0.0, 1.0])), r(&[1.0, 0.0]))]
#[case::identity_all_ties(vec![r(&[1.0, 0.0, 0.0]), r(&[0.0, 1.0, 0.0]), r(&[0.0, 0.0, 1.0])], r(&[-1.0, -1.0, -1.0]), Some(r(&[1.0, 1.0, 1.0])), r(&[0.0, 0.0, 0.0]))]
#[case::singular_psd_nonunique_z(vec![r(&[1.0, -1.0]), r(&[-1.0, 1.0])], r(&[-1.0, 1.0]), None, r(&[0.0, 0.0]))]
#[case::rank_one(vec![r(&[1.0, 1.0]), r(&[1.0, 1.0])], r(&[0.0, -1.0]), Some(r(&[0.0, 1.0])), r(&[1.0, 0.0]))]
fn table_solved(
    #[case] rows: Vec<Vec<f64>>,
    #[case] q: Vec<f64>,
    #[case] z: Option<Vec<f64>>,
    #[case] w: Vec<f64>,
) {
    let lcp = lcp_from_rows(&rows, &q);
    let n = q.len();
    let s = solve_lemke(&lcp, &LemkeSettings::default());
    assert_eq!(s.status, LcpStatus::Solved, "{s:?}");
    // Exact small integers and thirds: a few ulps of the O(1) data.
    let tol = 4.0 * n as f64 * EPS * 8.0;
    for (a, b) in s.w.iter().zip(&w) {
        assert!((a - b).abs() <= tol, "w = {:?}, expected {w:?}", s.w);
    }
    if let Some(z) = z {
        for (a, b) in s.z.iter().zip(&z) {
            assert!((a - b).abs() <= tol, "z = {:?}, expected {z:?}", s.z);
        }
    } else {
        // z = (1 + t, t), t >= 0: on that line and nonnegative.
        assert!(
            s.z[1] >= 0.0 && (s.z[0] - s.z[1] - 1.0).abs() <= tol,
            "z = {:?}",
            s.z
        );
    }
    assert!(s.certificate.complementarity <= tol, "{:?}", s.certificate);
    assert!(s.certificate.holds(tol), "{:?}", s.certificate);
    // The paper's small-problem claim: at most m + 1 exchanges (z0 in, m complementary pivots).
    assert!(s.pivots <= n + 1, "pivots {}", s.pivots);
}

#[test]
fn table_skew_has_no_solution_and_ends_on_a_ray() {
    let lcp = lcp_from_rows(&[r(&[0.0, 1.0]), r(&[-1.0, 0.0])], &[-1.0, -1.0]);
    let s = solve_lemke(&lcp, &LemkeSettings::default());
    assert_eq!(s.status, LcpStatus::RayTermination, "{s:?}");
    assert!(enumerate(&lcp).is_empty());
}

#[test]
fn trivial_q_nonnegative_takes_no_pivot() {
    let lcp = lcp_from_rows(&[r(&[0.0, -3.0]), r(&[5.0, -1.0])], &[0.0, 2.0]);
    let s = solve_lemke(&lcp, &LemkeSettings::default());
    assert_eq!((s.status, s.pivots), (LcpStatus::Solved, 0));
    assert_eq!(s.z, vec![0.0, 0.0]);
    assert_eq!(s.w, vec![0.0, 2.0]);
}

#[test]
fn covering_vector_is_used_and_gives_the_same_solution() {
    // Unique solution (P-matrix): any positive covering vector must reach it.
    let lcp = lcp_from_rows(&[r(&[2.0, 1.0]), r(&[1.0, 2.0])], &[-5.0, -6.0]);
    for d in [
        vec![1.0, 1.0],
        vec![1.0, 10.0],
        vec![1e-3, 1.0],
        vec![7.0, 0.5],
    ] {
        let s = solve_lemke(
            &lcp,
            &LemkeSettings {
                covering: Some(d.clone()),
                ..Default::default()
            },
        );
        assert_eq!(s.status, LcpStatus::Solved, "d = {d:?}");
        assert!(
            (s.z[0] - 4.0 / 3.0).abs() <= 16.0 * EPS && (s.z[1] - 7.0 / 3.0).abs() <= 16.0 * EPS
        );
    }
}

/// The covering vector decides the path (the test above cannot tell d from d = 1: on a
/// P-matrix every d reaches the same z). M = [[-2, -1, 1], [2, -2, 1], [3, 2, 3]] (not a
/// P-matrix: M_22 = -2), q = (2, -2, 1), the LCP of `restart_after_ray_of_indefinite_m` in
/// src/lcp/lemke.rs. By hand: of the 8 complementary bases only J = {1} (and the degenerate
/// J = {1, 2}, the same point) is feasible, z = (1, 0, 0), w = (0, 0, 4). Lemke's path:
/// pivot 1, z0 = 2 / d2 enters for w2 (the only negative q). Pivot 2, z2 enters; with w2 = 0,
/// z0 = (2 + 2 z2) / d2 and w1 = 2 - z2 + d1 z0 = 2 (1 + r) + (2 r - 1) z2, r = d1 / d2, while
/// w3 = 1 + 2 z2 + d3 z0 grows. So for r >= 1/2 (d = 1 among them) nothing blocks: a ray after
/// 1 pivot. For r < 1/2, w1 blocks at z2 = 2 (1 + r) / (1 - 2 r) and z1 enters (pivot 3):
/// z2 = z2(0) (1 - z1) and z0 = z0(0) (1 - z1) reach 0 together at z1 = 1 (w3 later: for
/// d = (1/4, 1, 1) w3 = 23 - 19 z1, zero at 23/19), and z0 leaves on the tie: Solved in 3
/// pivots at z = (1, 0, 0), w = (0, 0, 4). If `covering` were ignored (d = 1), every case below
/// would end on the ray.
#[rstest]
#[case::ones(vec![1.0, 1.0, 1.0], None)]
#[case::ratio_at_the_threshold(vec![1.0, 2.0, 1.0], None)]
#[case::ratio_above(vec![0.6, 1.0, 5.0], None)]
#[case::quarter(vec![0.25, 1.0, 1.0], Some(3))]
#[case::third(vec![1.0, 3.0, 0.1], Some(3))]
#[case::tiny_d1(vec![1e-3, 1.0, 1.0], Some(3))]
fn covering_vector_decides_ray_or_solution(#[case] d: Vec<f64>, #[case] solved: Option<usize>) {
    let lcp = lcp_from_rows(
        &[
            r(&[-2.0, -1.0, 1.0]),
            r(&[2.0, -2.0, 1.0]),
            r(&[3.0, 2.0, 3.0]),
        ],
        &[2.0, -2.0, 1.0],
    );
    let s = solve_lemke(
        &lcp,
        &LemkeSettings {
            covering: Some(d.clone()),
            ..Default::default()
        },
    );
    let Some(pivots) = solved else {
        assert_eq!(
            (s.status, s.pivots),
            (LcpStatus::RayTermination, 1),
            "d = {d:?}: {s:?}"
        );
        return;
    };
    assert_eq!(
        (s.status, s.pivots),
        (LcpStatus::Solved, pivots),
        "d = {d:?}: {s:?}"
    );
    // Tolerance: three Gauss-Jordan steps on a tableau whose basic values stay below 32
    // (largest: w3 after pivot 2, 1 + 2 z2 + d3 z0 = 23 for d = (1/4, 1, 1); 17.6 for
    // (1, 3, 0.1); 11.0 for (1e-3, 1, 1)) and whose M entries are small integers, each step
    // rounding by about eps of those values: 3 * 32 eps, doubled for the final refinement.
    let tol = 2.0 * 3.0 * 32.0 * EPS;
    let (z, w) = ([1.0, 0.0, 0.0], [0.0, 0.0, 4.0]);
    for i in 0..3 {
        assert!(
            (s.z[i] - z[i]).abs() <= tol && (s.w[i] - w[i]).abs() <= tol,
            "d = {d:?}: z = {:?}, w = {:?}",
            s.z,
            s.w
        );
    }
    // The enumeration agrees that this is the only solution.
    let sols = enumerate(&lcp);
    assert_eq!(
        sols.len(),
        2,
        "J = {{1}} and the degenerate J = {{1, 2}}: {sols:?}"
    );
    assert!(sols
        .iter()
        .all(|e| (e.z[0] - 1.0).abs() <= tol && e.z[1].abs() <= tol));
}

#[test]
fn non_finite_data_is_a_numerical_breakdown() {
    let lcp = lcp_from_rows(&[r(&[f64::NAN, 1.0]), r(&[1.0, 2.0])], &[-1.0, -1.0]);
    let s = solve_lemke(&lcp, &LemkeSettings::default());
    assert_eq!(s.status, LcpStatus::NumericalBreakdown);
}

/// The product form's certificate (M applied without its columns) takes the scale of the
/// terms it was given and |z|_inf as the z scale; its raw values are the dense certificate's.
#[test]
fn certificate_of_a_product_uses_its_terms_and_the_size_of_z() {
    let lcp = lcp_from_rows(&[r(&[2.0, 1.0]), r(&[1.0, 2.0])], &[-5.0, -6.0]);
    for (z, claimed) in [
        ([4.0 / 3.0, 7.0 / 3.0], [0.0, 0.0]),
        ([3.0, 3.0], [0.0, 0.0]),
        ([-0.1, 3.0], [1.0, 0.0]),
    ] {
        let w = epcontact::lcp::certificate::recompute_w(&lcp, &z);
        let dense = Certificate::compute(&lcp, &z, &claimed);
        let product = Certificate::of_product(&z, &w, &claimed, 10.0);
        let z_inf = z.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert_eq!((product.w_scale, product.z_scale), (10.0, z_inf));
        let raw = |c: &Certificate| (c.complementarity, c.min_z, c.min_w, c.residual);
        assert_eq!(raw(&product), raw(&dense), "z {z:?}");
        assert_eq!(product.holds(1e-12), dense.holds(1e-12), "z {z:?}");
    }
}

#[test]
fn certificate_detects_violations() {
    let lcp = lcp_from_rows(&[r(&[2.0, 1.0]), r(&[1.0, 2.0])], &[-5.0, -6.0]);
    let good = Certificate::compute(&lcp, &[4.0 / 3.0, 7.0 / 3.0], &[0.0, 0.0]);
    assert!(good.holds(1e-15), "{good:?}");
    // Wrong w (residual), negative z, positive pair (complementarity).
    let bad_w = Certificate::compute(&lcp, &[4.0 / 3.0, 7.0 / 3.0], &[0.0, 1e-6]);
    assert!(!bad_w.holds(1e-9) && bad_w.rel_residual > 1e-8);
    let z = [-0.1, 3.0];
    let w_neg = epcontact::lcp::certificate::recompute_w(&lcp, &z);
    let bad_z = Certificate::compute(&lcp, &z, &w_neg);
    assert!(!bad_z.holds(1e-3) && bad_z.min_z == -0.1);
    let z = [3.0, 3.0];
    let w = epcontact::lcp::certificate::recompute_w(&lcp, &z);
    let bad_c = Certificate::compute(&lcp, &z, &w);
    assert_eq!(bad_c.complementarity, 3.0);
    assert!(!bad_c.holds(0.1));
    // A claimed w that looks complementary does not hide a wrong z: complementarity and
    // feasibility are those of q + M z = (4, 3); the claim shows as the residual.
    let claimed = Certificate::compute(&lcp, &z, &[0.0, 0.0]);
    assert_eq!(claimed.complementarity, 3.0);
    assert_eq!((claimed.min_w, claimed.residual), (3.0, 4.0));
    // Scale invariance of the relative numbers under (M, q) -> (a M, a q), w -> a w.
    let lcp2 = Lcp {
        m: Mat::from_fn(2, 2, |i, j| 1e6 * lcp.m[(i, j)]),
        q: lcp.q.iter().map(|x| 1e6 * x).collect(),
    };
    let w2: Vec<f64> = w.iter().map(|x| 1e6 * x).collect();
    let c2 = Certificate::compute(&lcp2, &z, &w2);
    assert!((c2.rel_complementarity - bad_c.rel_complementarity).abs() <= 4.0 * EPS);
}

// ================================================================================================
// (2) Lemke against enumeration of all 2^m complementary bases.

#[rstest]
#[case::spd(PClass::Spd, 1001)]
#[case::pd_nonsymmetric(PClass::PdNonsymmetric, 1002)]
#[case::diag_dominant(PClass::DiagDominant, 1003)]
#[case::not_pd(PClass::NotPd, 1004)]
fn random_p_matrices_match_enumeration(#[case] class: PClass, #[case] seed: u64) {
    let st = run_p_class(class, seed);
    eprintln!("{}", st.line(&format!("{class:?}")));
    assert_eq!(st.count, 6 * PER_SIZE);
    assert_eq!(st.solved, st.count);
}

#[test]
fn degenerate_p_matrices_match_enumeration() {
    let st = run_degenerate(1005);
    eprintln!("{}", st.line("Degenerate (ties)"));
    assert_eq!(st.solved, 6 * PER_SIZE);
}

#[test]
fn random_psd_ray_iff_infeasible_and_w_matches() {
    let st = run_psd_class(2001);
    eprintln!("{}", st.line("PSD rank-deficient"));
    // The family must exercise both outcomes, or the test proves nothing.
    assert!(st.rays >= 20 && st.solved >= 100, "{st:?}");
}

/// General small-integer LCPs (no structure: Lemke may end on a ray even when a solution exists).
/// Data this degenerate make a first-index tie rule cycle, and an exact zero computed as 1e-17 look
/// like a pivot: with the lexicographic rule Lemke must always terminate (Solved or ray, never the
/// pivot limit: the path has fewer than C(2m+1, m) bases), and `Solved` must be a true solution
/// that the enumeration also finds.
fn run_general_integer(seed: u64, cases: usize) -> Stats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats::default();
    let run = |a: Vec<f64>, q: Vec<f64>, st: &mut Stats| {
        let n = q.len();
        let lcp = lcp_from_dense(&a, n, &q);
        let s = solve_lemke(&lcp, &LemkeSettings::default());
        st.add(&s, n);
        assert!(
            matches!(s.status, LcpStatus::Solved | LcpStatus::RayTermination),
            "general a={a:?} q={q:?}: {s:?}"
        );
        if s.status == LcpStatus::Solved {
            let sols = enumerate(&lcp);
            let hit = sols.iter().any(|e| {
                let unit = n as f64 * EPS * e.kappa * z_scale(&a, n, &q, &e.z);
                s.z.iter()
                    .zip(&e.z)
                    .all(|(x, y)| (x - y).abs() <= K_FWD * unit)
            });
            assert!(
                hit,
                "general a={a:?} q={q:?}: Lemke's z {:?} is no basic solution",
                s.z
            );
            let kappa = sols.iter().map(|e| e.kappa).fold(1.0, f64::max);
            let tol = K_CERT * n as f64 * EPS * kappa;
            assert!(
                s.certificate.holds(tol),
                "general a={a:?} q={q:?}: {:?}",
                s.certificate
            );
        }
    };
    // Regression cases: the first cycles under a first-index tie rule, the second pivoted on a
    // rounding-level 5.6e-17 with a pivot tolerance relative to the entry itself.
    run(
        vec![
            -2., -2., 1., -2., 0., -2., -1., -2., -1., -2., 1., 1., -2., 2., -2., 0.,
        ],
        vec![-1., 0., -2., 0.],
        &mut st,
    );
    run(
        vec![
            1., 2., 1., 1., -1., -1., 0., -1., 0., 1., 2., 0., -2., 0., -1., -1.,
        ],
        vec![-2., 1., -1., -1.],
        &mut st,
    );
    for _ in 0..cases {
        let n = rng.random_range(2..=5usize);
        let a: Vec<f64> = (0..n * n)
            .map(|_| rng.random_range(-2..=2) as f64)
            .collect();
        let q: Vec<f64> = (0..n).map(|_| rng.random_range(-2..=1) as f64).collect();
        run(a, q, &mut st);
    }
    st
}

#[test]
fn general_integer_lcps_always_terminate() {
    let st = run_general_integer(5001, 20_000);
    eprintln!("{}", st.line("General integer (m=2..5)"));
    assert!(st.solved > 1000 && st.rays > 1000, "{st:?}");
}

// ================================================================================================
// (3) Against an independent QP solve (primal active set).

fn run_qp(seed: u64) -> Stats {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = Stats::default();
    for &n in &[5usize, 10, 20, 40] {
        for case in 0..25 {
            let mut a = gram(&mut rng, n, n);
            for i in 0..n {
                a[i * n + i] += 0.05 * n as f64;
            }
            let b = random_q(&mut rng, n);
            let (x, f) = qp_active_set(&a, n, &b);
            let lcp = lcp_from_dense(&a, n, &b);
            let s = solve_lemke(&lcp, &LemkeSettings::default());
            st.add(&s, n);
            assert_eq!(s.status, LcpStatus::Solved, "QP n={n} case={case}");
            let kappa = cond_inf(&principal(&a, n, &f), f.len()).max(1.0);
            let unit = n as f64 * EPS * kappa * z_scale(&a, n, &b, &x);
            let err =
                s.z.iter()
                    .zip(&x)
                    .map(|(u, v)| (u - v).abs())
                    .fold(0.0, f64::max);
            st.worst_err_ratio = st.worst_err_ratio.max(err / unit);
            assert!(
                err <= K_FWD * unit,
                "QP n={n} case={case}: err {err:e} > {:e}",
                K_FWD * unit
            );
            // The independent solution must itself satisfy the KKT conditions (LCP(A, b)).
            let g = w_of(&a, n, &b, &x);
            let c = Certificate::compute(&lcp, &x, &g);
            let tol = K_CERT * n as f64 * EPS * kappa;
            assert!(
                c.holds(tol),
                "reference QP solution is not a KKT point: {c:?}"
            );
            assert!(
                s.certificate.holds(tol),
                "QP n={n} case={case}: {:?}",
                s.certificate
            );
        }
    }
    st
}

#[test]
fn random_spd_qps_match_active_set() {
    let st = run_qp(3001);
    eprintln!("{}", st.line("SPD QP (m = 5..40)"));
    assert_eq!(st.solved, 100);
}

// ================================================================================================
// (4) Scale invariance.

fn scaled(lcp: &Lcp, a: f64) -> Lcp {
    let n = lcp.q.len();
    Lcp {
        m: Mat::from_fn(n, n, |i, j| a * lcp.m[(i, j)]),
        q: lcp.q.iter().map(|x| a * x).collect(),
    }
}

fn scale_cases() -> Vec<Lcp> {
    let mut v = vec![
        lcp_from_rows(&[r(&[2.0, 1.0]), r(&[1.0, 2.0])], &[-5.0, -6.0]),
        lcp_from_rows(&[r(&[1.0, 2.0]), r(&[0.0, 1.0])], &[-1.0, -1.0]),
        lcp_from_rows(
            &[
                r(&[1.0, 0.0, 0.0]),
                r(&[0.0, 1.0, 0.0]),
                r(&[0.0, 0.0, 1.0]),
            ],
            &[-1.0, -1.0, -1.0],
        ),
        lcp_from_rows(&[r(&[1.0, -1.0]), r(&[-1.0, 1.0])], &[-1.0, 1.0]),
        lcp_from_rows(&[r(&[1.0, 1.0]), r(&[1.0, 1.0])], &[0.0, -1.0]),
        lcp_from_rows(&[r(&[0.0, 1.0]), r(&[-1.0, 0.0])], &[-1.0, -1.0]),
        murty(8),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(4001);
    for k in 0..200 {
        let n = 1 + k % 12;
        let class = [PClass::Spd, PClass::PdNonsymmetric, PClass::DiagDominant][k % 3];
        let a = random_p_matrix(&mut rng, n, class);
        let q = random_q(&mut rng, n);
        v.push(lcp_from_dense(&a, n, &q));
    }
    v
}

#[rstest]
#[case::micro(1e-6)]
#[case::mega(1e6)]
fn scale_invariance_decimal(#[case] alpha: f64) {
    let mut worst = 0.0f64;
    for (k, lcp) in scale_cases().iter().enumerate() {
        let n = lcp.q.len();
        let s0 = solve_lemke(lcp, &LemkeSettings::default());
        let s1 = solve_lemke(&scaled(lcp, alpha), &LemkeSettings::default());
        assert_eq!(s0.status, s1.status, "case {k}");
        assert_eq!(s0.pivots, s1.pivots, "case {k}");
        if s0.status != LcpStatus::Solved {
            continue;
        }
        // The scaled data carry one rounding each (relative eps/2) and are then solved with the
        // same pivot sequence: the solutions differ like two solves of perturbed data.
        let a = dense(lcp);
        let support: Vec<usize> = (0..n).filter(|&i| s0.z[i] > 0.0).collect();
        let kappa = cond_inf(&principal(&a, n, &support), support.len()).max(1.0);
        let unit = n as f64 * EPS * kappa * z_scale(&a, n, &lcp.q, &s0.z);
        let err =
            s0.z.iter()
                .zip(&s1.z)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
        worst = worst.max(err / unit);
        assert!(err <= K_FWD * unit, "case {k}: z differs by {err:e}");
        let tol = K_CERT * n as f64 * EPS * kappa;
        assert!(s1.certificate.holds(tol), "case {k}: {:?}", s1.certificate);
        let dc = (s0.certificate.worst() - s1.certificate.worst()).abs();
        assert!(
            dc <= tol,
            "case {k}: relative certificate changed by {dc:e}"
        );
    }
    eprintln!("scale {alpha:e}: worst |dz|/(m eps kappa z_scale) = {worst:.3}");
}

#[rstest]
#[case::pow2_small(2f64.powi(-20))]
#[case::pow2_large(2f64.powi(20))]
fn scale_invariance_power_of_two_is_exact(#[case] alpha: f64) {
    // Scaling by a power of two is exact in binary floating point: every tolerance in the solver is
    // relative, so the pivot sequence and z must be bitwise identical and w exactly alpha w.
    for (k, lcp) in scale_cases().iter().enumerate() {
        let s0 = solve_lemke(lcp, &LemkeSettings::default());
        let s1 = solve_lemke(&scaled(lcp, alpha), &LemkeSettings::default());
        assert_eq!((s0.status, s0.pivots), (s1.status, s1.pivots), "case {k}");
        assert_eq!(s0.z, s1.z, "case {k}");
        let w0: Vec<f64> = s0.w.iter().map(|x| alpha * x).collect();
        assert_eq!(w0, s1.w, "case {k}");
    }
}

// ================================================================================================
// (5) Murty's exponential family.

#[test]
fn murty_family_takes_exactly_two_to_the_n_pivots() {
    for n in 1..=12 {
        let s = solve_lemke(
            &murty(n),
            &LemkeSettings {
                max_pivots: Some(1 << 13),
                ..Default::default()
            },
        );
        assert_eq!(s.status, LcpStatus::Solved, "n = {n}");
        assert_eq!(s.pivots, 1 << n, "n = {n}");
        assert!(
            s.certificate.holds(4.0 * n as f64 * EPS),
            "{:?}",
            s.certificate
        );
    }
}

#[test]
fn murty_family_hits_the_pivot_limit_quickly() {
    for n in [20usize, 40, 60] {
        let settings = LemkeSettings::default();
        let start = std::time::Instant::now();
        let s = solve_lemke(&murty(n), &settings);
        let elapsed = start.elapsed();
        assert_eq!(s.status, LcpStatus::PivotLimit, "n = {n}");
        assert_eq!(s.pivots, settings.pivot_limit(n));
        assert_eq!(s.pivots, 100 * (n + 1));
        // 100 (n + 1) pivots of O(n^2): milliseconds. A generous bound that still catches a hang.
        assert!(elapsed.as_secs_f64() < 5.0, "n = {n}: {elapsed:?}");
        eprintln!(
            "Murty n={n}: PivotLimit after {} pivots in {elapsed:?}",
            s.pivots
        );
    }
    // An explicit limit is honoured exactly.
    let s = solve_lemke(
        &murty(10),
        &LemkeSettings {
            max_pivots: Some(37),
            ..Default::default()
        },
    );
    assert_eq!((s.status, s.pivots), (LcpStatus::PivotLimit, 37));
}

// ================================================================================================
// Summary for the closing note: `cargo test --profile ci --test lcp summary -- --nocapture`.

#[test]
fn summary() {
    let mut lines = Vec::new();
    let mut total = 0;
    let mut worst_cert = 0.0f64;
    for (class, seed) in [
        (PClass::Spd, 1001),
        (PClass::PdNonsymmetric, 1002),
        (PClass::DiagDominant, 1003),
        (PClass::NotPd, 1004),
    ] {
        let st = run_p_class(class, seed);
        total += st.count;
        worst_cert = worst_cert.max(st.worst_cert);
        lines.push(st.line(&format!("P: {class:?} (m=1..6)")));
    }
    let st = run_degenerate(1005);
    total += st.count;
    worst_cert = worst_cert.max(st.worst_cert);
    lines.push(st.line("P: degenerate/ties (m=1..6)"));
    let st = run_psd_class(2001);
    total += st.count;
    worst_cert = worst_cert.max(st.worst_cert);
    lines.push(st.line("PSD rank-def. (m=1..6)"));
    let st = run_general_integer(5001, 20_000);
    let general = st.count;
    lines.push(st.line("general integer (m=2..5)"));
    let st = run_qp(3001);
    total += st.count;
    worst_cert = worst_cert.max(st.worst_cert);
    lines.push(st.line("SPD QP (m=5..40)"));
    eprintln!("==== LCP cross-check summary ====");
    for l in &lines {
        eprintln!("{l}");
    }
    eprintln!(
        "total random LCPs cross-checked against enumeration / QP: {total}; worst relative certificate: {worst_cert:.3e}"
    );
    eprintln!("plus {general} general integer LCPs checked for termination and basic solutions");
    assert_eq!(total, 6 * 6 * PER_SIZE + 100);
}
