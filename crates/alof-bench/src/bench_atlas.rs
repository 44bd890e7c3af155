//! `alof-bench bench-atlas`: `alof atlas` beside xatlas, on the same whole meshes in one run,
//! both outputs scored by the same code (issue #16).
//!
//! For each mesh file of the folder (sorted by name):
//!
//! 1. The file is read by [`alof::io::read_path`] and cleaned as [`alof::atlas`] cleans it
//!    ([`AtlasOptions::default`]'s `CleanOptions`: non-manifold edges cut apart, pinched
//!    vertices split, zero-area and duplicate faces dropped, polygons triangulated). Nothing
//!    else is dropped: an atlas takes every component, closed ones included. The cleaned mesh,
//!    translated to centre its bounding box at the origin (no figure changes; xatlas works in
//!    f32), is written as a plain OBJ, `input.obj`; V and F in the table are its counts.
//! 2. The methods:
//!    * `alof`: [`alof::atlas`] in-process on the *raw* mesh with [`AtlasOptions::default`]
//!      (resolution 1024 texels, padding 2 texels); time = wall time of that one call
//!      (cleaning included; one run, no warm-up). Its map is written as `alof.obj` over the
//!      vertices of `input.obj` (the atlas's triangles are the cleaned mesh's, in order), UVs
//!      in [0, 1]² of the 1024² atlas.
//!    * `xatlas`: `bench/peers/run_peer.py xatlas input.obj xatlas.obj` (the Python binding,
//!      default chart and pack options) in the peers' virtual environment, killed past
//!      `--timeout`; time = the script's measure around xatlas's own calls (no interpreter
//!      start-up, import or file I/O). The binding divides u by the atlas width and v by its
//!      height; they are multiplied back and both divided by max(width, height), so that the
//!      UVs are texel coordinates over a square atlas of side max(width, height)
//!      (`xatlas-square.obj`, the file scored; an isotropic scale of xatlas's texel layout).
//! 3. Every output OBJ is read back and scored by [`alof::metrics::score`] (as `alof metrics`):
//!    L², L∞ (Sander, area-normalised), flipped and zero-area UV triangles, overlapping
//!    triangle pairs (within and between charts), charts (connected UV pieces). On top:
//!    seam length ([`seams`], 3D units of the mesh) and utilization ([`uv_area`] / the area
//!    of the atlas square, which is [0, 1]² for both). For alof also the padding check of
//!    [`alof::Atlas::padding_check`] (texels of a chart within `padding` texels of another
//!    chart, at the resolution), and alof's own figures where they differ from the score.
//!
//! A failure, crash or timeout gets a row saying so: that is a finding. The table is written
//! to `--out` (Markdown) and printed.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};

use alof::io::{RawMesh, UvLayer};
use alof::metrics::overlap::weld_uv_seams;
use alof::metrics::{FanTriangles, UvMapScore as Score, fan_triangles, score};
use alof::{AtlasOptions, CleanMesh, clean};
use alof_cli::output::write_text;
use alof_cli::report::cleaning_notes;
use alof_cli::uvmap::read_uv_map;

use crate::args::BenchAtlasArgs;
use crate::bench_peers::{
    PythonPeer, bounding_box_centre, checked_setup, file_name, fmt_stretch, panic_message,
    python_versions, run_python_line, triangles_of, write_mesh,
};

/// Every method, in table order.
pub const METHODS: [&str; 2] = ["alof", "xatlas"];

/// The cleaned mesh both methods see.
struct Prepared {
    /// The cleaning's output (positions in the file's frame).
    cleaned: CleanMesh,
    /// Its positions translated to centre the bounding box at the origin (`input.obj`).
    centred: Vec<[f64; 3]>,
    /// What cleaning and centring changed (for the notes below the table).
    notes: Vec<String>,
}

/// The seams of a UV map, measured in 3D.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Seams {
    /// Total 3D length of the seam edges, in the mesh's units.
    pub length: f64,
    /// Number of seam edges.
    pub edges: usize,
}

