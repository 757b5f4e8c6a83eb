//! How the constraint rows reach the solver (`solver.constraint_rows`): the blocks partition the
//! rows by quantity and consecutive samples, the selected Jacobian rows are those of the full
//! Jacobian bit for bit, every handling gives feasible improving plans, and values alone at
//! SLSQP's line-search points change no solve.

use crate::common::{quadrotor_problem, unicycle_problem};
use crate::planner::plan_from_random_start;
use flatsense::gramian::Method;
use flatsense::model::FlatSystem;
use flatsense::plan::{
    EvaluationRecord, Evaluator, InitialGuess, NloptSolver, Observe, ProblemNlp, Status, initial_decision,
};
use flatsense::problem::{ConstraintKind, Problem};

/// `solver.constraint_rows = "blocks"` groups the constraints by kind into runs of consecutive
/// samples: a partition, one kind per block, at most `block_samples` samples (a state-box
/// quantity: `state_block_samples`), all of a kind's samples covered.
fn check_blocks<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    case: &str,
    problem: &Problem<M, N, K, NE>,
    quantities_per_sample: usize,
    state_quantities: usize,
) {
    let kinds = problem.constraint_kinds();
    let samples = problem.horizon.samples();
    let per_sample = kinds.iter().filter(|(_, s)| *s == 0).count();
    for (size, state_size) in [(1, 1), (2, 2), (5, 5), (7, 7), (samples, samples), (samples + 3, 1), (5, 15), (3, 2)] {
        let label = format!("{case}, block sizes {size} / {state_size}");
        let blocks = problem.constraint_blocks(size, state_size);
        let mut seen = vec![0; kinds.len()];
        for block in &blocks {
            assert!(!block.is_empty(), "{label}: an empty block");
            let (kind, first) = kinds[block[0]];
            let quantity = problem.constrained_quantity(kind);
            let length = if matches!(quantity, ConstraintKind::StateLower(_)) { state_size } else { size };
            let whole_path = matches!(kind, ConstraintKind::CurveLength | ConstraintKind::ParametricSpeed(_));
            assert!(first % length == 0 || whole_path, "{label}: starts at sample {first}");
            for &i in block {
                seen[i] += 1;
                let (k, sample) = kinds[i];
                assert_eq!(problem.constrained_quantity(k), quantity, "{label}: block {block:?} mixes quantities");
                assert!(sample >= first && sample < first + length, "{label}: block {block:?} spans sample {sample}");
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "{label}: not a partition");
        let inputs = quantities_per_sample - state_quantities;
        let expected = inputs * samples.div_ceil(size)
            + state_quantities * samples.div_ceil(state_size)
            + (kinds.len() - per_sample * samples);
        assert_eq!(blocks.len(), expected, "{label}");
    }
}

/// `solver.constraint_rows = "blocks"` groups the constraints by constrained quantity into runs
/// of consecutive samples: a partition, one quantity per block, at most `block_samples` samples
/// each. Quantities per sample: the unicycle's x, y, v (with the singularity margin v >= v_min),
/// omega; the quadrotor's x, y, thrust (with the margin f >= f_min), torque.
#[test]
fn constraint_blocks_partition_the_constraints_by_quantity_and_consecutive_samples() {
    check_blocks("unicycle", &unicycle_problem(), 4, 2);
    check_blocks("quadrotor", &quadrotor_problem(), 4, 2);
    // without input bounds the margin is a quantity of its own
    let mut problem = quadrotor_problem();
    problem.input_bounds.clear();
    check_blocks("quadrotor without input bounds", &problem, 3, 2);
    // the shipped quadrotor's rows: x and y in blocks of 15, thrust and torque in blocks of 5
    let problem = quadrotor_problem();
    assert_eq!(problem.solver_blocks().len(), 2 * 201usize.div_ceil(15) + 2 * 201usize.div_ceil(5));
}

/// The selected-rows gradient evaluation (what `blocks` uses) writes exactly the rows of the full
/// Jacobian it is asked for, and `Problem::constraint_at` is each constraint bit for bit.
fn check_selected_rows<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    case: &str,
    problem: &Problem<M, N, K, NE>,
) {
    let x = initial_decision(problem, InitialGuess::Random { seed: 4, index: 2 }).expect("a random start");
    let n = x.len();
    for method in [Method::As, Method::AsFl] {
        let mut evaluator = Evaluator::new(problem, method);
        let m = evaluator.constraint_count();
        let (mut gradient, mut jacobian) = (vec![0.0; n], vec![0.0; n * m]);
        let full = evaluator.evaluate_with_gradient(&x, &mut gradient, &mut jacobian).expect("regular");
        let values = evaluator.constraints().to_vec();
        // constraint_at on the f64 trajectory against the f64 evaluation's values (the dual rows
        // are compared below)
        evaluator.evaluate(&x).expect("regular");
        let traj = evaluator.trajectory().clone();
        for (i, &(kind, sample)) in problem.constraint_kinds().iter().enumerate() {
            let value = evaluator.constraints()[i];
            assert_eq!(problem.constraint_at(&traj, kind, sample).to_bits(), value.to_bits(), "{case}: row {i}");
        }
        // every 7th row, then the largest one again (a row may be picked twice)
        let mut seen = Vec::new();
        let mut select = |v: &[f64], rows: &mut Vec<usize>| {
            seen = v.to_vec();
            rows.clear();
            rows.extend((0..m).step_by(7));
            rows.push((0..m).fold(0, |a, i| if v[i] > v[a] { i } else { a }));
        };
        let picked: Vec<usize> = (0..m).step_by(7).collect();
        let mut selected_gradient = vec![0.0; n];
        let mut selected = vec![f64::NAN; n * (picked.len() + 1)];
        let s = evaluator
            .evaluate_with_selected_rows(&x, &mut selected_gradient, &mut select, &mut selected)
            .expect("regular");
        // the objective of a partial pass is that of `evaluate` (the f64 Gramian), bit for bit;
        // a full pass's is the dual Gramian's value part, the same to rounding amplified by the
        // Gramian's conditioning (1.5e-10 relative on this quadrotor path, cond(G) ~1e7)
        let value = Evaluator::new(problem, method).evaluate(&x).expect("regular");
        let expected = if evaluator.values_match_selected_rows() { value } else { full };
        assert_eq!((s.mu_norm, s.lambda_min), (expected.mu_norm, expected.lambda_min), "{case} {method}");
        let close = (value.mu_norm - full.mu_norm).abs() <= 1e-8 * full.mu_norm;
        assert!(close, "{case} {method}: {} vs {}", value.mu_norm, full.mu_norm);
        assert_eq!(evaluator.values_match_selected_rows(), case == "quadrotor" && method == Method::AsFl);
        assert_eq!(selected_gradient, gradient, "{case} {method}");
        let differ: Vec<(usize, f64, f64)> = (0..m)
            .filter(|&i| seen[i].to_bits() != values[i].to_bits())
            .map(|i| (i, seen[i], values[i]))
            .take(8)
            .collect();
        assert!(differ.is_empty(), "{case} {method}: select sees every value, not {differ:?}");
        assert_eq!(evaluator.constraints(), &values[..], "{case} {method}: the gradient pass's values");
        let largest = (0..m).fold(0, |a, i| if values[i] > values[a] { i } else { a });
        for (k, &i) in picked.iter().chain([largest].iter()).enumerate() {
            assert_eq!(selected[k * n..(k + 1) * n], jacobian[i * n..(i + 1) * n], "{case} {method}: row {i}");
        }
        // a fresh evaluator whose first passes select rows (AS-FL: the partial pass, first with
        // dual jets throughout, then, under the uniform law, with the kept derivative parts)
        let mut fresh = Evaluator::new(problem, method);
        for round in 0..2 {
            let mut again = vec![f64::NAN; n * (picked.len() + 1)];
            let mut again_gradient = vec![0.0; n];
            let mut pick = |v: &[f64], rows: &mut Vec<usize>| {
                rows.clear();
                rows.extend((0..m).step_by(7));
                rows.push((0..m).fold(0, |a, i| if v[i] > v[a] { i } else { a }));
            };
            let s = fresh.evaluate_with_selected_rows(&x, &mut again_gradient, &mut pick, &mut again).expect("regular");
            assert_eq!((s.mu_norm, s.lambda_min), (expected.mu_norm, expected.lambda_min), "{case} {method} {round}");
            assert_eq!(again_gradient, gradient, "{case} {method} {round}");
            assert_eq!(fresh.constraints(), &values[..], "{case} {method} {round}");
            assert_eq!(again, selected, "{case} {method} {round}");
        }
    }
}

