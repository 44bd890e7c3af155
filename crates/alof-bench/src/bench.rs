//! `alof-bench bench`: per-stage timings and peak memory on the shared meshes and on procedural meshes,
//! written as a Markdown table (BENCHMARKS.md).
//!
//! Each case runs in a child process (`alof-bench bench-case SPEC`, hidden) so that its peak resident
//! memory (VmHWM from /proc/self/status) is its own. Inside the child, the mesh is read or
//! generated first (file I/O is not timed), then the whole in-memory pipeline runs `repeat`
//! times (at least 3 and until 1 s has passed, at most 50) and the run with the median total
//! time is reported, stage by stage.
//!
//! A case is a SPEC: a mesh path, `bumpy:N` (a procedural bumpy disk of about N vertices), or
//! `PATH@mid:K` / `PATH@loop:K` (`--subdivided`): the mesh at PATH cleaned as the pipeline
//! cleans it, its triangles subdivided K times by [`crate::subdivide`] (midpoint or Loop), a
//! real surface at 4^K times the size. Reading, cleaning and subdividing the input are not
//! timed; the pipeline then runs on the subdivided triangles like on any file (cleaning
//! included).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use alof::io::RawMesh;
use alof::shapes::bumpy_disk_with_holes;
use alof::{CleanOptions, Options, TriMesh, parameterize};

use alof_cli::error::BadInput;
use alof_cli::output::{check_output_path, write_text};

use crate::args::{BenchArgs, BenchCaseArgs};
use crate::subdivide::Scheme;

/// One case's measurements, passed from child to parent as JSON.
#[derive(Debug, Serialize, Deserialize)]
struct CaseResult {
    name: String,
    vertices: usize,
    triangles: usize,
    charts: usize,
    boundary_loops: usize,
    runs: usize,
    stages_ms: Vec<(String, f64)>,
    total_ms: f64,
    /// Total without the refinement stage: the paper's method (§3) alone.
    paper_ms: f64,
    peak_mb: f64,
    l2: Option<f64>,
    linf: Option<f64>,
    flipped: usize,
    /// Flipped triangles of the paper's map (before refinement), summed over charts.
    paper_flipped: usize,
    /// Zero-area UV triangles of the output.
    #[serde(default)]
    zero_area: usize,
    /// Overlapping triangle pairs of the output (`alof::metrics::overlaps`).
    #[serde(default)]
    overlaps: usize,
    /// Crossing boundary edges of the output.
    #[serde(default)]
    boundary_crossings: usize,
    solves: usize,
    /// Stored values of the Cholesky factors, summed over charts.
    factor_nnz: usize,
    /// The factors' orderings (`amd`, `nd`, `dense`; distinct ones joined by `+`).
    ordering: String,
    /// The eigen solver paths taken (see [`eigen_paths`]).
    #[serde(default)]
    eigen_path: String,
    /// For a subdivided mesh, its base mesh and scheme (`face_holes.off, Loop`): the cases
    /// the growth exponent is fitted over.
    #[serde(default)]
    subdivided: Option<String>,
    error: Option<String>,
}

impl CaseResult {
    /// The row of a case that failed (`error`) before any figure was measured.
    fn rejected(
        spec: &Spec,
        vertices: usize,
        triangles: usize,
        peak_mb: f64,
        error: String,
    ) -> Self {
        CaseResult {
            name: spec.name(),
            vertices,
            triangles,
            charts: 0,
            boundary_loops: 0,
            runs: 0,
            stages_ms: Vec::new(),
            total_ms: 0.0,
            paper_ms: 0.0,
            peak_mb,
            l2: None,
            linf: None,
            flipped: 0,
            paper_flipped: 0,
            zero_area: 0,
            overlaps: 0,
            boundary_crossings: 0,
            solves: 0,
            factor_nnz: 0,
            ordering: String::new(),
            eigen_path: String::new(),
            subdivided: spec.group(),
            error: Some(error),
        }
    }
}

