//! Records the commit the binary was built from (`git describe`), for episode records:
//! `-dirty` when the sources differ from it (changes elsewhere, such as a study
//! appending to its records under `studies/`, do not count).

fn main() {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let describe = git(&["describe", "--always", "--tags"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&[
        "-C",
        "../..",
        "status",
        "--porcelain",
        "--",
        "crates",
        "Cargo.toml",
        "Cargo.lock",
    ])
    .is_some_and(|changes| !changes.is_empty());
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=COCOTAMP_COMMIT={describe}{suffix}");
    // A commit moves HEAD's branch and rewrites the index; an edit anywhere in the
    // sources makes the tree dirty (directories are scanned whole).
    for path in [
        "../../.git/HEAD",
        "../../.git/index",
        "../../.git/refs/heads",
        "../../crates",
        "../../Cargo.lock",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
