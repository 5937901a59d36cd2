//! Tables and plots of a study, laid out as the paper's tables 2–5: one row per
//! method, one column per layout; mean ± standard deviation of the cumulative
//! planning and execution time and of the replans, with the paper's numbers beside
//! ours; the paired difference to the best method (over the same households) with a
//! t-based 95 % confidence interval; success rates; planning and execution time apart.

use crate::stats::{mean, mean_ci, std};
use crate::store::read;
use crate::summary::{PriorScore, Summary};
use crate::{paper, Error};
use canvas::{BarChart, LineChart, Series};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A short name for a study's language model: the file's stem for a GGUF (also
/// inside "embedded default (…)"), the description as it is otherwise.
fn model_name(llm: &str) -> String {
    let inner = llm
        .strip_prefix("embedded default (")
        .and_then(|s| s.strip_suffix(')'))
        .unwrap_or(llm);
    match inner.strip_suffix(".gguf") {
        Some(path) => path.rsplit('/').next().unwrap_or(path).to_string(),
        None => inner.to_string(),
    }
}

/// One episode's numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Episode {
    success: bool,
    replans: f64,
    planning: f64,
    execution: f64,
    /// Metres driven (NaN where the record lacks it).
    distance: f64,
    /// How the initial belief scored the target's true place, where known.
    prior: Option<PriorScore>,
}

/// Where a record's target was at the start: its room's index and its surface's index
/// in that room, or `None` where unknown. The report scores each method's initial
/// belief by it.
pub type Truth<'a> = &'a mut dyn FnMut(&Value) -> Option<(usize, usize)>;

impl Episode {
    fn time(&self) -> f64 {
        self.planning + self.execution
    }

    /// The authors' time (their notebook): planning time plus 4 s per metre driven.
    fn authors_time(&self) -> f64 {
        self.planning + AUTHORS_SECONDS_PER_METRE * self.distance
    }
}

/// Seconds per metre driven in the authors' time (their notebook's formula).
const AUTHORS_SECONDS_PER_METRE: f64 = 4.0;

/// A number read off an episode.
type Metric = fn(&Episode) -> f64;

/// The paper's (mean, std) of a metric for a method and layout.
type Paper = fn(&str, &str) -> Option<(f64, f64)>;

/// One row's episodes per layout, then household.
type Row = BTreeMap<String, BTreeMap<u64, Episode>>;

/// Episodes per row label, then layout, then household; rows in the order of the
/// studies' method lists (the order the user asked for them).
#[derive(Default)]
struct Table {
    rows: BTreeMap<String, Row>,
    order: Vec<String>,
}

impl Table {
    fn get(&self, label: &str) -> Option<&Row> {
        self.rows.get(label)
    }

    /// Row labels, in order.
    fn keys(&self) -> impl Iterator<Item = &String> {
        self.order.iter()
    }

    /// Rows, in order.
    fn values(&self) -> impl Iterator<Item = &Row> {
        self.order.iter().filter_map(|l| self.rows.get(l))
    }

    /// The row `label`, added last if new.
    fn row(&mut self, label: String) -> &mut Row {
        if !self.rows.contains_key(&label) {
            self.order.push(label.clone());
        }
        self.rows.entry(label).or_default()
    }
}

/// The files a report wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportFiles {
    /// The markdown tables.
    pub markdown: PathBuf,
    /// The same numbers, one row per (method, layout).
    pub csv: PathBuf,
    /// One row per episode (method, layout, household, success, replans, planning and
    /// execution time), for redoing the statistics elsewhere.
    pub episodes: PathBuf,
    /// PNG and SVG plots.
    pub plots: Vec<PathBuf>,
}

/// Reads the results folders `dirs` and writes the report into `out`; returns the
/// markdown and the files. Rows are the methods; with several folders (e.g. one per
/// language model) each row is labelled with its study's name as well. With `truth`,
/// a table scores each method's initial belief at the target's true place.
pub fn report(
    dirs: &[PathBuf],
    out: &Path,
    truth: Option<Truth>,
) -> Result<(String, ReportFiles), Error> {
    let (table, randomized) = load(dirs, truth)?;
    // The paper's tables are of commonsense placements only.
    let paper = !randomized;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let layouts = layouts(&table);
    let markdown = markdown(&table, &layouts, paper);
    let files = ReportFiles {
        markdown: out.join("report.md"),
        csv: out.join("report.csv"),
        episodes: out.join("episodes.csv"),
        plots: plots(&table, &layouts, out)?,
    };
    std::fs::write(&files.markdown, &markdown).map_err(|e| Error::io(&files.markdown, e))?;
    std::fs::write(&files.csv, csv(&table, &layouts, paper))
        .map_err(|e| Error::io(&files.csv, e))?;
    std::fs::write(&files.episodes, episodes_csv(&table))
        .map_err(|e| Error::io(&files.episodes, e))?;
    Ok((markdown, files))
}

