//! Cleaning the real meshes of `../shared/meshes` (see its `MANIFEST.md` for the expected
//! statistics). When the folder is missing the tests are ignored (see `common::shared_meshes`).

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use alof::Error;
use alof::io::{RawMesh, read_path};
use alof::mesh::{CleanMesh, CleanOptions, TriMesh, clean, split_components};
use alof::shapes::SplitMix64;

mod common;

use common::shared_meshes;

fn read(dir: &Path, name: &str) -> RawMesh {
    let path = dir.join(name);
    read_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn options(cut: bool) -> CleanOptions {
    let mut options = CleanOptions::default();
    options.cut_nonmanifold = cut;
    options
}

/// Cleans, timing it and printing the report.
fn clean_timed(name: &str, raw: &RawMesh, cut: bool) -> Result<CleanMesh, Error> {
    let start = Instant::now();
    let result = clean(raw, &options(cut));
    let took = start.elapsed();
    match &result {
        Ok(c) => eprintln!("{name} (cut_nonmanifold: {cut}): {took:?}\n{:#?}", c.report),
        Err(e) => eprintln!("{name} (cut_nonmanifold: {cut}): {took:?}: error: {e}"),
    }
    result
}

/// The result invariants of `clean` (a copy of `alof::mesh`'s internal check, independent of
/// its implementation): finite positions, every vertex used, no repeated index, every edge
/// with 1 or 2 triangles, interior edges traversed in opposite directions, and a single fan
/// of triangles around every vertex.
fn check_invariants(mesh: &TriMesh) -> Result<(), String> {
    let n_v = mesh.n_vertices();
    if let Some(v) = mesh
        .positions
        .iter()
        .position(|p| !p.iter().all(|x| x.is_finite()))
    {
        return Err(format!("vertex {v} is not finite"));
    }
    let mut used = vec![false; n_v];
    let mut edges: HashMap<(u32, u32), Vec<(usize, bool)>> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            return Err(format!("triangle {t} {tri:?} repeats an index"));
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            used[a as usize] = true;
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((t, a < b));
        }
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(format!("vertex {v} is unused"));
    }
    // Union-find over corners (t, vertex) joined across interior edges. Its own, on purpose:
    // this is the oracle of the library's check, whose fans come from the library's union-find.
    let mut parent: Vec<usize> = (0..3 * mesh.n_triangles()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let corner = |t: usize, v: u32| 3 * t + mesh.triangles[t].iter().position(|&w| w == v).unwrap();
    for (&(a, b), tris) in &edges {
        match tris.as_slice() {
            [_] => {}
            [(t1, d1), (t2, d2)] => {
                if d1 == d2 {
                    return Err(format!(
                        "edge ({a}, {b}) traversed twice in the same direction"
                    ));
                }
                for v in [a, b] {
                    let (r1, r2) = (
                        find(&mut parent, corner(*t1, v)),
                        find(&mut parent, corner(*t2, v)),
                    );
                    parent[r1] = r2;
                }
            }
            more => return Err(format!("edge ({a}, {b}) has {} triangles", more.len())),
        }
    }
    let mut root_of_vertex = vec![usize::MAX; n_v];
    for c in 0..3 * mesh.n_triangles() {
        let v = mesh.triangles[c / 3][c % 3] as usize;
        let r = find(&mut parent, c);
        if root_of_vertex[v] == usize::MAX {
            root_of_vertex[v] = r;
        } else if root_of_vertex[v] != r {
            return Err(format!("vertex {v} is pinched"));
        }
    }
    Ok(())
}

/// Every kept triangle maps back, through the origins, to its input face's vertices.
fn check_maps(raw: &RawMesh, c: &CleanMesh) {
    assert_eq!(c.vertex_origin.len(), c.mesh.n_vertices());
    assert_eq!(c.face_origin.len(), c.mesh.n_triangles());
    for (t, tri) in c.mesh.triangles.iter().enumerate() {
        let face = raw.face(c.face_origin[t] as usize);
        for &v in tri {
            let o = c.vertex_origin[v as usize];
            assert!(
                face.contains(&o),
                "triangle {t}: vertex {v} from {o} not in face {face:?}"
            );
            assert_eq!(c.mesh.positions[v as usize], raw.positions[o as usize]);
        }
    }
}

