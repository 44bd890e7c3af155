//! `alof demo`: the whole job on a built-in procedural mesh, no input file needed.

use std::time::Duration;

use anyhow::Result;

use alof::io::RawMesh;
use alof::shapes::{bumpy_disk_max_holes, bumpy_disk_with_holes};

use crate::args::DemoArgs;
use crate::error::BadInput;
use crate::output::Progress;
use crate::solve::{check_run_outputs, solve_and_write};

/// Seed of the demo mesh: the same demo every run.
const DEMO_SEED: u64 = 2024;

/// `alof demo`.
pub fn run(args: &DemoArgs) -> Result<()> {
    check_run_outputs(&[], &args.output, &args.solve.out)?;
    let vertices = args.vertices.max(16);
    let max_holes = bumpy_disk_max_holes(vertices);
    if args.holes > max_holes {
        return Err(BadInput(format!(
            "--holes {}: a demo mesh of {vertices} vertices has room for at most {max_holes} holes \
             (raise --vertices or lower --holes)",
            args.holes
        ))
        .into());
    }
    let progress = Progress::new(args.solve.out.quiet);
    progress.stage("building the demo mesh");
    let mesh = bumpy_disk_with_holes(vertices, args.holes, DEMO_SEED);
    let raw = RawMesh::from_triangles(mesh.positions, &mesh.triangles);
    let name = format!("demo (bumpy disk, {} holes, seed {DEMO_SEED})", args.holes);
    let result = solve_and_write(
        &raw,
        &name,
        &args.output,
        &args.solve,
        Duration::ZERO,
        &progress,
    );
    progress.finish();
    result
}