/// The episodes of every folder, and whether any study placed objects at random.
fn load(dirs: &[PathBuf], mut truth: Option<Truth>) -> Result<(Table, bool), Error> {
    let mut table = Table::default();
    let studies = dirs
        .iter()
        .map(|d| read(d).map(|(s, r)| (d, s, r)))
        .collect::<Result<Vec<_>, Error>>()?;
    let tags = tags(
        studies.iter().map(|(_, s, _)| s.name.clone()).collect(),
        studies.iter().map(|(_, s, _)| model_name(&s.llm)).collect(),
        studies.iter().map(|(d, _, _)| folder_name(d)).collect(),
    );
    // A method is tagged with its folder only where several folders ran it (the
    // paper's study split by method over two folders keeps the plain names).
    let folders_with = |method: &str| {
        studies
            .iter()
            .filter(|(_, s, _)| s.methods.iter().any(|m| m == method))
            .count()
    };
    for ((dir, study, records), tag) in studies.iter().zip(&tags) {
        let label = |method: &str| match folders_with(method) > 1 {
            false => method.to_string(),
            true => format!("{method} ({tag})"),
        };
        for m in &study.methods {
            table.row(label(m));
        }
        for (k, r) in records.iter().enumerate() {
            let bad =
                |why: String| Error::Results(format!("{}: record {}: {why}", dir.display(), k + 1));
            let summary = Summary::of(r).map_err(|e| bad(e.to_string()))?;
            let job = summary.job.clone().ok_or_else(|| bad("no job".into()))?;
            table
                .row(label(&job.method))
                .entry(job.layout.clone())
                .or_default()
                .insert(job.problem, {
                    let mut e = episode(&summary);
                    e.prior = summary.prior_score.or_else(|| {
                        truth
                            .as_mut()
                            .and_then(|t| t(r))
                            .and_then(|at| prior_score(&summary, at))
                    });
                    e
                });
        }
    }
    Ok((table, studies.iter().any(|(_, s, _)| s.randomized)))
}

/// What tells several folders' rows apart: the studies' names, or else their
/// language models, or else the folders' names (the first of these that differ
/// between all folders; the LLM comparison's folders differ by model only).
fn tags(names: Vec<String>, models: Vec<String>, folders: Vec<String>) -> Vec<String> {
    let distinct = |v: &Vec<String>| {
        let mut u = v.clone();
        u.sort_unstable();
        u.dedup();
        u.len() == v.len()
    };
    [names, models]
        .into_iter()
        .find(distinct)
        .unwrap_or(folders)
}

