//! Bad input end to end, running the built binary on files written to a scratch folder: every
//! row of the table in TESTING.md. For each bad file, `alof flatten` must exit 1 with a message
//! naming the file and the element (line, byte, vertex, face), within a time limit, with no
//! output file created, an existing output file left byte-identical, and no `*.tmp` left
//! behind. For each input alof accepts, it must exit 0 and write finite UVs in [0, 1]².

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const ALOF: &str = env!("CARGO_BIN_EXE_alof");

/// No run may take longer (a hang is a failure).
const TIME_LIMIT: Duration = Duration::from_secs(60);

/// Bytes an existing output file holds before a failing run; they must survive it.
const OLD_OUTPUT: &[u8] = b"# an earlier result that a failed run must not touch\n";

mod cli_common;

use alof::shapes::SplitMix64;
use cli_common::scratch;

/// Runs a command, killing it (and failing the test) after [`TIME_LIMIT`].
fn run_limited(mut command: Command, what: &str) -> Output {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running alof");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            panic!("{what}: still running after {TIME_LIMIT:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// `alof ARGS`.
fn alof(args: &[&str]) -> Output {
    let mut c = Command::new(ALOF);
    c.args(args);
    run_limited(c, &args.join(" "))
}

/// `alof ARGS` with the address space limited to 2 GiB (`ulimit -v`), so that an attempt to
/// allocate what a lying header announces aborts the run instead of passing unnoticed. Only for
/// runs that fail before the eigen solve: faer's dense matrix products reserve a 960 MiB
/// thread-local buffer per thread (address space only, never touched), which such a limit
/// also stops.
fn alof_in_2gib(args: &[&str]) -> Output {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("ulimit -v 2097152; exec \"$0\" \"$@\"")
        .arg(ALOF)
        .args(args);
    run_limited(c, &args.join(" "))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Files in `dir` whose names end in `.tmp` (left-overs of an interrupted atomic write).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// Writes `bytes` to `dir/name`, runs `alof flatten` on it twice (no output file yet, then an
/// existing one) and checks the failure: exit code 1, no panic, a message that contains each of
/// `needles` (the file name and the element), nothing written, nothing left behind. Returns the
/// message.
fn fails(dir: &Path, name: &str, bytes: &[u8], extra: &[&str], needles: &[&str]) -> String {
    let input = dir.join(name);
    std::fs::write(&input, bytes).unwrap();
    fails_on(dir, &input, extra, needles)
}

/// [`fails`] on an existing path (a file, a directory or nothing).
fn fails_on(dir: &Path, input: &Path, extra: &[&str], needles: &[&str]) -> String {
    let output = dir.join("out.uv.obj");
    let json = dir.join("out.json");
    let _ = std::fs::remove_file(&output);
    let mut args = vec!["flatten", s(input), "-o", s(&output), "--json", s(&json)];
    args.extend(extra);
    let out = alof_in_2gib(&args);
    let message = stderr(&out);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}: expected exit 1, got {:?}\n{message}",
        input.display(),
        out.status
    );
    assert!(message.starts_with("alof: error: "), "{message}");
    // No terminal garbage from binary files: no replacement or control characters.
    assert!(
        !message
            .trim_end()
            .chars()
            .any(|c| c == '\u{fffd}' || c.is_control()),
        "{message:?}"
    );
    assert!(!message.contains("panicked"), "{message}");
    for needle in needles {
        assert!(
            message.contains(needle),
            "{}: the message does not name {needle:?}:\n{message}",
            input.display()
        );
    }
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!output.exists(), "{}: output written", input.display());
    assert!(!json.exists(), "{}: report written", input.display());
    // Again over an existing output: it must be left as it was.
    std::fs::write(&output, OLD_OUTPUT).unwrap();
    let again = alof_in_2gib(&args);
    assert_eq!(again.status.code(), Some(1));
    assert_eq!(std::fs::read(&output).unwrap(), OLD_OUTPUT);
    std::fs::remove_file(&output).unwrap();
    assert_eq!(temporaries(dir), Vec::<String>::new());
    eprintln!("{}", message.trim_end());
    message.trim_end().to_string()
}

