//! Embedding effopt: build a contact-trajectory problem in code (no file), add a cost term of
//! your own, solve it, check it independently, and write the contract's solution JSON.
//!
//! The task: a 24-gon disk of radius 1 is lifted off a table by a finger that may pivot and
//! translate vertically (the pickup of thesis Sec. 2.5.3). The finger must touch the disk at a
//! fixed point of its rim, with its surface tangent to the rim there, and must not dip into the
//! table. We minimize vertical motion (J_y) plus a small user term that keeps the finger
//! upright.
//!
//! Run with `cargo run --release --example embed_contact [OUT.json]`.

use std::f64::consts::PI;
use std::sync::Arc;

use effopt::contact::costs::{CostContext, CostFunction, StateGradient};
use effopt::contact::{
    self, verify, Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, SolveOptions,
    SolverSpec, Step,
};
use effopt::geometry::{Polygon, Pose};
use effopt::{Point2, Vector2};

/// A user cost term: `sum_k theta_E[k]^2`, the finger's tilt.
struct Upright;

impl CostFunction for Upright {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        ctx.poses().iter().map(|p| p.theta * p.theta).sum()
    }

    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
        for (k, p) in ctx.poses().iter().enumerate() {
            grad.add_pose(k, [0.0, 0.0, 2.0 * p.theta]);
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n_t = 20;
    let disk = Arc::new(Polygon::new(
        (0..24)
            .map(|j| {
                let a = 2.0 * PI * j as f64 / 24.0;
                Point2::new(a.cos(), a.sin())
            })
            .collect(),
    )?);
    // Contact: the mid-point of the rim edge 15 (lower left), tangent along that edge.
    let (a, b) = disk.edge(15);
    let contact = Contact {
        point_o: Point2::from((a.coords + b.coords) / 2.0),
        tangent_o: (b - a).normalize(),
    };
    let steps = (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            Step {
                object: disk.clone(),
                pose: Pose::new(0.2 * t, 0.6 * t, 0.0),
                h: 1.0 / n_t as f64,
                contacts: vec![contact],
            }
        })
        .collect();
    let table = Polygon::new(vec![
        Point2::new(-4.0, -3.0),
        Point2::new(4.0, -3.0),
        Point2::new(4.0, -1.0),
        Point2::new(-4.0, -1.0),
    ])?;
    let problem = ContactProblem {
        name: Some("embedded pickup".into()),
        effector: EffectorSpec {
            dofs: DofSet {
                x: false,
                y: true,
                theta: true,
            },
            start: Pose::new(-1.6, 0.0, 0.0),
            fix_start: true,
            max_speed: Some(3.0),
            max_turn_rate: Some(4.0),
        },
        steps,
        obstacles: vec![table],
        cost: vec![CostTerm {
            weight: 1.0,
            kind: CostKind::Motion {
                direction: Vector2::new(0.0, 1.0),
            },
        }],
        solver: SolverSpec::default(),
    };

    let upright = Upright;
    let outcome = contact::solve_with_costs(
        &problem,
        &SolveOptions::default(),
        vec![(1e-3, &upright as &dyn CostFunction)],
        None,
    )?;
    let solution = &outcome.solution;
    let check = verify::verify(&problem, solution)?;
    println!(
        "status {} after {} iterations in {:.3} s ({:?}, {} variables, {} constraints)",
        solution.status,
        solution.iterations,
        solution.seconds,
        outcome.parameterization,
        outcome.variables,
        outcome.constraints
    );
    println!(
        "objective {:.6e}, max violation {:.2e}; independent check: {:?}",
        solution.objective, solution.max_violation, check
    );
    println!("effector surface (effector frame):");
    for p in &solution.surfaces[0] {
        println!("  [{:+.5}, {:+.5}]", p[0], p[1]);
    }
    if let Some(path) = std::env::args().nth(1) {
        // The same atomic writer the CLI uses for solution.json.
        effopt::io::write_json_atomic(&path, solution)?;
        println!("wrote {path}");
    }
    Ok(())
}
