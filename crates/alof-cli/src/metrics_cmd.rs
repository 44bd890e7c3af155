//! `alof metrics`: score any UV map (an OBJ file with `vt`) with the same code as
//! `alof flatten`, plus the chart count and a global overlap check (the figures are
//! [`alof::metrics::score`]'s, defined there).

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use anyhow::Result;
use serde::Serialize;

use crate::args::MetricsArgs;
use crate::output::{Console, check_outputs, is_stdout, write_json};
use crate::report::DistortionJson;
use crate::uvmap::{Score, read_uv_map, score};

/// Schema version of the `alof metrics` JSON report.
pub const METRICS_VERSION: u32 = 1;

/// The overlap check in the JSON report.
#[derive(Debug, Serialize)]
struct OverlapJson {
    overlapping_pairs: usize,
    boundary_intersections: usize,
    boundary_edges: usize,
    tested_triangles: usize,
    tolerance: f64,
    /// Triangle index pairs (0-based, in fan-triangulated face order).
    examples: Vec<[u32; 2]>,
    /// Crossing boundary edges, each as two 0-based `vt` indices.
    boundary_examples: Vec<[[u32; 2]; 2]>,
}

/// Milliseconds per stage.
#[derive(Debug, Serialize)]
struct MetricsTimingsJson {
    read: f64,
    distortion: f64,
    overlap: f64,
}

/// The JSON report of `alof metrics` (also the Python package's `alof.metrics`).
#[derive(Debug, Serialize)]
pub struct MetricsJson {
    version: u32,
    input: String,
    vertices: usize,
    faces: usize,
    triangles: usize,
    uv_points: usize,
    charts: usize,
    mirrored_charts: usize,
    mirrored_triangles: usize,
    distortion: DistortionJson,
    overlap: OverlapJson,
    timings_ms: MetricsTimingsJson,
}

impl MetricsJson {
    /// The report of the score `s` of the UV map named `name`, read in `read`.
    pub fn new(name: &str, s: &Score, read: Duration) -> MetricsJson {
        MetricsJson {
            version: METRICS_VERSION,
            input: name.to_string(),
            vertices: s.vertices,
            faces: s.faces,
            triangles: s.triangles,
            uv_points: s.uv_points,
            charts: s.charts,
            mirrored_charts: s.mirrored_charts,
            mirrored_triangles: s.mirrored_triangles,
            distortion: (&s.distortion).into(),
            overlap: OverlapJson {
                overlapping_pairs: s.overlap.overlapping_pairs,
                boundary_intersections: s.overlap.boundary_intersections,
                boundary_edges: s.overlap.boundary_edges,
                tested_triangles: s.overlap.tested_triangles,
                tolerance: s.overlap.tolerance,
                examples: s
                    .overlap
                    .examples
                    .iter()
                    .map(|p| [p.first, p.second])
                    .collect(),
                boundary_examples: s
                    .overlap
                    .boundary_examples
                    .iter()
                    .map(|p| [p.first, p.second])
                    .collect(),
            },
            timings_ms: MetricsTimingsJson {
                read: ms(read),
                distortion: ms(s.time_distortion),
                overlap: ms(s.time_overlap),
            },
        }
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// The human summary.
pub fn summary(name: &str, s: &Score) -> String {
    let d = &s.distortion;
    let o = &s.overlap;
    let mut out = String::new();
    let _ = writeln!(out, "alof metrics {name}");
    let _ = writeln!(
        out,
        "  mesh       {} vertices, {} faces ({} triangles), {} vt, {} charts",
        s.vertices, s.faces, s.triangles, s.uv_points, s.charts
    );
    let _ = writeln!(out, "  distortion {}", DistortionJson::from(d).line());
    if s.mirrored_charts > 0 {
        let _ = writeln!(
            out,
            "  mirrored   {} charts ({} triangles) are mirror images (negative total UV area)",
            s.mirrored_charts, s.mirrored_triangles
        );
    }
    if d.degenerate_3d > 0 {
        let _ = writeln!(
            out,
            "  skipped    {} triangles with degenerate 3D geometry",
            d.degenerate_3d
        );
    }
    let _ = writeln!(
        out,
        "  overlap    {} overlapping triangle pairs, {} boundary intersections ({} boundary edges)",
        o.overlapping_pairs, o.boundary_intersections, o.boundary_edges
    );
    if !o.examples.is_empty() {
        let list: Vec<String> = o
            .examples
            .iter()
            .map(|p| format!("{}/{}", p.first, p.second))
            .collect();
        let _ = writeln!(out, "  e.g.       triangles {}", list.join(", "));
    }
    let _ = writeln!(
        out,
        "  time (ms)  distortion {:.1} | overlap {:.1}",
        ms(s.time_distortion),
        ms(s.time_overlap)
    );
    out
}

/// `alof metrics`.
pub fn run(args: &MetricsArgs) -> Result<()> {
    let outputs: Vec<_> = (args.json.iter())
        .filter(|p| !is_stdout(p))
        .map(|p| ("--json", p.as_path()))
        .collect();
    check_outputs(&[("input UV map", &args.input)], &outputs)?;
    let start = Instant::now();
    let (raw, layer) = read_uv_map(
        &args.input,
        "`alof metrics` scores a UV map, an OBJ file whose faces reference `vt` lines \
         (`f v/vt …` or `f v/vt/vn …`) or a glTF file with `TEXCOORD_0`",
    )?;
    let read = start.elapsed();
    let s = score(&raw, &layer);
    let name = args.input.display().to_string();
    if let Some(path) = &args.json {
        let report = MetricsJson::new(&name, &s, read);
        write_json(path, &report)?;
    }
    // With `--json -` the summary goes to stderr, so that stdout is the JSON alone.
    Console::new(false, args.json.as_deref()).print(&summary(&name, &s))?;
    Ok(())
}
