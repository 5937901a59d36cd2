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
