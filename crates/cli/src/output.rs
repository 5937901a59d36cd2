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

/// The text of `path` (`-`: standard input).
pub fn read(path: &Path) -> Result<String> {
    let mut text = String::new();
    if is_stdout(path) {
        std::io::Read::read_to_string(&mut std::io::stdin().lock(), &mut text)
            .context("cannot read standard input")?;
        return Ok(text);
    }
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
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
