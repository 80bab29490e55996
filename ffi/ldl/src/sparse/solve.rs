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
    let (mut pi, mut pr, mut widest) = (HEADER, 0usize, 0usize);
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
        pr += p * f - p * p.saturating_sub(1) / 2;
        widest = widest.max(f);
    }
    if pr > reals.len() {
        return Err(Malformed);
    }
    // Each front works on its rows gathered into `w` (contiguous, so the updates run over
    // slices) and scatters them back: the same operations on each component, in the same
    // order, as updating `x` through the row indices.
    let mut w = vec![0.0; widest];
    // Forward: L z = b with D applied as each pivot is reached.
    for &(pi, pr) in &at {
        let (f, p) = (ints[pi] as usize, ints[pi + 1] as usize);
        let rows = &ints[pi + 2..pi + 2 + f];
        let kinds = &ints[pi + 2 + f..pi + 2 + f + p];
        let w = &mut w[..f];
        for (wi, &r) in w.iter_mut().zip(rows) {
            *wi = x[r as usize];
        }
        let mut off = pr;
        let mut c = 0;
        while c < p {
            if kinds[c] == PIVOT_2X2_FIRST {
                let c1 = &reals[off..off + f - c];
                let c2 = &reals[off + f - c..off + 2 * (f - c) - 1];
                let (z1, z2) = (w[c], w[c + 1]);
                for ((wi, &l1), &l2) in w[c + 2..].iter_mut().zip(&c1[2..]).zip(&c2[1..]) {
                    *wi -= l1 * z1 + l2 * z2;
                }
                let (d11, d21, d22) = (c1[0], c1[1], c2[0]);
                let det = d11 * d22 - d21 * d21;
                w[c] = (d22 * z1 - d21 * z2) / det;
                w[c + 1] = (d11 * z2 - d21 * z1) / det;
                off += 2 * (f - c) - 1;
                c += 2;
            } else {
                let col = &reals[off..off + f - c];
                let z = w[c];
                if z != 0.0 {
                    for (wi, &l) in w[c + 1..].iter_mut().zip(&col[1..]) {
                        *wi -= l * z;
                    }
                }
                w[c] = if kinds[c] == PIVOT_ZERO {
                    0.0
                } else {
                    z / col[0]
                };
                off += f - c;
                c += 1;
            }
        }
        for (&wi, &r) in w.iter().zip(rows) {
            x[r as usize] = wi;
        }
    }
    // Backward: Lᵀ x = w.
    for &(pi, pr) in at.iter().rev() {
        let (f, p) = (ints[pi] as usize, ints[pi + 1] as usize);
        let rows = &ints[pi + 2..pi + 2 + f];
        let kinds = &ints[pi + 2 + f..pi + 2 + f + p];
        let w = &mut w[..f];
        for (wi, &r) in w.iter_mut().zip(rows) {
            *wi = x[r as usize];
        }
        // Column offsets within this front, walked backwards.
        let mut ends = pr + p * f - p * p.saturating_sub(1) / 2;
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
                let s: f64 = col[c - k..]
                    .iter()
                    .zip(&w[c..])
                    .map(|(&l, &wi)| l * wi)
                    .sum();
                w[k] -= s;
            }
            c = start;
        }
        for (&wi, &r) in w[..p].iter().zip(rows) {
            x[r as usize] = wi;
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
