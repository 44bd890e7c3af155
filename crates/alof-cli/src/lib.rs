//! `alof`: flatten triangle meshes into the plane (UV parameterization) with the method of
//! Chen, Liu, Zhang, Wang, "Surface Parameterization via Aligning Optimal Local Flattening".
//!
//! A thin layer over the `alof` library: argument parsing, progress, the summary, files. The
//! binary `alof` is [`run`]; the library side exists for `alof-bench` (the benchmarks, a
//! separate binary), which reuses the editor's server, the report and the UV map score.
//! Exit codes: 0 success, 1 bad input (unreadable or unusable mesh, bad output path),
//! 2 internal failure (a numerical failure that is not the input's fault); see [`error`].
//!
//! Modules form layers; each imports only from layers below it, and no command imports
//! another command:
//!
//! 1. [`error`] (bad input, exit codes), [`output`] (output paths checked before any work,
//!    progress, console, atomic writes), [`args`] (the command line);
//! 2. [`report`] (summary and JSON report of a run), [`pictures`] (layout and checker
//!    pictures), [`uvmap`] (UV maps read from OBJ, and their score);
//! 3. [`solve`] (options, the parameterization and its outputs, shared by `flatten` and
//!    `demo`), then [`pins`] (constraints from the command line, the constrained run);
//! 4. the commands: [`flatten`], [`atlas_cmd`], [`demo`], [`metrics_cmd`], [`render_cmd`], [`edit`].

pub mod args;
pub mod atlas_cmd;
pub mod demo;
pub mod edit;
pub mod error;
pub mod flatten;
pub mod metrics_cmd;
pub mod output;
pub mod pictures;
pub mod pins;
pub mod render_cmd;
pub mod report;
pub mod solve;
pub mod uvmap;

use std::process::ExitCode;

use crate::args::{Cli, Command};

/// The `alof` program: parses the command line, runs the command, maps the outcome to the
/// exit code.
pub fn run() -> ExitCode {
    let cli: Cli = match error::parse_command_line() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Flatten(args) => flatten::run(&args),
        Command::Atlas(args) => atlas_cmd::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Metrics(args) => metrics_cmd::run(&args),
        Command::Render(args) => render_cmd::run(&args),
        Command::Edit(args) => edit::run(&args),
    };
    error::finish("alof", result)
}
