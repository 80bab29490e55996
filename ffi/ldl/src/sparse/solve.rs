//! The solve with the factors of [`super::factorize`]: front by front, forward with `D`
//! applied as each pivot is reached, then backward.

use super::HEADER;
use crate::dense::{PIVOT_1X1, PIVOT_2X2_FIRST, PIVOT_2X2_SECOND, PIVOT_ZERO};

/// Why [`solve`] refused factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Malformed;

/// Solves `M x = b` in place in `x` (variables' order) with factors from [`super::factorize`].
/// Components of zero pivots get zero.
pub fn solve(ints: &[i32], reals: &[f64], x: &mut [f64]) -> Result<(), Malformed> {
    let n = x.len();
    let fronts = usize::try_from(*ints.first().ok_or(Malformed)?).map_err(|_| Malformed)?;
    // Offsets of each front in both streams, checked once.
    let mut at = Vec::with_capacity(fronts + 1);
    let (mut pi, mut pr) = (HEADER, 0usize);
    for _ in 0..fronts {
        let (f, p) = match ints.get(pi..pi + 2) {
            Some(&[f, p]) if f >= 0 && p >= 0 && p <= f => (f as usize, p as usize),
            _ => return Err(Malformed),
        };
        at.push((pi, pr));
        let rows = ints.get(pi + 2..pi + 2 + f).ok_or(Malformed)?;
        let kinds = ints.get(pi + 2 + f..pi + 2 + f + p).ok_or(Malformed)?;
        if rows.iter().any(|&r| r < 0 || r as usize >= n) || !kinds_ok(kinds) {
            return Err(Malformed);
        }
        pi += 2 + f + p;
        pr += (0..p).map(|c| f - c).sum::<usize>();
    }
    if pr > reals.len() {
        return Err(Malformed);
    }
    // Forward: L z = b with D applied as each pivot is reached.
    for &(pi, pr) in &at {
        let (f, p) = (ints[pi] as usize, ints[pi + 1] as usize);
        let rows = &ints[pi + 2..pi + 2 + f];
        let kinds = &ints[pi + 2 + f..pi + 2 + f + p];
        let mut off = pr;
        let mut c = 0;
        while c < p {
            if kinds[c] == PIVOT_2X2_FIRST {
                let c1 = &reals[off..off + f - c];
                let c2 = &reals[off + f - c..off + 2 * (f - c) - 1];
                let (r1, r2) = (rows[c] as usize, rows[c + 1] as usize);
                let (z1, z2) = (x[r1], x[r2]);
                for i in c + 2..f {
                    x[rows[i] as usize] -= c1[i - c] * z1 + c2[i - c - 1] * z2;
                }
                let (d11, d21, d22) = (c1[0], c1[1], c2[0]);
                let det = d11 * d22 - d21 * d21;
                x[r1] = (d22 * z1 - d21 * z2) / det;
                x[r2] = (d11 * z2 - d21 * z1) / det;
                off += 2 * (f - c) - 1;
                c += 2;
            } else {
                let col = &reals[off..off + f - c];
                let r = rows[c] as usize;
                let z = x[r];
                if z != 0.0 {
                    for i in c + 1..f {
                        x[rows[i] as usize] -= col[i - c] * z;
                    }
                }
                x[r] = if kinds[c] == PIVOT_ZERO {
                    0.0
                } else {
                    z / col[0]
                };
                off += f - c;
                c += 1;
            }
        }
    }
    // Backward: Lᵀ x = w.
    for &(pi, pr) in at.iter().rev() {
        let (f, p) = (ints[pi] as usize, ints[pi + 1] as usize);
        let rows = &ints[pi + 2..pi + 2 + f];
        let kinds = &ints[pi + 2 + f..pi + 2 + f + p];
        // Column offsets within this front, walked backwards.
        let mut ends = pr + (0..p).map(|c| f - c).sum::<usize>();
        let mut c = p;
        while c > 0 {
            let width = if kinds[c - 1] == PIVOT_2X2_SECOND {
                2
            } else {
                1
            };
            let start = c - width;
            for k in (start..c).rev() {
                let len = f - k;
                let col = &reals[ends - len..ends];
                ends -= len;
                let s: f64 = (c..f).map(|i| col[i - k] * x[rows[i] as usize]).sum();
                x[rows[k] as usize] -= s;
            }
            c = start;
        }
    }
    Ok(())
}

/// Whether a sequence of pivot kinds is well formed (2 × 2 blocks complete).
fn kinds_ok(kind: &[i32]) -> bool {
    (0..kind.len()).all(|k| match kind[k] {
        PIVOT_2X2_FIRST => kind.get(k + 1) == Some(&PIVOT_2X2_SECOND),
        PIVOT_2X2_SECOND => k > 0 && kind[k - 1] == PIVOT_2X2_FIRST,
        PIVOT_1X1 | PIVOT_ZERO => true,
        _ => false,
    })
}