/// The `vt` lines of an OBJ.
fn read_vt(path: &Path) -> Vec<[f64; 2]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("vt "))
        .map(|rest| {
            let mut it = rest.split_whitespace().map(|x| x.parse::<f64>().unwrap());
            [it.next().unwrap(), it.next().unwrap()]
        })
        .collect()
}

/// What a successful run gave.
struct Success {
    stderr: String,
    stdout: String,
    uv: Vec<[f64; 2]>,
    faces: usize,
}

/// Writes `bytes` to `dir/name`, runs `alof flatten` and checks success: exit 0, an output with
/// finite `vt` in [0, 1]², no temporary left.
fn succeeds(dir: &Path, name: &str, bytes: &[u8], extra: &[&str]) -> Success {
    let input = dir.join(name);
    std::fs::write(&input, bytes).unwrap();
    let output = dir.join(format!("{name}.uv.obj"));
    let mut args = vec!["flatten", s(&input), "-o", s(&output)];
    args.extend(extra);
    let out = alof(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "{name}: {err}");
    let uv = read_vt(&output);
    assert!(!uv.is_empty(), "{name}: no vt");
    for p in &uv {
        assert!(
            p.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)),
            "{name}: vt {p:?}"
        );
    }
    let faces = std::fs::read_to_string(&output)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("f "))
        .count();
    assert_eq!(temporaries(dir), Vec::<String>::new());
    Success {
        stderr: err,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        uv,
        faces,
    }
}

const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

/// An irregular, curved n×n sheet as OBJ text, coordinates multiplied by `scale`; `eol` is the
/// line ending.
fn sheet(n: usize, scale: f64, eol: &str) -> String {
    let mut out = String::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (
                i as f64 + 0.3 * ((i * 7 + j * 3) % 5) as f64 / 5.0,
                j as f64,
            );
            let z = 0.2 * (x * 0.7).sin() * (y * 0.4).cos();
            out += &format!("v {} {} {}{eol}", x * scale, y * scale, z * scale);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i + 1;
            let (b, c, d) = (a + 1, a + n, a + n + 1);
            out += &format!("f {a} {b} {d}{eol}f {a} {d} {c}{eol}");
        }
    }
    out
}

#[test]
fn empty_file() {
    let dir = scratch("empty");
    for name in ["empty.obj", "empty.off", "empty.ply", "empty.stl"] {
        let m = fails(&dir, name, b"", &[], &[name, "the file is empty"]);
        assert!(m.contains("end of file"), "{m}");
    }
    // Whitespace and comments only: no faces.
    fails(
        &dir,
        "blank.obj",
        b"\n\n# nothing\n",
        &[],
        &["blank.obj", "no faces found"],
    );
}

#[test]
fn truncated_files() {
    let dir = scratch("truncated");
    // A face line cut in the middle.
    fails(
        &dir,
        "cut.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2",
        &[],
        &["cut.obj", "line 4", "2 vertices"],
    );
    fails(
        &dir,
        "cut.off",
        b"OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2",
        &[],
        &["cut.off", "line 8", "face 1"],
    );
    fails(
        &dir,
        "cut_vertices.off",
        b"OFF\n4 2 0\n0 0 0\n1 0 0\n",
        &[],
        &["cut_vertices.off", "vertex 2", "4 vertices"],
    );
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let mut bytes = ply.to_vec();
    for x in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        bytes.extend(x.to_le_bytes());
    }
    bytes.push(3);
    bytes.extend(0i32.to_le_bytes());
    bytes.extend(1i32.to_le_bytes());
    fails(&dir, "cut.ply", &bytes, &[], &["cut.ply", "byte"]);
    let mut stl = vec![0u8; 80];
    stl.extend(2u32.to_le_bytes());
    stl.extend([0u8; 50]);
    stl.extend([0u8; 20]);
    fails(&dir, "cut.stl", &stl, &[], &["cut.stl", "2 triangles"]);
    // Cut at a line end: OBJ has no counts, so a prefix of whole lines is a valid, smaller
    // mesh, flattened as it is (here: the vertices and the first 10 faces of a sheet).
    let text = sheet(6, 1.0, "\n");
    let keep = text.lines().take(36 + 10).collect::<Vec<_>>().join("\n") + "\n";
    let r = succeeds(&dir, "cut_at_line.obj", keep.as_bytes(), &[]);
    assert_eq!(r.faces, 10);
    // A gzip stream cut in half.
    let mut gz = flate_gzip(sheet(8, 1.0, "\n").as_bytes());
    gz.truncate(gz.len() / 2);
    fails(
        &dir,
        "cut.obj.gz",
        &gz,
        &[],
        &["cut.obj.gz", "gzip data is truncated"],
    );
}

