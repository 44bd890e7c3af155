//! The editor's HTTP API and its static page, as a function from a request to a reply (the
//! network side is in [`super::server`]). Documented in the README (`alof edit`).
//!
//! | method, path | body | reply |
//! |---|---|---|
//! | `GET /` | | the page (`index.html`, `editor.css`, `editor.js`, embedded in the binary) |
//! | `GET /api/mesh` | | the cleaned mesh (positions, triangles, input vertex of each vertex) and the state |
//! | `GET /api/state` | | revision, μ, constraints (schema v1), metrics, warnings, UVs |
//! | `POST /api/solve` | `{"pins": [...], "lines": [...], "segments": [...], "mu": F}` | the new UVs and metrics (JSON, or `?format=f32`: little-endian f32 pairs, metrics in headers) |
//! | `POST /api/save` | `{}` | writes the OBJ and the constraints file to the command line's paths |
//!
//! Malformed requests get a 4xx reply `{"error": "…"}` and change nothing.

use serde::Serialize;
use serde_json::{Map, Value};

use alof::constraints::{Constraints, parse_constraints};
use alof::metrics::LiveFigures;

use super::assets;
use super::state::{Session, SolveOutcome, StateError};

/// A request as the API sees it.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// `GET`, `POST`, …
    pub method: &'a str,
    /// The path without the query (`/api/solve`).
    pub path: &'a str,
    /// The query string without `?`, if any.
    pub query: Option<&'a str>,
    /// The body (bounded by the server).
    pub body: &'a [u8],
}

/// A reply: status, content type, extra headers, body.
#[derive(Clone, Debug)]
pub struct Reply {
    /// HTTP status code.
    pub status: u16,
    /// The `Content-Type`.
    pub content_type: &'static str,
    /// Extra headers (name, ASCII value).
    pub headers: Vec<(String, String)>,
    /// The body.
    pub body: Vec<u8>,
}

impl Reply {
    fn new(status: u16, content_type: &'static str, body: Vec<u8>) -> Reply {
        Reply {
            status,
            content_type,
            headers: Vec::new(),
            body,
        }
    }

    /// A JSON reply.
    pub fn json(status: u16, value: &impl Serialize) -> Reply {
        match serde_json::to_vec(value) {
            Ok(body) => Reply::new(status, "application/json", body),
            Err(e) => Reply::error(500, format!("serializing the reply: {e}")),
        }
    }

    /// `{"error": message}` with `status`.
    pub fn error(status: u16, message: impl Into<String>) -> Reply {
        let body = serde_json::to_vec(&serde_json::json!({ "error": message.into() }))
            .unwrap_or_else(|_| b"{\"error\": \"?\"}".to_vec());
        Reply::new(status, "application/json", body)
    }

    fn with_header(mut self, name: &str, value: impl ToString) -> Reply {
        self.headers.push((name.to_string(), value.to_string()));
        self
    }
}

/// L², L∞ and fold counts of a map, as the API returns them (an infinite L∞, when a triangle
/// has zero UV area, becomes `null`).
#[derive(Debug, Serialize)]
pub struct MetricsJson {
    l2: f64,
    linf: f64,
    flipped: usize,
    zero_area: usize,
    triangles: usize,
}

impl From<&LiveFigures> for MetricsJson {
    fn from(d: &LiveFigures) -> MetricsJson {
        MetricsJson {
            l2: d.l2,
            linf: d.linf,
            flipped: d.flipped,
            zero_area: d.zero_area,
            triangles: d.n_triangles,
        }
    }
}

#[derive(Serialize)]
struct StateJson<'a> {
    revision: u64,
    mu: f64,
    constraints: Value,
    metrics: MetricsJson,
    warnings: &'a [String],
    uv: &'a [[f64; 2]],
}

fn state_json<'a>(s: &'a Session<'_>) -> StateJson<'a> {
    StateJson {
        revision: s.revision(),
        mu: s.mu(),
        constraints: serde_json::from_str(&s.constraints_file()).unwrap_or(Value::Null),
        metrics: s.metrics().into(),
        warnings: s.warnings(),
        uv: s.uv(),
    }
}

