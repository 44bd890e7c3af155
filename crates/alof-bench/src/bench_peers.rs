//! `alof-bench bench-peers`: alof and the UV unwrappers a user would pick instead, on the same
//! meshes in one run, every output scored by the same code as `alof metrics`.
//!
//! For each mesh file of the folder (sorted by name):
//!
//! 1. The mesh is read and cleaned with alof's default cleaning (STL vertices welded,
//!    degenerate and duplicate faces dropped, polygons triangulated, pinched vertices split).
//!    A mesh that cleaning rejects (non-manifold edges) is skipped with a note. Components that
//!    alof's pipeline (default options: closed ones and handles are cut open) still finds
//!    closed are dropped with a note, and a mesh with nothing else is skipped. The rest,
//!    translated to centre its bounding box at
//!    the origin (no figure changes; peers working in f32 keep their precision), is written
//!    as a plain OBJ, `input.obj`: every method gets exactly these triangles, and V and F in
//!    the table are its counts.
//! 2. Each method runs on it and writes an OBJ with `vt`:
//!    * `alof`: [`alof::parameterize`] in-process with the default options (one untimed
//!      warm-up run first, which also finds the closed components); time =
//!      `Parameterization::timings.total()`.
//!    * `uvunwrap`: the Rust crate (charts, LSCM + ARAP, packing) in-process with its default
//!      options; only with the cargo feature `peers`, else the row says so.
//!    * `igl-lscm`, `igl-harmonic`, `igl-slim`, `xatlas`, `blender-angle`,
//!      `blender-conformal`, `blender-minstretch`: `bench/peers/run_peer.py METHOD IN OUT`
//!      in the peers' virtual environment (`bench/peers/install.sh`), one process per run,
//!      killed past the time cap; the time is the one the script measures around the
//!      method's own call (no interpreter start-up, import or file I/O).
//! 3. Every output OBJ is read back and scored by [`alof::metrics::score`]: distortion
//!    (L², L∞ area-normalised, flips), overlapping triangle pairs, boundary crossings, charts.
//!
//! A method that fails, crashes, times out or is not installed gets a row saying so: that is
//! a finding. The table is written to `--out` (Markdown) and printed.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::Deserialize;

use alof::io::{ObjWithUv, RawMesh, write_obj_with_uv};
use alof::parameterize_clean;
use alof::{CleanOptions, clean};
use alof::{Options, parameterize};

use alof::metrics::{UvMapScore as Score, score};
use alof_cli::error::BadInput;
use alof_cli::output::{check_output_path, write_text};
use alof_cli::report::cleaning_notes;
use alof_cli::uvmap::read_uv_map;

use crate::args::BenchPeersArgs;

/// Every method, in table order.
pub const METHODS: [&str; 9] = [
    "alof",
    "uvunwrap",
    "igl-lscm",
    "igl-harmonic",
    "igl-slim",
    "xatlas",
    "blender-angle",
    "blender-conformal",
    "blender-minstretch",
];

/// Reference figures measured independently with the same metric definitions
/// (mesh, method, L², flips), from the benchmark's issue.
const REFERENCES: [(&str, &str, f64, usize); 6] = [
    ("face_holes.off", "igl-lscm", 1.0205, 0),
    ("face_holes.off", "igl-slim", 1.0040, 0),
    ("face_holes.off", "blender-minstretch", 1.0049, 0),
    ("face.obj", "igl-slim", 1.087, 0),
    ("face.obj", "blender-minstretch", 1.088, 0),
    ("camelhead.off", "blender-minstretch", 1.396, 0),
];

/// The mesh every method gets.
struct Prepared {
    /// Open part of the cleaned mesh, triangles only.
    raw: RawMesh,
    /// What preparing changed (for the notes below the table).
    notes: Vec<String>,
}

/// One row of the table.
struct Row {
    mesh: String,
    vertices: usize,
    faces: usize,
    method: String,
    seconds: Option<f64>,
    score: Option<Score>,
    note: String,
}

/// The JSON line of `run_peer.py` (the fields every method prints).
#[derive(Debug, Deserialize)]
struct PeerLine {
    seconds: Option<f64>,
    error: Option<String>,
}

