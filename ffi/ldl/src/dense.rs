//! Bunch–Kaufman LDLᵀ of a symmetric matrix held as its packed lower triangle.
//!
//! The matrix `M` (n × n, symmetric, possibly indefinite or singular) is factorized as
//! `P M Pᵀ = L D Lᵀ` where `P` is a permutation, `L` is unit lower triangular and `D` is block
//! diagonal with 1 × 1 and 2 × 2 blocks (Bunch & Kaufman 1977, "Some stable methods for
//! calculating inertia and solving symmetric linear systems", the partial-pivoting rule with
//! `α = (1 + √17) / 8`, which bounds the element growth per step).
//!
//! Storage (in place, packed lower triangle, column-major): on return, the strict lower part of
//! column `k` holds column `k` of `L`, the diagonal holds `D`'s diagonal, and for a 2 × 2 block
//! on positions `k, k+1` the entry `(k+1, k)` holds `D`'s off-diagonal (`L(k+1, k)` is zero
//! there). Every interchange is applied to the whole rows of `L` already computed, so a single
//! permutation describes the factorization.
//!
//! The updates skip zero multipliers, so that a matrix put in a fill-reducing order first (see
//! [`crate::ma27`]) costs about what its fill costs, not n³/3.

/// `α = (1 + √17) / 8` of Bunch & Kaufman's rule.
const ALPHA: f64 = 0.640_388_203_202_208_4;

/// Offset of entry `(i, j)`, `i >= j`, in an n × n packed lower triangle (column-major).
#[inline]
pub fn at(n: usize, i: usize, j: usize) -> usize {
    debug_assert!(i >= j && i < n);
    j * (2 * n - j + 1) / 2 + (i - j)
}

/// Offset of entry `(0, j)` were column `j` stored in full: entry `(i, j)`, `i >= j`, is at
/// `col(n, j) + i`.
#[inline]
fn col(n: usize, j: usize) -> usize {
    j * (2 * n - j + 1) / 2 - j
}

/// Number of reals in an n × n packed lower triangle.
pub fn packed_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Kind of the pivot at a position of the factorization.
pub const PIVOT_1X1: i32 = 1;
/// First position of a 2 × 2 block.
pub const PIVOT_2X2_FIRST: i32 = 2;
/// Second position of a 2 × 2 block.
pub const PIVOT_2X2_SECOND: i32 = 3;
/// A 1 × 1 pivot whose modulus was at most the zero tolerance: treated as exactly zero.
pub const PIVOT_ZERO: i32 = 0;

/// What a factorization found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inertia {
    /// Negative eigenvalues of `D` (so of the matrix, by Sylvester's law of inertia).
    pub negative: usize,
    /// Zero pivots (the matrix's rank is `n - zero`).
    pub zero: usize,
    /// Number of 2 × 2 blocks.
    pub two_by_two: usize,
}

/// `y += alpha x`.
#[inline]
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Swaps positions `p < r` of the symmetric matrix being factorized (rows of `L` included).
fn swap(a: &mut [f64], n: usize, p: usize, r: usize) {
    debug_assert!(p < r);
    for c in 0..p {
        a.swap(at(n, p, c), at(n, r, c));
    }
    a.swap(at(n, p, p), at(n, r, r));
    for i in p + 1..r {
        a.swap(at(n, i, p), at(n, r, i));
    }
    for i in r + 1..n {
        a.swap(at(n, i, p), at(n, i, r));
    }
}

/// Largest modulus in row/column `r` of the active matrix `k..n`, skipping `(r, r)`.
fn row_max(a: &[f64], n: usize, k: usize, r: usize) -> f64 {
    let mut m: f64 = 0.0;
    for j in k..r {
        m = m.max(a[at(n, r, j)].abs());
    }
    for i in r + 1..n {
        m = m.max(a[at(n, i, r)].abs());
    }
    m
}

