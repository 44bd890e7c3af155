//! `alof._alof`: the compiled half of the Python package `alof` (python/alof/__init__.py is
//! the other half: it turns any array-like into the arrays these functions take, and wraps
//! their dicts into result objects).
//!
//! Every function here takes C-contiguous NumPy arrays of exactly one dtype (`float64`
//! positions and UVs, `int64` indices), copies them into the library's types, releases the
//! GIL for the whole solve (`Python::detach`), and returns NumPy arrays built from the
//! library's vectors plus the report as JSON text — the very JSON of the CLI's `--json`
//! (`alof_cli::report`), so that the two cannot drift apart.
//!
//! Errors: a file that cannot be opened raises `FileNotFoundError` / `PermissionError` /
//! `OSError`; the input's fault (bad shapes are caught in Python; here: indices out of range,
//! non-finite positions, closed components with `cut="off"`, bad constraints, …) raises
//! `ValueError` with the library's message; an internal or numerical failure raises
//! `RuntimeError`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use numpy::ndarray::{Array2, ArrayView1, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyRuntimeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use alof::constraints::{
    ConstraintError, ConstraintOptions, Constraints, DEFAULT_MU, Parameterizer, PointConstraint,
    Prepared, parse_constraints,
};
use alof::io::{RawMesh, UvLayer};
use alof::{Parameterization, RefineOptions};
use alof_cli::args::{
    AtlasArgs, CutArg, EnergyArg, OutputArgs, RefineArg, SolveArgs, SolverArg, UvScaleArg,
};
use alof_cli::error::BadInput;
use alof_cli::metrics_cmd::MetricsJson;
use alof_cli::output::Progress;
use alof_cli::report::{AtlasJson, CleaningJson, ConstraintsReport, Report, cleaning_notes};

