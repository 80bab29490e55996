//! A symmetric scaling `S A S` (`S` diagonal, positive) that brings every row's largest
//! modulus near 1, by Ruiz's iteration (Ruiz 2001, "A scaling algorithm to equilibrate both
//! rows and columns norms in matrices"): each pass divides row and column `i` by the square
//! root of their largest modulus. A congruence by a positive diagonal keeps the inertia
//! (Sylvester), and the threshold tests of [`super::factorize`] then compare entries of one
//! scale: on Ipopt's KKT matrices, whose variable rows carry diagonals up to `1e20` (barrier
//! terms, inertia correction) and whose constraint rows `-δ ≈ -1e-9`, the unscaled tests reject
//! the constraint rows' pivots and delay them up the tree.

/// Passes of the iteration (each one brings the row maxima within a square root of 1).
pub const PASSES: usize = 4;

/// The scale `s` of each variable for the entries `(i, j, v)` (0-based, in range, either
/// triangle, duplicates allowed: their moduli are compared, not summed): `s_i s_j |v|` is at
/// most about 1 for each entry and the row maxima are near 1. A variable without a nonzero
/// entry gets 1.
pub fn equilibrate(
    n: usize,
    entries: impl Iterator<Item = (usize, usize, f64)> + Clone,
) -> Vec<f64> {
    let mut s = vec![1.0; n];
    let mut row_max = vec![0.0_f64; n];
    for _ in 0..PASSES {
        row_max.fill(0.0);
        for (i, j, v) in entries.clone() {
            let m = (s[i] * s[j] * v).abs();
            row_max[i] = row_max[i].max(m);
            row_max[j] = row_max[j].max(m);
        }
        for (si, &m) in s.iter_mut().zip(&row_max) {
            if m > 0.0 && m.is_finite() {
                *si /= m.sqrt();
            }
        }
    }
    s
}

/// [`equilibrate`] of the entries `(row[k], col[k], value[k])` (0-based, in range) into `s`,
/// with `row_max` as scratch (both keep their space): the same scale, bit for bit, from
/// plain arrays, so that a caller that factorizes many matrices of one pattern (Ipopt's
/// `ma27bd_` once per iteration) converts the pattern to variables once.
pub fn equilibrate_into(
    n: usize,
    row: &[u32],
    col: &[u32],
    value: &[f64],
    s: &mut Vec<f64>,
    row_max: &mut Vec<f64>,
) {
    s.clear();
    s.resize(n, 1.0);
    row_max.clear();
    row_max.resize(n, 0.0);
    for _ in 0..PASSES {
        row_max.fill(0.0);
        for ((&i, &j), &v) in row.iter().zip(col).zip(value) {
            let (i, j) = (i as usize, j as usize);
            let m = (s[i] * s[j] * v).abs();
            // `f64::max` without its NaN handling: a NaN `m` fails the test and is skipped, as
            // `max` skips it, and the maxima start at +0, so the result is the same.
            if m > row_max[i] {
                row_max[i] = m;
            }
            if m > row_max[j] {
                row_max[j] = m;
            }
        }
        for (si, &m) in s.iter_mut().zip(row_max.iter()) {
            if m > 0.0 && m.is_finite() {
                *si /= m.sqrt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn badly_scaled_kkt_block_is_equilibrated() {
        // [1e10 1; 1 -1e-9]: rows of very different scales.
        let e = [(0, 0, 1e10), (1, 0, 1.0), (1, 1, -1e-9)];
        let s = equilibrate(2, e.iter().copied());
        for &(i, j, v) in &e {
            let m = (s[i] * s[j] * v).abs();
            assert!(m <= 1.0 + 1e-9, "entry ({i}, {j}) scaled to {m}");
        }
        // Both rows' largest entries near 1.
        assert!((s[0] * s[0] * 1e10 - 1.0).abs() < 1e-3);
        assert!(s[1] * s[0] > 0.1);
    }

    #[test]
    fn arrays_give_the_iterators_scale_bit_for_bit() {
        let e = [
            (0, 0, 1e10),
            (1, 0, 1.0),
            (1, 1, -1e-9),
            (2, 1, 3.5),
            (2, 1, -7.25),
            (3, 0, 1e-3),
        ];
        let want = equilibrate(5, e.iter().copied());
        let row: Vec<u32> = e.iter().map(|t| t.0 as u32).collect();
        let col: Vec<u32> = e.iter().map(|t| t.1 as u32).collect();
        let value: Vec<f64> = e.iter().map(|t| t.2).collect();
        let (mut s, mut scratch) = (vec![9.0; 2], Vec::new());
        equilibrate_into(5, &row, &col, &value, &mut s, &mut scratch);
        assert_eq!(
            s.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            want.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn empty_rows_keep_scale_one() {
        let s = equilibrate(3, [(0, 0, 4.0)].into_iter());
        assert_eq!(s, vec![0.5, 1.0, 1.0]);
    }
}