/// Factorizes the packed lower triangle `a` (length [`packed_len`]) in place.
///
/// `perm[k]` is updated by every interchange (position `k` holds the row that was at
/// `perm[k]`); `kind[k]` receives the pivot kind of position `k`. A 1 × 1 pivot is treated as
/// zero when the largest modulus in its column of the active matrix is at most `zero_tol`
/// (MA27's `CNTL(3)`); its column of `L` is then zero and the solve gives that component zero.
/// `nz` is scratch of length `n`.
pub fn factorize(
    a: &mut [f64],
    n: usize,
    perm: &mut [usize],
    kind: &mut [i32],
    zero_tol: f64,
    nz: &mut Vec<usize>,
) -> Inertia {
    let mut inertia = Inertia {
        negative: 0,
        zero: 0,
        two_by_two: 0,
    };
    let mut k = 0;
    while k < n {
        let absakk = a[at(n, k, k)].abs();
        let (mut imax, mut colmax) = (k, 0.0_f64);
        for i in k + 1..n {
            let v = a[at(n, i, k)].abs();
            if v > colmax {
                colmax = v;
                imax = i;
            }
        }
        if absakk.max(colmax) <= zero_tol {
            // A null column: the matrix is rank deficient.
            for i in k..n {
                a[at(n, i, k)] = 0.0;
            }
            kind[k] = PIVOT_ZERO;
            inertia.zero += 1;
            k += 1;
            continue;
        }
        let two = if absakk >= ALPHA * colmax {
            false
        } else {
            let rowmax = row_max(a, n, k, imax);
            if absakk * rowmax >= ALPHA * colmax * colmax {
                false
            } else if a[at(n, imax, imax)].abs() >= ALPHA * rowmax {
                swap(a, n, k, imax);
                perm.swap(k, imax);
                false
            } else {
                if imax != k + 1 {
                    swap(a, n, k + 1, imax);
                    perm.swap(k + 1, imax);
                }
                true
            }
        };
        if !two {
            let d = a[at(n, k, k)];
            if d < 0.0 {
                inertia.negative += 1;
            }
            kind[k] = PIVOT_1X1;
            nz.clear();
            nz.extend((k + 1..n).filter(|&i| a[at(n, i, k)] != 0.0));
            // A22 -= c cᵀ / d, with c the column below the pivot; then L(:, k) = c / d.
            let ck = col(n, k);
            if nz.len() == n - k - 1 {
                // A full column: contiguous slices, which the compiler vectorizes.
                for j in k + 1..n {
                    let cj = col(n, j);
                    let (head, tail) = a.split_at_mut(cj + j);
                    let f = head[ck + j] / d;
                    axpy(&mut tail[..n - j], -f, &head[ck + j..ck + n]);
                }
            } else {
                for (jj, &j) in nz.iter().enumerate() {
                    let f = a[ck + j] / d;
                    let cj = col(n, j);
                    for &i in &nz[jj..] {
                        a[cj + i] -= a[ck + i] * f;
                    }
                }
            }
            for &i in nz.iter() {
                a[ck + i] /= d;
            }
            k += 1;
        } else {
            let d11 = a[at(n, k, k)];
            let d21 = a[at(n, k + 1, k)];
            let d22 = a[at(n, k + 1, k + 1)];
            let det = d11 * d22 - d21 * d21;
            if det < 0.0 {
                inertia.negative += 1;
            } else if d11 + d22 < 0.0 {
                inertia.negative += 2;
            }
            inertia.two_by_two += 1;
            kind[k] = PIVOT_2X2_FIRST;
            kind[k + 1] = PIVOT_2X2_SECOND;
            nz.clear();
            nz.extend((k + 2..n).filter(|&i| a[at(n, i, k)] != 0.0 || a[at(n, i, k + 1)] != 0.0));
            // [L1 L2] = [C1 C2] D⁻¹ with D⁻¹ = [d22 -d21; -d21 d11] / det;
            // A22 -= L1 C1ᵀ + L2 C2ᵀ.
            let (ck1, ck2) = (col(n, k), col(n, k + 1));
            let full = nz.len() == n - k - 2;
            for (jj, &j) in nz.iter().enumerate() {
                let c1j = a[ck1 + j];
                let c2j = a[ck2 + j];
                let l1j = (c1j * d22 - c2j * d21) / det;
                let l2j = (c2j * d11 - c1j * d21) / det;
                let cj = col(n, j);
                if full {
                    let (head, tail) = a.split_at_mut(cj + j);
                    axpy(&mut tail[..n - j], -l1j, &head[ck1 + j..ck1 + n]);
                    axpy(&mut tail[..n - j], -l2j, &head[ck2 + j..ck2 + n]);
                } else {
                    for &i in &nz[jj..] {
                        a[cj + i] -= a[ck1 + i] * l1j + a[ck2 + i] * l2j;
                    }
                }
            }
            for &i in nz.iter() {
                let c1 = a[ck1 + i];
                let c2 = a[ck2 + i];
                a[ck1 + i] = (c1 * d22 - c2 * d21) / det;
                a[ck2 + i] = (c2 * d11 - c1 * d21) / det;
            }
            k += 2;
        }
    }
    inertia
}