/// Figures of one output OBJ.
struct Figures {
    /// The score of `alof metrics`.
    score: Score,
    /// Seams ([`seams`] on the welded UV triangles).
    seams: Seams,
    /// Σ |UV triangle area| / area of the atlas square ([0, 1]²): the fraction of the atlas
    /// that charts cover (overlaps would count twice).
    utilization: f64,
    /// UV points used by a triangle that lie outside [0, 1]² (or are not finite).
    outside: usize,
}

/// One row of the table.
struct Row {
    mesh: String,
    vertices: usize,
    faces: usize,
    method: String,
    /// Seconds of the method (see the module documentation).
    seconds: Option<f64>,
    figures: Option<Figures>,
    /// alof: texels in conflict in the padding check.
    padding_conflicts: Option<usize>,
    note: String,
}

/// The seams of a UV map: the undirected edges {a, b} of the mesh (3D vertex indices of
/// `triangles`) that two or more triangles share and that not all of them map alike, i.e. at
/// least two of them give a or b different UV indices (`uv_triangles`, corner for corner).
/// Boundary edges (one triangle) are no seams. Each seam edge counts once, with its 3D length
/// (units of `positions`). Weld the UV indices first ([`weld_uv_seams`]) when an exporter may
/// write one `vt` per corner.
pub(crate) fn seams(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv_triangles: &[[u32; 3]],
) -> Seams {
    assert_eq!(triangles.len(), uv_triangles.len());
    // (smaller vertex, larger vertex, its UV index, the other's UV index) per triangle side.
    let mut sides: Vec<(u32, u32, u32, u32)> = Vec::with_capacity(3 * triangles.len());
    for (t, uvt) in triangles.iter().zip(uv_triangles) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (ua, ub) = (uvt[k], uvt[(k + 1) % 3]);
            if a == b {
                continue;
            }
            sides.push(if a < b {
                (a, b, ua, ub)
            } else {
                (b, a, ub, ua)
            });
        }
    }
    sides.sort_unstable();
    let mut out = Seams::default();
    let mut i = 0;
    while i < sides.len() {
        let (a, b, ua, ub) = sides[i];
        let mut j = i + 1;
        let mut differs = false;
        while j < sides.len() && sides[j].0 == a && sides[j].1 == b {
            differs |= (sides[j].2, sides[j].3) != (ua, ub);
            j += 1;
        }
        if differs {
            let (p, q) = (positions[a as usize], positions[b as usize]);
            out.length += (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
            out.edges += 1;
        }
        i = j;
    }
    out
}

/// Σ |signed area| of the UV triangles, in UV units²; triangles with a non-finite point count
/// 0.
pub(crate) fn uv_area(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> f64 {
    uv_triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| uv[i as usize]);
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
            if cross.is_finite() {
                0.5 * cross.abs()
            } else {
                0.0
            }
        })
        .sum()
}

/// Scores an output OBJ (see the module documentation); the atlas square is [0, 1]².
fn figures(raw: &RawMesh, layer: &UvLayer) -> Figures {
    let s = score(raw, layer);
    let FanTriangles {
        triangles,
        uv_triangles,
    } = fan_triangles(raw, layer);
    let welded = weld_uv_seams(&triangles, &layer.uv, &uv_triangles);
    let seams = seams(&raw.positions, &triangles, &welded);
    let utilization = uv_area(&layer.uv, &uv_triangles);
    let mut used = vec![false; layer.uv.len()];
    for t in &uv_triangles {
        for &i in t {
            used[i as usize] = true;
        }
    }
    let outside = layer
        .uv
        .iter()
        .zip(&used)
        .filter(|(p, u)| **u && !p.iter().all(|x| (0.0..=1.0).contains(x)))
        .count();
    Figures {
        score: s,
        seams,
        utilization,
        outside,
    }
}