#[test]
fn selected_jacobian_rows_are_those_of_the_full_jacobian() {
    check_selected_rows("unicycle", &unicycle_problem());
    check_selected_rows("quadrotor", &quadrotor_problem());
}

/// Every way of handing the rows to the solver (`solver.constraint_rows`) gives a feasible plan
/// that improves on its start, checked against every constraint (the shipped quadrotor uses
/// `blocks`, the unicycle `screened`).
#[test]
fn every_constraint_row_handling_gives_feasible_improving_plans() {
    use flatsense::scenario::ConstraintRows;
    for rows in [ConstraintRows::Screened, ConstraintRows::All, ConstraintRows::Blocks] {
        let mut problem = quadrotor_problem();
        problem.solver.constraint_rows = rows;
        let (outcome, _) = plan_from_random_start(&format!("quadrotor {rows:?}"), &problem, Method::AsFl, 3, 1);
        assert_eq!(outcome.status, Status::Converged, "quadrotor {rows:?}");
        let mut problem = unicycle_problem();
        problem.solver.constraint_rows = rows;
        problem.solver.block_samples = 3;
        plan_from_random_start(&format!("unicycle {rows:?}"), &problem, Method::As, 3, 1);
    }
}

/// Counts the evaluations without derivatives.
#[derive(Default)]
struct ValuesAlone(usize);