/// A gzip stream of `data`, made by the `gzip` tool (no compression crate in this crate's
/// dependencies).
fn flate_gzip(data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut child = Command::new("gzip")
        .arg("-c")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("gzip");
    child.stdin.take().unwrap().write_all(data).unwrap();
    child.wait_with_output().unwrap().stdout
}

#[test]
fn random_bytes() {
    let dir = scratch("random");
    // SplitMix64 bytes, fixed seed.
    let mut rng = SplitMix64::new(0x1234_5678);
    let bytes: Vec<u8> = (0..4096).map(|_| rng.next_u64() as u8).collect();
    for name in [
        "random.obj",
        "random.off",
        "random.ply",
        "random.stl",
        "random.obj.gz",
    ] {
        fails(&dir, name, &bytes, &[], &[name]);
    }
    // Random bytes behind a valid gzip header and stream.
    fails(
        &dir,
        "random2.ply.gz",
        &flate_gzip(&bytes),
        &[],
        &["random2.ply.gz", "not a PLY file"],
    );
}

#[test]
fn headers_that_lie_about_counts() {
    // Each announces ~4 billion elements in a few bytes: a clear error at once, without the
    // giant allocation (the 2 GiB address-space limit of `alof()` would abort it).
    let dir = scratch("liar");
    let start = Instant::now();
    fails(
        &dir,
        "liar.ply",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0",
        &[],
        &["liar.ply", "4000000000 'vertex' elements"],
    );
    fails(
        &dir,
        "liar_ascii.ply",
        b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        &[],
        &["liar_ascii.ply", "4000000000 vertices"],
    );
    fails(
        &dir,
        "liar_list.ply",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\xff\xff\xff\xff",
        &[],
        &["liar_list.ply", "byte"],
    );
    fails(
        &dir,
        "liar.off",
        b"OFF\n4000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        &[],
        &["liar.off", "4000000000 vertices"],
    );
    let mut off = b"OFF BINARY\n".to_vec();
    for n in [i32::MAX, i32::MAX, 0] {
        off.extend(n.to_be_bytes());
    }
    fails(&dir, "liar_binary.off", &off, &[], &["liar_binary.off"]);
    let mut stl = vec![0u8; 80];
    stl.extend(4_000_000_000u32.to_le_bytes());
    stl.extend([0u8; 50]);
    fails(
        &dir,
        "liar.stl",
        &stl,
        &[],
        &["liar.stl", "announces 4000000000 triangles"],
    );
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn nan_and_infinite_coordinates() {
    let dir = scratch("nan");
    fails(
        &dir,
        "nan.obj",
        b"v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n",
        &[],
        &["nan.obj", "vertex 1", "non-finite"],
    );
    fails(
        &dir,
        "inf.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\ninf 1 0\n3 0 1 2\n",
        &[],
        &["inf.off", "vertex 2", "non-finite"],
    );
    // An overflowing literal reads as infinity.
    fails(
        &dir,
        "overflow.obj",
        b"v 0 0 0\nv 1e999 0 0\nv 1 1 0\nf 1 2 3\n",
        &[],
        &["overflow.obj", "vertex 1", "non-finite"],
    );
    // A NaN on a vertex no face uses is dropped with the other unreferenced vertices.
    let r = succeeds(
        &dir,
        "unused_nan.obj",
        format!("{SQUARE}v nan nan nan\n").as_bytes(),
        &[],
    );
    assert!(
        r.stderr.contains("1 unreferenced vertices dropped"),
        "{}",
        r.stderr
    );
}

#[test]
fn indices_out_of_range_or_negative() {
    let dir = scratch("indices");
    fails(
        &dir,
        "oor.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n",
        &[],
        &[
            "oor.obj",
            "line 4",
            "face index 4 out of range (3 vertices)",
        ],
    );
    fails(
        &dir,
        "neg.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 -4\n",
        &[],
        &["neg.obj", "line 4", "-4"],
    );
    fails(
        &dir,
        "zero.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n",
        &[],
        &["zero.obj", "line 4"],
    );
    fails(
        &dir,
        "oor.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n3 0 1 3\n",
        &[],
        &["oor.off", "line 6", "face index 3 out of range"],
    );
    fails(
        &dir,
        "neg.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n3 0 1 -1\n",
        &[],
        &["neg.off", "line 6", "-1"],
    );
    fails(
        &dir,
        "oor.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
        &[],
        &["oor.ply", "line 13", "face index 7 out of range"],
    );
    fails(
        &dir,
        "neg.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
        &[],
        &["neg.ply", "line 13", "-1"],
    );
}

#[test]
fn faces_with_fewer_than_3_or_repeated_indices() {
    let dir = scratch("short");
    fails(
        &dir,
        "two.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2\n",
        &[],
        &[
            "two.obj",
            "line 4",
            "face has 2 vertices, at least 3 are needed",
        ],
    );
    fails(
        &dir,
        "two.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n2 0 1\n",
        &[],
        &["two.off", "line 6", "face 0 has 2 vertices"],
    );
    // Every face repeats an index: nothing is left.
    fails(
        &dir,
        "repeated.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 2\n",
        &[],
        &[
            "repeated.obj",
            "no usable face",
            "1 triangles with a repeated vertex index",
        ],
    );
    // One bad face among good ones is dropped with a warning.
    let r = succeeds(
        &dir,
        "some_repeated.obj",
        format!("{SQUARE}f 1 2 2\n").as_bytes(),
        &[],
    );
    assert!(
        r.stderr
            .contains("1 triangles with a repeated vertex dropped"),
        "{}",
        r.stderr
    );
    assert_eq!(r.faces, 2);
}

#[test]
fn a_single_triangle() {
    let dir = scratch("single");
    let r = succeeds(
        &dir,
        "single.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        &[],
    );
    assert_eq!(r.uv.len(), 3);
    assert!(r.stdout.contains("flipped 0"), "{}", r.stdout);
}

#[test]
fn all_points_collinear() {
    let dir = scratch("collinear");
    fails(
        &dir,
        "collinear.obj",
        b"v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n",
        &[],
        &["collinear.obj", "no usable face", "2 with zero area"],
    );
    // All points equal.
    fails(
        &dir,
        "one_point.obj",
        b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n",
        &[],
        &["one_point.obj", "no usable face", "1 with zero area"],
    );
}

#[test]
fn duplicate_and_unreferenced_vertices() {
    let dir = scratch("dup");
    // Vertex 5 repeats the position of vertex 3, and the second triangle uses it: vertices are
    // not welded, so the square falls into two charts joined at vertex 1 only (pinched).
    let r = succeeds(
        &dir,
        "dup_vertex.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 5 4\n",
        &[],
    );
    assert!(r.stdout.contains("charts     2"), "{}", r.stdout);
    // A duplicate of a face is dropped.
    let r = succeeds(
        &dir,
        "dup_face.obj",
        format!("{SQUARE}f 3 1 2\n").as_bytes(),
        &[],
    );
    assert!(
        r.stderr.contains("1 duplicate triangles dropped"),
        "{}",
        r.stderr
    );
    assert_eq!(r.faces, 2);
    // Unreferenced vertices are dropped from the computation but kept as `v` lines.
    let r = succeeds(
        &dir,
        "unref.obj",
        format!(
            "v 5 5 5\n{}",
            SQUARE.replace("f 1 2 3\nf 1 3 4", "f 2 3 4\nf 2 4 5")
        )
        .as_bytes(),
        &[],
    );
    assert!(
        r.stderr.contains("1 unreferenced vertices dropped"),
        "{}",
        r.stderr
    );
}

#[test]
fn non_manifold_edges() {
    let dir = scratch("nonmanifold");
    // Edge 1-2 carries three triangles.
    let text = format!("{SQUARE}v 0.5 0 1\nv 0.5 0 -1\nf 1 2 5\nf 2 1 6\n");
    fails(
        &dir,
        "nonmanifold.obj",
        text.as_bytes(),
        &[],
        &[
            "nonmanifold.obj",
            "non-manifold edge between vertices 0 and 1",
            "3 faces",
        ],
    );
    let r = succeeds(
        &dir,
        "nonmanifold_cut.obj",
        text.as_bytes(),
        &["--cut-nonmanifold"],
    );
    assert!(
        r.stderr.contains("1 non-manifold edges cut apart"),
        "{}",
        r.stderr
    );
}

#[test]
fn pinched_vertices() {
    let dir = scratch("pinched");
    let r = succeeds(
        &dir,
        "pinched.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n",
        &[],
    );
    assert!(
        r.stderr
            .contains("1 pinched vertices split into one vertex per fan"),
        "{}",
        r.stderr
    );
    // Vertex 1 gets two vt.
    assert_eq!(r.uv.len(), 6);
}

#[test]
fn inconsistent_and_non_orientable_orientation() {
    let dir = scratch("orientation");
    let r = succeeds(
        &dir,
        "inconsistent.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 4 3\n",
        &[],
    );
    assert!(
        r.stderr
            .contains("1 triangles re-oriented to agree with their neighbours"),
        "{}",
        r.stderr
    );
    assert!(r.stdout.contains("flipped 0"), "{}", r.stdout);
    // A Möbius strip of 16 triangles.
    let n = 8;
    let mut text = String::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        for w in [-1.0, 1.0] {
            let r = 1.0 + 0.3 * w * (t / 2.0).cos();
            text += &format!(
                "v {} {} {}\n",
                r * t.cos(),
                r * t.sin(),
                0.3 * w * (t / 2.0).sin()
            );
        }
    }
    for i in 0..n {
        let (a, b) = (2 * i + 1, 2 * i + 2);
        let (c, d) = if i < n - 1 {
            (2 * i + 3, 2 * i + 4)
        } else {
            (2, 1)
        };
        text += &format!("f {a} {b} {d}\nf {a} {d} {c}\n");
    }
    fails(
        &dir,
        "moebius.obj",
        text.as_bytes(),
        &[],
        &["moebius.obj", "not orientable", "face 8"],
    );
}

