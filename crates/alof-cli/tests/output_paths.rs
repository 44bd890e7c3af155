//! Output paths end to end, running the built binary: an output that is the input (or another
//! output) is refused and the input left as it was; an output folder that is missing, not a
//! folder or refuses new files fails before the input is read; `--json -` is stdout.

use std::path::Path;
use std::process::Output;

use serde_json::Value;

mod cli_common;
use cli_common::{alof, alof_in, ok, scratch};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A 4 × 4 grid (a mesh alof flattens in milliseconds) as OBJ text, with `vt` = (x, y) when
/// `uv`.
fn grid_obj(uv: bool) -> String {
    let m = alof::shapes::grid(4, 4, 1.0, 1.0);
    let mut text = String::new();
    for p in &m.positions {
        text.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    if uv {
        for p in &m.positions {
            text.push_str(&format!("vt {} {}\n", p[0], p[1]));
        }
    }
    for t in &m.triangles {
        let [a, b, c] = t.map(|v| v + 1);
        if uv {
            text.push_str(&format!("f {a}/{a} {b}/{b} {c}/{c}\n"));
        } else {
            text.push_str(&format!("f {a} {b} {c}\n"));
        }
    }
    text
}

/// Asserts exit code 1, no panic, and every needle in the message.
fn refused(out: &Output, needles: &[&str]) -> String {
    let m = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{m}");
    assert!(m.starts_with("alof: error: "), "{m}");
    assert!(!m.contains("panicked"), "{m}");
    for needle in needles {
        assert!(m.contains(needle), "{needle:?} not in: {m}");
    }
    m
}

/// Names of the files in `dir`.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn an_output_that_is_the_input_is_refused_and_the_input_kept() {
    let dir = scratch("same-as-input");
    let input = dir.join("square.obj");
    let text = grid_obj(false);
    std::fs::write(&input, &text).unwrap();
    std::fs::create_dir(dir.join("sub")).unwrap();
    let respelled = dir.join("sub/../square.obj");
    let link = dir.join("link.obj");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let other = dir.join("other.obj");
    let report = dir.join("report.json");
    let cases: Vec<(Vec<&str>, &Path)> = vec![
        (vec!["-o", s(&input)], &input),
        (vec!["-o", s(&respelled)], &respelled),
        (vec!["-o", s(&link)], &link),
        (vec!["-o", s(&other), "--json", s(&input)], &input),
        (
            vec!["-o", s(&other), "--json", s(&report), "--png", s(&input)],
            &input,
        ),
    ];
    for (extra, named) in &cases[..4] {
        let mut args = vec!["flatten", s(&input)];
        args.extend(extra);
        let out = alof(&args);
        refused(
            &out,
            &[s(named), s(&input), "is the input mesh", "refusing"],
        );
        assert_eq!(std::fs::read_to_string(&input).unwrap(), text, "{args:?}");
        assert!(!other.exists() && !report.exists(), "{args:?}");
    }
    // `--png PREFIX` writes PREFIX-layout.png: a different file, so this one runs.
    let mut args = vec!["flatten", s(&input)];
    args.extend(&cases[4].0);
    ok(alof(&args));
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    assert!(dir.join("square.obj-layout.png").is_file());
    std::fs::remove_file(&other).unwrap();

    // The constraints file is an input too.
    let constraints = dir.join("pins.json");
    let pins =
        r#"{"version": 1, "points": [{"vertex": 0, "uv": [0, 0]}, {"vertex": 4, "uv": [1, 0]}]}"#;
    std::fs::write(&constraints, pins).unwrap();
    let out = alof(&[
        "flatten",
        s(&input),
        "--constraints",
        s(&constraints),
        "-o",
        s(&other),
        "--json",
        s(&constraints),
    ]);
    refused(&out, &[s(&constraints), "is the constraints file"]);
    assert_eq!(std::fs::read_to_string(&constraints).unwrap(), pins);

    // Two outputs on one file.
    let out = alof(&["flatten", s(&input), "-o", s(&other), "--json", s(&other)]);
    refused(&out, &["-o", "--json", s(&other), "are the same file"]);
    assert!(!other.exists());

    // `alof edit`: its OBJ and constraints outputs.
    let out = alof(&["edit", s(&input), "-o", s(&respelled)]);
    refused(&out, &[s(&respelled), s(&input), "is the input mesh"]);
    let out = alof(&["edit", s(&input), "--save-constraints", s(&input)]);
    refused(&out, &["--save-constraints", "is the input mesh"]);
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_and_metrics_outputs_that_are_their_input_are_refused() {
    let dir = scratch("render-same");
    std::fs::create_dir(dir.join("sub")).unwrap();
    let text = grid_obj(true);
    // `alof render` reads any file name as OBJ; its outputs must end in .png or .svg.
    for (name, flag) in [("map.svg", "--layout"), ("map.png", "--checker")] {
        let input = dir.join(name);
        std::fs::write(&input, &text).unwrap();
        let out = alof(&["render", s(&input), flag, s(&input)]);
        refused(&out, &[flag, s(&input), "is the input UV map"]);
        assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    }
    let layout = dir.join("a.png");
    let out = alof(&[
        "render",
        s(&dir.join("map.svg")),
        "--layout",
        s(&layout),
        "--checker",
        s(&dir.join("sub/../a.png")),
    ]);
    refused(&out, &["are the same file"]);
    let input = dir.join("map.obj");
    std::fs::write(&input, &text).unwrap();
    let out = alof(&["metrics", s(&input), "--json", s(&input)]);
    refused(&out, &["--json", s(&input), "is the input UV map"]);
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_output_folders_fail_before_the_input_is_read() {
    let dir = scratch("unwritable");
    let input = dir.join("square.obj");
    std::fs::write(&input, grid_obj(false)).unwrap();
    let file = dir.join("file.txt");
    std::fs::write(&file, b"a regular file").unwrap();
    let missing = dir.join("missing");
    // Root may write anywhere whatever the permission bits: /proc/self takes no new file,
    // which stands in for a read-only folder.
    let proc_self = Path::new("/proc/self");
    let obj = dir.join("out.obj");
    let problems = [
        (
            missing.clone(),
            format!("folder {} does not exist", s(&missing)),
        ),
        (file.clone(), format!("{} is not a folder", s(&file))),
        (
            proc_self.to_path_buf(),
            "cannot create a file in folder /proc/self: ".to_string(),
        ),
    ];
    for (folder, needle) in &problems {
        for flag in ["-o", "--json", "--png"] {
            let target = folder.join("result");
            let mut args = vec!["flatten", s(&input)];
            if flag != "-o" {
                args.extend(["-o", s(&obj)]);
            }
            args.extend([flag, s(&target)]);
            let out = alof(&args);
            refused(&out, &[needle, "cannot write"]);
            assert!(!obj.exists(), "{args:?}: the OBJ was written");
            // Checked before reading: a missing input is not even looked at.
            args[1] = "no-such-input.obj";
            refused(&alof(&args), &[needle]);
        }
        let target = folder.join("result");
        let out = alof(&["demo", "-o", s(&target), "--vertices", "200"]);
        refused(&out, &[needle]);
        let map = dir.join("map.obj");
        std::fs::write(&map, grid_obj(true)).unwrap();
        refused(
            &alof(&["metrics", s(&map), "--json", s(&target)]),
            &[needle],
        );
        refused(
            &alof(&["render", s(&map), "--layout", s(&folder.join("l.png"))]),
            &[needle],
        );
    }
    // The probe file that tests the folder is removed again.
    assert_eq!(files(&dir), ["file.txt", "map.obj", "square.obj"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Parses stdout as one JSON document.
fn stdout_json(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

#[test]
fn json_dash_writes_the_report_to_stdout_and_the_summary_to_stderr() {
    let dir = scratch("json-stdout");
    std::fs::write(dir.join("square.obj"), grid_obj(false)).unwrap();
    let out = ok(alof_in(
        &dir,
        &[
            "flatten",
            "square.obj",
            "-o",
            "square.uv.obj",
            "--json",
            "-",
            "--png",
            "pic",
        ],
    ));
    let report = stdout_json(&out);
    assert_eq!(report["version"], 1);
    assert_eq!(report["output"], "square.uv.obj");
    assert!(report["distortion"]["l2"].as_f64().unwrap() >= 1.0);
    let err = stderr(&out);
    assert!(
        err.contains("square.obj -> square.uv.obj") && err.contains("pic-layout.png"),
        "{err}"
    );
    // Quiet: the JSON alone.
    let out = ok(alof_in(
        &dir,
        &["flatten", "square.obj", "-o", "q.obj", "--json", "-", "-q"],
    ));
    stdout_json(&out);
    assert_eq!(stderr(&out), "");
    // With constraints too.
    let out = ok(alof_in(
        &dir,
        &[
            "flatten",
            "square.obj",
            "-o",
            "pinned.obj",
            "--pin",
            "0:0,0",
            "--pin",
            "4:1,0",
            "--json",
            "-",
        ],
    ));
    assert!(stdout_json(&out)["constraints"]["residuals"].is_array());
    let out = ok(alof_in(
        &dir,
        &[
            "demo",
            "-o",
            "demo.obj",
            "--vertices",
            "300",
            "--holes",
            "1",
            "--json",
            "-",
        ],
    ));
    assert_eq!(stdout_json(&out)["output"], "demo.obj");
    assert!(
        stderr(&out).contains("demo (bumpy disk"),
        "{}",
        stderr(&out)
    );
    let out = ok(alof_in(&dir, &["metrics", "square.uv.obj", "--json", "-"]));
    assert_eq!(stdout_json(&out)["triangles"], 32);
    assert!(
        stderr(&out).contains("alof metrics square.uv.obj"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("-").exists(), "a file named - was written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stdout_ends_the_run_with_0_and_no_panic() {
    let dir = scratch("broken-pipe");
    std::fs::write(dir.join("square.obj"), grid_obj(false)).unwrap();
    std::fs::write(dir.join("map.obj"), grid_obj(true)).unwrap();
    for args in [
        &["flatten", "square.obj", "-o", "out.obj"][..],
        &["metrics", "map.obj"],
        &["render", "map.obj", "--layout", "l.png"],
    ] {
        // The reading end is closed before alof has started: its summary meets a closed pipe.
        let mut child = std::process::Command::new(cli_common::ALOF)
            .args(args)
            .current_dir(&dir)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert!(out.status.success(), "{args:?}: {:?} {err}", out.status);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
