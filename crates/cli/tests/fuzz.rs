//! Fuzzing, proptest style, in CI: every reader of a file a user hands us gets
//! mutated copies of real inputs (bytes flipped, hostile tokens inserted, ranges cut
//! or repeated) and must answer each with a value or an error: a panic, a hang or an
//! abort fails the test and proptest shrinks it to a small reproducer. Targets: PDDL
//! domains and problems (strict and the PDDLStream dialect), stream files, plans and
//! their validation, household files, study records through `report`, and GGUF
//! headers through the model loader. `FUZZ_CASES` sets the cases per target (default
//! 256; CI runs the default).
//!
//! The corpus is kept: `tests/fuzz-corpus/<target>/` holds the inputs that broke a
//! reader before (issue 30's reproducers: deep nesting, invalid UTF-8, huge counts
//! and numbers, …), replayed first by every run; and a case proptest finds failing is
//! saved, with its seed, to `tests/fuzz.proptest-regressions`, replayed before new
//! cases from then on (commit the file with the fix).

use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// One edit of an input.
#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, usize),
    Delete(usize, usize),
    Repeat(usize, usize),
}

/// Tokens that have broken readers before: brackets, deep nesting, variables, huge
/// and odd numbers, NUL, non-ASCII, JSON punctuation.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "((((((((((",
    "))))))))))",
    "(and ",
    "(not ",
    "?x",
    " - ",
    "either",
    ":parameters",
    "(forall (?y) ",
    "(increase (total-cost) 4611686018427387904)",
    "\0",
    "é",
    "\u{FEFF}",
    "99999999999999999999999",
    "-1e308",
    "NaN",
    "\"",
    "{",
    "}",
    "[",
    "]",
    "null",
    ",",
    ":",
    "\n",
    ";",
    "-",
    "0",
    "1e400",
    "[1e15,1e15]",
    "{\"a\":",
    "\\u0000",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Edit::Flip(p, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(p, t)| Edit::Insert(p, t)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Edit::Repeat(p, n)),
    ]
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..8)
}

fn mutate(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let at = |p: usize| if b.is_empty() { 0 } else { p % (b.len() + 1) };
        match *e {
            Edit::Flip(p, x) if !b.is_empty() => {
                let i = p % b.len();
                b[i] = x;
            }
            Edit::Flip(..) => {}
            Edit::Insert(p, t) => {
                let i = at(p);
                b.splice(i..i, TOKENS[t].bytes());
            }
            Edit::Delete(p, n) => {
                let i = at(p);
                let j = (i + n).min(b.len());
                b.drain(i..j);
            }
            Edit::Repeat(p, n) => {
                let i = at(p);
                let j = (i + n).min(b.len());
                let part: Vec<u8> = b[i..j].to_vec();
                b.splice(j..j, part);
            }
        }
    }
    b
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn config() -> ProptestConfig {
    let cases = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(256);
    let kept = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fuzz.proptest-regressions"
    );
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(kept),
        )),
        ..ProptestConfig::default()
    }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// (domain, first problem) of every benchmark domain, read once for all cases.
fn benchmark_pairs() -> &'static [(String, String)] {
    static PAIRS: std::sync::OnceLock<Vec<(String, String)>> = std::sync::OnceLock::new();
    PAIRS.get_or_init(read_benchmark_pairs)
}

fn read_benchmark_pairs() -> Vec<(String, String)> {
    let mut pairs = Vec::new();
    let dir = repo().join("benchmarks/pddl");
    let mut domains: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    domains.sort();
    for d in domains {
        let mut problems: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.file_name().is_some_and(|n| n != "domain.pddl"))
            .collect();
        problems.sort();
        let domain = std::fs::read_to_string(d.join("domain.pddl")).unwrap();
        pairs.push((domain, std::fs::read_to_string(&problems[0]).unwrap()));
    }
    pairs
}

