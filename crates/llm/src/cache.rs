//! A persistent answer cache in SQLite: every answer keyed by backend and model
//! (the model id includes the file's SHA-256), the kind of query, the prompt and the
//! decoding parameters. WAL journaling with synchronous commits makes it safe for
//! several processes at once and leaves it intact after a crash mid-write (a killed
//! writer loses at most the answer it was writing); an offline mode replays answers
//! and errors on anything not cached.

use crate::{Chat, Embedder, Generation, LanguageModel, LlmError};
use rusqlite::{params, Connection, OptionalExtension};
use serde::{de::DeserializeOwned, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Stores an answer unless its key has one (the first one stored wins).
const INSERT: &str =
    "INSERT OR IGNORE INTO answers (key, model, kind, request, response) VALUES (?1, ?2, ?3, ?4, ?5)";

/// Replaces an invalid stored answer.
const REPLACE: &str =
    "INSERT OR REPLACE INTO answers (key, model, kind, request, response) VALUES (?1, ?2, ?3, ?4, ?5)";

/// The first line of an answers export.
const EXPORT_HEADER: &str = "# cocotamp answers v1: key\tmodel\tkind\tresponse";

/// The answer stored for a key.
const ANSWER: &str = "SELECT response FROM answers WHERE key = ?1";

/// The answer cache.
pub struct AnswerCache {
    conn: Connection,
    path: PathBuf,
}

impl AnswerCache {
    /// Opens (creating if needed) the cache at `path`.
    pub fn open(path: &Path) -> Result<AnswerCache, LlmError> {
        let err = |e: rusqlite::Error| LlmError::Cache {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| LlmError::Cache {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        }
        let conn = Connection::open(path).map_err(err)?;
        conn.busy_timeout(Duration::from_secs(30)).map_err(err)?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(err)?;
        conn.pragma_update(None, "synchronous", "FULL")
            .map_err(err)?;
        conn.execute_batch(
            "CREATE TABLE IF NOT EXISTS answers (
                key TEXT PRIMARY KEY,
                model TEXT NOT NULL,
                kind TEXT NOT NULL,
                request TEXT NOT NULL,
                response TEXT NOT NULL
            )",
        )
        .map_err(err)?;
        Ok(AnswerCache {
            conn,
            path: path.to_path_buf(),
        })
    }

    fn err(&self, message: impl ToString) -> LlmError {
        LlmError::Cache {
            path: self.path.display().to_string(),
            message: message.to_string(),
        }
    }

    /// The key of a query: SHA-256 over model, kind and request.
    pub fn key(model: &str, kind: &str, request: &str) -> String {
        let mut h = Sha256::new();
        for part in [model, kind, request] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part.as_bytes());
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The cached answer, if any.
    pub fn get<T: DeserializeOwned>(&self, key: &str) -> Result<Option<T>, LlmError> {
        let text: Option<String> = self
            .conn
            .query_row(ANSWER, params![key], |r| r.get(0))
            .optional()
            .map_err(|e| self.err(e))?;
        tracing::trace!(key, hit = text.is_some(), "answer cache");
        text.map(|t| serde_json::from_str(&t).map_err(|e| self.err(format!("entry {key}: {e}"))))
            .transpose()
    }

    /// Stores an answer (the first one stored for a key wins).
    pub fn put<T: Serialize>(
        &self,
        key: &str,
        model: &str,
        kind: &str,
        request: &str,
        answer: &T,
    ) -> Result<(), LlmError> {
        self.write(INSERT, [key, model, kind, request], answer)
    }

    /// Stores an answer in place of the one stored for its key.
    fn replace<T: Serialize>(&self, row: [&str; 4], answer: &T) -> Result<(), LlmError> {
        self.write(REPLACE, row, answer)
    }

    fn write<T: Serialize>(&self, sql: &str, row: [&str; 4], answer: &T) -> Result<(), LlmError> {
        let response = serde_json::to_string(answer).map_err(|e| self.err(e))?;
        let [key, model, kind, request] = row;
        self.conn
            .execute(sql, params![key, model, kind, request, response])
            .map_err(|e| self.err(e))?;
        Ok(())
    }

    /// Number of cached answers.
    pub fn len(&self) -> Result<usize, LlmError> {
        self.conn
            .query_row("SELECT COUNT(*) FROM answers", [], |r| r.get::<_, i64>(0))
            .map(|n| n as usize)
            .map_err(|e| self.err(e))
    }

    /// Whether the cache is empty.
    pub fn is_empty(&self) -> Result<bool, LlmError> {
        Ok(self.len()? == 0)
    }

    /// Adds the answers of the cache at `other` that this one lacks (a cluster task's
    /// own copy, say). An answer both have stays as it is here; the count of those
    /// whose responses differ is returned too, and is 0 when both caches come from
    /// the same models, since their answers are deterministic.
    pub fn absorb(&self, other: &Path) -> Result<Absorbed, LlmError> {
        let theirs = |message: String| LlmError::Cache {
            path: other.display().to_string(),
            message,
        };
        if !other.is_file() {
            return Err(theirs("no such cache file".into()));
        }
        let err = |e: rusqlite::Error| theirs(e.to_string());
        let src = Connection::open_with_flags(other, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .map_err(err)?;
        src.busy_timeout(Duration::from_secs(30)).map_err(err)?;
        let mut rows = src
            .prepare("SELECT key, model, kind, request, response FROM answers")
            .map_err(err)?;
        let mut seen = Absorbed::default();
        let tx = self.conn.unchecked_transaction().map_err(|e| self.err(e))?;
        let mut insert = tx.prepare(INSERT).map_err(|e| self.err(e))?;
        let mut ours = tx.prepare(ANSWER).map_err(|e| self.err(e))?;
        let answers = rows
            .query_map([], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?))
            })
            .map_err(err)?;
        for row in answers {
            let (key, model, kind, request, response): (String, String, String, String, String) =
                row.map_err(err)?;
            let added = insert
                .execute(params![key, model, kind, request, response])
                .map_err(|e| self.err(e))?;
            if added == 1 {
                seen.added += 1;
                continue;
            }
            seen.known += 1;
            let here: String = ours
                .query_row(params![key], |r| r.get(0))
                .map_err(|e| self.err(e))?;
            seen.differing += usize::from(here != response);
        }
        drop((insert, ours));
        tx.commit().map_err(|e| self.err(e))?;
        Ok(seen)
    }

    /// Writes the answers, except those of the `skip` kinds, in the compact form
    /// [`AnswerCache::import`] reads: a header line, then one line per answer,
    /// `key<TAB>model<TAB>kind<TAB>response` sorted by key, without the prompts
    /// (the key is their hash). Returns the count written.
    pub fn export(&self, out: &mut dyn std::io::Write, skip: &[&str]) -> Result<usize, LlmError> {
        let mut rows = self
            .conn
            .prepare("SELECT key, model, kind, response FROM answers ORDER BY key")
            .map_err(|e| self.err(e))?;
        let answers = rows
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
            .map_err(|e| self.err(e))?;
        let io = |e: std::io::Error| self.err(e);
        writeln!(out, "{EXPORT_HEADER}").map_err(io)?;
        let mut n = 0;
        for row in answers {
            let (key, model, kind, response): (String, String, String, String) =
                row.map_err(|e| self.err(e))?;
            if skip.contains(&kind.as_str()) {
                continue;
            }
            writeln!(out, "{key}\t{model}\t{kind}\t{response}").map_err(io)?;
            n += 1;
        }
        Ok(n)
    }

    /// Adds the answers of an export's `text` (read from `file`, named in errors)
    /// that this cache lacks, as [`AnswerCache::absorb`] does; nothing is added if
    /// any line is malformed.
    pub fn import(&self, text: &str, file: &str) -> Result<Absorbed, LlmError> {
        let bad = |line: usize, why: &str| LlmError::Cache {
            path: format!("{file}:{line}"),
            message: why.to_string(),
        };
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, h)) if h == EXPORT_HEADER => {}
            _ => return Err(bad(1, "not an answers export (its first line differs)")),
        }
        let mut parsed = Vec::new();
        for (i, line) in lines {
            let f: Vec<&str> = line.splitn(4, '\t').collect();
            let [key, model, kind, response] = f[..] else {
                return Err(bad(i + 1, "expected key, model, kind and response"));
            };
            if key.len() != 64 || !key.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(bad(i + 1, "the key is not a SHA-256 in hex"));
            }
            if serde_json::from_str::<serde_json::Value>(response).is_err() {
                return Err(bad(i + 1, "the response is not JSON"));
            }
            parsed.push((key, model, kind, response));
        }
        let mut seen = Absorbed::default();
        let tx = self.conn.unchecked_transaction().map_err(|e| self.err(e))?;
        let mut insert = tx.prepare(INSERT).map_err(|e| self.err(e))?;
        let mut ours = tx.prepare(ANSWER).map_err(|e| self.err(e))?;
        for (key, model, kind, response) in parsed {
            let added = insert
                .execute(params![key, model, kind, "", response])
                .map_err(|e| self.err(e))?;
            if added == 1 {
                seen.added += 1;
                continue;
            }
            seen.known += 1;
            let here: String = ours
                .query_row(params![key], |r| r.get(0))
                .map_err(|e| self.err(e))?;
            seen.differing += usize::from(here != response);
        }
        drop((insert, ours));
        tx.commit().map_err(|e| self.err(e))?;
        Ok(seen)
    }

    /// SQLite's integrity check ("ok" when sound).
    pub fn integrity(&self) -> Result<String, LlmError> {
        self.conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .map_err(|e| self.err(e))
    }
}

