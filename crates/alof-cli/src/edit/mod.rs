//! `alof edit MESH`: an interactive editor in the browser. A local web server (127.0.0.1
//! only) serves a page that shows the textured 3D model and the UV layout side by side; the
//! user pins vertices, drags them (the map follows through the prepared basis solutions of
//! `alof::constraints`), draws line constraints, and saves the OBJ and the constraints file
//! to the paths given on the command line.
//!
//! * [`state`]: the session (charts built once, the prepared constraints, UVs, metrics);
//! * [`api`]: the JSON API and the page, request → reply;
//! * [`server`]: the HTTP side (loopback, header checks, bounded bodies);
//!
//! `alof-bench bench-edit` measures the drag round trip over loopback with [`server`] and
//! [`state`].

pub mod api;
mod assets;
pub mod server;
pub mod state;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use alof::constraints::{Constraints, DEFAULT_MU, Parameterizer};
use alof::{Options, UvScale};

use crate::args::{EditArgs, RefineArg};
use crate::error::BadInput;
use crate::output::{check_outputs, default_output, mesh_output};

use state::{SavePaths, Session, StateError};

/// The constraints file beside `obj`: `x.uv.obj` → `x.uv.constraints.json`.
pub fn default_constraints_path(obj: &Path) -> PathBuf {
    let name = obj
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = match name.rsplit_once('.') {
        Some((s, ext))
            if ["obj", "glb", "gltf"]
                .iter()
                .any(|e| ext.eq_ignore_ascii_case(e)) =>
        {
            s.to_string()
        }
        _ => name.clone(),
    };
    obj.with_file_name(format!("{stem}.constraints.json"))
}

/// Library options of the editor: as `alof flatten`'s defaults, but UVs in surface units, so
/// that pinning a vertex where it is does not rescale the map (constrained maps are in the
/// free map's units, unconstrained ones would otherwise be fit into [0, 1]²).
pub fn editor_options(refine: RefineArg, cut_nonmanifold: bool, skip_closed: bool) -> Options {
    let mut options = Options::default().with_uv_scale(UvScale::Surface);
    options.refine.mode = refine.mode();
    options.clean.cut_nonmanifold = cut_nonmanifold;
    options.skip_closed = skip_closed;
    options
}

/// `alof edit`.
pub fn run(args: &EditArgs) -> Result<()> {
    let obj = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.input));
    let constraints_path = args
        .save_constraints
        .clone()
        .unwrap_or_else(|| default_constraints_path(&obj));
    // The constraints file to start from may be the one Save writes (editing it in place).
    check_outputs(
        &[("input mesh", &args.input)],
        &[("-o", &obj), ("--save-constraints", &constraints_path)],
    )?;
    mesh_output("-o", &obj)?;
    let (constraints, file_mu) = match &args.constraints {
        Some(p) => crate::pins::read_constraints_file(p)?,
        None => (Constraints::default(), None),
    };
    let mu = args.mu.or(file_mu).unwrap_or(DEFAULT_MU);
    let start = Instant::now();
    let raw = alof::io::read_path(&args.input)?;
    let name = args.input.display().to_string();
    let options = editor_options(args.refine, args.cut_nonmanifold, args.skip_closed);
    let param = Parameterizer::new(&raw, &options).with_context(|| format!("flattening {name}"))?;
    let paths = SavePaths {
        obj,
        constraints: constraints_path,
    };
    let mut session =
        Session::new(&raw, &param, name.clone(), paths, constraints, mu).map_err(|e| match e {
            StateError::Refused(m) => anyhow::Error::new(BadInput(format!("constraints: {m}"))),
            StateError::Failed(m) => anyhow::anyhow!("constraints: {m}"),
        })?;
    session.set_refine_budget(
        (args.refine_budget_ms > 0).then(|| Duration::from_millis(args.refine_budget_ms)),
    );
    let (server, port) = server::bind(args.port)?;
    let clean = &param.clean_mesh().mesh;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "alof edit: {name}: {} vertices, {} triangles, {} chart{}, ready in {:.0} ms",
        clean.n_vertices(),
        clean.n_triangles(),
        param.n_charts(),
        if param.n_charts() == 1 { "" } else { "s" },
        start.elapsed().as_secs_f64() * 1e3
    )?;
    writeln!(
        out,
        "  Save writes {} and {}",
        session.paths().obj.display(),
        session.paths().constraints.display()
    )?;
    for w in session.warnings() {
        writeln!(out, "  warning: {w}")?;
    }
    writeln!(
        out,
        "  open http://127.0.0.1:{port}/ in a browser (only this machine can connect; Ctrl-C stops)"
    )?;
    out.flush()?;
    drop(out);
    server::serve(&server, port, &mut session, None, false);
    Ok(())
}