#[test]
fn closed_mesh() {
    let dir = scratch("closed");
    let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n";
    // By default a closed component is cut open along a path of edges and flattened.
    let r = succeeds(&dir, "closed_cut.obj", tetra.as_bytes(), &[]);
    assert!(
        r.stdout.contains("1 component cut open (1 closed"),
        "{}",
        r.stdout
    );
    assert_eq!(r.faces, 4);
    // Without cutting it is an error naming the component.
    fails(
        &dir,
        "closed.obj",
        tetra.as_bytes(),
        &["--cut", "off"],
        &[
            "closed.obj",
            "component 0 (4 vertices, 4 triangles) is closed",
            "--cut auto",
        ],
    );
    fails(
        &dir,
        "closed_skipped.obj",
        tetra.as_bytes(),
        &["--cut", "off", "--skip-closed"],
        &["closed_skipped.obj", "all 1 components are closed"],
    );
    // A closed component next to an open one: skipped with a warning.
    let both = format!("{tetra}v 5 0 0\nv 6 0 0\nv 5 1 0\nf 5 6 7\n");
    let r = succeeds(
        &dir,
        "closed_and_open.obj",
        both.as_bytes(),
        &["--cut", "off", "--skip-closed"],
    );
    assert!(r.stderr.contains("skipped: it is closed"), "{}", r.stderr);
    assert_eq!(r.faces, 1);
}

