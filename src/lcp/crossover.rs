//! Crossover from the interior point to a vertex: where the interior-point prediction
//! ([`super::interior`]) ends inside a set of solutions whose multipliers are not unique (a
//! mechanism), its predicted set Z holds dependent conditions, M_ZZ is singular and the set is
//! no basis for Lemke. For M positive semidefinite, M_ZZ v = 0 gives M v = 0 (v^T M v = 0), so
//! moving z along such a v changes no w: z + t v solves the LCP as z does while it stays
//! nonnegative (z is the last iterate, whose set is the predicted one). The crossover takes the
//! null space of M_ZZ and, one null direction at a time, moves z until a component reaches zero
//! and drops that condition from Z, as the crossover of an interior-point LP solver does. After
//! as many drops as the null space has dimensions, the rest of Z is independent: a basis, from
//! which Lemke starts ([`super::lemke_bordered`]).
//!
//! The null space comes from inverse iteration: M_ZZ + [`SHIFT`] diag(U_ZZ) is positive
//! definite and factors ([`Bordered::factor`]); two solves of a random right-hand side amplify a
//! direction of eigenvalue lambda by 1 / (lambda + SHIFT U)^2. Vectors are drawn in blocks of
//! [`BLOCK`] and orthogonalized against the basis so far; one whose rest is below
//! [`INDEPENDENT`] of its norm is taken to lie in it, and a block that adds fewer than BLOCK
//! ends the search. So the basis spans the directions of eigenvalue below about
//! SHIFT / sqrt(INDEPENDENT) = 1000 SHIFT (in units of U): the null space and the nearly null
//! one, along which moving z changes w by little; Lemke's path from the vertex corrects that.
//!
//! Measured with the interior point's [`super::interior::REDUCTION`] at 1e-10, which it was
//! then, on footing level 8 (24,143 dofs), the increment into collapse, whose predicted
//! sets of passes 2 and 3 (10,170 and 10,259 conditions, LCPs of 18,933 and 19,036 rows) do not
//! factor (a throwaway driver). With a shift of
//! 1e-14 the singular values of 400 normalized vectors fall from 1.7e-1 (the 181st) to 8.3e-10
//! (the 201st): the null space proper has about 190 dimensions. Per shift: the directions found
//! in passes 2 and 3, the basic values of the vertex's basis that are negative and the most
//! negative over |q|_inf (pass 2), and the increment's pivots (9,806 without the crossover,
//! where both predictions are dropped; - not recorded):
//!
//! | shift | directions | negative basic values | most negative | pivots |
//! |---|---|---|---|---|
//! | 1e-14 | 191, - | 7,372 | -1.6e7 | 21,863 |
//! | 1e-10 | 228, 173 | 5,187 | -3.3e3 | 6,205 |
//! | 1e-8 | 305, 254 | 2,850 | -13.7 | 6,090 |
//! | 1e-7 | 445, 422 | 2,523 | -2.7 | 6,481 |
//! | 1e-6 | 893, 884 | 3,111 | -0.21 | 8,438 |
//!
//! With the null space proper alone the vertex's basis is so ill-conditioned that Lemke's path
//! from it is longer than from the guess; dropping the nearly null directions too gives a
//! basis whose basic solution is near a feasible one, until the directions dropped are no
//! longer nearly null (1e-6). With 1e-8, the binaries before and after run at the same time
//! took 91 s against 65 s for that increment and 157 s against 124 s for the whole run.
//! With the iteration run to 1e-14, those predicted sets factor and the crossover no longer
//! acts in the work-precision study: it stays for the set that still does not (a mechanism
//! whose iterate is not close enough to the central path's end).

use super::bordered::Bordered;
use super::lemke_bordered::Structure;
use faer::Mat;

/// The shift of M_ZZ's diagonal, relative to U_ii, under which a singular M_ZZ factors and
/// below about 1000 times which an eigenvalue counts as null (the module doc's table: 1e-14
/// already factors the footing's predicted sets at collapse; 1e-8 made the fewest pivots).
pub const SHIFT: f64 = 1e-8;

/// Random right-hand sides per block of the null-space search.
pub const BLOCK: usize = 64;

/// A vector whose component outside the basis so far is below this fraction of its norm is
/// taken to lie in the basis.
pub const INDEPENDENT: f64 = 1e-6;

/// Null directions beyond which the crossover gives up (its cost grows with their square).
pub const MAX_NULLITY: usize = 1024;

/// The rows of `set` (LCP rows, `z` the interior point's multipliers per row) that remain after
/// the crossover, as a flag per LCP row; None when the shifted matrix does not factor or the
/// null space exceeds [`MAX_NULLITY`].
pub fn vertex_of(s: &Structure, set: &[bool], z: &[f64]) -> Option<Vec<bool>> {
    let rows: Vec<usize> = (0..set.len()).filter(|&i| set[i]).collect();
    let conds: Vec<usize> = rows.iter().map(|&i| s.incl[i]).collect();
    let u: Vec<f64> = conds
        .iter()
        .map(|&c| s.cs.u_entry(s.block_of, c, c).abs().max(f64::MIN_POSITIVE))
        .collect();
    let shift: Vec<f64> = u.iter().map(|x| SHIFT * x).collect();
    let factor = Bordered::factor(s.stiff, s.cs, s.block_of, &conds, &shift).ok()?;
    let null = null_space(&factor, &u)?;
    let mut zz: Vec<f64> = rows.iter().map(|&i| z[i].max(0.0)).collect();
    let kept = walk_to_vertex(&mut zz, null);
    let mut out = vec![false; set.len()];
    for (&i, &k) in rows.iter().zip(&kept) {
        out[i] = k;
    }
    Some(out)
}