/// The file name of `path` (the whole path if it has none).
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Reads, cleans and keeps the open components (see the module documentation).
fn prepare(path: &Path) -> Result<Prepared, String> {
    let raw = alof::io::read_path(path).map_err(|e| format!("unreadable: {e}"))?;
    let cleaned =
        clean(&raw, &CleanOptions::default()).map_err(|e| format!("rejected by cleaning: {e}"))?;
    let r = &cleaned.report;
    let mut notes = cleaning_notes(r);
    if r.input_triangles != r.input_faces {
        notes.push(format!(
            "{} polygons fan-triangulated into {} triangles",
            r.input_faces, r.input_triangles
        ));
    }
    // Which components are open: alof's own decision (untimed warm-up run).
    let options = Options::default().with_skip_closed(true);
    let mesh = cleaned.mesh.clone();
    let keep: Vec<bool> = match parameterize_clean(cleaned, &options) {
        Ok(result) => {
            let dropped = result.triangle_has_uv.iter().filter(|h| !**h).count();
            if dropped > 0 {
                notes.push(format!(
                    "{} closed components ({dropped} triangles) dropped",
                    result.skipped_closed.len()
                ));
            }
            result.triangle_has_uv
        }
        Err(alof::Error::EmptyMesh(_)) => {
            return Err("closed: no component has a boundary".into());
        }
        Err(e) => {
            notes.push(format!(
                "alof's warm-up run failed ({e}); all components kept"
            ));
            vec![true; mesh.n_triangles()]
        }
    };
    // Centre the bounding box at the origin (a translation: no figure changes), so that the
    // peers that work in f32 (xatlas, uvunwrap, Blender) do not lose the precision that
    // large offsets (UTM coordinates in AcrossRiver.stl.gz) leave them.
    let kept = mesh
        .triangles
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .flat_map(|(tri, _)| tri.iter().map(|&v| mesh.positions[v as usize]));
    let centre = bounding_box_centre(kept, "f32 peers", &mut notes);
    let mut new_id = vec![u32::MAX; mesh.n_vertices()];
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if !keep[t] {
            continue;
        }
        triangles.push(tri.map(|v| {
            if new_id[v as usize] == u32::MAX {
                new_id[v as usize] = positions.len() as u32;
                let p = mesh.positions[v as usize];
                positions.push([p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]]);
            }
            new_id[v as usize]
        }));
    }
    Ok(Prepared {
        raw: RawMesh::from_triangles(positions, &triangles),
        notes,
    })
}

/// Writes a triangle mesh as OBJ, with UVs when given.
pub(crate) fn write_mesh(
    path: &Path,
    comment: &str,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uv: &[[f64; 2]],
    face_uv: &[[u32; 3]],
) -> Result<()> {
    write_obj_with_uv(
        path,
        &ObjWithUv {
            comment,
            positions,
            uv,
            faces,
            face_uv,
        },
    )
    .with_context(|| format!("writing {}", path.display()))
}

