//! `alof render`: pictures of a UV map (an OBJ file with `vt`), and the pictures of
//! `alof flatten --png PREFIX`.
//!
//! Faces are fan-triangulated per face corner as in `alof metrics` (seams kept), then drawn
//! by `alof-render`: the UV layout coloured by per-triangle stretch (PNG or SVG, by the
//! extension) and the checkerboard 3D views (PNG). Every file is written atomically; output
//! paths are checked before any work.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use alof::Parameterization;
use alof::io::{RawMesh, UvLayer};
use alof_render::{
    CheckerOptions, LayoutOptions, RenderError, UvMesh, Wireframe, layout_svg, render_checker,
    render_layout,
};

use crate::BadInput;
use crate::args::{RenderArgs, WireframeArg};
use crate::flatten::check_output_path;

/// The picture options of one run.
pub struct Pictures {
    /// Layout picture options.
    pub layout: LayoutOptions,
    /// Checker views options.
    pub checker: CheckerOptions,
}

impl Pictures {
    /// The defaults with `title` on both pictures.
    pub fn with_title(title: &str) -> Pictures {
        Pictures {
            layout: LayoutOptions::default().with_title(title),
            checker: CheckerOptions::default().with_title(title),
        }
    }
}

/// Which kind of layout file a path asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LayoutFormat {
    Png,
    Svg,
}

fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn layout_format(path: &Path) -> Result<LayoutFormat> {
    match extension(path).as_str() {
        "png" => Ok(LayoutFormat::Png),
        "svg" => Ok(LayoutFormat::Svg),
        _ => Err(BadInput(format!(
            "--layout {}: the file name must end in .png or .svg",
            path.display()
        ))
        .into()),
    }
}

fn check_png(path: &Path, flag: &str) -> Result<()> {
    if extension(path) != "png" {
        return Err(BadInput(format!(
            "{flag} {}: the file name must end in .png",
            path.display()
        ))
        .into());
    }
    Ok(())
}

/// A renderer error as a command-line error (bad input: exit code 1, unless the encoder
/// failed).
fn render_error(e: RenderError, what: &str) -> anyhow::Error {
    if e.is_bad_input() {
        BadInput(format!("{what}: {e}")).into()
    } else {
        anyhow::Error::new(e).context(what.to_string())
    }
}

/// Draws the layout into `path` (PNG or SVG by its extension); returns the summary line.
pub fn write_layout(mesh: &UvMesh, path: &Path, opts: &LayoutOptions) -> Result<String> {
    let start = Instant::now();
    let format = layout_format(path)?;
    let what = format!("drawing the UV layout for {}", path.display());
    let (stats, size) = match format {
        LayoutFormat::Png => {
            let render = render_layout(mesh, opts).map_err(|e| render_error(e, &what))?;
            alof::io::write_atomic(path, |w| render.image.write_png(w))?;
            let size = format!("{}×{} px", render.image.width(), render.image.height());
            (render.stats, size)
        }
        LayoutFormat::Svg => {
            let render = layout_svg(mesh, opts).map_err(|e| render_error(e, &what))?;
            alof::io::write_atomic(path, |w| w.write_all(render.svg.as_bytes()))?;
            let size = format!("{} KiB SVG", render.svg.len().div_ceil(1024));
            (render.stats, size)
        }
    };
    let mut notes = String::new();
    if stats.non_finite_uv > 0 {
        notes.push_str(&format!(
            ", {} triangles with NaN/inf UVs not drawn",
            stats.non_finite_uv
        ));
    }
    if stats.unmeasured > 0 {
        notes.push_str(&format!(", {} degenerate in 3D (grey)", stats.unmeasured));
    }
    Ok(format!(
        "  layout     {} ({size}, {:.0} ms): colours = L² stretch per triangle {:.3}–{:.3} (log), {} flipped in magenta, {} boundary + {} seam edges{}{notes}",
        path.display(),
        start.elapsed().as_secs_f64() * 1e3,
        stats.scale.lo,
        stats.scale.hi,
        stats.distortion.flipped,
        stats.boundary_edges,
        stats.seam_edges,
        if stats.wireframe { ", wireframe" } else { "" },
    ))
}

/// Draws the checkerboard views into `path` (PNG); returns the summary line.
pub fn write_checker(mesh: &UvMesh, path: &Path, opts: &CheckerOptions) -> Result<String> {
    let start = Instant::now();
    check_png(path, "--checker")?;
    let what = format!("drawing the checker views for {}", path.display());
    let render = render_checker(mesh, opts).map_err(|e| render_error(e, &what))?;
    alof::io::write_atomic(path, |w| render.image.write_png(w))?;
    Ok(format!(
        "  checker    {} ({}×{} px, {:.0} ms): {} views, {} checker squares per UV unit",
        path.display(),
        render.image.width(),
        render.image.height(),
        start.elapsed().as_secs_f64() * 1e3,
        render.tiles.len(),
        trim(render.checks),
    ))
}

fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The two picture paths of `--png PREFIX`: PREFIX-layout.png and PREFIX-checker.png.
pub fn png_paths(prefix: &Path) -> (PathBuf, PathBuf) {
    let name = prefix
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (
        prefix.with_file_name(format!("{name}-layout.png")),
        prefix.with_file_name(format!("{name}-checker.png")),
    )
}

/// Checks `--png PREFIX` before any work: a file name part, and both paths writable.
pub fn check_png_prefix(prefix: &Path) -> Result<()> {
    if prefix.file_name().is_none() || prefix.as_os_str().to_string_lossy().ends_with('/') {
        return Err(BadInput(format!(
            "--png {}: give a file name prefix such as out/face (writes out/face-layout.png and out/face-checker.png)",
            prefix.display()
        ))
        .into());
    }
    let (layout, checker) = png_paths(prefix);
    check_output_path(&layout)?;
    check_output_path(&checker)
}

