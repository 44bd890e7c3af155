//! Constraints on the command line: `alof flatten --pin VERTEX:U,V --constraints FILE.json
//! --mu FACTOR` (parsing, the constrained run), and the constraints files `alof edit` starts
//! from.
//!
//! Pins from `--pin` come after the file's points, in command-line order, and are named by
//! their argument (`--pin 12:0.5,0.25`) in messages and reports. μ² is `FACTOR` × mean
//! diag(B) per chart: `--mu` wins over the file's `"mu"`, which wins over the library default
//! (`alof::constraints::DEFAULT_MU`).

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use alof::constraints::{
    ConstraintError, ConstraintOptions, Constraints, DEFAULT_MU, Parameterizer, PointConstraint,
    parse_constraints,
};
use alof::io::RawMesh;
use alof::{Options, Parameterization};

use crate::args::FlattenArgs;
use crate::error::BadInput;
use crate::output::Progress;
use crate::report::{ConstraintsReport, Report};
use crate::solve::{options, write_outputs};

/// Parses `VERTEX:U,V` (VERTEX a 0-based input vertex index, U and V finite numbers).
pub fn parse_pin(arg: &str) -> Result<PointConstraint, String> {
    let usage = || format!("--pin {arg}: expected VERTEX:U,V, e.g. --pin 12:0.5,0.25");
    let (v, uv) = arg.split_once(':').ok_or_else(usage)?;
    let (u, w) = uv.split_once(',').ok_or_else(usage)?;
    let vertex: u64 = v.trim().parse().map_err(|_| {
        format!(
            "--pin {arg}: the vertex \"{}\" is not a 0-based index (a non-negative integer)",
            v.trim()
        )
    })?;
    let coord = |s: &str| -> Result<f64, String> {
        match s.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(x) => Err(format!("--pin {arg}: {x} is not a finite number")),
            Err(_) => Err(format!("--pin {arg}: \"{}\" is not a number", s.trim())),
        }
    };
    Ok(PointConstraint {
        name: Some(format!("--pin {arg}")),
        ..PointConstraint::new(vertex, [coord(u)?, coord(w)?])
    })
}

/// True when `alof flatten` was given constraints.
pub fn requested(args: &FlattenArgs) -> bool {
    !args.pins.is_empty() || args.constraints.is_some() || args.mu.is_some()
}

/// Reads a constraints file (docs/constraints.md): its constraints and its μ factor, if any.
/// An unreadable or malformed file is bad input naming the file.
pub fn read_constraints_file(path: &Path) -> Result<(Constraints, Option<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        BadInput(format!(
            "cannot read the constraints file {}: {e}",
            path.display()
        ))
    })?;
    let file = parse_constraints(&text)
        .map_err(|e| BadInput(format!("constraints file {}: {e}", path.display())))?;
    Ok((file.constraints, file.mu))
}

/// The constraints and the μ factor from the command line.
pub fn load(args: &FlattenArgs) -> Result<(Constraints, f64)> {
    let mut constraints = Constraints::default();
    let mut mu = None;
    if let Some(path) = &args.constraints {
        (constraints, mu) = read_constraints_file(path)?;
    }
    for arg in &args.pins {
        constraints.points.push(parse_pin(arg).map_err(BadInput)?);
    }
    let mu = args.mu.or(mu).unwrap_or(DEFAULT_MU);
    Ok((constraints, mu))
}

/// A library error as the CLI reports it: bad constraints exit with 1, numerical failures 2.
fn cli_error(e: ConstraintError, context: &str) -> anyhow::Error {
    match e {
        ConstraintError::Mesh(inner) => anyhow::Error::new(inner).context(context.to_string()),
        e if e.is_bad_input() => BadInput(format!("{context}: {e}")).into(),
        e => anyhow::Error::new(e).context(context.to_string()),
    }
}

/// The constrained solve of `alof flatten --pin/--constraints` (also the Python package's
/// `alof.flatten(…, pins=…)`): prepare the charts and the constraints, solve, and the map as
/// a [`Parameterization`] (UVs in the user's units, no refit into [0, 1]²) with the report's
/// constraints section (every constraint's residual, how each chart was solved).
pub fn solve_constrained(
    raw: &RawMesh,
    name: &str,
    constraints: &Constraints,
    mu: f64,
    opts: &Options,
    progress: &Progress,
) -> Result<(Parameterization, ConstraintsReport)> {
    progress.stage(format!(
        "flattening {name} ({} vertices, {} faces)",
        raw.positions.len(),
        raw.n_faces()
    ));
    let p = Parameterizer::new(raw, opts).with_context(|| format!("flattening {name}"))?;
    progress.stage(format!(
        "preparing {} points, {} lines, {} segments",
        constraints.points.len(),
        constraints.lines.len(),
        constraints.segments.len()
    ));
    let copts = ConstraintOptions::default().with_mu(mu);
    let start = Instant::now();
    let prepared = p
        .prepare(constraints, &copts)
        .map_err(|e| cli_error(e, &format!("constraints on {name}")))?;
    let prepare_time = start.elapsed();
    let start = Instant::now();
    let map = prepared
        .solve(constraints)
        .map_err(|e| cli_error(e, &format!("constraints on {name}")))?;
    let solve_time = start.elapsed();
    let section = ConstraintsReport::new(constraints, &map, mu, prepare_time, solve_time);
    Ok((p.to_parameterization(&map), section))
}

/// `alof flatten` with constraints: [`solve_constrained`], then the OBJ, the pictures and the
/// report.
pub fn run_flatten(
    raw: &RawMesh,
    name: &str,
    output: &Path,
    args: &FlattenArgs,
    read_time: Duration,
    progress: &Progress,
) -> Result<()> {
    let (constraints, mu) = load(args)?;
    let solve = &args.solve;
    let opts = options(solve);
    let (result, section) = solve_constrained(raw, name, &constraints, mu, &opts, progress)?;
    write_outputs(
        raw,
        &result,
        name,
        output,
        &solve.out,
        progress,
        |write_time| {
            Report::new(name, output, raw, &result, &opts, read_time, write_time)
                .with_constraints(section)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pins_parse_and_bad_pins_are_named() {
        let p = parse_pin("12:0.5,-0.25").unwrap();
        assert_eq!((p.vertex, p.uv), (12, [0.5, -0.25]));
        assert_eq!(p.name.as_deref(), Some("--pin 12:0.5,-0.25"));
        for (arg, needle) in [
            ("12", "expected VERTEX:U,V"),
            ("12:0.5", "expected VERTEX:U,V"),
            ("-1:0,0", "not a 0-based index"),
            ("x:0,0", "not a 0-based index"),
            ("3:nan,0", "NaN is not a finite number"),
            ("3:0,inf", "inf is not a finite number"),
            ("3:0,abc", "\"abc\" is not a number"),
        ] {
            let msg = parse_pin(arg).unwrap_err();
            assert!(msg.contains(needle) && msg.contains(arg), "{arg}: {msg}");
        }
    }
}
