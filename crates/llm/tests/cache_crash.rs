//! The answer cache survives a writer killed with SIGKILL mid-run: the database
//! stays sound, every stored answer is whole, and writing resumes.

use llm::cache::AnswerCache;
use std::process::Command;
use std::time::{Duration, Instant};

const CHILD: &str = "COCOTAMP_CACHE_CRASH_CHILD";

fn answer(i: usize) -> Vec<f64> {
    (0..2000).map(|k| (i * 7919 + k) as f64 / 3.0).collect()
}

/// In the child: writes answers until killed.
#[test]
fn child_writer() {
    let Ok(path) = std::env::var(CHILD) else {
        return;
    };
    let cache = AnswerCache::open(path.as_ref()).unwrap();
    for i in 0.. {
        let key = AnswerCache::key("m", "k", &i.to_string());
        cache
            .put(&key, "m", "k", &i.to_string(), &answer(i))
            .unwrap();
    }
}

#[test]
fn survives_kill_9_mid_write() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cache.sqlite");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_writer", "--nocapture", "--test-threads=1"])
        .env(CHILD, &path)
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let n = AnswerCache::open(&path).and_then(|c| c.len()).unwrap_or(0);
        if n >= 40 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the writer wrote nothing"
        );
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let cache = AnswerCache::open(&path).unwrap();
    assert_eq!(cache.integrity().unwrap(), "ok");
    let n = cache.len().unwrap();
    assert!(n >= 40);
    for i in 0..n {
        let key = AnswerCache::key("m", "k", &i.to_string());
        let got: Vec<f64> = cache
            .get(&key)
            .unwrap()
            .expect("answers are stored in order");
        assert_eq!(got, answer(i));
    }
    let key = AnswerCache::key("m", "k", "after");
    cache.put(&key, "m", "k", "after", &answer(0)).unwrap();
    assert_eq!(cache.len().unwrap(), n + 1);
}
