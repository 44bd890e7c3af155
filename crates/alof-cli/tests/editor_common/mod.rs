//! Shared by the editor's tests (`editor_*.rs`): a minimal HTTP/1.1 client (one request per
//! connection), the `alof edit` process, a procedural test mesh, and the library's own solve
//! for the same constraints (the oracle); the folders of `cli_common`.

#![allow(dead_code, unused_imports)] // each test file uses its own subset

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use alof::constraints::{ConstraintOptions, Constraints, Parameterizer, parse_constraints};
use alof::io::{ObjWithUv, RawMesh, write_obj_with_uv};
use alof::{Options, UvScale};

#[path = "../cli_common/mod.rs"]
mod cli_common;

pub use cli_common::{ALOF, scratch, shared_meshes};

/// A reply: status, headers (lower-case names), body.
pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "status {}: not JSON ({e}): {}",
                self.status,
                String::from_utf8_lossy(&self.body)
            )
        })
    }

    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The `error` message of a JSON error reply.
    pub fn error(&self) -> String {
        self.json()["error"]
            .as_str()
            .unwrap_or_else(|| panic!("no error message: {}", String::from_utf8_lossy(&self.body)))
            .to_string()
    }
}

/// Sends one request on a fresh connection (`Connection: close`) and reads the whole reply.
/// `headers` replace the defaults of the same name (`Host`, `Content-Type`).
pub fn request(
    port: u16,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &[u8],
) -> Reply {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    stream
        .set_read_timeout(Some(Duration::from_secs(120)))
        .unwrap();
    let host = format!("127.0.0.1:{port}");
    let mut all: Vec<(String, String)> = vec![
        ("Host".into(), host),
        ("Content-Type".into(), "application/json".into()),
    ];
    for (k, v) in headers {
        all.retain(|(a, _)| !a.eq_ignore_ascii_case(k));
        if !v.is_empty() {
            all.push((k.to_string(), v.to_string()));
        }
    }
    let mut head = format!("{method} {path} HTTP/1.1\r\n");
    for (k, v) in &all {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str(&format!(
        "Content-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    ));
    stream.write_all(head.as_bytes()).unwrap();
    // The server may answer (413) before reading a large body and close: ignore write errors.
    let _ = stream.write_all(body);
    read_reply(stream)
}

/// Reads status line, headers and a Content-Length or chunked body (or to EOF).
pub fn read_reply(stream: TcpStream) -> Reply {
    let mut r = BufReader::new(stream);
    let mut line = String::new();
    r.read_line(&mut line).expect("status line");
    let status: u16 = line
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("bad status line {line:?}"));
    let mut headers = Vec::new();
    loop {
        line.clear();
        r.read_line(&mut line).unwrap();
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if let Some((k, v)) = l.split_once(':') {
            headers.push((k.trim().to_ascii_lowercase(), v.trim().to_string()));
        }
    }
    let get = |n: &str| headers.iter().find(|(k, _)| k == n).map(|(_, v)| v.clone());
    let mut body = Vec::new();
    if let Some(len) = get("content-length") {
        body.resize(len.parse().unwrap(), 0);
        r.read_exact(&mut body).unwrap();
    } else if get("transfer-encoding").is_some_and(|t| t.contains("chunked")) {
        loop {
            line.clear();
            r.read_line(&mut line).unwrap();
            let n = usize::from_str_radix(line.trim(), 16).unwrap();
            if n == 0 {
                break;
            }
            let mut chunk = vec![0; n + 2];
            r.read_exact(&mut chunk).unwrap();
            body.extend_from_slice(&chunk[..n]);
        }
    } else {
        let _ = r.read_to_end(&mut body);
    }
    Reply {
        status,
        headers,
        body,
    }
}

pub fn get(port: u16, path: &str) -> Reply {
    request(port, "GET", path, &[], b"")
}

pub fn post(port: u16, path: &str, body: &str) -> Reply {
    request(port, "POST", path, &[], body.as_bytes())
}

/// Writes a procedural bumpy sheet with 2 holes (about `vertices` vertices) as an OBJ.
pub fn write_mesh(dir: &Path, vertices: usize) -> PathBuf {
    let m = alof::shapes::bumpy_disk_with_holes(vertices, 2, 11);
    let path = dir.join("sheet.obj");
    write_obj_with_uv(
        &path,
        &ObjWithUv {
            comment: "test sheet",
            positions: &m.positions,
            uv: &[],
            faces: &m.triangles,
            face_uv: &[],
        },
    )
    .unwrap();
    path
}

/// A running `alof edit`, killed when dropped.
pub struct Editor {
    pub child: Child,
    pub port: u16,
    pub url: String,
    /// The lines printed before the URL line, and that line.
    pub banner: Vec<String>,
}

impl Editor {
    /// Starts `alof edit MESH -o DIR/out.obj --refine-budget-ms MS` (0: the refined map in one
    /// reply).
    pub fn with_budget(mesh: &Path, dir: &Path, budget_ms: u64) -> Editor {
        let out = dir.join("out.obj");
        let ms = budget_ms.to_string();
        Editor::start(
            mesh,
            &["-o", out.to_str().unwrap(), "--refine-budget-ms", &ms],
        )
    }

    /// Starts `alof edit MESH ARGS…` on a free port and waits for its URL line.
    pub fn start(mesh: &Path, args: &[&str]) -> Editor {
        let mut child = Command::new(ALOF)
            .arg("edit")
            .arg(mesh)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start alof edit");
        let stdout = child.stdout.take().unwrap();
        let mut lines = BufReader::new(stdout).lines();
        let mut banner = Vec::new();
        let url = loop {
            let line = match lines.next() {
                Some(Ok(l)) => l,
                _ => {
                    let status = child.wait().unwrap();
                    panic!("alof edit ended ({status}) before printing its URL: {banner:?}");
                }
            };
            banner.push(line.clone());
            if let Some(i) = line.find("http://") {
                let rest = &line[i..];
                break rest.split_whitespace().next().unwrap().to_string();
            }
        };
        // Keep draining stdout so the process never blocks on a full pipe.
        std::thread::spawn(move || for _ in lines {});
        let port = url
            .trim_start_matches("http://127.0.0.1:")
            .trim_end_matches('/')
            .parse()
            .unwrap_or_else(|_| panic!("URL {url} is not http://127.0.0.1:PORT/"));
        Editor {
            child,
            port,
            url,
            banner,
        }
    }
}

impl Drop for Editor {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The editor's library options (as `alof edit` sets them: flatten's defaults, surface units).
pub fn editor_options() -> Options {
    Options::default().with_uv_scale(UvScale::Surface)
}

/// The library's live UVs for `constraints` (a schema-v1 document as `/api/state` returns
/// it): the paper's constrained solve (`Prepared::update_uv`), what the editor shows during a
/// drag.
pub fn library_uv(raw: &RawMesh, constraints: &serde_json::Value) -> Vec<[f64; 2]> {
    library_uvs(raw, constraints).0
}

/// The library's refined UVs for `constraints` (`Prepared::solve`): what the editor shows
/// when a drag ends (`/api/solve?refine=1`) and what Save writes.
pub fn library_refined_uv(raw: &RawMesh, constraints: &serde_json::Value) -> Vec<[f64; 2]> {
    library_uvs(raw, constraints).1
}

fn library_uvs(raw: &RawMesh, constraints: &serde_json::Value) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let file = parse_constraints(&constraints.to_string()).expect("state constraints parse");
    let p = Parameterizer::new(raw, &editor_options()).unwrap();
    let mu = file.mu.unwrap_or(alof::constraints::DEFAULT_MU);
    let prepared = p
        .prepare(&file.constraints, &ConstraintOptions::default().with_mu(mu))
        .unwrap();
    let mut live = vec![[f64::NAN; 2]; p.clean_mesh().mesh.n_vertices()];
    prepared.update_uv(&file.constraints, &mut live).unwrap();
    (live, prepared.solve(&file.constraints).unwrap().uv)
}

/// `[[u, v], …]` of a JSON reply.
pub fn uv_of(v: &serde_json::Value) -> Vec<[f64; 2]> {
    v.as_array()
        .expect("uv array")
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}

/// Largest coordinate difference between two maps, relative to the extent of `b`.
pub fn max_rel_diff(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let extent = b
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max)
        / extent
}

/// Cleaned vertices nearest to fractions `targets` of the map's bounding box.
pub fn vertices_near(uv: &[[f64; 2]], targets: &[[f64; 2]]) -> Vec<usize> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in uv {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    targets
        .iter()
        .map(|t| {
            let q = [
                lo[0] + t[0] * (hi[0] - lo[0]),
                lo[1] + t[1] * (hi[1] - lo[1]),
            ];
            (0..uv.len())
                .min_by(|&a, &b| {
                    let d = |i: usize| (uv[i][0] - q[0]).powi(2) + (uv[i][1] - q[1]).powi(2);
                    d(a).total_cmp(&d(b))
                })
                .unwrap()
        })
        .collect()
}

/// Constraints of a JSON constraints document.
pub fn constraints_of(doc: &serde_json::Value) -> Constraints {
    parse_constraints(&doc.to_string()).unwrap().constraints
}