#[derive(Serialize)]
struct MeshJson<'a> {
    name: &'a str,
    input_vertices: usize,
    vertices: usize,
    charts: usize,
    positions: &'a [[f64; 3]],
    triangles: &'a [[u32; 3]],
    vertex_origin: &'a [u32],
    save: SaveJson,
    limits: LimitsJson,
    state: StateJson<'a>,
}

#[derive(Serialize)]
struct SaveJson {
    obj: String,
    constraints: String,
}

#[derive(Serialize)]
struct LimitsJson {
    body_bytes: usize,
    pinned_vertices: usize,
    lines: usize,
    segments: usize,
}

#[derive(Serialize)]
struct TimingsJson {
    prepare: f64,
    solve: f64,
    /// The refinement's time with `refine=1` (null without).
    refine: Option<f64>,
    metrics: f64,
}

#[derive(Serialize)]
struct SolveJson<'a> {
    revision: u64,
    prepared: bool,
    vertices: usize,
    uv: &'a [[f64; 2]],
    metrics: MetricsJson,
    timings_ms: TimingsJson,
    /// `refine=1` returned within the budget, unconverged: the same request again continues
    /// the refinement.
    refine_pending: bool,
    warnings: &'a [String],
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Largest request body the server reads (bytes); larger ones get 413.
pub const MAX_BODY: usize = 1 << 20;

/// Answers one request.
pub fn handle(session: &mut Session<'_>, req: &Request<'_>) -> Reply {
    let asset = match req.path {
        "/" | "/index.html" => Some(("text/html; charset=utf-8", assets::INDEX_HTML)),
        "/editor.css" => Some(("text/css; charset=utf-8", assets::EDITOR_CSS)),
        "/editor.js" => Some(("text/javascript; charset=utf-8", assets::EDITOR_JS)),
        "/gl.js" => Some(("text/javascript; charset=utf-8", assets::GL_JS)),
        _ => None,
    };
    if let Some((content_type, text)) = asset {
        if req.method != "GET" && req.method != "HEAD" {
            return method_not_allowed(req, "GET");
        }
        if let Some(q) = req.query
            && !q.is_empty()
        {
            return Reply::error(400, format!("{}: no query parameters expected", req.path));
        }
        return Reply::new(200, content_type, text.as_bytes().to_vec());
    }
    match req.path {
        "/api/mesh" | "/api/state" => {
            if req.method != "GET" {
                return method_not_allowed(req, "GET");
            }
            if let Some(q) = req.query
                && !q.is_empty()
            {
                return Reply::error(400, format!("{}: no query parameters expected", req.path));
            }
            if req.path == "/api/state" {
                return Reply::json(200, &state_json(session));
            }
            let clean = session.parameterizer().clean_mesh();
            let paths = session.paths();
            let mesh = MeshJson {
                name: session.name(),
                input_vertices: session.raw().positions.len(),
                vertices: clean.mesh.n_vertices(),
                charts: session.parameterizer().n_charts(),
                positions: &clean.mesh.positions,
                triangles: &clean.mesh.triangles,
                vertex_origin: &clean.vertex_origin,
                save: SaveJson {
                    obj: paths.obj.display().to_string(),
                    constraints: paths.constraints.display().to_string(),
                },
                limits: LimitsJson {
                    body_bytes: MAX_BODY,
                    pinned_vertices: super::state::MAX_PINNED,
                    lines: super::state::MAX_LINES,
                    segments: super::state::MAX_SEGMENTS,
                },
                state: state_json(session),
            };
            Reply::json(200, &mesh)
        }
        "/api/solve" => {
            if req.method != "POST" {
                return method_not_allowed(req, "POST");
            }
            let (binary, refine) = match parse_query(req.query) {
                Ok(q) => (q.binary, q.refine),
                Err(e) => return Reply::error(400, e),
            };
            let (constraints, mu) = match parse_solve(req.body) {
                Ok(c) => c,
                Err(e) => return Reply::error(400, e),
            };
            match session.solve(constraints, mu, refine) {
                Ok(outcome) if binary => f32_reply(session, &outcome),
                Ok(outcome) => Reply::json(
                    200,
                    &SolveJson {
                        revision: session.revision(),
                        prepared: outcome.prepared,
                        vertices: session.uv().len(),
                        uv: session.uv(),
                        metrics: session.metrics().into(),
                        timings_ms: TimingsJson {
                            prepare: ms(outcome.prepare_time),
                            solve: ms(outcome.solve_time),
                            refine: outcome.refine_time.map(ms),
                            metrics: ms(outcome.metrics_time),
                        },
                        refine_pending: outcome.refine_pending,
                        warnings: session.warnings(),
                    },
                ),
                Err(StateError::Refused(e)) => Reply::error(422, e),
                Err(StateError::Failed(e)) => Reply::error(500, e),
            }
        }
        "/api/save" => {
            if req.method != "POST" {
                return method_not_allowed(req, "POST");
            }
            if let Some(q) = req.query
                && !q.is_empty()
            {
                return Reply::error(
                    400,
                    "/api/save: no query parameters: the files go to the paths given on the \
                     command line (-o, --save-constraints)",
                );
            }
            if let Err(e) = parse_save(req.body) {
                return Reply::error(400, e);
            }
            match session.save() {
                Ok(()) => {
                    let p = session.paths();
                    Reply::json(
                        200,
                        &serde_json::json!({
                            "revision": session.revision(),
                            "obj": p.obj.display().to_string(),
                            "constraints": p.constraints.display().to_string(),
                        }),
                    )
                }
                Err(StateError::Refused(e)) => Reply::error(422, e),
                Err(StateError::Failed(e)) => Reply::error(500, e),
            }
        }
        path => Reply::error(
            404,
            format!(
                "no such page or endpoint: {path} (the API is GET /api/mesh, GET /api/state, \
                 POST /api/solve, POST /api/save)"
            ),
        ),
    }
}

