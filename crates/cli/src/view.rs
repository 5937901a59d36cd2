//! `cocotamp view`: one self-contained HTML page (no network, no external scripts)
//! replaying an episode record: the household top-down, the robot's path so far, the
//! camera cone of each detect, the target belief at each step (rooms, surfaces as
//! colours, particles as points), what was seen and the co-location factors applied;
//! a slider and step buttons. With `--compare`, two records of the same household side
//! by side, stepping together.

use anyhow::{bail, Context, Result};
use clap::Args;
use cocotamp::Record;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const PAGE: &str = include_str!("view.html");

/// Arguments of `cocotamp view`.
#[derive(Args)]
pub struct ViewArgs {
    /// A JSON-lines file of episode records (`cocotamp run --record`, or a study's
    /// episodes.jsonl).
    record: PathBuf,
    /// Which record of the file (0 = the first; negative counts from the end).
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    episode: i64,
    /// A second record file to show beside the first (same household, another method).
    #[arg(long)]
    compare: Option<PathBuf>,
    /// Which record of the --compare file.
    #[arg(long, default_value_t = -1, allow_hyphen_values = true)]
    compare_episode: i64,
    /// The HTML file to write.
    #[arg(short, long, default_value = "episode.html")]
    output: PathBuf,
}

/// Runs `cocotamp view`.
pub fn run(args: ViewArgs) -> Result<u8> {
    let mut episodes = vec![cocotamp::replay_view(&pick(&args.record, args.episode)?)?];
    if let Some(other) = &args.compare {
        let second = cocotamp::replay_view(&pick(other, args.compare_episode)?)?;
        if second["house"]["rooms"] != episodes[0]["house"]["rooms"] {
            bail!("the two records are of different households");
        }
        episodes.push(second);
    }
    let html = page(&json!({ "episodes": episodes }));
    std::fs::write(&args.output, html)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    crate::note!("wrote {}", args.output.display());
    Ok(crate::exit::OK)
}

/// The page with `data` embedded.
pub fn page(data: &Value) -> String {
    // `</` inside the JSON would end the script element.
    PAGE.replace("__DATA__", &data.to_string().replace("</", "<\\/"))
}

/// Record `index` of a JSON-lines file.
fn pick(path: &Path, index: i64) -> Result<Record> {
    let text = crate::output::read(path)?;
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let n = lines.len() as i64;
    let i = if index < 0 { n + index } else { index };
    if !(0..n).contains(&i) {
        bail!(
            "{} has {n} record(s); there is no record {index}",
            path.display()
        );
    }
    if text.trim_start().starts_with('{')
        && text.contains("\"rooms\"")
        && !text.contains("\"result\"")
    {
        bail!(
            "{} is a household file, not episode records: `cocotamp render` draws it, `cocotamp run` plays an episode",
            path.display()
        );
    }
    Record::parse(lines[i as usize]).with_context(|| format!("{}:{}", path.display(), i + 1))
}
