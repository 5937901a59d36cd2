//! Every example solves with every algorithm, deterministically per seed.

use streams::{
    solve_adaptive, solve_focused, solve_incremental, Options, Outcome, Plan, Report, SolveError,
    StreamMap, StreamProblem,
};

type Solver = fn(&mut StreamProblem, &StreamMap, &Options) -> Result<Report, SolveError>;
const SOLVERS: [Solver; 3] = [solve_incremental, solve_focused, solve_adaptive];

fn solve(name: &str, seed: u64, solver: Solver) -> (Plan, String) {
    solve_with(name, seed, solver, &Options::default())
}

fn solve_with(name: &str, seed: u64, solver: Solver, options: &Options) -> (Plan, String) {
    let mut ex = (stream_examples::find(name).unwrap().build)(seed);
    let r = solver(&mut ex.problem, &ex.map, options).unwrap();
    assert!(r.stats.errors.is_empty(), "{name}: {:?}", r.stats.errors);
    match r.outcome {
        Outcome::Solved(plan) => {
            let text = plan.display(&ex.problem.objects);
            (plan, text)
        }
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn every_example_solves_with_every_algorithm_and_the_same_seed_gives_the_same_plan() {
    for e in stream_examples::EXAMPLES.iter().filter(|e| e.solvable) {
        for (k, solver) in SOLVERS.into_iter().enumerate() {
            let (_, a) = solve(e.name, 7, solver);
            let (_, b) = solve(e.name, 7, solver);
            assert_eq!(a, b, "{} (algorithm {k})", e.name);
        }
    }
}

#[test]
fn blocks_builds_the_tower() {
    let (plan, text) = solve("blocks", 0, solve_adaptive);
    assert_eq!(plan.steps.len(), 8, "{text}");
    assert!(
        text.ends_with("(stack a b) ; cost 1\n; total cost = 8\n"),
        "{text}"
    );
}

#[test]
fn search_detects_where_move_plus_detect_cost_is_lowest() {
    // Kitchen: p = 0.6 but 8 m away; living room: p = 0.3 at 6 m; bathroom: p = 0.1.
    // Adaptive returns the first plan it binds unless asked for a cheaper one: with
    // a success cost of 0 it returns the best once the search finds nothing cheaper.
    let anytime = Options {
        success_cost: 0.0,
        ..Options::default()
    };
    for solver in SOLVERS {
        let (plan, text) = solve_with("search", 0, solver, &anytime);
        assert_eq!(plan.steps.len(), 2, "{text}");
        assert!(text.contains("(detect apple living_room"), "{text}");
        // Fractional costs are kept to 1/1000, as PDDLStream scales them for Fast Downward.
        assert!((plan.steps[1].cost - 1.0 / 0.3).abs() < 1e-3, "{text}");
    }
}

#[test]
fn an_abstrips_layer_chooses_the_detect_by_its_cost_alone() {
    // Dropping `at` at the first level: the kitchen's detect (p = 0.6) is cheapest
    // there; the refinement adds the move to it, 8 m away.
    let layered = Options {
        hierarchy: vec![planner::Layer::positive(&["at"])],
        ..Options::default()
    };
    for solver in SOLVERS {
        let (plan, text) = solve_with("search", 0, solver, &layered);
        assert_eq!(plan.steps.len(), 2, "{text}");
        assert_eq!(plan.steps[0].action, "move", "{text}");
        assert!(text.contains("(detect apple kitchen"), "{text}");
    }
}

#[test]
fn continuous_tamp_moves_the_blocking_block_before_placing_a_in_red() {
    // Regression (from the 1-D version): the focused algorithm once ignored the
    // collision tests hidden under the derived `UnsafePose` and placed a onto b; plans
    // are also replayed on the certified facts before they are reported.
    for seed in 0..3 {
        for solver in SOLVERS {
            let (plan, text) = solve("continuous-tamp", seed, solver);
            let pick_b = text.find("(pick b pb ").expect("b is moved off its start");
            let last = text.rfind("(place a ").expect("a is placed");
            assert!(pick_b < last, "b is in the way and moves first: {text}");
            assert_eq!(plan.steps.last().unwrap().action, "place", "{text}");
            // Every motion is one the streams certified, with its real duration.
            for s in plan.steps.iter().filter(|s| s.action.starts_with("move")) {
                assert!(s.cost > 0.5, "{text}");
            }
        }
    }
}

#[test]
fn discrete_tamp_clears_the_goal_cell_first_for_every_seed() {
    for seed in 0..5 {
        for (k, solver) in SOLVERS.into_iter().enumerate() {
            let (plan, text) = solve("discrete-tamp", seed, solver);
            // b is picked off the goal cell before a's last placement there (the plan
            // may park a on the way: one arm, places cost 1, driving 1 + cells).
            let pick_b = text.find("(pick b ").expect("b is moved");
            let last = text.rfind("(place a ").expect("a is placed");
            assert!(pick_b < last, "{text}");
            assert_eq!(plan.steps.last().unwrap().action, "place", "{text}");
            // Incremental and focused return optimal plans; adaptive the first plan
            // it binds (as PDDLStream's with the default success cost).
            assert!(
                k == 2 || plan.cost <= 16.0,
                "no worse than the plan that never parks a: {text}"
            );
        }
    }
}
