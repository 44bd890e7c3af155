//! The run shared by `alof flatten` (free or constrained) and `alof demo`: library options
//! from the flags, the parameterization, and its outputs (the OBJ or glTF, the `--png`
//! pictures, the JSON report, the summary).
//!
//! The mesh file and the pictures are made from the same arrays ([`UvMapArrays`]), so that
//! `flatten --png` draws exactly what `alof render` draws from the written OBJ (seams as
//! seams: the 3D triangles index the input's vertices, the UV triangles the cut mesh's).

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use alof::CleanOptions;
use alof::CutMode;
use alof::io::{ObjWithUv, RawMesh, write_gltf_with_uv, write_obj_with_uv};
use alof::{Energy, ObjArrays, RefineOptions};
use alof::{Options, Parameterization, UvScale, parameterize};

use crate::args::{CutArg, EnergyArg, OutputArgs, SolveArgs, UvScaleArg};
use crate::output::{
    Console, MeshOutput, Progress, check_outputs, is_stdout, mesh_output, png_prefix_paths,
    write_json,
};
use crate::pictures::{title_of, uv_mesh, write_png_pair};
use crate::report::Report;

/// Checks, before any work, every file the run will write (`-o`, `--json`, both `--png`
/// pictures) against the `inputs` and each other, that each can be written, and that `-o`
/// names a mesh format (`.obj`, `.glb`, `.gltf`).
pub fn check_run_outputs(inputs: &[(&str, &Path)], output: &Path, out: &OutputArgs) -> Result<()> {
    let mut outputs: Vec<(&str, &Path)> = vec![("-o", output)];
    if let Some(json) = out.json.as_deref().filter(|p| !is_stdout(p)) {
        outputs.push(("--json", json));
    }
    let pictures = out.png.as_deref().map(png_prefix_paths).transpose()?;
    if let Some((layout, checker)) = &pictures {
        outputs.push(("--png", layout));
        outputs.push(("--png", checker));
    }
    check_outputs(inputs, &outputs)?;
    mesh_output("-o", output)?;
    Ok(())
}

/// Library options from the command line.
pub fn options(solve: &SolveArgs) -> Options {
    let mut clean = CleanOptions::default();
    clean.cut_nonmanifold = solve.cut_nonmanifold;
    let mut options = Options::default();
    options.raw = solve.raw;
    options.uv_scale = match solve.uv_scale {
        UvScaleArg::Unit => UvScale::UnitSquare,
        UvScaleArg::Surface => UvScale::Surface,
    };
    options.clean = clean;
    options.skip_closed = solve.skip_closed;
    options.cut = match solve.cut {
        CutArg::Auto => CutMode::Auto,
        CutArg::Off => CutMode::Off,
    };
    options.eigen.solver = solve.solver.solver();
    let mut refine = RefineOptions::default();
    refine.mode = solve.refine.mode();
    refine.energy = match solve.energy {
        EnergyArg::SymmetricDirichlet => Energy::SymmetricDirichlet,
        EnergyArg::Arap => Energy::Arap,
    };
    refine.max_iterations = solve.max_iterations;
    refine.tolerance = solve.refine_tolerance;
    refine.prevent_overlaps = !solve.allow_overlaps;
    options.refine = refine;
    options
}

/// A result as the OBJ stores it (the library's [`ObjArrays`]).
pub type UvMapArrays = ObjArrays;

/// The arrays of `result`.
fn uv_map_arrays(result: &Parameterization) -> UvMapArrays {
    result.obj_arrays()
}