fn clean_ok(name: &str, raw: &RawMesh, cut: bool) -> CleanMesh {
    let c = clean_timed(name, raw, cut).unwrap_or_else(|e| panic!("{name}: {e}"));
    check_invariants(&c.mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
    check_maps(raw, &c);
    c
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn bun_zipper_drops_its_unreferenced_vertices() {
    let dir = shared_meshes();
    let raw = read(&dir, "bun_zipper.ply");
    let c = clean_ok("bun_zipper.ply", &raw, false);
    assert_eq!(c.report.unreferenced_vertices, 1113);
    assert_eq!(c.mesh.n_vertices(), 34_834);
    assert_eq!(c.mesh.n_triangles(), 69_451);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn nonmanifold_meshes_fail_by_default_and_clean_when_cut() {
    let dir = shared_meshes();
    for name in ["bun_zipper_res4.ply", "beetle.obj"] {
        let raw = read(&dir, name);
        match clean_timed(name, &raw, false) {
            Err(Error::NonManifoldEdge { faces, .. }) => assert!(faces >= 3),
            other => panic!("{name}: expected a non-manifold edge, got {other:?}"),
        }
        let c = clean_ok(name, &raw, true);
        assert!(c.report.nonmanifold_edges_cut > 0, "{name}");
    }
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn beetle_off_pinched_vertices_are_split() {
    let dir = shared_meshes();
    let raw = read(&dir, "beetle.off");
    let c = clean_ok("beetle.off", &raw, false);
    assert_eq!(c.report.pinched_vertices_split, 2);
    assert_eq!(
        c.mesh.n_vertices(),
        raw.positions.len() + c.report.pinched_vertices_split
    );
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn idgh_stl_drops_its_zero_area_triangles() {
    let dir = shared_meshes();
    let raw = read(&dir, "42400-IDGH.stl");
    let c = clean_ok("42400-IDGH.stl", &raw, false);
    assert_eq!(c.report.zero_area_triangles, 3);
    assert_eq!(c.report.repeated_index_triangles, 0);
    assert_eq!(c.mesh.n_triangles(), 11_036 - 3);
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn human_neutral_has_three_components() {
    let dir = shared_meshes();
    let raw = read(&dir, "human_neutral.obj");
    let c = clean_ok("human_neutral.obj", &raw, false);
    let comps = split_components(&c.mesh);
    let mut sizes: Vec<usize> = comps.iter().map(|p| p.mesh.n_vertices()).collect();
    sizes.sort_unstable();
    assert_eq!(sizes, vec![546, 546, 9383]);
    assert_eq!(
        comps.iter().map(|p| p.mesh.n_triangles()).sum::<usize>(),
        c.mesh.n_triangles()
    );
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn clean_meshes_are_unchanged() {
    let dir = shared_meshes();
    for name in ["face_holes.off", "camelhead.off"] {
        let raw = read(&dir, name);
        let c = clean_ok(name, &raw, false);
        let r = &c.report;
        let changes = [
            r.unreferenced_vertices,
            r.repeated_index_triangles,
            r.zero_area_triangles,
            r.duplicate_triangles,
            r.reoriented_triangles,
            r.pinched_vertices_split,
            r.nonmanifold_edges_cut,
        ];
        assert_eq!(changes, [0; 7], "{name}: {r:?}");
        assert_eq!(c.mesh.positions, raw.positions, "{name}");
        let input: Vec<[u32; 3]> = (0..raw.n_faces())
            .map(|f| raw.face(f).try_into().unwrap())
            .collect();
        assert_eq!(c.mesh.triangles, input, "{name}");
    }
}

#[test]
#[cfg_attr(no_shared_meshes, ignore = "needs ../shared/meshes")]
fn every_shared_mesh_cleans_with_cut_nonmanifold() {
    let dir = shared_meshes();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".md"))
        .collect();
    names.sort();
    for name in &names {
        let raw = read(&dir, name);
        let c = clean_ok(name, &raw, true);
        let start = Instant::now();
        let comps = split_components(&c.mesh);
        eprintln!(
            "{name}: {} components in {:?}",
            comps.len(),
            start.elapsed()
        );
    }
}

/// Timing on a synthetic million-triangle grid with some flipped triangles and a few pinched
/// vertices (run with `cargo test -p alof --release --test clean_shared_meshes -- --ignored
/// --nocapture`).
#[test]
#[ignore = "timing only"]
fn clean_one_million_triangles_timing() {
    let n = 708; // 2 n² ≈ 1M triangles
    let v = |i: usize, j: usize| (i + (n + 1) * j) as u32;
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push([i as f64, j as f64, ((i * j) % 7) as f64 * 0.1]);
        }
    }
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let mut a = [v(i, j), v(i + 1, j), v(i + 1, j + 1)];
            if (i * 31 + j * 17) % 13 == 0 {
                a.swap(1, 2);
            }
            // Leave out a few diagonal cells' second triangles to pinch vertices.
            tris.push(a);
            if !(i == j && i % 100 == 50) {
                tris.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
    }
    // Shuffle deterministically (a real file is not in grid order).
    let mut rng = SplitMix64::new(0x2545_f491_4f6c_dd1d);
    for k in (1..tris.len()).rev() {
        tris.swap(k, (rng.next_u64() % (k as u64 + 1)) as usize);
    }
    let raw = RawMesh::from_triangles(positions, &tris);
    for _ in 0..3 {
        let c = clean_timed("grid 1M", &raw, false).unwrap();
        let start = Instant::now();
        let comps = split_components(&c.mesh);
        eprintln!("{} components in {:?}", comps.len(), start.elapsed());
    }
}
