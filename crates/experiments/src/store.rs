//! A results folder: `study.toml` (the study, written once) and `episodes.jsonl`
//! (one record per line, appended and synced as each episode finishes).
//!
//! A record is a line ending in a newline; a kill or a power loss can leave only a
//! torn last line, which reading ignores and resuming cuts off. Anything else that
//! does not parse is corruption and an error, never silently dropped.

use crate::study::{Job, Study};
use crate::Error;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

const STUDY: &str = "study.toml";
const EPISODES: &str = "episodes.jsonl";
/// The shard a folder holds (`K/N`), written when it is first run.
const SHARD: &str = "shard";
/// The per-episode table a report writes (what a folder keeps when its records are
/// not kept).
const EXPORT: &str = "episodes.csv";

/// A results folder open for appending.
pub struct ResultsDir {
    dir: PathBuf,
    study: Study,
    records: Vec<Value>,
    file: File,
    /// Held locked while the folder is open, so that a second writer is refused.
    _lock: File,
}

/// The lock file of a results folder.
const LOCK: &str = ".lock";

/// Locks `dir` for one writer.
fn lock(dir: &Path) -> Result<File, Error> {
    let path = dir.join(LOCK);
    let f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::Results(format!(
            "{} is being written by another cocotamp experiment; wait for it to end, or choose another --out folder",
            dir.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, e)),
    }
}

/// Refuses records that are not jobs of `study`, or that repeat a job.
fn check_jobs(path: &Path, study: &Study, records: &[Value]) -> Result<(), Error> {
    let jobs: std::collections::BTreeSet<Job> = study.jobs().into_iter().collect();
    let mut seen = std::collections::BTreeSet::new();
    for (i, r) in records.iter().enumerate() {
        let bad =
            |why: &str| Error::Results(format!("{}: record {}: {why}", path.display(), i + 1));
        let job = job_of(r).ok_or_else(|| bad("no job"))?;
        if !jobs.contains(&job) {
            return Err(bad(&format!("{job:?} is not a job of this study")));
        }
        if !seen.insert(job.clone()) {
            return Err(bad(&format!("{job:?} is recorded twice")));
        }
    }
    Ok(())
}

impl ResultsDir {
    /// Opens `dir` for `study`: creates it if new; with `resume`, continues a folder
    /// made by the same study. A folder of another study is refused, and so is an
    /// existing folder without `resume`.
    pub fn open(dir: &Path, study: &Study, resume: bool) -> Result<Self, Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let lock = lock(dir)?;
        let study_path = dir.join(STUDY);
        match read_study(dir)? {
            None => write_atomic(&study_path, study.to_toml().as_bytes())?,
            Some(old) if old != *study => {
                return Err(Error::Results(format!(
                    "{} holds results of another study configuration ({}); choose a new --out folder",
                    dir.display(),
                    differences(&old, study)
                )))
            }
            Some(_) if !resume => {
                return Err(Error::Results(format!(
                    "{} already holds this study; pass --resume to run only its missing episodes, or choose a new --out folder",
                    dir.display()
                )))
            }
            Some(_) => {}
        }
        let episodes = dir.join(EPISODES);
        let (records, good_len) = read_records(&episodes)?;
        check_jobs(&episodes, study, &records)?;
        tracing::debug!(folder = %dir.display(), records = records.len(), "results folder opened");
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&episodes)
            .map_err(|e| Error::io(&episodes, e))?;
        // Cut off a torn last line so that the next record starts on its own line.
        file.set_len(good_len)
            .map_err(|e| Error::io(&episodes, e))?;
        Ok(ResultsDir {
            dir: dir.to_path_buf(),
            study: study.clone(),
            records,
            file,
            _lock: lock,
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The study.
    pub fn study(&self) -> &Study {
        &self.study
    }

    /// The records so far.
    pub fn records(&self) -> &[Value] {
        &self.records
    }

    /// The jobs already recorded.
    pub fn done(&self) -> std::collections::BTreeSet<Job> {
        self.records.iter().filter_map(job_of).collect()
    }

    /// Claims the folder for `shard`: a new folder remembers it; a folder made for
    /// another shard (a resubmitted task with another count, a whole-study run into
    /// a shard's folder) is refused with the shard it holds, so that no run mixes two
    /// slicings of one study. Folders from before the shard was kept take any.
    pub fn claim(&self, shard: crate::Shard) -> Result<(), Error> {
        let path = self.dir.join(SHARD);
        let this = format!("{}/{}", shard.index, shard.count);
        match std::fs::read_to_string(&path) {
            Ok(held) if held.trim() == this => Ok(()),
            Ok(held) => Err(Error::Results(format!(
                "{} holds shard {} of the study; resume it with --shard {}",
                self.dir.display(),
                held.trim(),
                held.trim()
            ))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                write_atomic(&path, format!("{this}\n").as_bytes())
            }
            Err(e) => Err(Error::io(&path, e)),
        }
    }

    /// The jobs of `shard` not yet recorded, in the study's order.
    pub fn pending(&self, shard: crate::Shard) -> Vec<Job> {
        let done = self.done();
        shard
            .select(self.study.jobs())
            .into_iter()
            .filter(|j| !done.contains(j))
            .collect()
    }

    /// Appends a record (it must carry its `job`) and syncs it to disk.
    pub fn append(&mut self, record: Value) -> Result<(), Error> {
        if job_of(&record).is_none() {
            return Err(Error::Results("a record without its job".into()));
        }
        let mut line = serde_json::to_string(&record).expect("JSON values serialise");
        line.push('\n');
        let path = self.dir.join(EPISODES);
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.sync_data())
            .map_err(|e| Error::io(&path, e))?;
        self.records.push(record);
        Ok(())
    }
}

