//! Integration tests of the planner on the shipped IPC benchmarks and small tasks.

use planner::{solve, Budget, Outcome, SearchConfig};
use std::path::PathBuf;
use std::time::Duration;

fn bench(rel: &str) -> (pddl::Domain, pddl::Problem) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/pddl");
    let (dom, prob) = rel.split_once('/').unwrap();
    let d = pddl::read_domain(root.join(dom).join("domain.pddl")).unwrap();
    let p = pddl::read_problem(root.join(dom).join(format!("{prob}.pddl")), &d).unwrap();
    (d, p)
}

/// `solve` with a preset.
fn with_preset(
    d: &pddl::Domain,
    p: &pddl::Problem,
    preset: &str,
    budget: &Budget,
) -> planner::PlanResult {
    solve(d, p, &SearchConfig::preset(preset).unwrap(), budget).unwrap()
}

fn solved(d: &pddl::Domain, p: &pddl::Problem, preset: &str) -> (Vec<planner::PlanStep>, f64) {
    let budget = Budget {
        time: Some(Duration::from_secs(120)),
        ..Budget::default()
    };
    let r = solve(d, p, &SearchConfig::preset(preset).unwrap(), &budget).unwrap();
    match r.outcome {
        Outcome::Solved { plan, cost } => (plan, cost),
        other => panic!("{}: {other:?}", p.name),
    }
}

#[test]
fn astar_hmax_matches_fast_downward_optimal_costs() {
    let table = include_str!("../../../benchmarks/optimal-costs.tsv");
    let mut checked = 0;
    for line in table.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let (name, cost) = line.split_once('\t').unwrap();
        let (d, p) = bench(name);
        let (plan, ours) = solved(&d, &p, "astar-hmax");
        assert_eq!(ours, cost.parse::<f64>().unwrap(), "{name}");
        assert_eq!(planner::validate(&d, &p, &plan).unwrap(), ours, "{name}");
        checked += 1;
    }
    assert_eq!(checked, 11);
}

#[test]
fn default_search_solves_small_and_medium_benchmarks_with_valid_plans() {
    for name in [
        "blocks/probBLOCKS-17-0",
        "depot/p07",
        "elevators-sat08-strips/p10",
        "gripper/prob20",
        "logistics00/probLOGISTICS-15-0",
        "miconic/s30-0",
        "miconic-fulladl/f1-0",
        "depot/p01",
        "rovers/p20",
        "satellite/p20-pfile20",
    ] {
        let (d, p) = bench(name);
        let (plan, cost) = solved(&d, &p, "default");
        assert_eq!(planner::validate(&d, &p, &plan).unwrap(), cost, "{name}");
    }
}

#[test]
fn every_preset_solves_a_small_problem() {
    let (d, p) = bench("logistics00/probLOGISTICS-4-0");
    for (name, _) in planner::PRESETS {
        let (plan, cost) = solved(&d, &p, name);
        assert_eq!(planner::validate(&d, &p, &plan).unwrap(), cost, "{name}");
    }
}

fn parse(domain: &str, problem: &str) -> (pddl::Domain, pddl::Problem) {
    let d = pddl::parse_domain(&pddl::Source::new("d.pddl", domain)).unwrap();
    let p = pddl::parse_problem(&pddl::Source::new("p.pddl", problem), &d).unwrap();
    (d, p)
}

const SWITCHES: &str = "(define (domain sw) (:requirements :adl :derived-predicates :action-costs)
  (:types switch)
  (:predicates (on ?s - switch) (broken ?s - switch) (all-on) (some-off))
  (:functions (total-cost) (price ?s - switch))
  (:derived (some-off) (exists (?s - switch) (not (on ?s))))
  (:derived (all-on) (not (some-off)))
  (:action flip :parameters (?s - switch)
    :precondition (and (not (on ?s)) (not (broken ?s)))
    :effect (and (on ?s) (increase (total-cost) (price ?s)) (increase (total-cost) 1)))
  (:action flip-all :parameters ()
    :precondition (forall (?s - switch) (not (broken ?s)))
    :effect (and (forall (?s - switch) (when (not (on ?s)) (on ?s))) (increase (total-cost) 100))))";

