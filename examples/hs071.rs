//! Solves Hock-Schittkowski problem 71 through effopt's safe Ipopt layer, with an exact Hessian
//! and with the limited-memory approximation, and prints both results.
//!
//! Run with `cargo run --release --example hs071`.

use effopt::nlp::linear_solver::Choice;
use effopt::nlp::{EvalResult, NlpProblem, Solver, SolverOptions};

/// `min x1 x4 (x1 + x2 + x3) + x3  s.t.  x1 x2 x3 x4 >= 25,  sum x_i^2 = 40,  1 <= x <= 5`.
struct Hs071 {
    exact_hessian: bool,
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
        l.copy_from_slice(&[25.0, 40.0]);
        u.copy_from_slice(&[f64::INFINITY, 40.0]);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        g.copy_from_slice(&[
            x[3] * (2.0 * x[0] + x[1] + x[2]),
            x[0] * x[3],
            x[0] * x[3] + 1.0,
            x[0] * (x[0] + x[1] + x[2]),
        ]);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        g[0] = x.iter().product();
        g[1] = x.iter().map(|v| v * v).sum();
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|r| (0..4).map(move |c| (r, c))).collect()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult<()> {
        let p: f64 = x.iter().product();
        for c in 0..4 {
            v[c] = p / x[c];
            v[4 + c] = 2.0 * x[c];
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.exact_hessian
            .then(|| (0..4).flat_map(|r| (0..=r).map(move |c| (r, c))).collect())
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) -> EvalResult<()> {
        let mut k = 0;
        for r in 0..4 {
            for c in 0..=r {
                // Objective: d2f/dx_r dx_c.
                let f = match (r, c) {
                    (0, 0) => 2.0 * x[3],
                    (1, 0) | (2, 0) => x[3],
                    (3, 0) => 2.0 * x[0] + x[1] + x[2],
                    (3, 1) | (3, 2) => x[0],
                    _ => 0.0,
                };
                // g0 = prod x: d2/dx_r dx_c = prod of the other two (r != c).
                let g0 = if r == c {
                    0.0
                } else {
                    x.iter().product::<f64>() / (x[r] * x[c])
                };
                let g1 = if r == c { 2.0 } else { 0.0 };
                v[k] = s * f + l[0] * g0 + l[1] * g1;
                k += 1;
            }
        }
        Ok(())
    }
}

fn main() {
    for (exact_hessian, choice) in [true, false]
        .into_iter()
        .flat_map(|h| [(h, Choice::Mumps), (h, Choice::Ldl)])
    {
        let mut problem = Hs071 { exact_hessian };
        let options = SolverOptions::default()
            .verbose(std::env::var_os("HS071_VERBOSE").is_some())
            .linear_solver(choice);
        match Solver::new(options).solve(&mut problem, None) {
            Ok(r) => println!(
                "HS071 ({}, {}): status {}, f* = {:.7}, x* = [{:.6}, {:.6}, {:.6}, {:.6}], {} iterations, {:.4} s",
                if exact_hessian { "exact Hessian" } else { "limited-memory" },
                r.linear_solver.name(),
                r.status,
                r.objective,
                r.x[0],
                r.x[1],
                r.x[2],
                r.x[3],
                r.iterations,
                r.seconds
            ),
            Err(e) => {
                eprintln!("HS071 failed: {e}");
                std::process::exit(1);
            }
        }
    }
}
