//! Command-line arguments of `alof-bench`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use alof_cli::args::SolverArg;

/// Benchmarks of alof: per-stage timings and peak memory, constraints, the editor's drag
/// round trip, alof against its peers. Each writes a Markdown table.
#[derive(Debug, Parser)]
#[command(name = "alof-bench", version, about, long_about = None)]
pub struct Cli {
    /// What to measure.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Time every stage and measure peak memory on meshes; write a Markdown table.
    Bench(BenchArgs),
    /// One benchmark case in its own process (used by `bench`).
    #[command(hide = true)]
    BenchCase(BenchCaseArgs),
    /// Time preparing and updating pinned solves (real-time constraints) on a procedural mesh.
    BenchPins(BenchPinsArgs),
    /// Run alof and its peers on the same meshes, score all with `alof metrics`; write one
    /// table.
    BenchPeers(BenchPeersArgs),
    /// Time the editor's drag round trip (solve, serialisation, HTTP over loopback).
    BenchEdit(BenchEditArgs),
    /// Run `alof atlas` and xatlas on the same meshes (whole: closed parts too), score both
    /// alike; write one table.
    BenchAtlas(BenchAtlasArgs),
    /// Time the Python package's `alof.flatten` beside the library call in Rust.
    BenchPython(BenchPythonArgs),
}

/// `alof-bench bench-python`.
#[derive(Debug, Args)]
pub struct BenchPythonArgs {
    /// Mesh files, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "../shared/meshes/face.obj"
    )]
    pub meshes: Vec<PathBuf>,
    /// Python interpreter with the package installed (`pip install ./python`).
    #[arg(long, default_value = "python3")]
    pub python: PathBuf,
    /// Rounds per mesh (each a Rust run then a Python run).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS-python.md")]
    pub out: PathBuf,
}

/// `alof-bench bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Folder of mesh files to benchmark (every .obj/.off/.ply/.stl[.gz] in it).
    #[arg(long, value_name = "DIR")]
    pub meshes: Option<PathBuf>,
    /// Vertex counts of procedural bumpy disks with holes, comma-separated (when none of this,
    /// --meshes and --subdivided is given: 2000,10000,100000,1000000,4000000).
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<usize>,
    /// Subdivided real meshes, comma-separated: `PATH@loop:K` (K steps of Loop subdivision)
    /// or `PATH@mid:K` (K midpoint 1-to-4 splits) of the mesh at PATH, cleaned first; about
    /// 4^K times its vertices. The growth exponent is fitted per base mesh and scheme.
    #[arg(long, value_delimiter = ',', value_name = "SPEC")]
    pub subdivided: Vec<String>,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS.md")]
    pub out: PathBuf,
    /// One run per case instead of the median of several.
    #[arg(long)]
    pub quick: bool,
    /// Eigen solver of every case (as `alof flatten --solver`).
    #[arg(long, value_enum, default_value_t = SolverArg::Auto)]
    pub solver: SolverArg,
}

/// `alof-bench bench-case` (internal).
#[derive(Debug, Args)]
pub struct BenchCaseArgs {
    /// A mesh path, `bumpy:N`, `PATH@mid:K` or `PATH@loop:K`.
    pub spec: String,
    /// One run only.
    #[arg(long)]
    pub once: bool,
    /// Also write the case's mesh (subdivided, if the SPEC says so) to this OFF file, so that
    /// `alof flatten` can be run on exactly that mesh (with `--solver` as given here).
    #[arg(long, value_name = "OUT.off")]
    pub write_mesh: Option<std::path::PathBuf>,
    /// Eigen solver.
    #[arg(long, value_enum, default_value_t = SolverArg::Auto)]
    pub solver: SolverArg,
}

/// `alof-bench bench-peers`.
#[derive(Debug, Args)]
pub struct BenchPeersArgs {
    /// Folder of mesh files (every .obj/.off/.ply/.stl[.gz] in it; closed and non-manifold
    /// meshes are skipped with a note).
    #[arg(long, value_name = "DIR", default_value = "../shared/meshes")]
    pub meshes: PathBuf,
    /// Only these mesh files (names in the folder), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Methods to run, comma-separated (default: all; see the module documentation).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS-peers.md")]
    pub out: PathBuf,
    /// Folder for the input and output OBJ files of every run.
    #[arg(long, value_name = "DIR", default_value = "bench-out/peers")]
    pub work: PathBuf,
    /// Time cap per peer run in seconds (the process is killed past it).
    #[arg(long, default_value_t = 120.0)]
    pub timeout: f64,
    /// Python of the peers' virtual environment (made by bench/peers/install.sh).
    #[arg(long, default_value = "bench/peers/.venv/bin/python")]
    pub python: PathBuf,
    /// The peers' driver script.
    #[arg(long, default_value = "bench/peers/run_peer.py")]
    pub script: PathBuf,
}

/// `alof-bench bench-atlas`.
#[derive(Debug, Args)]
pub struct BenchAtlasArgs {
    /// Folder of mesh files (every .obj/.off/.ply/.stl[.gz] in it, each taken whole).
    #[arg(long, value_name = "DIR", default_value = "../shared/meshes")]
    pub meshes: PathBuf,
    /// Only these mesh files (names in the folder), comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Methods to run, comma-separated: alof, xatlas.
    #[arg(long, value_delimiter = ',', default_value = "alof,xatlas")]
    pub methods: Vec<String>,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS-atlas.md")]
    pub out: PathBuf,
    /// Folder for the input and output OBJ files of every run.
    #[arg(long, value_name = "DIR", default_value = "bench-out/atlas")]
    pub work: PathBuf,
    /// Time cap per Python (xatlas) run in seconds (the process is killed past it).
    #[arg(long, default_value_t = 600.0)]
    pub timeout: f64,
    /// Python of the peers' virtual environment (made by bench/peers/install.sh).
    #[arg(long, default_value = "bench/peers/.venv/bin/python")]
    pub python: PathBuf,
    /// The peers' driver script.
    #[arg(long, default_value = "bench/peers/run_peer.py")]
    pub script: PathBuf,
}

/// `alof-bench bench-pins`.
#[derive(Debug, Args)]
pub struct BenchPinsArgs {
    /// Approximate vertex count of the procedural mesh (a bumpy disk with 3 holes).
    #[arg(long, default_value_t = 100_000)]
    pub vertices: usize,
    /// Updates (drags) timed per case.
    #[arg(long, default_value_t = 200)]
    pub updates: usize,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS-constraints.md")]
    pub out: PathBuf,
}

/// `alof-bench bench-edit`.
#[derive(Debug, Args)]
pub struct BenchEditArgs {
    /// Approximate vertex count of the procedural mesh (a bumpy disk with 3 holes).
    #[arg(long, default_value_t = 50_000)]
    pub vertices: usize,
    /// Drag updates timed per case.
    #[arg(long, default_value_t = 200)]
    pub updates: usize,
    /// Where to write the table.
    #[arg(long, default_value = "BENCHMARKS-editor.md")]
    pub out: PathBuf,
}
