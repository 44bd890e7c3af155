//! `alof-bench bench-python`: what the Python package's call costs beyond the library call in
//! Rust (issue #17: at most 3% more on `face.obj`).
//!
//! For each mesh, `--runs` rounds, each round in this order:
//!
//! 1. **Rust**: [`alof::parameterize`] in-process on the mesh read by [`alof::io::read_path`],
//!    default options; time = wall time of that one call.
//! 2. **Python**: `bench/python/time_flatten.py MESH` in a fresh interpreter (`--python`, an
//!    environment where `pip install ./python` was run); after one untimed call (the Rust
//!    side is as warm from its second round on), time = the script's
//!    `time.perf_counter()` around `alof.flatten(V, F)` alone (array conversion, the same
//!    solve, the JSON report, the result arrays; no start-up, import or file I/O).
//!
//! Alternating the two spreads the machine's drift over both. The table gives the median and
//! the minimum of each and the overhead of the medians, (Python − Rust) / Rust, and checks that
//! both gave the same L².

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use alof::{Options, parameterize};
use alof_cli::error::BadInput;
use alof_cli::output::write_text;

use crate::args::BenchPythonArgs;
use crate::bench_peers::file_name;

fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

/// One Python run: (seconds, L²) from the script's JSON line.
fn python_run(python: &Path, script: &Path, mesh: &Path) -> Result<(f64, f64)> {
    let out = Process::new(python)
        .arg(script)
        .arg(mesh)
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        bail!(
            "{} {} {} failed: {}",
            python.display(),
            script.display(),
            mesh.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let line: serde_json::Value = serde_json::from_slice(&out.stdout)
        .with_context(|| format!("reading the line of {}", script.display()))?;
    let get = |k: &str| {
        line[k]
            .as_f64()
            .with_context(|| format!("no {k:?} in {line}"))
    };
    Ok((get("seconds")?, get("l2")?))
}

/// `alof-bench bench-python`.
pub fn run(args: &BenchPythonArgs) -> Result<()> {
    if args.runs == 0 {
        return Err(BadInput("--runs 0: give at least 1 run".into()).into());
    }
    let script = PathBuf::from("bench/python/time_flatten.py");
    if !script.is_file() {
        return Err(BadInput(format!(
            "{} is missing: run alof-bench from the repository's root",
            script.display()
        ))
        .into());
    }
    let version = Process::new(&args.python)
        .args(["-c", "import alof, numpy, sys; print(alof.__version__, numpy.__version__, sys.version.split()[0])"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .ok_or_else(|| {
            BadInput(format!(
                "{} cannot import alof: install the package first (`{0} -m pip install ./python`)",
                args.python.display()
            ))
        })?;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "# The Python package's call beside the library call\n\n\
         Written by `alof-bench bench-python` (release builds, {} round(s) per mesh, each a Rust \
         run then a Python run) on {}, {} core(s). Python package, NumPy, Python: {version}.\n\n\
         - Rust: `alof::parameterize(&raw, &Options::default())`, wall time of the call.\n\
         - Python: `alof.flatten(V, F)` in a fresh interpreter, `time.perf_counter()` around \
         the call (array conversion, solve, report, result arrays).\n\
         - overhead: (Python median − Rust median) / Rust median.\n",
        args.runs,
        std::env::consts::ARCH,
        std::thread::available_parallelism().map_or(0, |n| n.get()),
    );
    let _ = writeln!(
        table,
        "| mesh | V | F | Rust median s | Rust min s | Python median s | Python min s | overhead | L² (both) |\n\
         |---|--:|--:|--:|--:|--:|--:|--:|--:|"
    );
    for mesh in &args.meshes {
        let raw = alof::io::read_path(mesh)?;
        let (mut rust, mut py) = (Vec::new(), Vec::new());
        let mut l2 = (f64::NAN, f64::NAN);
        for round in 0..args.runs {
            let start = Instant::now();
            let map = parameterize(&raw, &Options::default())
                .with_context(|| format!("flattening {}", mesh.display()))?;
            rust.push(start.elapsed().as_secs_f64());
            let (seconds, py_l2) = python_run(&args.python, &script, mesh)?;
            py.push(seconds);
            l2 = (map.distortion.l2, py_l2);
            eprintln!(
                "{} round {}: Rust {:.3} s, Python {:.3} s",
                file_name(mesh),
                round + 1,
                rust[round],
                seconds
            );
        }
        if l2.0 != l2.1 {
            bail!(
                "{}: the Python call gave L² {} and the library {}: not the same map",
                mesh.display(),
                l2.1,
                l2.0
            );
        }
        let (r_min, p_min) = (
            rust.iter().copied().fold(f64::INFINITY, f64::min),
            py.iter().copied().fold(f64::INFINITY, f64::min),
        );
        let (r, p) = (median(&mut rust), median(&mut py));
        let _ = writeln!(
            table,
            "| {} | {} | {} | {r:.3} | {r_min:.3} | {p:.3} | {p_min:.3} | {:+.1}% | {:.4} |",
            file_name(mesh),
            raw.positions.len(),
            raw.n_faces(),
            100.0 * (p - r) / r,
            l2.0,
        );
    }
    write_text(&args.out, &table)?;
    print!("{table}");
    Ok(())
}
