//! `alof atlas` from the command line: the OBJ, the report's atlas section, bad flags.

mod cli_common;

use cli_common::{alof, ok, scratch};

/// A closed octahedron-like sphere as OFF text.
fn sphere_off() -> String {
    let (n_around, n_rings) = (16, 8);
    let mut v = vec![[0.0, 0.0, 1.0]];
    for r in 1..n_rings {
        let th = std::f64::consts::PI * r as f64 / n_rings as f64;
        for a in 0..n_around {
            let ph = 2.0 * std::f64::consts::PI * a as f64 / n_around as f64;
            v.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    v.push([0.0, 0.0, -1.0]);
    let ring = |r: usize, a: usize| 1 + (r - 1) * n_around + a % n_around;
    let south = v.len() - 1;
    let mut f = Vec::new();
    for a in 0..n_around {
        f.push([0, ring(1, a), ring(1, a + 1)]);
        for r in 1..n_rings - 1 {
            f.push([ring(r, a), ring(r + 1, a), ring(r + 1, a + 1)]);
            f.push([ring(r, a), ring(r + 1, a + 1), ring(r, a + 1)]);
        }
        f.push([ring(n_rings - 1, a), south, ring(n_rings - 1, a + 1)]);
    }
    let mut s = format!("OFF\n{} {} 0\n", v.len(), f.len());
    for p in &v {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    for t in &f {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    s
}

#[test]
fn a_closed_mesh_becomes_a_packed_atlas_with_its_report() {
    let dir = scratch("atlas-cli");
    let input = dir.join("sphere.off");
    std::fs::write(&input, sphere_off()).unwrap();
    let output = dir.join("sphere.uv.obj");
    let json = dir.join("sphere.json");
    let out = ok(alof(&[
        "atlas",
        input.to_str().unwrap(),
        "-o",
        output.to_str().unwrap(),
        "--resolution",
        "512",
        "--padding",
        "3",
        "--json",
        json.to_str().unwrap(),
    ]));
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(
        summary.contains("atlas      512×512 texels, padding 3"),
        "{summary}"
    );
    let obj = std::fs::read_to_string(&output).unwrap();
    let vt: Vec<[f64; 2]> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("vt "))
        .map(|l| {
            let mut it = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
            [it.next().unwrap(), it.next().unwrap()]
        })
        .collect();
    assert!(!vt.is_empty());
    assert!(
        vt.iter()
            .all(|p| (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]))
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let atlas = &report["atlas"];
    assert_eq!(atlas["resolution"], 512);
    assert_eq!(atlas["padding"], 3);
    assert_eq!(atlas["padding_conflicts"], 0);
    assert_eq!(atlas["outside_unit_square"], 0);
    assert!(atlas["splits"].as_u64().unwrap() >= 1, "{atlas}");
    // The packing's own times lie within the call's.
    let ms = |key: &str| atlas[key].as_f64().unwrap();
    assert!(ms("packing_ms") > 0.0, "{atlas}");
    assert!(
        ms("packing_cuts_ms") + ms("packing_ms") <= ms("wall_ms"),
        "{atlas}"
    );
    assert!(report["charts"].as_array().unwrap().len() >= 2);
    assert_eq!(report["distortion"]["flipped"], 0);
    assert_eq!(report["overlaps"]["overlapping_pairs"], 0);
    // `alof metrics` reads the written atlas back with the same figures.
    let metrics = ok(alof(&["metrics", output.to_str().unwrap()]));
    let m = String::from_utf8_lossy(&metrics.stdout);
    assert!(m.contains("flipped 0"), "{m}");
    assert!(m.contains("0 overlapping triangle pairs"), "{m}");
}

#[test]
fn bad_flags_and_a_density_that_does_not_fit_exit_1_and_write_nothing() {
    let dir = scratch("atlas-cli-bad");
    let input = dir.join("sphere.off");
    std::fs::write(&input, sphere_off()).unwrap();
    let output = dir.join("out.obj");
    let (i, o) = (input.to_str().unwrap(), output.to_str().unwrap());
    for (args, needle) in [
        (vec!["--max-stretch", "0.5"], "--max-stretch 0.5"),
        (vec!["--resolution", "8"], "--resolution 8"),
        (
            vec!["--padding", "300", "--resolution", "1024"],
            "--padding 300",
        ),
        (vec!["--texels-per-unit=-1"], "--texels-per-unit -1"),
        (vec!["--seam-weight=-0.1"], "--seam-weight -0.1"),
        (vec!["--seam-weight", "inf"], "--seam-weight inf"),
        (vec!["--seam-weight", "NaN"], "--seam-weight NaN"),
        (vec!["--seam-weight", "-2"], "--seam-weight -2"),
        (
            vec!["--texels-per-unit", "100000", "--resolution", "256"],
            "lower the texels per unit or raise the resolution",
        ),
    ] {
        let mut all = vec!["atlas", i, "-o", o];
        all.extend(args.iter().copied());
        let out = alof(&all);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!output.exists(), "{args:?}: an output was written");
    }
}