fn method_not_allowed(req: &Request<'_>, allowed: &str) -> Reply {
    Reply::error(405, format!("{} {}: use {allowed}", req.method, req.path))
        .with_header("Allow", allowed)
}

/// `format=json` (the default) or `format=f32`; true for f32.
/// The query of `/api/solve`.
#[derive(Clone, Copy, Debug, Default)]
struct SolveQuery {
    /// `format=f32`: the UVs as little-endian f32 pairs (else JSON).
    binary: bool,
    /// `refine=1`: the map refined (fold-free, overlap-free; as `save` and `alof flatten`
    /// write it) instead of the paper's constrained solve: what the editor asks for when a
    /// drag ends.
    refine: bool,
}

fn parse_query(query: Option<&str>) -> Result<SolveQuery, String> {
    let mut q = SolveQuery::default();
    for pair in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
        match pair.split_once('=') {
            Some(("format", "json")) => q.binary = false,
            Some(("format", "f32")) => q.binary = true,
            Some(("format", other)) => {
                return Err(format!(
                    "format={other}: expected format=json or format=f32"
                ));
            }
            Some(("refine", "1")) => q.refine = true,
            Some(("refine", "0")) => q.refine = false,
            Some(("refine", other)) => {
                return Err(format!("refine={other}: expected refine=0 or refine=1"));
            }
            _ => {
                return Err(format!(
                    "unknown query parameter \"{pair}\" (known: format=json, format=f32, \
                     refine=0, refine=1)"
                ));
            }
        }
    }
    Ok(q)
}

