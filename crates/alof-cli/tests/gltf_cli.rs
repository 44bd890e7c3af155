//! glTF output end to end: `alof flatten` and `alof atlas` with `-o x.glb` and `-o x.gltf` on
//! shared meshes, decoded here independently of alof's glTF reader (serde_json, base64 and
//! byte offsets), against the OBJ output of the same run: the same triangles in the same
//! order, positions to f32 precision, TEXCOORD_0 = (u, 1 − v) of the OBJ's uv to f32
//! precision, one glTF vertex per distinct (v, vt) pair of the OBJ, unit normals; and `alof
//! metrics` reading the glTF gives the OBJ's figures.
//!
//! The Khronos validator test (0 errors, 0 warnings on the same kind of outputs) runs
//! `node scripts/gltf-validate.mjs`; without node or without the validator installed
//! (`npm ci --prefix scripts`) it prints `SKIPPED` and passes, unless
//! `ALOF_REQUIRE_GLTF_VALIDATOR=1` (set by `.ci/run`), which makes it fail instead.
//!
//! Tests on the shared meshes are ignored when `../shared/meshes` is missing (see
//! `cli_common::shared_meshes`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use base64::Engine as _;
use serde_json::Value;

mod cli_common;
use cli_common::{alof, ok, scratch, shared_meshes};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// An OBJ as alof writes it: `v`, `vt`, `f v/vt` (1-based in the file, 0-based here).
struct Obj {
    v: Vec<[f64; 3]>,
    vt: Vec<[f64; 2]>,
    f: Vec<[(usize, usize); 3]>,
}

fn read_obj(path: &Path) -> Obj {
    let text = std::fs::read_to_string(path).unwrap();
    let mut obj = Obj {
        v: Vec::new(),
        vt: Vec::new(),
        f: Vec::new(),
    };
    let num = |w: &str| -> f64 { w.parse().unwrap() };
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => obj.v.push([num(w[1]), num(w[2]), num(w[3])]),
            Some(&"vt") => obj.vt.push([num(w[1]), num(w[2])]),
            Some(&"f") => obj.f.push(std::array::from_fn(|c| {
                let (a, b) = w[c + 1].split_once('/').unwrap();
                (
                    a.parse::<usize>().unwrap() - 1,
                    b.parse::<usize>().unwrap() - 1,
                )
            })),
            _ => {}
        }
    }
    obj
}

/// A glTF as alof writes it, decoded: one primitive's attributes and indices, the node's
/// translation.
struct Gltf {
    json: Value,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    indices: Vec<u32>,
    translation: [f64; 3],
}