/// What [`AnswerCache::absorb`] found in the other cache.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Absorbed {
    /// Answers this cache lacked, now added.
    pub added: usize,
    /// Answers it had already.
    pub known: usize,
    /// Of those, how many had another response (kept as they were here).
    pub differing: usize,
}

/// A model whose answers go through an [`AnswerCache`]. With `offline`, answers not
/// in the cache are errors instead of queries.
pub struct Cached<M> {
    inner: Option<M>,
    model_id: String,
    cache: AnswerCache,
}

impl<M> Cached<M> {
    /// Wraps `inner`.
    pub fn new(inner: M, model_id: String, cache: AnswerCache) -> Cached<M> {
        Cached {
            inner: Some(inner),
            model_id,
            cache,
        }
    }

    /// Replays `model_id`'s cached answers only.
    pub fn offline(model_id: String, cache: AnswerCache) -> Cached<M> {
        Cached {
            inner: None,
            model_id,
            cache,
        }
    }

    /// The cache.
    pub fn cache(&self) -> &AnswerCache {
        &self.cache
    }

    /// The answer to `query`: from the cache when it holds a valid one, else from
    /// the model (checked by `check` before it is stored). A stored answer that no
    /// longer reads or passes `check` (written by an older version, or edited) is
    /// asked again and replaced; offline it is an error naming it.
    fn through<Q: Serialize, T: Serialize + DeserializeOwned>(
        &mut self,
        kind: &str,
        query: &Q,
        check: impl Fn(&T) -> Result<(), String>,
        ask: impl FnOnce(&mut M) -> Result<T, LlmError>,
    ) -> Result<T, LlmError> {
        let request = serde_json::to_string(query).map_err(|e| self.cache.err(e))?;
        let key = AnswerCache::key(&self.model_id, kind, &request);
        let bad = |message: String| LlmError::BadAnswer {
            prompt_id: key[..16].to_string(),
            message,
        };
        let mut stale = None;
        if let Some(hit) = self.cache.get::<serde_json::Value>(&key)? {
            match serde_json::from_value::<T>(hit)
                .map_err(|e| e.to_string())
                .and_then(|t| check(&t).map(|()| t))
            {
                Ok(t) => return Ok(t),
                Err(why) => stale = Some(why),
            }
        }
        let Some(inner) = self.inner.as_mut() else {
            return Err(bad(match stale {
                Some(why) => format!(
                    "the cache's answer ({kind}) is invalid: {why}; run once online to replace it"
                ),
                None => format!("not in the cache and the cache is offline ({kind})"),
            }));
        };
        let answer = ask(inner)?;
        check(&answer)
            .map_err(|why| bad(format!("the model's answer ({kind}) is invalid: {why}")))?;
        let row = [key.as_str(), &self.model_id, kind, &request];
        match stale {
            Some(_) => self.cache.replace(row, &answer)?,
            None => self.cache.put(row[0], row[1], kind, &request, &answer)?,
        }
        Ok(answer)
    }
}