#[test]
fn sums_every_cost_increase_and_handles_derived_quantified_goals() {
    let (d, p) = parse(
        SWITCHES,
        "(define (problem p) (:domain sw) (:objects a b - switch)
        (:init (= (price a) 2) (= (price b) 3)) (:goal (all-on)) (:metric minimize (total-cost)))",
    );
    let (plan, cost) = solved(&d, &p, "astar-blind");
    assert_eq!(
        cost, 7.0,
        "(2+1) + (3+1), cheaper than flip-all at 100: {plan:?}"
    );
    assert_eq!(planner::validate(&d, &p, &plan).unwrap(), 7.0);
}

#[test]
fn a_cost_too_large_to_add_exactly_is_an_input_error() {
    let (d, p) = parse(
        SWITCHES,
        "(define (problem p) (:domain sw) (:objects a - switch)
        (:init (= (price a) 4611686018427387904)) (:goal (all-on)) (:metric minimize (total-cost)))",
    );
    let err = solve(
        &d,
        &p,
        &SearchConfig::preset("default").unwrap(),
        &Budget::default(),
    )
    .unwrap_err();
    assert!(matches!(err, planner::PlanError::CostTooLarge(..)), "{err}");
}

#[test]
fn conditional_universal_effect_is_used_when_cheaper() {
    let (d, p) = parse(SWITCHES, "(define (problem p) (:domain sw) (:objects a b - switch)
        (:init (= (price a) 200) (= (price b) 3)) (:goal (all-on)) (:metric minimize (total-cost)))");
    let (plan, cost) = solved(&d, &p, "astar-hmax");
    assert_eq!(plan.len(), 1);
    assert_eq!(plan[0].action, "flip-all");
    assert_eq!(cost, 100.0);
}

#[test]
fn proves_unsolvable_tasks() {
    let (d, p) = parse(
        SWITCHES,
        "(define (problem p) (:domain sw) (:objects a b - switch)
        (:init (broken a) (= (price a) 1) (= (price b) 1)) (:goal (all-on)))",
    );
    for preset in ["default", "astar-blind", "eager-ff"] {
        let r = solve(
            &d,
            &p,
            &SearchConfig::preset(preset).unwrap(),
            &Budget::default(),
        )
        .unwrap();
        assert_eq!(r.outcome, Outcome::Unsolvable, "{preset}");
    }
}

#[test]
fn reports_budget_exhaustion_as_a_status() {
    let (d, p) = bench("blocks/probBLOCKS-8-0");
    let budget = Budget {
        expansions: Some(5),
        ..Budget::default()
    };
    let r = with_preset(&d, &p, "astar-blind", &budget);
    assert_eq!(
        r.outcome,
        Outcome::BudgetExhausted(planner::Exhausted::Expansions)
    );
}

#[test]
fn validator_rejects_inapplicable_steps_and_unreached_goals() {
    let (d, p) = bench("blocks/probBLOCKS-4-0");
    let (plan, _) = solved(&d, &p, "default");
    let short = &plan[..plan.len() - 1];
    assert_eq!(
        planner::validate(&d, &p, short).unwrap_err().step,
        plan.len()
    );
    let mut swapped = plan.clone();
    swapped.swap(0, 1);
    assert!(planner::validate(&d, &p, &swapped).is_err());
    let text: String = plan.iter().map(|s| format!("{s}\n")).collect::<String>() + "; cost = 6\n";
    assert_eq!(planner::parse_plan(&text).unwrap(), plan);
}

fn initial_state(task: &planner::Task) -> Vec<u64> {
    let mut s = vec![0u64; planner::state::words_for(task.num_facts())];
    for &f in &task.init {
        planner::state::Bits::set_bit(s.as_mut_slice(), f);
    }
    planner::successor::SuccessorGenerator::new(task).complete(&mut s, &mut Vec::new());
    s
}