/// The faces of a triangle mesh as triangles.
pub(crate) fn triangles_of(raw: &RawMesh) -> Vec<[u32; 3]> {
    raw.face_indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

/// A panic message, for rows of methods that crashed in-process.
pub(crate) fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// alof in-process: (seconds, error).
fn run_alof(raw: &RawMesh, out: &Path) -> Result<f64, String> {
    let result = std::panic::catch_unwind(|| parameterize(raw, &Options::default()))
        .map_err(|p| format!("crashed: {}", panic_message(&*p)))?
        .map_err(|e| format!("failed: {e}"))?;
    let seconds = result.timings.total().as_secs_f64();
    let clean = &result.mesh;
    let mut faces = Vec::new();
    let mut face_uv = Vec::new();
    for (t, tri) in clean.mesh.triangles.iter().enumerate() {
        if result.triangle_has_uv[t] {
            faces.push(tri.map(|v| clean.vertex_origin[v as usize]));
            face_uv.push(*tri);
        }
    }
    let uv: Vec<[f64; 2]> = result
        .uv
        .iter()
        .map(|p| if p[0].is_finite() { *p } else { [0.0, 0.0] })
        .collect();
    write_mesh(
        out,
        "alof UV map (alof-bench bench-peers)",
        &raw.positions,
        &faces,
        &uv,
        &face_uv,
    )
    .map_err(|e| format!("{e:#}"))?;
    Ok(seconds)
}

/// uvunwrap in-process (cargo feature `peers`): (seconds, error).
#[cfg(feature = "peers")]
fn run_uvunwrap(raw: &RawMesh, out: &Path) -> Result<f64, String> {
    let positions: Vec<[f32; 3]> = raw
        .positions
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    let indices = raw.face_indices.clone();
    let start = Instant::now();
    let atlas = std::panic::catch_unwind(|| {
        uvunwrap::generate(
            &[uvunwrap::MeshInput::new(&positions, &indices)],
            &uvunwrap::Options::default(),
        )
    })
    .map_err(|p| format!("crashed: {}", panic_message(&*p)))?
    .map_err(|e| format!("failed: {e}"))?;
    let seconds = start.elapsed().as_secs_f64();
    let mesh = &atlas.meshes[0];
    if mesh.indices.len() != indices.len() {
        return Err(format!(
            "returned {} triangles for {}",
            mesh.indices.len() / 3,
            indices.len() / 3
        ));
    }
    let uv: Vec<[f64; 2]> = mesh
        .vertices
        .iter()
        .map(|v| [f64::from(v.uv[0]), f64::from(v.uv[1])])
        .collect();
    let face_uv: Vec<[u32; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let faces: Vec<[u32; 3]> = face_uv
        .iter()
        .map(|t| t.map(|i| mesh.vertices[i as usize].xref))
        .collect();
    write_mesh(
        out,
        "uvunwrap UV map (alof-bench bench-peers)",
        &raw.positions,
        &faces,
        &uv,
        &face_uv,
    )
    .map_err(|e| format!("{e:#}"))?;
    Ok(seconds)
}

#[cfg(not(feature = "peers"))]
fn run_uvunwrap(_raw: &RawMesh, _out: &Path) -> Result<f64, String> {
    Err("not built: needs `cargo build --release -p alof-bench --features peers`".into())
}

/// One Python peer in its own process with a time cap: (seconds, error).
fn run_python(
    args: &BenchPeersArgs,
    method: &str,
    input: &Path,
    out: &Path,
    log: &Path,
) -> Result<f64, String> {
    let peer = PythonPeer {
        python: &args.python,
        script: &args.script,
        timeout: args.timeout,
    };
    run_python_line(&peer, method, input, out, log).map(|(seconds, _)| seconds)
}

/// How to start `run_peer.py`.
pub(crate) struct PythonPeer<'a> {
    /// Python of the peers' virtual environment.
    pub python: &'a Path,
    /// The driver script, `bench/peers/run_peer.py`.
    pub script: &'a Path,
    /// Time cap of one run in seconds (wall time of the process; killed past it).
    pub timeout: f64,
}

/// `run_peer.py METHOD INPUT OUT` in its own process with a time cap; stdout and stderr go to
/// `log` with the extensions `stdout` and `stderr`. Returns the seconds the script measured
/// and its whole JSON line (methods add their own fields), or the error: the method's, a
/// timeout, a crash, a missing install.
pub(crate) fn run_python_line(
    args: &PythonPeer<'_>,
    method: &str,
    input: &Path,
    out: &Path,
    log: &Path,
) -> Result<(f64, serde_json::Value), String> {
    if !args.python.exists() {
        return Err(format!(
            "not installed: {} missing (run bench/peers/install.sh)",
            args.python.display()
        ));
    }
    let stdout_path = log.with_extension("stdout");
    let stderr_path = log.with_extension("stderr");
    let stdout = fs::File::create(&stdout_path).map_err(|e| format!("log file: {e}"))?;
    let stderr = fs::File::create(&stderr_path).map_err(|e| format!("log file: {e}"))?;
    let _ = fs::remove_file(out);
    let mut child = Process::new(args.python)
        .arg(args.script)
        .arg(method)
        .arg(input)
        .arg(out)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .map_err(|e| format!("could not start {}: {e}", args.python.display()))?;
    let cap = Duration::from_secs_f64(args.timeout);
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > cap => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("timeout: killed after {:.0} s", args.timeout));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(format!("waiting for the peer: {e}")),
        }
    };
    let text = fs::read_to_string(&stdout_path).unwrap_or_default();
    let line = text.lines().rev().find_map(|l| {
        let value = serde_json::from_str::<serde_json::Value>(l.trim()).ok()?;
        let fields = serde_json::from_value::<PeerLine>(value.clone()).ok()?;
        Some((fields, value))
    });
    match line {
        Some((
            PeerLine {
                error: Some(error), ..
            },
            _,
        )) => Err(error),
        Some((
            PeerLine {
                seconds: Some(s),
                error: None,
            },
            value,
        )) => Ok((s, value)),
        _ => {
            let err = fs::read_to_string(&stderr_path).unwrap_or_default();
            let last = err
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            Err(format!("crashed ({status}): {last}"))
        }
    }
}

/// Versions of the Python peers, as `run_peer.py versions` reports them.
fn peer_versions(args: &BenchPeersArgs) -> String {
    python_versions(&args.python, &args.script)
}

