//! `cocotamp llm` as a user runs it.

use std::process::Command;

fn cocotamp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cocotamp"))
}

#[test]
fn a_missing_model_says_how_to_fetch_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = cocotamp()
        .args([
            "llm", "mcqa", "--object", "toaster", "--room", "kitchen", "--model",
        ])
        .arg(dir.path().join("absent.gguf"))
        .arg("--cache")
        .arg(dir.path().join("c.sqlite"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("absent.gguf") && err.contains("scripts/fetch-models"),
        "{err}"
    );
}

#[test]
fn an_unreachable_server_is_an_error_not_a_prior() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = tempfile::tempdir().unwrap();
    let out = cocotamp()
        .args([
            "llm",
            "mcqa",
            "--object",
            "toaster",
            "--room",
            "kitchen",
            "--timeout",
            "2",
            "--server",
        ])
        .arg(format!("http://127.0.0.1:{port}/v1"))
        .arg("--cache")
        .arg(dir.path().join("c.sqlite"))
        .output()
        .unwrap();
    assert_ne!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot reach") && err.contains("prompt"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).is_empty());
}

#[test]
fn mcqa_prints_a_distribution_from_the_embedded_model() {
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/qwen2.5-coder-1.5b-instruct-q4_k_m.gguf");
    if !model.exists() {
        eprintln!(
            "skipping: {} absent (scripts/fetch-models)",
            model.display()
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let run = || {
        cocotamp()
            .args(["llm", "mcqa", "--object", "toaster", "--room", "kitchen"])
            .args([
                "--options",
                "bathtub,counter,bed,sofa",
                "--rotations",
                "2",
                "--cache",
            ])
            .arg(dir.path().join("c.sqlite"))
            .output()
            .unwrap()
    };
    let out = run();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let rows: Vec<(String, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split_whitespace();
            (
                f.next().unwrap().to_string(),
                f.next().unwrap().parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 4, "{text}");
    assert_eq!(rows[0].0, "counter", "{text}");
    let total: f64 = rows.iter().map(|r| r.1).sum();
    assert!((total - 1.0).abs() < 0.01, "{text}");
    // Replayed from the cache, offline, the same answer.
    let again = cocotamp()
        .args(["llm", "mcqa", "--object", "toaster", "--room", "kitchen"])
        .args([
            "--options",
            "bathtub,counter,bed,sofa",
            "--rotations",
            "2",
            "--offline",
            "--cache",
        ])
        .arg(dir.path().join("c.sqlite"))
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&again.stdout), text);
}

#[test]
fn merging_caches_adds_their_answers_and_warns_of_differences() {
    use llm::cache::AnswerCache;
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let task = |name: &str, answers: &[(&str, f64)]| {
        let c = AnswerCache::open(&path(name)).unwrap();
        for (key, p) in answers {
            c.put(key, "m", "mcqa", key, &vec![*p]).unwrap();
        }
    };
    task("0.sqlite", &[("a", 0.5), ("b", 0.25)]);
    task("1.sqlite", &[("b", 0.75), ("c", 1.0)]);
    let out = cocotamp()
        .args(["llm", "merge-caches"])
        .args([path("0.sqlite"), path("1.sqlite")])
        .arg("--cache")
        .arg(path("all.sqlite"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("0.sqlite: 2 answer(s) added, 0 known"),
        "{err}"
    );
    assert!(
        err.contains("1.sqlite: 1 answer(s) added, 1 known"),
        "{err}"
    );
    assert!(
        err.contains("warning: 1 of them answered differently"),
        "{err}"
    );
    let all = AnswerCache::open(&path("all.sqlite")).unwrap();
    assert_eq!(all.len().unwrap(), 3);
    assert_eq!(all.get::<Vec<f64>>("b").unwrap(), Some(vec![0.25]));
    let out = cocotamp()
        .args(["llm", "merge-caches"])
        .arg(path("absent.sqlite"))
        .arg("--cache")
        .arg(path("all.sqlite"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("absent.sqlite: no such cache file"), "{err}");
}