#[test]
fn negative_preconditions_count_in_the_relaxation() {
    use planner::heuristic::{CostType, Heuristic};
    let (d, p) = parse(
        "(define (domain neg) (:predicates (p) (q))
           (:action unset :parameters () :precondition (and) :effect (not (p)))
           (:action use :parameters () :precondition (not (p)) :effect (q)))",
        "(define (problem n) (:domain neg) (:init (p)) (:goal (q)))",
    );
    let task = std::sync::Arc::new(planner::ground_task(&d, &p).unwrap());
    let state = initial_state(&task);
    let mut ff = planner::heuristics::Relaxed::new(
        task.clone(),
        planner::heuristics::RelaxedKind::Ff,
        CostType::One,
    );
    // `use` needs (not p), which only `unset` achieves: a relaxed plan of two steps.
    assert_eq!(ff.evaluate(&state, 0, None), Some(2));
}

#[test]
fn landmarks_of_a_corridor_are_ordered_towards_the_goal() {
    use planner::heuristic::{CostType, Heuristic};
    let (d, p) = parse(
        "(define (domain walk) (:predicates (at ?x) (link ?x ?y))
           (:action go :parameters (?a ?b) :precondition (and (at ?a) (link ?a ?b))
              :effect (and (at ?b) (not (at ?a)))))",
        "(define (problem w) (:domain walk) (:objects a b c d)
           (:init (at a) (link a b) (link b c) (link c d) (link b d) (link a c)) (:goal (at d)))",
    );
    let task = std::sync::Arc::new(planner::ground_task(&d, &p).unwrap());
    let graph = planner::heuristics::LandmarkGraph::generate(&task);
    let name = |l: &planner::heuristics::Landmark| {
        l.facts
            .iter()
            .map(|&f| task.facts[f as usize].clone())
            .collect::<Vec<_>>()
            .join("|")
    };
    let names: Vec<String> = graph.landmarks.iter().map(name).collect();
    // Every path a -> d passes b or c: the goal and a disjunctive landmark before it.
    assert!(names.contains(&"(at d)".to_string()), "{names:?}");
    let disj = names
        .iter()
        .position(|n| n == "(at b)|(at c)")
        .expect("disjunctive landmark");
    let goal = names.iter().position(|n| n == "(at d)").unwrap();
    assert!(
        graph.landmarks[goal].parents.contains(&(disj as u32)),
        "{names:?}"
    );
    let mut lm = planner::heuristics::LandmarkCount::new(task.clone(), CostType::One, false);
    assert_eq!(lm.evaluate(&initial_state(&task), 0, None), Some(2));
}

#[test]
fn validator_evaluates_derived_predicates_through_negation() {
    let (d, p) = parse(
        SWITCHES,
        "(define (problem p) (:domain sw) (:objects a b - switch)
        (:init (= (price a) 2) (= (price b) 3)) (:goal (all-on)) (:metric minimize (total-cost)))",
    );
    let step = |s: &str| planner::PlanStep {
        action: "flip".into(),
        args: vec![s.into()],
    };
    let err = planner::validate(&d, &p, &[step("a")]).unwrap_err();
    assert_eq!(
        err.step, 2,
        "one switch is still off, so (all-on) does not hold: {err}"
    );
    assert_eq!(
        planner::validate(&d, &p, &[step("a"), step("b")]).unwrap(),
        7.0
    );
    let all = planner::PlanStep {
        action: "flip-all".into(),
        args: vec![],
    };
    assert_eq!(planner::validate(&d, &p, &[all]).unwrap(), 100.0);
}

#[test]
fn names_relaxed_unreachable_goals() {
    let (d, p) = parse(
        "(define (domain walk) (:predicates (at ?x) (link ?x ?y))
           (:action go :parameters (?a ?b) :precondition (and (at ?a) (link ?a ?b))
              :effect (and (at ?b) (not (at ?a)))))",
        "(define (problem w) (:domain walk) (:objects a b c)
           (:init (at a) (link a b)) (:goal (and (at b) (at c) (link b c))))",
    );
    let r = solve(
        &d,
        &p,
        &SearchConfig::preset("default").unwrap(),
        &Budget::default(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::Unsolvable);
    assert_eq!(r.unreachable_goals, vec!["(at c)", "(link b c)"]);
}

