//! Command-line arguments.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Flatten triangle meshes into the plane (free-boundary UV parameterization by Aligning
/// Optimal Local Flattening, Chen et al.).
#[derive(Debug, Parser)]
#[command(name = "alof", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parameterize a mesh file (OBJ, OFF, PLY, STL, glTF, optionally .gz) and write OBJ or glTF
    /// with UVs.
    Flatten(FlattenArgs),
    /// Make a texture atlas of any mesh (closed, with handles, non-manifold, several parts):
    /// charts cut where the stretch would exceed a bound, packed with padding into [0, 1]².
    Atlas(AtlasArgs),
    /// Run the whole job on a built-in procedural mesh (a bumpy sheet with holes).
    Demo(DemoArgs),
    /// Score any UV map (OBJ with vt, glTF with TEXCOORD_0): distortion, charts, overlaps.
    Metrics(MetricsArgs),
    /// Draw a UV map (OBJ with vt, glTF with TEXCOORD_0): stretch-coloured layout (PNG/SVG),
    /// checkerboard 3D views.
    Render(RenderArgs),
    /// Interactive editor: a local web page to pin, drag and save constraints (127.0.0.1 only).
    Edit(EditArgs),
}

/// Where the output UVs live.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UvScaleArg {
    /// Scaled uniformly into [0, 1]², aspect kept.
    Unit,
    /// Surface units: UV area equals surface area.
    Surface,
}

/// When to run the fold-free refinement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RefineArg {
    /// Refine; keep the result where it is fold-free and no worse than the paper's map.
    Auto,
    /// The paper's map (aspect-corrected), folds and all.
    Off,
    /// Refine and keep the result.
    Always,
}

impl SolverArg {
    /// The library's solver choice.
    pub fn solver(self) -> alof::Solver {
        match self {
            SolverArg::Auto => alof::Solver::Auto,
            SolverArg::Direct => alof::Solver::Direct,
            SolverArg::Multilevel => alof::Solver::Multilevel,
        }
    }

    /// The flag's value, as typed.
    pub fn name(self) -> &'static str {
        match self {
            SolverArg::Auto => "auto",
            SolverArg::Direct => "direct",
            SolverArg::Multilevel => "multilevel",
        }
    }
}

impl RefineArg {
    /// The library's refinement mode.
    pub fn mode(self) -> alof::RefineMode {
        match self {
            RefineArg::Auto => alof::RefineMode::Auto,
            RefineArg::Off => alof::RefineMode::Off,
            RefineArg::Always => alof::RefineMode::Always,
        }
    }
}

/// When to cut components open (seams).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CutArg {
    /// Cut handles (genus > 0) and closed components open, and add seams where the fold-free
    /// map of a chart fails.
    Auto,
    /// Never cut: closed components are an error (or skipped), handles fold.
    Off,
}

/// The eigen solver of the alignment step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Multilevel from 150k vertices per chart (falling back to direct where it does not
    /// converge), direct below.
    Auto,
    /// Sparse Cholesky factor of B and shift-invert Lanczos.
    Direct,
    /// Multilevel LOBPCG on every chart big enough (an error where it does not converge).
    Multilevel,
}

/// The energy the refinement minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EnergyArg {
    /// Symmetric Dirichlet (a barrier against flips; SLIM's default).
    SymmetricDirichlet,
    /// As-rigid-as-possible.
    Arap,
}

/// Options shared by `flatten` and `demo`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The paper's exact output: no global aspect correction, no refinement.
    #[arg(long)]
    pub raw: bool,
    /// Fold-free refinement of the paper's map.
    #[arg(long, value_enum, default_value_t = RefineArg::Auto)]
    pub refine: RefineArg,
    /// Energy of the refinement.
    #[arg(long, value_enum, default_value_t = EnergyArg::SymmetricDirichlet)]
    pub energy: EnergyArg,
    /// Seams: cut handles and closed components open, and cut where a chart's fold-free map
    /// fails (ignored with --raw).
    #[arg(long, value_enum, default_value_t = CutArg::Auto)]
    pub cut: CutArg,
    /// Eigen solver of the alignment step (§3.3).
    #[arg(long, value_enum, default_value_t = SolverArg::Auto)]
    pub solver: SolverArg,
    /// Let the refinement move the boundary across itself (a lower L² where the map wants to
    /// overlap; by default the free space around each chart is triangulated, a scaffold that
    /// keeps the map globally injective).
    #[arg(long)]
    pub allow_overlaps: bool,
    /// Maximum refinement iterations.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// The refinement stops when an iteration lowers the energy by less than this fraction.
    #[arg(long, default_value_t = 1e-5)]
    pub refine_tolerance: f64,
    /// Output UV scale.
    #[arg(long, value_enum, default_value_t = UvScaleArg::Unit)]
    pub uv_scale: UvScaleArg,
    /// Cut non-manifold edges (3+ faces) apart instead of failing.
    #[arg(long)]
    pub cut_nonmanifold: bool,
    /// Drop closed components (no boundary) with a warning instead of failing (with
    /// `--cut off` or `--raw`; `--cut auto` cuts them open).
    #[arg(long)]
    pub skip_closed: bool,
    /// The report and the pictures.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Where a run's report and pictures go (shared by `flatten`, `demo` and `atlas`).
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Write a JSON report (sizes, timings, eigenvalues, metrics) to this file (`-`: to
    /// standard output, the summary then goes to standard error).
    #[arg(long, value_name = "REPORT.json")]
    pub json: Option<PathBuf>,
    /// Also draw the result: PREFIX-layout.png (UV layout coloured by stretch) and
    /// PREFIX-checker.png (checkerboard 3D views), as `alof render` does.
    #[arg(long, value_name = "PREFIX")]
    pub png: Option<PathBuf>,
    /// No progress and no summary on the terminal (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
}

