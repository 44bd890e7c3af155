//! `alof edit` without a browser: the binary on a free port, driven through its HTTP API.
//! Solves are checked against the library's own solve of the same constraints; malformed
//! requests must get a 4xx with a message and leave the state as it was; Save must write the
//! command line's files atomically, readable by `alof flatten --constraints`; the server must
//! listen on 127.0.0.1 only.

mod editor_common;

use std::process::Command;

use editor_common::*;
use serde_json::{Value, json};

fn pins_json(uv: &[[f64; 2]], vertices: &[usize], shift: [f64; 2]) -> Value {
    let pins: Vec<Value> = vertices
        .iter()
        .enumerate()
        .map(|(k, &v)| {
            let s = if k == 0 { shift } else { [0.0, 0.0] };
            json!({"vertex": v, "uv": [uv[v][0] + s[0], uv[v][1] + s[1]]})
        })
        .collect();
    json!({ "pins": pins })
}

#[test]
fn solves_equal_the_library_and_drags_reuse_the_basis() {
    let dir = scratch("solve");
    let mesh = write_mesh(&dir, 3000);
    let raw = alof::io::read_path(&mesh).unwrap();
    // The refined map in one reply (no budget), to compare it with the library's.
    let ed = Editor::with_budget(&mesh, &dir, 0);

    let m = get(ed.port, "/api/mesh");
    assert_eq!(m.status, 200);
    let m = m.json();
    let n = m["vertices"].as_u64().unwrap() as usize;
    assert_eq!(
        m["input_vertices"].as_u64().unwrap() as usize,
        raw.positions.len()
    );
    assert_eq!(m["positions"].as_array().unwrap().len(), n);
    assert_eq!(m["vertex_origin"].as_array().unwrap().len(), n);
    assert_eq!(m["state"]["revision"], 0);
    let free = uv_of(&m["state"]["uv"]);
    // The free map is the library's (no constraint).
    let lib_free = library_uv(&raw, &json!({"version": 1}));
    assert!(max_rel_diff(&free, &lib_free) < 1e-12);

    let pins = vertices_near(&free, &[[0.15, 0.15], [0.85, 0.2], [0.5, 0.85]]);
    let extent = free
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max);
    // The first solve with 3 pins prepares (a factorization).
    let r = post(
        ed.port,
        "/api/solve",
        &pins_json(&free, &pins, [0.0, 0.0]).to_string(),
    );
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    let first = r.json();
    assert_eq!(first["prepared"], true);
    assert_eq!(first["revision"], 1);
    // A drag: pin 0 moved by 5% of the extent; same structure, so no new factorization.
    let shift = [0.05 * extent, -0.03 * extent];
    let r = post(
        ed.port,
        "/api/solve",
        &pins_json(&free, &pins, shift).to_string(),
    );
    assert_eq!(r.status, 200);
    let dragged = r.json();
    assert_eq!(dragged["prepared"], false);
    let uv = uv_of(&dragged["uv"]);
    let state = get(ed.port, "/api/state").json();
    let lib = library_uv(&raw, &state["constraints"]);
    let diff = max_rel_diff(&uv, &lib);
    assert!(
        diff < 1e-9,
        "editor and library differ by {diff:e} of the extent"
    );
    // The map really moved, and pin 0 followed its target (soft constraint, μ² = 1e4 mean diag).
    assert!(max_rel_diff(&uv, &uv_of(&first["uv"])) > 1e-3);
    let target = [free[pins[0]][0] + shift[0], free[pins[0]][1] + shift[1]];
    let miss = (uv[pins[0]][0] - target[0]).hypot(uv[pins[0]][1] - target[1]);
    assert!(miss < 1e-4 * extent, "pin 0 is {miss:e} from its target");
    // The metrics are the library's.
    let tris = &alof::constraints::Parameterizer::new(&raw, &editor_options())
        .unwrap()
        .clean_mesh()
        .mesh
        .clone();
    let d = alof::metrics::distortion(&tris.positions, &tris.triangles, &uv, &tris.triangles);
    let got = &dragged["metrics"];
    assert!((got["l2"].as_f64().unwrap() - d.l2).abs() < 1e-9 * d.l2);
    assert!((got["linf"].as_f64().unwrap() - d.linf).abs() < 1e-9 * d.linf);
    assert_eq!(got["flipped"].as_u64().unwrap() as usize, d.flipped);

    // The binary reply: the same UVs as little-endian f32 pairs, metrics in headers.
    let shift2 = [0.02 * extent, 0.04 * extent];
    let r = post(
        ed.port,
        "/api/solve?format=f32",
        &pins_json(&free, &pins, shift2).to_string(),
    );
    assert_eq!(r.status, 200);
    assert_eq!(r.header("content-type"), Some("application/octet-stream"));
    assert_eq!(r.header("x-alof-prepared"), Some("0"));
    assert_eq!(r.header("x-alof-revision"), Some("3"));
    assert_eq!(r.body.len(), 8 * n);
    let state = get(ed.port, "/api/state").json();
    let lib = library_uv(&raw, &state["constraints"]);
    for (i, q) in lib.iter().enumerate() {
        for (k, want) in q.iter().enumerate() {
            let b = &r.body[8 * i + 4 * k..8 * i + 4 * k + 4];
            let x = f32::from_le_bytes(b.try_into().unwrap()) as f64;
            assert!(
                (x - want).abs() <= 1e-6 * extent,
                "vertex {i}: {x} vs {want}"
            );
        }
    }
    let l2: f64 = r.header("x-alof-l2").unwrap().parse().unwrap();
    assert!((l2 - state["metrics"]["l2"].as_f64().unwrap()).abs() < 1e-12);
    assert_eq!(r.header("x-alof-refine-ms"), Some("-1"));

    // When the drag ends the editor asks for the refined map: the library's `solve`.
    let r = post(
        ed.port,
        "/api/solve?refine=1",
        &pins_json(&free, &pins, shift2).to_string(),
    );
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    let refined = r.json();
    assert!(refined["timings_ms"]["refine"].as_f64().unwrap() >= 0.0);
    let state = get(ed.port, "/api/state").json();
    let want = library_refined_uv(&raw, &state["constraints"]);
    let got = uv_of(&refined["uv"]);
    let diff = max_rel_diff(&got, &want);
    assert!(
        diff < 1e-12,
        "refined: editor and library differ by {diff:e}"
    );
    assert_eq!(refined["metrics"]["flipped"], 0);

    // A line through 6 vertices of the middle row (coupled 2N path) and its drag.
    let mid = vertices_near(
        &free,
        &[
            [0.3, 0.5],
            [0.35, 0.5],
            [0.4, 0.5],
            [0.45, 0.5],
            [0.5, 0.5],
            [0.55, 0.5],
        ],
    );
    let mut body = pins_json(&free, &pins, [0.0, 0.0]);
    let y = free[mid[0]][1];
    body["lines"] = json!([{"vertices": mid, "normal": [0.0, 1.0], "offset": y}]);
    let r = post(ed.port, "/api/solve", &body.to_string());
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(r.json()["prepared"], true);
    body["lines"][0]["offset"] = json!(y + 0.02 * extent);
    let r = post(ed.port, "/api/solve", &body.to_string());
    assert_eq!(r.json()["prepared"], false);
    let uv = uv_of(&r.json()["uv"]);
    for &v in &mid {
        assert!((uv[v][1] - (y + 0.02 * extent)).abs() < 1e-4 * extent);
    }
    let lib = library_uv(&raw, &get(ed.port, "/api/state").json()["constraints"]);
    assert!(max_rel_diff(&uv, &lib) < 1e-9);

    // Back to no constraint: the free map again.
    let r = post(ed.port, "/api/solve", "{}");
    assert_eq!(r.status, 200);
    assert!(max_rel_diff(&uv_of(&r.json()["uv"]), &lib_free) < 1e-12);
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_requests_get_4xx_with_a_message_and_change_nothing() {
    let dir = scratch("bad");
    let mesh = write_mesh(&dir, 2000);
    let ed = Editor::start(&mesh, &["-o", dir.join("out.obj").to_str().unwrap()]);
    let free = uv_of(&get(ed.port, "/api/state").json()["uv"]);
    let pins = vertices_near(&free, &[[0.15, 0.15], [0.85, 0.2], [0.5, 0.85]]);
    let good = pins_json(&free, &pins, [0.0, 0.0]);
    assert_eq!(post(ed.port, "/api/solve", &good.to_string()).status, 200);
    let before = get(ed.port, "/api/state").body;
    let n = free.len();
    let many: Vec<Value> = (0..300)
        .map(|v| json!({"vertex": v, "uv": [v as f64, (v * v) as f64]}))
        .collect();
    let huge = format!(
        "{{\"pins\": [{}]}}",
        vec!["{\"vertex\": 1, \"uv\": [0, 0]}"; 60_000].join(",")
    );
    let port = ed.port;
    let host = format!("evil.example:{port}");
    // Drags (same pins, new targets) that preparing would refuse: all targets on one point,
    // and on one line; and targets beyond the range.
    let mut collapsed = good.clone();
    let mut on_line = good.clone();
    let mut far = good.clone();
    for k in 0..3 {
        collapsed["pins"][k]["uv"] = json!([1.0, 2.0]);
        on_line["pins"][k]["uv"] = json!([k as f64, 2.0 * k as f64]);
    }
    far["pins"][2]["uv"] = json!([1e300, 0.0]);
    // (method, path, extra headers, body, expected status, a word of the message)
    type Case<'a> = (
        &'a str,
        String,
        Vec<(&'a str, &'a str)>,
        String,
        u16,
        &'a str,
    );
    let cases: Vec<Case> = vec![
        ("POST", "/api/solve".into(), vec![], "{\"pins\": [".into(), 400, "not valid JSON"),
        ("POST", "/api/solve".into(), vec![], "[]".into(), 400, "JSON object"),
        ("POST", "/api/solve".into(), vec![], "".into(), 400, "not valid JSON"),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            format!("{{\"pins\": [{{\"vertex\": {n}0, \"uv\": [0, 0]}}, {{\"vertex\": 1, \"uv\": [1, 0]}}, {{\"vertex\": 2, \"uv\": [0, 1]}}]}}"),
            422,
            "does not exist",
        ),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": 1, \"uv\": [NaN, 0]}]}".into(),
            400,
            "not valid JSON",
        ),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": 1, \"uv\": [1e999, 0]}]}".into(),
            400,
            "not valid JSON",
        ),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": -3, \"uv\": [0, 0]}]}".into(),
            400,
            "pins[0].vertex",
        ),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": 1.5, \"uv\": [0, 0]}]}".into(),
            400,
            "not an integer",
        ),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": 1, \"uv\": [0, 0], \"weight\": -1}]}".into(),
            400,
            "weight",
        ),
        ("POST", "/api/solve".into(), vec![], "{\"path\": \"/etc\"}".into(), 400, "unknown key"),
        ("POST", "/api/solve".into(), vec![], json!({"pins": many}).to_string(), 422, "at most 256"),
        (
            "POST",
            "/api/solve".into(),
            vec![],
            "{\"pins\": [{\"vertex\": 0, \"uv\": [0, 0]}, {\"vertex\": 1, \"uv\": [1, 0]}, {\"vertex\": 2, \"uv\": [2, 0.0001]}]}".into(),
            422,
            "collinear",
        ),
        ("POST", "/api/solve?format=xml".into(), vec![], good.to_string(), 400, "format"),
        ("POST", "/api/solve?format=f32".into(), vec![], collapsed.to_string(), 422, "targets are (nearly) collinear"),
        ("POST", "/api/solve".into(), vec![], on_line.to_string(), 422, "targets are (nearly) collinear"),
        ("POST", "/api/solve".into(), vec![], far.to_string(), 400, "out of range"),
        ("POST", "/api/solve".into(), vec![], huge, 413, "at most"),
        ("POST", "/api/solve".into(), vec![("Content-Type", "text/plain")], good.to_string(), 415, "application/json"),
        ("POST", "/api/solve".into(), vec![("Host", &host)], good.to_string(), 403, "Host"),
        (
            "POST",
            "/api/solve".into(),
            vec![("Origin", "http://evil.example")],
            good.to_string(),
            403,
            "Origin",
        ),
        ("GET", "/api/solve".into(), vec![], "".into(), 405, "use POST"),
        ("POST", "/api/mesh".into(), vec![], "{}".into(), 405, "use GET"),
        ("GET", "/api/nothing".into(), vec![], "".into(), 404, "no such"),
        ("GET", "/../../etc/passwd".into(), vec![], "".into(), 404, "no such"),
        ("POST", "/api/save".into(), vec![], "{\"obj\": \"/tmp/x.obj\"}".into(), 400, "command line"),
        ("POST", "/api/save?path=/tmp/x.obj".into(), vec![], "{}".into(), 400, "command line"),
    ];
    for (method, path, headers, body, status, needle) in &cases {
        let r = request(port, method, path, headers, body.as_bytes());
        assert_eq!(
            r.status,
            *status,
            "{method} {path} {}: {}",
            &body[..body.len().min(80)],
            String::from_utf8_lossy(&r.body[..r.body.len().min(300)])
        );
        let msg = r.error();
        assert!(
            msg.contains(needle),
            "{method} {path}: {msg:?} lacks {needle:?}"
        );
        assert_eq!(
            get(port, "/api/state").body,
            before,
            "{method} {path} changed the state"
        );
    }
    // Nothing was saved either.
    assert!(!dir.join("out.obj").exists());
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn save_writes_obj_and_constraints_that_flatten_reads_back() {
    let dir = scratch("save");
    let mesh = write_mesh(&dir, 2500);
    let out = dir.join("edited.obj");
    let cons = dir.join("edited.json");
    let ed = Editor::start(
        &mesh,
        &[
            "-o",
            out.to_str().unwrap(),
            "--save-constraints",
            cons.to_str().unwrap(),
        ],
    );
    assert!(
        ed.banner.iter().any(|l| l.contains("Save writes")
            && l.contains(out.to_str().unwrap())
            && l.contains(cons.to_str().unwrap())),
        "{:?}",
        ed.banner
    );
    let free = uv_of(&get(ed.port, "/api/state").json()["uv"]);
    let pins = vertices_near(&free, &[[0.1, 0.1], [0.9, 0.15], [0.45, 0.9], [0.5, 0.5]]);
    let body = pins_json(&free, &pins, [0.3, 0.1]);
    assert_eq!(post(ed.port, "/api/solve", &body.to_string()).status, 200);
    let r = post(ed.port, "/api/save", "{}");
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(r.json()["obj"], out.to_str().unwrap());
    // No temporary file left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
    // The constraints file is schema v1 with the 4 pins at their targets.
    let text = std::fs::read_to_string(&cons).unwrap();
    let file = alof::constraints::parse_constraints(&text).unwrap();
    assert_eq!(file.mu, Some(alof::constraints::DEFAULT_MU));
    let sent = constraints_of(&json!({"version": 1, "points": body["pins"]}));
    assert_eq!(file.constraints, sent);
    // `alof flatten --constraints` gives the same map as the editor saved.
    let again = dir.join("again.obj");
    let st = Command::new(ALOF)
        .args(["flatten", mesh.to_str().unwrap(), "--constraints"])
        .arg(&cons)
        .arg("-o")
        .arg(&again)
        .arg("-q")
        .status()
        .unwrap();
    assert!(st.success());
    let vt = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("vt "))
            .map(String::from)
            .collect()
    };
    let (a, b) = (vt(&out), vt(&again));
    assert_eq!(a.len(), free.len());
    assert_eq!(a, b, "the editor's OBJ and flatten's differ");
    // Saving again replaces both files (atomically: the old content until the rename).
    assert_eq!(post(ed.port, "/api/solve", "{}").status, 200);
    assert_eq!(post(ed.port, "/api/save", "").status, 200);
    let file = alof::constraints::parse_constraints(&std::fs::read_to_string(&cons).unwrap());
    assert!(file.unwrap().constraints.is_empty());
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn starts_from_a_constraints_file_and_listens_on_loopback_only() {
    let dir = scratch("start");
    let mesh = write_mesh(&dir, 1500);
    let cons = dir.join("start.json");
    std::fs::write(
        &cons,
        r#"{"version": 1, "mu": 100, "points": [{"vertex": 5, "uv": [0, 0], "name": "a"}]}"#,
    )
    .unwrap();
    let ed = Editor::start(
        &mesh,
        &[
            "--constraints",
            cons.to_str().unwrap(),
            "-o",
            dir.join("o.obj").to_str().unwrap(),
        ],
    );
    assert!(ed.url.starts_with("http://127.0.0.1:"), "{}", ed.url);
    let st = get(ed.port, "/api/state").json();
    assert_eq!(st["mu"], 100.0);
    assert_eq!(st["constraints"]["points"][0]["vertex"], 5);
    assert_eq!(st["constraints"]["points"][0]["name"], "a");
    // One pin: the free map translated so that vertex 5 is exactly at (0, 0).
    let uv = uv_of(&st["uv"]);
    assert!(uv[5][0].abs() < 1e-12 && uv[5][1].abs() < 1e-12);
    // The page and its scripts are served.
    for (path, needle) in [
        ("/", "<canvas id=\"gl3d\""),
        ("/editor.js", "/api/solve"),
        ("/gl.js", "drawElements"),
        ("/editor.css", "#panes"),
    ] {
        let r = get(ed.port, path);
        assert_eq!(r.status, 200, "{path}");
        assert!(String::from_utf8_lossy(&r.body).contains(needle), "{path}");
    }
    // The listening socket is bound to 127.0.0.1 (0100007F in /proc/net/tcp), nowhere else.
    if let Ok(tcp) = std::fs::read_to_string("/proc/net/tcp") {
        let port_hex = format!("{:04X}", ed.port);
        let listening: Vec<&str> = tcp
            .lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.len() > 3 && f[3] == "0A" && f[1].ends_with(&format!(":{port_hex}")))
                    .then_some(f[1])
            })
            .collect();
        assert_eq!(listening, vec![format!("0100007F:{port_hex}")]);
        let tcp6 = std::fs::read_to_string("/proc/net/tcp6").unwrap_or_default();
        assert!(
            !tcp6.lines().any(|l| l
                .split_whitespace()
                .nth(1)
                .is_some_and(|a| a.ends_with(&format!(":{port_hex}")))
                && l.split_whitespace().nth(3) == Some("0A")),
            "listening on IPv6 too"
        );
    }
    drop(ed);
    // Bad starts exit 1 before serving: a missing output folder, a bad constraints file.
    let bad = Command::new(ALOF)
        .args([
            "edit",
            mesh.to_str().unwrap(),
            "-o",
            "/nonexistent/folder/x.obj",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("does not exist"));
    std::fs::write(
        &cons,
        r#"{"version": 1, "points": [{"vertex": 99999999, "uv": [0, 0]}]}"#,
    )
    .unwrap();
    let bad = Command::new(ALOF)
        .args(["edit", mesh.to_str().unwrap(), "--constraints"])
        .arg(&cons)
        .arg("-o")
        .arg(dir.join("o.obj"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("does not exist"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--refine-budget-ms 1`: a reply after a drag carries a refined map that the budget cut
/// short (`X-Alof-Refine-Pending: 1`, `refine_pending` in JSON), fold-free and holding the
/// pins; the same request again continues the refinement until it has converged, which then
/// agrees with the library's solve from scratch up to the refinement's tolerance.
#[test]
fn a_budgeted_refinement_continues_over_replies_until_it_converges() {
    let dir = scratch("budget");
    let mesh = write_mesh(&dir, 3000);
    let raw = alof::io::read_path(&mesh).unwrap();
    let ed = Editor::with_budget(&mesh, &dir, 1);
    let free = uv_of(&get(ed.port, "/api/mesh").json()["state"]["uv"]);
    let extent = free
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max);
    let pins = vertices_near(&free, &[[0.15, 0.15], [0.85, 0.2], [0.5, 0.85], [0.3, 0.6]]);
    let r = post(
        ed.port,
        "/api/solve",
        &pins_json(&free, &pins, [0.0, 0.0]).to_string(),
    );
    assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
    assert_eq!(
        r.json()["refine_pending"],
        false,
        "no refinement was asked for"
    );
    let body = pins_json(&free, &pins, [0.04 * extent, -0.03 * extent]).to_string();
    let mut replies = 0;
    let last = loop {
        let r = post(ed.port, "/api/solve?refine=1", &body);
        assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
        replies += 1;
        let j = r.json();
        assert_eq!(j["metrics"]["flipped"], 0, "reply {replies}");
        assert_eq!(j["metrics"]["zero_area"], 0, "reply {replies}");
        let uv = uv_of(&j["uv"]);
        let target = [
            free[pins[0]][0] + 0.04 * extent,
            free[pins[0]][1] - 0.03 * extent,
        ];
        let off = (uv[pins[0]][0] - target[0]).hypot(uv[pins[0]][1] - target[1]);
        assert!(off < 1e-3 * extent, "reply {replies}: pin 0 is {off:e} off");
        if j["refine_pending"] == false {
            break uv;
        }
        assert!(replies < 40, "still pending after {replies} replies");
    };
    assert!(replies > 1, "a 1 ms budget should cut the refinement short");
    // The f32 reply says the same in its header: nothing left to do.
    let r = post(ed.port, "/api/solve?format=f32&refine=1", &body);
    assert_eq!(r.header("x-alof-refine-pending"), Some("0"));
    let state = get(ed.port, "/api/state").json();
    let lib = library_refined_uv(&raw, &state["constraints"]);
    let diff = max_rel_diff(&last, &lib);
    eprintln!("{replies} replies; the converged map is {diff:e} from the library's");
    assert!(diff < 2e-2, "server and library differ by {diff:e}");
    drop(ed);
    let _ = std::fs::remove_dir_all(&dir);
}