/// An error as Python sees it: `ValueError` for bad input, `RuntimeError` otherwise.
fn py_err(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if let Some(alof::io::ReadError::Io { source, .. }) = e.downcast_ref::<alof::io::ReadError>() {
        return match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
            _ => PyOSError::new_err(message),
        };
    }
    if let Some(w) = e.downcast_ref::<alof::io::WriteError>() {
        return match w {
            alof::io::WriteError::Io { source, .. }
                if source.kind() == std::io::ErrorKind::InvalidInput =>
            {
                PyValueError::new_err(message)
            }
            alof::io::WriteError::Io { source, .. }
                if source.kind() == std::io::ErrorKind::PermissionDenied =>
            {
                PyPermissionError::new_err(message)
            }
            alof::io::WriteError::MissingFolder { .. } => PyFileNotFoundError::new_err(message),
            alof::io::WriteError::IsDirectory { .. } => PyIsADirectoryError::new_err(message),
            _ => PyOSError::new_err(message),
        };
    }
    let bad = e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<alof::Error>()
            .is_some_and(|e| e.is_bad_input())
        || e.downcast_ref::<ConstraintError>()
            .is_some_and(|e| e.is_bad_input())
        || e.downcast_ref::<alof::io::ReadError>().is_some();
    if bad {
        PyValueError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

fn value_error(message: String) -> PyErr {
    PyValueError::new_err(message)
}

/// The mesh of `vertices` (n×3 float64) and `faces` (m×3 int64), each index checked against
/// the vertex count (negative and too large indices name the face and the corner).
fn raw_mesh(
    vertices: &PyReadonlyArray2<'_, f64>,
    faces: &PyReadonlyArray2<'_, i64>,
) -> PyResult<RawMesh> {
    let v = vertices.as_array();
    let f = faces.as_array();
    if v.ncols() != 3 || f.ncols() != 3 {
        return Err(value_error(format!(
            "expected V of shape (n, 3) and F of shape (m, 3), got {:?} and {:?}",
            v.shape(),
            f.shape()
        )));
    }
    let n = v.nrows();
    if n > u32::MAX as usize {
        return Err(value_error(format!(
            "V has {n} rows: alof indexes vertices with 32 bits (at most {})",
            u32::MAX
        )));
    }
    let positions: Vec<[f64; 3]> = v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let triangles = index_triangles(f, n, |t, k, i| {
        format!(
            "face {t}, corner {k}: vertex index {i} is out of range: V has {n} rows \
             (indices 0 to {})",
            n.saturating_sub(1)
        )
    })?;
    Ok(RawMesh::from_triangles(positions, &triangles))
}

/// Rows of 3 indices, each checked to be in `0..bound` (`out_of_range(row, column, index)`
/// is the message otherwise).
fn index_triangles(
    rows: ArrayView2<'_, i64>,
    bound: usize,
    out_of_range: impl Fn(usize, usize, i64) -> String,
) -> PyResult<Vec<[u32; 3]>> {
    let mut triangles = Vec::with_capacity(rows.nrows());
    for (t, row) in rows.rows().into_iter().enumerate() {
        let mut tri = [0u32; 3];
        for (c, &i) in row.iter().enumerate() {
            if i < 0 || i as u64 >= bound as u64 {
                return Err(value_error(out_of_range(t, c, i)));
            }
            tri[c] = i as u32;
        }
        triangles.push(tri);
    }
    Ok(triangles)
}

/// A UV map: one UV per point, and each triangle's three points.
type UvArrays = (Vec<[f64; 2]>, Vec<[u32; 3]>);

/// A UV map's arrays checked against the mesh: `uv` (k×2) and `uv_faces` (one row of 3
/// indices into `uv` per row of `faces`, named `faces_name` in messages).
fn uv_arrays(
    uv: &PyReadonlyArray2<'_, f64>,
    uv_faces: &PyReadonlyArray2<'_, i64>,
    faces: &PyReadonlyArray2<'_, i64>,
    faces_name: &str,
) -> PyResult<UvArrays> {
    let (uv, uv_faces) = (uv.as_array(), uv_faces.as_array());
    if uv.ncols() != 2 || uv_faces.ncols() != 3 || uv_faces.nrows() != faces.as_array().nrows() {
        return Err(value_error(format!(
            "expected uv of shape (k, 2) and uv_faces of the shape of {faces_name} ({:?}), got \
             {:?} and {:?}",
            faces.as_array().shape(),
            uv.shape(),
            uv_faces.shape()
        )));
    }
    let k = uv.nrows();
    let corners = index_triangles(uv_faces, k, |t, c, i| {
        format!("uv_faces[{t}, {c}] = {i} is out of range: uv has {k} rows")
    })?;
    Ok((
        uv.rows().into_iter().map(|r| [r[0], r[1]]).collect(),
        corners,
    ))
}

fn array2<T: numpy::Element>(py: Python<'_>, rows: Vec<[T; 2]>) -> Bound<'_, PyArray2<T>> {
    let n = rows.len();
    let flat: Vec<T> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("n rows of 2")
        .into_pyarray(py)
}

fn array3<'py>(py: Python<'py>, rows: &[[u32; 3]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = rows.iter().flatten().map(|&i| i64::from(i)).collect();
    Array2::from_shape_vec((rows.len(), 3), flat)
        .expect("n rows of 3")
        .into_pyarray(py)
}

/// A map as Python gets it: `uv` (k×2), `uv_faces` (m×3 into `uv`), `faces` (m×3 into the
/// input's V), `vertex` (k: the input vertex of each UV row), `face` (m: the input face of
/// each triangle) and the report as JSON text.
fn map_dict<'py>(
    py: Python<'py>,
    map: &Parameterization,
    report: &Report,
) -> PyResult<Bound<'py, PyDict>> {
    let arrays = map.obj_arrays();
    let clean = &map.mesh;
    let vertex: Vec<i64> = clean.vertex_origin.iter().map(|&v| i64::from(v)).collect();
    let face: Vec<i64> = clean
        .face_origin
        .iter()
        .zip(&map.triangle_has_uv)
        .filter(|&(_, &has)| has)
        .map(|(&f, _)| i64::from(f))
        .collect();
    let d = PyDict::new(py);
    d.set_item("uv", array2(py, arrays.uv))?;
    d.set_item("uv_faces", array3(py, &arrays.face_uv))?;
    d.set_item("faces", array3(py, &arrays.faces))?;
    d.set_item("vertex", PyArray1::from_vec(py, vertex))?;
    d.set_item("face", PyArray1::from_vec(py, face))?;
    d.set_item("report", json(report)?)?;
    // What the CLI prints as warnings (cleaning, failed refinements, overlaps, constraints).
    d.set_item("warnings", report.warnings())?;
    Ok(d)
}

