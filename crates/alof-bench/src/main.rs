//! `alof-bench`: the benchmarks of alof, out of the user's binary (`alof`). Each subcommand
//! writes a Markdown table (`--out`) and prints it:
//!
//! * `bench`: per-stage timings and peak memory on mesh files and procedural meshes, each case
//!   in a child process (`alof-bench bench-case`, hidden) so that its peak memory is its own;
//! * `bench-pins`: preparing and updating pinned solves (the real-time constraints);
//! * `bench-edit`: the editor's drag round trip over loopback, against the real server;
//! * `bench-peers`: alof and other UV unwrappers on the same meshes, scored alike;
//! * `bench-atlas`: `alof atlas` and xatlas on the same whole meshes, scored alike;
//! * `bench-python`: the Python package's `alof.flatten` beside the library call in Rust.
//!
//! Exit codes as `alof`'s: 0 success, 1 bad input, 2 internal failure.

mod args;
mod bench;
mod bench_atlas;
mod bench_edit;
mod bench_peers;
mod bench_pins;
mod bench_python;
mod subdivide;

use std::process::ExitCode;

use alof_cli::error::{finish, parse_command_line};

use crate::args::{Cli, Command};

fn main() -> ExitCode {
    let cli: Cli = match parse_command_line() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Bench(args) => bench::run(&args),
        Command::BenchCase(args) => bench::run_case(&args),
        Command::BenchPins(args) => bench_pins::run(&args),
        Command::BenchPeers(args) => bench_peers::run(&args),
        Command::BenchEdit(args) => bench_edit::run(&args),
        Command::BenchAtlas(args) => bench_atlas::run(&args),
        Command::BenchPython(args) => bench_python::run(&args),
    };
    finish("alof-bench", result)
}