/// Reads and cleans the mesh as [`alof::atlas`] does, centres it (module documentation).
fn prepare(raw: &RawMesh) -> Result<Prepared, String> {
    let options = AtlasOptions::default();
    let cleaned =
        clean(raw, &options.flatten.clean).map_err(|e| format!("rejected by cleaning: {e}"))?;
    let r = &cleaned.report;
    let mut notes = cleaning_notes(r);
    if r.input_triangles != r.input_faces {
        notes.push(format!(
            "{} polygons fan-triangulated into {} triangles",
            r.input_faces, r.input_triangles
        ));
    }
    let positions = &cleaned.mesh.positions;
    let centre = bounding_box_centre(positions.iter().copied(), "xatlas works in f32", &mut notes);
    let centred = positions
        .iter()
        .map(|p| [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]])
        .collect();
    Ok(Prepared {
        cleaned,
        centred,
        notes,
    })
}

/// Reads an output OBJ back and scores it; the note on failure.
fn score_file(path: &Path) -> Result<(RawMesh, UvLayer), String> {
    read_uv_map(path, "the method wrote no UV map").map_err(|e| format!("output unreadable: {e:#}"))
}

/// Notes common to every scored row: triangles lost, mirrored charts, points outside.
fn score_notes(f: &Figures, n_f: usize, notes: &mut Vec<String>) {
    let s = &f.score;
    if s.triangles != n_f {
        notes.push(format!("{} of {n_f} triangles in the output", s.triangles));
    }
    if s.mirrored_charts > 0 {
        notes.push(format!(
            "{} mirrored charts ({} triangles)",
            s.mirrored_charts, s.mirrored_triangles
        ));
    }
    if s.overlap.boundary_intersections > 0 {
        notes.push(format!(
            "{} crossing boundary-edge pairs",
            s.overlap.boundary_intersections
        ));
    }
    if f.outside > 0 {
        notes.push(format!("{} UV points outside [0, 1]²", f.outside));
    }
}

/// Relative difference |a − b| / max(|a|, |b|) (0 when both are 0).
fn rel_diff(a: f64, b: f64) -> f64 {
    let m = a.abs().max(b.abs());
    if m == 0.0 { 0.0 } else { (a - b).abs() / m }
}

