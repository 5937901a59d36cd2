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
