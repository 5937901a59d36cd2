//! Every method of `cocotamp run` on a two-room house with the embedded models
//! (skipped when they are absent; `.ci/run` fetches them). The answers go to a fresh
//! cache, so the models really run.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn models_present() -> bool {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let ok = dir.join("qwen2.5-coder-1.5b-instruct-q4_k_m.gguf").exists()
        && dir.join("all-MiniLM-L6-v2").exists();
    if !ok {
        eprintln!("skipping: the embedded models are absent (scripts/fetch-models)");
    }
    ok
}

fn run(method: &str, replans: &str, dir: &Path) -> (bool, Value) {
    let record = dir.join(format!("{method}.jsonl"));
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(["run", "--layout", "2/4", "--seed", "1", "--method", method])
        // One object per surface: co-model describes every object type of the
        // household with the model (most of this test's time), half as many so.
        // Two threads, CI's cores: the same bits as one (llm's thread test).
        .args(["--objects-per-surface", "1", "--threads", "2"])
        // The co-location offset MiniLM calibrates to (RESULTS, I.3): the calibration's
        // 30 descriptions would be most of this test's model time, and its code is
        // covered with a fake model by `cocotamp`'s advice tests.
        .args(["--colocation-offset", "0.2117"])
        .args(["--max-replans", replans, "--record"])
        .arg(&record)
        .arg("--cache")
        .arg(dir.join("answers.sqlite"))
        .output()
        .unwrap();
    // 0: the episode succeeded; 13: it ran and failed (README, "Exit codes").
    let code = out.status.code();
    assert!(
        code == Some(0) || code == Some(13),
        "{method}: exit {code:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&record).unwrap();
    (code == Some(0), serde_json::from_str(text.trim()).unwrap())
}

#[test]
fn every_method_plays_a_two_room_episode() {
    if !models_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for method in [
        "baseline",
        "co-model",
        "mcqa",
        "mcqa+co-model",
        "cloze",
        "cloze+co-model",
        "oracle",
        "oracle+co-model",
    ] {
        let (ok, r) = run(method, "100", dir.path());
        assert!(ok, "{method}: {}", r["result"]["failure"]);
        assert_eq!(r["method"]["name"], method);
        let asked = r["llm_model"].as_str().is_some();
        assert_eq!(
            asked,
            method != "baseline" && method != "oracle",
            "{method}"
        );
    }
    // LGBU asks the model twice after every look (a few seconds each on the CPU), and
    // the 1.5B model's updates often keep the robot on one surface (as the paper's
    // note on LGBU's replan caps says): three replans, ending cleanly either way.
    for method in ["lgbu", "mcqa+lgbu"] {
        let (ok, r) = run(method, "3", dir.path());
        let res = &r["result"];
        assert!(
            ok || res["failure"].as_str().unwrap().contains("replan cap"),
            "{r}"
        );
        assert!(res["detects"].as_u64().unwrap() >= 1);
        assert!(r["method"]["lgbu"].as_bool().unwrap());
    }
}
