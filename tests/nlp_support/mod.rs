//! HS071 for the tests of the safe Ipopt layer (tests/nlp.rs, tests/nlp_ffi.rs): exact
//! derivatives, an optional exact Hessian, injectable faults, and an accumulating mode whose
//! derivative callbacks add into the buffers they are given.
#![allow(dead_code)]

use effopt::nlp::{EvalResult, NlpProblem};

pub const HS071_OPTIMUM: f64 = 17.014_017_3;

/// Hock-Schittkowski problem 71, with an optional exact Hessian and injectable faults.
#[derive(Default)]
pub struct Hs071 {
    pub exact_hessian: bool,
    pub wrong_jacobian_entry: bool,
    pub drop_jacobian_entry: bool,
    pub panic_in_objective: bool,
    /// Every derivative callback *adds* into its buffer (`grad[i] += ...`), as an
    /// implementation that sums contributions does: exact only when the buffers start at zero.
    pub accumulate: bool,
}

impl Hs071 {
    /// The accumulating HS071 with its exact Hessian.
    pub fn accumulating() -> Self {
        Self {
            exact_hessian: true,
            accumulate: true,
            ..Self::default()
        }
    }

    fn put(&self, out: &mut [f64], values: &[f64]) {
        for (o, v) in out.iter_mut().zip(values) {
            if self.accumulate {
                *o += v;
            } else {
                *o = *v;
            }
        }
    }
}

impl NlpProblem for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.fill(1.0);
        u.fill(5.0);
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = 25.0;
        u[0] = f64::INFINITY;
        l[1] = 40.0;
        u[1] = 40.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        if self.panic_in_objective {
            panic!("deliberate panic in the objective");
        }
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        let full = [
            x[3] * (2.0 * x[0] + x[1] + x[2]),
            x[0] * x[3],
            x[0] * x[3] + 1.0,
            x[0] * (x[0] + x[1] + x[2]),
        ];
        self.put(g, &full);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        let full = [x[0] * x[1] * x[2] * x[3], x.iter().map(|v| v * v).sum()];
        self.put(g, &full);
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s: Vec<_> = (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect();
        if self.drop_jacobian_entry {
            s.pop();
        }
        s
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult<()> {
        let mut full = [
            x[1] * x[2] * x[3],
            x[0] * x[2] * x[3],
            x[0] * x[1] * x[3],
            x[0] * x[1] * x[2],
            2.0 * x[0],
            2.0 * x[1],
            2.0 * x[2],
            2.0 * x[3],
        ];
        if self.wrong_jacobian_entry {
            full[2] *= 1.01;
        }
        self.put(v, &full[..v.len()]);
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.exact_hessian
            .then(|| (0..4).flat_map(|r| (0..=r).map(move |c| (r, c))).collect())
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> EvalResult<()> {
        // Lower triangle, row by row: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
        let full = [
            s * 2.0 * x[3] + l[1] * 2.0,
            s * x[3] + l[0] * x[2] * x[3],
            l[1] * 2.0,
            s * x[3] + l[0] * x[1] * x[3],
            l[0] * x[0] * x[3],
            l[1] * 2.0,
            s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2],
            s * x[0] + l[0] * x[0] * x[2],
            s * x[0] + l[0] * x[0] * x[1],
            l[1] * 2.0,
        ];
        self.put(v, &full);
        Ok(())
    }
}

pub fn assert_hs071_optimum(objective: f64) {
    let rel = (objective - HS071_OPTIMUM).abs() / HS071_OPTIMUM;
    assert!(
        rel < 1e-6,
        "objective {objective} is {rel:e} off 17.0140173"
    );
}
