//! `cocotamp solve` as a user runs it: the discrete TAMP example from files, its
//! streams answered by the Python program in `examples/solve/`, gives the plan of the
//! built-in example; a broken stream program stops the solve with exit 2 and says why.

use std::process::{Command, Output};

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn cocotamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(args)
        .output()
        .expect("runs")
}

fn files() -> [String; 3] {
    let d = repo("crates/stream-examples/pddl/discrete-tamp");
    [
        format!("{d}/domain.pddl"),
        format!("{d}/stream.pddl"),
        repo("examples/solve/discrete-tamp/problem.pddl"),
    ]
}

/// The actions of a printed plan and its total cost line.
fn actions(stdout: &str) -> (Vec<String>, String) {
    let acts = stdout
        .lines()
        .filter(|l| l.starts_with('('))
        .map(|l| l[1..].split_whitespace().next().unwrap_or("").to_string())
        .collect();
    let total = stdout
        .lines()
        .find(|l| l.starts_with("; total cost"))
        .unwrap_or("")
        .to_string();
    (acts, total)
}

#[test]
fn a_python_stream_program_gives_the_built_in_examples_plan() {
    let [d, s, p] = files();
    let dir = tempfile::tempdir().unwrap();
    let plan_file = dir.path().join("plan.txt");
    let streams = repo("examples/solve/discrete-tamp/streams.py");
    let args = [
        "solve",
        &d,
        &s,
        &p,
        "--streams",
        &streams,
        "-o",
        plan_file.to_str().unwrap(),
    ];
    let out = cocotamp(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let built_in = cocotamp(&["example", "discrete-tamp", "--seed", "0"]);
    assert_eq!(
        actions(&stdout),
        actions(&String::from_utf8_lossy(&built_in.stdout))
    );
    assert!(stdout.contains("(pick a c21 "), "{stdout}");
    assert!(
        stdout.contains("= [\"traj\",5,0]"),
        "the values it made: {stdout}"
    );
    let written = std::fs::read_to_string(&plan_file).unwrap();
    assert!(
        written.contains("(place a c50 q5)") && written.contains("; cost = 22"),
        "{written}"
    );
    let json = cocotamp(&[&args[..6], &["--json"]].concat());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(
        (v["status"].as_str(), v["cost"].as_f64()),
        (Some("solved"), Some(22.0))
    );
}

#[test]
fn a_broken_stream_program_stops_the_solve_with_the_input_code() {
    let [d, s, p] = files();
    let dir = tempfile::tempdir().unwrap();
    let chatty = dir.path().join("chatty.py");
    std::fs::write(
        &chatty,
        "import sys\nfor line in sys.stdin:\n    print('hello', flush=True)\n",
    )
    .unwrap();
    let missing = dir.path().join("missing-program");
    let cases = [
        (chatty.to_str().unwrap().to_string(), "not JSON"),
        (missing.to_str().unwrap().to_string(), "missing-program"),
    ];
    for (program, says) in cases {
        let out = cocotamp(&["solve", &d, &s, &p, "--streams", &program]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{program}: {err}");
        assert!(
            err.contains(says) && !err.contains("panicked"),
            "{program}: {err}"
        );
    }
}