fn json(value: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(format!("report: {e}")))
}

/// The CLI's shared options (`alof flatten`'s flags) from the Python keywords, so that the
/// library options are made by the CLI's own code (`alof_cli::solve::options`).
#[allow(clippy::too_many_arguments)]
fn solve_args(
    refine: &str,
    cut: &str,
    raw: bool,
    cut_nonmanifold: bool,
    skip_closed: bool,
    uv_scale: &str,
    allow_overlaps: bool,
    solver: &str,
) -> PyResult<SolveArgs> {
    let bad = |what: &str, value: &str, choices: &str| {
        value_error(format!("{what}={value:?}: expected one of {choices}"))
    };
    let refine = match refine {
        "auto" => RefineArg::Auto,
        "off" => RefineArg::Off,
        "always" => RefineArg::Always,
        other => return Err(bad("refine", other, "\"auto\", \"off\", \"always\"")),
    };
    let cut = match cut {
        "auto" => CutArg::Auto,
        "off" => CutArg::Off,
        other => return Err(bad("cut", other, "\"auto\", \"off\"")),
    };
    let uv_scale = match uv_scale {
        "unit" => UvScaleArg::Unit,
        "surface" => UvScaleArg::Surface,
        other => return Err(bad("uv_scale", other, "\"unit\", \"surface\"")),
    };
    let solver = match solver {
        "auto" => SolverArg::Auto,
        "direct" => SolverArg::Direct,
        "multilevel" => SolverArg::Multilevel,
        other => return Err(bad("solver", other, "\"auto\", \"direct\", \"multilevel\"")),
    };
    let defaults = RefineOptions::default();
    Ok(SolveArgs {
        raw,
        refine,
        energy: EnergyArg::SymmetricDirichlet,
        cut,
        solver,
        allow_overlaps,
        max_iterations: defaults.max_iterations,
        refine_tolerance: defaults.tolerance,
        uv_scale,
        cut_nonmanifold,
        skip_closed,
        out: OutputArgs {
            json: None,
            png: None,
            quiet: true,
        },
    })
}

/// Constraints from the Python side: pins as (vertex indices, k×2 targets) and a constraints
/// document (the JSON of docs/constraints.md, as text), pins after the document's points.
fn constraints_of(
    pins: Option<(ArrayView1<'_, i64>, ArrayView2<'_, f64>)>,
    document: Option<&str>,
) -> PyResult<(Constraints, Option<f64>)> {
    let (mut constraints, mu) = match document {
        Some(text) => {
            let file =
                parse_constraints(text).map_err(|e| value_error(format!("constraints: {e}")))?;
            (file.constraints, file.mu)
        }
        None => (Constraints::default(), None),
    };
    if let Some((vertices, uv)) = pins {
        if uv.nrows() != vertices.len() || uv.ncols() != 2 {
            return Err(value_error(format!(
                "pins: {} vertices need targets of shape ({}, 2), got {:?}",
                vertices.len(),
                vertices.len(),
                uv.shape()
            )));
        }
        for (k, &vertex) in vertices.iter().enumerate() {
            if vertex < 0 {
                return Err(value_error(format!(
                    "pin {k}: vertex {vertex} is not a 0-based index"
                )));
            }
            let target = [uv[[k, 0]], uv[[k, 1]]];
            constraints.points.push(PointConstraint {
                name: Some(format!("pin {k}")),
                ..PointConstraint::new(vertex as u64, target)
            });
        }
    }
    Ok((constraints, mu))
}

/// `alof.flatten`: the free map of `alof flatten`, or with constraints its constrained run.
#[pyfunction]
#[pyo3(signature = (vertices, faces, *, refine, cut, raw, cut_nonmanifold, skip_closed,
    uv_scale, allow_overlaps, solver, pin_vertices=None, pin_uv=None, constraints=None,
    mu=None, name))]
