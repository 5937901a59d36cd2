//! Streams implemented by another program (any language), which answers one JSON line
//! per call on its standard output for each request line on its standard input:
//!
//! ```text
//! → {"stream": "sample-pose", "inputs": ["b1", [0.5, 0.2]], "call": 0}
//! ← {"outputs": [[[0.1, 0.3]]], "done": false}
//! → {"function": "distance", "inputs": [[0, 0], [3, 4]]}
//! ← {"value": 5.0}
//! → {"predicate": "collision-free", "inputs": ["q1", "t2"]}
//! ← {"value": true}
//! ```
//!
//! `call` counts the calls for one stream and input tuple from 0 (a generator answers
//! its next batch); `outputs` lists output tuples (none: the call failed), `done: true`
//! says that no later call for these inputs yields more (the default for streams with
//! no outputs, tests, whose `[[]]` certifies and `[]` refutes). `{"error": "..."}`
//! fails one call and the planner carries on. JSON strings are objects by name (the
//! problem's objects are strings); anything else is an opaque value, compared by its
//! JSON text. No reply within the time limit, a line that is not JSON or a program that
//! exits stops every later call; [`External::failure`] says why.

use crate::bindings::StreamMap;
use crate::sampler::{Fluents, Generator, Outputs, StreamImpl};
use crate::value::Value;
use serde_json::{json, Value as Json};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Longest reply line read (bytes); a longer one stops the program.
const MAX_LINE: u64 = 16 << 20;

/// A JSON value that is not a string, as a stream value (equal when its text is).
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct JsonValue(pub String);

impl std::fmt::Debug for JsonValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The program could not be started.
#[derive(Debug, thiserror::Error)]
#[error("cannot start the stream program `{command}`: {reason}")]
pub struct SpawnError {
    /// The command line.
    pub command: String,
    /// Why.
    pub reason: String,
}

struct Process {
    child: Child,
    stdin: ChildStdin,
    replies: Receiver<Result<String, String>>,
    timeout: Duration,
    command: String,
    failure: Option<String>,
}

/// A running stream program, shared by every stream bound to it.
#[derive(Clone)]
pub struct External(Arc<Mutex<Process>>);

