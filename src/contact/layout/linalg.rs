//! A small dense LU with partial pivoting on caller-owned buffers, for the per-step continuity
//! solves of the reduced parameterization (sizes `2 N_c`; no allocation per call).

/// Factors the row-major `n x n` matrix `a` in place (`piv` receives the row permutation).
/// Returns the ratio of the smallest to the largest pivot magnitude (0 when singular), a cheap
/// conditioning indicator.
pub(crate) fn lu_factor(a: &mut [f64], n: usize, piv: &mut [usize]) -> f64 {
    let mut pmin = f64::INFINITY;
    let mut pmax = 0.0f64;
    for (r, p) in piv.iter_mut().enumerate().take(n) {
        *p = r;
    }
    for col in 0..n {
        let mut best = col;
        for r in col + 1..n {
            if a[r * n + col].abs() > a[best * n + col].abs() {
                best = r;
            }
        }
        if best != col {
            for c in 0..n {
                a.swap(col * n + c, best * n + c);
            }
            piv.swap(col, best);
        }
        let d = a[col * n + col];
        pmin = pmin.min(d.abs());
        pmax = pmax.max(d.abs());
        if d == 0.0 {
            return 0.0;
        }
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            a[r * n + col] = f;
            for c in col + 1..n {
                a[r * n + c] -= f * a[col * n + c];
            }
        }
    }
    if pmax == 0.0 {
        0.0
    } else {
        pmin / pmax
    }
}

/// Solves `A X = B` in place for the `n x m` row-major right-hand side `b`, with the factors of
/// [`lu_factor`]; `tmp` is scratch of length `n`.
pub(crate) fn lu_solve(
    a: &[f64],
    n: usize,
    piv: &[usize],
    b: &mut [f64],
    m: usize,
    tmp: &mut [f64],
) {
    for c in 0..m {
        for r in 0..n {
            tmp[r] = b[piv[r] * m + c];
        }
        for r in 0..n {
            let mut v = tmp[r];
            for q in 0..r {
                v -= a[r * n + q] * tmp[q];
            }
            tmp[r] = v;
        }
        for r in (0..n).rev() {
            let mut v = tmp[r];
            for q in r + 1..n {
                v -= a[r * n + q] * tmp[q];
            }
            tmp[r] = v / a[r * n + r];
        }
        for r in 0..n {
            b[r * m + c] = tmp[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_permuted_system() {
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut a = a0;
        let mut piv = [0; 3];
        assert!(lu_factor(&mut a, 3, &mut piv) > 0.0);
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for r in 0..3 {
            b[r] = (0..3).map(|c| a0[r * 3 + c] * x[c]).sum();
        }
        let mut tmp = [0.0; 3];
        lu_solve(&a, 3, &piv, &mut b, 1, &mut tmp);
        for r in 0..3 {
            assert!((b[r] - x[r]).abs() < 1e-12);
        }
    }
}