#[allow(clippy::too_many_arguments)]
fn flatten<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    refine: &str,
    cut: &str,
    raw: bool,
    cut_nonmanifold: bool,
    skip_closed: bool,
    uv_scale: &str,
    allow_overlaps: bool,
    solver: &str,
    pin_vertices: Option<PyReadonlyArray1<'py, i64>>,
    pin_uv: Option<PyReadonlyArray2<'py, f64>>,
    constraints: Option<&str>,
    mu: Option<f64>,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = raw_mesh(&vertices, &faces)?;
    let args = solve_args(
        refine,
        cut,
        raw,
        cut_nonmanifold,
        skip_closed,
        uv_scale,
        allow_overlaps,
        solver,
    )?;
    let constrained = pin_vertices.is_some() || constraints.is_some() || mu.is_some();
    let pins = match (&pin_vertices, &pin_uv) {
        (Some(v), Some(uv)) => Some((v.as_array(), uv.as_array())),
        (None, None) => None,
        _ => {
            return Err(value_error(
                "pins: give both the vertices and the targets".into(),
            ));
        }
    };
    let (constraints, file_mu) = constraints_of(pins, constraints)?;
    let mu = mu.or(file_mu).unwrap_or(DEFAULT_MU);
    let name = name.to_string();
    let (map, report) = py
        .detach(move || -> anyhow::Result<(Parameterization, Report)> {
            let options = alof_cli::solve::options(&args);
            let (map, section) = if constrained {
                let progress = Progress::new(true);
                let (map, section) = alof_cli::pins::solve_constrained(
                    &mesh,
                    &name,
                    &constraints,
                    mu,
                    &options,
                    &progress,
                )?;
                (map, Some(section))
            } else {
                (alof::parameterize(&mesh, &options)?, None)
            };
            let report = Report::new(
                &name,
                Path::new(""),
                &mesh,
                &map,
                &options,
                Duration::ZERO,
                Duration::ZERO,
            );
            let report = match section {
                Some(section) => report.with_constraints(section),
                None => report,
            };
            Ok((map, report))
        })
        .map_err(py_err)?;
    map_dict(py, &map, &report)
}

/// `alof.atlas`: the packed atlas of `alof atlas`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, *, resolution, padding, texels_per_unit=None,
    max_stretch, max_stretch_inf, packing_cuts=true, seam_weight=None, name))]
#[allow(clippy::too_many_arguments)]
fn atlas<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    resolution: i64,
    padding: i64,
    texels_per_unit: Option<f64>,
    max_stretch: f64,
    max_stretch_inf: f64,
    packing_cuts: bool,
    seam_weight: Option<f64>,
    name: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mesh = raw_mesh(&vertices, &faces)?;
    // Values beyond u32 are refused here; the CLI's checks below name the bounds.
    let to_u32 = |what: &str, x: i64| {
        u32::try_from(x).map_err(|_| value_error(format!("{what}={x}: out of range")))
    };
    let (resolution, padding) = (
        to_u32("resolution", resolution)?,
        to_u32("padding", padding)?,
    );
    let args = AtlasArgs {
        input: PathBuf::from(name),
        output: None,
        resolution,
        padding,
        texels_per_unit,
        max_stretch,
        max_stretch_inf,
        no_packing_cuts: !packing_cuts,
        seam_weight: seam_weight.unwrap_or(alof::atlas::SEAM_WEIGHT),
        out: OutputArgs {
            json: None,
            png: None,
            quiet: true,
        },
    };
    // The CLI's checks, its messages naming keywords instead of flags ("--max-stretch 0.5:"
    // becomes "max_stretch=0.5:").
    let options = alof_cli::atlas_cmd::options(&args).map_err(|e| {
        let message = format!("{e:#}");
        let message = match message.strip_prefix("--").and_then(|m| m.split_once(' ')) {
            Some((flag, rest)) => format!("{}={rest}", flag.replace('-', "_")),
            None => message,
        };
        value_error(message)
    })?;
    let name = name.to_string();
    let (map, report) = py
        .detach(move || -> anyhow::Result<(Parameterization, Report)> {
            let atlas = alof::atlas(&mesh, &options)?;
            let report = Report::new(
                &name,
                Path::new(""),
                &mesh,
                &atlas.map,
                &options.flatten,
                Duration::ZERO,
                Duration::ZERO,
            )
            .with_atlas(AtlasJson::new(&atlas, &options));
            Ok((atlas.map, report))
        })
        .map_err(py_err)?;
    map_dict(py, &map, &report)
}

