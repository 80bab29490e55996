use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use nalgebra::Point2;

use super::*;
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::{DesignObject, EdgeContact, GraspObject, GripperCost, Jaw};

/// One unit square held by two contacts per jaw on opposite edges.
fn square_problem(restarts: usize) -> GraspProblem {
    let written = vec![
        Point2::new(-0.5, -0.5),
        Point2::new(0.5, -0.5),
        Point2::new(0.5, 0.5),
        Point2::new(-0.5, 0.5),
    ];
    let polygon = Polygon::new(written.clone()).unwrap();
    let contact = |edge, t, jaw| EdgeContact { edge, t, jaw };
    GraspProblem {
        name: Some("square".into()),
        friction: 0.3,
        preload: 1.0,
        torque_robust: false,
        wrench: [0.0; 3],
        cost: GripperCost::Compact,
        cost_weight: 1.0,
        restarts,
        keep: 2,
        seed: 1,
        margin: 0.0,
        objects: vec![DesignObject {
            object: GraspObject {
                polygon,
                vertices_as_written: written,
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
        }],
    }
}

struct Count(Vec<(usize, usize)>);

impl DesignObserver for Count {
    fn run_finished(&mut self, outcome: &RunOutcome, progress: &DesignProgress) {
        self.0.push((outcome.run, progress.done));
    }
}

#[test]
fn design_is_the_multistart_selection_and_the_observer_sees_every_run() {
    let p = square_problem(3);
    let mut seen = Count(Vec::new());
    let d = design(&p, &DesignSettings::new(), &mut Sequential, Some(&mut seen)).unwrap();
    let settings = MultistartSettings::default();
    let outcomes: Vec<RunOutcome> = (0..3).map(|r| multistart::run(&p, r, &settings)).collect();
    let mut by_hand = multistart::select(&outcomes, p.keep);
    by_hand.seconds = d.solution.seconds;
    assert_eq!(d.solution, by_hand);
    assert_eq!((d.runs_requested, d.runs_done, d.stopped()), (3, 3, None));
    assert_eq!(seen.0, vec![(0, 1), (1, 2), (2, 3)]);
    assert!(d.solution.usable_best().is_some(), "{:?}", d.failures);
}

#[test]
fn a_set_stop_flag_starts_no_run_and_says_interrupted() {
    let p = square_problem(3);
    let flag = Arc::new(AtomicBool::new(true));
    let s = DesignSettings::new().stop_flag(flag);
    let d = design(&p, &s, &mut Sequential, None).unwrap();
    assert_eq!(d.runs_done, 0);
    assert_eq!(d.stopped(), Some(Status::Interrupted));
    assert!(d.solution.solutions.is_empty());
    let s = DesignSettings::new().time_limit(Duration::ZERO);
    let d = design(&p, &s, &mut Sequential, None).unwrap();
    assert_eq!(d.stopped(), Some(Status::TimeLimit));
}

#[test]
fn overrides_and_shards_choose_the_runs() {
    let p = square_problem(20);
    let s = DesignSettings::new()
        .runs(4)
        .seed(9)
        .shard(ShardSpec { index: 1, count: 2 });
    struct Runs(Vec<usize>);
    impl Executor for Runs {
        fn execute(
            &mut self,
            problem: &GraspProblem,
            _: &MultistartSettings,
            runs: &[usize],
            control: &mut RunControl<'_>,
        ) -> Result<(), ExecutorError> {
            assert_eq!((problem.restarts, problem.seed, problem.keep), (4, 9, 2));
            self.0 = runs.to_vec();
            for &r in runs {
                control.report_failed(r, "not run in this test");
            }
            Ok(())
        }
    }
    let mut ex = Runs(Vec::new());
    let d = design(&p, &s, &mut ex, None).unwrap();
    assert_eq!(ex.0, vec![1, 3]);
    assert_eq!(d.failures.len(), 2);
    assert!(matches!(
        design(&p, &DesignSettings::new().runs(0), &mut Sequential, None),
        Err(GraspError::InvalidSettings(_))
    ));
}

#[test]
fn an_invalid_problem_is_refused_with_the_loaders_message() {
    let mut p = square_problem(2);
    p.preload = -1.0;
    let e = design(&p, &DesignSettings::new(), &mut Sequential, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid grasp design problem: preload: preload is -1; expected a preload > 0"
    );
}