fn parse_pair(domain: &str, problem: &str, dialect: pddl::Dialect) {
    let d = pddl::Source::new("domain.pddl", domain);
    if let Ok(d) = pddl::parse_domain_with(&d, dialect) {
        let _ = pddl::parse_problem(&pddl::Source::new("problem.pddl", problem), &d);
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn pddl_domains_and_problems(which in any::<usize>(), in_domain in any::<bool>(),
                                 stream_dialect in any::<bool>(), e in edits()) {
        let pairs = benchmark_pairs();
        let (d, p) = &pairs[which % pairs.len()];
        let dialect = if stream_dialect { pddl::Dialect::PddlStream } else { pddl::Dialect::Strict };
        if in_domain {
            parse_pair(&text(&mutate(d.as_bytes(), &e)), p, dialect);
        } else {
            parse_pair(d, &text(&mutate(p.as_bytes(), &e)), dialect);
        }
    }

    #[test]
    fn stream_files(e in edits()) {
        let dir = repo().join("crates/stream-examples/pddl/continuous-tamp");
        let domain = std::fs::read_to_string(dir.join("domain.pddl")).unwrap();
        let stream = std::fs::read_to_string(dir.join("stream.pddl")).unwrap();
        let src = pddl::Source::new("domain.pddl", domain);
        let mut d = pddl::parse_domain_with(&src, pddl::Dialect::PddlStream).unwrap();
        let s = pddl::Source::new("stream.pddl", text(&mutate(stream.as_bytes(), &e)));
        let _ = pddl::parse_streams_lenient(&s, &mut d);
    }

    #[test]
    fn plans_and_their_validation(e in edits()) {
        let dir = repo().join("benchmarks/pddl/blocks");
        let src = pddl::Source::from_file(dir.join("domain.pddl")).unwrap();
        let d = pddl::parse_domain(&src).unwrap();
        let p = pddl::Source::from_file(dir.join("probBLOCKS-4-0.pddl")).unwrap();
        let p = pddl::parse_problem(&p, &d).unwrap();
        let plan = "(pick-up b)\n(stack b a)\n(pick-up c) (stack c b)\n; cost = 4 (unit cost)\n";
        if let Ok(steps) = planner::parse_plan(&text(&mutate(plan.as_bytes(), &e))) {
            let _ = planner::validate(&d, &p, &steps);
        }
    }

    #[test]
    fn household_files(seed in 0u64..4, e in edits()) {
        let h = world::household::Household::sample(world::household::Layout { rooms: 2, surfaces_per_room: 2 }, seed).unwrap();
        let _ = world::household_file::read(&text(&mutate(h.to_json().as_bytes(), &e)));
    }
}

/// A GGUF v3 file: a qwen2 header with a few keys, one tensor, 64 bytes of data.
fn small_gguf() -> Vec<u8> {
    let mut b = b"GGUF".to_vec();
    b.extend(3u32.to_le_bytes());
    b.extend(1u64.to_le_bytes());
    let kvs: Vec<(&str, u32, Vec<u8>)> = vec![
        (
            "general.architecture",
            8,
            [5u64.to_le_bytes().to_vec(), b"qwen2".to_vec()].concat(),
        ),
        ("qwen2.attention.head_count", 4, 2u32.to_le_bytes().to_vec()),
        ("qwen2.block_count", 4, 1u32.to_le_bytes().to_vec()),
        ("qwen2.context_length", 4, 64u32.to_le_bytes().to_vec()),
        ("qwen2.embedding_length", 4, 8u32.to_le_bytes().to_vec()),
    ];
    b.extend((kvs.len() as u64).to_le_bytes());
    let string = |b: &mut Vec<u8>, s: &str| {
        b.extend((s.len() as u64).to_le_bytes());
        b.extend(s.as_bytes());
    };
    for (k, t, v) in &kvs {
        string(&mut b, k);
        b.extend(t.to_le_bytes());
        b.extend(v);
    }
    string(&mut b, "token_embd.weight");
    b.extend(2u32.to_le_bytes());
    b.extend(8u64.to_le_bytes());
    b.extend(2u64.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(0u64.to_le_bytes());
    b.resize(b.len().div_ceil(32) * 32 + 64, 0);
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: config().cases / 2, ..config() })]

    #[test]
    fn gguf_headers_through_the_loader(e in edits()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.gguf");
        std::fs::write(&path, mutate(&small_gguf(), &e)).unwrap();
        let _ = llm::embedded::EmbeddedModel::load(&path, &llm::embedded::LoadOptions::default());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: config().cases / 8, ..config() })]

    #[test]
    fn study_records_through_report(e in edits()) {
        let dir = tempfile::tempdir().unwrap();
        let study = dir.path().join("study");
        std::fs::create_dir_all(&study).unwrap();
        std::fs::write(study.join("study.toml"), RECORD_STUDY).unwrap();
        let line = std::fs::read_to_string(record()).unwrap();
        let lines = format!("{}{}", line, text(&mutate(line.as_bytes(), &e)));
        std::fs::write(study.join("episodes.jsonl"), lines).unwrap();
        let _ = experiments::report::report(&[study], &dir.path().join("out"), None);
    }
}