/// Versions of the Python peers, as `run_peer.py versions` reports them (one JSON line).
pub(crate) fn python_versions(python: &Path, script: &Path) -> String {
    if !python.exists() {
        return "Python peers not installed".into();
    }
    Process::new(python)
        .arg(script)
        .arg("versions")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "versions unknown".into())
}

/// The centre of the bounding box of `points`, the translation that centres a mesh for the
/// peers working in f32; where it is larger than the box's diagonal, a note says so (`why`
/// ends it).
pub(crate) fn bounding_box_centre(
    points: impl Iterator<Item = [f64; 3]>,
    why: &str,
    notes: &mut Vec<String>,
) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    if centre.iter().map(|c| c * c).sum::<f64>().sqrt() > diagonal {
        notes.push(format!(
            "translated by ({:.6e}, {:.6e}, {:.6e}) to centre it ({why})",
            -centre[0] + 0.0,
            -centre[1] + 0.0,
            -centre[2] + 0.0
        ));
    }
    centre
}

/// The checks and set-up shared by `bench-peers` and `bench-atlas`, before any work: the
/// methods asked for (all of `known` when none), each known; a positive finite `timeout`; a
/// writable `out`; the mesh files of `meshes` (only those named in `only`, if any); the work
/// folder created. Returns the methods and the files.
pub(crate) fn checked_setup(
    asked: &[String],
    known: &[&str],
    timeout: f64,
    out: &Path,
    meshes: &Path,
    only: &[String],
    work: &Path,
) -> Result<(Vec<String>, Vec<PathBuf>)> {
    let methods: Vec<String> = if asked.is_empty() {
        known.iter().map(|m| m.to_string()).collect()
    } else {
        asked.to_vec()
    };
    if let Some(m) = methods.iter().find(|m| !known.contains(&m.as_str())) {
        return Err(BadInput(format!("unknown method {m:?}; known: {}", known.join(", "))).into());
    }
    if !(timeout > 0.0 && timeout.is_finite()) {
        return Err(BadInput("--timeout must be a positive number of seconds".into()).into());
    }
    check_output_path(out)?;
    let files = mesh_files(meshes, only)?;
    fs::create_dir_all(work).with_context(|| format!("creating {}", work.display()))?;
    Ok((methods, files))
}

/// `alof-bench bench-peers`.
pub fn run(args: &BenchPeersArgs) -> Result<()> {
    let (methods, files) = checked_setup(
        &args.methods,
        &METHODS,
        args.timeout,
        &args.out,
        &args.meshes,
        &args.only,
        &args.work,
    )?;

    let mut rows: Vec<Row> = Vec::new();
    let mut mesh_notes: Vec<(String, Vec<String>)> = Vec::new();
    for file in &files {
        let name = file_name(file);
        eprintln!("bench-peers: {name}");
        let prepared = match prepare(file) {
            Ok(p) => p,
            Err(note) => {
                eprintln!("bench-peers: {name}: skipped: {note}");
                mesh_notes.push((name, vec![format!("skipped: {note}")]));
                continue;
            }
        };
        let raw = &prepared.raw;
        let (n_v, n_f) = (raw.positions.len(), raw.n_faces());
        let dir = args.work.join(name.replace('.', "_"));
        fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let input = dir.join("input.obj");
        write_mesh(
            &input,
            &format!("{name}: cleaned, the components alof charts (alof-bench bench-peers input)"),
            &raw.positions,
            &triangles_of(raw),
            &[],
            &[],
        )?;
        if !prepared.notes.is_empty() {
            mesh_notes.push((name.clone(), prepared.notes.clone()));
        }
        for method in &methods {
            let out = dir.join(format!("{method}.obj"));
            let run = match method.as_str() {
                "alof" => run_alof(raw, &out),
                "uvunwrap" => run_uvunwrap(raw, &out),
                m => run_python(args, m, &input, &out, &dir.join(m)),
            };
            let mut row = Row {
                mesh: name.clone(),
                vertices: n_v,
                faces: n_f,
                method: method.clone(),
                seconds: None,
                score: None,
                note: String::new(),
            };
            match run {
                Err(note) => row.note = note,
                Ok(seconds) => {
                    row.seconds = Some(seconds);
                    match read_uv_map(&out, "the method wrote no UV map") {
                        Err(e) => row.note = format!("output unreadable: {e:#}"),
                        Ok((out_raw, layer)) => {
                            let s = score(&out_raw, &layer);
                            let mut notes = Vec::new();
                            if s.triangles != n_f {
                                notes.push(format!(
                                    "{} of {n_f} triangles in the output",
                                    s.triangles
                                ));
                            }
                            if s.mirrored_charts > 0 {
                                notes.push(format!(
                                    "{} mirrored charts ({} triangles)",
                                    s.mirrored_charts, s.mirrored_triangles
                                ));
                            }
                            if s.distortion.zero_area > 0 {
                                notes.push(format!("{} zero-area", s.distortion.zero_area));
                            }
                            if let Some(r) = REFERENCES
                                .iter()
                                .find(|r| r.0 == name && r.1 == method.as_str())
                            {
                                notes.push(format!("reference {} / {}", r.2, r.3));
                            }
                            row.note = notes.join("; ");
                            row.score = Some(s);
                        }
                    }
                }
            }
            eprintln!(
                "bench-peers: {name} {method}: {}",
                match (&row.score, row.seconds) {
                    (Some(s), Some(t)) => format!(
                        "{t:.3} s, L² {:.4}, flipped {}, overlaps {}",
                        s.distortion.l2, s.distortion.flipped, s.overlap.overlapping_pairs
                    ),
                    _ => row.note.clone(),
                }
            );
            rows.push(row);
        }
    }
    let md = markdown(&rows, &mesh_notes, args);
    write_text(&args.out, &md)?;
    print!("{md}");
    Ok(())
}