/// `alof.metrics`: the figures of `alof metrics` for any UV map (`uv_faces[t]` the UV
/// corners of `faces[t]`), as its JSON text.
#[pyfunction]
#[pyo3(signature = (vertices, faces, uv, uv_faces, *, name))]
fn metrics<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    uv: PyReadonlyArray2<'py, f64>,
    uv_faces: PyReadonlyArray2<'py, i64>,
    name: &str,
) -> PyResult<String> {
    let mesh = raw_mesh(&vertices, &faces)?;
    let (uv, corners) = uv_arrays(&uv, &uv_faces, &faces, "F")?;
    let layer = UvLayer {
        uv,
        face_uv_indices: corners.into_iter().flatten().collect(),
    };
    let name = name.to_string();
    let report = py.detach(move || {
        let score = alof::metrics::score(&mesh, &layer);
        MetricsJson::new(&name, &score, Duration::ZERO)
    });
    json(&report)
}

/// `alof.read`: the file's positions (n×3), its faces fan-triangulated (m×3, as cleaning
/// triangulates them) with the face each triangle came from, and what cleaning would change
/// (JSON text of the library's `CleanReport`, or the error cleaning stops at).
#[pyfunction]
#[pyo3(signature = (path, *, cut_nonmanifold))]
fn read<'py>(
    py: Python<'py>,
    path: PathBuf,
    cut_nonmanifold: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (mesh, elapsed, cleaning) = py
        .detach(
            move || -> anyhow::Result<(RawMesh, Duration, serde_json::Value)> {
                let start = Instant::now();
                let mesh = alof::io::read_path(&path)?;
                let elapsed = start.elapsed();
                let mut options = alof::CleanOptions::default();
                options.cut_nonmanifold = cut_nonmanifold;
                // The CLI's `cleaning` section, and its warnings as `notes`.
                let cleaning = match alof::clean(&mesh, &options) {
                    Ok(c) => {
                        let section = CleaningJson::new(
                            &c.report,
                            c.mesh.n_vertices(),
                            c.mesh.n_triangles(),
                            &[],
                        );
                        let mut value = serde_json::to_value(section)?;
                        value["notes"] = serde_json::json!(cleaning_notes(&c.report));
                        value
                    }
                    Err(e) => serde_json::json!({ "error": e.to_string() }),
                };
                Ok((mesh, elapsed, cleaning))
            },
        )
        .map_err(py_err)?;
    let mut triangles = Vec::new();
    let mut face = Vec::new();
    for f in 0..mesh.n_faces() {
        let poly = mesh.face(f);
        for j in 1..poly.len() - 1 {
            triangles.push([poly[0], poly[j], poly[j + 1]]);
            face.push(f as i64);
        }
    }
    let positions: Vec<f64> = mesh.positions.iter().flatten().copied().collect();
    let d = PyDict::new(py);
    d.set_item(
        "V",
        Array2::from_shape_vec((mesh.positions.len(), 3), positions)
            .expect("n rows of 3")
            .into_pyarray(py),
    )?;
    d.set_item("F", array3(py, &triangles))?;
    d.set_item("face", PyArray1::from_vec(py, face))?;
    let info = serde_json::json!({
        "vertices": mesh.positions.len(),
        "faces": mesh.n_faces(),
        "triangles": triangles.len(),
        "read_ms": elapsed.as_secs_f64() * 1e3,
        "cleaning": cleaning,
    });
    d.set_item("report", info.to_string())?;
    Ok(d)
}

/// `alof.write`: a map as the CLI writes it, OBJ or glTF by the extension of `path`
/// (atomically: a failed write leaves no file), over the positions `vertices`.
#[pyfunction]
#[pyo3(signature = (path, vertices, uv, faces, uv_faces, *, name))]
fn write<'py>(
    py: Python<'py>,
    path: PathBuf,
    vertices: PyReadonlyArray2<'py, f64>,
    uv: PyReadonlyArray2<'py, f64>,
    faces: PyReadonlyArray2<'py, i64>,
    uv_faces: PyReadonlyArray2<'py, i64>,
    name: &str,
) -> PyResult<()> {
    alof_cli::output::mesh_output("path", &path).map_err(py_err)?;
    let mesh = raw_mesh(&vertices, &faces)?;
    let (uv, face_uv) = uv_arrays(&uv, &uv_faces, &faces, "faces")?;
    let arrays = alof::ObjArrays {
        uv,
        faces: (0..mesh.n_faces())
            .map(|f| {
                let t = mesh.face(f);
                [t[0], t[1], t[2]]
            })
            .collect(),
        face_uv,
    };
    let name = name.to_string();
    py.detach(move || alof_cli::solve::write_arrays(&mesh, &arrays, &name, &path))
        .map_err(py_err)
}

