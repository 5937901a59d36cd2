//! Every subcommand answers a user's mistake with exit code 2 and a message, as the
//! README's table says.

use std::process::Command;

fn run(args: &[&str]) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(args)
        .current_dir(dir.path())
        .env("COCOTAMP_CACHE", dir.path().join("answers.sqlite"))
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn user_mistakes_exit_with_the_input_code_and_say_what_is_wrong() {
    let domain = repo("benchmarks/pddl/gripper/domain.pddl");
    let problem = repo("benchmarks/pddl/gripper/prob01.pddl");
    let records = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(records.path(), "").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["plan", &domain, &problem, "--search", "lama"],
            "unknown search",
        ),
        (vec!["plan", &domain, "nothere.pddl"], "nothere.pddl"),
        (vec!["housekeep", "toastr"], "toastr"),
        (vec!["experiment", "--layouts", "4x8", "--out", "x"], "4x8"),
        (vec!["experiment", "--preset", "papr", "--out", "x"], "papr"),
        (vec!["experiment", "--setup", "papr", "--out", "x"], "papr"),
        (vec!["report", "nothere"], "nothere"),
        (vec!["plan", "-", "-"], "only one input can be `-`"),
        (
            vec!["view", records.path().to_str().unwrap(), "-o", "v.html"],
            "record",
        ),
        (vec!["run", "--layout", "4x8"], "4x8"),
        (vec!["household", "--values", "top-0"], "top-0"),
        (vec!["example", "nothere"], "nothere"),
        (vec!["ceiling", "--layouts", "9/9"], "9/9"),
        (
            vec!["plan", &domain, &problem, "--time-limit", "nan"],
            "time limit",
        ),
        (
            vec!["example", "search", "--time-limit", "inf"],
            "time limit",
        ),
        (
            vec!["run", "--set", "plan_time_limit=-1.0"],
            "plan_time_limit",
        ),
        (
            vec!["run", "--set", "motion.resolution=0.0"],
            "motion.resolution",
        ),
        (vec!["run", "--set", "search=\"nosuch\""], "nosuch"),
        (
            vec!["experiment", "--name", "../escaped", "--layouts", "4/8"],
            "name",
        ),
    ];
    for (args, says) in cases {
        let (code, err) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn a_failed_episode_has_its_own_code() {
    // One replan allowed: the baseline cannot find the target in an 8/32 house.
    let (code, err) = run(&[
        "run",
        "--layout",
        "8/32",
        "--seed",
        "2",
        "--method",
        "baseline",
        "--setup",
        "paper",
        "--max-replans",
        "0",
    ]);
    assert_eq!(code, Some(13), "{err}");
}

#[test]
fn completions_load_into_bash() {
    let script = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["completions", "bash"])
        .output()
        .unwrap();
    assert!(script.status.success());
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("cocotamp.bash");
    std::fs::write(&file, &script.stdout).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("source {} && complete -p cocotamp", file.display()))
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("-F _cocotamp cocotamp"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(run(&["completions", "tcsh"]).0, Some(2));
}

#[test]
fn llm_where_names_the_models_folder_and_its_rule() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["llm", "where"])
        .env("COCOTAMP_MODELS", dir.path())
        .env_remove("COCOTAMP_CACHE")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        text.contains(&format!(
            "models: {} (from $COCOTAMP_MODELS)",
            dir.path().display()
        )),
        "{text}"
    );
    assert!(
        text.contains("answers.sqlite (in the models folder)"),
        "{text}"
    );
    assert!(text.contains("missing: scripts/fetch-models"), "{text}");
}

#[test]
fn quiet_keeps_results_and_errors_only() {
    let (d, p) = (
        repo("benchmarks/pddl/blocks/domain.pddl"),
        repo("benchmarks/pddl/blocks/probBLOCKS-4-0.pddl"),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["plan", &d, &p, "-q"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("(pick-up"));
    let noisy = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["plan", &d, &p])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&noisy.stderr).contains("expanded"));
    let (code, err) = run(&["-q", "plan", &d, "nothere.pddl"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("nothere.pddl"), "{err}");
}

