//! Every example solves with both algorithms, deterministically per seed.

use streams::{solve_focused, solve_incremental, Options, Outcome, Plan};

fn solve(name: &str, seed: u64, focused: bool) -> (Plan, String) {
    let mut ex = (stream_examples::find(name).unwrap().build)(seed);
    let r = if focused {
        solve_focused(&mut ex.problem, &ex.map, &Options::default())
    } else {
        solve_incremental(&mut ex.problem, &ex.map, &Options::default())
    }
    .unwrap();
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
fn every_example_solves_with_both_algorithms_and_the_same_seed_gives_the_same_plan() {
    for e in stream_examples::EXAMPLES {
        for focused in [false, true] {
            let (_, a) = solve(e.name, 7, focused);
            let (_, b) = solve(e.name, 7, focused);
            assert_eq!(a, b, "{} (focused: {focused})", e.name);
        }
    }
}

#[test]
fn blocks_builds_the_tower() {
    let (plan, text) = solve("blocks", 0, true);
    assert_eq!(plan.steps.len(), 8, "{text}");
    assert!(
        text.ends_with("(stack a b) ; cost 1\n; total cost = 8\n"),
        "{text}"
    );
}

#[test]
fn search_detects_where_move_plus_detect_cost_is_lowest() {
    // Kitchen: p = 0.6 but 8 m away; living room: p = 0.3 at 6 m; bathroom: p = 0.1.
    for focused in [false, true] {
        let (plan, text) = solve("search", 0, focused);
        assert_eq!(plan.steps.len(), 2, "{text}");
        assert!(text.contains("(detect apple living_room"), "{text}");
        // Fractional costs are kept to 1/1000, as PDDLStream scales them for Fast Downward.
        assert!((plan.steps[1].cost - 1.0 / 0.3).abs() < 1e-3, "{text}");
    }
}

#[test]
fn tamp_moves_the_blocking_block_first() {
    // Regression: the focused algorithm once ignored the collision tests hidden under
    // the derived `Unsafe` and placed `a` onto `b`; plans are now also replayed on the
    // certified facts before they are reported.
    for focused in [false, true] {
        let (plan, text) = solve("tamp", 0, focused);
        let picks: Vec<&str> = text.lines().filter(|l| l.starts_with("(pick")).collect();
        assert_eq!(picks.len(), 2, "{text}");
        assert!(
            picks[0].starts_with("(pick b"),
            "b is in the way and moves first: {text}"
        );
        assert!(text.contains("(place a "), "{text}");
        assert_eq!(plan.steps.len(), 8, "{text}");
    }
}

#[test]
fn discrete_tamp_clears_the_goal_cell_first_for_every_seed() {
    for seed in 0..5 {
        for focused in [false, true] {
            let (plan, text) = solve("discrete-tamp", seed, focused);
            // b is picked off the goal cell before a's last placement there (the plan
            // may park a on the way: one arm, places cost 1, driving 1 + cells).
            let pick_b = text.find("(pick b ").expect("b is moved");
            let last = text.rfind("(place a ").expect("a is placed");
            assert!(pick_b < last, "{text}");
            assert_eq!(plan.steps.last().unwrap().action, "place", "{text}");
            assert!(
                plan.cost <= 16.0,
                "no worse than the plan that never parks a: {text}"
            );
        }
    }
}
