//! Where a command writes a file it was asked for: `-` is standard output, any other
//! path is written whole under a temporary name and then renamed, so that an
//! interrupted write never leaves half a file under the name asked for. Where it
//! reads one, `-` is standard input (PDDL files read it through `pddl::Source`).

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;

/// Whether `path` means standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Writes `bytes` to `path` (`-`: standard output).
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if is_stdout(path) {
        let mut out = std::io::stdout().lock();
        out.write_all(bytes)?;
        return Ok(out.flush()?);
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", path.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// The text of `path` (`-`: standard input), at most [`pddl::MAX_SOURCE_BYTES`].
pub fn read(path: &Path) -> Result<String> {
    let (bytes, name) = if is_stdout(path) {
        let b = pddl::read_at_most(std::io::stdin().lock(), pddl::MAX_SOURCE_BYTES);
        (b, "standard input".to_string())
    } else {
        let b =
            std::fs::File::open(path).and_then(|f| pddl::read_at_most(f, pddl::MAX_SOURCE_BYTES));
        (b, path.display().to_string())
    };
    let bytes = bytes.with_context(|| format!("cannot read {name}"))?;
    String::from_utf8(bytes).with_context(|| format!("cannot read {name}: not UTF-8 text"))
}

/// Refuses more than one of `paths` being `-`: standard input can be read once.
pub fn one_stdin(paths: &[&Path]) -> Result<()> {
    if paths.iter().filter(|p| is_stdout(p)).count() > 1 {
        anyhow::bail!("only one input can be `-` (standard input)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_written_whole_and_dash_is_stdout() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        write(&p, b"{}").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"{}");
        assert!(!dir.path().join("out.json.partial").exists());
        assert!(is_stdout(Path::new("-")) && !is_stdout(&p));
        let err = write(&dir.path().join("no/such/dir/x"), b"").unwrap_err();
        assert!(format!("{err:#}").contains("cannot write"), "{err:#}");
    }
}