#[test]
fn a_colocation_offset_outside_the_cosines_is_refused() {
    let (code, err) = run(&["run", "--layout", "2/4", "--colocation-offset", "2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("a number from -1 to 1"), "{err}");
}

#[test]
fn run_json_prints_the_record_on_stdout_and_the_trace_on_stderr() {
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args([
            "run", "--layout", "2/4", "--seed", "1", "--method", "baseline", "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let record: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(record["schema"], 2);
    assert_eq!(record["method"]["name"], "baseline");
    let trace = String::from_utf8_lossy(&out.stderr);
    assert!(
        trace.contains("1. move_base") && trace.contains("success:"),
        "{trace}"
    );
}

#[test]
fn verbose_adds_each_steps_detail_and_conflicts_with_quiet() {
    let args = [
        "run",
        "--layout",
        "2/4",
        "--method",
        "baseline",
        "--max-replans",
        "3",
    ];
    let (code, plain) = run(&args);
    assert!(matches!(code, Some(0 | 13)), "{plain}");
    let (_, verbose) = run(&[&args[..], &["-v"]].concat());
    for says in ["pose (", "looked at", "belief: "] {
        assert!(
            verbose.contains(says) && !plain.contains(says),
            "{says}: {verbose}"
        );
    }
    let (code, err) = run(&[&args[..], &["-v", "-q"]].concat());
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = run(&["example", "search", "--verbose"]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn the_time_limit_holds_while_parsing_and_grounding_too() {
    // Caldera p16 takes seconds to ground (more than a second even on a fast machine):
    // grounding gives up at the limit.
    let at_once = |domain: &str, problem: &str| {
        run(&[
            "plan",
            domain,
            problem,
            "--time-limit",
            "0.001",
            "--json-stats",
        ])
    };
    let dir = repo("benchmarks/pddl-wide/caldera-sat18-adl");
    let (code, err) = at_once(&format!("{dir}/domain.pddl"), &format!("{dir}/p16.pddl"));
    assert_eq!(code, Some(11), "{err}");
    assert!(err.contains("before the search could check it"), "{err}");
    assert!(!err.contains("grounded 0 facts"), "{err}");
    let stats: serde_json::Value = serde_json::from_str(err.lines().last().unwrap()).unwrap();
    assert_eq!(stats["status"], "budget");
    assert!(stats["facts"].is_null(), "{stats}");
    // A 20 MB problem takes longer to parse than the limit: nothing after the parse
    // starts (not even normalisation).
    let dir = tempfile::tempdir().unwrap();
    let n = 1_000_000;
    let objects: String = (0..n).map(|i| format!("o{i} ")).collect();
    let init: String = (0..n).map(|i| format!("(p o{i}) ")).collect();
    let (domain, problem) = (dir.path().join("d.pddl"), dir.path().join("p.pddl"));
    std::fs::write(&domain, "(define (domain d) (:predicates (p ?x) (q ?x)) (:action a :parameters (?x) :precondition (p ?x) :effect (q ?x)))").unwrap();
    std::fs::write(
        &problem,
        format!(
            "(define (problem b) (:domain d) (:objects {objects}) (:init {init}) (:goal (q o0)))"
        ),
    )
    .unwrap();
    let (code, err) = at_once(
        &domain.display().to_string(),
        &problem.display().to_string(),
    );
    assert_eq!(code, Some(11), "{err}");
    assert!(err.contains("before the search could check it"), "{err}");
}

#[test]
fn rust_log_shows_the_libraries_events_and_a_bad_filter_is_only_a_warning() {
    let domain = repo("benchmarks/pddl/gripper/domain.pddl");
    let problem = repo("benchmarks/pddl/gripper/prob01.pddl");
    let run_with = |log: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
            .args(["plan", &domain, &problem, "-q"])
            .env("RUST_LOG", log)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, err) = run_with("planner=debug");
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("planner: grounded facts=") && err.contains("status=\"solved\""),
        "{err}"
    );
    let (code, err) = run_with("planner=[");
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: RUST_LOG") && !err.contains("grounded"),
        "{err}"
    );
}

#[test]
fn an_image_name_says_its_format_and_a_closed_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let jpg = dir.path().join("house.jpg");
    let (code, err) = run(&["render", "--layout", "2/4", "-o", jpg.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(".jpg") && err.contains("PNG (.png) and SVG (.svg)"),
        "{err}"
    );
    assert!(!jpg.exists());
    // The reader of standard output is gone before the plan is written.
    let domain = repo("benchmarks/pddl/blocks/domain.pddl");
    let problem = repo("benchmarks/pddl/blocks/probBLOCKS-15-0.pddl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["plan", &domain, &problem, "-o", "-", "-q"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("error"), "{err}");
}

#[test]
fn a_dash_reads_a_file_from_standard_input() {
    use std::io::Write;
    let domain = repo("benchmarks/pddl/gripper/domain.pddl");
    let problem = std::fs::read(repo("benchmarks/pddl/gripper/prob01.pddl")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["plan", &domain, "-", "-o", "-", "-q"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(&problem).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let plan = String::from_utf8(out.stdout).unwrap();
    assert!(plan.lines().any(|l| l.starts_with("(pick")), "{plan}");
}
