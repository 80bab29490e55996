//! A dense front and the pivot choices made in it: the threshold test of the fully summed rows
//! and, at a root, Bunch & Kaufman's rule.

use super::NONE;

/// `α = (1 + √17) / 8` of Bunch & Kaufman's rule (the roots' fallback).
const ALPHA: f64 = 0.640_388_203_202_208_4;

/// A dense front of `f` rows, lower triangle of a column-major square.
pub(super) struct Front<'a> {
    pub(super) f: usize,
    pub(super) a: &'a mut [f64],
}

impl Front<'_> {
    #[inline]
    pub(super) fn get(&self, i: usize, j: usize) -> f64 {
        if i >= j {
            self.a[i + j * self.f]
        } else {
            self.a[j + i * self.f]
        }
    }

    /// Largest modulus in column `k` over the active rows `e..f`, skipping `k` and `skip`.
    pub(super) fn col_max(&self, e: usize, k: usize, skip: usize) -> f64 {
        let f = self.f;
        let mut m: f64 = 0.0;
        // Row k of the columns e..k (those rows i < k of column k), then column k below k:
        // contiguous, without the test of `get`.
        // `if v > m` is `f64::max` here (m starts at +0 and a NaN entry is skipped by both).
        let up = |m: f64, v: &f64| if v.abs() > m { v.abs() } else { m };
        for i in e..k.min(f) {
            if i != skip {
                m = up(m, &self.a[k + i * f]);
            }
        }
        if k < f {
            let below = &self.a[k + 1 + k * f..(k + 1) * f];
            if skip > k && skip < f {
                let (head, tail) = below.split_at(skip - k - 1);
                m = head.iter().fold(m, up);
                m = tail[1..].iter().fold(m, up);
            } else {
                m = below.iter().fold(m, up);
            }
        }
        m
    }

    /// Swaps rows and columns `p < q` (the rows of the columns of L already computed too).
    pub(super) fn swap(&mut self, p: usize, q: usize) {
        let f = self.f;
        for c in 0..p {
            self.a.swap(p + c * f, q + c * f);
        }
        self.a.swap(p + p * f, q + q * f);
        for i in p + 1..q {
            self.a.swap(i + p * f, q + i * f);
        }
        for i in q + 1..f {
            self.a.swap(i + p * f, i + q * f);
        }
    }

    /// Eliminates the 1 × 1 pivot at `e`.
    pub(super) fn eliminate_1x1(&mut self, e: usize) {
        let f = self.f;
        let d = self.a[e + e * f];
        let (head, tail) = self.a.split_at_mut((e + 1) * f);
        let ce = &mut head[e * f..];
        for j in e + 1..f {
            let lj = ce[j] / d;
            if lj != 0.0 {
                let cj = &mut tail[(j - e - 1) * f + j..(j - e) * f];
                for (x, &l) in cj.iter_mut().zip(&ce[j..f]) {
                    *x -= l * lj;
                }
            }
        }
        for v in &mut ce[e + 1..f] {
            *v /= d;
        }
    }

    /// Eliminates the 2 × 2 pivot at `e, e + 1`.
    pub(super) fn eliminate_2x2(&mut self, e: usize) {
        let f = self.f;
        let (d11, d21, d22) = (
            self.a[e + e * f],
            self.a[e + 1 + e * f],
            self.a[e + 1 + (e + 1) * f],
        );
        let det = d11 * d22 - d21 * d21;
        let (head, tail) = self.a.split_at_mut((e + 2) * f);
        let (c1, c2) = head[e * f..].split_at_mut(f);
        for j in e + 2..f {
            let l1 = (c1[j] * d22 - c2[j] * d21) / det;
            let l2 = (c2[j] * d11 - c1[j] * d21) / det;
            if l1 != 0.0 || l2 != 0.0 {
                let cj = &mut tail[(j - e - 2) * f + j..(j - e - 1) * f];
                for ((x, &a), &b) in cj.iter_mut().zip(&c1[j..f]).zip(&c2[j..f]) {
                    *x -= a * l1 + b * l2;
                }
            }
        }
        for i in e + 2..f {
            let (x1, x2) = (c1[i], c2[i]);
            c1[i] = (x1 * d22 - x2 * d21) / det;
            c2[i] = (x2 * d11 - x1 * d21) / det;
        }
    }
}

/// A pivot choice.
pub(super) enum Pivot {
    Zero(usize),
    One(usize),
    Two(usize, usize),
}

/// Tests the fully summed row `e` as the next pivot: `None` when no pivot at `e` passes the
/// threshold `u` (a 1 × 1 on `e`, or a 2 × 2 with the fully summed row of `e..nfs` largest in
/// column `e`).
pub(super) fn try_pivot(fr: &Front, e: usize, nfs: usize, u: f64, zero_tol: f64) -> Option<Pivot> {
    let akk = fr.get(e, e).abs();
    let gk = fr.col_max(e, e, e);
    if akk.max(gk) <= zero_tol {
        // The column is null in the front and stays null: no later front holds its row.
        return Some(Pivot::Zero(e));
    }
    if akk >= u * gk {
        return Some(Pivot::One(e));
    }
    let (mut r, mut ark) = (NONE, 0.0_f64);
    for i in e + 1..nfs {
        if fr.get(i, e).abs() > ark {
            ark = fr.get(i, e).abs();
            r = i;
        }
    }
    if r == NONE {
        return None;
    }
    let (gk2, gr2) = (fr.col_max(e, e, r), fr.col_max(e, r, e));
    let (a11, a21, a22) = (fr.get(e, e), fr.get(r, e), fr.get(r, r));
    let det = (a11 * a22 - a21 * a21).abs();
    let passes = det > 0.0
        && (a22.abs() * gk2 + a21.abs() * gr2) * u <= det
        && (a21.abs() * gk2 + a11.abs() * gr2) * u <= det;
    passes.then_some(Pivot::Two(e, r))
}

/// Bunch & Kaufman's rule on column `e` of a front whose rows `e..nfs` are all the rows left
/// (a root): it always gives a pivot.
pub(super) fn bunch_kaufman(fr: &Front, e: usize, nfs: usize, zero_tol: f64) -> Pivot {
    let akk = fr.get(e, e).abs();
    let (mut r, mut gk) = (e, 0.0_f64);
    for i in e + 1..nfs {
        if fr.get(i, e).abs() > gk {
            gk = fr.get(i, e).abs();
            r = i;
        }
    }
    if akk.max(gk) <= zero_tol {
        return Pivot::Zero(e);
    }
    if akk >= ALPHA * gk {
        return Pivot::One(e);
    }
    let gr = fr.col_max(e, r, r);
    if akk * gr >= ALPHA * gk * gk {
        Pivot::One(e)
    } else if fr.get(r, r).abs() >= ALPHA * gr {
        Pivot::One(r)
    } else {
        Pivot::Two(e, r)
    }
}