/// Solves `M x = b` in place in `y`, which holds `P b` on entry and `P x` on return, with the
/// factors [`factorize`] left in `a`. Components of zero pivots get zero (MA27's treatment of a
/// rank-deficient matrix: the solve is right for consistent systems).
pub fn solve(a: &[f64], n: usize, kind: &[i32], y: &mut [f64]) {
    // L z = y.
    let mut k = 0;
    while k < n {
        let width = if kind[k] == PIVOT_2X2_FIRST { 2 } else { 1 };
        for c in k..k + width {
            let yc = y[c];
            if yc != 0.0 {
                let cc = col(n, c);
                for i in k + width..n {
                    y[i] -= a[cc + i] * yc;
                }
            }
        }
        k += width;
    }
    // D w = z.
    let mut k = 0;
    while k < n {
        match kind[k] {
            PIVOT_2X2_FIRST => {
                let d11 = a[at(n, k, k)];
                let d21 = a[at(n, k + 1, k)];
                let d22 = a[at(n, k + 1, k + 1)];
                let det = d11 * d22 - d21 * d21;
                let (z1, z2) = (y[k], y[k + 1]);
                y[k] = (d22 * z1 - d21 * z2) / det;
                y[k + 1] = (d11 * z2 - d21 * z1) / det;
                k += 2;
            }
            PIVOT_ZERO => {
                y[k] = 0.0;
                k += 1;
            }
            _ => {
                y[k] /= a[at(n, k, k)];
                k += 1;
            }
        }
    }
    // Lᵀ x = w.
    let mut k = n;
    while k > 0 {
        let (start, width) = if kind[k - 1] == PIVOT_2X2_SECOND {
            (k - 2, 2)
        } else {
            (k - 1, 1)
        };
        for c in start..start + width {
            let cc = col(n, c);
            let s: f64 = (start + width..n).map(|i| a[cc + i] * y[i]).sum();
            y[c] -= s;
        }
        k = start;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packed(m: &[Vec<f64>]) -> Vec<f64> {
        let n = m.len();
        let mut a = vec![0.0; packed_len(n)];
        for j in 0..n {
            for i in j..n {
                a[at(n, i, j)] = m[i][j];
            }
        }
        a
    }

    fn run(m: &[Vec<f64>], b: &[f64]) -> (Vec<f64>, Inertia) {
        let n = m.len();
        let mut a = packed(m);
        let mut perm: Vec<usize> = (0..n).collect();
        let mut kind = vec![0; n];
        let inertia = factorize(&mut a, n, &mut perm, &mut kind, 0.0, &mut Vec::new());
        let mut y: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
        solve(&a, n, &kind, &mut y);
        let mut x = vec![0.0; n];
        for (k, &p) in perm.iter().enumerate() {
            x[p] = y[k];
        }
        (x, inertia)
    }

    #[test]
    fn zero_diagonal_needs_a_two_by_two_pivot() {
        // [0 1; 1 0] has eigenvalues ±1.
        let (x, inertia) = run(&[vec![0.0, 1.0], vec![1.0, 0.0]], &[2.0, 3.0]);
        assert_eq!(inertia.negative, 1);
        assert_eq!(inertia.two_by_two, 1);
        assert!((x[0] - 3.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn null_column_is_a_zero_pivot() {
        let (x, inertia) = run(
            &[
                vec![2.0, 0.0, 0.0],
                vec![0.0, 0.0, 0.0],
                vec![0.0, 0.0, -4.0],
            ],
            &[2.0, 0.0, 8.0],
        );
        assert_eq!(inertia.zero, 1);
        assert_eq!(inertia.negative, 1);
        assert_eq!(x, vec![1.0, 0.0, -2.0]);
    }
}