/// `alof flatten`.
#[derive(Debug, Args)]
pub struct FlattenArgs {
    /// Input mesh: .obj, .off, .ply, .stl, .glb, .gltf, each optionally .gz.
    pub input: PathBuf,
    /// Output mesh with UVs, format by extension: .obj, .glb (binary glTF) or .gltf (glTF
    /// JSON, buffer embedded); glTF splits vertices at seams and stores v as 1 − v (default:
    /// the input's name with `.uv.obj`, beside it).
    #[arg(short, long, value_name = "OUT.obj|.glb|.gltf")]
    pub output: Option<PathBuf>,
    /// Pin input vertex VERTEX (0-based, the input file's numbering) at (U, V) in the output's
    /// UV units; repeatable. With constraints the UVs are not refit into [0, 1]².
    #[arg(long = "pin", value_name = "VERTEX:U,V")]
    pub pins: Vec<String>,
    /// Constraints file: points, lines, segments, weights (JSON, see docs/constraints.md).
    #[arg(long, value_name = "FILE.json")]
    pub constraints: Option<PathBuf>,
    /// μ² of the constraints as a multiple of mean diag(B) (default 1e4, or the file's "mu").
    #[arg(long, value_name = "FACTOR")]
    pub mu: Option<f64>,
    /// Shared options.
    #[command(flatten)]
    pub solve: SolveArgs,
}

/// `alof atlas`.
#[derive(Debug, Args)]
pub struct AtlasArgs {
    /// Input mesh: .obj, .off, .ply, .stl, .glb, .gltf, each optionally .gz.
    pub input: PathBuf,
    /// Output mesh with UVs, format by extension: .obj, .glb (binary glTF) or .gltf (glTF
    /// JSON, buffer embedded); glTF splits vertices at seams and stores v as 1 − v (default:
    /// the input's name with `.uv.obj`, beside it).
    #[arg(short, long, value_name = "OUT.obj|.glb|.gltf")]
    pub output: Option<PathBuf>,
    /// Side of the square atlas in texels (16 to 8192).
    #[arg(long, default_value_t = 1024, value_name = "N")]
    pub resolution: u32,
    /// Empty texels between any two charts (at most 64).
    #[arg(long, default_value_t = 2, value_name = "PX")]
    pub padding: u32,
    /// Texel density (texels per unit of input length; default: the largest at which the
    /// charts fit the atlas).
    #[arg(long, value_name = "T")]
    pub texels_per_unit: Option<f64>,
    /// A part whose flattening has a larger Sander L² stretch is split (≥ 1).
    #[arg(long, default_value_t = 1.03, value_name = "S")]
    pub max_stretch: f64,
    /// A part whose refined map has a larger Sander L∞ stretch is split (≥ 1), down to parts
    /// of 4 triangles, never into a single-triangle chart.
    #[arg(long, default_value_t = 2.5, value_name = "S")]
    pub max_stretch_inf: f64,
    /// Keep every chart whole: no cuts of charts that fill their bounding box poorly (fewer
    /// charts and seams, a lower utilization; distortion is the same either way).
    #[arg(long)]
    pub no_packing_cuts: bool,
    /// The price of a packing cut's seam against the atlas room it saves (≥ 0): 0 makes seams
    /// free, larger values make fewer cuts, fewer charts and a lower utilization
    /// (docs/atlas.md).
    #[arg(long, default_value_t = alof::atlas::SEAM_WEIGHT, value_name = "W",
        conflicts_with = "no_packing_cuts", allow_negative_numbers = true)]
    pub seam_weight: f64,
    /// The report and the pictures.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// `alof demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output mesh with UVs: .obj, .glb or .gltf (format by extension).
    #[arg(
        short,
        long,
        value_name = "OUT.obj|.glb|.gltf",
        default_value = "demo.obj"
    )]
    pub output: PathBuf,
    /// Approximate vertex count of the procedural mesh.
    #[arg(long, default_value_t = 5000)]
    pub vertices: usize,
    /// Number of holes.
    #[arg(long, default_value_t = 3)]
    pub holes: usize,
    /// Shared options.
    #[command(flatten)]
    pub solve: SolveArgs,
}