/// The body of `POST /api/solve`: `{"pins": [...], "lines": [...], "segments": [...], "mu":
/// F}`, every key optional, the entries in the constraints file's schema (`pins` are its
/// `points`). Returns the constraints and μ if given. Errors name the JSON path.
pub fn parse_solve(body: &[u8]) -> Result<(Constraints, Option<f64>), String> {
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| format!("the request body is not valid JSON: {e}"))?;
    let Value::Object(obj) = value else {
        return Err(
            "the request body must be a JSON object {\"pins\": [...], \"lines\": [...]}".into(),
        );
    };
    let known = ["pins", "lines", "segments", "mu"];
    let mut doc = Map::new();
    doc.insert("version".into(), alof::constraints::FILE_VERSION.into());
    for (key, v) in obj {
        if !known.contains(&key.as_str()) {
            return Err(format!(
                "unknown key \"{key}\" (known keys: \"pins\", \"lines\", \"segments\", \"mu\")"
            ));
        }
        let key = if key == "pins" { "points".into() } else { key };
        doc.insert(key, v);
    }
    let text = Value::Object(doc).to_string();
    let file = parse_constraints(&text).map_err(|e| {
        let msg = e.to_string();
        match msg.strip_prefix("points") {
            Some(rest) => format!("pins{rest}"),
            None => msg,
        }
    })?;
    check_magnitudes(&file.constraints, file.mu)?;
    Ok((file.constraints, file.mu))
}

/// Largest |coordinate| of a target, a line offset or a segment end point the editor takes
/// (UV units): beyond it the solve's products overflow long before the map means anything.
pub const MAX_COORDINATE: f64 = 1e9;
/// Largest μ factor the editor takes (μ² = factor × mean diag B): beyond it K is dominated
/// by the penalty to the point of losing B in rounding.
pub const MAX_MU: f64 = 1e12;

/// Refuses targets, offsets and end points beyond [`MAX_COORDINATE`] and μ beyond [`MAX_MU`].
fn check_magnitudes(c: &Constraints, mu: Option<f64>) -> Result<(), String> {
    let big = |x: f64| x.abs() > MAX_COORDINATE;
    let refuse = |path: String, x: f64| {
        Err(format!(
            "{path}: {x:e} is out of range: coordinates must lie within ±{MAX_COORDINATE:e}"
        ))
    };
    for (k, p) in c.points.iter().enumerate() {
        for (i, &x) in p.uv.iter().enumerate() {
            if big(x) {
                return refuse(format!("pins[{k}].uv[{i}]"), x);
            }
        }
    }
    for (k, l) in c.lines.iter().enumerate() {
        if let Some(unit) = l.unit()
            && big(unit.offset)
        {
            return refuse(format!("lines[{k}].offset"), unit.offset);
        }
    }
    for (k, s) in c.segments.iter().enumerate() {
        for (name, p) in [("from", s.from), ("to", s.to)] {
            for (i, &x) in p.iter().enumerate() {
                if big(x) {
                    return refuse(format!("segments[{k}].{name}[{i}]"), x);
                }
            }
        }
    }
    if let Some(m) = mu
        && m > MAX_MU
    {
        return Err(format!("mu: {m:e} is out of range: at most {MAX_MU:e}"));
    }
    Ok(())
}

/// The body of `POST /api/save`: empty or `{}`.
fn parse_save(body: &[u8]) -> Result<(), String> {
    if body.iter().all(u8::is_ascii_whitespace) {
        return Ok(());
    }
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| format!("the request body is not valid JSON: {e}"))?;
    match value {
        Value::Object(o) if o.is_empty() => Ok(()),
        Value::Object(o) => Err(format!(
            "unknown key \"{}\": /api/save takes no parameters (the body is {{}}); the files \
             go to the paths given on the command line (-o, --save-constraints)",
            o.keys().next().map_or("", String::as_str)
        )),
        _ => Err("the request body of /api/save must be {} (or empty)".into()),
    }
}