/// Writes the mesh file (atomically), in the format of `output`'s extension ([`mesh_output`]).
/// OBJ: every input vertex (`v`, full precision, the user's numbering), then [`UvMapArrays`] as
/// `vt` and `f v/vt`. glTF: the same arrays with vertices split at seams (docs/output.md).
pub fn write_arrays(raw: &RawMesh, map: &UvMapArrays, name: &str, output: &Path) -> Result<()> {
    let format = mesh_output("-o", output)?;
    let comment = match format {
        MeshOutput::Obj => format!(
            "alof {} — UV parameterization of {name}\n\
             v: the input's {} vertices in its own order; vt: one per vertex of the cleaned \
             mesh (one per side of a seam); f: the {} kept triangles in input face order",
            env!("CARGO_PKG_VERSION"),
            raw.positions.len(),
            map.faces.len()
        ),
        MeshOutput::Gltf(_) => format!(
            "alof {} — UV parameterization of {name}: the {} kept triangles in input face \
             order; one vertex per (input vertex, UV) pair, in order of first use; \
             TEXCOORD_0 = (u, 1 - v)",
            env!("CARGO_PKG_VERSION"),
            map.faces.len()
        ),
    };
    let mesh = ObjWithUv {
        comment: &comment,
        positions: &raw.positions,
        uv: &map.uv,
        faces: &map.faces,
        face_uv: &map.face_uv,
    };
    match format {
        MeshOutput::Obj => write_obj_with_uv(output, &mesh)?,
        MeshOutput::Gltf(container) => write_gltf_with_uv(output, &mesh, container)?,
    }
    Ok(())
}

/// Writes the mesh file of `result` (see [`UvMapArrays`]); also the editor's Save.
pub fn write_result(
    raw: &RawMesh,
    result: &Parameterization,
    name: &str,
    output: &Path,
) -> Result<()> {
    write_arrays(raw, &uv_map_arrays(result), name, output)
}

/// Parameterizes `raw` and writes its outputs ([`write_outputs`]): the free run of `alof
/// flatten` and `alof demo`.
pub fn solve_and_write(
    raw: &RawMesh,
    name: &str,
    output: &Path,
    solve: &SolveArgs,
    read_time: Duration,
    progress: &Progress,
) -> Result<()> {
    progress.stage(format!(
        "parameterizing {name} ({} vertices, {} faces)",
        raw.positions.len(),
        raw.n_faces()
    ));
    let options = options(solve);
    let result = parameterize(raw, &options).with_context(|| format!("flattening {name}"))?;
    write_outputs(
        raw,
        &result,
        name,
        output,
        &solve.out,
        progress,
        |write_time| Report::new(name, output, raw, &result, &options, read_time, write_time),
    )
}

/// Writes a run's outputs, each checked beforehand by the command: the mesh file (OBJ or
/// glTF), the pictures (`--png`), then the report made by `report` from the mesh file's write
/// time (JSON with `--json`, warnings and summary unless `--quiet`); shared by the free and the
/// constrained runs.
pub fn write_outputs(
    raw: &RawMesh,
    result: &Parameterization,
    name: &str,
    output: &Path,
    out: &OutputArgs,
    progress: &Progress,
    report: impl FnOnce(Duration) -> Report,
) -> Result<()> {
    progress.stage(format!("writing {}", output.display()));
    let start = Instant::now();
    let map = uv_map_arrays(result);
    write_arrays(raw, &map, name, output)?;
    let write_time = start.elapsed();
    let pictures = match &out.png {
        Some(prefix) => {
            progress.stage("drawing the pictures");
            // The arrays of the file just written, drawn as `alof render` draws that file.
            let mesh = uv_mesh(
                &raw.positions,
                &map.faces,
                &map.uv,
                &map.face_uv,
                "drawing the result",
            )?;
            write_png_pair(&mesh, prefix, &title_of(Path::new(name)))?
        }
        None => Vec::new(),
    };
    let report = report(write_time);
    if let Some(path) = &out.json {
        write_json(path, &report)?;
    }
    progress.finish();
    let console = Console::new(out.quiet, out.json.as_deref());
    console.warnings(&report.warnings());
    console.print(&report.summary())?;
    console.lines(&pictures)?;
    Ok(())
}
