//! `cocotamp example` as a user runs it: every example solves with the default
//! (adaptive) algorithm and prints its plan with per-action costs; the unsolvable
//! variant exits 10 with diagnostics naming the blocking stream.

use std::process::{Command, Output};

fn cocotamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn every_listed_example_solves_and_prints_costs() {
    let list = cocotamp(&["example", "list"]);
    assert!(list.status.success());
    let names: Vec<String> = String::from_utf8_lossy(&list.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect();
    for name in ["blocks", "discrete-tamp", "continuous-tamp", "search"] {
        assert!(names.iter().any(|n| n == name), "{name} listed: {names:?}");
        let out = cocotamp(&["example", name, "--seed", "1"]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{name}: {stdout}");
        assert!(stdout.contains("; cost "), "{name}: {stdout}");
        assert!(stdout.contains("; total cost = "), "{name}: {stdout}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("solved in"), "{name}: {err}");
    }
}

#[test]
fn the_unsolvable_variant_is_proven_infeasible_and_explained() {
    for algorithm in ["adaptive", "focused"] {
        let out = cocotamp(&[
            "example",
            "continuous-tamp-narrow",
            "--algorithm",
            algorithm,
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(10), "{algorithm}: {err}");
        assert!(err.contains("infeasible"), "{err}");
        assert!(
            err.contains("relaxed-unreachable goals: (in a red)"),
            "{err}"
        );
        assert!(
            err.contains("stream sample-pose: 1 call(s), 1 failed"),
            "{err}"
        );
        assert!(
            err.contains("blocked by stream `sample-pose` on (a, red)"),
            "{err}"
        );
    }
}

#[test]
fn an_unknown_example_lists_the_known_ones() {
    let out = cocotamp(&["example", "nothing"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown example `nothing`"), "{err}");
    assert!(err.contains("continuous-tamp"), "{err}");
}

#[test]
fn json_gives_each_step_with_its_arguments_values() {
    let out = cocotamp(&["example", "discrete-tamp", "--seed", "3", "--json"]);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["status"], "solved");
    let steps = j["steps"].as_array().unwrap();
    let cost: f64 = steps.iter().map(|s| s["cost"].as_f64().unwrap()).sum();
    assert_eq!(Some(cost), j["cost"].as_f64());
    let last = &steps[steps.len() - 1];
    assert_eq!(last["action"], "place");
    assert_eq!(last["args"][0]["name"], "a");
    assert!(last["args"][1]["value"]
        .as_str()
        .unwrap()
        .starts_with("Pose("));
    let none = cocotamp(&["example", "continuous-tamp-narrow", "--json"]);
    assert_eq!(none.status.code(), Some(10));
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&none.stdout).unwrap()["status"],
        "infeasible"
    );
}