/// Reads a results folder without opening it for writing: its study and records.
pub fn read(dir: &Path) -> Result<(Study, Vec<Value>), Error> {
    let study = read_study(dir)?.ok_or_else(|| {
        Error::Results(format!(
            "{} has no {STUDY}: not a results folder",
            dir.display()
        ))
    })?;
    let (jsonl, csv) = (dir.join(EPISODES), dir.join(EXPORT));
    if !jsonl.exists() && csv.exists() {
        return Ok((study, read_export(&csv)?));
    }
    let records = read_records(&jsonl)?.0;
    // A duplicate or foreign line would silently change a report's means.
    check_jobs(&jsonl, &study, &records)?;
    Ok((study, records))
}

/// Records rebuilt from a report's `episodes.csv` (method, layout, household,
/// success, replans, planning_time, execution_time, and where known the initial
/// belief's score: prior_room, prior_surface, prior_rank, surfaces, then the
/// distance driven, base_distance, in reports since session 18): enough for another
/// report.
fn read_export(path: &Path) -> Result<Vec<Value>, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        let bad = || {
            Error::Results(format!("{}:{}: expected method,layout,household,success,replans,planning_time,execution_time[,prior_room,prior_surface,prior_rank,surfaces[,base_distance]]", path.display(), k + 1))
        };
        let f: Vec<&str> = line.split(',').collect();
        let (&[method, layout, household, success, replans, planning, execution], rest) =
            (f.get(..7).ok_or_else(bad)?, f.get(7..).unwrap_or_default())
        else {
            return Err(bad());
        };
        let (prior, distance) = match rest {
            [p @ .., d] if rest.len() == 5 => (p, Some(*d)),
            _ => (rest, None),
        };
        let num = |s: &str| s.parse::<f64>().map_err(|_| bad());
        let mut record = serde_json::json!({
            "job": {"layout": layout, "problem": household.parse::<u64>().map_err(|_| bad())?, "method": method},
            "result": {
                "success": success == "true",
                "replans": num(replans)?,
                "planning_time": num(planning)?,
                "execution_time": num(execution)?,
            }
        });
        match prior {
            [] | ["", "", "", ""] => {}
            [room, surface, rank, surfaces] => {
                record["prior_score"] = serde_json::json!({
                    "room": num(room)?, "surface": num(surface)?, "rank": num(rank)?,
                    "surfaces": surfaces.parse::<u64>().map_err(|_| bad())?,
                });
            }
            _ => return Err(bad()),
        }
        if let Some(d) = distance.filter(|d| !d.is_empty()) {
            record["result"]["base_distance"] = serde_json::json!(num(d)?);
        }
        out.push(record);
    }
    Ok(out)
}