fn folder_name(d: &Path) -> String {
    d.file_name().map_or_else(
        || d.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

fn episode(s: &Summary) -> Episode {
    let r = &s.result;
    Episode {
        success: r.success,
        replans: r.replans.unwrap_or(f64::NAN),
        planning: r.planning_time.unwrap_or(f64::NAN),
        execution: r.execution_time.unwrap_or(f64::NAN),
        distance: r.base_distance.unwrap_or(f64::NAN),
        prior: None,
    }
}

/// Scores the record's initial belief at the target's true place `at`.
fn prior_score(s: &Summary, at: (usize, usize)) -> Option<PriorScore> {
    let b = s.result.initial_belief.as_ref()?;
    let (room, surface, rank) = belief_rank(&b.rooms, &b.surfaces, at)?;
    Some(PriorScore {
        room,
        surface,
        rank,
        surfaces: b.surfaces.iter().map(Vec::len).sum(),
    })
}

/// How a belief of room weights and per-room surface weights (each normalised
/// here) knows the place `at` (room index, surface index): bel(room),
/// bel(surface | room) there, and the rank of that surface among all by
/// bel(room) · bel(surface | room), ties sharing the mean of their ranks (a uniform
/// belief ranks it (N + 1) / 2). None for an empty or zero weight list, or `at`
/// outside.
pub fn belief_rank(
    rooms: &[f64],
    surfaces: &[Vec<f64>],
    at: (usize, usize),
) -> Option<(f64, f64, f64)> {
    let normal = |v: &[f64]| -> Option<Vec<f64>> {
        let sum: f64 = v.iter().sum();
        (sum > 0.0).then(|| v.iter().map(|x| x / sum).collect())
    };
    let rooms = normal(rooms)?;
    let surfaces: Vec<Vec<f64>> = surfaces.iter().map(|s| normal(s)).collect::<Option<_>>()?;
    let (room, surface) = (*rooms.get(at.0)?, *surfaces.get(at.0)?.get(at.1)?);
    let joint: Vec<f64> = rooms
        .iter()
        .zip(&surfaces)
        .flat_map(|(r, s)| s.iter().map(move |x| r * x))
        .collect();
    let mine = room * surface;
    let tie = |x: f64| (x - mine).abs() <= 1e-12 * mine.max(1e-300);
    let above = joint.iter().filter(|&&x| x > mine && !tie(x)).count();
    let tied = joint.iter().filter(|&&x| tie(x)).count();
    Some((
        room,
        surface,
        1.0 + above as f64 + (tied as f64 - 1.0) / 2.0,
    ))
}

/// Rooms and surfaces of a layout name (`R/S`).
fn size(layout: &str) -> (u64, u64) {
    let mut it = layout
        .split('/')
        .map(|x| x.trim().parse().unwrap_or(u64::MAX));
    (it.next().unwrap_or(u64::MAX), it.next().unwrap_or(u64::MAX))
}

/// The layouts present, by rooms then surfaces (the paper's order).
fn layouts(t: &Table) -> Vec<String> {
    let mut all: Vec<String> = t.values().flat_map(|m| m.keys().cloned()).collect();
    all.sort_by_key(|l| (size(l), l.clone()));
    all.dedup();
    all
}

/// The method name of a row label.
fn method(label: &str) -> &str {
    label.split(" (").next().unwrap_or(label)
}

/// The values of `f` per household of one cell.
fn values(t: &Table, label: &str, layout: &str, f: fn(&Episode) -> f64) -> Vec<f64> {
    t.get(label)
        .and_then(|m| m.get(layout))
        .map(|eps| eps.values().map(f).collect())
        .unwrap_or_default()
}

/// The most households any row ran on `layout`.
fn fullest(t: &Table, layout: &str) -> usize {
    t.values()
        .filter_map(|m| m.get(layout).map(BTreeMap::len))
        .max()
        .unwrap_or(0)
}

/// The row label with the lowest mean of `f` on `layout`, among the rows that ran the
/// most households there (so that a method half-way through a study, whose mean is over
/// other households, is never the one the others are measured against).
fn best(t: &Table, layout: &str, f: fn(&Episode) -> f64) -> Option<String> {
    let full = fullest(t, layout);
    t.keys()
        .filter(|l| full > 0 && values(t, l, layout, f).len() == full)
        .min_by(|a, b| mean(&values(t, a, layout, f)).total_cmp(&mean(&values(t, b, layout, f))))
        .cloned()
}

/// Mean and 95 % half-width of `f(label) − f(best)` over the households both ran.
fn paired(t: &Table, label: &str, best: &str, layout: &str, f: fn(&Episode) -> f64) -> (f64, f64) {
    let (Some(a), Some(b)) = (
        t.get(label).and_then(|m| m.get(layout)),
        t.get(best).and_then(|m| m.get(layout)),
    ) else {
        return (f64::NAN, f64::NAN);
    };
    let d: Vec<f64> = a
        .iter()
        .filter_map(|(k, e)| b.get(k).map(|o| f(e) - f(o)))
        .collect();
    mean_ci(&d)
}

const TIME: fn(&Episode) -> f64 = Episode::time;
const AUTHORS_TIME: fn(&Episode) -> f64 = Episode::authors_time;
const REPLANS: fn(&Episode) -> f64 = |e| e.replans;

/// No paper numbers (for studies the paper's tables do not cover).
fn none(_: &str, _: &str) -> Option<(f64, f64)> {
    None
}

fn markdown(t: &Table, layouts: &[String], paper: bool) -> String {
    let mut s = String::new();
    let n: usize = t.values().flat_map(|m| m.values()).map(BTreeMap::len).sum();
    let _ = writeln!(
        s,
        "{n} episodes. Every episode counts, failed ones with their time and replans up to the cap.{}",
        if paper {
            " Paper's numbers (CoCo-TAMP, tables 2 and 4) in brackets."
        } else {
            " Objects placed at random: the paper's tables (commonsense placements) do not apply."
        }
    );
    let partial = layouts.iter().any(|l| {
        t.values()
            .any(|m| m.get(l).is_some_and(|e| e.len() < fullest(t, l)))
    });
    if partial {
        let _ = writeln!(
            s,
            "Some methods ran fewer households of a layout than others: their cells say how many (n). The best method is chosen among those that ran the most, and each difference is paired over the households both ran."
        );
    }
    let kinds: [(&str, Metric, Paper, usize); 3] = [
        (
            "Cumulative planning + execution time (s)",
            TIME,
            if paper { paper::time } else { none },
            0,
        ),
        (
            "Replans",
            REPLANS,
            if paper { paper::replans } else { none },
            1,
        ),
        (
            "The authors' time: planning + 4 s per metre driven (s)",
            AUTHORS_TIME,
            if paper { paper::time } else { none },
            0,
        ),
    ];
    let has_distance = t
        .values()
        .flat_map(|m| m.values())
        .flat_map(|e| e.values())
        .any(|e| e.distance.is_finite());
    // The authors' time needs the distance driven, which old exports lack.
    let shown = if has_distance { 3 } else { 2 };
    for (title, f, theirs, digits) in kinds.into_iter().take(shown) {
        let title_ms = format!("{title}: mean ± std");
        table(&mut s, t, layouts, &title_ms, |label, l| {
            mean_std_cell(t, label, l, f, digits, theirs)
        });
        let title_diff = format!("{title}: difference to the best method, mean ± 95 % CI (paired over the same households, t-based)");
        table(&mut s, t, layouts, &title_diff, |label, l| {
            difference_cell(t, label, l, f, digits)
        });
    }
    saving_table(&mut s, t, layouts, paper);
    prior_table(&mut s, t, layouts);
    table(&mut s, t, layouts, "Success rate", |label, l| {
        let v = values(t, label, l, |e| f64::from(u8::from(e.success)));
        match v.len() {
            0 => "–".to_string(),
            n => format!("{}/{n}", v.iter().sum::<f64>()),
        }
    });
    let title = "Planning time / simulated execution time (s), means";
    table(&mut s, t, layouts, title, |label, l| {
        let p = values(t, label, l, |e| e.planning);
        if p.is_empty() {
            return "–".to_string();
        }
        let x = mean(&values(t, label, l, |e| e.execution));
        format!("{:.1} / {x:.0}", mean(&p))
    });
    s
}

/// Writes a table titled `title`: one row per method, one column per layout.
fn table(
    s: &mut String,
    t: &Table,
    layouts: &[String],
    title: &str,
    cell: impl Fn(&str, &str) -> String,
) {
    let _ = writeln!(s, "\n### {title}\n\n| method | {} |", layouts.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(layouts.len()));
    for label in t.keys() {
        let cells: Vec<String> = layouts.iter().map(|l| cell(label, l)).collect();
        let _ = writeln!(s, "| {label} | {} |", cells.join(" | "));
    }
}

/// `mean ± std` of `f`, with how many households when fewer than the layout's
/// fullest row, and the paper's numbers in brackets.
fn mean_std_cell(
    t: &Table,
    label: &str,
    l: &str,
    f: Metric,
    digits: usize,
    theirs: Paper,
) -> String {
    let v = values(t, label, l, f);
    let ours = match v.len() {
        0 => "–".to_string(),
        n => {
            let cell = format!("{:.*} ± {:.*}", digits, mean(&v), digits, std(&v));
            if n < fullest(t, l) {
                format!("{cell} (n = {n})")
            } else {
                cell
            }
        }
    };
    match theirs(method(label), l) {
        Some((m, sd)) => format!("{ours} [{m} ± {sd}]"),
        None => ours,
    }
}

/// The paired difference of `f` to the best method with its 95 % half-width.
fn difference_cell(t: &Table, label: &str, l: &str, f: Metric, digits: usize) -> String {
    match best(t, l, f) {
        Some(b) if b == label => "**0** (best)".to_string(),
        Some(b) => match paired(t, label, &b, l, f) {
            (m, _) if m.is_nan() => "–".into(),
            (m, h) => format!("{:.*}{}", digits, m, half_width(h, digits)),
        },
        None => "–".into(),
    }
}

/// Replans a method saves against the baseline of its folder (its label's tag), paired
/// over the households both ran, with the 95 % half-width, and the paper's saving
/// (the difference of its means) in brackets.
fn saving_cell(t: &Table, label: &str, l: &str, paper: bool) -> String {
    let base = label.replacen(method(label), "baseline", 1);
    if base == label || t.get(&base).is_none() {
        return "–".into();
    }
    let (m, h) = paired(t, &base, label, l, REPLANS);
    if m.is_nan() {
        return "–".into();
    }
    let theirs = paper
        .then(|| Some(paper::replans("baseline", l)?.0 - paper::replans(method(label), l)?.0))
        .flatten()
        .map(|d| format!(" [{d:.1}]"))
        .unwrap_or_default();
    format!("{m:.1}{}{theirs}", half_width(h, 1))
}

/// ` ± h`, or ` (one household: no interval)` where there is no spread to estimate.
fn half_width(h: f64, digits: usize) -> String {
    if h.is_nan() {
        " (one household: no interval)".into()
    } else {
        format!(" ± {h:.digits$}")
    }
}

/// The table of [`saving_cell`]s, where a baseline ran.
fn saving_table(s: &mut String, t: &Table, layouts: &[String], paper: bool) {
    if !t.keys().any(|k| method(k) == "baseline") {
        return;
    }
    let title = "Replans saved against the baseline: mean ± 95 % CI (paired over the same households, t-based); the paper's saving in brackets";
    table(s, t, layouts, title, |label, l| {
        if method(label) == "baseline" {
            "–".to_string()
        } else {
            saving_cell(t, label, l, paper)
        }
    });
}

/// The initial beliefs' scores at the targets' true places, where any is known.
fn prior_table(s: &mut String, t: &Table, layouts: &[String]) {
    let scores = |label: &str, layout: &str| -> Vec<PriorScore> {
        t.get(label)
            .and_then(|m| m.get(layout))
            .map(|eps| eps.values().filter_map(|e| e.prior).collect())
            .unwrap_or_default()
    };
    if !t
        .keys()
        .any(|l| layouts.iter().any(|y| !scores(l, y).is_empty()))
    {
        return;
    }
    let title = "Initial belief at the target's true place: bel(room) · bel(surface | room) · rank of its surface (ties share their mean rank; uniform: (N + 1) / 2 of N), means";
    table(s, t, layouts, title, |label, l| {
        let v = scores(label, l);
        if v.is_empty() {
            return "–".into();
        }
        let m = |f: fn(&PriorScore) -> f64| mean(&v.iter().map(f).collect::<Vec<_>>());
        format!(
            "{:.2} · {:.2} · {:.1} of {}",
            m(|p| p.room),
            m(|p| p.surface),
            m(|p| p.rank),
            v[0].surfaces
        )
    });
}

fn episodes_csv(t: &Table) -> String {
    let mut s = String::from(
        "method,layout,household,success,replans,planning_time,execution_time,prior_room,prior_surface,prior_rank,surfaces,base_distance\n",
    );
    for (label, layouts) in t.keys().zip(t.values()) {
        for (layout, eps) in layouts {
            for (k, e) in eps {
                let prior = e.prior.map_or(",,,".into(), |p| {
                    format!("{},{},{},{}", p.room, p.surface, p.rank, p.surfaces)
                });
                let distance = if e.distance.is_finite() {
                    e.distance.to_string()
                } else {
                    String::new()
                };
                let _ = writeln!(
                    s,
                    "{label},{layout},{k},{},{},{},{},{prior},{distance}",
                    e.success, e.replans, e.planning, e.execution
                );
            }
        }
    }
    s
}

fn csv(t: &Table, layouts: &[String], paper: bool) -> String {
    let mut s = String::from(
        "method,layout,episodes,successes,time_mean,time_std,time_diff_to_best,time_diff_ci95,replans_mean,replans_std,replans_diff_to_best,replans_diff_ci95,planning_mean,execution_mean,paper_time_mean,paper_time_std,paper_replans_mean,paper_replans_std\n",
    );
    let opt = |x: Option<(f64, f64)>| match x {
        Some((m, sd)) => format!("{m},{sd}"),
        None => ",".into(),
    };
    for label in t.keys() {
        for l in layouts {
            let time = values(t, label, l, TIME);
            if time.is_empty() {
                continue;
            }
            let replans = values(t, label, l, REPLANS);
            let diff =
                |f| best(t, l, f).map_or((f64::NAN, f64::NAN), |b| paired(t, label, &b, l, f));
            let (td, tc) = diff(TIME);
            let (rd, rc) = diff(REPLANS);
            let ok = values(t, label, l, |e| f64::from(u8::from(e.success)));
            let _ = writeln!(
                s,
                "{label},{l},{},{},{},{},{td},{tc},{},{},{rd},{rc},{},{},{},{}",
                time.len(),
                ok.iter().sum::<f64>(),
                mean(&time),
                std(&time),
                mean(&replans),
                std(&replans),
                mean(&values(t, label, l, |e| e.planning)),
                mean(&values(t, label, l, |e| e.execution)),
                opt(paper.then(|| paper::time(method(label), l)).flatten()),
                opt(paper.then(|| paper::replans(method(label), l)).flatten()),
            );
        }
    }
    s
}

/// Bars per layout and method with 95 % CIs (absolute and relative to the best), and
/// replans against the layout.
fn plots(t: &Table, layouts: &[String], out: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    let kinds: [(&str, &str, Metric); 2] = [
        ("time", "cumulative planning + execution time (s)", TIME),
        ("replans", "replans", REPLANS),
    ];
    for (name, y, f) in kinds {
        let absolute = bars(
            t,
            layouts,
            "mean per layout, with its 95 % CI (cut at 0)".to_string(),
            y,
            Some(0.0),
            |label, l| mean_ci(&values(t, label, l, f)),
        );
        let relative = bars(
            t,
            layouts,
            "minus the best method's, paired over the households, with its 95 % CI".to_string(),
            &format!("{y}, difference"),
            None,
            |label, l| match best(t, l, f) {
                Some(b) => paired(t, label, &b, l, f),
                None => (f64::NAN, f64::NAN),
            },
        );
        let stems = [name.to_string(), format!("{name}-vs-best")];
        for (chart, stem) in [absolute, relative].iter().zip(stems) {
            files.extend(save(&chart.render(900, 480), out, &stem)?);
        }
    }
    let mut by_size = layouts.to_vec();
    by_size.sort_by_key(|l| (size(l).1, size(l).0));
    let by_layout = LineChart {
        title: "replans against the layout, smallest to largest (mean)".into(),
        x: (0..by_size.len()).map(|k| k as f64).collect(),
        x_names: by_size.clone(),
        series: t
            .keys()
            .map(|label| Series {
                label: label.clone(),
                values: by_size
                    .iter()
                    .map(|l| mean(&values(t, label, l, REPLANS)))
                    .collect(),
                errors: None,
            })
            .collect(),
        x_label: "layout (rooms / surfaces), by surfaces then rooms".into(),
        y_label: "replans".into(),
    };
    files.extend(save(&by_layout.render(900, 480), out, "replans-by-layout")?);
    Ok(files)
}

/// Bars per layout and row label, with `cell` giving each bar's value and half-width.
fn bars(
    t: &Table,
    layouts: &[String],
    title: String,
    y: &str,
    floor: Option<f64>,
    cell: impl Fn(&str, &str) -> (f64, f64),
) -> BarChart {
    BarChart {
        title,
        categories: layouts.to_vec(),
        series: t
            .keys()
            .map(|label| {
                let cells: Vec<(f64, f64)> = layouts.iter().map(|l| cell(label, l)).collect();
                series(label, &cells)
            })
            .collect(),
        y_label: y.into(),
        floor,
    }
}

/// A series of (value, half-width) cells; a cell without data stays NaN, which the
/// charts show as missing.
fn series(label: &str, cells: &[(f64, f64)]) -> Series {
    Series {
        label: label.to_string(),
        values: cells.iter().map(|c| c.0).collect(),
        errors: Some(cells.iter().map(|c| c.1).collect()),
    }
}

fn save(c: &canvas::Canvas, out: &Path, stem: &str) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let path = out.join(format!("{stem}.{ext}"));
        c.save(&path).map_err(|e| Error::io(&path, e))?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::ResultsDir;
    use crate::study::Study;
    use serde_json::json;

    /// A successful 6/12 episode of `method` on household 0.
    fn one_episode(method: &str) -> Value {
        json!({"job": {"layout": "6/12", "problem": 0, "method": method},
               "result": {"success": true, "replans": 3.0,
                          "planning_time": 1.0, "execution_time": 9.0}})
    }

    #[test]
    fn a_record_with_a_malformed_outcome_is_refused_with_its_place() {
        let dir = tempfile::tempdir().unwrap();
        let study = Study {
            layouts: vec!["6/12".into()],
            methods: vec!["baseline".into()],
            problems: 1,
            ..Study::paper()
        };
        let mut bad = one_episode("baseline");
        bad["result"]["replans"] = json!("three");
        ResultsDir::open(dir.path(), &study, false)
            .unwrap()
            .append(bad)
            .unwrap();
        let e = report(&[dir.path().to_path_buf()], &dir.path().join("r"), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("record 1") && e.contains("invalid type"), "{e}");
    }

    #[test]
    fn randomized_studies_are_not_set_beside_the_papers_commonsense_tables() {
        let dir = tempfile::tempdir().unwrap();
        let study = Study {
            layouts: vec!["6/12".into()],
            problems: 1,
            ..Study::preset("randomized").unwrap()
        };
        ResultsDir::open(dir.path(), &study, false)
            .unwrap()
            .append(one_episode("baseline"))
            .unwrap();
        let (md, files) = report(&[dir.path().to_path_buf()], &dir.path().join("r"), None).unwrap();
        assert!(md.contains("do not apply"), "{md}");
        assert!(!md.contains('['), "{md}");
        let csv = std::fs::read_to_string(files.csv).unwrap();
        assert!(csv.lines().nth(1).unwrap().ends_with(",,,,"), "{csv}");
    }

    #[test]
    fn initial_beliefs_are_scored_at_the_targets_true_place() {
        let dir = tempfile::tempdir().unwrap();
        let study = Study {
            layouts: vec!["4/8".into()],
            methods: vec!["baseline".into(), "mcqa".into()],
            problems: 2,
            ..Study::paper()
        };
        let mut store = ResultsDir::open(dir.path(), &study, false).unwrap();
        for problem in 0..2 {
            for (method, rooms, surfaces) in [
                (
                    "baseline",
                    json!([1.0, 1.0]),
                    json!([[1.0, 1.0], [1.0, 1.0]]),
                ),
                ("mcqa", json!([0.5, 0.5]), json!([[0.9, 0.1], [0.5, 0.5]])),
            ] {
                let mut r = one_episode(method);
                r["job"] = json!({"layout": "4/8", "problem": problem, "method": method});
                r["result"]["initial_belief"] = json!({"rooms": rooms, "surfaces": surfaces});
                store.append(r).unwrap();
            }
        }
        // Household 0's target is on room 0's first surface, household 1's on its second.
        let mut truth = |r: &Value| {
            let p = r.pointer("/job/problem")?.as_u64()?;
            Some((0, p as usize))
        };
        let (md, _) = report(
            &[dir.path().to_path_buf()],
            &dir.path().join("r"),
            Some(&mut truth),
        )
        .unwrap();
        assert!(md.contains("| baseline | 0.50 · 0.50 · 2.5 of 4 |"), "{md}");
        // Household 0: 0.45, first of 4; household 1: 0.05, last of 4.
        assert!(md.contains("| mcqa | 0.50 · 0.50 · 2.5 of 4 |"), "{md}");
        let mut first = |_: &Value| Some((0, 0));
        let (md, _) = report(
            &[dir.path().to_path_buf()],
            &dir.path().join("r"),
            Some(&mut first),
        )
        .unwrap();
        assert!(md.contains("| mcqa | 0.50 · 0.90 · 1.0 of 4 |"), "{md}");
        let (md, _) = report(&[dir.path().to_path_buf()], &dir.path().join("r"), None).unwrap();
        assert!(!md.contains("true place"), "{md}");
    }

    #[test]
    fn rows_follow_the_studys_method_order() {
        let dir = tempfile::tempdir().unwrap();
        let study = Study {
            layouts: vec!["6/12".into()],
            methods: vec!["mcqa".into(), "baseline".into(), "co-model".into()],
            problems: 1,
            ..Study::paper()
        };
        let mut store = ResultsDir::open(dir.path(), &study, false).unwrap();
        for m in ["baseline", "mcqa"] {
            store.append(one_episode(m)).unwrap();
        }
        let (md, _) = report(&[dir.path().to_path_buf()], &dir.path().join("r"), None).unwrap();
        let rows: Vec<&str> = md
            .lines()
            .skip_while(|l| !l.starts_with("### Replans: mean"))
            .filter(|l| l.starts_with("| ") && !l.starts_with("| method"))
            .take(3)
            .collect();
        assert_eq!(
            rows,
            [
                "| mcqa | 3.0 ± 0.0 [18.9 ± 18.1] |",
                "| baseline | 3.0 ± 0.0 [33.1 ± 14.8] |",
                "| co-model | – [21.4 ± 9.3] |"
            ],
            "{md}"
        );
    }

    #[test]
    fn models_are_named_by_their_file_stem() {
        assert_eq!(
            model_name("embedded default (qwen2.5-coder-1.5b-instruct-q4_k_m.gguf)"),
            "qwen2.5-coder-1.5b-instruct-q4_k_m"
        );
        assert_eq!(model_name("models/SmolLM2.Q4_1.gguf"), "SmolLM2.Q4_1");
        assert_eq!(model_name("server:x#gpt-4o"), "server:x#gpt-4o");
    }

    #[test]
    fn folders_of_one_study_per_model_are_told_apart_by_the_model() {
        let root = tempfile::tempdir().unwrap();
        let mut dirs = Vec::new();
        for model in ["models/small.gguf", "server:x#gpt-4o"] {
            let study = Study {
                llm: model.into(),
                problems: 1,
                ..Study::preset("llm-comparison").unwrap()
            };
            let dir = root.path().join(model.replace([':', '#', '.'], "_"));
            ResultsDir::open(&dir, &study, false)
                .unwrap()
                .append(one_episode("mcqa"))
                .unwrap();
            dirs.push(dir);
        }
        let (md, _) = report(&dirs, &root.path().join("report"), None).unwrap();
        assert!(md.contains("| mcqa (small) |"), "{md}");
        assert!(md.contains("| mcqa (server:x#gpt-4o) |"), "{md}");
    }

    #[test]
    fn folders_of_the_same_name_and_model_are_told_apart_by_the_folder() {
        let root = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = ["ca-1", "ca-10"]
            .iter()
            .map(|name| {
                let study = Study {
                    name: "custom".into(),
                    problems: 1,
                    ..Study::preset("llm-comparison").unwrap()
                };
                let dir = root.path().join(name);
                ResultsDir::open(&dir, &study, false)
                    .unwrap()
                    .append(one_episode("mcqa"))
                    .unwrap();
                dir
            })
            .collect();
        let (md, _) = report(&dirs, &root.path().join("report"), None).unwrap();
        assert!(md.contains("| mcqa (ca-1) |"), "{md}");
        assert!(md.contains("| mcqa (ca-10) |"), "{md}");
    }

    #[test]
    fn a_study_split_by_method_over_folders_keeps_the_plain_names() {
        let root = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = [("bayes", "baseline", "6/12"), ("lgbu", "lgbu", "4/8")]
            .iter()
            .map(|&(name, method, layout)| {
                let study = Study {
                    layouts: vec!["4/8".into(), "6/12".into()],
                    methods: vec![method.into()],
                    problems: 1,
                    ..Study::paper()
                };
                let dir = root.path().join(name);
                let mut r = one_episode(method);
                r["job"]["layout"] = json!(layout);
                ResultsDir::open(&dir, &study, false)
                    .unwrap()
                    .append(r)
                    .unwrap();
                dir
            })
            .collect();
        let (md, _) = report(&dirs, &root.path().join("report"), None).unwrap();
        assert!(!md.contains(" (bayes)") && !md.contains(" (lgbu)"), "{md}");
        let row = |title: &str, label: &str| {
            md.lines()
                .skip_while(|l| !l.starts_with(title))
                .find(|l| l.starts_with(&format!("| {label} |")))
                .map(str::to_string)
        };
        // Cells a method did not run are dashes in every table, never NaN or 0/0.
        assert_eq!(
            row("### Success rate", "lgbu").as_deref(),
            Some("| lgbu | 1/1 | – |")
        );
        assert_eq!(
            row("### Planning time", "baseline").as_deref(),
            Some("| baseline | – | 1.0 / 9 |")
        );
        assert!(!md.contains("NaN") && !md.contains("0/0"), "{md}");
    }

    /// Baseline and co-model on three 4/8 households.
    fn baseline_and_co_model() -> Study {
        Study {
            layouts: vec!["4/8".into()],
            methods: vec!["baseline".into(), "co-model".into()],
            problems: 3,
            ..Study::paper()
        }
    }

    #[test]
    fn a_folder_that_kept_only_its_episodes_csv_reports_the_same_tables() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &baseline_and_co_model(), false).unwrap();
        for k in 0..3u64 {
            for m in ["baseline", "co-model"] {
                r.append(json!({"job": {"layout": "4/8", "problem": k, "method": m},
                    "result": {"success": k != 1, "replans": 3.0 * k as f64 + 1.5,
                               "planning_time": 0.25, "execution_time": 100.0 / (k as f64 + 3.0),
                               "initial_belief": {"rooms": [1.0, 3.0], "surfaces": [[1.0, 1.0], [1.0, 1.0]]}}}))
                    .unwrap();
            }
        }
        drop(r);
        let first = dir.path().join("first");
        let mut truth = |_: &Value| Some((0, 0));
        let (md, files) = report(&[dir.path().to_path_buf()], &first, Some(&mut truth)).unwrap();
        let kept = dir.path().join("kept");
        std::fs::create_dir(&kept).unwrap();
        std::fs::copy(
            files.markdown.with_file_name("episodes.csv"),
            kept.join("episodes.csv"),
        )
        .unwrap();
        std::fs::copy(dir.path().join("study.toml"), kept.join("study.toml")).unwrap();
        let (again, _) = report(std::slice::from_ref(&kept), &kept.join("report"), None).unwrap();
        assert_eq!(md, again);
        assert!(md.contains("true place"), "{md}");
        // Exports of reports made before the prior columns existed still read.
        let old: String = std::fs::read_to_string(kept.join("episodes.csv"))
            .unwrap()
            .lines()
            .map(|l| l.splitn(8, ',').take(7).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        std::fs::write(kept.join("episodes.csv"), old).unwrap();
        let (older, _) = report(std::slice::from_ref(&kept), &kept.join("report"), None).unwrap();
        assert!(
            !older.contains("true place") && older.contains("Replans"),
            "{older}"
        );
        std::fs::write(kept.join("episodes.csv"), "method,layout\nbaseline,4/8\n").unwrap();
        let err = report(std::slice::from_ref(&kept), &kept.join("report"), None).unwrap_err();
        assert!(
            err.to_string().contains("episodes.csv:2: expected"),
            "{err}"
        );
    }

    #[test]
    fn tables_show_means_paired_differences_and_the_papers_numbers() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &baseline_and_co_model(), false).unwrap();
        // co-model is 10 s faster on every household: the paired CI is exactly 0 wide.
        for (k, base) in [(0u64, 100.0), (1, 200.0), (2, 330.0)] {
            for (m, t) in [("baseline", base), ("co-model", base - 10.0)] {
                r.append(json!({"job": {"layout": "4/8", "problem": k, "method": m},
                    "result": {"success": true, "replans": k as f64 + 1.0,
                               "planning_time": 1.0, "execution_time": t - 1.0}}))
                    .unwrap();
            }
        }
        let (md, files) = report(
            &[dir.path().to_path_buf()],
            &dir.path().join("report"),
            None,
        )
        .unwrap();
        assert!(
            md.contains("| baseline | 210 ± 115 [1021.5 ± 377.7] |"),
            "{md}"
        );
        assert!(md.contains("| co-model | **0** (best) |"), "{md}");
        assert!(md.contains("| baseline | 10 ± 0 |"), "{md}");
        assert!(md.contains("| baseline | 3/3 |"), "{md}");
        // The same replans on every household: nothing saved; the paper saved 6.5.
        assert!(md.contains("| co-model | 0.0 ± 0.0 [6.5] |"), "{md}");
        let csv = std::fs::read_to_string(&files.csv).unwrap();
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("baseline,4/8,3,3,210,"),
            "{csv}"
        );
        assert_eq!(files.plots.len(), 10);
        let rows = std::fs::read_to_string(&files.episodes).unwrap();
        assert_eq!(rows.lines().count(), 7);
        assert!(rows.contains("co-model,4/8,2,true,3,1,319"), "{rows}");
        assert!(files
            .plots
            .iter()
            .all(|p| std::fs::metadata(p).unwrap().len() > 100));
    }

    #[test]
    fn a_method_half_way_through_is_marked_and_never_the_best() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &baseline_and_co_model(), false).unwrap();
        let mut add = |k: u64, m: &str, t: f64| {
            r.append(json!({"job": {"layout": "4/8", "problem": k, "method": m},
                "result": {"success": true, "replans": t / 10.0,
                           "planning_time": 0.0, "execution_time": t}}))
                .unwrap();
        };
        for (k, t) in [(0, 100.0), (1, 200.0), (2, 330.0)] {
            add(k, "baseline", t);
        }
        // co-model has run two of the three households, on which it is 90 and 180 s
        // faster: its mean (15) is far below baseline's (210), over other households.
        add(0, "co-model", 10.0);
        add(1, "co-model", 20.0);
        let (md, _) = report(
            &[dir.path().to_path_buf()],
            &dir.path().join("report"),
            None,
        )
        .unwrap();
        assert!(md.contains("their cells say how many (n)"), "{md}");
        assert!(
            md.contains("| co-model | 15 ± 7 (n = 2) [488.8 ± 201] |"),
            "{md}"
        );
        assert!(
            md.contains("| baseline | 210 ± 115 [1021.5 ± 377.7] |"),
            "{md}"
        );
        assert!(md.contains("| baseline | **0** (best) |"), "{md}");
        assert!(md.contains("| co-model | -135 ± 572 |"), "{md}");
        assert!(md.contains("| co-model | 2/2 |"), "{md}");
    }
}