/// `alof metrics`.
#[derive(Debug, Args)]
pub struct MetricsArgs {
    /// OBJ file (optionally .gz) whose faces reference texture coordinates (`f v/vt …`), or a
    /// glTF file (.glb, .gltf) whose triangles have TEXCOORD_0.
    pub input: PathBuf,
    /// Also write the figures as JSON to this file (`-`: to standard output, the summary then
    /// goes to standard error).
    #[arg(long, value_name = "REPORT.json")]
    pub json: Option<PathBuf>,
}

/// `alof render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// OBJ file (optionally .gz) whose faces reference texture coordinates (`f v/vt …`), or a
    /// glTF file (.glb, .gltf) whose triangles have TEXCOORD_0.
    pub input: PathBuf,
    /// Write the UV layout, triangles coloured by stretch, here (.png or .svg).
    #[arg(long, value_name = "LAYOUT.png|.svg")]
    pub layout: Option<PathBuf>,
    /// Write the checkerboard 3D views here (.png).
    #[arg(long, value_name = "VIEWS.png")]
    pub checker: Option<PathBuf>,
    /// Longer side of the layout's UV plot in pixels (64 to 8192).
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    /// Side of each checker view in pixels (64 to 4096).
    #[arg(long, default_value_t = 512)]
    pub view_size: u32,
    /// Number of checker views (1 to 8; 4 per row).
    #[arg(long, default_value_t = 4)]
    pub views: u32,
    /// Checker squares per UV unit (default: 20 across the UV bounding box).
    #[arg(long, value_name = "N")]
    pub checks: Option<f64>,
    /// Stretch range of the colour bar, e.g. 1:2 (default: from the data).
    #[arg(long, value_name = "LO:HI")]
    pub range: Option<String>,
    /// Draw every triangle edge in the layout.
    #[arg(long, value_enum, default_value_t = WireframeArg::Auto)]
    pub wireframe: WireframeArg,
    /// Title of the pictures (default: the input's file name).
    #[arg(long)]
    pub title: Option<String>,
    /// No summary on the terminal (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
}

/// When the layout draws every triangle edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum WireframeArg {
    /// When triangles are at least 12 px across on average.
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

/// The default refinement budget of a reply after a drag, in ms (`alof edit
/// --refine-budget-ms`): with the work before it and the one iteration that may end past it,
/// the reply comes within the editor's 300 ms target (docs/editor.md, "Latency").
pub const REFINE_BUDGET_MS: u64 = 180;

/// `alof edit`.
#[derive(Debug, Args)]
pub struct EditArgs {
    /// Input mesh: .obj, .off, .ply, .stl, .glb, .gltf, each optionally .gz.
    pub input: PathBuf,
    /// Constraints to start from (JSON, see docs/constraints.md).
    #[arg(long, value_name = "FILE.json")]
    pub constraints: Option<PathBuf>,
    /// Where Save writes the mesh with UVs: .obj, .glb or .gltf (default: the input's name with
    /// `.uv.obj`, beside it).
    #[arg(short, long, value_name = "OUT.obj|.glb|.gltf")]
    pub output: Option<PathBuf>,
    /// Where Save writes the constraints (default: OUT with `.constraints.json` for its
    /// extension).
    #[arg(long, value_name = "FILE.json")]
    pub save_constraints: Option<PathBuf>,
    /// TCP port on 127.0.0.1 (default 0: a free port chosen by the system).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// μ² of the constraints as a multiple of mean diag(B) (default 1e4, or the file's "mu").
    #[arg(long, value_name = "FACTOR")]
    pub mu: Option<f64>,
    /// Fold-free refinement of the free map (as in `flatten`).
    #[arg(long, value_enum, default_value_t = RefineArg::Auto)]
    pub refine: RefineArg,
    /// Cut non-manifold edges (3+ faces) apart instead of failing.
    #[arg(long)]
    pub cut_nonmanifold: bool,
    /// Drop closed components (no boundary) with a warning instead of failing.
    #[arg(long)]
    pub skip_closed: bool,
    /// The refined map after a drag is sent once this many milliseconds of refinement have
    /// passed, and the page asks for the rest (the map converges a few replies later);
    /// 0: one reply with the converged map (docs/editor.md, "Latency").
    #[arg(long, value_name = "MS", default_value_t = REFINE_BUDGET_MS)]
    pub refine_budget_ms: u64,
}
