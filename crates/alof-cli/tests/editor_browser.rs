//! `alof edit` in a real headless browser: Debian's `chromium` driven through `chromedriver`
//! with the W3C WebDriver protocol (plain JSON over HTTP, spoken here with the small client
//! of `editor_common`, so that no async runtime has to be compiled for one test).
//!
//! Load a mesh, pin three vertices by clicking them in the UV view, pin a fourth by clicking
//! the 3D model and remove it with a right click, drag a pin with the mouse, then check that
//! the server's UVs are what the library computes for the constraints the page sent and that
//! the page shows those UVs; draw a line through six vertices (L, clicks, Enter) and check
//! that they lie on it; check that a screenshot of both views is not blank.
//!
//! Without chromium or chromedriver the test prints `SKIPPED` and passes, unless
//! `ALOF_REQUIRE_BROWSER=1` (set by `.ci/run`), which makes it fail instead.

mod editor_common;

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use editor_common::*;
use serde_json::{Value, json};

fn find(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in names {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A chromedriver process and one browser session, both ended when dropped.
struct Driver {
    child: Child,
    port: u16,
    session: String,
    _profile: PathBuf,
}

impl Driver {
    fn start(chromedriver: &Path, chromium: &Path, profile: PathBuf) -> Driver {
        let port = free_port();
        let child = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let mut driver = Driver {
            child,
            port,
            session: String::new(),
            _profile: profile.clone(),
        };
        let start = Instant::now();
        loop {
            if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
                let r = get(port, "/status");
                if r.status == 200 && r.json()["value"]["ready"] == true {
                    break;
                }
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        // The flags a closed network needs (no first-run, no background fetches), and WebGL
        // through SwiftShader since there is no GPU.
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--use-gl=angle",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--window-size=1400,820",
            "--force-device-scale-factor=1",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("--user-data-dir={}", profile.display())])
        .collect::<Vec<_>>();
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": chromium, "args": args}
        }}});
        let r = driver.call("POST", "/session", &caps);
        driver.session = r["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {r}"))
            .to_string();
        driver
    }

    /// A WebDriver command; returns `value` of the reply, panics on a WebDriver error.
    fn call(&self, method: &str, path: &str, body: &Value) -> Value {
        let text = body.to_string();
        let r = request(
            self.port,
            method,
            path,
            &[("Content-Type", "application/json; charset=utf-8")],
            if method == "GET" {
                b""
            } else {
                text.as_bytes()
            },
        );
        let v = r.json();
        assert_eq!(r.status, 200, "WebDriver {method} {path}: {v}");
        v["value"].clone()
    }

    fn session_call(&self, method: &str, path: &str, body: &Value) -> Value {
        self.call(method, &format!("/session/{}{path}", self.session), body)
    }

    fn script(&self, js: &str) -> Value {
        self.session_call("POST", "/execute/sync", &json!({"script": js, "args": []}))
    }

    fn wait(&self, js: &str, what: &str) {
        let start = Instant::now();
        while self.script(js) != json!(true) {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "timed out waiting for {what}; page errors: {}",
                self.script(
                    "return window.alofEditor ? window.alofEditor.errors : ['no alofEditor']"
                )
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn idle(&self) {
        // Two checks apart: a drag's last pointer event may still queue a solve.
        for _ in 0..2 {
            self.wait(
                "return !!window.alofEditor && window.alofEditor.idle()",
                "the page to be idle",
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn pointer(&self, actions: Vec<Value>) {
        self.session_call(
            "POST",
            "/actions",
            &json!({"actions": [{"type": "pointer", "id": "mouse",
                "parameters": {"pointerType": "mouse"}, "actions": actions}]}),
        );
        self.session_call("DELETE", "/actions", &json!({}));
    }

    fn click(&self, p: [f64; 2], button: u8) {
        let (x, y) = (p[0].round() as i64, p[1].round() as i64);
        self.pointer(vec![
            json!({"type": "pointerMove", "duration": 0, "x": x, "y": y, "origin": "viewport"}),
            json!({"type": "pointerDown", "button": button}),
            json!({"type": "pointerUp", "button": button}),
        ]);
    }

    fn drag(&self, from: [f64; 2], by: [f64; 2]) {
        let (x, y) = (from[0].round() as i64, from[1].round() as i64);
        let mut a = vec![
            json!({"type": "pointerMove", "duration": 0, "x": x, "y": y, "origin": "viewport"}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        for k in 1..=10 {
            let t = k as f64 / 10.0;
            a.push(
                json!({"type": "pointerMove", "duration": 30, "origin": "viewport",
                "x": x + (by[0] * t).round() as i64, "y": y + (by[1] * t).round() as i64}),
            );
        }
        a.push(json!({"type": "pointerUp", "button": 0}));
        self.pointer(a);
    }

    /// Presses and releases one key (a character, or a WebDriver key code like Enter).
    fn key(&self, key: &str) {
        self.session_call(
            "POST",
            "/actions",
            &json!({"actions": [{"type": "key", "id": "keyboard", "actions": [
                {"type": "keyDown", "value": key}, {"type": "keyUp", "value": key}]}]}),
        );
        self.session_call("DELETE", "/actions", &json!({}));
    }

    fn point(&self, js: &str) -> [f64; 2] {
        let v = self.script(js);
        [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let _ = request(
                self.port,
                "DELETE",
                &format!("/session/{}", self.session),
                &[],
                b"",
            );
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes: Vec<u8> = s
        .bytes()
        .filter(|&c| c != b'=' && !c.is_ascii_whitespace())
        .collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut n = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            n |= u32::from(val(c)) << (18 - 6 * i);
        }
        for i in 0..chunk.len().saturating_sub(1) {
            out.push((n >> (16 - 8 * i)) as u8);
        }
    }
    out
}

/// Share of pixels in columns `x0..x1` (rows below the toolbar, above the status bar) that
/// differ from the views' background, and the number of distinct colours there.
fn coverage(rgb: &[u8], width: usize, height: usize, x0: usize, x1: usize) -> (f64, usize) {
    let bg = [22i32, 24, 29];
    let (mut fg, mut total) = (0usize, 0usize);
    let mut colours = std::collections::HashSet::new();
    for y in 130..height.saturating_sub(60) {
        for x in x0..x1 {
            let p = &rgb[3 * (y * width + x)..3 * (y * width + x) + 3];
            total += 1;
            if (0..3).any(|k| (i32::from(p[k]) - bg[k]).abs() > 12) {
                fg += 1;
            }
            colours.insert([p[0] >> 3, p[1] >> 3, p[2] >> 3]);
        }
    }
    (fg as f64 / total.max(1) as f64, colours.len())
}

#[test]
fn pin_drag_and_screenshot_in_headless_chromium() {
    let required = std::env::var("ALOF_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let (Some(chromium), Some(chromedriver)) = (
        find(&["chromium", "chromium-browser"]),
        find(&["chromedriver"]),
    ) else {
        assert!(
            !required,
            "ALOF_REQUIRE_BROWSER=1 but chromium or chromedriver is missing \
             (apt-get install -y chromium chromium-driver)"
        );
        eprintln!(
            "SKIPPED: chromium or chromedriver not found (apt-get install -y chromium chromium-driver)"
        );
        return;
    };
    let dir = scratch("browser");
    let mesh = write_mesh(&dir, 5000);
    let raw = alof::io::read_path(&mesh).unwrap();
    // Each refined map in one reply, so that it can be compared with the library's (the
    // replies of a budgeted refinement: the 50k-vertex test below).
    let ed = Editor::with_budget(&mesh, &dir, 0);
    let driver = Driver::start(&chromedriver, &chromium, dir.join("profile"));
    driver.session_call("POST", "/url", &json!({"url": ed.url}));
    driver.wait(
        "return !!window.alofEditor && (window.alofEditor.ready || window.alofEditor.errors.length > 0)",
        "the page to load",
    );
    let errors = driver.script("return window.alofEditor.errors");
    assert_eq!(errors, json!([]), "page errors");
    driver.idle();

    // Pin three vertices by clicking them in the UV view.
    let free = uv_of(&get(ed.port, "/api/state").json()["uv"]);
    let targets = vertices_near(&free, &[[0.2, 0.2], [0.8, 0.25], [0.5, 0.8]]);
    for (k, &v) in targets.iter().enumerate() {
        let p = driver.point(&format!("return window.alofEditor.uvClientPoint({v})"));
        driver.click(p, 0);
        driver.idle();
        let st = get(ed.port, "/api/state").json();
        let pins = st["constraints"]["points"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        assert_eq!(pins.len(), k + 1, "after click {k}: {}", st["constraints"]);
        assert_eq!(pins[k]["vertex"], v, "the click pinned another vertex");
    }
    // A fourth pin by clicking the 3D model, then removed by a right click in the UV view.
    let centre = vertices_near(&free, &[[0.5, 0.45]])[0];
    let p = driver.point(&format!(
        "return window.alofEditor.modelClientPoint({centre})"
    ));
    driver.click(p, 0);
    driver.idle();
    let st = get(ed.port, "/api/state").json();
    let pins = st["constraints"]["points"].as_array().unwrap().clone();
    assert_eq!(
        pins.len(),
        4,
        "the 3D click did not pin: {}",
        st["constraints"]
    );
    let picked = pins[3]["vertex"].as_u64().unwrap() as usize;
    let (a, b) = (raw.positions[picked], raw.positions[centre]);
    let dist = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    assert!(
        dist < 0.05,
        "the 3D click pinned vertex {picked}, {dist} from {centre}"
    );
    let at = [
        pins[3]["uv"][0].as_f64().unwrap(),
        pins[3]["uv"][1].as_f64().unwrap(),
    ];
    let p = driver.point(&format!(
        "return window.alofEditor.uvClientPointOfUv([{}, {}])",
        at[0], at[1]
    ));
    driver.click(p, 2);
    driver.idle();
    let st = get(ed.port, "/api/state").json();
    assert_eq!(
        st["constraints"]["points"].as_array().unwrap().len(),
        3,
        "right click did not unpin"
    );

    // Drag pin 1 by (+90, −50) pixels.
    let before = uv_of(&st["uv"]);
    let pin0 = targets[0];
    let p = driver.point(&format!("return window.alofEditor.uvClientPoint({pin0})"));
    let scale = driver
        .script("return window.alofEditor.uvScale()")
        .as_f64()
        .unwrap();
    driver.drag(p, [90.0, -50.0]);
    driver.idle();
    let st = get(ed.port, "/api/state").json();
    let pins = st["constraints"]["points"].as_array().unwrap().clone();
    assert_eq!(pins.len(), 3);
    let moved = [
        pins[0]["uv"][0].as_f64().unwrap(),
        pins[0]["uv"][1].as_f64().unwrap(),
    ];
    let want = [
        before[pin0][0] + 90.0 / scale,
        before[pin0][1] + 50.0 / scale,
    ];
    assert!(
        (moved[0] - want[0]).abs() < 3.0 / scale && (moved[1] - want[1]).abs() < 3.0 / scale,
        "pin target {moved:?}, expected about {want:?}"
    );
    let uv = uv_of(&st["uv"]);
    assert!(max_rel_diff(&uv, &before) > 1e-3, "the map did not change");
    // The server's map is the library's for the constraints the page sent (refined: the drag
    // ended), up to the refinement's tolerance: the server refines from its last refined map
    // (`Prepared::solve_following`), the library here from scratch (`Prepared::solve`), and
    // the two minima differ by the free part's near-rigid motions (within 6.7e-3 of the
    // extent in `a_following_solve_reaches_the_minimum_of_a_solve_from_scratch`)…
    let lib = library_refined_uv(&raw, &st["constraints"]);
    let diff = max_rel_diff(&uv, &lib);
    assert!(diff < 2e-2, "server and library differ by {diff:e}");
    // … and the page shows it (its f32 buffer).
    let page: Vec<f64> = driver
        .script("return Array.from(window.alofEditor.uv)")
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(page.len(), 2 * uv.len());
    let extent = uv
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, q) in uv.iter().enumerate() {
        for k in 0..2 {
            assert!((page[2 * i + k] - q[k]).abs() < 1e-5 * extent, "vertex {i}");
        }
    }
    let readout = driver.script("return document.getElementById('m-l2').textContent");
    let l2 = st["metrics"]["l2"].as_f64().unwrap();
    assert_eq!(readout, json!(format!("{l2:.4}")));
    // A line: L, click 6 vertices of a row, Enter. The server must hold a line through
    // exactly those vertices and put them on it.
    let row = vertices_near(
        &uv,
        &[
            [0.3, 0.5],
            [0.36, 0.5],
            [0.42, 0.5],
            [0.48, 0.5],
            [0.54, 0.5],
            [0.6, 0.5],
        ],
    );
    driver.key("l");
    for &v in &row {
        let p = driver.point(&format!("return window.alofEditor.uvClientPoint({v})"));
        driver.click(p, 0);
    }
    let selected = driver.script("return window.alofEditor.selection.length");
    assert_eq!(selected, json!(row.len()));
    driver.key("\u{E007}");
    driver.idle();
    let st = get(ed.port, "/api/state").json();
    let lines = st["constraints"]["lines"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    assert_eq!(lines.len(), 1, "no line after Enter: {}", st["constraints"]);
    let mut got: Vec<u64> = lines[0]["vertices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    got.sort_unstable();
    let mut want: Vec<u64> = row.iter().map(|&v| v as u64).collect();
    want.sort_unstable();
    assert_eq!(got, want);
    let (a, d) = (
        [
            lines[0]["normal"][0].as_f64().unwrap(),
            lines[0]["normal"][1].as_f64().unwrap(),
        ],
        lines[0]["offset"].as_f64().unwrap(),
    );
    let uv = uv_of(&st["uv"]);
    for &v in &row {
        let off = (a[0] * uv[v][0] + a[1] * uv[v][1] - d).abs() / a[0].hypot(a[1]);
        assert!(off < 1e-4 * extent, "vertex {v} is {off:e} off its line");
    }
    // Committing the line is not a drag: the page asked for the refined map.
    let lib = library_refined_uv(&raw, &st["constraints"]);
    assert!(max_rel_diff(&uv, &lib) < 1e-9);
    driver.key("p");

    let timing = driver.session_call(
        "POST",
        "/execute/async",
        &json!({"script": "window.alofEditor.benchDrag(20).then(arguments[0], e => arguments[0]({error: String(e)}))", "args": []}),
    );
    eprintln!("browser: 20 drags from the page, medians in ms: {timing}");
    assert!(timing["net"].as_f64().is_some(), "{timing}");
    driver.idle();

    // A screenshot: both views drawn (not blank), saved for a look.
    let png = base64_decode(
        driver
            .session_call("GET", "/screenshot", &json!({}))
            .as_str()
            .unwrap(),
    );
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("editor-browser.png");
    std::fs::write(&shot, &png).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&png));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = info.line_size / w;
    let rgb: Vec<u8> = buf[..info.line_size * h]
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let (left, lc) = coverage(&rgb, w, h, 0, w / 2);
    let (right, rc) = coverage(&rgb, w, h, w / 2, w);
    eprintln!(
        "screenshot {} ({w}×{h}): 3D view {:.0}% drawn, {lc} colours; UV view {:.0}% drawn, {rc} colours",
        shot.display(),
        100.0 * left,
        100.0 * right
    );
    assert!(left > 0.08 && lc > 50, "the 3D view looks blank");
    assert!(right > 0.15 && rc > 50, "the UV view looks blank");
    assert_eq!(driver.script("return window.alofEditor.errors"), json!([]));
    drop(driver);
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Drag timing from the page on a 50k-vertex mesh (printed, never asserted; `--ignored`).
#[test]
#[ignore]
fn drag_timing_in_chromium_on_50k_vertices() {
    let (Some(chromium), Some(chromedriver)) = (
        find(&["chromium", "chromium-browser"]),
        find(&["chromedriver"]),
    ) else {
        eprintln!("SKIPPED: chromium or chromedriver not found");
        return;
    };
    let dir = scratch("browser-50k");
    let mesh = write_mesh(&dir, 50_000);
    let ed = Editor::start(&mesh, &["-o", dir.join("out.obj").to_str().unwrap()]);
    let driver = Driver::start(&chromedriver, &chromium, dir.join("profile"));
    driver.session_call("POST", "/url", &json!({"url": ed.url}));
    driver.wait(
        "return !!window.alofEditor && window.alofEditor.ready",
        "the page to load",
    );
    let free = uv_of(&get(ed.port, "/api/state").json()["uv"]);
    let pins = vertices_near(&free, &[[0.2, 0.2], [0.8, 0.25], [0.5, 0.8]]);
    let body: Vec<Value> = pins
        .iter()
        .map(|&v| json!({"vertex": v, "uv": free[v]}))
        .collect();
    driver.script(&format!(
        "window.alofEditor.pins = {}; return true",
        Value::from(body)
    ));
    driver.session_call("POST", "/timeouts", &json!({"script": 600_000}));
    driver.script("window.alofEditor.benchDrag(1); return true");
    driver.idle();
    for draw in [false, true] {
        let timing = driver.session_call(
            "POST",
            "/execute/async",
            &json!({"script": format!("window.alofEditor.benchDrag(30, {draw}).then(arguments[0], e => arguments[0]({{error: String(e)}}))"), "args": []}),
        );
        driver.idle();
        eprintln!(
            "browser, 50k vertices, draw {draw}: 30 drags from the page, medians in ms: {timing}"
        );
        // The drag ended (`benchDrag` asks for the refined map): the page asked again while
        // the server's budget cut the refinement short, and now shows the converged map.
        let r = driver.script(
            "const a = window.alofEditor; \
             return [a.refinePending, a.refineReplies, a.firstRefined, a.refinedAll]",
        );
        eprintln!(
            "browser, 50k vertices: [pending, replies, first refined ms, converged ms] = {r}"
        );
        assert_eq!(r[0], Value::Bool(false), "{r}");
        assert!(r[1].as_u64().unwrap() >= 1, "{r}");
        assert!(r[3].as_f64().is_some_and(|t| t > 0.0), "{r}");
    }
    drop(driver);
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}