impl Observe for ValuesAlone {
    fn observe(&mut self, evaluation: &EvaluationRecord<'_>) {
        self.0 += usize::from(evaluation.gradient.is_none());
    }
}

/// The quadrotor's AS-FL solves with block maxima evaluate values alone where SLSQP asks for no
/// derivatives (`Nlp::values_match_derivatives`) and end exactly where solves that compute the
/// derivatives at every point end: the same points, objectives, statuses and evaluation counts.
#[test]
fn values_alone_at_line_search_points_change_no_solve() {
    let problem = quadrotor_problem();
    let solver = NloptSolver { settings: problem.solver.clone() };
    let blocks = problem.solver_blocks();
    for index in 0..3 {
        let x0 = initial_decision(&problem, InitialGuess::Random { seed: 1, index }).expect("a random start");
        let (mut outcomes, mut plain) = (Vec::new(), Vec::new());
        for lazy in [true, false] {
            let mut evaluator = Evaluator::new(&problem, Method::AsFl);
            let mut count = ValuesAlone::default();
            let mut inner = ProblemNlp::new(&mut evaluator).values_alone(lazy).observed(&mut count);
            let mut nlp = flatsense::plan::blocks::BlockMaxima::new(&mut inner, blocks.clone());
            assert_eq!(flatsense::plan::Nlp::values_match_derivatives(&nlp), lazy);
            let mut o = flatsense::plan::NlpSolver::solve(&solver, &mut nlp, &x0);
            o.seconds = 0.0;
            outcomes.push(o);
            plain.push(count.0);
        }
        assert_eq!(outcomes[0], outcomes[1], "start {index}");
        // the lazy solve evaluated some points without derivatives, the other none
        assert!(plain[0] > 0 && plain[1] == 0, "start {index}: {plain:?}");
        assert!(
            outcomes[0].evaluations > 10 && outcomes[0].status == Status::Converged,
            "start {index}: {:?}",
            outcomes[0]
        );
    }
}