impl<M: LanguageModel> LanguageModel for Cached<M> {
    fn model_id(&self) -> String {
        self.model_id.clone()
    }

    fn next_token_logprobs(
        &mut self,
        chat: &Chat,
        candidates: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        let check = |v: &Vec<f64>| logprobs(v, candidates.len());
        self.through("next_token", &(chat, candidates), check, |m| {
            m.next_token_logprobs(chat, candidates).map(floored)
        })
    }

    fn continuation_logprobs(
        &mut self,
        chat: &Chat,
        continuations: &[String],
    ) -> Result<Vec<f64>, LlmError> {
        let check = |v: &Vec<f64>| logprobs(v, continuations.len());
        self.through("continuation", &(chat, continuations), check, |m| {
            m.continuation_logprobs(chat, continuations).map(floored)
        })
    }

    fn generate(&mut self, chat: &Chat, params: &Generation) -> Result<String, LlmError> {
        self.through(
            "generate",
            &(chat, params),
            |_| Ok(()),
            |m| m.generate(chat, params),
        )
    }
}

/// An embedder whose answers go through an [`AnswerCache`].
pub struct CachedEmbedder<E> {
    inner: Cached<E>,
}

impl<E> CachedEmbedder<E> {
    /// Wraps `inner`.
    pub fn new(inner: E, model_id: String, cache: AnswerCache) -> CachedEmbedder<E> {
        CachedEmbedder {
            inner: Cached::new(inner, model_id, cache),
        }
    }
}

