//! `alof atlas`: read a mesh, make a packed texture atlas of it ([`alof::atlas`]), write OBJ
//! with UVs in [0, 1]², the pictures and the report.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};

use alof::AtlasOptions;

use crate::args::AtlasArgs;
use crate::error::BadInput;
use crate::output::{Progress, default_output};
use crate::report::{AtlasJson, Report};
use crate::solve::{check_run_outputs, write_outputs};

/// The library's options from the command line, or what is wrong with them.
pub fn options(args: &AtlasArgs) -> Result<AtlasOptions> {
    let bad = |flag: &str, value: String, what: &str| -> anyhow::Error {
        BadInput(format!("{flag} {value}: {what}")).into()
    };
    if !(args.max_stretch >= 1.0 && args.max_stretch.is_finite()) {
        return Err(bad(
            "--max-stretch",
            args.max_stretch.to_string(),
            "give a finite stretch of 1 or more (1.03 by default)",
        ));
    }
    if args.max_stretch_inf.is_nan() || args.max_stretch_inf < 1.0 {
        return Err(bad(
            "--max-stretch-inf",
            args.max_stretch_inf.to_string(),
            "give a stretch of 1 or more (2.5 by default)",
        ));
    }
    // The packer and the padding check hold a few bytes per texel and scan a (2·padding + 1)
    // window: 8192² texels and a padding of 64 keep both within seconds and ~1.3 GB.
    if !(16..=8192).contains(&args.resolution) {
        return Err(bad(
            "--resolution",
            args.resolution.to_string(),
            "give an atlas side from 16 to 8192 texels",
        ));
    }
    if args.padding > 64 || args.padding >= args.resolution / 4 {
        return Err(bad(
            "--padding",
            args.padding.to_string(),
            "give at most 64 texels, and fewer than a quarter of --resolution",
        ));
    }
    if let Some(t) = args.texels_per_unit
        && !(t > 0.0 && t.is_finite())
    {
        return Err(bad(
            "--texels-per-unit",
            t.to_string(),
            "give a positive, finite density (or leave it out: the largest that fits)",
        ));
    }
    if !(args.seam_weight >= 0.0 && args.seam_weight.is_finite()) {
        return Err(bad(
            "--seam-weight",
            args.seam_weight.to_string(),
            "give a finite weight of 0 or more (0: seams cost nothing; larger: fewer cuts)",
        ));
    }
    let mut options = AtlasOptions::default();
    options.max_stretch = args.max_stretch;
    options.max_stretch_inf = args.max_stretch_inf;
    options.compact = !args.no_packing_cuts;
    options.seam_weight = args.seam_weight;
    options.packing.resolution = args.resolution;
    options.packing.padding = args.padding;
    options.packing.texels_per_unit = args.texels_per_unit;
    Ok(options)
}

/// `alof atlas`.
pub fn run(args: &AtlasArgs) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.input));
    check_run_outputs(&[("input mesh", &args.input)], &output, &args.out)?;
    let options = options(args)?;

    let progress = Progress::new(args.out.quiet);
    progress.stage(format!("reading {}", args.input.display()));
    let start = Instant::now();
    let raw = alof::io::read_path(&args.input)?;
    let read_time = start.elapsed();
    let name = args.input.display().to_string();
    progress.stage(format!(
        "making the atlas of {name} ({} vertices, {} faces)",
        raw.positions.len(),
        raw.n_faces()
    ));
    let atlas =
        alof::atlas(&raw, &options).with_context(|| format!("making the atlas of {name}"))?;
    let result = write_outputs(
        &raw,
        &atlas.map,
        &name,
        Path::new(&output),
        &args.out,
        &progress,
        |write_time| {
            Report::new(
                &name,
                &output,
                &raw,
                &atlas.map,
                &options.flatten,
                read_time,
                write_time,
            )
            .with_atlas(AtlasJson::new(&atlas, &options))
        },
    );
    progress.finish();
    result
}