/// A benchmark case: `bumpy:N`, a mesh path, or `PATH@mid:K` / `PATH@loop:K`.
#[derive(Clone, Debug, PartialEq)]
enum Spec {
    /// A procedural bumpy disk of about N vertices.
    Bumpy(usize),
    /// A mesh file.
    File(PathBuf),
    /// A mesh file, cleaned, then subdivided `steps` times.
    Subdivided {
        path: PathBuf,
        scheme: Scheme,
        steps: usize,
    },
}

impl Spec {
    /// Parses a SPEC. A path whose last `@` is followed by exactly `mid:K` or `loop:K`, K a
    /// whole number, is subdivided; anything else is a path (other `@`s belong to it).
    fn parse(spec: &str) -> Result<Spec, BadInput> {
        if let Some(n) = spec.strip_prefix("bumpy:") {
            return n
                .parse()
                .map(Spec::Bumpy)
                .map_err(|_| BadInput(format!("bad vertex count in {spec}")));
        }
        if let Some((path, suffix)) = spec.rsplit_once('@') {
            let subdivided = [Scheme::Midpoint, Scheme::Loop].into_iter().find_map(|s| {
                let k = suffix.strip_prefix(s.keyword())?.strip_prefix(':')?;
                let steps = k
                    .bytes()
                    .all(|b| b.is_ascii_digit())
                    .then(|| k.parse::<usize>().ok())??;
                Some((s, steps))
            });
            if let Some((scheme, steps)) = subdivided {
                return Ok(Spec::Subdivided {
                    path: PathBuf::from(path),
                    scheme,
                    steps,
                });
            }
        }
        Ok(Spec::File(PathBuf::from(spec)))
    }

    fn file_name(path: &Path) -> String {
        path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    /// The case's name in the table (`face_holes.off`, `face_holes.off, Loop ×4`; a bumpy
    /// disk's name says its holes, known once generated: see [`load`]).
    fn name(&self) -> String {
        match self {
            Spec::Bumpy(n) => format!("bumpy:{n}"),
            Spec::File(path) => Spec::file_name(path),
            Spec::Subdivided {
                path,
                scheme,
                steps,
            } => format!("{}, {} ×{steps}", Spec::file_name(path), scheme.label()),
        }
    }

    /// For a subdivided mesh, its base mesh and scheme (`face_holes.off, Loop`).
    fn group(&self) -> Option<String> {
        match self {
            Spec::Subdivided { path, scheme, .. } => {
                Some(format!("{}, {}", Spec::file_name(path), scheme.label()))
            }
            _ => None,
        }
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Peak resident set size of this process in MiB (Linux; 0 elsewhere).
fn peak_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|kb| kb.parse::<f64>().ok())
            })
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// The SPEC again, as `bench-case` takes it.
impl std::fmt::Display for Spec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Spec::Bumpy(n) => write!(f, "bumpy:{n}"),
            Spec::File(path) => write!(f, "{}", path.display()),
            Spec::Subdivided {
                path,
                scheme,
                steps,
            } => write!(f, "{}@{}:{steps}", path.display(), scheme.keyword()),
        }
    }
}

/// The case's mesh and name. A subdivided mesh is cleaned with `clean` (the pipeline's own
/// cleaning options) before it is subdivided, so that the scheme sees an oriented manifold mesh.
fn load(spec: &Spec, clean: &CleanOptions) -> Result<(String, RawMesh)> {
    match spec {
        Spec::Bumpy(n) => {
            let holes = if *n >= 5000 { 3 } else { 0 };
            let mesh = bumpy_disk_with_holes(*n, holes, 7);
            let name = format!("bumpy disk {holes} holes (procedural)");
            Ok((
                name,
                RawMesh::from_triangles(mesh.positions, &mesh.triangles),
            ))
        }
        Spec::File(path) => Ok((spec.name(), alof::io::read_path(path)?)),
        Spec::Subdivided {
            path,
            scheme,
            steps,
        } => {
            let raw = alof::io::read_path(path)?;
            let TriMesh {
                positions,
                triangles,
            } = alof::clean(&raw, clean)
                .with_context(|| format!("cleaning {} before subdividing it", path.display()))?
                .mesh;
            drop(raw);
            let (positions, triangles) = scheme.apply(positions, triangles, *steps);
            Ok((spec.name(), RawMesh::from_triangles(positions, &triangles)))
        }
    }
}

