//! Rendering time on a 100k-triangle mesh (ignored by default: run with
//! `cargo test --release -p alof-render --test timing -- --ignored --nocapture`).

use std::time::Instant;

use alof_render::{
    CheckerOptions, LayoutOptions, UvMesh, layout_svg, render_checker, render_layout,
};

#[test]
#[ignore = "timing; run in release with --ignored"]
fn pictures_of_100k_triangles_take_well_under_a_second() {
    let (nu, nv) = (224, 224);
    let m = alof::shapes::cylinder_patch(1.0, 3.0, 2.0, nu, nv);
    let uv: Vec<[f64; 2]> = (0..m.positions.len())
        .map(|v| {
            let (i, j) = (v % (nu + 1), v / (nu + 1));
            [i as f64 / nu as f64 * 3.0, j as f64 / nv as f64 * 2.0]
        })
        .collect();
    assert!(m.triangles.len() >= 100_000);
    let mesh = UvMesh::new(&m.positions, &m.triangles, &uv, &m.triangles).unwrap();

    // The best of 3 runs of each (the machine is shared).
    let best = |f: &dyn Fn()| {
        (0..3)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed()
            })
            .min()
            .unwrap()
    };
    let layout = render_layout(&mesh, &LayoutOptions::default()).unwrap();
    let t_layout = best(&|| drop(render_layout(&mesh, &LayoutOptions::default()).unwrap()));
    let t = Instant::now();
    let mut png = Vec::new();
    layout.image.write_png(&mut png).unwrap();
    let t_png = t.elapsed();
    let svg = layout_svg(&mesh, &LayoutOptions::default()).unwrap();
    let t_svg = best(&|| drop(layout_svg(&mesh, &LayoutOptions::default()).unwrap()));
    let checker = render_checker(&mesh, &CheckerOptions::default()).unwrap();
    let t_checker = best(&|| drop(render_checker(&mesh, &CheckerOptions::default()).unwrap()));
    let t = Instant::now();
    let mut png2 = Vec::new();
    checker.image.write_png(&mut png2).unwrap();
    let t_png2 = t.elapsed();
    println!(
        "{} triangles, best of 3: layout {:.0} ms ({}×{} px) + PNG {:.0} ms ({} KiB); SVG {:.0} ms ({} KiB); \
         checker {:.0} ms ({}×{} px) + PNG {:.0} ms ({} KiB)",
        m.triangles.len(),
        t_layout.as_secs_f64() * 1e3,
        layout.image.width(),
        layout.image.height(),
        t_png.as_secs_f64() * 1e3,
        png.len() / 1024,
        t_svg.as_secs_f64() * 1e3,
        svg.svg.len() / 1024,
        t_checker.as_secs_f64() * 1e3,
        checker.image.width(),
        checker.image.height(),
        t_png2.as_secs_f64() * 1e3,
        png2.len() / 1024,
    );
    assert!(t_layout.as_secs_f64() < 1.0 && t_checker.as_secs_f64() < 1.0);
}
