//! `alof render` and `alof flatten --png` end to end, running the built binary and decoding
//! the pictures it writes.
//!
//! Tests on the shared meshes (`../shared/meshes` beside the repository) are ignored when the
//! folder is missing (see `cli_common::shared_meshes`).

use std::fmt::Write as _;
use std::path::Path;
use std::process::Output;

use alof_render::{
    BACKGROUND, CHECKER_DARK, FLIP_COLOR, Image, LayoutOptions, UvMesh, render_layout,
};

mod cli_common;
use cli_common::{alof, ok, scratch, shared_meshes};

fn fails_with(out: Output, code: i32, message: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {stderr}");
    assert!(
        stderr.contains(message),
        "expected {message:?} in: {stderr}"
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn png(path: &Path) -> Image {
    Image::decode_png(&std::fs::read(path).unwrap()).unwrap()
}

/// A flat n × n grid on [0, 1]² as (positions, triangles), UV = (x, y).
fn grid(n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let m = alof::shapes::grid(n, n, 1.0, 1.0);
    (m.positions, m.triangles)
}

/// Writes an OBJ with one `vt` per vertex (UV = (x, y)) and faces `f v/vt`, where the faces
/// listed in `reversed` give their texture indices in reversed order (a flipped UV triangle
/// over the same place).
fn write_grid_obj(path: &Path, n: usize, reversed: &[usize]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (p, t) = grid(n);
    let mut text = String::new();
    for q in &p {
        writeln!(text, "v {} {} {}", q[0], q[1], q[2]).unwrap();
    }
    for q in &p {
        writeln!(text, "vt {} {}", q[0], q[1]).unwrap();
    }
    for (f, tri) in t.iter().enumerate() {
        let vt = if reversed.contains(&f) {
            [tri[0], tri[2], tri[1]]
        } else {
            *tri
        };
        writeln!(
            text,
            "f {}/{} {}/{} {}/{}",
            tri[0] + 1,
            vt[0] + 1,
            tri[1] + 1,
            vt[1] + 1,
            tri[2] + 1,
            vt[2] + 1
        )
        .unwrap();
    }
    std::fs::write(path, text).unwrap();
    (p, t)
}

/// Whether `c` is a shaded dark checker square (blue dominant, like [`CHECKER_DARK`]).
fn is_dark(c: [u8; 3]) -> bool {
    i32::from(c[2]) > i32::from(c[0]) + 40
}

/// Whether `c` is a shaded light checker square (near-neutral, bright, not background).
fn is_light(c: [u8; 3]) -> bool {
    c != BACKGROUND && c[0] > 110 && (i32::from(c[0]) - i32::from(c[2])).abs() < 40
}

/// Checks every view of a checker picture made with `--views 4 --view-size SIZE`: the
/// expected size, background in the tile's corners, both checker colours inside the model's
/// silhouette (the non-background pixels), and a silhouette that fills the tile.
fn check_checker_picture(img: &Image, size: u32) {
    assert_eq!(img.width(), 4 * size);
    let header = img.height() - size;
    assert!((40..=100).contains(&header), "header {header} px");
    assert!(is_dark(CHECKER_DARK));
    for k in 0..4 {
        let (x0, y0) = (k * size, header);
        for (x, y) in [(x0 + 3, y0 + 3), (x0 + size - 3, y0 + 3)] {
            assert_eq!(
                img.get(x, y),
                Some(BACKGROUND),
                "view {k} corner ({x}, {y})"
            );
        }
        let (mut dark, mut light, mut inside) = (0, 0, 0);
        let (mut lo, mut hi) = (u32::MAX, 0);
        for y in y0..y0 + size - 30 {
            for x in x0 + 2..x0 + size {
                let c = img.get(x, y).unwrap();
                if c == BACKGROUND {
                    continue;
                }
                inside += 1;
                lo = lo.min(y);
                hi = hi.max(y);
                dark += usize::from(is_dark(c));
                light += usize::from(is_light(c));
            }
        }
        assert!(inside > 2000, "view {k}: the model covers {inside} px");
        assert!(
            dark > inside / 10 && light > inside / 10,
            "view {k}: {dark} dark and {light} light checker pixels of {inside}"
        );
        // Camera fit: the silhouette spans most of the tile's height or width.
        assert!(hi - lo > size / 3, "view {k}: rows {lo}..{hi}");
    }
}

#[test]
fn render_draws_the_demo_output() {
    let dir = scratch("demo");
    let obj = dir.join("demo.obj");
    ok(alof(&["demo", "-o", s(&obj), "-q", "--vertices", "2000"]));
    let (layout, checker) = (dir.join("layout.png"), dir.join("views.png"));
    let out = ok(alof(&[
        "render",
        s(&obj),
        "--layout",
        s(&layout),
        "--checker",
        s(&checker),
        "--size",
        "400",
        "--view-size",
        "200",
    ]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("layout") && stdout.contains("checker"),
        "{stdout}"
    );
    assert!(stdout.contains("0 flipped"), "{stdout}");

    let img = png(&layout);
    // The UV plot is 400 px on its longer side, plus the header and the legend.
    assert!(
        img.width() > 400 + 250 && img.height() > 400,
        "{}×{}",
        img.width(),
        img.height()
    );
    // The demo map has no flip: no flip colour anywhere but the legend's swatch (the legend
    // is right of the plot, so count left of x = 450).
    let flips = (0..img.height())
        .flat_map(|y| (0..450).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) == Some(FLIP_COLOR))
        .count();
    assert_eq!(flips, 0);
    // Most of the plot is coloured (the sheet fills its bounding box but for the corners
    // of its rotated square and the holes).
    let coloured = (100..400)
        .flat_map(|y| (40..430).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get(x, y) != Some(BACKGROUND))
        .count();
    assert!(coloured > 300 * 390 / 3, "{coloured}");

    check_checker_picture(&png(&checker), 200);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_flipped_triangle_gets_the_flip_colour_at_its_centroid() {
    let dir = scratch("flip");
    let obj = dir.join("flip.obj");
    let flipped = 37;
    let (p, t) = write_grid_obj(&obj, 6, &[flipped]);
    let layout = dir.join("flip.png");
    let out = ok(alof(&[
        "render",
        s(&obj),
        "--layout",
        s(&layout),
        "--size",
        "360",
    ]));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("1 flipped in magenta"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let img = png(&layout);

    // Where the triangle lands: the library's mapping for the same map and size.
    let uv: Vec<[f64; 2]> = p.iter().map(|q| [q[0], q[1]]).collect();
    let mut uv_t = t.clone();
    uv_t[flipped].swap(1, 2);
    let mesh = UvMesh::new(&p, &t, &uv, &uv_t).unwrap();
    let opts = LayoutOptions::default()
        .with_size(360)
        .with_title("flip.obj");
    let expected = render_layout(&mesh, &opts).unwrap();
    assert_eq!(expected.stats.distortion.flipped, 1);
    let q = t[flipped].map(|v| uv[v as usize]);
    let c = [
        (q[0][0] + q[1][0] + q[2][0]) / 3.0,
        (q[0][1] + q[1][1] + q[2][1]) / 3.0,
    ];
    let px = expected.stats.pixel_of(c);
    assert_eq!(img.get(px[0] as u32, px[1] as u32), Some(FLIP_COLOR));
    // A triangle far from it is not in the flip colour, and the CLI drew the library's
    // picture exactly.
    let q = t[0].map(|v| uv[v as usize]);
    let far = expected.stats.pixel_of([
        (q[0][0] + q[1][0] + q[2][0]) / 3.0,
        (q[0][1] + q[1][1] + q[2][1]) / 3.0,
    ]);
    let c = img.get(far[0] as u32, far[1] as u32).unwrap();
    assert_ne!(c, FLIP_COLOR);
    assert_ne!(c, BACKGROUND);
    assert_eq!(img, expected.image);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn svg_layout_has_one_polygon_per_triangle() {
    let dir = scratch("svg");
    let obj = dir.join("grid.obj");
    let (_, t) = write_grid_obj(&obj, 5, &[3]);
    let svg_path = dir.join("grid.svg");
    ok(alof(&["render", s(&obj), "--layout", s(&svg_path)]));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<svg ").count(), 1);
    // Every triangle, the flipped one included, is one polygon; each element is closed.
    assert_eq!(svg.matches("<polygon ").count(), t.len());
    for line in svg.lines().filter(|l| l.starts_with("<polygon ")) {
        assert!(line.ends_with("/>"), "{line}");
    }
    assert_eq!(
        svg.matches("<text ").count(),
        svg.matches("</text>").count()
    );
    assert!(
        svg.contains("fill=\"#ff00ff\""),
        "the flipped triangle in the flip colour"
    );
    assert!(svg.contains("L∞ ") && svg.contains("flipped 1"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn maps_with_seams_and_several_charts_are_drawn() {
    // Two charts: the left and right halves of the grid, with their own texture
    // coordinates, the right half moved by +0.3 in u.
    let dir = scratch("seams");
    let obj = dir.join("seams.obj");
    let (p, t) = grid(4);
    let mut text = String::new();
    for q in &p {
        writeln!(text, "v {} {} {}", q[0], q[1], q[2]).unwrap();
    }
    for q in &p {
        writeln!(text, "vt {} {}", q[0], q[1]).unwrap();
    }
    for q in &p {
        writeln!(text, "vt {} {}", q[0] + 0.3, q[1]).unwrap();
    }
    for tri in &t {
        let right = tri.iter().map(|&v| p[v as usize][0]).sum::<f64>() > 1.5;
        let off = if right { p.len() as u32 } else { 0 };
        let c = tri.map(|v| format!("{}/{}", v + 1, v + off + 1));
        writeln!(text, "f {} {} {}", c[0], c[1], c[2]).unwrap();
    }
    std::fs::write(&obj, text).unwrap();
    let layout = dir.join("seams.png");
    let out = ok(alof(&["render", s(&obj), "--layout", s(&layout)]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("16 boundary + 8 seam edges"), "{stdout}");
    assert!(stdout.contains("colours"), "{stdout}");
    let img = png(&layout);
    // The seams are drawn in orange.
    let orange = img
        .pixels()
        .chunks(3)
        .filter(|c| c[0] > 230 && (110..150).contains(&c[1]) && c[2] < 60)
        .count();
    assert!(orange > 200, "seam pixels: {orange}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn flatten_png_writes_both_pictures_beside_the_obj() {
    let meshes = shared_meshes();
    let dir = scratch("flatten");
    let obj = dir.join("fh.obj");
    let prefix = dir.join("fh");
    let out = ok(alof(&[
        "flatten",
        s(&meshes.join("face_holes.off")),
        "-o",
        s(&obj),
        "--png",
        s(&prefix),
    ]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("fh-layout.png") && stdout.contains("fh-checker.png"),
        "{stdout}"
    );
    assert!(obj.is_file());
    let layout = png(&dir.join("fh-layout.png"));
    assert!(layout.width() > 1024 && layout.height() > 600);
    // The border and the 6 holes are drawn in black.
    let black = layout
        .pixels()
        .chunks(3)
        .filter(|c| c.iter().all(|&v| v < 30))
        .count();
    assert!(black > 2000, "{black}");
    check_checker_picture(&png(&dir.join("fh-checker.png")), 512);

    // The same pictures from the written OBJ: `alof render` on it, same figures.
    let again = dir.join("again.png");
    let out = ok(alof(&["render", s(&obj), "--layout", s(&again)]));
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 flipped"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_requests_exit_1_and_leave_no_file() {
    let dir = scratch("bad");
    let obj = dir.join("g.obj");
    write_grid_obj(&obj, 3, &[]);
    let o = s(&obj);
    fails_with(alof(&["render", o]), 1, "nothing to draw: give --layout");
    let jpg = dir.join("x.jpg");
    fails_with(
        alof(&["render", o, "--layout", s(&jpg)]),
        1,
        "must end in .png or .svg",
    );
    fails_with(
        alof(&["render", o, "--checker", s(&dir.join("x.svg"))]),
        1,
        "must end in .png",
    );
    let missing = dir.join("no/such/folder/x.png");
    fails_with(
        alof(&["render", o, "--layout", s(&missing)]),
        1,
        "does not exist",
    );
    let folder = dir.join("folder.png");
    std::fs::create_dir(&folder).unwrap();
    fails_with(
        alof(&["render", o, "--layout", s(&folder)]),
        1,
        "it is a directory",
    );
    let ok_png = dir.join("ok.png");
    fails_with(
        alof(&["render", o, "--layout", s(&ok_png), "--range", "2:1"]),
        1,
        "--range 2:1",
    );
    fails_with(
        alof(&["render", o, "--checker", s(&ok_png), "--views", "0"]),
        1,
        "views",
    );
    fails_with(
        alof(&["render", o, "--layout", s(&ok_png), "--size", "5"]),
        1,
        "out of range",
    );
    fails_with(
        alof(&["render", s(&dir.join("none.obj")), "--layout", s(&ok_png)]),
        1,
        "none.obj",
    );
    // An OBJ without texture coordinates, and one whose UVs are all NaN.
    let plain = dir.join("plain.obj");
    std::fs::write(&plain, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    fails_with(
        alof(&["render", s(&plain), "--layout", s(&ok_png)]),
        1,
        "no texture coordinates",
    );
    let nan = dir.join("nan.obj");
    std::fs::write(
        &nan,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt nan 0\nvt 1 nan\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    fails_with(
        alof(&["render", s(&nan), "--layout", s(&ok_png)]),
        1,
        "finite texture coordinates",
    );
    let point = dir.join("point.obj");
    std::fs::write(&point, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n").unwrap();
    fails_with(
        alof(&["render", s(&point), "--layout", s(&ok_png)]),
        1,
        "bounding box is 0 × 0",
    );
    // flatten --png into a missing folder fails before any work: no OBJ either.
    let out_obj = dir.join("out.obj");
    fails_with(
        alof(&["flatten", o, "-o", s(&out_obj), "--png", s(&missing), "-q"]),
        1,
        "does not exist",
    );
    assert!(!out_obj.exists());
    assert!(!ok_png.exists() && !jpg.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nan_uvs_of_some_triangles_are_left_out_not_fatal() {
    let dir = scratch("some-nan");
    let obj = dir.join("g.obj");
    write_grid_obj(&obj, 3, &[]);
    // Make the texture coordinate of vertex 6 (an interior vertex) NaN.
    let text = std::fs::read_to_string(&obj).unwrap();
    let mut k = 0;
    let text: String = text
        .lines()
        .map(|l| {
            let line = if l.starts_with("vt ") {
                k += 1;
                if k == 6 {
                    "vt nan nan".to_string()
                } else {
                    l.to_string()
                }
            } else {
                l.to_string()
            };
            line + "\n"
        })
        .collect();
    std::fs::write(&obj, text).unwrap();
    let layout = dir.join("l.png");
    let checker = dir.join("c.png");
    let out = ok(alof(&[
        "render",
        s(&obj),
        "--layout",
        s(&layout),
        "--checker",
        s(&checker),
        "--view-size",
        "128",
    ]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("triangles with NaN/inf UVs not drawn"),
        "{stdout}"
    );
    assert!(png(&layout).width() > 0 && png(&checker).width() == 4 * 128);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn flatten_png_works_with_and_without_pins() {
    let dir = scratch("flatten-pins");
    let input = dir.join("grid.obj");
    write_grid_obj(&input, 6, &[]);
    for (name, extra) in [
        ("free", &[][..]),
        ("pinned", &["--pin", "0:0,0", "--pin", "6:2,0"][..]),
    ] {
        let obj = dir.join(format!("{name}.obj"));
        let prefix = dir.join(name);
        let mut args = vec!["flatten", s(&input), "-o", s(&obj), "--png", s(&prefix)];
        args.extend_from_slice(extra);
        let out = ok(alof(&args));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains(&format!("{name}-layout.png")), "{stdout}");
        let layout = png(&dir.join(format!("{name}-layout.png")));
        let checker = png(&dir.join(format!("{name}-checker.png")));
        assert!(layout.width() > 1024);
        check_checker_picture(&checker, 512);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// (boundary, seam) edge counts of the `layout` summary line ("… N boundary + M seam edges").
fn edge_counts(out: &Output) -> (usize, usize) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("layout"))
        .unwrap_or_else(|| panic!("no layout line in:\n{stdout}"));
    let (before, after) = line.split_once(" boundary + ").unwrap();
    let boundary = before.rsplit(' ').next().unwrap().parse().unwrap();
    let seams = after.split(' ').next().unwrap().parse().unwrap();
    (boundary, seams)
}

/// `flatten --png` and `render` of the OBJ it wrote: the same boundary and seam counts.
fn flatten_png_and_render_agree(input: &Path, dir: &Path) -> (usize, usize) {
    let obj = dir.join("cut.obj");
    let flat = ok(alof(&[
        "flatten",
        s(input),
        "-o",
        s(&obj),
        "--png",
        s(&dir.join("cut")),
    ]));
    let drawn = ok(alof(&[
        "render",
        s(&obj),
        "--layout",
        s(&dir.join("rendered.png")),
    ]));
    let counts = edge_counts(&flat);
    assert_eq!(counts, edge_counts(&drawn), "flatten --png vs render");
    counts
}

#[test]
fn flatten_png_draws_the_seams_of_a_cut_torus_as_render_does() {
    let dir = scratch("torus-seams");
    let m = alof::shapes::torus(1.0, 0.4, 24, 12);
    let mut text = String::new();
    for p in &m.positions {
        writeln!(text, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for t in &m.triangles {
        writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    let input = dir.join("torus.obj");
    std::fs::write(&input, text).unwrap();
    // Closed, genus 1: cut open along seams, no border of its own.
    let (boundary, seams) = flatten_png_and_render_agree(&input, &dir);
    assert_eq!(boundary, 0);
    assert!(seams > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn flatten_png_draws_the_seams_of_42400_idgh_as_render_does() {
    let dir = scratch("idgh-seams");
    let (_, seams) = flatten_png_and_render_agree(&shared_meshes().join("42400-IDGH.stl"), &dir);
    assert!(seams > 100, "{seams} seam edges");
    let _ = std::fs::remove_dir_all(&dir);
}
