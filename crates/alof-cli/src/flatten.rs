//! `alof flatten`: read a mesh, parameterize it (free, or with `--pin`/`--constraints`), write
//! OBJ with UVs, the pictures and the report.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;

use crate::args::FlattenArgs;
use crate::output::{Progress, default_output};
use crate::solve::{check_run_outputs, solve_and_write};

/// `alof flatten`.
pub fn run(args: &FlattenArgs) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.input));
    let mut inputs: Vec<(&str, &Path)> = vec![("input mesh", &args.input)];
    if let Some(constraints) = &args.constraints {
        inputs.push(("constraints file", constraints));
    }
    check_run_outputs(&inputs, &output, &args.solve.out)?;

    let progress = Progress::new(args.solve.out.quiet);
    progress.stage(format!("reading {}", args.input.display()));
    let start = Instant::now();
    let raw = alof::io::read_path(&args.input)?;
    let read_time = start.elapsed();
    let name = args.input.display().to_string();
    let result = if crate::pins::requested(args) {
        crate::pins::run_flatten(&raw, &name, &output, args, read_time, &progress)
    } else {
        solve_and_write(&raw, &name, &output, &args.solve, read_time, &progress)
    };
    progress.finish();
    result
}
