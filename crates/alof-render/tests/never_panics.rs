//! The renderers never panic: random small meshes with hostile values (NaN, infinities, huge
//! and tiny coordinates, repeated and collinear corners) give a picture or an error.

use alof::shapes::SplitMix64;
use alof_render::{
    CheckerOptions, LayoutOptions, UvMesh, Wireframe, layout_svg, render_checker, render_layout,
};

fn value(rng: &mut SplitMix64) -> f64 {
    match rng.next_u64() % 12 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -1e300,
        3 => 1e-300,
        4 => 0.0,
        5 => 1e9,
        _ => rng.range(-1.0, 1.0),
    }
}

#[test]
fn random_hostile_meshes_give_a_picture_or_an_error() {
    let mut rng = SplitMix64::new(2024);
    let (mut pictures, mut errors) = (0, 0);
    for case in 0..300 {
        let n_vertices = 3 + (rng.next_u64() % 12) as usize;
        let n_uv = 1 + (rng.next_u64() % 12) as usize;
        let n_tris = (rng.next_u64() % 10) as usize;
        // Every third case draws a hostile value for about one coordinate in four.
        let hostile = case % 3 == 0;
        let coord = |rng: &mut SplitMix64| {
            if hostile && rng.next_u64() % 4 == 0 {
                value(rng)
            } else {
                rng.range(-1.0, 1.0)
            }
        };
        let positions: Vec<[f64; 3]> = (0..n_vertices)
            .map(|_| [coord(&mut rng), coord(&mut rng), coord(&mut rng)])
            .collect();
        let uv: Vec<[f64; 2]> = (0..n_uv)
            .map(|_| [coord(&mut rng), coord(&mut rng)])
            .collect();
        let pick = |rng: &mut SplitMix64, n: usize| (rng.next_u64() % n as u64) as u32;
        let triangles: Vec<[u32; 3]> = (0..n_tris)
            .map(|_| {
                [
                    pick(&mut rng, n_vertices),
                    pick(&mut rng, n_vertices),
                    pick(&mut rng, n_vertices),
                ]
            })
            .collect();
        let uv_triangles: Vec<[u32; 3]> = (0..n_tris)
            .map(|_| {
                [
                    pick(&mut rng, n_uv),
                    pick(&mut rng, n_uv),
                    pick(&mut rng, n_uv),
                ]
            })
            .collect();
        let mesh = UvMesh::new(&positions, &triangles, &uv, &uv_triangles).unwrap();
        let layout = LayoutOptions::default()
            .with_size(64)
            .with_supersample(2)
            .with_wireframe(Wireframe::On)
            .with_title("random");
        let checker = CheckerOptions::default().with_size(64).with_views(2);
        for ok in [
            render_layout(&mesh, &layout).is_ok(),
            layout_svg(&mesh, &layout).is_ok(),
            render_checker(&mesh, &checker).is_ok(),
        ] {
            if ok {
                pictures += 1;
            } else {
                errors += 1;
            }
        }
    }
    // Both outcomes occur: the cases are neither all drawable nor all refused.
    assert!(
        pictures > 100 && errors > 50,
        "{pictures} pictures, {errors} errors"
    );
}