/// The problem's objects and init as interned facts, as the stream planner hands them.
fn as_facts<'a>(d: &'a pddl::Domain, p: &'a pddl::Problem) -> planner::normalize::Facts<'a> {
    let objects: Vec<&str> = d
        .constants
        .iter()
        .chain(&p.objects)
        .map(|o| o.name.as_str())
        .collect();
    let id = |t: &pddl::ast::Term| objects.iter().position(|o| *o == t.name()).unwrap() as u32;
    let mut facts = planner::normalize::Facts::default();
    for f in &p.init {
        match f {
            pddl::ast::InitFact::Atom(a) => facts
                .atoms
                .push((a.predicate.as_str(), a.args.iter().map(id).collect())),
            pddl::ast::InitFact::Function(t, v) => {
                facts
                    .values
                    .push((t.name.as_str(), t.args.iter().map(id).collect(), *v))
            }
        }
    }
    facts.objects = objects;
    facts
}

#[test]
fn interned_facts_give_the_same_task_and_plan_as_the_parsed_problem() {
    // Untyped STRIPS domains (interned facts are untyped, as PDDLStream's), with
    // unary type predicates instead.
    for name in ["gripper/prob01", "depot/p01", "blocks/probBLOCKS-8-0"] {
        let (d, p) = bench(name);
        let config = SearchConfig::preset("lama-first").unwrap();
        let parsed = solve(&d, &p, &config, &Budget::default()).unwrap();
        let facts = as_facts(&d, &p);
        let interned =
            planner::solve_facts(&d, &facts, &p.goal, &config, &Budget::default()).unwrap();
        assert_eq!(parsed.task_size, interned.task_size, "{name}");
        assert_eq!(parsed.outcome, interned.outcome, "{name}");
    }
    // An argument that names no object is an error, not a panic.
    let (d, p) = bench("gripper/prob01");
    let mut facts = as_facts(&d, &p);
    facts.atoms.push(("at-robby", vec![999]));
    let e = planner::solve_facts(
        &d,
        &facts,
        &p.goal,
        &SearchConfig::preset("default").unwrap(),
        &Budget::default(),
    );
    assert!(e.unwrap_err().to_string().contains("names no object"));
}

const ROADS: &str = "(define (domain roads) (:requirements :action-costs)
  (:predicates (at ?x) (road ?x ?y))
  (:functions (total-cost) (dist ?x ?y))
  (:action go :parameters (?x ?y)
    :precondition (and (at ?x) (road ?x ?y))
    :effect (and (not (at ?x)) (at ?y) (increase (total-cost) (dist ?x ?y)))))";

const ROADS_P: &str = "(define (problem r) (:domain roads) (:objects a b c d)
  (:init (at a) (road a b) (road b c) (road a c)
         (= (dist a b) 1) (= (dist b c) 1) (= (dist a c) 5) (= (dist c d) 7))
  (:goal (at c)) (:metric minimize (total-cost)))";

#[test]
fn cost_values_asked_on_demand_give_the_listed_values_plan() {
    let (d, p) = parse(ROADS, ROADS_P);
    let config = SearchConfig::preset("astar-hmax").unwrap();
    let listed = as_facts(&d, &p);
    let want = planner::solve_facts(&d, &listed, &p.goal, &config, &Budget::default()).unwrap();
    assert!(matches!(want.outcome, Outcome::Solved { cost, .. } if cost == 2.0));
    // The same values, none listed: the grounder asks for the costs of the three
    // `go` actions it grounds, not for (dist c d).
    let values: Vec<(String, Vec<u32>, f64)> = listed
        .values
        .iter()
        .map(|(f, args, v)| (f.to_string(), args.clone(), *v))
        .collect();
    let asked = std::cell::RefCell::new(Vec::new());
    let lookup = |f: &str, args: &[u32]| {
        asked.borrow_mut().push(args.to_vec());
        let v = values.iter().find(|(g, a, _)| g == f && a[..] == *args);
        v.map(|(_, _, v)| *v)
    };
    let lazy = planner::normalize::Facts {
        values: Vec::new(),
        lookup: Some(planner::normalize::ValueLookup(&lookup)),
        ..as_facts(&d, &p)
    };
    let got = planner::solve_facts(&d, &lazy, &p.goal, &config, &Budget::default()).unwrap();
    assert_eq!(got.outcome, want.outcome);
    assert_eq!(got.task_size, want.task_size);
    let mut asked = asked.take();
    asked.sort();
    assert_eq!(asked, [[0, 1], [0, 2], [1, 2]]);
    // A value the lookup does not know is the same error as a missing listed one.
    let none = |_: &str, _: &[u32]| None;
    let missing = planner::normalize::Facts {
        values: Vec::new(),
        lookup: Some(planner::normalize::ValueLookup(&none)),
        ..as_facts(&d, &p)
    };
    let e = planner::solve_facts(&d, &missing, &p.goal, &config, &Budget::default());
    assert!(
        matches!(e, Err(planner::PlanError::MissingFunctionValue(_))),
        "{e:?}"
    );
}

