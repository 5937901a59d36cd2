//! The episode viewer in a real browser: headless Chromium driven through
//! chromedriver (WebDriver) opens the page `cocotamp view` wrote, steps through the
//! timeline with the page's buttons, checks the displayed step, action and belief
//! against the record, and saves a screenshot (target/tmp/viewer-screenshot.png).
//! Skipped, with a message, when chromedriver is not installed (`.ci/run` installs
//! it with scripts/install-chromium).

use serde_json::{json, Value};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn cocotamp(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_cocotamp"))
        .args(args)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

struct Driver {
    child: Child,
    base: String,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Driver {
    fn start() -> Option<Driver> {
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let port = 9600 + (std::process::id() * 7 + k) % 300;
        let child = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let d = Driver {
            child,
            base: format!("http://127.0.0.1:{port}"),
        };
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(20) {
            if ureq::get(&format!("{}/status", d.base)).call().is_ok() {
                return Some(d);
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("chromedriver did not start");
    }

    fn post(&self, path: &str, body: Value) -> Value {
        let mut r = ureq::post(&format!("{}{path}", self.base))
            .send_json(body)
            .unwrap_or_else(|e| panic!("POST {path}: {e}"));
        r.body_mut().read_json::<Value>().unwrap()["value"].clone()
    }

    /// Runs `script` in session `s`'s page; its value.
    fn js(&self, s: &str, script: &str) -> Value {
        self.post(
            &format!("{s}/execute/sync"),
            json!({"script": script, "args": []}),
        )
    }

    /// A screenshot of session `s`'s window, saved as `name` in the test's temporary
    /// folder; its PNG bytes.
    fn screenshot(&self, s: &str, name: &str) -> Vec<u8> {
        use base64::Engine;
        let png = self.get(&format!("{s}/screenshot"));
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().unwrap())
            .unwrap();
        let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
        std::fs::write(&shot, &bytes).unwrap();
        bytes
    }

    fn get(&self, path: &str) -> Value {
        let mut r = ureq::get(&format!("{}{path}", self.base))
            .call()
            .unwrap_or_else(|e| panic!("GET {path}: {e}"));
        r.body_mut().read_json::<Value>().unwrap()["value"].clone()
    }
}

/// A baseline episode of a 2/4 house recorded in `dir`: the record's path, and the
/// path its page is to be written to.
fn baseline_record(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let record = dir.join("episode.jsonl");
    cocotamp(&[
        "run",
        "--layout",
        "2/4",
        "--seed",
        "1",
        "--method",
        "baseline",
        "--record",
        record.to_str().unwrap(),
    ]);
    (record, dir.join("episode.html"))
}

#[test]
fn the_viewer_steps_through_an_episode_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let (record, page) = baseline_record(dir.path());
    cocotamp(&[
        "view",
        record.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    let rec: Value =
        serde_json::from_str(std::fs::read_to_string(&record).unwrap().trim()).unwrap();
    let steps = rec["result"]["steps"].as_array().unwrap();
    let Some(driver) = Driver::start() else {
        eprintln!("skipped: chromedriver is not installed (scripts/install-chromium)");
        return;
    };
    let s = open_page(&driver, dir.path(), &page);
    let js = |script: &str| driver.js(&s, script);
    let next = driver.post(
        &format!("{s}/element"),
        json!({"using": "css selector", "value": "#next"}),
    );
    let next = next
        .as_object()
        .unwrap()
        .values()
        .next()
        .unwrap()
        .as_str()
        .unwrap()
        .to_string();
    let first_detect = steps
        .iter()
        .position(|st| st["action"] == "detect")
        .expect("a detect");
    for _ in 0..=first_detect {
        driver.post(&format!("{s}/element/{next}/click"), json!({}));
    }
    let k = first_detect + 1;
    assert_eq!(
        js("return document.getElementById('step-index').textContent"),
        json!(k.to_string())
    );
    assert_eq!(
        js("return document.getElementById('action-0').textContent"),
        json!("detect")
    );
    assert_eq!(
        js("return document.getElementById('detail-0').textContent"),
        steps[first_detect]["detail"]
    );
    let shown =
        js("return [...document.querySelectorAll('#rooms-0 tr')].map(t => Number(t.dataset.p))");
    assert_eq!(
        shown, steps[first_detect]["belief"]["rooms"],
        "room beliefs after the first detect"
    );
    let cone = js("return document.getElementById('cone-0') !== null");
    assert_eq!(cone, json!(true), "the camera cone of the detect is drawn");
    let dots = js("return document.querySelectorAll('#map-0 circle').length");
    assert!(dots.as_u64().unwrap() > 40, "particles drawn: {dots}");
    let bytes = driver.screenshot(&s, "viewer-screenshot.png");
    assert_eq!(&bytes[1..4], b"PNG");
    ureq::delete(&format!("{}{s}", driver.base)).call().unwrap();
}

/// Opens `page` in a new headless Chromium session; returns the session's path.
fn open_page(driver: &Driver, dir: &std::path::Path, page: &std::path::Path) -> String {
    let profile = dir.join("profile");
    let session = driver.post(
        "/session",
        json!({"capabilities": {"alwaysMatch": {"goog:chromeOptions": {
            "binary": "/usr/bin/chromium",
            "args": ["--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                     format!("--user-data-dir={}", profile.display())]}}}}),
    );
    let s = format!(
        "/session/{}",
        session["sessionId"].as_str().expect("a session")
    );
    driver.post(
        &format!("{s}/url"),
        json!({"url": format!("file://{}", page.display())}),
    );
    s
}

/// A record whose texts are HTML (its method's name, a step's detail, the model's
/// name) shows them as text: nothing in it runs or becomes an element.
#[test]
fn a_hostile_record_shows_its_texts_as_text() {
    let dir = tempfile::tempdir().unwrap();
    let (record, page) = baseline_record(dir.path());
    let attack = |tag: &str| format!("<img src=x onerror=\"document.title='XSS-{tag}'\">");
    let mut rec: Value =
        serde_json::from_str(std::fs::read_to_string(&record).unwrap().trim()).unwrap();
    rec["method"]["name"] = json!(attack("method"));
    rec["result"]["steps"][0]["detail"] = json!(attack("detail"));
    rec["llm_model"] = json!(attack("model"));
    let text = rec.to_string();
    std::fs::write(&record, text + "\n").unwrap();
    cocotamp(&[
        "view",
        record.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    let Some(driver) = Driver::start() else {
        eprintln!("skipped: chromedriver is not installed (scripts/install-chromium)");
        return;
    };
    let s = open_page(&driver, dir.path(), &page);
    let js = |script: &str| driver.js(&s, script);
    std::thread::sleep(Duration::from_millis(500));
    let title = js("return document.title");
    assert!(
        !title.as_str().unwrap().starts_with("XSS"),
        "a record's text ran: {title}"
    );
    assert_eq!(
        js("return document.querySelectorAll('img').length"),
        json!(0)
    );
    let shown = js("return document.body.innerText");
    assert!(
        shown.as_str().unwrap().contains("<img src=x"),
        "the method's name is shown as text"
    );
    ureq::delete(&format!("{}{s}", driver.base)).call().unwrap();
}

/// The map reads without explanation: a legend, every surface named, the target in
/// its own colour whatever the shade, a hover box naming the surface under the mouse;
/// and `--compare` puts the two episodes side by side in a 1400-pixel window.
#[test]
fn the_map_has_a_legend_labels_a_hover_box_and_compares_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let (record, page) = baseline_record(dir.path());
    let record = record.to_str().unwrap();
    let page_path = page.to_str().unwrap();
    cocotamp(&["view", record, "--compare", record, "-o", page_path]);
    let Some(driver) = Driver::start() else {
        eprintln!("skipped: chromedriver is not installed (scripts/install-chromium)");
        return;
    };
    let s = open_page(&driver, dir.path(), &page);
    let js = |script: &str| driver.js(&s, script);
    let legend = js("return document.getElementById('legend').innerText");
    for item in [
        "bel(surface)",
        "goal surface",
        "target",
        "occluder",
        "camera cone",
    ] {
        assert!(legend.as_str().unwrap().contains(item), "{item}: {legend}");
    }
    let surfaces = js("return document.querySelectorAll('#map-0 rect[data-surface]').length");
    let labels = js("return document.querySelectorAll('#map-0 .surface-label').length");
    assert_eq!(labels, surfaces);
    assert!(surfaces.as_u64().unwrap() >= 4);
    let target =
        js("return document.querySelector('#map-0 rect[data-target]').getAttribute('fill')");
    let shades = js("return [...document.querySelectorAll('#map-0 rect[data-surface]')].map(r => r.getAttribute('fill'))");
    assert!(
        !shades.as_array().unwrap().contains(&target),
        "the target's colour is no surface's shade"
    );
    let shown = js("const r = document.querySelector('#map-0 rect[data-surface]'); \
         const b = r.getBoundingClientRect(); \
         r.dispatchEvent(new MouseEvent('mousemove', {clientX: b.x + 2, clientY: b.y + 2, bubbles: true})); \
         const h = document.getElementById('hover'); \
         return [r.dataset.surface, h.style.display, h.innerText];");
    let shown = shown.as_array().unwrap();
    assert_eq!(shown[1], "block");
    assert!(shown[2]
        .as_str()
        .unwrap()
        .starts_with(shown[0].as_str().unwrap()));
    assert!(shown[2].as_str().unwrap().contains("bel(surface)"));
    let tops = js(
        "return [0, 1].map(i => document.getElementById('panel-' + i).getBoundingClientRect().top)",
    );
    assert_eq!(tops[0], tops[1], "the compared episodes stand side by side");
    driver.screenshot(&s, "viewer-compare.png");
    ureq::delete(&format!("{}{s}", driver.base)).call().unwrap();
}