/// An orthonormal basis of the null space of M_ZZ from its shifted factor (`u`: U_ii per
/// condition, the scale of the right-hand sides), None beyond [`MAX_NULLITY`].
fn null_space(factor: &Bordered, u: &[f64]) -> Option<Vec<Vec<f64>>> {
    let n = u.len();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    loop {
        let r = Mat::from_fn(n, BLOCK, |i, _| u[i] * uniform(&mut seed));
        let once = factor.solve_conditions_cols(r.as_ref());
        let scaled = Mat::from_fn(n, BLOCK, |i, j| once[(i, j)] * u[i]);
        let twice = factor.solve_conditions_cols(scaled.as_ref());
        let mut added = 0;
        for j in 0..BLOCK {
            let mut v = twice.col_as_slice(j).to_vec();
            let norm = dot(&v, &v).sqrt();
            if !(norm > 0.0 && norm.is_finite()) {
                return None;
            }
            for _ in 0..2 {
                for b in &basis {
                    let c = dot(&v, b);
                    v.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
                }
            }
            let rest = dot(&v, &v).sqrt();
            if rest > INDEPENDENT * norm {
                v.iter_mut().for_each(|x| *x /= rest);
                basis.push(v);
                added += 1;
            }
        }
        if basis.len() > MAX_NULLITY.min(n) {
            return None;
        }
        if added < BLOCK {
            return Some(basis);
        }
    }
}

/// Moves `z` (>= 0) along the null directions `null` until as many components as there are
/// directions are zero, one per direction: the direction -N N^T z decreases z . z, so some
/// component decreases; the first to reach zero is dropped, and the directions are combined so
/// that none moves it again. Returns the components kept.
fn walk_to_vertex(z: &mut [f64], mut null: Vec<Vec<f64>>) -> Vec<bool> {
    let n = z.len();
    let mut kept = vec![true; n];
    while !null.is_empty() {
        let c: Vec<f64> = null.iter().map(|v| -dot(v, z)).collect();
        let mut d = vec![0.0; n];
        for (v, ci) in null.iter().zip(&c) {
            d.iter_mut().zip(v).for_each(|(x, y)| *x += ci * y);
        }
        if c.iter().all(|&x| x == 0.0) {
            d.clone_from(&null[0]);
        }
        // The first kept component to reach zero along d.
        let first_zero = |d: &[f64]| {
            let scale = d.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            (0..n)
                .filter(|&i| kept[i] && d[i] < -1e-12 * scale)
                .min_by(|&i, &j| (z[i] / -d[i]).total_cmp(&(z[j] / -d[j])))
        };
        let i = match first_zero(&d) {
            Some(i) => i,
            None => {
                // Every kept component grows along d: go the other way.
                d.iter_mut().for_each(|x| *x = -*x);
                match first_zero(&d) {
                    Some(i) => i,
                    None => break,
                }
            }
        };
        let t = z[i] / -d[i];
        for (zk, dk) in z.iter_mut().zip(&d) {
            *zk = (*zk + t * dk).max(0.0);
        }
        z[i] = 0.0;
        kept[i] = false;
        // The direction with the largest entry at i takes out the others' entries there.
        let k = (0..null.len())
            .max_by(|&a, &b| null[a][i].abs().total_cmp(&null[b][i].abs()))
            .expect("not empty");
        let pivot = null.swap_remove(k);
        for v in null.iter_mut() {
            let f = v[i] / pivot[i];
            v.iter_mut().zip(&pivot).for_each(|(x, y)| *x -= f * y);
            v[i] = 0.0;
        }
    }
    kept
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A uniform number in [-0.5, 0.5) from a splitmix64 state.
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut x = *state;
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z = (1, 2, 3) and the null direction (1, -1, 0) / sqrt 2: d = -N N^T z = (1/2, -1/2, 0)
    /// (z . d = -1/2), and z_1 reaches zero at t = 2 / (1/2) = 4, where z = (3, 0, 3).
    #[test]
    fn walks_along_a_null_direction_to_the_first_zero() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let mut z = [1.0, 2.0, 3.0];
        let kept = walk_to_vertex(&mut z, vec![vec![s, -s, 0.0]]);
        assert_eq!(kept, [true, false, true]);
        assert!(
            (z[0] - 3.0).abs() < 1e-14 && z[1] == 0.0 && z[2] == 3.0,
            "{z:?}"
        );
    }

    /// Two null directions drop two components, and the second step moves none already
    /// dropped: N = (e0 - e1, e2 - e3) / sqrt 2 on z = (1, 3, 2, 1) gives d = (1, -1, -1/2, 1/2),
    /// and z_1 leaves first (t = 3 against 4 for z_2): z = (4, 0, 1/2, 5/2). The first direction
    /// (the larger entry at index 1) is used up; the second has none to take out there and
    /// gives d = (0, 0, 1, -1): z_3 leaves at t = 5/2, z = (4, 0, 3, 0).
    #[test]
    fn each_null_direction_drops_one_component() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let mut z = [1.0, 3.0, 2.0, 1.0];
        let null = vec![vec![s, -s, 0.0, 0.0], vec![0.0, 0.0, s, -s]];
        let kept = walk_to_vertex(&mut z, null);
        assert_eq!(kept, [true, false, true, false]);
        let expected = [4.0, 0.0, 3.0, 0.0];
        assert!(
            z.iter().zip(&expected).all(|(a, b)| (a - b).abs() < 1e-13),
            "{z:?}"
        );
    }
}
