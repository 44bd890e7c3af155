//! Valid by default (issue 14): synthetic cases of each way a map used to come out unusable,
//! each asserting the property (no flip, no zero-area triangle, no overlap), not a figure.

use alof::io::RawMesh;
use alof::mesh::TriMesh;
use alof::shapes::{SplitMix64, spherical_cap};
use alof::{Options, parameterize};

fn raw(mesh: &TriMesh) -> RawMesh {
    RawMesh::from_triangles(mesh.positions.clone(), &mesh.triangles)
}

/// `mesh` without the triangles whose centroid lies within `radius` of one of `count` random
/// surface points: small holes, some close to each other.
fn punch_holes(mesh: &TriMesh, count: usize, radius: f64, seed: u64) -> TriMesh {
    let mut rng = SplitMix64::new(seed);
    let centres: Vec<[f64; 3]> = (0..count)
        .map(|_| mesh.positions[(rng.next_u64() % mesh.positions.len() as u64) as usize])
        .collect();
    let triangles = mesh
        .triangles
        .iter()
        .filter(|t| {
            let c = t.iter().fold([0.0; 3], |a, &v| {
                let p = mesh.positions[v as usize];
                [a[0] + p[0] / 3.0, a[1] + p[1] / 3.0, a[2] + p[2] / 3.0]
            });
            centres.iter().all(|q| {
                let d = [c[0] - q[0], c[1] - q[1], c[2] - q[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() > radius
            })
        })
        .copied()
        .collect();
    TriMesh {
        positions: mesh.positions.clone(),
        triangles,
    }
}

fn overlap_count(r: &alof::Parameterization) -> usize {
    r.overlaps.overlapping_pairs + r.overlaps.boundary_intersections
}

/// Most of a sphere with many small holes close to each other: refined without the scaffold
/// the holes' boundaries cross the surface; by default the map has no overlap at all.
#[test]
fn a_sphere_with_many_close_holes_comes_out_overlap_free() {
    let cap = spherical_cap(1.0, 2.7, 40);
    let mut found = false;
    for seed in 1..6 {
        let mesh = punch_holes(&cap, 40, 0.09, seed);
        let r = parameterize(&raw(&mesh), &Options::default()).unwrap();
        let mut free = Options::default();
        free.refine.prevent_overlaps = false;
        let f = parameterize(&raw(&mesh), &free).unwrap();
        let scaffolds: usize = r
            .charts
            .iter()
            .filter_map(|c| c.refine.as_ref())
            .map(|x| x.scaffolds)
            .sum();
        eprintln!(
            "seed {seed}: {} charts, {} loops; default: L2 {:.4}, overlaps {}, scaffolds {scaffolds}; \
             without the scaffold: L2 {:.4}, overlaps {}",
            r.charts.len(),
            r.charts.iter().map(|c| c.boundary_loops).sum::<usize>(),
            r.distortion.l2,
            overlap_count(&r),
            f.distortion.l2,
            overlap_count(&f)
        );
        assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
        assert_eq!(overlap_count(&r), 0, "seed {seed}");
        for c in &r.charts {
            assert_eq!(
                c.overlaps.overlapping_pairs + c.overlaps.boundary_intersections,
                0
            );
        }
        found |= overlap_count(&f) > 0 && scaffolds > 0;
    }
    assert!(
        found,
        "no seed made the unguarded refinement overlap: the case does not test the scaffold"
    );
}

/// Two disks sharing one vertex (a pinched boundary vertex, split by cleaning) and a third
/// touching the second at another: every chart valid and overlap-free.
#[test]
fn pinched_boundary_vertices_give_valid_overlap_free_charts() {
    let disk = spherical_cap(1.0, 1.2, 12);
    let n = disk.positions.len() as u32;
    // The rim vertex farthest along +x of each copy is made one vertex with the next copy's
    // farthest along −x.
    let far = |sign: f64| {
        (0..n)
            .max_by(|&a, &b| {
                (sign * disk.positions[a as usize][0])
                    .total_cmp(&(sign * disk.positions[b as usize][0]))
            })
            .unwrap()
    };
    let (right, left) = (far(1.0), far(-1.0));
    let width = disk.positions[right as usize][0] - disk.positions[left as usize][0];
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for copy in 0..3u32 {
        let base = positions.len() as u32;
        for p in &disk.positions {
            positions.push([p[0] + copy as f64 * width, p[1], p[2]]);
        }
        for t in &disk.triangles {
            triangles.push(t.map(|v| {
                if copy > 0 && v == left {
                    // Shared with the previous copy's right vertex.
                    base - n + right
                } else {
                    base + v
                }
            }));
        }
    }
    let mesh = TriMesh {
        positions,
        triangles,
    };
    let r = parameterize(&raw(&mesh), &Options::default()).unwrap();
    assert!(
        r.mesh.report.pinched_vertices_split >= 2,
        "{:?}",
        r.mesh.report
    );
    assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
    assert_eq!(overlap_count(&r), 0);
}

/// Auto keeps the refined map where it lowers the energy minimised (area-weighted symmetric
/// Dirichlet), whatever L² and L∞ do: on spherical caps the refined map lowers that energy
/// while L² rises a little and L∞ rises on the flattest (measured: 1.115 → 1.124 at 1.4 rad),
/// and the refined map is the output.
#[test]
fn auto_keeps_the_lower_energy_map_whatever_linf_does() {
    for (angle, rings) in [(1.4, 16), (2.0, 20), (2.4, 24)] {
        let mesh = spherical_cap(1.0, angle, rings);
        let r = parameterize(&raw(&mesh), &Options::default()).unwrap();
        let c = &r.charts[0];
        let refine = c.refine.as_ref().unwrap();
        eprintln!(
            "cap {angle}: {:?}, L2 {:.4} -> {:.4}, Linf {:.3} -> {:.3}, energy {:?} -> {:?}",
            refine.path,
            refine.before.l2,
            c.distortion.l2,
            refine.before.linf,
            c.distortion.linf,
            refine.energy_history.first(),
            refine.energy_history.last()
        );
        let (first, last) = (
            refine.energy_history.first().copied(),
            refine.energy_history.last().copied(),
        );
        if let (Some(a), Some(b)) = (first, last) {
            assert!(b <= a, "the kept map's energy {b} is above the start's {a}");
        }
        assert_ne!(refine.path, alof::refine::RefinePath::PaperKept);
        assert_eq!((c.distortion.flipped, c.distortion.zero_area), (0, 0));
    }
}

/// Four triangles of a coarse scan (`bun_zipper_res4.ply`'s component 10 after its
/// non-manifold edges are cut): a tetrahedron with one corner given twice (two coincident
/// vertices), so topologically a disk whose boundary is a zero-area slit — no boundary to
/// flatten from, and the seam that opens a closed part left it without a valid map (it was a
/// `ClosedComponent` error). Beside an ordinary open part, every triangle gets a valid,
/// overlap-free map.
#[test]
fn a_component_whose_boundary_is_a_slit_gets_valid_charts() {
    let mut positions = vec![
        [-0.0682606, 0.170398, -0.0436995],
        [-0.0682606, 0.170398, -0.0436995],
        [-0.0656987, 0.171007, -0.056644],
        [-0.0664416, 0.159957, -0.0533713],
        [-0.0620037, 0.167422, -0.0527165],
    ];
    let mut triangles = vec![[3, 4, 0], [4, 2, 0], [3, 2, 4], [3, 1, 2]];
    let disk = spherical_cap(0.01, 1.0, 8);
    let base = positions.len() as u32;
    positions.extend(disk.positions.iter().map(|p| [p[0] + 0.1, p[1], p[2]]));
    triangles.extend(disk.triangles.iter().map(|t| t.map(|v| v + base)));
    let mesh = TriMesh {
        positions,
        triangles,
    };
    let r = parameterize(&raw(&mesh), &Options::default()).unwrap();
    assert_eq!(r.skipped_closed.len(), 0);
    assert_eq!((r.distortion.flipped, r.distortion.zero_area), (0, 0));
    assert_eq!(overlap_count(&r), 0);
    let covered: usize = r.charts.iter().map(|c| c.n_triangles).sum();
    assert_eq!(covered, mesh.n_triangles());
}
