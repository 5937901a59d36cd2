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
use world::{Architecture, Household, Housekeep};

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
    let mut episodes = vec![episode(&pick(&args.record, args.episode)?)?];
    if let Some(other) = &args.compare {
        let second = episode(&pick(other, args.compare_episode)?)?;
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
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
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

/// The household a record was played in.
fn household(record: &Record) -> Result<Household> {
    if let Some(name) = &record.scenario {
        return world::scenario::by_name(name).with_context(|| format!("unknown scenario {name}"));
    }
    Ok(Household::generate(
        &Housekeep::embedded(),
        &record.household,
    )?)
}

/// What the page needs of one record.
fn episode(record: &Record) -> Result<Value> {
    let h = household(record)?;
    let result = &record.result;
    let mut index = serde_json::Map::new();
    for (ri, r) in h.rooms.iter().enumerate() {
        for (si, s) in r.surfaces.iter().enumerate() {
            index.insert(s.name.clone(), json!([ri, si]));
        }
    }
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for r in &h.rooms {
        for k in 0..2 {
            lo[k] = lo[k].min(r.center[k] - r.size[k] / 2.0);
            hi[k] = hi[k].max(r.center[k] + r.size[k] / 2.0);
        }
    }
    let walls: Vec<Value> = Architecture::of(&h)
        .walls
        .iter()
        .map(|w| json!({"center": w.center, "size": w.size}))
        .collect();
    let start = h.start_config();
    let method = &record.method.name;
    let label = match &record.scenario {
        Some(s) => format!("{method}: scenario {s}"),
        None => format!("{method}: {} seed {}", h.params.layout, h.params.seed),
    };
    let summary = format!(
        "{}: {} detects, {} replans, planning {:.2} s, execution {:.0} s",
        if result.success { "success" } else { "failure" },
        result.detects,
        result.replans,
        result.planning_time,
        result.execution_time,
    );
    Ok(json!({
        "label": label,
        "summary": summary,
        "target": h.target,
        "goal_surface": h.goal_surface,
        "house": {
            "rooms": serde_json::to_value(&h.rooms)?,
            "walls": walls,
            "extent": [lo[0], lo[1], hi[0], hi[1]],
            "index": index,
        },
        "steps": result.steps,
        "track": result.track,
        "initial_belief": result.initial_belief,
        "start": [start.x, start.y, start.theta],
    }))
}