fn read_gltf(path: &Path) -> Gltf {
    let bytes = std::fs::read(path).unwrap();
    let (json, bin): (Value, Vec<u8>) = if bytes.starts_with(b"glTF") {
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        assert_eq!(u32_at(4), 2);
        assert_eq!(u32_at(8) as usize, bytes.len());
        let json_len = u32_at(12) as usize;
        assert_eq!(&bytes[16..20], b"JSON");
        let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let at = 20 + json_len;
        assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
        let bin_len = u32_at(at) as usize;
        assert_eq!(at + 8 + bin_len, bytes.len());
        (json, bytes[at + 8..].to_vec())
    } else {
        let json: Value = serde_json::from_slice(&bytes).unwrap();
        let uri = json["buffers"][0]["uri"].as_str().unwrap();
        let data = uri
            .strip_prefix("data:application/octet-stream;base64,")
            .unwrap();
        let bin = base64::engine::general_purpose::STANDARD
            .decode(data)
            .unwrap();
        (json, bin)
    };
    // The buffer's declared length; the BIN chunk may pad it by up to 3 bytes.
    let n = json["buffers"][0]["byteLength"].as_u64().unwrap() as usize;
    assert!(bin.len() >= n && bin.len() - n < 4, "{}", path.display());
    let prim = &json["meshes"][0]["primitives"][0];
    assert_eq!(prim["mode"].as_u64().unwrap_or(4), 4, "TRIANGLES");
    let accessor_bytes = |a: &Value, component: u64, n: usize| -> (usize, &[u8]) {
        let acc = &json["accessors"][a.as_u64().unwrap() as usize];
        assert_eq!(acc["componentType"].as_u64().unwrap(), component);
        let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        assert!(view.get("byteStride").is_none());
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        let count = acc["count"].as_u64().unwrap() as usize;
        let size = if component == 5123 { 2 } else { 4 };
        (count, &bin[offset..offset + count * n * size])
    };
    let floats = |a: &Value, n: usize| -> Vec<f32> {
        let (_, b) = accessor_bytes(a, 5126, n);
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let positions: Vec<[f32; 3]> = floats(&prim["attributes"]["POSITION"], 3)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let normals = floats(&prim["attributes"]["NORMAL"], 3)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let texcoords = floats(&prim["attributes"]["TEXCOORD_0"], 2)
        .chunks_exact(2)
        .map(|c| [c[0], c[1]])
        .collect();
    let index_type = json["accessors"][prim["indices"].as_u64().unwrap() as usize]["componentType"]
        .as_u64()
        .unwrap();
    let (_, b) = accessor_bytes(&prim["indices"], index_type, 1);
    let indices: Vec<u32> = if index_type == 5123 {
        assert!(
            positions.len() <= 65535,
            "u16 indices only below the restart value"
        );
        b.chunks_exact(2)
            .map(|c| u32::from(u16::from_le_bytes([c[0], c[1]])))
            .collect()
    } else {
        assert_eq!(index_type, 5125);
        assert!(positions.len() > 65535, "u16 when it fits");
        b.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let node = &json["nodes"][0];
    let translation = match node.get("translation") {
        Some(t) => std::array::from_fn(|k| t[k].as_f64().unwrap()),
        None => [0.0; 3],
    };
    Gltf {
        json,
        positions,
        normals,
        texcoords,
        indices,
        translation,
    }
}

/// Checks the glTF against the OBJ of the same run (see the file's documentation).
fn assert_same_map(name: &str, obj: &Obj, gltf: &Gltf) {
    assert_eq!(gltf.indices.len(), 3 * obj.f.len(), "{name}: triangles");
    let n = gltf.positions.len();
    assert_eq!(gltf.normals.len(), n);
    assert_eq!(gltf.texcoords.len(), n);
    // POSITION's declared bounds are the exact bounds of the data.
    let acc = &gltf.json["accessors"]
        [gltf.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize];
    for k in 0..3 {
        let lo = gltf
            .positions
            .iter()
            .map(|p| p[k])
            .fold(f32::INFINITY, f32::min);
        let hi = gltf
            .positions
            .iter()
            .map(|p| p[k])
            .fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(
            acc["min"][k].as_f64().unwrap(),
            f64::from(lo),
            "{name}: min"
        );
        assert_eq!(
            acc["max"][k].as_f64().unwrap(),
            f64::from(hi),
            "{name}: max"
        );
    }
    let scale = gltf
        .positions
        .iter()
        .flatten()
        .fold(0.0f64, |m, &x| m.max(f64::from(x).abs()));
    // Every glTF vertex stands for one (v, vt) pair, and distinct vertices for distinct pairs.
    let mut pair_of: Vec<Option<(usize, usize)>> = vec![None; n];
    let mut vertex_of: HashMap<(usize, usize), u32> = HashMap::new();
    let mut worst_position = 0.0f64;
    let mut worst_uv = 0.0f64;
    for (t, face) in obj.f.iter().enumerate() {
        for (c, &(v, vt)) in face.iter().enumerate() {
            let g = gltf.indices[3 * t + c];
            let gi = g as usize;
            assert_eq!(
                *pair_of[gi].get_or_insert((v, vt)),
                (v, vt),
                "{name}: vertex {g}"
            );
            assert_eq!(
                *vertex_of.entry((v, vt)).or_insert(g),
                g,
                "{name}: pair {v}/{vt}"
            );
            for k in 0..3 {
                let back = gltf.translation[k] + f64::from(gltf.positions[gi][k]);
                worst_position = worst_position.max((back - obj.v[v][k]).abs());
            }
            let [u, w] = obj.vt[vt];
            let [s, t_] = gltf.texcoords[gi];
            worst_uv = worst_uv
                .max((f64::from(s) - u).abs())
                .max((1.0 - f64::from(t_) - w).abs());
        }
    }
    assert_eq!(
        vertex_of.len(),
        n,
        "{name}: a glTF vertex that no face uses"
    );
    // f32 precision: half an ulp of the largest stored coordinate (and of 1 for uvs in
    // [0, 1]²), with room for the translation's own rounding of the centre.
    assert!(
        worst_position <= scale * f64::from(f32::EPSILON),
        "{name}: positions differ by up to {worst_position:e} (scale {scale})"
    );
    assert!(
        worst_uv <= f64::from(f32::EPSILON),
        "{name}: uvs differ by up to {worst_uv:e}"
    );
    for (i, nrm) in gltf.normals.iter().enumerate() {
        let len = nrm
            .iter()
            .map(|&x| f64::from(x).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            (len - 1.0).abs() < 1e-6,
            "{name}: normal {i} has length {len}"
        );
    }
    // Both sides of a seam have one normal (it belongs to the input vertex).
    let mut normal_of_v: HashMap<usize, [f32; 3]> = HashMap::new();
    for (g, pair) in pair_of.iter().enumerate() {
        let (v, _) = pair.unwrap();
        assert_eq!(
            *normal_of_v.entry(v).or_insert(gltf.normals[g]),
            gltf.normals[g],
            "{name}: seam normals"
        );
    }
    eprintln!(
        "{name}: {} triangles, {n} glTF vertices for {} OBJ vertices used, positions within \
         {worst_position:.1e}, uvs within {worst_uv:.1e}",
        obj.f.len(),
        normal_of_v.len()
    );
}

/// The `distortion` figures of `alof metrics FILE --json`.
fn metrics(dir: &Path, file: &Path) -> Value {
    let report = dir.join(format!(
        "{}.metrics.json",
        file.file_name().unwrap().to_str().unwrap()
    ));
    ok(alof(&["metrics", s(file), "--json", s(&report)]));
    let v: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    v["distortion"].clone()
}

/// Runs `alof COMMAND MESH -o OUT.{obj,glb,gltf}` (plus `extra` flags) and returns the three
/// outputs.
fn outputs(dir: &Path, command: &str, mesh: &str, extra: &[&str]) -> [PathBuf; 3] {
    let input = shared_meshes().join(mesh);
    let stem = mesh.split('.').next().unwrap();
    ["obj", "glb", "gltf"].map(|ext| {
        let out = dir.join(format!("{stem}-{command}.{ext}"));
        let mut args = vec![command, s(&input), "-o", s(&out), "-q"];
        args.extend(extra);
        ok(alof(&args));
        out
    })
}

/// The meshes of both tests: a closed genus-10 mesh cut open (seams), a face with holes, a
/// multi-chart atlas, UTM-scale terrain (translated).
const RUNS: [(&str, &str, &[&str]); 4] = [
    ("flatten", "42400-IDGH.stl", &[]),
    ("flatten", "face_holes.off", &[]),
    ("atlas", "camelhead.off", &["--resolution", "512"]),
    ("flatten", "AcrossRiver.stl.gz", &[]),
];

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn gltf_outputs_hold_the_obj_outputs_map() {
    let dir = scratch("gltf-cli");
    for (command, mesh, extra) in RUNS {
        let [obj_path, glb, gltf] = outputs(&dir, command, mesh, extra);
        let obj = read_obj(&obj_path);
        for path in [&glb, &gltf] {
            let name = format!("{command} {mesh} -> {}", path.display());
            let decoded = read_gltf(path);
            assert_same_map(&name, &obj, &decoded);
            // Translated when the used vertices' box centre is farther from the origin than
            // the box's diagonal: the STL part (centre (128, 80, 222), diagonal 17) and the UTM
            // terrain (~4.75e6), not the face and the camel around the origin.
            let want = matches!(mesh, "42400-IDGH.stl" | "AcrossRiver.stl.gz");
            assert_eq!(decoded.translation != [0.0; 3], want, "{name}: translation");
            // alof's glTF reader gives `alof metrics` the OBJ's figures: the means to 1e-5
            // (f32 inputs), L∞ to 1% (the largest stretch of a sliver triangle moves with the
            // rounding of its corners: 9.18 against 9.20 on 42400-IDGH.stl).
            let (a, b) = (metrics(&dir, &obj_path), metrics(&dir, path));
            for (f, tolerance) in [
                ("l2", 1e-5),
                ("conformal", 1e-5),
                ("area_distortion", 1e-5),
                ("linf", 1e-2),
            ] {
                let (x, y) = (a[f].as_f64().unwrap(), b[f].as_f64().unwrap());
                assert!(
                    (x - y).abs() <= tolerance * x.abs(),
                    "{name}: {f} {x} vs {y}"
                );
            }
            for f in ["flipped", "triangles"] {
                assert_eq!(a[f], b[f], "{name}: {f}");
            }
        }
        let size = |p: &Path| std::fs::metadata(p).unwrap().len();
        eprintln!(
            "{command} {mesh}: obj {} B, glb {} B, gltf {} B",
            size(&obj_path),
            size(&glb),
            size(&gltf)
        );
    }
}

#[test]
fn unknown_output_extensions_fail_before_any_work() {
    let dir = scratch("gltf-ext");
    let input = dir.join("t.off");
    std::fs::write(&input, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    for (command, out) in [("flatten", "t.txt"), ("atlas", "t.obj.gz"), ("demo", "t")] {
        let out = dir.join(out);
        let mut args = vec![command];
        if command != "demo" {
            args.push(s(&input));
        }
        args.extend(["-o", s(&out)]);
        let run = alof(&args);
        assert_eq!(run.status.code(), Some(1), "{command}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains("unknown output format: give a file name ending in .obj"),
            "{stderr}"
        );
        assert!(!out.exists());
    }
    // A .glb input flattens like its source (positions welded back across the seams).
    let glb = dir.join("t.glb");
    ok(alof(&["flatten", s(&input), "-o", s(&glb), "-q"]));
    let again = dir.join("again.gltf");
    ok(alof(&["flatten", s(&glb), "-o", s(&again), "-q"]));
    let gltf = read_gltf(&again);
    assert_eq!(gltf.indices.len(), 3);
}

/// The validator's command (`node scripts/gltf-validate.mjs`), or why it cannot run.
fn validator() -> Result<(String, PathBuf), String> {
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let script = scripts.join("gltf-validate.mjs");
    if !scripts.join("node_modules/gltf-validator").is_dir() {
        return Err(format!(
            "the validator is not installed in {} (npm ci --prefix scripts)",
            scripts.display()
        ));
    }
    match Command::new("node").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(("node".to_string(), script)),
        _ => Err("node is not on the PATH (apt-get install nodejs npm)".to_string()),
    }
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn khronos_validator_finds_no_errors_and_no_warnings() {
    let required = std::env::var("ALOF_REQUIRE_GLTF_VALIDATOR").is_ok_and(|v| v == "1");
    let (node, script) = match validator() {
        Ok(v) => v,
        Err(why) => {
            assert!(!required, "ALOF_REQUIRE_GLTF_VALIDATOR=1 but {why}");
            eprintln!("SKIPPED: {why}");
            return;
        }
    };
    let dir = scratch("gltf-validator");
    let mut files = Vec::new();
    for (command, mesh, extra) in RUNS {
        let [_, glb, gltf] = outputs(&dir, command, mesh, extra);
        files.extend([glb, gltf]);
    }
    let demo = dir.join("demo.glb");
    ok(alof(&["demo", "-o", s(&demo), "-q", "--vertices", "2000"]));
    files.push(demo);
    for file in files {
        let run = Command::new(&node)
            .arg(&script)
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&run.stderr)
        );
        let report: Value = serde_json::from_slice(&run.stdout).unwrap();
        let infos: Vec<String> = report["messages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| format!("{} at {}", m["code"], m["pointer"]))
            .collect();
        eprintln!(
            "{}: {} errors, {} warnings, {} infos {infos:?}",
            file.file_name().unwrap().to_str().unwrap(),
            report["numErrors"],
            report["numWarnings"],
            report["numInfos"]
        );
        assert_eq!(report["numErrors"], 0, "{}: {report:#}", file.display());
        assert_eq!(report["numWarnings"], 0, "{}: {report:#}", file.display());
    }
}