/// `alof::atlas` in-process on the raw mesh; fills `row`.
fn run_alof(raw: &RawMesh, prepared: Option<&Prepared>, dir: &Path, row: &mut Row) {
    let options = AtlasOptions::default();
    let start = Instant::now();
    let result = std::panic::catch_unwind(|| alof::atlas(raw, &options));
    let seconds = start.elapsed().as_secs_f64();
    let atlas = match result {
        Err(p) => {
            row.note = format!("crashed after {seconds:.2} s: {}", panic_message(&*p));
            return;
        }
        Ok(Err(e)) => {
            row.note = format!("failed after {seconds:.2} s: {e}");
            return;
        }
        Ok(Ok(atlas)) => atlas,
    };
    row.seconds = Some(seconds);
    let out = dir.join("alof.obj");
    let mut notes = Vec::new();
    // Over the vertices of input.obj: the atlas's triangle t is the cleaned mesh's triangle t
    // (checked corner for corner through the input vertex each came from).
    let arrays = atlas.map.obj_arrays();
    let cut = &atlas.map.mesh;
    let same_basis = prepared.filter(|p| {
        let c = &p.cleaned;
        c.mesh.n_triangles() == cut.mesh.n_triangles()
            && c.mesh
                .triangles
                .iter()
                .zip(&cut.mesh.triangles)
                .all(|(a, b)| {
                    (0..3)
                        .all(|k| c.vertex_origin[a[k] as usize] == cut.vertex_origin[b[k] as usize])
                })
    });
    let written = match same_basis {
        Some(p) => {
            let faces: Vec<[u32; 3]> = p
                .cleaned
                .mesh
                .triangles
                .iter()
                .zip(&atlas.map.triangle_has_uv)
                .filter(|(_, has)| **has)
                .map(|(t, _)| *t)
                .collect();
            write_mesh(
                &out,
                "alof atlas (alof-bench bench-atlas): v = the cleaned mesh of input.obj",
                &p.centred,
                &faces,
                &arrays.uv,
                &arrays.face_uv,
            )
        }
        None => {
            notes.push(
                "written over the file's vertices (the atlas's triangles are not the cleaned \
                 mesh's)"
                    .into(),
            );
            atlas
                .map
                .write_obj(raw, &out)
                .with_context(|| format!("writing {}", out.display()))
        }
    };
    if let Err(e) = written {
        row.note = format!("{e:#}");
        return;
    }
    let check = &atlas.padding_check;
    row.padding_conflicts = Some(check.conflicting_texels);
    if !check.is_ok() {
        notes.push(format!(
            "padding check: {} conflicting texels, {} points outside, {} invalid triangles{}",
            check.conflicting_texels,
            check.points_outside,
            check.invalid_triangles,
            check.first_conflict.map_or(String::new(), |[a, b]| format!(
                ", first between charts {a} and {b}"
            ))
        ));
    }
    match score_file(&out) {
        Err(e) => notes.push(e),
        Ok((out_raw, layer)) => {
            let f = figures(&out_raw, &layer);
            score_notes(&f, row.faces, &mut notes);
            // alof's own figures, where they differ from the score of its OBJ.
            if atlas.map.charts.len() != f.score.charts {
                notes.push(format!("alof reports {} charts", atlas.map.charts.len()));
            }
            if rel_diff(atlas.seam_length, f.seams.length) > 1e-9 {
                notes.push(format!("alof reports seam length {:.6}", atlas.seam_length));
            }
            if rel_diff(atlas.packing.utilization, f.utilization) > 1e-6 {
                notes.push(format!(
                    "alof's packing reports utilization {:.4}",
                    atlas.packing.utilization
                ));
            }
            row.figures = Some(f);
        }
    }
    notes.push(format!(
        "{:.4} texels/unit, {} of {} rows used, {} splits, {} merges, {} pieces cut for packing",
        atlas.packing.texels_per_unit,
        atlas.packing.rows_used,
        atlas.packing.resolution,
        atlas.splits,
        atlas.merges,
        atlas.packing_cuts
    ));
    row.note = notes.join("; ");
}

/// xatlas through `run_peer.py` on `input.obj`; fills `row`.
fn run_xatlas(args: &BenchAtlasArgs, input: &Path, dir: &Path, row: &mut Row) {
    let peer = PythonPeer {
        python: &args.python,
        script: &args.script,
        timeout: args.timeout,
    };
    let out = dir.join("xatlas.obj");
    let (seconds, line) = match run_python_line(&peer, "xatlas", input, &out, &dir.join("xatlas")) {
        Ok(r) => r,
        Err(e) => {
            row.note = e;
            return;
        }
    };
    row.seconds = Some(seconds);
    let info = &line["atlas"];
    let width = info["width"].as_f64().unwrap_or(0.0);
    let height = info["height"].as_f64().unwrap_or(0.0);
    let mut notes = Vec::new();
    let (out_raw, mut layer) = match score_file(&out) {
        Ok(r) => r,
        Err(e) => {
            row.note = e;
            return;
        }
    };
    if width > 0.0 && height > 0.0 {
        // Back to texels (u·width, v·height), over the square of side max(width, height).
        let side = width.max(height);
        for p in &mut layer.uv {
            *p = [p[0] * width / side, p[1] * height / side];
        }
        let square = dir.join("xatlas-square.obj");
        let faces = triangles_of(&out_raw);
        let face_uv: Vec<[u32; 3]> = layer
            .face_uv_indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        if let Err(e) = write_mesh(
            &square,
            "xatlas UVs in texels / max(width, height) (alof-bench bench-atlas)",
            &out_raw.positions,
            &faces,
            &layer.uv,
            &face_uv,
        ) {
            notes.push(format!("{e:#}"));
        }
        notes.push(format!(
            "xatlas's own: {}×{} texels, utilization {:.4} (covered texels / width·height), \
             {} charts, {:.4} texels/unit",
            width,
            height,
            info["utilization"].as_f64().unwrap_or(f64::NAN),
            info["charts"].as_u64().unwrap_or(0),
            info["texels_per_unit"].as_f64().unwrap_or(f64::NAN)
        ));
        if info["atlases"].as_u64().is_some_and(|n| n != 1) {
            notes.push(format!("{} atlases", info["atlases"]));
        }
    } else {
        notes.push("no atlas size in run_peer.py's line: UVs scored as written".into());
    }
    let f = figures(&out_raw, &layer);
    score_notes(&f, row.faces, &mut notes);
    row.figures = Some(f);
    row.note = notes.join("; ");
}