type PreparedOf<'a> = Prepared<'a>;

self_cell::self_cell!(
    /// A parameterizer and the constraints prepared on it (which borrow it).
    struct PreparedCell {
        owner: Parameterizer,
        #[covariant]
        dependent: PreparedOf,
    }
);

/// `alof.prepare`: charts flattened and the constrained systems of a set of pinned vertices
/// factored once (§4: the precomputed basis solutions), so that each new set of targets is a
/// cheap solve.
#[pyclass(frozen, module = "alof._alof")]
struct PreparedPins {
    cell: PreparedCell,
    /// The pins' structure (vertices, weights); targets change per solve.
    constraints: Constraints,
    mesh: RawMesh,
    mu: f64,
    options: alof::Options,
    name: String,
    n_clean: usize,
}

impl PreparedPins {
    /// The constraints with the pins moved to `targets` (k×2, one row per pin).
    fn with_targets(&self, targets: &PyReadonlyArray2<'_, f64>) -> PyResult<Constraints> {
        let t = targets.as_array();
        let k = self.constraints.points.len();
        if t.nrows() != k || t.ncols() != 2 {
            return Err(value_error(format!(
                "targets: expected shape ({k}, 2), one row per pinned vertex, got {:?}",
                t.shape()
            )));
        }
        let mut c = self.constraints.clone();
        for (p, row) in c.points.iter_mut().zip(t.rows()) {
            p.uv = [row[0], row[1]];
        }
        Ok(c)
    }
}