/// UVs as little-endian f32 pairs (u0 v0 u1 v1 …, one pair per cleaned vertex; NaN where a
/// vertex has no UV), metrics and timings in `X-Alof-*` headers.
fn f32_reply(session: &Session<'_>, outcome: &SolveOutcome) -> Reply {
    let uv = session.uv();
    let mut body = Vec::with_capacity(uv.len() * 8);
    for p in uv {
        body.extend_from_slice(&(p[0] as f32).to_le_bytes());
        body.extend_from_slice(&(p[1] as f32).to_le_bytes());
    }
    let m = session.metrics();
    Reply::new(200, "application/octet-stream", body)
        .with_header("X-Alof-Revision", session.revision())
        .with_header("X-Alof-Prepared", u8::from(outcome.prepared))
        .with_header("X-Alof-Vertices", uv.len())
        .with_header("X-Alof-L2", m.l2)
        .with_header("X-Alof-Linf", m.linf)
        .with_header("X-Alof-Flipped", m.flipped)
        .with_header("X-Alof-Zero-Area", m.zero_area)
        .with_header("X-Alof-Prepare-Ms", ms(outcome.prepare_time))
        .with_header("X-Alof-Solve-Ms", ms(outcome.solve_time))
        .with_header("X-Alof-Refine-Ms", outcome.refine_time.map_or(-1.0, ms))
        .with_header("X-Alof-Refine-Pending", u8::from(outcome.refine_pending))
        .with_header("X-Alof-Metrics-Ms", ms(outcome.metrics_time))
        .with_header("X-Alof-Warnings", session.warnings().len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_bodies_parse_and_errors_name_the_place() {
        let (c, mu) =
            parse_solve(br#"{"pins": [{"vertex": 12, "uv": [0.2, 0.4]}], "mu": 100}"#).unwrap();
        assert_eq!(c.points.len(), 1);
        assert_eq!((c.points[0].vertex, c.points[0].uv), (12, [0.2, 0.4]));
        assert_eq!(mu, Some(100.0));
        let (c, mu) = parse_solve(b"{}").unwrap();
        assert!(c.is_empty() && mu.is_none());
        for (body, needle) in [
            (&b"{"[..], "not valid JSON"),
            (b"[1]", "must be a JSON object"),
            (
                br#"{"pins": [{"vertex": 1, "uv": [NaN, 0]}]}"#,
                "not valid JSON",
            ),
            (
                br#"{"pins": [{"vertex": 1, "uv": [1e400, 0]}]}"#,
                "not valid JSON",
            ),
            (
                br#"{"pins": [{"vertex": -1, "uv": [0, 0]}]}"#,
                "pins[0].vertex",
            ),
            (br#"{"pins": [{"vertex": 1, "uv": [0]}]}"#, "pins[0].uv"),
            (br#"{"pins": [{"vertex": 1}]}"#, "missing field \"uv\""),
            (br#"{"points": []}"#, "unknown key \"points\""),
            (br#"{"version": 1}"#, "unknown key \"version\""),
            (br#"{"mu": 0}"#, "mu"),
            (br#"{"mu": 1e13}"#, "mu: 1e13 is out of range"),
            (
                br#"{"pins": [{"vertex": 1, "uv": [0, 1e300]}]}"#,
                "pins[0].uv[1]: 1e300 is out of range",
            ),
            (
                br#"{"lines": [{"vertices": [1, 2], "normal": [0, 2], "offset": 4e9}]}"#,
                "lines[0].offset: 2e9 is out of range",
            ),
            (
                br#"{"pins": [{"vertex": 1, "uv": [0, 0]}, {"vertex": 1, "uv": [1, 0]}]}"#,
                "repeats vertex 1",
            ),
        ] {
            let e = parse_solve(body).unwrap_err();
            assert!(e.contains(needle), "{}: {e}", String::from_utf8_lossy(body));
        }
    }

    #[test]
    fn query_and_save_bodies_are_checked() {
        let binary = |q| parse_query(q).map(|q| q.binary);
        assert_eq!(binary(None), Ok(false));
        assert_eq!(binary(Some("format=f32")), Ok(true));
        assert!(binary(Some("format=xml")).is_err());
        assert!(binary(Some("path=/etc/passwd")).is_err());
        let refine = |q| parse_query(q).map(|q| q.refine);
        assert_eq!(refine(Some("format=f32&refine=1")), Ok(true));
        assert_eq!(refine(Some("refine=0")), Ok(false));
        assert!(refine(Some("refine=yes")).is_err());
        assert!(parse_save(b"").is_ok());
        assert!(parse_save(b" {} ").is_ok());
        let e = parse_save(br#"{"path": "/tmp/x.obj"}"#).unwrap_err();
        assert!(e.contains("command line"), "{e}");
        assert!(parse_save(b"[]").is_err());
    }
}