/// Writes `raw` as an ASCII OFF file (atomically), positions in the shortest form that parses
/// back to the same f64 (`{:e}`), so that the file reads back as the same mesh (NaN payloads
/// aside).
fn write_off(path: &Path, raw: &RawMesh) -> Result<()> {
    alof::io::write_atomic(path, |w| {
        writeln!(w, "OFF\n{} {} 0", raw.positions.len(), raw.n_faces())?;
        for p in &raw.positions {
            writeln!(w, "{:e} {:e} {:e}", p[0], p[1], p[2])?;
        }
        for f in 0..raw.n_faces() {
            let face = raw.face(f);
            write!(w, "{}", face.len())?;
            for v in face {
                write!(w, " {v}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// `alof-bench bench-case SPEC` (child): prints one JSON line.
pub fn run_case(args: &BenchCaseArgs) -> Result<()> {
    let spec = Spec::parse(&args.spec)?;
    let mut options = Options::default();
    options.eigen.solver = args.solver.solver();
    let (name, raw) = load(&spec, &options.clean)?;
    if let Some(path) = &args.write_mesh {
        write_off(path, &raw)?;
    }
    // The first result is kept for its figures (the pipeline is deterministic); later runs only
    // for their timings, so that the peak memory is that of one run.
    let mut first = None;
    let mut runs = Vec::new();
    let start = Instant::now();
    let mut failure = None;
    while runs.len() < 3 || (start.elapsed() < Duration::from_secs(1) && runs.len() < 50) {
        match parameterize(&raw, &options) {
            Ok(r) => {
                runs.push(r.timings);
                if first.is_none() {
                    first = Some(r);
                }
            }
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        }
        if args.once {
            break;
        }
    }
    let result = if let Some(error) = failure {
        CaseResult {
            name,
            ..CaseResult::rejected(&spec, raw.positions.len(), raw.n_faces(), peak_mb(), error)
        }
    } else {
        runs.sort_by_key(|t| t.total());
        let n_runs = runs.len();
        let t = &runs[n_runs / 2];
        let r = first.as_ref().expect("at least one run succeeded");
        CaseResult {
            name,
            vertices: r.mesh.mesh.n_vertices(),
            triangles: r.mesh.mesh.n_triangles(),
            charts: r.charts.len(),
            boundary_loops: r.charts.iter().map(|c| c.boundary_loops).sum(),
            runs: n_runs,
            stages_ms: [
                ("clean", t.clean),
                ("topology", t.topology),
                ("flatten", t.flatten),
                ("assemble", t.assemble),
                ("symbolic", t.symbolic),
                ("numeric", t.numeric),
                ("eigen", t.eigen),
                ("normalize", t.normalize),
                ("refine", t.refine),
                ("metrics", t.metrics),
            ]
            .into_iter()
            .map(|(k, v)| (k.to_string(), ms(v)))
            .collect(),
            total_ms: ms(t.total()),
            paper_ms: ms(t.total() - t.refine),
            peak_mb: peak_mb(),
            l2: Some(r.distortion.l2),
            linf: Some(r.distortion.linf),
            flipped: r.distortion.flipped,
            zero_area: r.distortion.zero_area,
            overlaps: r.overlaps.overlapping_pairs,
            boundary_crossings: r.overlaps.boundary_intersections,
            paper_flipped: r
                .charts
                .iter()
                .map(|c| {
                    c.refine
                        .as_ref()
                        .map_or(c.distortion.flipped, |f| f.before.flipped)
                })
                .sum(),
            solves: r.charts.iter().map(|c| c.eigen_solves).sum(),
            factor_nnz: r.charts.iter().map(|c| c.factor_nnz).sum(),
            ordering: orderings(&r.charts),
            eigen_path: eigen_paths(&r.charts),
            subdivided: spec.group(),
            error: None,
        }
    };
    println!("{}", serde_json::to_string(&result)?);
    Ok(())
}

/// The growth exponent k of the total time over some cases: the least-squares slope of
/// `log t = a + k log V`, i.e. `k = Σ (x − x̄)(y − ȳ) / Σ (x − x̄)²` with `x = log V`,
/// `y = log t`, over the cases that ran. `None` below two distinct vertex counts.
fn growth_exponent<'a>(cases: impl IntoIterator<Item = &'a CaseResult>) -> Option<f64> {
    let pts: Vec<(f64, f64)> = cases
        .into_iter()
        .filter(|r| r.error.is_none() && r.vertices > 0 && r.total_ms > 0.0)
        .map(|r| ((r.vertices as f64).ln(), r.total_ms.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The procedural cases of 5,000 vertices or more, the growth exponent's first fit.
fn procedural(results: &[CaseResult]) -> impl Iterator<Item = &CaseResult> {
    results
        .iter()
        .filter(|r| r.name.contains("procedural") && r.vertices >= 5000)
}

/// The subdivided cases grouped by base mesh and scheme, groups in order of appearance.
fn subdivided_groups(results: &[CaseResult]) -> Vec<(&str, Vec<&CaseResult>)> {
    let mut groups: Vec<(&str, Vec<&CaseResult>)> = Vec::new();
    for r in results {
        let Some(g) = r.subdivided.as_deref() else {
            continue;
        };
        match groups.iter_mut().find(|(name, _)| *name == g) {
            Some((_, cases)) => cases.push(r),
            None => groups.push((g, vec![r])),
        }
    }
    groups
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// `alof-bench bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    check_output_path(&args.out)?;
    let exe = std::env::current_exe().context("locating the alof-bench binary")?;
    let mut specs: Vec<Spec> = Vec::new();
    if let Some(dir) = &args.meshes {
        let entries = std::fs::read_dir(dir).map_err(|e| {
            BadInput(format!(
                "cannot read the mesh folder {}: {e}",
                dir.display()
            ))
        })?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| alof::io::format_from_path(p).is_some())
            .collect();
        files.sort();
        specs.extend(files.into_iter().map(Spec::File));
    }
    let sizes: &[usize] =
        if args.sizes.is_empty() && args.meshes.is_none() && args.subdivided.is_empty() {
            &[2000, 10_000, 100_000, 1_000_000, 4_000_000]
        } else {
            &args.sizes
        };
    specs.extend(sizes.iter().map(|&n| Spec::Bumpy(n)));
    for s in &args.subdivided {
        match Spec::parse(s)? {
            spec @ Spec::Subdivided { .. } => specs.push(spec),
            _ => {
                return Err(BadInput(format!(
                    "--subdivided {s}: expected PATH@mid:K or PATH@loop:K, K a whole number"
                ))
                .into());
            }
        }
    }
    if specs.is_empty() {
        return Err(BadInput(
            "nothing to benchmark: give --meshes DIR, --sizes and/or --subdivided".into(),
        )
        .into());
    }
    let mut results = Vec::new();
    for spec in &specs {
        let arg = spec.to_string();
        eprintln!("bench: {arg}");
        let out = Process::new(&exe)
            .args(["bench-case", &arg])
            .args(if args.quick { &["--once"][..] } else { &[][..] })
            .args(["--solver", args.solver.name()])
            .output()
            .with_context(|| format!("running the benchmark case {arg}"))?;
        if !out.status.success() {
            let msg = String::from_utf8_lossy(&out.stderr)
                .trim()
                .replace('\n', " ");
            eprintln!("bench: {arg}: {msg}");
            results.push(CaseResult::rejected(spec, 0, 0, 0.0, msg));
            continue;
        }
        let line = String::from_utf8_lossy(&out.stdout);
        let r: CaseResult = serde_json::from_str(line.trim())
            .with_context(|| format!("parsing the result of {arg}"))?;
        results.push(r);
    }
    let md = markdown(&results);
    write_text(&args.out, &md)?;
    print!("{md}");
    Ok(())
}

fn markdown(results: &[CaseResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Benchmarks\n");
    let _ = writeln!(
        s,
        "Written by `alof-bench bench` (release build) on {}. In-process times of the whole pipeline with \
         the default options (aspect correction and fold-free refinement on), file reading \
         excluded; the median of `runs` repetitions; `§3 only` = total minus the refinement, \
         i.e. the paper's method alone (without its finest eigen level where that was \
         skipped, see `eigen path`). Peak = the benchmark process's peak resident memory \
         (VmHWM), mesh included. L² / L∞ are Sander's stretch of the output (area-normalised, \
         ideal 1); `flipped` counts the output's triangles with negative UV area, `flipped by \
         §3` those of the paper's map before refinement: the paper's method folds on strongly \
         curved meshes, and that is reported here, not hidden. Where `ordering` is \
         `multilevel` (the multilevel eigen solver, the default from 150k vertices), `symbolic` \
         is the hierarchy's setup, `numeric` the coarsest level's factorization, `eigen` the \
         LOBPCG iterations of all levels, `solves` the V-cycle applications (one per vector) \
         and `nnz(L)` the coarsest factor's values. `eigen path` says which solver gave the \
         eigenvectors: `multilevel`, `direct` (shift-invert Lanczos), `dense`, or \
         `multilevel→direct (fell back)` where the multilevel solve did not converge and the \
         direct one ran (its time included); `multilevel, finest level skipped (folds)` or \
         `(refined)` where the refinement replaced the paper's map, so that the finest level \
         was not solved (there `flipped by §3` counts the prolonged coarse map's flips). Rows `MESH, Loop ×K` and `MESH, midpoint ×K` are \
         that shared mesh, cleaned, subdivided K times (Loop's scheme, or 1-to-4 midpoint \
         splits: the same surface, finer); reading, cleaning and subdividing are not timed.\n",
        machine()
    );
    let stage_names: Vec<String> = results
        .iter()
        .find(|r| !r.stages_ms.is_empty())
        .map(|r| r.stages_ms.iter().map(|s| s.0.clone()).collect())
        .unwrap_or_default();
    let _ = write!(s, "| mesh | V | T | charts | loops |");
    for n in &stage_names {
        let _ = write!(s, " {n} |");
    }
    let _ = writeln!(
        s,
        " total ms | §3 only ms | peak MiB | solves | nnz(L) | ordering | eigen path | L² | L∞ | flipped | zero-area | overlaps | bnd × | flipped by §3 | runs |"
    );
    let _ = write!(s, "|---|--:|--:|--:|--:|");
    for _ in &stage_names {
        let _ = write!(s, "--:|");
    }
    let _ = writeln!(
        s,
        "--:|--:|--:|--:|--:|---|---|--:|--:|--:|--:|--:|--:|--:|--:|"
    );
    for r in results {
        if let Some(e) = &r.error {
            let _ = writeln!(
                s,
                "| {} | {} | {} | rejected: {} |",
                r.name,
                r.vertices,
                r.triangles,
                e.replace('|', "/")
            );
            continue;
        }
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} |",
            r.name, r.vertices, r.triangles, r.charts, r.boundary_loops
        );
        for (_, v) in &r.stages_ms {
            let _ = write!(s, " {} |", fmt_ms(*v));
        }
        let _ = writeln!(
            s,
            " {} | {} | {:.0} | {} | {} | {} | {} | {:.4} | {:.3} | {} | {} | {} | {} | {} | {} |",
            fmt_ms(r.total_ms),
            fmt_ms(r.paper_ms),
            r.peak_mb,
            r.solves,
            fmt_count(r.factor_nnz),
            r.ordering,
            r.eigen_path,
            r.l2.unwrap_or(f64::NAN),
            r.linf.unwrap_or(f64::NAN),
            r.flipped,
            r.zero_area,
            r.overlaps,
            r.boundary_crossings,
            r.paper_flipped,
            r.runs
        );
    }
    if let Some(k) = growth_exponent(procedural(results)) {
        let _ = writeln!(
            s,
            "\nGrowth of the total time with V over the procedural meshes (least-squares fit of \
             log t = a + k log V): k = {k:.2}."
        );
    }
    let fits: Vec<String> = subdivided_groups(results)
        .into_iter()
        .filter_map(|(group, cases)| {
            let ran: Vec<&CaseResult> = cases.into_iter().filter(|r| r.error.is_none()).collect();
            let k = growth_exponent(ran.iter().copied())?;
            let (lo, hi) = ran.iter().fold((usize::MAX, 0), |(lo, hi), r| {
                (lo.min(r.vertices), hi.max(r.vertices))
            });
            Some(format!(
                "{group}: k = {k:.2} ({} cases, V {}–{})",
                ran.len(),
                fmt_count(lo),
                fmt_count(hi)
            ))
        })
        .collect();
    if !fits.is_empty() {
        let _ = writeln!(
            s,
            "\nThe same fit over the subdivided meshes, per base mesh and scheme: {}.",
            fits.join("; ")
        );
    }
    s
}

/// The eigen solver path of each chart — `multilevel`, `direct` (shift-invert Lanczos on a
/// sparse factor), `dense`, or `multilevel→direct (fell back)` where the multilevel solve did
/// not converge and the direct one ran ([`alof::ChartReport::eigen_fell_back`]) — the
/// distinct ones joined by `+`.
fn eigen_paths(charts: &[alof::ChartReport]) -> String {
    let mut names: Vec<&str> = charts
        .iter()
        .map(|c| match c.eigen_method {
            _ if c.eigen_fell_back => "multilevel→direct (fell back)",
            _ if c.eigen_fine_skipped && c.distortion_raw.flipped == 0 => {
                "multilevel, finest level skipped (refined)"
            }
            _ if c.eigen_fine_skipped => "multilevel, finest level skipped (folds)",
            alof::EigenMethod::Multilevel => "multilevel",
            alof::EigenMethod::ShiftInvertLanczos => "direct",
            alof::EigenMethod::Dense => "dense",
        })
        .collect();
    names.sort_unstable();
    names.dedup();
    names.join("+")
}

/// `nd`, `amd`, `dense`, `multilevel`, or the distinct ones of several charts joined by `+`.
fn orderings(charts: &[alof::ChartReport]) -> String {
    let mut names: Vec<&str> = charts
        .iter()
        .map(|c| match (c.eigen_method, c.factor_ordering) {
            (alof::EigenMethod::Multilevel, _) => "multilevel",
            (_, Some(alof::OrderingKind::Amd)) => "amd",
            (_, Some(alof::OrderingKind::NestedDissection)) => "nd",
            (_, None) => "dense",
        })
        .collect();
    names.sort_unstable();
    names.dedup();
    names.join("+")
}

/// 1234 → `1234`, 12_345_678 → `12.3M`.
fn fmt_count(n: usize) -> String {
    if n >= 1_000_000 {
        format!("{:.1}M", n as f64 / 1e6)
    } else if n >= 10_000 {
        format!("{:.0}k", n as f64 / 1e3)
    } else {
        n.to_string()
    }
}

fn fmt_ms(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_mesh_reads_back_as_the_same_mesh() {
        let mesh = bumpy_disk_with_holes(500, 0, 3);
        let raw = RawMesh::from_triangles(mesh.positions, &mesh.triangles);
        let dir = std::env::temp_dir().join(format!("alof-bench-off-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("disk.off");
        write_off(&path, &raw).unwrap();
        let back = alof::io::read_path(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        // Bit for bit: `{:e}` prints the shortest form that parses back to the same f64.
        assert_eq!(back.positions, raw.positions);
        assert_eq!(back.n_faces(), raw.n_faces());
        for f in 0..raw.n_faces() {
            assert_eq!(back.face(f), raw.face(f), "face {f}");
        }
    }

    #[test]
    fn specs_parse_and_print_back() {
        let s = Spec::parse("../shared/meshes/face_holes.off@loop:4").unwrap();
        assert_eq!(
            s,
            Spec::Subdivided {
                path: PathBuf::from("../shared/meshes/face_holes.off"),
                scheme: Scheme::Loop,
                steps: 4
            }
        );
        assert_eq!(s.name(), "face_holes.off, Loop ×4");
        assert_eq!(s.group().as_deref(), Some("face_holes.off, Loop"));
        assert_eq!(s.to_string(), "../shared/meshes/face_holes.off@loop:4");
        // Only the last `@` can start a subdivision; other `@`s belong to the path.
        let s = Spec::parse("a@b/camelhead.off@mid:0").unwrap();
        assert_eq!(s.name(), "camelhead.off, midpoint ×0");
        assert_eq!(s.to_string(), "a@b/camelhead.off@mid:0");
        assert_eq!(
            Spec::parse("dir@home/x.obj").unwrap(),
            Spec::File(PathBuf::from("dir@home/x.obj"))
        );
        assert_eq!(Spec::parse("bumpy:2000").unwrap(), Spec::Bumpy(2000));
        assert_eq!(Spec::File(PathBuf::from("a/b.off")).group(), None);
        // Not exactly `@mid:K` / `@loop:K`: a path (`--subdivided` rejects it).
        for path in [
            "x.off@loop:",
            "x.off@mid:two",
            "x.off@loop:+1",
            "a@loop:2.off",
        ] {
            assert_eq!(Spec::parse(path).unwrap(), Spec::File(PathBuf::from(path)));
        }
        assert!(Spec::parse("bumpy:many").is_err());
    }

    fn case(name: &str, group: Option<&str>, vertices: usize, total_ms: f64) -> CaseResult {
        let spec = Spec::File(PathBuf::from(name));
        CaseResult {
            total_ms,
            error: None,
            subdivided: group.map(str::to_string),
            ..CaseResult::rejected(&spec, vertices, 2 * vertices, 1.0, String::new())
        }
    }

    #[test]
    fn growth_exponents_fit_procedural_and_each_subdivided_group() {
        // t = 3·V^1.5 procedural, t = V^1.2 and t = 0.5·V for two subdivided groups.
        let mut results: Vec<CaseResult> = [1e4f64, 1e5, 1e6]
            .iter()
            .map(|&v| case("p (procedural)", None, v as usize, 3.0 * v.powf(1.5)))
            .collect();
        for v in [3e5f64, 1.2e6] {
            results.push(case("a", Some("a.off, Loop"), v as usize, v.powf(1.2)));
            results.push(case("b", Some("b.off, midpoint"), v as usize, 0.5 * v));
        }
        results.push(case("c", Some("c.off, Loop"), 1000, 5.0)); // one case: no fit
        let k = growth_exponent(procedural(&results)).unwrap();
        assert!((k - 1.5).abs() < 1e-9, "{k}");
        let groups = subdivided_groups(&results);
        let names: Vec<&str> = groups.iter().map(|g| g.0).collect();
        assert_eq!(names, ["a.off, Loop", "b.off, midpoint", "c.off, Loop"]);
        let k = growth_exponent(groups[0].1.iter().copied()).unwrap();
        assert!((k - 1.2).abs() < 1e-9, "{k}");
        let k = growth_exponent(groups[1].1.iter().copied()).unwrap();
        assert!((k - 1.0).abs() < 1e-9, "{k}");
        assert_eq!(growth_exponent(groups[2].1.iter().copied()), None);
        let md = markdown(&results);
        assert!(
            md.contains(
                "per base mesh and scheme: a.off, Loop: k = 1.20 (2 cases, V 300k–1.2M); \
                 b.off, midpoint: k = 1.00 (2 cases, V 300k–1.2M)."
            ),
            "{md}"
        );
    }
}