impl<E: Embedder> Embedder for CachedEmbedder<E> {
    fn model_id(&self) -> String {
        self.inner.model_id.clone()
    }

    fn embed(&mut self, texts: &[String]) -> Result<Vec<Vec<f32>>, LlmError> {
        texts
            .iter()
            .map(|t| {
                self.inner.through(
                    "embed",
                    t,
                    |v: &Vec<f32>| embedding(v),
                    |e| Ok(e.embed(std::slice::from_ref(t))?.remove(0)),
                )
            })
            .collect()
    }
}

/// The log-probability stored for an impossible option: JSON has no −∞, and
/// exp of it is 0 as of −∞.
pub const LOGPROB_FLOOR: f64 = -1e300;

/// −∞ (an option a server did not list) as [`LOGPROB_FLOOR`].
fn floored(v: Vec<f64>) -> Vec<f64> {
    v.into_iter()
        .map(|x| {
            if x == f64::NEG_INFINITY {
                LOGPROB_FLOOR
            } else {
                x
            }
        })
        .collect()
}

/// One log-probability per option, each finite and at most 0 (a rounding of 1e-6
/// above it is allowed).
fn logprobs(v: &[f64], options: usize) -> Result<(), String> {
    if v.len() != options {
        return Err(format!(
            "{} log-probabilities for {options} options",
            v.len()
        ));
    }
    match v.iter().find(|x| !x.is_finite() || **x > 1e-6) {
        Some(x) => Err(format!("{x} is not a log-probability")),
        None => Ok(()),
    }
}