#[pymethods]
impl PreparedPins {
    #[new]
    #[pyo3(signature = (vertices, faces, pin_vertices, pin_uv=None, *, mu, refine, cut,
        cut_nonmanifold, name))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        vertices: PyReadonlyArray2<'_, f64>,
        faces: PyReadonlyArray2<'_, i64>,
        pin_vertices: PyReadonlyArray1<'_, i64>,
        pin_uv: Option<PyReadonlyArray2<'_, f64>>,
        mu: Option<f64>,
        refine: &str,
        cut: &str,
        cut_nonmanifold: bool,
        name: &str,
    ) -> PyResult<PreparedPins> {
        let mesh = raw_mesh(&vertices, &faces)?;
        let args = solve_args(
            refine,
            cut,
            false,
            cut_nonmanifold,
            false,
            "unit",
            false,
            "auto",
        )?;
        let default_targets = pin_uv.is_none();
        let n_pins = pin_vertices.as_array().len();
        let pin_uv = match pin_uv {
            Some(uv) => uv.as_array().to_owned(),
            None => Array2::zeros((n_pins, 2)),
        };
        if pin_uv.nrows() != n_pins || pin_uv.ncols() != 2 {
            return Err(value_error(format!(
                "targets: expected shape ({n_pins}, 2), one row per pinned vertex, got {:?}",
                pin_uv.shape()
            )));
        }
        let (mut constraints, _) =
            constraints_of(Some((pin_vertices.as_array(), pin_uv.view())), None)?;
        let mu = mu.unwrap_or(DEFAULT_MU);
        let options = alof_cli::solve::options(&args);
        let name = name.to_string();
        let (cell, mesh, n_clean) = py
            .detach(
                || -> Result<(PreparedCell, RawMesh, usize), anyhow::Error> {
                    let p = Parameterizer::new(&mesh, &options)?;
                    let n_clean = p.clean_mesh().mesh.n_vertices();
                    let copts = ConstraintOptions::default().with_mu(mu);
                    if default_targets {
                        // Each pin where the free map puts its vertex (its first copy).
                        let free = p.prepare(&Constraints::default(), &copts)?;
                        let mut uv = vec![[f64::NAN; 2]; n_clean];
                        free.update_uv(&Constraints::default(), &mut uv)?;
                        let origin = &p.clean_mesh().vertex_origin;
                        for pin in &mut constraints.points {
                            let first = origin.partition_point(|&o| u64::from(o) < pin.vertex);
                            if let Some(&q) = uv.get(first)
                                && origin[first] as u64 == pin.vertex
                                && q[0].is_finite()
                            {
                                pin.uv = q;
                            }
                        }
                    }
                    let cell = PreparedCell::try_new(p, |p| p.prepare(&constraints, &copts))?;
                    Ok((cell, mesh, n_clean))
                },
            )
            .map_err(py_err)?;
        let constraints = cell.borrow_dependent().constraints().clone();
        Ok(PreparedPins {
            cell,
            constraints,
            mesh,
            mu,
            options,
            name,
            n_clean,
        })
    }

    /// The refined map for the pins at `targets` (k×2): the full constrained solve (refined,
    /// fold-free, every residual in the report), as `alof flatten --pin` makes it.
    fn solve<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let constraints = self.with_targets(&targets)?;
        let (map, report) = py
            .detach(|| -> anyhow::Result<(Parameterization, Report)> {
                let prepared = self.cell.borrow_dependent();
                prepared.check_targets(&constraints)?;
                let start = Instant::now();
                let map = prepared.solve(&constraints)?;
                let solve_time = start.elapsed();
                let result = self.cell.borrow_owner().to_parameterization(&map);
                let section =
                    ConstraintsReport::new(&constraints, &map, self.mu, Duration::ZERO, solve_time);
                let report = Report::new(
                    &self.name,
                    Path::new(""),
                    &self.mesh,
                    &result,
                    &self.options,
                    Duration::ZERO,
                    Duration::ZERO,
                )
                .with_constraints(section);
                Ok((result, report))
            })
            .map_err(py_err)?;
        map_dict(py, &map, &report)
    }

    /// The paper's real-time update for the pins at `targets` (k×2): one UV per row of the
    /// refined map's `uv` (the same rows), from the precomputed basis (§4: no factorization;
    /// not refined, so it may fold). Returns (uv, milliseconds).
    fn update<'py>(
        &self,
        py: Python<'py>,
        targets: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64)> {
        let constraints = self.with_targets(&targets)?;
        let (uv, ms) = py
            .detach(|| -> anyhow::Result<(Vec<[f64; 2]>, f64)> {
                let prepared = self.cell.borrow_dependent();
                prepared.check_targets(&constraints)?;
                let start = Instant::now();
                let mut uv = vec![[f64::NAN; 2]; self.n_clean];
                prepared.update_uv(&constraints, &mut uv)?;
                let ms = start.elapsed().as_secs_f64() * 1e3;
                for p in &mut uv {
                    if !p[0].is_finite() {
                        *p = [0.0, 0.0];
                    }
                }
                Ok((uv, ms))
            })
            .map_err(py_err)?;
        Ok((array2(py, uv), ms))
    }

    /// The arrays every map of these pins shares (`uv_faces`, `faces`, `vertex`, `face`),
    /// and the pins' current targets (k×2).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let clean = self.cell.borrow_owner().clean_mesh();
        let triangles = &clean.mesh.triangles;
        let faces: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| clean.vertex_origin[v as usize]))
            .collect();
        let d = PyDict::new(py);
        d.set_item("uv_faces", array3(py, triangles))?;
        d.set_item("faces", array3(py, &faces))?;
        let vertex: Vec<i64> = clean.vertex_origin.iter().map(|&v| i64::from(v)).collect();
        d.set_item("vertex", PyArray1::from_vec(py, vertex))?;
        let face: Vec<i64> = clean.face_origin.iter().map(|&f| i64::from(f)).collect();
        d.set_item("face", PyArray1::from_vec(py, face))?;
        let targets: Vec<[f64; 2]> = self.constraints.points.iter().map(|p| p.uv).collect();
        d.set_item("targets", array2(py, targets))?;
        Ok(d)
    }

    /// The number of pins (rows of `targets`).
    #[getter]
    fn n_pins(&self) -> usize {
        self.constraints.points.len()
    }
}

/// The compiled half of the `alof` package (see `alof/__init__.py`).
#[pymodule]
fn _alof(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(flatten, m)?)?;
    m.add_function(wrap_pyfunction!(atlas, m)?)?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_class::<PreparedPins>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
