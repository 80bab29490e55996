//! Embedding effopt: design a parallel-jaw gripper in code (no file) with `grasp::design`,
//! watch its runs, and write the contract's `solution.json`.
//!
//! The task: a gripper for one unit square held by two contacts on each of two opposite
//! edges (thesis Chapter 3, Problem (3.4) with the compact cost `J_PC` of Sec. 3.5.1), from
//! four randomized starts run in this process.
//!
//! Run with `cargo run --release --example embed_grasp [OUT.json]`.

use effopt::geometry::{Polygon, Pose};
use effopt::grasp::design::{design, DesignObserver, DesignProgress, DesignSettings, Sequential};
use effopt::grasp::multistart::RunOutcome;
use effopt::grasp::problem::{
    DesignObject, EdgeContact, GraspObject, GraspProblem, GripperCost, Jaw,
};
use effopt::Point2;

/// Prints one line per finished run.
struct Log;

impl DesignObserver for Log {
    fn run_finished(&mut self, outcome: &RunOutcome, progress: &DesignProgress) {
        println!(
            "run {} ({}/{}): {} after {} iterations",
            outcome.run, progress.done, progress.total, outcome.status, outcome.iterations
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Counter-clockwise; edge e runs from vertex e to vertex e + 1.
    let written = vec![
        Point2::new(-0.5, -0.5),
        Point2::new(0.5, -0.5),
        Point2::new(0.5, 0.5),
        Point2::new(-0.5, 0.5),
    ];
    let contact = |edge, t, jaw| EdgeContact { edge, t, jaw };
    let square = DesignObject {
        object: GraspObject {
            polygon: Polygon::new(written.clone())?,
            vertices_as_written: written,
            // Jaw 0 on the left edge (3), jaw 1 on the right edge (1).
            contacts: vec![
                contact(3, 0.3, Jaw::Zero),
                contact(3, 0.7, Jaw::Zero),
                contact(1, 0.3, Jaw::One),
                contact(1, 0.7, Jaw::One),
            ],
        },
        pose: Pose::identity(),
        t_given: vec![true; 4],
        auto: None,
    };
    let problem = GraspProblem {
        name: Some("square gripper".into()),
        friction: 0.3,
        preload: 1.0,
        torque_robust: false,
        wrench: [0.0; 3],
        cost: GripperCost::Compact,
        cost_weight: 1.0,
        restarts: 20,
        keep: 2,
        seed: 1,
        margin: 0.0,
        objects: vec![square],
    };
    // Four of the problem's runs, in this process, one after the other.
    let settings = DesignSettings::new().runs(4);
    let result = design(&problem, &settings, &mut Sequential, Some(&mut Log))?;
    let Some(best) = result.solution.usable_best() else {
        return Err(format!("no usable design in {} runs", result.runs_done).into());
    };
    let g = &best.grasps[0];
    println!(
        "best: run {} {} cost {:.6e}, effector [{:.4}, {:.4}, {:.4}], opening {:.4}, \
         max violation {:.2e}, jaws {}",
        best.run,
        best.status,
        best.cost,
        g.effector.x,
        g.effector.y,
        g.effector.theta,
        g.opening,
        best.max_violation,
        if best.complete { "built" } else { "missing" }
    );
    if let Some(out) = std::env::args().nth(1) {
        effopt::io::write_json_atomic(&out, &result.solution)?;
        println!("wrote {out}");
    }
    Ok(())
}
