//! `alof-bench bench-edit`: the editor's drag round trip on a procedural mesh, measured the way the
//! page does it: `POST /api/solve?format=f32` over a keep-alive loopback connection to the
//! real server, with the server's own breakdown from its `X-Alof-*` headers (solve, metrics,
//! whole request) and the structure changes (a pin added or removed: a new factorization).

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use alof::constraints::{Constraints, DEFAULT_MU, Parameterizer};
use alof::io::RawMesh;
use alof::shapes::{SplitMix64, bumpy_disk_with_holes};

use alof_cli::args::RefineArg;
use alof_cli::edit::state::{SavePaths, Session};
use alof_cli::edit::{editor_options, server};
use alof_cli::error::BadInput;
use alof_cli::output::{check_output_path, write_text};

use crate::args::BenchEditArgs;

/// Releases (drag ends) timed per pin count; the first of them after the new pin set is a
/// refinement from scratch.
const RELEASES: usize = 9;

/// A minimal HTTP/1.1 client on one keep-alive connection (Content-Length bodies only, which
/// is all the editor's server sends).
struct Client {
    writer: TcpStream,
    reader: BufReader<TcpStream>,
    port: u16,
}

/// Status, headers (lower-case names), body.
type HttpReply = (u16, Vec<(String, String)>, Vec<u8>);

impl Client {
    fn connect(port: u16) -> Result<Client> {
        let stream = TcpStream::connect(("127.0.0.1", port))?;
        stream.set_nodelay(true)?;
        Ok(Client {
            reader: BufReader::new(stream.try_clone()?),
            writer: stream,
            port,
        })
    }

    fn request(&mut self, method: &str, path: &str, body: &[u8]) -> Result<HttpReply> {
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\n\r\n",
            self.port,
            body.len()
        );
        let mut msg = head.into_bytes();
        msg.extend_from_slice(body);
        self.writer.write_all(&msg)?;
        let mut line = String::new();
        self.reader.read_line(&mut line)?;
        let status: u16 = line
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .with_context(|| format!("bad status line {line:?}"))?;
        let mut headers = Vec::new();
        let mut length = 0usize;
        loop {
            line.clear();
            self.reader.read_line(&mut line)?;
            let l = line.trim_end();
            if l.is_empty() {
                break;
            }
            if let Some((k, v)) = l.split_once(':') {
                let (k, v) = (k.trim().to_ascii_lowercase(), v.trim().to_string());
                if k == "content-length" {
                    length = v.parse()?;
                }
                if k == "transfer-encoding" {
                    bail!("unexpected Transfer-Encoding {v}");
                }
                headers.push((k, v));
            }
        }
        let mut body = vec![0; length];
        self.reader.read_exact(&mut body)?;
        Ok((status, headers, body))
    }
}