/// The job a record belongs to.
pub fn job_of(record: &Value) -> Option<Job> {
    serde_json::from_value(record.get("job")?.clone()).ok()
}

fn read_study(dir: &Path) -> Result<Option<Study>, Error> {
    let path = dir.join(STUDY);
    match std::fs::read_to_string(&path) {
        Ok(text) => Study::from_toml(&text, &path.display().to_string()).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io(&path, e)),
    }
}

/// The records of a file and the length of its whole lines.
fn read_records(path: &Path) -> Result<(Vec<Value>, u64), Error> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(e) => return Err(Error::io(path, e)),
    };
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut records = Vec::new();
    for (i, line) in bytes[..whole].split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let v: Value = serde_json::from_slice(line).map_err(|e| {
            Error::Results(format!("{}:{}: not a record: {e}", path.display(), i + 1))
        })?;
        records.push(v);
    }
    Ok((records, whole as u64))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

fn differences(a: &Study, b: &Study) -> String {
    let (ta, tb) = (a.to_toml(), b.to_toml());
    let la: Vec<&str> = ta.lines().collect();
    let diff: Vec<String> = tb
        .lines()
        .filter(|l| !la.contains(l))
        .map(|l| format!("now {l}"))
        .collect();
    if diff.is_empty() {
        "the same keys in another order".into()
    } else {
        diff.join(", ")
    }
}

/// What a merge found.
#[derive(Clone, Debug, PartialEq)]
pub struct MergeSummary {
    /// Records written.
    pub records: usize,
    /// Jobs of the study with no record in any input.
    pub missing: Vec<Job>,
}

