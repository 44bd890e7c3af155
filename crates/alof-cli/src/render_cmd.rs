//! `alof render`: pictures of a UV map (an OBJ file with `vt`).
//!
//! Faces are fan-triangulated per face corner as in `alof metrics` (seams kept), then drawn
//! by [`crate::pictures`]: the UV layout coloured by per-triangle stretch (PNG or SVG, by the
//! extension) and the checkerboard 3D views (PNG). Every file is written atomically; output
//! paths are checked before any work.

use std::time::Instant;

use anyhow::{Context, Result};

use alof_render::{CheckerOptions, LayoutOptions, StretchScale, Wireframe};

use crate::args::{RenderArgs, WireframeArg};
use crate::error::BadInput;
use crate::output::{Console, check_outputs};
use crate::pictures::{check_png, layout_format, title_of, uv_mesh, write_checker, write_layout};
use crate::uvmap::{fan_triangles, read_uv_map};

/// Parses `--range LO:HI`.
fn parse_range(text: &str) -> Result<StretchScale> {
    let bad = || {
        BadInput(format!(
            "--range {text}: expected LO:HI with 0 < LO < HI, e.g. 1:2"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    StretchScale::new(lo, hi).ok_or_else(|| bad().into())
}

/// `alof render`.
pub fn run(args: &RenderArgs) -> Result<()> {
    if args.layout.is_none() && args.checker.is_none() {
        return Err(BadInput(
            "nothing to draw: give --layout LAYOUT.png|.svg and/or --checker VIEWS.png".into(),
        )
        .into());
    }
    let mut outputs = Vec::new();
    if let Some(p) = &args.layout {
        layout_format(p)?;
        outputs.push(("--layout", p.as_path()));
    }
    if let Some(p) = &args.checker {
        check_png(p, "--checker")?;
        outputs.push(("--checker", p.as_path()));
    }
    check_outputs(&[("input UV map", &args.input)], &outputs)?;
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
    let (raw, layer) = read_uv_map(
        &args.input,
        "`alof render` draws a UV map, an OBJ file whose faces reference `vt` lines \
         (`f v/vt …` or `f v/vt/vn …`) or a glTF file with `TEXCOORD_0`; flatten the mesh first (`alof flatten MESH -o OUT.obj \
         --png PREFIX` draws the result directly)",
    )?;
    let read_ms = start.elapsed().as_secs_f64() * 1e3;
    let fan = fan_triangles(&raw, &layer);
    let mesh = uv_mesh(
        &raw.positions,
        &fan.triangles,
        &layer.uv,
        &fan.uv_triangles,
        &format!("reading {}", args.input.display()),
    )
    .with_context(|| format!("drawing {}", args.input.display()))?;
    let mut lines = vec![format!(
        "{}: {} vertices, {} faces ({} triangles), {} vt (read {read_ms:.0} ms)",
        args.input.display(),
        raw.positions.len(),
        raw.n_faces(),
        fan.triangles.len(),
        layer.uv.len()
    )];
    if let Some(p) = &args.layout {
        lines.push(write_layout(&mesh, p, &layout_opts)?);
    }
    if let Some(p) = &args.checker {
        lines.push(write_checker(&mesh, p, &checker_opts)?);
    }
    Console::new(args.quiet, None).lines(&lines)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_parsing() {
        assert_eq!(
            parse_range("1:2").unwrap(),
            StretchScale { lo: 1.0, hi: 2.0 }
        );
        assert_eq!(
            parse_range(" 0.5 : 4 ").unwrap(),
            StretchScale { lo: 0.5, hi: 4.0 }
        );
        for bad in ["2:1", "0:1", "1", "a:b", "1:inf", "-1:2"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
    }
}