/// The mesh files of a folder (every file alof can read), sorted by name; with `only`, just
/// those names. None is bad input.
pub(crate) fn mesh_files(meshes: &Path, only: &[String]) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = fs::read_dir(meshes)
        .map_err(|e| BadInput(format!("reading the mesh folder {}: {e}", meshes.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| alof::io::format_from_path(p).is_some())
        .filter(|p| only.is_empty() || only.contains(&file_name(p)))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(BadInput(format!("no mesh file in {}", meshes.display())).into());
    }
    Ok(files)
}

/// A stretch figure with `digits` decimals, "∞" when infinite or not a number.
pub(crate) fn fmt_stretch(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "∞".into()
    }
}

fn markdown(rows: &[Row], mesh_notes: &[(String, Vec<String>)], args: &BenchPeersArgs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# alof and its peers\n");
    let _ = writeln!(
        s,
        "Written by `alof-bench bench-peers` ({} build{}) on {}, {} core(s). Peers: {}.\n",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        if cfg!(feature = "peers") {
            ", feature `peers`"
        } else {
            ""
        },
        std::env::consts::ARCH,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        peer_versions(args)
    );
    let _ = writeln!(
        s,
        "Every method gets the same cleaned mesh (the components alof charts with its default \
         options, which cut closed components open; V, F are its counts) and \
         every output OBJ is scored by the same code as `alof metrics`. Each mesh is translated to \
         centre its bounding box at the origin (no figure changes). time: in-process seconds \
         of the method alone (no file I/O, no interpreter start-up), one run (alof: after one \
         warm-up run). L², L∞: Sander's stretch, area-normalised (ideal 1; ∞ when a triangle has \
         zero UV area). flipped: triangles with negative UV area (mirrored charts, whose total UV \
         area is negative, count in full and are named in the note). overlaps: pairs of \
         non-adjacent UV triangles whose interiors overlap. bnd ×: crossing boundary edges. \
         charts: connected UV pieces. Time cap per Python run: {:.0} s.\n",
        args.timeout
    );
    let _ = writeln!(
        s,
        "| mesh | V | F | method | time s | L² | L∞ | flipped | overlaps | bnd × | charts | note |"
    );
    let _ = writeln!(s, "|---|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|---|");
    for r in rows {
        let note = r.note.replace('|', "/").replace('\n', " ");
        match (&r.score, r.seconds) {
            (Some(sc), Some(t)) => {
                let d = &sc.distortion;
                let o = &sc.overlap;
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} | {} | {} |",
                    r.mesh,
                    r.vertices,
                    r.faces,
                    r.method,
                    t,
                    fmt_stretch(d.l2, 4),
                    fmt_stretch(d.linf, 3),
                    d.flipped,
                    o.overlapping_pairs,
                    o.boundary_intersections,
                    sc.charts,
                    note
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | – | – | – | – | – | – | – | {} |",
                    r.mesh, r.vertices, r.faces, r.method, note
                );
            }
        }
    }
    if !mesh_notes.is_empty() {
        let _ = writeln!(s, "\nMeshes:\n");
        for (name, notes) in mesh_notes {
            let _ = writeln!(s, "- {name}: {}", notes.join("; "));
        }
    }
    s
}