impl External {
    /// Starts `command` (program and arguments); each reply must come within `timeout`.
    pub fn spawn(command: &[String], timeout: Duration) -> Result<Self, SpawnError> {
        let shown = command.join(" ");
        let fail = |reason: String| SpawnError {
            command: shown.clone(),
            reason,
        };
        let (program, args) = command
            .split_first()
            .ok_or_else(|| fail("no command".into()))?;
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| fail(e.to_string()))?;
        let stdin = child
            .stdin
            .take()
            .ok_or_else(|| fail("no standard input".into()))?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| fail("no standard output".into()))?;
        let (tx, replies) = mpsc::channel();
        std::thread::spawn(move || read_lines(stdout, tx));
        Ok(External(Arc::new(Mutex::new(Process {
            child,
            stdin,
            replies,
            timeout,
            command: shown,
            failure: None,
        }))))
    }

    /// Why the program stopped answering, if it did.
    pub fn failure(&self) -> Option<String> {
        self.lock().failure.clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Process> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Sends one request and reads its reply; `Err` fails this call.
    fn call(&self, request: &Json) -> Result<Json, String> {
        let mut p = self.lock();
        if let Some(f) = &p.failure {
            return Err(f.clone());
        }
        let reply = p.exchange(request).inspect_err(|e| p.fail(e.clone()))?;
        match reply.get("error") {
            Some(e) => Err(format!(
                "the stream program: {}",
                e.as_str().unwrap_or(&e.to_string())
            )),
            None => Ok(reply),
        }
    }

    /// A map binding every stream, function and predicate of `file` to the program.
    pub fn map(&self, file: &pddl::StreamFile) -> StreamMap {
        let mut map = StreamMap::new();
        for s in &file.streams {
            let imp = ExternalStream {
                program: self.clone(),
                name: s.name.clone(),
                arity: (s.inputs.len(), s.outputs.len()),
            };
            map = map.stream(&s.name, Box::new(imp));
        }
        for f in &file.functions {
            let (program, name) = (self.clone(), f.name.clone());
            map = map.function(&f.name, move |inputs| program.function(&name, inputs));
        }
        for q in &file.predicates {
            let (program, name) = (self.clone(), q.name.clone());
            map = map.predicate(&q.name, move |inputs| program.predicate(&name, inputs));
        }
        map
    }

    /// A cost function's value; a failed call costs infinity.
    fn function(&self, name: &str, inputs: &[Value]) -> f64 {
        self.value("function", name, inputs, "number", Json::as_f64)
            .unwrap_or(f64::INFINITY)
    }

    /// An external predicate's truth; a failed call is false.
    fn predicate(&self, name: &str, inputs: &[Value]) -> bool {
        self.value("predicate", name, inputs, "boolean", Json::as_bool)
            .unwrap_or(false)
    }

    /// The reply's `value` to a `kind` request; a reply without a `what` value stops
    /// the program (a malformed reply), a failed call is `None`.
    fn value<T>(
        &self,
        kind: &str,
        name: &str,
        inputs: &[Value],
        what: &str,
        read: fn(&Json) -> Option<T>,
    ) -> Option<T> {
        let reply = self
            .call(&json!({kind: name, "inputs": to_json(inputs)}))
            .ok()?;
        let v = reply.get("value").and_then(read);
        if v.is_none() {
            self.lock()
                .fail(format!("{kind} `{name}`: the reply has no {what} `value`"));
        }
        v
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Process {
    /// Records why the program stopped (the first reason only) and ends it.
    fn fail(&mut self, why: String) {
        if self.failure.is_none() {
            self.failure = Some(why);
        }
        let _ = self.child.kill();
    }

    fn exchange(&mut self, request: &Json) -> Result<Json, String> {
        let line = format!("{request}\n");
        if let Err(e) = self
            .stdin
            .write_all(line.as_bytes())
            .and_then(|_| self.stdin.flush())
        {
            return Err(self.ended(&format!("cannot write to it: {e}")));
        }
        match self.replies.recv_timeout(self.timeout) {
            Ok(Ok(text)) => serde_json::from_str(&text).map_err(|e| {
                let shown: String = text.chars().take(120).collect();
                format!(
                    "`{}` answered a line that is not JSON ({e}): {shown}",
                    self.command
                )
            }),
            Ok(Err(e)) => Err(format!("`{}`: {e}", self.command)),
            Err(RecvTimeoutError::Timeout) => Err(format!(
                "`{}` did not answer {request} within {:?}",
                self.command, self.timeout
            )),
            Err(RecvTimeoutError::Disconnected) => Err(self.ended("no reply")),
        }
    }

    fn ended(&mut self, what: &str) -> String {
        let status = self.child.wait().map(|s| s.to_string()).unwrap_or_default();
        format!("`{}` ended ({status}): {what}", self.command)
    }
}

/// Sends the program's output lines, each at most `MAX_LINE` bytes, until it closes.
fn read_lines(stdout: impl Read, tx: mpsc::Sender<Result<String, String>>) {
    let mut reader = BufReader::new(stdout);
    loop {
        let mut buf = Vec::new();
        match (&mut reader).take(MAX_LINE + 1).read_until(b'\n', &mut buf) {
            Ok(0) => return,
            Ok(_) if buf.len() as u64 > MAX_LINE => {
                let _ = tx.send(Err(format!("a reply longer than {MAX_LINE} bytes")));
                return;
            }
            Ok(_) => {
                let text = String::from_utf8_lossy(&buf).trim().to_string();
                if !text.is_empty() && tx.send(Ok(text)).is_err() {
                    return;
                }
            }
            Err(e) => {
                let _ = tx.send(Err(e.to_string()));
                return;
            }
        }
    }
}

/// Values as JSON: object names and strings as strings, JSON values as themselves,
/// numbers as numbers, anything else by its debug text.
fn to_json(values: &[Value]) -> Json {
    Json::Array(values.iter().map(value_json).collect())
}

fn value_json(v: &Value) -> Json {
    if let Some(s) = v.get::<String>() {
        return Json::String(s.clone());
    }
    if let Some(j) = v.get::<JsonValue>() {
        return serde_json::from_str(&j.0).unwrap_or(Json::Null);
    }
    if let Some(&i) = v.get::<i64>() {
        return json!(i);
    }
    Json::String(format!("{v:?}"))
}

fn json_value(j: &Json) -> Value {
    match j {
        Json::String(s) => Value::new(s.clone()),
        other => Value::new(JsonValue(other.to_string())),
    }
}

struct ExternalStream {
    program: External,
    name: String,
    arity: (usize, usize),
}

impl StreamImpl for ExternalStream {
    fn arity(&self) -> (usize, usize) {
        self.arity
    }

    fn start(&self, inputs: &[Value], _: &Fluents) -> Box<dyn Generator> {
        Box::new(ExternalCall {
            program: self.program.clone(),
            name: self.name.clone(),
            inputs: to_json(inputs),
            outputs: self.arity.1,
            call: 0,
            done: false,
        })
    }
}

struct ExternalCall {
    program: External,
    name: String,
    inputs: Json,
    outputs: usize,
    call: u64,
    done: bool,
}

impl Generator for ExternalCall {
    fn next(&mut self) -> Result<Outputs, crate::StreamError> {
        if self.done {
            return Ok(Vec::new());
        }
        let request = json!({"stream": self.name, "inputs": self.inputs, "call": self.call});
        self.call += 1;
        let reply = self
            .program
            .call(&request)
            .inspect_err(|_| self.done = true)?;
        self.done = reply
            .get("done")
            .and_then(Json::as_bool)
            .unwrap_or(self.outputs == 0);
        Ok(self.tuples(&reply)?)
    }

    fn exhausted(&self) -> bool {
        self.done
    }
}

impl ExternalCall {
    fn tuples(&self, reply: &Json) -> Result<Outputs, String> {
        let Some(list) = reply.get("outputs").and_then(Json::as_array) else {
            return Err(format!(
                "stream `{}`: the reply has no `outputs` list",
                self.name
            ));
        };
        list.iter()
            .map(|t| match t.as_array() {
                Some(values) if values.len() == self.outputs => {
                    Ok(values.iter().map(json_value).collect())
                }
                _ => Err(format!(
                    "stream `{}`: output tuple {t} is not a list of {} value(s)",
                    self.name, self.outputs
                )),
            })
            .collect()
    }
}