/// Combines the results folders `inputs` (shards of one study) into `out`. Refuses
/// inputs of different studies and jobs recorded twice; reports the jobs missing.
pub fn merge(out: &Path, inputs: &[PathBuf]) -> Result<MergeSummary, Error> {
    let mut study: Option<Study> = None;
    let mut by_job: BTreeMap<Job, (Value, PathBuf)> = BTreeMap::new();
    let mut duplicates = Vec::new();
    for dir in inputs {
        let (s, records) = read(dir)?;
        match &study {
            Some(first) if *first != s => {
                return Err(Error::Results(format!(
                    "{} is a shard of another study ({})",
                    dir.display(),
                    differences(first, &s)
                )))
            }
            _ => study = Some(s),
        }
        for r in records {
            let job = job_of(&r).ok_or_else(|| {
                Error::Results(format!("{}: a record without its job", dir.display()))
            })?;
            if let Some((_, first)) = by_job.get(&job) {
                duplicates.push(format!(
                    "{} {} {} in {} and {}",
                    job.layout,
                    job.problem,
                    job.method,
                    first.display(),
                    dir.display()
                ));
                continue;
            }
            by_job.insert(job, (r, dir.clone()));
        }
    }
    let study = study.ok_or_else(|| Error::Config("nothing to merge".into()))?;
    if !duplicates.is_empty() {
        return Err(Error::Results(format!(
            "jobs recorded more than once:\n  {}",
            duplicates.join("\n  ")
        )));
    }
    if out.join(EPISODES).exists() {
        return Err(Error::Results(format!(
            "{} already holds results; merge into a new folder",
            out.display()
        )));
    }
    let mut dest = ResultsDir::open(out, &study, false)?;
    let missing = study
        .jobs()
        .into_iter()
        .filter(|j| !by_job.contains_key(j))
        .collect();
    let records = by_job.len();
    for (_, (r, _)) in by_job {
        dest.append(r)?;
    }
    Ok(MergeSummary { records, missing })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn study() -> Study {
        Study {
            problems: 2,
            layouts: vec!["4/8".into()],
            methods: vec!["baseline".into()],
            ..Study::paper()
        }
    }

    fn record(problem: u64) -> Value {
        json!({"job": {"layout": "4/8", "problem": problem, "method": "baseline"},
               "result": {"success": true, "replans": problem}})
    }

    #[test]
    fn a_torn_last_line_is_ignored_and_cut_off_on_resume() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ResultsDir::open(dir.path(), &study(), false).unwrap();
        r.append(record(0)).unwrap();
        drop(r);
        let path = dir.path().join(EPISODES);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(br#"{"job": {"layout": "4/8", "prob"#).unwrap();
        drop(f);
        assert_eq!(read(dir.path()).unwrap().1.len(), 1);
        let mut r = ResultsDir::open(dir.path(), &study(), true).unwrap();
        assert_eq!(r.done().len(), 1);
        r.append(record(1)).unwrap();
        let (_, records) = read(dir.path()).unwrap();
        assert_eq!(records, vec![record(0), record(1)]);
    }

    #[test]
    fn another_study_or_a_second_run_without_resume_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        ResultsDir::open(dir.path(), &study(), false).unwrap();
        let err = ResultsDir::open(dir.path(), &study(), false).err().unwrap();
        assert!(err.to_string().contains("--resume"), "{err}");
        let other = Study {
            problems: 3,
            ..study()
        };
        let err = ResultsDir::open(dir.path(), &other, true).err().unwrap();
        assert!(err.to_string().contains("problems = 3"), "{err}");
    }

    #[test]
    fn a_second_writer_duplicates_and_foreign_records_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut first = ResultsDir::open(dir.path(), &study(), false).unwrap();
        let err = ResultsDir::open(dir.path(), &study(), true).err().unwrap();
        assert!(
            err.to_string().contains("another cocotamp experiment"),
            "{err}"
        );
        first.append(record(0)).unwrap();
        drop(first);
        let path = dir.path().join(EPISODES);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        writeln!(f, "{}", record(0)).unwrap();
        drop(f);
        let err = ResultsDir::open(dir.path(), &study(), true).err().unwrap();
        assert!(err.to_string().contains("recorded twice"), "{err}");
        std::fs::write(&path, format!("{}\n", record(7))).unwrap();
        let err = ResultsDir::open(dir.path(), &study(), true).err().unwrap();
        assert!(err.to_string().contains("not a job"), "{err}");
    }

    #[test]
    fn corruption_in_the_middle_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        ResultsDir::open(dir.path(), &study(), false).unwrap();
        std::fs::write(dir.path().join(EPISODES), "{\"job\"\n{}\n").unwrap();
        let err = read(dir.path()).err().unwrap();
        assert!(err.to_string().contains("episodes.jsonl:1"), "{err}");
    }

    #[test]
    fn merge_combines_shards_and_finds_duplicates_and_gaps() {
        let root = tempfile::tempdir().unwrap();
        let (a, b) = (root.path().join("a"), root.path().join("b"));
        ResultsDir::open(&a, &study(), false)
            .unwrap()
            .append(record(0))
            .unwrap();
        let mut rb = ResultsDir::open(&b, &study(), false).unwrap();
        let s = merge(&root.path().join("m"), &[a.clone(), b.clone()]).unwrap();
        assert_eq!(s.records, 1);
        assert_eq!(s.missing.len(), 1);
        assert_eq!(s.missing[0].problem, 1);
        rb.append(record(0)).unwrap();
        let err = merge(&root.path().join("m2"), &[a, b]).err().unwrap();
        assert!(err.to_string().contains("more than once"), "{err}");
    }

    #[test]
    fn a_folder_keeps_the_shard_it_was_made_for() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("s");
        let half = crate::Shard::parse("0/2").unwrap();
        {
            let r = ResultsDir::open(&dir, &study(), false).unwrap();
            r.claim(half).unwrap();
        }
        let r = ResultsDir::open(&dir, &study(), true).unwrap();
        r.claim(half).unwrap();
        for other in [crate::Shard::ALL, crate::Shard::parse("0/3").unwrap()] {
            let e = r.claim(other).unwrap_err().to_string();
            assert!(
                e.contains("holds shard 0/2") && e.contains("--shard 0/2"),
                "{e}"
            );
        }
    }
}