#[test]
fn costs_beyond_exact_sums_are_refused_and_large_ones_sum_exactly() {
    let domain = "(define (domain c) (:requirements :action-costs)
      (:predicates (a) (b)) (:functions (total-cost) (k))
      (:action go :parameters () :precondition (a) :effect (and (b) (increase (total-cost) (k)))))";
    let d = pddl::parse_domain(&pddl::Source::new("d", domain)).unwrap();
    let config = SearchConfig::preset("default").unwrap();
    for (k, ok) in [
        ("1099511627776", true),
        ("4611686018427387904", false),
        ("1e20", false),
    ] {
        let text = format!(
            "(define (problem p) (:domain c) (:init (a) (= (k) {k}) (= (total-cost) 0)) (:goal (b)) (:metric minimize (total-cost)))"
        );
        let p = pddl::parse_problem(&pddl::Source::new("p", text), &d).unwrap();
        match solve(&d, &p, &config, &Budget::default()) {
            Ok(r) => {
                assert!(ok, "{k} was accepted");
                let Outcome::Solved { cost, .. } = r.outcome else {
                    panic!("{k}: {:?}", r.outcome)
                };
                assert_eq!(cost, k.parse::<f64>().unwrap());
            }
            Err(e) => {
                assert!(!ok, "{k}: {e}");
                assert!(
                    e.to_string().contains("largest supported action cost"),
                    "{e}"
                );
            }
        }
    }
}

#[test]
fn anytime_plans_get_cheaper_validate_and_reach_the_optimum_on_small_tasks() {
    // (problem, optimal cost from benchmarks/optimal-costs.tsv)
    for (name, optimum) in [
        ("blocks/probBLOCKS-8-0", 18.0),
        ("depot/p01", 10.0),
        ("elevators-sat08-strips/p01", 52.0),
    ] {
        let (d, p) = bench(name);
        let (_, first) = solved(&d, &p, "lama-first");
        let mut found = Vec::new();
        let budget = Budget {
            expansions: Some(300_000),
            ..Budget::default()
        };
        let r = planner::solve_anytime(&d, &p, &budget, &mut |a| {
            found.push(a.cost);
            assert_eq!(
                planner::validate(&d, &p, &a.plan).unwrap(),
                a.cost,
                "{name}"
            );
        })
        .unwrap();
        let Outcome::Solved { cost, .. } = r.outcome else {
            panic!("{name}: {:?}", r.outcome)
        };
        assert!(found.windows(2).all(|w| w[1] < w[0]), "{name}: {found:?}");
        assert_eq!(found.last(), Some(&cost));
        assert!(cost <= first && cost >= optimum, "{name}: {found:?}");
        if !name.starts_with("elevators") {
            assert_eq!(cost, optimum, "{name}: {found:?}");
        }
    }
}

/// The costs `--anytime` reports on benchmark `name` within `expansions` per search,
/// and the final one.
fn anytime_costs(name: &str, expansions: u64) -> (Vec<f64>, f64) {
    let (d, p) = bench(name);
    let mut found = Vec::new();
    let budget = Budget {
        expansions: Some(expansions),
        ..Budget::default()
    };
    let r = planner::solve_anytime(&d, &p, &budget, &mut |a| found.push(a.cost)).unwrap();
    let Outcome::Solved { cost, .. } = r.outcome else {
        panic!("{name}: {:?}", r.outcome)
    };
    (found, cost)
}

