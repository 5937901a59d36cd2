//! Every benchmark domain and problem shipped with the project parses.

use std::path::PathBuf;

fn bench_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks/pddl")
}

#[test]
fn every_benchmark_file_parses() {
    let mut problems = 0;
    for dir in std::fs::read_dir(bench_dir()).unwrap() {
        let dir = dir.unwrap().path();
        let domain = pddl::read_domain(dir.join("domain.pddl")).unwrap_or_else(|e| panic!("{e}"));
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            if f.file_name().unwrap() == "domain.pddl" {
                continue;
            }
            let p = pddl::read_problem(&f, &domain).unwrap_or_else(|e| panic!("{e}"));
            assert!(!p.name.is_empty());
            problems += 1;
        }
    }
    assert_eq!(problems, 50);
}

/// The wider set: every problem parses with its domain (a folder's `domain.pddl`, or
/// `domain_<problem file>` where each problem has its own), except psr-small's, whose
/// domain files hold a git tree listing and must be refused as not PDDL, at 1:1.
#[test]
fn every_wide_benchmark_file_parses_or_is_refused_as_not_pddl() {
    let root = bench_dir().join("../pddl-wide");
    let (mut parsed, mut refused) = (0, 0);
    for dir in std::fs::read_dir(root).unwrap() {
        let dir = dir.unwrap().path();
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|f| f.unwrap().path())
            .collect();
        files.retain(|f| {
            !f.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("domain")
        });
        for f in files {
            let own = dir.join(format!(
                "domain_{}",
                f.file_name().unwrap().to_str().unwrap()
            ));
            let domain_file = if own.exists() {
                own
            } else {
                dir.join("domain.pddl")
            };
            match pddl::read_domain(&domain_file) {
                Ok(domain) => {
                    pddl::read_problem(&f, &domain).unwrap_or_else(|e| panic!("{e}"));
                    parsed += 1;
                }
                Err(e) => {
                    let text = e.to_string();
                    assert!(dir.ends_with("psr-small"), "{text}");
                    assert!(text.contains("1:1") && text.contains("PDDL"), "{text}");
                    refused += 1;
                }
            }
        }
    }
    assert_eq!((parsed, refused), (117, 3));
}