#[test]
fn many_components() {
    let dir = scratch("many");
    let mut text = String::new();
    for k in 0..300 {
        let x = 2 * k;
        text += &format!("v {x} 0 0\nv {} 0 0\nv {x} 1 {}\n", x + 1, k % 3);
        text += &format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3);
    }
    let r = succeeds(&dir, "many.obj", text.as_bytes(), &[]);
    assert!(r.stdout.contains("charts     300"), "{}", r.stdout);
    assert_eq!(r.uv.len(), 900);
}

#[test]
fn zero_area_faces() {
    let dir = scratch("zero");
    let r = succeeds(
        &dir,
        "zero.obj",
        format!("{SQUARE}v 2 0 0\nf 1 2 5\n").as_bytes(),
        &[],
    );
    assert!(
        r.stderr.contains("1 zero-area triangles dropped"),
        "{}",
        r.stderr
    );
    assert_eq!(r.faces, 2);
}

#[test]
fn uvs_do_not_depend_on_the_scale_of_the_coordinates() {
    let dir = scratch("scale");
    let base = succeeds(&dir, "unit.obj", sheet(12, 1.0, "\n").as_bytes(), &[]);
    for (name, scale) in [("big.obj", 1e30), ("small.obj", 1e-30), ("odd.obj", 3.7)] {
        let r = succeeds(&dir, name, sheet(12, scale, "\n").as_bytes(), &[]);
        let d =
            r.uv.iter()
                .zip(&base.uv)
                .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
                .fold(0.0, f64::max);
        assert!(d <= 1e-9, "{name}: UVs differ by {d:e}");
    }
}