/// A non-empty vector of finite numbers.
fn embedding(v: &[f32]) -> Result<(), String> {
    if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
        return Err("an embedding must be a non-empty vector of finite numbers".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model that counts its calls (a fake inside a unit test of the cache).
    struct Counting(usize);

    impl LanguageModel for Counting {
        fn model_id(&self) -> String {
            "counting".into()
        }
        fn next_token_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            self.0 += 1;
            Ok(c.iter().map(|s| -(s.len() as f64) / 3.0).collect())
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            self.0 += 1;
            Ok(vec![-0.1; c.len()])
        }
        fn generate(&mut self, chat: &Chat, _: &Generation) -> Result<String, LlmError> {
            self.0 += 1;
            Ok(chat.user.to_uppercase())
        }
    }

    #[test]
    fn an_export_without_prompts_replays_offline_in_a_fresh_cache() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = Cached::new(
            Counting(0),
            "counting".into(),
            AnswerCache::open(&dir.path().join("a.sqlite")).unwrap(),
        );
        let chat = Chat::user("where is the kettle");
        let c = vec!["A".to_string(), "B".to_string()];
        let asked = m.next_token_logprobs(&chat, &c).unwrap();
        let said = m.generate(&chat, &Generation::default()).unwrap();
        let mut out = Vec::new();
        assert_eq!(m.cache().export(&mut out, &["generate"]).unwrap(), 1);
        let text = String::from_utf8(out).unwrap();
        assert!(!text.contains("kettle"), "no prompts: {text}");
        let fresh = AnswerCache::open(&dir.path().join("b.sqlite")).unwrap();
        assert_eq!(fresh.import(&text, "answers.tsv").unwrap().added, 1);
        assert_eq!(fresh.import(&text, "answers.tsv").unwrap().known, 1);
        let mut offline = Cached::<Counting>::offline("counting".into(), fresh);
        let replayed = offline.next_token_logprobs(&chat, &c).unwrap();
        assert_eq!(
            replayed.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            asked.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        // The skipped kind is not there, and says so.
        assert!(offline.generate(&chat, &Generation::default()).is_err());
        assert!(!said.is_empty());
        // A malformed export adds nothing and names its line.
        let broken = format!("{text}{}\tcounting\tgenerate\tnot json\n", "a".repeat(64));
        let err = AnswerCache::open(&dir.path().join("c.sqlite"))
            .unwrap()
            .import(&broken, "answers.tsv")
            .unwrap_err();
        assert!(err.to_string().contains("answers.tsv:3"), "{err}");
    }

    #[test]
    fn answers_are_cached_bit_exactly_and_replayed_offline() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cache.sqlite");
        let mut m = Cached::new(
            Counting(0),
            "counting".into(),
            AnswerCache::open(&path).unwrap(),
        );
        let chat = Chat::user("where is the toaster");
        let c = vec!["A".to_string(), "BB".to_string()];
        let first = m.next_token_logprobs(&chat, &c).unwrap();
        let again = m.next_token_logprobs(&chat, &c).unwrap();
        assert_eq!(first, again);
        assert_eq!(first[1].to_bits(), (-2.0f64 / 3.0).to_bits());
        assert_eq!(m.inner.as_ref().unwrap().0, 1);
        m.generate(&chat, &Generation::default()).unwrap();
        m.generate(
            &chat,
            &Generation {
                seed: 1,
                ..Generation::default()
            },
        )
        .unwrap();
        assert_eq!(
            m.inner.as_ref().unwrap().0,
            3,
            "decoding parameters are part of the key"
        );
        drop(m);
        let mut off: Cached<Counting> =
            Cached::offline("counting".into(), AnswerCache::open(&path).unwrap());
        assert_eq!(off.next_token_logprobs(&chat, &c).unwrap(), first);
        let miss = off
            .next_token_logprobs(&Chat::user("other"), &c)
            .unwrap_err();
        assert!(miss.to_string().contains("not in the cache"), "{miss}");
        assert_eq!(off.cache().len().unwrap(), 3);
    }

    /// A model whose answers are not log-probabilities where asked about "bad".
    struct Odd;

    impl LanguageModel for Odd {
        fn model_id(&self) -> String {
            "odd".into()
        }
        fn next_token_logprobs(&mut self, chat: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            let x = if chat.user == "bad" {
                1e308
            } else {
                f64::NEG_INFINITY
            };
            Ok(vec![x; c.len()])
        }
        fn continuation_logprobs(&mut self, _: &Chat, c: &[String]) -> Result<Vec<f64>, LlmError> {
            Ok(vec![-1.0; c.len() + 1])
        }
        fn generate(&mut self, _: &Chat, _: &Generation) -> Result<String, LlmError> {
            Ok(String::new())
        }
    }

    #[test]
    fn invalid_answers_are_never_stored_and_poisoned_rows_are_asked_again() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cache.sqlite");
        let mut m = Cached::new(Odd, "odd".into(), AnswerCache::open(&path).unwrap());
        let c = vec!["A".to_string(), "B".to_string()];
        // An option a server did not list (−∞) is stored as the floor and replays.
        let unlisted = m.next_token_logprobs(&Chat::user("ok"), &c).unwrap();
        assert_eq!(unlisted, [LOGPROB_FLOOR; 2]);
        let bad = m.next_token_logprobs(&Chat::user("bad"), &c).unwrap_err();
        assert!(bad.to_string().contains("not a log-probability"), "{bad}");
        let short = m.continuation_logprobs(&Chat::user("x"), &c).unwrap_err();
        assert!(
            short.to_string().contains("3 log-probabilities for 2"),
            "{short}"
        );
        assert_eq!(m.cache().len().unwrap(), 1, "nothing invalid was stored");
        // Rows written by older versions or by hand: null, too short, above 0.
        let mut online = Cached::new(
            Counting(0),
            "counting".into(),
            AnswerCache::open(&path).unwrap(),
        );
        for (i, row) in [
            serde_json::json!([null, -0.5]),
            serde_json::json!([-0.5]),
            serde_json::json!([1e300, -1.0]),
        ]
        .iter()
        .enumerate()
        {
            let chat = Chat::user(format!("poisoned {i}"));
            let request = serde_json::to_string(&(&chat, &c)).unwrap();
            let key = AnswerCache::key("counting", "next_token", &request);
            online
                .cache()
                .put(&key, "counting", "next_token", &request, row)
                .unwrap();
            let mut offline =
                Cached::<Counting>::offline("counting".into(), AnswerCache::open(&path).unwrap());
            let err = offline.next_token_logprobs(&chat, &c).unwrap_err();
            assert!(err.to_string().contains("is invalid"), "{err}");
            let fixed = online.next_token_logprobs(&chat, &c).unwrap();
            assert_eq!(fixed, [-1.0 / 3.0; 2]);
            assert_eq!(
                offline.next_token_logprobs(&chat, &c).unwrap(),
                fixed,
                "replaced"
            );
        }
    }

    #[test]
    fn absorbing_another_cache_adds_what_is_missing_and_counts_differences() {
        let dir = tempfile::tempdir().unwrap();
        let (main, task) = (
            dir.path().join("main.sqlite"),
            dir.path().join("task.sqlite"),
        );
        let ours = AnswerCache::open(&main).unwrap();
        ours.put("k1", "m", "mcqa", "q1", &vec![0.5]).unwrap();
        ours.put("k2", "m", "mcqa", "q2", &vec![0.25]).unwrap();
        let theirs = AnswerCache::open(&task).unwrap();
        theirs.put("k1", "m", "mcqa", "q1", &vec![0.5]).unwrap();
        theirs.put("k2", "m", "mcqa", "q2", &vec![0.75]).unwrap();
        theirs.put("k3", "m", "lgbu", "q3", &vec![1.0]).unwrap();
        let seen = ours.absorb(&task).unwrap();
        assert_eq!(
            seen,
            Absorbed {
                added: 1,
                known: 2,
                differing: 1
            }
        );
        assert_eq!(ours.len().unwrap(), 3);
        assert_eq!(ours.get::<Vec<f64>>("k3").unwrap(), Some(vec![1.0]));
        assert_eq!(
            ours.get::<Vec<f64>>("k2").unwrap(),
            Some(vec![0.25]),
            "ours kept"
        );
        assert_eq!(ours.absorb(&task).unwrap().added, 0, "nothing twice");
        let missing = ours.absorb(&dir.path().join("none.sqlite")).unwrap_err();
        assert!(
            missing.to_string().contains("no such cache file"),
            "{missing}"
        );
    }
}