const RECORD_STUDY: &str =
    "name = \"fuzz\"\nlayouts = [\"2/4\"]\nmethods = [\"baseline\"]\nproblems = 2\nseed = 0\n";

/// One real record of a study of [`RECORD_STUDY`] (written once per test run).
fn record() -> PathBuf {
    static ONCE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-record");
        let _ = std::fs::remove_dir_all(&dir);
        let study = dir.join("study.toml");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(&study, RECORD_STUDY).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_cocotamp"))
            .args([
                "experiment",
                "--study",
                study.to_str().unwrap(),
                "--problems",
                "1",
                "--out",
            ])
            .arg(dir.join("results"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir.join("results/episodes.jsonl")
    })
    .clone()
}

/// Every input of the kept corpus, by target: answered with a value or an error.
#[test]
fn the_kept_corpus_is_answered_without_a_panic() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus");
    let blocks = repo().join("benchmarks/pddl/blocks");
    let domain = std::fs::read_to_string(blocks.join("domain.pddl")).unwrap();
    let problem = std::fs::read_to_string(blocks.join("probBLOCKS-4-0.pddl")).unwrap();
    let mut seen = 0;
    for target in ["domain", "problem", "stream", "plan", "household", "gguf"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(corpus.join(target))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| target != "gguf" || p.extension().is_some_and(|e| e == "gguf"))
            .collect();
        files.sort();
        assert!(!files.is_empty(), "{target}: an empty corpus");
        for f in files {
            let bytes = std::fs::read(&f).unwrap();
            let input = text(&bytes);
            match target {
                "domain" => {
                    parse_pair(&input, &problem, pddl::Dialect::Strict);
                    parse_pair(&input, &problem, pddl::Dialect::PddlStream);
                }
                "problem" => parse_pair(&domain, &input, pddl::Dialect::Strict),
                "stream" => {
                    let src = pddl::Source::new("domain.pddl", domain.clone());
                    let mut d = pddl::parse_domain_with(&src, pddl::Dialect::PddlStream).unwrap();
                    let _ =
                        pddl::parse_streams_lenient(&pddl::Source::new("s.pddl", input), &mut d);
                }
                "plan" => {
                    let d =
                        pddl::parse_domain(&pddl::Source::new("d.pddl", domain.clone())).unwrap();
                    let p = pddl::parse_problem(&pddl::Source::new("p.pddl", problem.clone()), &d)
                        .unwrap();
                    if let Ok(steps) = planner::parse_plan(&input) {
                        let _ = planner::validate(&d, &p, &steps);
                    }
                }
                "household" => assert!(
                    world::household_file::read(&input).is_err(),
                    "{f:?} is accepted"
                ),
                _ => {
                    // A copy, so that nothing the loader writes lands in the tree.
                    let dir = tempfile::tempdir().unwrap();
                    let copy = dir.path().join("model.gguf");
                    std::fs::write(&copy, &bytes).unwrap();
                    let r = llm::embedded::EmbeddedModel::load(
                        &copy,
                        &llm::embedded::LoadOptions::default(),
                    );
                    assert!(r.is_err(), "{f:?} loads");
                }
            }
            seen += 1;
        }
    }
    assert!(seen >= 20, "{seen} inputs");
}
