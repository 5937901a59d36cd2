//! `cocotamp experiment`, `merge` and `report` end to end: a study killed with
//! SIGKILL resumes with only its missing episodes; shards merge into the whole study,
//! gaps and changed configurations are refused.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn cocotamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(args)
        .output()
        .expect("runs")
}

fn lines(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("episodes.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).expect("whole records only"))
        .collect()
}

fn jobs(records: &[serde_json::Value]) -> Vec<String> {
    let mut j: Vec<String> = records.iter().map(|r| r["job"].to_string()).collect();
    j.sort();
    j
}

const STUDY: [&str; 8] = [
    "experiment",
    "--layouts",
    "4/8",
    "--methods",
    "baseline,co-model",
    "--problems",
    "30",
    "--offline",
];

#[test]
fn a_killed_study_resumes_with_only_its_missing_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let out_s = out.to_str().unwrap();
    let cache = dir.path().join("cache.sqlite");
    let mut args: Vec<&str> = STUDY.to_vec();
    args[4] = "baseline";
    args.extend([
        "--jobs",
        "1",
        "--out",
        out_s,
        "--cache",
        cache.to_str().unwrap(),
    ]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(&args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while lines(&out).len() < 2 && t.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = lines(&out);
    assert!(
        (2..30).contains(&before.len()),
        "killed after {} episodes",
        before.len()
    );
    let again = cocotamp(&args);
    assert!(
        !again.status.success(),
        "a second run without --resume is refused"
    );
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    args.push("--resume");
    let resumed = cocotamp(&args);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let after = lines(&out);
    assert_eq!(after.len(), 30);
    assert_eq!(
        &after[..before.len()],
        &before[..],
        "earlier records kept as they were"
    );
    let mut unique = jobs(&after);
    unique.dedup();
    assert_eq!(unique.len(), 30, "no episode ran twice");
    let changed: Vec<&str> = args
        .iter()
        .map(|a| if *a == "30" { "31" } else { a })
        .collect();
    let refused = cocotamp(&changed);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("another study configuration"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
}

#[test]
fn shards_merge_into_the_whole_study_and_gaps_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache.sqlite");
    let mut shards = Vec::new();
    for k in 0..2 {
        let out = dir.path().join(format!("shard{k}"));
        let shard = format!("{k}/2");
        let mut args: Vec<&str> = STUDY.to_vec();
        args[6] = "3";
        args[4] = "baseline";
        args.extend([
            "--out",
            out.to_str().unwrap(),
            "--shard",
            &shard,
            "--cache",
            cache.to_str().unwrap(),
        ]);
        let r = cocotamp(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        shards.push(out);
    }
    assert_eq!(lines(&shards[0]).len() + lines(&shards[1]).len(), 3);
    let merged = dir.path().join("merged");
    let m = cocotamp(&[
        "merge",
        "-o",
        merged.to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
    ]);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    assert_eq!(jobs(&lines(&merged)).len(), 3);
    let gap = cocotamp(&[
        "merge",
        "-o",
        dir.path().join("partial").to_str().unwrap(),
        shards[0].to_str().unwrap(),
    ]);
    assert!(!gap.status.success());
    assert!(String::from_utf8_lossy(&gap.stderr).contains("missing"));
    let report = cocotamp(&["report", merged.to_str().unwrap()]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let md = String::from_utf8_lossy(&report.stdout);
    assert!(md.contains("| baseline | "), "{md}");
    assert!(merged.join("report").join("time.svg").exists());
}

#[test]
fn an_unreachable_server_stops_the_study_with_its_error_and_nothing_half_recorded() {
    // A port nothing listens on: the first episode that needs the model's advice
    // fails, the study stops and says why; baseline episodes that ran are kept, no
    // language-model episode is recorded without its advice.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = cocotamp(&[
        "experiment",
        "--layouts",
        "2/4",
        "--methods",
        "baseline,mcqa",
        "--problems",
        "2",
        "--jobs",
        "1",
        "--server",
        "http://127.0.0.1:9",
        "--timeout",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot reach the server"), "{err}");
    assert!(err.contains("asking about 2/4 seed 0"), "{err}");
    let records = lines(&out);
    assert!(
        records.iter().all(|r| r["job"]["method"] == "baseline"),
        "{records:?}"
    );
}

/// Whether the embedded Qwen model (and with `minilm` the embedding model) is
/// installed; `.ci/run` fetches them.
fn models_present(minilm: bool) -> bool {
    let ok = small_model().exists() && (!minilm || models().join("all-MiniLM-L6-v2").exists());
    if !ok {
        eprintln!("skipping: the embedded models are absent (scripts/fetch-models)");
    }
    ok
}

fn models() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

/// The small embedded model (SmolLM2-135M): what these tests check (that workers,
/// jobs and copies of a model do not change a study's episodes) does not depend on
/// the model, and it answers ten times sooner than the default Qwen, which
/// `tests/methods.rs` runs end to end.
fn small_model() -> std::path::PathBuf {
    models().join("SmolLM2-135M-Instruct.Q4_1.gguf")
}

/// Runs `experiment ARGS` into `dir/name` with a fresh answer cache of its own, so
/// that every answer is computed; its records in job order without the measured
/// times, the only fields allowed to differ between runs.
fn fresh_study(dir: &Path, name: &str, args: &[&str]) -> Vec<serde_json::Value> {
    let out = dir.join(name);
    let cache = dir.join(format!("answers-{name}.sqlite"));
    let mut all = vec!["experiment"];
    all.extend_from_slice(args);
    all.extend([
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let o = cocotamp(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut records = lines(&out);
    for r in &mut records {
        for k in ["plan_times", "planning_time"] {
            r["result"].as_object_mut().unwrap().remove(k);
        }
        for k in ["llm_time", "lgbu_time"] {
            r.as_object_mut().unwrap().remove(k);
        }
    }
    records.sort_by_key(|r| r["job"].to_string());
    records
}

#[test]
fn two_advice_workers_give_the_same_episodes_as_one() {
    // Each worker has its own copy of the embedded model and its own fresh answer
    // cache here, so both really ask; households are asked about in parallel and out
    // of order, and every episode must still be the same, bit for bit.
    if !models_present(true) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let study = |workers: &str| {
        let args = [
            "--layouts",
            "2/4",
            "--methods",
            "mcqa,baseline",
            "--problems",
            "3",
        ];
        let small = small_model();
        let more = [
            "--jobs",
            "2",
            "--llm-workers",
            workers,
            "--llm",
            small.to_str().unwrap(),
        ];
        fresh_study(
            dir.path(),
            &format!("w{workers}"),
            &[&args[..], &more].concat(),
        )
    };
    let (one, two) = (study("1"), study("2"));
    assert_eq!(one.len(), 6);
    assert_eq!(one, two);
    let mcqa = one.iter().find(|r| r["job"]["method"] == "mcqa").unwrap();
    assert!(mcqa["llm_model"].is_string(), "{mcqa}");
}

#[test]
fn lgbu_on_two_jobs_with_two_model_copies_gives_the_same_episodes_as_one_job() {
    // LGBU asks during its episodes; with two jobs the two episodes ask at once, so a
    // second copy of the model is loaded. Fresh caches: every answer is computed.
    if !models_present(false) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let study = |jobs: &str| {
        let args = ["--layouts", "2/4", "--methods", "lgbu", "--problems", "2"];
        let small = small_model();
        let more = [
            "--max-replans",
            "1",
            "--jobs",
            jobs,
            "--threads",
            "1",
            "--llm",
            small.to_str().unwrap(),
        ];
        fresh_study(
            dir.path(),
            &format!("j{jobs}"),
            &[&args[..], &more].concat(),
        )
    };
    let (one, two) = (study("1"), study("2"));
    assert_eq!(one.len(), 2);
    assert_eq!(one, two);
    // The model LGBU asked reaches the record (its seconds too, checked below).
    assert!(
        one.iter().all(|r| r["llm_model"]
            .as_str()
            .is_some_and(|m| m.starts_with("embedded:"))),
        "{one:?}"
    );
    let timed = lines(&dir.path().join("j1"));
    assert!(
        timed.iter().all(|r| r["lgbu_time"].as_f64().unwrap() > 0.0),
        "{timed:?}"
    );
    assert!(
        one.iter()
            .all(|r| r["result"]["detects"].as_u64().unwrap() >= 1),
        "{one:?}"
    );
}

#[test]
fn episode_parameters_set_for_a_study_reach_its_file_and_records_and_typos_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ca50");
    let base = [
        "experiment",
        "--layouts",
        "2/4",
        "--methods",
        "baseline",
        "--problems",
        "2",
        "--jobs",
        "1",
        "--offline",
        "--out",
        out.to_str().unwrap(),
    ];
    let run = |extra: &[&str]| cocotamp(&[&base[..], extra].concat());
    let typo = run(&["--set", "belief.detect_cost_bsae=50"]);
    assert!(!typo.status.success());
    let err = String::from_utf8_lossy(&typo.stderr);
    assert!(
        err.contains("unknown episode parameter `belief.detect_cost_bsae`")
            && err.contains("detect_cost_base"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written for a refused study");
    let reserved = run(&["--set", "seed=3"]);
    assert!(String::from_utf8_lossy(&reserved.stderr).contains("set by the study"));

    let ok = run(&["--set", "belief.detect_cost_base=50", "--name", "c_a 50"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let study = std::fs::read_to_string(out.join("study.toml")).unwrap();
    assert!(study.contains("name = \"c_a 50\""), "{study}");
    assert!(
        study.contains("[episode.belief]\ndetect_cost_base = 50"),
        "{study}"
    );
    let records = lines(&out);
    assert_eq!(records.len(), 2);
    for r in &records {
        assert_eq!(r["episode"]["belief"]["detect_cost_base"], 50.0);
    }
    // The same folder with another value is another study.
    let other = run(&[
        "--set",
        "belief.detect_cost_base=5",
        "--name",
        "c_a 50",
        "--resume",
    ]);
    assert!(!other.status.success());
    // The study file the folder keeps runs the same study elsewhere.
    let again = dir.path().join("again");
    let file = out.join("study.toml");
    let from_file = cocotamp(&[
        "experiment",
        "--study",
        file.to_str().unwrap(),
        "--jobs",
        "1",
        "--offline",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(from_file.status.success());
    let strip = |r: &serde_json::Value| {
        (
            r["job"].clone(),
            r["episode"].clone(),
            r["result"]["replans"].clone(),
        )
    };
    let mut a: Vec<_> = records.iter().map(strip).collect();
    let mut b: Vec<_> = lines(&again).iter().map(strip).collect();
    a.sort_by_key(|x| x.0.to_string());
    b.sort_by_key(|x| x.0.to_string());
    assert_eq!(a, b);
}