#[test]
fn quads_and_ngons() {
    let dir = scratch("polygons");
    let r = succeeds(
        &dir,
        "quads.obj",
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 3\n",
        &[],
    );
    assert_eq!(r.faces, 4);
    let mut ngon = String::new();
    for i in 0..7 {
        let t = std::f64::consts::TAU * i as f64 / 7.0;
        ngon += &format!("v {} {} 0\n", t.cos(), t.sin());
    }
    ngon += "f 1 2 3 4 5 6 7\n";
    let r = succeeds(&dir, "ngon.obj", ngon.as_bytes(), &[]);
    assert_eq!(r.faces, 5);
    let r = succeeds(
        &dir,
        "quads.off",
        b"OFF\n6 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n4 0 1 2 3\n4 1 4 5 2\n",
        &[],
    );
    assert_eq!(r.faces, 4);
}

#[test]
fn crlf_line_endings() {
    let dir = scratch("crlf");
    let lf = succeeds(&dir, "lf.obj", sheet(6, 1.0, "\n").as_bytes(), &[]);
    let crlf = succeeds(&dir, "crlf.obj", sheet(6, 1.0, "\r\n").as_bytes(), &[]);
    assert_eq!(lf.uv, crlf.uv);
    let off_lf = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0.2\n3 0 1 2\n3 0 2 3\n";
    let a = succeeds(&dir, "lf.off", off_lf.as_bytes(), &[]);
    let b = succeeds(
        &dir,
        "crlf.off",
        off_lf.replace('\n', "\r\n").as_bytes(),
        &[],
    );
    assert_eq!(a.uv, b.uv);
}

#[test]
fn a_directory_or_a_missing_file_as_input() {
    let dir = scratch("paths");
    let folder = dir.join("folder.obj");
    std::fs::create_dir(&folder).unwrap();
    fails_on(
        &dir,
        &folder,
        &[],
        &["folder.obj", "is a directory, not a mesh file"],
    );
    let missing = dir.join("missing.obj");
    fails_on(
        &dir,
        &missing,
        &[],
        &["cannot read", "missing.obj", "No such file"],
    );
    std::fs::write(dir.join("mesh.txt"), SQUARE).unwrap();
    fails_on(
        &dir,
        &dir.join("mesh.txt"),
        &[],
        &["mesh.txt", "unknown mesh format"],
    );
}