/// The pictures of `alof flatten --png PREFIX`, from the in-memory result: the cleaned
/// mesh's kept triangles with one UV per cleaned vertex. Returns the summary lines.
pub fn write_flatten_pictures(
    result: &Parameterization,
    name: &str,
    prefix: &Path,
) -> Result<Vec<String>> {
    let mesh = &result.mesh.mesh;
    let kept: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .zip(&result.triangle_has_uv)
        .filter(|(_, has)| **has)
        .map(|(t, _)| *t)
        .collect();
    let uv_mesh = UvMesh::new(&mesh.positions, &kept, &result.uv, &kept)
        .map_err(|e| render_error(e, "drawing the result"))?;
    let (layout, checker) = png_paths(prefix);
    let pictures = Pictures::with_title(&title_of(Path::new(name)));
    Ok(vec![
        write_layout(&uv_mesh, &layout, &pictures.layout)?,
        write_checker(&uv_mesh, &checker, &pictures.checker)?,
    ])
}

/// The pictures of a UV map read from an OBJ file (used by `flatten --png` with
/// constraints, on the OBJ it has just written).
pub fn write_obj_pictures(obj: &Path, title: &str, prefix: &Path) -> Result<Vec<String>> {
    let (raw, layer) = read_uv_map(obj)?;
    let (tris, uv_tris) = crate::metrics_cmd::fan_triangles(&raw, &layer);
    let uv_mesh = UvMesh::new(&raw.positions, &tris, &layer.uv, &uv_tris)
        .map_err(|e| render_error(e, &format!("drawing {}", obj.display())))?;
    let (layout, checker) = png_paths(prefix);
    let pictures = Pictures::with_title(title);
    Ok(vec![
        write_layout(&uv_mesh, &layout, &pictures.layout)?,
        write_checker(&uv_mesh, &checker, &pictures.checker)?,
    ])
}

fn title_of(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads an OBJ file with texture coordinates; a file without them is bad input.
fn read_uv_map(path: &Path) -> Result<(RawMesh, UvLayer)> {
    let (raw, layer) = alof::io::read_obj_with_uv(path)?;
    let Some(layer) = layer else {
        return Err(BadInput(format!(
            "{} has no texture coordinates: `alof render` draws a UV map, an OBJ file whose \
             faces reference `vt` lines (`f v/vt …` or `f v/vt/vn …`); flatten the mesh first \
             (`alof flatten MESH -o OUT.obj --png PREFIX` draws the result directly)",
            path.display()
        ))
        .into());
    };
    Ok((raw, layer))
}

/// Parses `--range LO:HI`.
fn parse_range(text: &str) -> Result<(f64, f64)> {
    let bad = || {
        BadInput(format!(
            "--range {text}: expected LO:HI with 0 < LO < HI, e.g. 1:2"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(bad().into());
    }
    Ok((lo, hi))
}

/// `alof render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    if args.layout.is_none() && args.checker.is_none() {
        return Err(BadInput(
            "nothing to draw: give --layout LAYOUT.png|.svg and/or --checker VIEWS.png".into(),
        )
        .into());
    }
    if let Some(p) = &args.layout {
        layout_format(p)?;
        check_output_path(p)?;
    }
    if let Some(p) = &args.checker {
        check_png(p, "--checker")?;
        check_output_path(p)?;
    }
    let range = args.range.as_deref().map(parse_range).transpose()?;
    let title = args.title.clone().unwrap_or_else(|| title_of(&args.input));
    let layout_opts = LayoutOptions::default()
        .with_title(title.clone())
        .with_size(args.size)
        .with_range(range)
        .with_wireframe(match args.wireframe {
            WireframeArg::Auto => Wireframe::Auto,
            WireframeArg::On => Wireframe::On,
            WireframeArg::Off => Wireframe::Off,
        });
    let checker_opts = CheckerOptions::default()
        .with_title(title)
        .with_size(args.view_size)
        .with_views(args.views)
        .with_checks(args.checks);

    let start = Instant::now();
    let (raw, layer) = read_uv_map(&args.input)?;
    let read_ms = start.elapsed().as_secs_f64() * 1e3;
    let (tris, uv_tris) = crate::metrics_cmd::fan_triangles(&raw, &layer);
    let mesh = UvMesh::new(&raw.positions, &tris, &layer.uv, &uv_tris)
        .map_err(|e| render_error(e, &format!("reading {}", args.input.display())))
        .with_context(|| format!("drawing {}", args.input.display()))?;
    let mut lines = vec![format!(
        "{}: {} vertices, {} faces ({} triangles), {} vt (read {read_ms:.0} ms)",
        args.input.display(),
        raw.positions.len(),
        raw.n_faces(),
        tris.len(),
        layer.uv.len()
    )];
    if let Some(p) = &args.layout {
        lines.push(write_layout(&mesh, p, &layout_opts)?);
    }
    if let Some(p) = &args.checker {
        lines.push(write_checker(&mesh, p, &checker_opts)?);
    }
    if !args.quiet {
        for line in lines {
            println!("{line}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_prefix_paths() {
        let (a, b) = png_paths(Path::new("out/face"));
        assert_eq!(a, PathBuf::from("out/face-layout.png"));
        assert_eq!(b, PathBuf::from("out/face-checker.png"));
    }

    #[test]
    fn range_parsing() {
        assert_eq!(parse_range("1:2").unwrap(), (1.0, 2.0));
        assert_eq!(parse_range(" 0.5 : 4 ").unwrap(), (0.5, 4.0));
        for bad in ["2:1", "0:1", "1", "a:b", "1:inf", "-1:2"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
    }
}