#[test]
fn anytime_goes_on_below_a_first_plan_that_action_elimination_shortened() {
    // The first search's 102 steps shorten to 50; bounded by 50, weight 5 finds no
    // plan in millions of expansions, bounded by its own 102 it goes on down to 34.
    let (found, cost) = anytime_costs("blocks/probBLOCKS-12-0", 200_000);
    assert!(found.len() >= 2 && found[0] <= 50.0, "{found:?}");
    assert!(cost <= 36.0, "{found:?}");
}

#[test]
fn anytime_moves_on_from_a_weight_that_finds_no_plan_below_the_bound() {
    // The first plan costs 92; bounded by it, weight 5 finds none in 300 k expansions
    // (nor in 1.3 M), and the run used to end there. Weight 3 finds cheaper ones.
    let (found, cost) = anytime_costs("rovers/p20", 300_000);
    assert_eq!(found.first(), Some(&92.0), "{found:?}");
    assert!(cost < 92.0, "{found:?}");
}

#[test]
fn the_time_limit_holds_over_grounding_that_would_not_end() {
    // 40^6 groundings of `big`: hours of grounding and more memory than any machine.
    let objects: Vec<String> = (0..40).map(|i| format!("o{i}")).collect();
    let init: String = objects.iter().map(|o| format!("(p {o}) ")).collect();
    let (d, p) = parse(
        "(define (domain g) (:predicates (p ?x) (q ?a ?b ?c ?d ?e ?f))
          (:action big :parameters (?a ?b ?c ?d ?e ?f)
            :precondition (and (p ?a) (p ?b) (p ?c) (p ?d) (p ?e) (p ?f))
            :effect (q ?a ?b ?c ?d ?e ?f)))",
        &format!(
            "(define (problem g1) (:domain g) (:objects {}) (:init {init})
              (:goal (q o0 o1 o2 o3 o4 o5)))",
            objects.join(" ")
        ),
    );
    let budget = Budget {
        time: Some(Duration::from_millis(300)),
        ..Budget::default()
    };
    let r = with_preset(&d, &p, "lama-first", &budget);
    assert_eq!(
        r.outcome,
        Outcome::BudgetExhausted(planner::Exhausted::Time),
        "{:?}",
        r.ground_time
    );
    assert_eq!(r.task_size, (0, 0, 0));
}

#[test]
fn the_heuristics_set_up_counts_against_the_time_limit() {
    // Visitall p50's landmark graph (5 000 landmarks) takes most of a second to build,
    // then each lmcount evaluation about a millisecond: the search must get only
    // what is left of the limit after the set-up, not the whole limit again.
    let (d, p) = bench("visitall-sat11-strips/problem50");
    let limit = Duration::from_millis(700);
    let budget = Budget {
        time: Some(limit),
        ..Budget::default()
    };
    let t0 = std::time::Instant::now();
    let r = with_preset(&d, &p, "lama-first", &budget);
    assert!(!matches!(r.outcome, Outcome::Unsolvable), "{:?}", r.outcome);
    let took = t0.elapsed();
    assert!(took < limit + Duration::from_millis(400), "{took:?}");
}

#[test]
fn a_watch_sees_the_grounded_task_and_the_search_counters() {
    let (d, p) = bench("logistics00/probLOGISTICS-4-0");
    let watch = std::sync::Arc::new(planner::Watch::default());
    assert_eq!(watch.seen(), planner::Seen::default());
    let budget = Budget {
        watch: Some(watch.clone()),
        ..Budget::default()
    };
    let r = with_preset(&d, &p, "astar-blind", &budget);
    let seen = watch.seen();
    assert_eq!(seen.grounded, Some(r.task_size));
    assert!(r.stats.expanded >= 128, "{:?}", r.stats);
    assert!(
        seen.expanded > 0 && seen.expanded <= r.stats.expanded,
        "{seen:?}"
    );
}