#[test]
fn output_in_a_missing_folder_or_without_write_permission() {
    let dir = scratch("output");
    let input = dir.join("square.obj");
    std::fs::write(&input, SQUARE).unwrap();
    let missing = dir.join("no/such/folder/out.obj");
    let out = alof(&["flatten", s(&input), "-o", s(&missing)]);
    assert_eq!(out.status.code(), Some(1));
    let m = stderr(&out);
    assert!(m.contains("folder") && m.contains("does not exist"), "{m}");
    assert!(m.contains(s(&missing)), "{m}");
    let out = alof(&["flatten", s(&input), "-o", s(&dir)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("it is a directory"),
        "{}",
        stderr(&out)
    );

    // A folder without write permission, with an earlier result in it. Root may write
    // anywhere, so there /proc/self (where no file can be created) stands in for it.
    let locked = dir.join("locked");
    std::fs::create_dir(&locked).unwrap();
    let old = locked.join("out.obj");
    std::fs::write(&old, OLD_OUTPUT).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    let root = std::fs::write(locked.join("probe"), b"").is_ok();
    let target = if root {
        PathBuf::from("/proc/self/alof-out.obj")
    } else {
        old.clone()
    };
    let out = alof(&["flatten", s(&input), "-o", s(&target), "-q"]);
    let m = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{m}");
    // The folder that refused the file is named, not the random temporary file.
    let folder = target.parent().unwrap().display().to_string();
    assert!(
        m.contains(&format!(
            "cannot write {}: cannot create a file in folder {folder}: ",
            target.display()
        )),
        "{m}"
    );
    assert!(!m.contains(".tmp"), "{m}");
    assert_eq!(std::fs::read(&old).unwrap(), OLD_OUTPUT);
    assert!(!target.exists() || target == old);
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    assert_eq!(temporaries(&locked), Vec::<String>::new());
    // The JSON report in an unwritable place fails before the work: nothing is written.
    let obj = dir.join("ok.obj");
    let json = if root {
        PathBuf::from("/proc/self/alof-report.json")
    } else {
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        locked.join("report.json")
    };
    let out = alof(&[
        "flatten",
        s(&input),
        "-o",
        s(&obj),
        "--json",
        s(&json),
        "-q",
    ]);
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    let m = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{m}");
    assert!(
        m.contains(&format!(
            "cannot write {}: cannot create a file in folder {}",
            json.display(),
            json.parent().unwrap().display()
        )),
        "{m}"
    );
    assert!(
        !obj.exists(),
        "the OBJ was written before the report's folder was checked"
    );
}

/// Runs `alof ARGS`, sampling the child's peak resident set (VmHWM in /proc) until it exits;
/// returns the output and the largest value seen, in bytes. VmHWM only grows, so the samples
/// miss at most what the run adds in its last few milliseconds (writing the file, not the
/// factorization, which is the peak).
fn alof_peak_rss(args: &[&str]) -> (Output, u64) {
    let mut child = Command::new(ALOF)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if let Ok(status) = std::fs::read_to_string(&status_file)
            && let Some(line) = status.lines().find(|l| l.starts_with("VmHWM:"))
        {
            let kb: u64 = line
                .split_whitespace()
                .nth(1)
                .and_then(|x| x.parse().ok())
                .unwrap_or(0);
            peak = peak.max(kb * 1024);
        }
        assert!(start.elapsed() < TIME_LIMIT, "alof {args:?}: a hang");
        std::thread::sleep(Duration::from_millis(2));
    }
    (child.wait_with_output().unwrap(), peak)
}

#[test]
fn peak_memory_stays_within_the_documented_multiple_of_the_input() {
    // TESTING.md documents peak RSS ≤ 3 KiB per input triangle + 32 MiB (measured 1.4 to
    // 2.6 KB per triangle from 20k to 2.4M triangles). A 100k-triangle sheet with the
    // refinement forced on (the hungrier path) checks it here.
    let dir = scratch("memory");
    let input = dir.join("sheet.obj");
    let out = alof(&["demo", "--vertices", "50000", "-o", s(&input), "-q"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = std::fs::read_to_string(&input).unwrap();
    let triangles = text.lines().filter(|l| l.starts_with("f ")).count() as u64;
    drop(text);
    let output = dir.join("sheet.uv.obj");
    let (out, peak) = alof_peak_rss(&[
        "flatten",
        s(&input),
        "-o",
        s(&output),
        "--refine",
        "always",
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let bound = 3 * 1024 * triangles + (32 << 20);
    eprintln!(
        "{triangles} triangles, peak RSS {peak} bytes ({:.0} bytes per triangle)",
        peak as f64 / triangles as f64
    );
    assert!(peak > 0, "no VmHWM sample");
    assert!(
        peak <= bound,
        "peak RSS {peak} > {bound} for {triangles} triangles"
    );
}