fn header_ms(headers: &[(String, String)], name: &str) -> f64 {
    headers
        .iter()
        .find(|(k, _)| k == name)
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn pins_body(pins: &[(u64, [f64; 2])], line: Option<&(Vec<u64>, [f64; 2], f64)>) -> Vec<u8> {
    let pins: Vec<serde_json::Value> = pins
        .iter()
        .map(|(v, uv)| serde_json::json!({"vertex": v, "uv": uv}))
        .collect();
    let mut doc = serde_json::json!({ "pins": pins });
    if let Some((vertices, normal, offset)) = line {
        doc["lines"] =
            serde_json::json!([{"vertices": vertices, "normal": normal, "offset": offset}]);
    }
    doc.to_string().into_bytes()
}

/// Median, 90th percentile and max of a sample, in ms.
fn stats(xs: &mut [f64]) -> (f64, f64, f64) {
    xs.sort_by(f64::total_cmp);
    let at = |q: f64| xs[((xs.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.9), xs[xs.len() - 1])
}

/// One timed drag sequence: round trip, server total, solve, metrics per update.
#[derive(Default)]
struct Samples {
    round_trip: Vec<f64>,
    server: Vec<f64>,
    solve: Vec<f64>,
    metrics: Vec<f64>,
    /// Releases: from the first request to the converged map (all the replies).
    converged: Vec<f64>,
    /// Releases: the replies until the converged map.
    replies: Vec<f64>,
    /// Releases: L² and L∞ of the first reply's map and of the converged one.
    figures: [Vec<f64>; 4],
    bytes: usize,
}

/// POSTs `body` to `path` and times the round trip (ms); a status other than 200 is an error
/// naming `what`.
fn timed_post(
    client: &mut Client,
    path: &str,
    body: &[u8],
    what: &str,
) -> Result<(f64, HttpReply)> {
    let start = Instant::now();
    let reply = client.request("POST", path, body)?;
    let rt = start.elapsed().as_secs_f64() * 1e3;
    if reply.0 != 200 {
        bail!(
            "{what}: status {}: {}",
            reply.0,
            String::from_utf8_lossy(&reply.2)
        );
    }
    Ok((rt, reply))
}

/// Drags pin 0 (and the line's offset, if any) `updates` times along a small circle.
fn drag(
    client: &mut Client,
    pins: &mut [(u64, [f64; 2])],
    mut line: Option<&mut (Vec<u64>, [f64; 2], f64)>,
    updates: usize,
    extent: f64,
    format: &str,
) -> Result<Samples> {
    let mut s = Samples::default();
    let origin = pins[0].1;
    let offset0 = line.as_ref().map(|l| l.2);
    for k in 0..updates {
        let a = k as f64 * 0.1;
        pins[0].1 = [
            origin[0] + 0.02 * extent * a.cos(),
            origin[1] + 0.02 * extent * a.sin(),
        ];
        if let (Some(l), Some(d0)) = (line.as_mut(), offset0) {
            l.2 = d0 + 0.01 * extent * a.sin();
        }
        let body = pins_body(pins, line.as_deref());
        let path = format!("/api/solve?format={format}");
        let (rt, (_, headers, reply)) = timed_post(client, &path, &body, &format!("drag {k}"))?;
        if header_ms(&headers, "x-alof-prepared") == 1.0 {
            bail!("drag {k}: the server prepared again: the structure should not change");
        }
        s.round_trip.push(rt);
        s.server.push(header_ms(&headers, "x-alof-server-ms"));
        if format == "f32" {
            s.solve.push(header_ms(&headers, "x-alof-solve-ms"));
            s.metrics.push(header_ms(&headers, "x-alof-metrics-ms"));
        }
        s.bytes = reply.len();
    }
    Ok(s)
}

/// Ends `releases` drags: pin 0 moved by 2% of the extent in a new direction each time, then
/// the refined map asked for (`?refine=1`, what the editor does on release) and asked for
/// again while the server says the refinement is pending (`X-Alof-Refine-Pending`, the
/// budget of `alof edit --refine-budget-ms`), as the page does. `round_trip` and `solve` (the
/// refinement's time, `x-alof-refine-ms`) are the first reply's, `converged` the time to the
/// last reply.
fn release(
    client: &mut Client,
    pins: &mut [(u64, [f64; 2])],
    releases: usize,
    extent: f64,
) -> Result<Samples> {
    /// More replies than this for one release: the refinement does not finish.
    const MAX_REPLIES: usize = 64;
    let mut s = Samples::default();
    let origin = pins[0].1;
    for k in 0..releases {
        let a = 1.0 + k as f64 * 2.0;
        pins[0].1 = [
            origin[0] + 0.02 * extent * a.cos(),
            origin[1] + 0.02 * extent * a.sin(),
        ];
        let body = pins_body(pins, None);
        let path = "/api/solve?format=f32&refine=1";
        let start = Instant::now();
        let mut replies = 0;
        loop {
            let (rt, (_, headers, reply)) =
                timed_post(client, path, &body, &format!("release {k}"))?;
            replies += 1;
            let (l2, linf) = (
                header_ms(&headers, "x-alof-l2"),
                header_ms(&headers, "x-alof-linf"),
            );
            if replies == 1 {
                s.round_trip.push(rt);
                s.server.push(header_ms(&headers, "x-alof-server-ms"));
                s.solve.push(header_ms(&headers, "x-alof-refine-ms"));
                s.bytes = reply.len();
                s.figures[0].push(l2);
                s.figures[1].push(linf);
            }
            if header_ms(&headers, "x-alof-refine-pending") != 1.0 {
                s.figures[2].push(l2);
                s.figures[3].push(linf);
                break;
            }
            if replies == MAX_REPLIES {
                bail!("release {k}: the refinement is still pending after {MAX_REPLIES} replies");
            }
        }
        s.converged.push(start.elapsed().as_secs_f64() * 1e3);
        s.replies.push(replies as f64);
    }
    pins[0].1 = origin;
    Ok(s)
}

/// `alof-bench bench-edit`.
pub fn run(args: &BenchEditArgs) -> Result<()> {
    if args.updates < 10 {
        return Err(BadInput("--updates must be at least 10".into()).into());
    }
    check_output_path(&args.out)?;
    // Other jobs on the machine shift every figure: say how busy it was.
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into());
    let mesh = bumpy_disk_with_holes(args.vertices, 3, 7);
    let raw = RawMesh::from_triangles(mesh.positions, &mesh.triangles);
    let options = editor_options(RefineArg::Auto, false, false);
    let start = Instant::now();
    let param = Parameterizer::new(&raw, &options).context("flattening the benchmark mesh")?;
    let build = start.elapsed();
    let dir = std::env::temp_dir();
    let paths = SavePaths {
        obj: dir.join("alof-bench-edit.obj"),
        constraints: dir.join("alof-bench-edit.constraints.json"),
    };
    let mut session = Session::new(
        &raw,
        &param,
        format!("bumpy_disk_with_holes({}, 3, 7)", args.vertices),
        paths,
        Constraints::default(),
        DEFAULT_MU,
    )
    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let n = session.uv().len();
    let n_tri = param.clean_mesh().mesh.n_triangles();
    // Pins: the vertices nearest to 10 random points of the free layout's bounding box.
    let uv = session.uv().to_vec();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &uv {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let nearest = |q: [f64; 2]| {
        (0..n)
            .min_by(|&a, &b| {
                let d = |i: usize| (uv[i][0] - q[0]).powi(2) + (uv[i][1] - q[1]).powi(2);
                d(a).total_cmp(&d(b))
            })
            .expect("a vertex")
    };
    let origin = &param.clean_mesh().vertex_origin;
    let mut rng = SplitMix64::new(0x65646974);
    let mut all_pins: Vec<(u64, [f64; 2])> = Vec::new();
    let corners = [[0.15, 0.15], [0.85, 0.2], [0.5, 0.85]];
    for c in corners
        .iter()
        .copied()
        .chain((0..7).map(|_| [rng.range(0.1, 0.9), rng.range(0.1, 0.9)]))
    {
        let v = nearest([
            lo[0] + c[0] * (hi[0] - lo[0]),
            lo[1] + c[1] * (hi[1] - lo[1]),
        ]);
        let input = u64::from(origin[v]);
        if !all_pins.iter().any(|p| p.0 == input) {
            all_pins.push((input, uv[v]));
        }
    }
    // A line: the vertices of a horizontal band near the middle of the layout.
    let mid = lo[1] + 0.5 * (hi[1] - lo[1]);
    let band: Vec<u64> = (0..n)
        .filter(|&i| (uv[i][1] - mid).abs() < 0.004 * extent && uv[i][0] < lo[0] + 0.3 * extent)
        .map(|i| u64::from(origin[i]))
        .take(40)
        .collect();

    let (srv, port) = server::bind(0)?;
    let stop = AtomicBool::new(false);
    let updates = args.updates;
    let mut rows: Vec<[String; 4]> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    let result: Result<()> = std::thread::scope(|scope| {
        let client = scope.spawn(|| -> Result<()> {
            let mut run = || -> Result<()> {
                let mut c = Client::connect(port)?;
                let ms = |d: Duration| d.as_secs_f64() * 1e3;
                let row = |case: String, s: &mut Vec<f64>| {
                    let (m, p90, max) = stats(s);
                    [
                        case,
                        format!("{m:.2}"),
                        format!("{p90:.2}"),
                        format!("{max:.2}"),
                    ]
                };
                for count in [3usize, 10] {
                    let mut pins = all_pins[..count.min(all_pins.len())].to_vec();
                    let start = Instant::now();
                    let (status, headers, body) =
                        c.request("POST", "/api/solve", &pins_body(&pins, None))?;
                    let prep_rt = ms(start.elapsed());
                    if status != 200 {
                        bail!("prepare: {status}: {}", String::from_utf8_lossy(&body));
                    }
                    let prep_server = header_ms(&headers, "x-alof-server-ms");
                    let json: serde_json::Value = serde_json::from_slice(&body)?;
                    let prep = json["timings_ms"]["prepare"].as_f64().unwrap_or(f64::NAN);
                    notes.push(format!(
                        "{count} pins, first solve (prepare: factor K + basis): round trip \
                         {prep_rt:.0} ms, of which prepare {prep:.0} ms, server {prep_server:.0} ms \
                         (JSON reply of {} bytes)",
                        body.len()
                    ));
                    let mut s = drag(&mut c, &mut pins, None, updates, extent, "f32")?;
                    let kb = s.bytes as f64 / 1024.0;
                    rows.push(row(
                        format!("{count} pins: drag round trip, `?format=f32` ({kb:.0} KiB reply)"),
                        &mut s.round_trip,
                    ));
                    rows.push(row(
                        format!("{count} pins: … of which in the server (request read to reply built)"),
                        &mut s.server,
                    ));
                    rows.push(row(
                        format!("{count} pins: … of which solve (`Prepared::update_uv`)"),
                        &mut s.solve,
                    ));
                    rows.push(row(
                        format!("{count} pins: … of which metrics (L², L∞, flips over {n_tri} triangles)"),
                        &mut s.metrics,
                    ));
                    let mut r = release(&mut c, &mut pins, RELEASES, extent)?;
                    rows.push(row(
                        format!("{count} pins: drag end, first refined map (`?refine=1`) round trip"),
                        &mut r.round_trip,
                    ));
                    rows.push(row(
                        format!("{count} pins: … of which refinement (`Prepared::solve_following_until`)"),
                        &mut r.solve,
                    ));
                    rows.push(row(
                        format!("{count} pins: drag end to the converged map (all replies)"),
                        &mut r.converged,
                    ));
                    rows.push(row(
                        format!("{count} pins: … replies until converged (count)"),
                        &mut r.replies,
                    ));
                    for (k, what) in [
                        "L² of the first refined map (a figure, not ms)",
                        "L∞ of the first refined map (a figure)",
                        "L² of the converged map (a figure)",
                        "L∞ of the converged map (a figure)",
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        let (m, p90, max) = stats(&mut r.figures[k]);
                        rows.push([
                            format!("{count} pins: … {what}"),
                            format!("{m:.5}"),
                            format!("{p90:.5}"),
                            format!("{max:.5}"),
                        ]);
                    }
                    if count == 3 {
                        let mut j = drag(&mut c, &mut pins, None, updates / 4, extent, "json")?;
                        let kb = j.bytes as f64 / 1024.0;
                        rows.push(row(
                            format!("3 pins: drag round trip, JSON reply ({kb:.0} KiB, for scripts)"),
                            &mut j.round_trip,
                        ));
                        rows.push(row(
                            "3 pins: … of which in the server (JSON)".into(),
                            &mut j.server,
                        ));
                    }
                }
                // Structure changes: a 4th pin added and removed again, each a prepare.
                let mut add = Vec::new();
                let mut remove = Vec::new();
                for k in 0..6 {
                    let n_pins = if k % 2 == 0 { 4 } else { 3 };
                    let pins = &all_pins[..n_pins];
                    let start = Instant::now();
                    let (status, headers, body) =
                        c.request("POST", "/api/solve?format=f32", &pins_body(pins, None))?;
                    if status != 200 {
                        bail!("structure change: {status}: {}", String::from_utf8_lossy(&body));
                    }
                    if header_ms(&headers, "x-alof-prepared") != 1.0 {
                        bail!("a new pin set must prepare again");
                    }
                    let t = ms(start.elapsed());
                    if k % 2 == 0 { add.push(t) } else { remove.push(t) }
                }
                rows.push(row(
                    "pin added (3 → 4 pins): round trip with the new factorization".into(),
                    &mut add,
                ));
                rows.push(row(
                    "pin removed (4 → 3 pins): round trip with the new factorization".into(),
                    &mut remove,
                ));
                // The coupled 2N path: 3 pins and a line.
                if band.len() >= 2 {
                    let mut pins = all_pins[..3].to_vec();
                    let mut line = (band.clone(), [0.0, 1.0], mid);
                    let start = Instant::now();
                    let (status, _, body) =
                        c.request("POST", "/api/solve?format=f32", &pins_body(&pins, Some(&line)))?;
                    if status != 200 {
                        bail!("line: {status}: {}", String::from_utf8_lossy(&body));
                    }
                    notes.push(format!(
                        "3 pins and a line of {} vertices (2N system), first solve: round trip {:.0} ms",
                        band.len(),
                        ms(start.elapsed())
                    ));
                    let mut s = drag(&mut c, &mut pins, Some(&mut line), updates / 2, extent, "f32")?;
                    rows.push(row(
                        format!("3 pins + a line of {} vertices: drag round trip (f32)", band.len()),
                        &mut s.round_trip,
                    ));
                    rows.push(row(
                        "3 pins + a line: … of which solve".into(),
                        &mut s.solve,
                    ));
                }
                Ok(())
            };
            let r = run();
            stop.store(true, Ordering::SeqCst);
            srv.unblock();
            r
        });
        server::serve(&srv, port, &mut session, Some(&stop), true);
        client
            .join()
            .map_err(|_| anyhow::anyhow!("the client thread panicked"))?
    });
    result?;

    let mut md = String::new();
    let _ = writeln!(md, "# Benchmarks: the editor's drag round trip\n");
    let _ = writeln!(
        md,
        "Written by `alof-bench bench-edit` (release build) on {} cores. Mesh: \
         `bumpy_disk_with_holes({}, 3, 7)`, one chart of {n} vertices and {n_tri} triangles \
         (built in {:.0} ms: free solve, refinement check, B). The real server on \
         127.0.0.1, one keep-alive connection, each drag a `POST /api/solve` with all pins \
         (one of them moved) answered with the new UVs of every vertex; {updates} drags per \
         case (JSON: a quarter, line: half). \"Server\" is from the request's arrival to the \
         reply built (parse, solve, metrics, serialisation), read from `X-Alof-Server-Ms`; \
         the rest of the round trip is HTTP over loopback (writing and reading the reply). \
         Target (issue 6): a drag's round trip ≤ 16 ms on a 50k-vertex mesh. Drag ends: \
         {RELEASES} per pin count, each moving pin 0 by 2% of the extent in a new direction, \
         the first after the new pin set refined from scratch; the server refines for \
         {budget} ms (`alof edit --refine-budget-ms`) before the first reply, which the page \
         shows, and the page asks again until the refinement has converged (target, issue 14: \
         the refined map ≤ 300 ms after the release). Load average at the start: {}.\n",
        std::thread::available_parallelism().map_or(1, |c| c.get()),
        args.vertices,
        build.as_secs_f64() * 1e3,
        load,
        budget = alof_cli::args::REFINE_BUDGET_MS,
    );
    let _ = writeln!(md, "| case | median ms | p90 ms | max ms |");
    let _ = writeln!(md, "|---|--:|--:|--:|");
    for [case, a, b, c] in &rows {
        let _ = writeln!(md, "| {case} | {a} | {b} | {c} |");
    }
    let _ = writeln!(md);
    for note in &notes {
        let _ = writeln!(md, "- {note}.");
    }
    write_text(&args.out, &md)?;
    print!("{md}");
    Ok(())
}