/// `alof-bench bench-atlas`.
pub fn run(args: &BenchAtlasArgs) -> Result<()> {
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
        eprintln!("bench-atlas: {name}");
        let raw = match alof::io::read_path(file) {
            Ok(raw) => raw,
            Err(e) => {
                mesh_notes.push((name, vec![format!("unreadable: {e}")]));
                continue;
            }
        };
        let dir = args.work.join(name.replace('.', "_"));
        fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let prepared = prepare(&raw);
        let mut notes = vec![format!(
            "file: {} vertices, {} faces",
            raw.positions.len(),
            raw.n_faces()
        )];
        let (n_v, n_f) = match &prepared {
            Ok(p) => {
                notes.extend(p.notes.iter().cloned());
                (p.cleaned.mesh.n_vertices(), p.cleaned.mesh.n_triangles())
            }
            Err(e) => {
                notes.push(e.clone());
                (raw.positions.len(), raw.n_faces())
            }
        };
        mesh_notes.push((name.clone(), notes));
        let input = dir.join("input.obj");
        if let Ok(p) = &prepared {
            write_mesh(
                &input,
                &format!("{name}: cleaned as alof atlas cleans it (alof-bench bench-atlas input)"),
                &p.centred,
                &p.cleaned.mesh.triangles,
                &[],
                &[],
            )?;
        }
        for method in &methods {
            let mut row = Row {
                mesh: name.clone(),
                vertices: n_v,
                faces: n_f,
                method: method.clone(),
                seconds: None,
                figures: None,
                padding_conflicts: None,
                note: String::new(),
            };
            let load_before = load_average();
            match (method.as_str(), &prepared) {
                ("alof", p) => run_alof(&raw, p.as_ref().ok(), &dir, &mut row),
                (_, Ok(_)) => run_xatlas(args, &input, &dir, &mut row),
                (_, Err(e)) => row.note = format!("not run: {e}"),
            }
            if let (Some(a), Some(b), Some(_)) = (load_before, load_average(), row.seconds) {
                let load = format!("load {a:.2} → {b:.2}");
                row.note = if row.note.is_empty() {
                    load
                } else {
                    format!("{}; {load}", row.note)
                };
            }
            eprintln!(
                "bench-atlas: {name} {method}: {}",
                match (&row.figures, row.seconds) {
                    (Some(f), Some(t)) => format!(
                        "{t:.3} s, {} charts, seams {:.4}, utilization {:.4}, L² {:.4}, \
                         flipped {}, overlaps {}",
                        f.score.charts,
                        f.seams.length,
                        f.utilization,
                        f.score.distortion.l2,
                        f.score.distortion.flipped,
                        f.score.overlap.overlapping_pairs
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

/// The 1-minute load average of the machine (`/proc/loadavg`; None elsewhere): the runnable
/// processes, ours and others', averaged over the last minute.
fn load_average() -> Option<f64> {
    fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// a / b with three significant decimals, "–" when either is missing or b is 0.
fn ratio(a: Option<f64>, b: Option<f64>) -> String {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 && a.is_finite() && b.is_finite() => format!("{:.3}", a / b),
        _ => "–".into(),
    }
}

fn markdown(rows: &[Row], mesh_notes: &[(String, Vec<String>)], args: &BenchAtlasArgs) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# `alof atlas` beside xatlas\n");
    let _ = writeln!(
        s,
        "Written by `alof-bench bench-atlas` ({} build, alof {}) on {}, {} core(s). Peers: {}.\n",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        env!("CARGO_PKG_VERSION"),
        std::env::consts::ARCH,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        python_versions(&args.python, &args.script)
    );
    let _ = writeln!(
        s,
        "Each mesh is taken whole (closed components too) and cleaned as `alof atlas` cleans it \
         (non-manifold edges cut apart, pinched vertices split, zero-area and duplicate faces \
         dropped); V, F are the cleaned mesh's counts. alof: `alof::atlas` on the file's mesh, \
         default options (resolution 1024, padding 2 texels); xatlas: the cleaned mesh \
         (translated to centre its bounding box at the origin), Python binding, default chart \
         and pack options (resolution chosen by xatlas, padding 0, bilinear on). Both outputs \
         are written over the cleaned mesh's vertices and scored by the same code as \
         `alof metrics`.\n\n\
         - time: seconds, one run, no warm-up. alof: wall time of the `alof::atlas` call \
         (cleaning included); xatlas: measured by run_peer.py around `Atlas()`, `add_mesh`, \
         `generate()` and reading the mesh back (what `xatlas.parametrize` does; no interpreter \
         start-up, import or file I/O). Time cap per xatlas run: {:.0} s. The note ends with the \
         machine's 1-minute load average before → after the run (runnable processes, ours \
         and others'; above the core count, the run shared the cores).\n\
         - charts: connected UV pieces of the output. seam length: Σ 3D length (mesh units) \
         of the mesh edges whose two triangles give an end vertex different UV indices (after \
         welding bit-identical UVs of one vertex).\n\
         - utilization: Σ |UV triangle area| / area of the atlas square. alof: UVs are texel \
         coordinates / 1024 in [0, 1]², the square is [0, 1]². xatlas: its UVs (the binding \
         divides u by the atlas width and v by its height) are multiplied back to texels and \
         divided by max(width, height); the square is max(width, height)² texels (the scored \
         map is `xatlas-square.obj`). xatlas's own utilization (covered texels / \
         width·height) and atlas size are in the note.\n\
         - L², L∞: Sander's stretch, area-normalised (ideal 1; ∞ when a triangle has zero UV \
         area). flipped: triangles with negative UV area. zero-area: triangles with (near) zero \
         UV area. overlaps: pairs of non-adjacent UV triangles whose interiors overlap, within \
         and between charts.\n\
         - padding conflicts (alof): texels covered by one chart within 2 texels (Chebyshev) of \
         another chart's, at 1024², by alof's independent padding check.\n",
        args.timeout
    );
    let _ = writeln!(
        s,
        "| mesh | V | F | method | time s | charts | seam length | utilization | L² | L∞ | \
         flipped | zero-area | overlaps | padding conflicts | note |"
    );
    let _ = writeln!(
        s,
        "|---|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|"
    );
    for r in rows {
        let note = r.note.replace('|', "/").replace('\n', " ");
        let time = r.seconds.map_or("–".into(), |t| format!("{t:.3}"));
        let pad = r.padding_conflicts.map_or("–".into(), |c| c.to_string());
        match &r.figures {
            Some(f) => {
                let d = &f.score.distortion;
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {} | {} | {} | {} | {} | {} | {} |",
                    r.mesh,
                    r.vertices,
                    r.faces,
                    r.method,
                    time,
                    f.score.charts,
                    f.seams.length,
                    f.utilization,
                    fmt_stretch(d.l2, 4),
                    fmt_stretch(d.linf, 3),
                    d.flipped,
                    d.zero_area,
                    f.score.overlap.overlapping_pairs,
                    pad,
                    note
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | – | – | – | – | – | – | – | – | {} | {} |",
                    r.mesh, r.vertices, r.faces, r.method, time, pad, note
                );
            }
        }
    }
    // Summary: alof against xatlas per mesh.
    let _ = writeln!(
        s,
        "\nalof / xatlas per mesh (– where a run gave no map):\n\n\
         | mesh | charts alof / xatlas | seam length ratio | time ratio |\n|---|--:|--:|--:|"
    );
    let mut meshes: Vec<&str> = rows.iter().map(|r| r.mesh.as_str()).collect();
    meshes.dedup();
    for mesh in meshes {
        let find = |m: &str| rows.iter().find(|r| r.mesh == mesh && r.method == m);
        let (a, x) = (find("alof"), find("xatlas"));
        let charts = |r: Option<&Row>| {
            r.and_then(|r| r.figures.as_ref())
                .map_or("–".into(), |f| f.score.charts.to_string())
        };
        let seam = |r: Option<&Row>| r.and_then(|r| r.figures.as_ref()).map(|f| f.seams.length);
        let time = |r: Option<&Row>| r.and_then(|r| r.seconds);
        let _ = writeln!(
            s,
            "| {mesh} | {} / {} | {} | {} |",
            charts(a),
            charts(x),
            ratio(seam(a), seam(x)),
            ratio(time(a), time(x))
        );
    }
    if !mesh_notes.is_empty() {
        let _ = writeln!(s, "\nMeshes:\n");
        for (name, notes) in mesh_notes {
            let _ = writeln!(s, "- {name}: {}", notes.join("; "));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square of two triangles sharing the diagonal (0, 2), and a third triangle on the
    /// edge (2, 3) beside them.
    fn square() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        (positions, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn shared_uv_indices_make_no_seam() {
        let (p, t) = square();
        assert_eq!(seams(&p, &t, &t), Seams::default());
    }

    #[test]
    fn a_split_edge_counts_once_with_its_3d_length() {
        let (p, t) = square();
        // The second triangle has its own copy of both diagonal vertices.
        let uv = vec![[0, 1, 2], [4, 5, 3]];
        let s = seams(&p, &t, &uv);
        assert_eq!(s.edges, 1);
        assert!((s.length - 2f64.sqrt()).abs() < 1e-15);
        // One end split is enough, and orientation does not matter.
        let uv = vec![[0, 1, 2], [0, 5, 3]];
        let t_flipped = vec![[0, 1, 2], [3, 2, 0]];
        let uv_flipped = vec![[0, 1, 2], [3, 5, 0]];
        assert_eq!(seams(&p, &t, &uv).edges, 1);
        assert_eq!(seams(&p, &t_flipped, &uv_flipped).edges, 1);
    }

    #[test]
    fn boundary_edges_and_degenerate_sides_are_no_seams() {
        let p = vec![[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]];
        assert_eq!(seams(&p, &[[0, 1, 2]], &[[7, 8, 9]]), Seams::default());
        // The collapsed side (0, 0) is skipped; the two sides (0, 2) agree.
        assert_eq!(seams(&p, &[[0, 0, 2]], &[[5, 5, 6]]), Seams::default());
    }

    #[test]
    fn an_edge_of_three_triangles_is_a_seam_when_one_differs() {
        let p = vec![
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
        ];
        let t = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        assert_eq!(seams(&p, &t, &t), Seams::default());
        let s = seams(&p, &t, &[[0, 1, 2], [1, 0, 3], [5, 1, 4]]);
        assert_eq!(
            s,
            Seams {
                length: 2.0,
                edges: 1
            }
        );
    }

    #[test]
    fn uv_area_is_unsigned() {
        let uv = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [f64::NAN, 0.0]];
        assert_eq!(uv_area(&uv, &[[0, 1, 2], [0, 2, 1]]), 1.0);
        assert_eq!(uv_area(&uv, &[[0, 1, 3]]), 0.0);
    }
}
