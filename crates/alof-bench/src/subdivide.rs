//! 1-to-4 subdivision of triangle meshes, to make large real meshes for `alof-bench bench`
//! (`PATH@mid:K`, `PATH@loop:K`) out of the small shared ones.
//!
//! Both schemes split every triangle `(a, b, c)` into four,
//!
//! ```text
//! (a, m_ab, m_ca), (m_ab, b, m_bc), (m_ca, m_bc, c), (m_ab, m_bc, m_ca)
//! ```
//!
//! with one new ("odd") vertex `m_xy` per undirected edge, shared by every triangle on that
//! edge, so the result is watertight wherever the input was and every triangle keeps its
//! orientation. Old ("even") vertices keep their numbers `0..V`; the odd vertex of edge `e`
//! (edges in increasing `(min, max)` order) is `V + e`; the children of triangle `t` are
//! `4t..4t + 4` in the order above. One step maps `(V, E, F)` to `(V + E, 2E + 3F, 4F)`.
//!
//! * [`midpoint`] puts `m_ab = (a + b) / 2` and leaves even vertices where they are: the
//!   surface does not change, only its sampling (planar facets stay planar facets).
//! * [`loop_subdivide`] is Loop's scheme (C. Loop, *Smooth Subdivision Surfaces Based on
//!   Triangles*, 1987), with Warren's simplified weight β (J. Warren, *Subdivision Methods for
//!   Geometric Design*, 1995) instead of Loop's original
//!   `β = (5/8 − (3/8 + cos(2π/n)/4)²)/n` (the two agree at valence 3 and 6):
//!   - interior edge `ab` with opposite vertices `c`, `d`: `m = 3/8 (a + b) + 1/8 (c + d)`;
//!   - boundary edge (one triangle): `m = (a + b) / 2`;
//!   - interior even vertex `v` of valence `n` with neighbours `v_i`:
//!     `v' = (1 − nβ) v + β Σ v_i`, `β = 3/(8n)` for `n > 3`, `β = 3/16` for `n = 3`;
//!   - boundary even vertex with exactly two boundary neighbours `a`, `b`:
//!     `v' = 3/4 v + 1/8 (a + b)` (the boundary becomes the cubic B-spline of the boundary
//!     polygon, which cuts its corners: the corner of a square moves inwards).
//!
//!   Every mask's weights sum to 1, so affine images are preserved: a planar mesh stays in its
//!   plane, and on a regular valence-6 lattice the interior vertices stay on the refined
//!   lattice (even vertices in place, odd ones at the edge midpoints).
//!
//!   **Irregular cases** (never a panic): an edge with 3 or more triangles (non-manifold) gets
//!   its midpoint; a vertex on such an edge, a vertex on the boundary with other than two
//!   boundary neighbours (a pinched vertex, or one on a non-manifold edge), an interior vertex
//!   of valence below 3 (only possible for degenerate inputs such as two triangles glued back
//!   to back) and a vertex of no triangle stay where they are. A triangle with a repeated
//!   index, `(a, a, b)`, is split like any other (its degenerate "edge" `aa` gets `a`'s
//!   position) and `a` stays where it is. (The benchmark subdivides cleaned meshes, which
//!   have none of these; the fallbacks only keep other input from panicking.)
//!
//! Cost: one sort of the `3F` triangle sides per step (`O(F log F)`), flat arrays only.

/// The undirected edges of a triangle list and, for each triangle side, its edge.
struct Edges {
    /// End vertices `(a, b)`, `a <= b`, in increasing `(a, b)` order.
    ends: Vec<[u32; 2]>,
    /// Triangles on each edge: 1 boundary, 2 interior, 3 or more non-manifold.
    faces: Vec<u32>,
    /// The vertices opposite each edge in its first two triangles (`u32::MAX` for the second
    /// of a boundary edge).
    opposite: Vec<[u32; 2]>,
    /// The edge of side `j` (corner `j` to corner `j + 1 mod 3`) of triangle `t`, at `3t + j`.
    side: Vec<u32>,
}

impl Edges {
    fn new(triangles: &[[u32; 3]]) -> Edges {
        let mut sides: Vec<(u64, usize)> = Vec::with_capacity(3 * triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            for j in 0..3 {
                let (a, b) = (tri[j], tri[(j + 1) % 3]);
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                sides.push((key, 3 * t + j));
            }
        }
        sides.sort_unstable();
        let mut edges = Edges {
            ends: Vec::new(),
            faces: Vec::new(),
            opposite: Vec::new(),
            side: vec![0; sides.len()],
        };
        let mut last = None;
        for &(key, s) in &sides {
            let tri = triangles[s / 3];
            let across = tri[(s % 3 + 2) % 3];
            if last != Some(key) {
                last = Some(key);
                edges.ends.push([(key >> 32) as u32, key as u32]);
                edges.faces.push(0);
                edges.opposite.push([across, u32::MAX]);
            }
            let e = edges.ends.len() - 1;
            if edges.faces[e] == 1 {
                edges.opposite[e][1] = across;
            }
            edges.faces[e] = edges.faces[e].saturating_add(1);
            edges.side[s] = e as u32;
        }
        edges
    }
}

/// The four children of every triangle, the odd vertex of edge `e` being `n_even + e`.
fn split_triangles(triangles: &[[u32; 3]], edges: &Edges, n_even: usize) -> Vec<[u32; 3]> {
    let total = n_even + edges.ends.len();
    assert!(
        u32::try_from(total).is_ok_and(|t| t < u32::MAX),
        "a subdivided mesh of {total} vertices does not fit u32 indices"
    );
    let odd = |s: usize| (n_even + edges.side[s] as usize) as u32;
    let mut out = Vec::with_capacity(4 * triangles.len());
    for (t, &[a, b, c]) in triangles.iter().enumerate() {
        let (ab, bc, ca) = (odd(3 * t), odd(3 * t + 1), odd(3 * t + 2));
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    out
}

fn mid(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [
        0.5 * (p[0] + q[0]),
        0.5 * (p[1] + q[1]),
        0.5 * (p[2] + q[2]),
    ]
}

/// One midpoint step: every triangle split in four, the new vertex of each edge `ab` at
/// `(a + b) / 2`, old vertices unchanged (see the module documentation for the numbering).
///
/// # Panics
/// If an index is `>= positions.len()`, or the result has `u32::MAX` vertices or more.
pub fn midpoint(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let edges = Edges::new(triangles);
    let out_triangles = split_triangles(triangles, &edges, positions.len());
    let mut out = Vec::with_capacity(positions.len() + edges.ends.len());
    out.extend_from_slice(positions);
    out.extend(
        edges
            .ends
            .iter()
            .map(|&[a, b]| mid(positions[a as usize], positions[b as usize])),
    );
    (out, out_triangles)
}

/// Warren's weight of Loop's even mask at interior valence `n >= 3`: `3/16` for `n = 3`,
/// `3/(8n)` above.
fn warren_beta(n: u32) -> f64 {
    if n == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * f64::from(n))
    }
}

/// One step of Loop subdivision with Warren's β (the masks, the boundary rules and the
/// fallbacks for non-manifold and irregular vertices are in the module documentation);
/// the numbering is [`midpoint`]'s.
///
/// # Panics
/// If an index is `>= positions.len()`, or the result has `u32::MAX` vertices or more.
pub fn loop_subdivide(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let edges = Edges::new(triangles);
    let out_triangles = split_triangles(triangles, &edges, positions.len());
    let n_v = positions.len();

    // Per even vertex: valence and sum of neighbours; boundary neighbours and their sum;
    // whether it is irregular (on a non-manifold or degenerate edge).
    let mut valence = vec![0u32; n_v];
    let mut sum = vec![[0.0f64; 3]; n_v];
    let mut n_boundary = vec![0u32; n_v];
    let mut boundary_sum = vec![[0.0f64; 3]; n_v];
    let mut irregular = vec![false; n_v];
    let add = |acc: &mut [f64; 3], p: [f64; 3]| {
        acc[0] += p[0];
        acc[1] += p[1];
        acc[2] += p[2];
    };
    for (&[a, b], &faces) in edges.ends.iter().zip(&edges.faces) {
        let (a, b) = (a as usize, b as usize);
        if a == b || faces > 2 {
            irregular[a] = true;
            irregular[b] = true;
            continue;
        }
        valence[a] += 1;
        valence[b] += 1;
        add(&mut sum[a], positions[b]);
        add(&mut sum[b], positions[a]);
        if faces == 1 {
            n_boundary[a] += 1;
            n_boundary[b] += 1;
            add(&mut boundary_sum[a], positions[b]);
            add(&mut boundary_sum[b], positions[a]);
        }
    }

    let mut out = Vec::with_capacity(n_v + edges.ends.len());
    for (v, &p) in positions.iter().enumerate() {
        let n = valence[v];
        let moved = if irregular[v] {
            p
        } else if n_boundary[v] == 2 {
            let s = boundary_sum[v];
            std::array::from_fn(|k| 0.75 * p[k] + 0.125 * s[k])
        } else if n_boundary[v] == 0 && n >= 3 {
            let beta = warren_beta(n);
            let keep = 1.0 - f64::from(n) * beta;
            let s = sum[v];
            std::array::from_fn(|k| keep * p[k] + beta * s[k])
        } else {
            p
        };
        out.push(moved);
    }
    for (e, &[a, b]) in edges.ends.iter().enumerate() {
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        let m = if edges.faces[e] == 2 && a != b {
            let [c, d] = edges.opposite[e];
            let (pc, pd) = (positions[c as usize], positions[d as usize]);
            std::array::from_fn(|k| 0.375 * (pa[k] + pb[k]) + 0.125 * (pc[k] + pd[k]))
        } else {
            mid(pa, pb)
        };
        out.push(m);
    }
    (out, out_triangles)
}

/// A subdivision scheme of a benchmark spec (`@mid:K`, `@loop:K`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// [`midpoint`].
    Midpoint,
    /// [`loop_subdivide`].
    Loop,
}

impl Scheme {
    /// The name in a table: `midpoint`, `Loop`.
    pub fn label(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Loop => "Loop",
        }
    }

    /// The keyword of a SPEC: `mid` in `PATH@mid:K`, `loop` in `PATH@loop:K`.
    pub fn keyword(self) -> &'static str {
        match self {
            Scheme::Midpoint => "mid",
            Scheme::Loop => "loop",
        }
    }

    /// `steps` steps of the scheme.
    pub fn apply(
        self,
        mut positions: Vec<[f64; 3]>,
        mut triangles: Vec<[u32; 3]>,
        steps: usize,
    ) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        for _ in 0..steps {
            (positions, triangles) = match self {
                Scheme::Midpoint => midpoint(&positions, &triangles),
                Scheme::Loop => loop_subdivide(&positions, &triangles),
            };
        }
        (positions, triangles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);
    type Step = fn(&[[f64; 3]], &[[u32; 3]]) -> Mesh;
    const SCHEMES: [(&str, Step); 2] = [("midpoint", midpoint), ("loop", loop_subdivide)];

    /// `n × n` unit squares of the plane z = 0, each cut by its diagonal (i, j)–(i+1, j+1):
    /// interior vertices have valence 6 and a centrally symmetric 1-ring.
    fn grid(n: u32) -> Mesh {
        let positions = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| [f64::from(i), f64::from(j), 0.0]))
            .collect();
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (positions, triangles)
    }

    fn tetrahedron() -> Mesh {
        let p = vec![
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ];
        (p, vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
    }

    fn octahedron() -> Mesh {
        let m = alof::shapes::octahedron();
        (m.positions, m.triangles)
    }

    /// Undirected edges with their triangle counts.
    fn edge_faces(triangles: &[[u32; 3]]) -> std::collections::HashMap<(u32, u32), usize> {
        let mut m = std::collections::HashMap::new();
        for t in triangles {
            for j in 0..3 {
                let (a, b) = (t[j], t[(j + 1) % 3]);
                *m.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        m
    }

    fn boundary_vertices(triangles: &[[u32; 3]]) -> Vec<u32> {
        let mut v: Vec<u32> = edge_faces(triangles)
            .into_iter()
            .filter(|&(_, n)| n == 1)
            .flat_map(|((a, b), _)| [a, b])
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Twice the signed area of a triangle's projection on z = 0.
    fn area2(p: &[[f64; 3]], t: [u32; 3]) -> f64 {
        alof::geom::twice_signed_area_uv(&t.map(|i| [p[i as usize][0], p[i as usize][1]]))
    }

    #[test]
    fn one_step_gives_v_plus_e_vertices_2e_plus_3f_edges_and_4f_triangles() {
        for (name, step) in SCHEMES {
            for (p, t) in [grid(5), tetrahedron(), octahedron()] {
                let (v, e, f) = (p.len(), edge_faces(&t).len(), t.len());
                let (p2, t2) = step(&p, &t);
                assert_eq!(p2.len(), v + e, "{name}");
                assert_eq!(t2.len(), 4 * f, "{name}");
                assert_eq!(edge_faces(&t2).len(), 2 * e + 3 * f, "{name}");
                // Watertight where the input was: every interior edge keeps two triangles.
                let before = edge_faces(&t).values().filter(|&&n| n == 1).count();
                let after = edge_faces(&t2).values().filter(|&&n| n == 1).count();
                assert_eq!(after, 2 * before, "{name}");
                assert!(edge_faces(&t2).values().all(|&n| n <= 2), "{name}");
            }
        }
    }

    #[test]
    fn closed_meshes_stay_closed_and_keep_their_orientation() {
        for (name, step) in SCHEMES {
            for (p, t) in [tetrahedron(), octahedron()] {
                let (mut p, mut t) = (p, t);
                for _ in 0..3 {
                    (p, t) = step(&p, &t);
                }
                assert!(edge_faces(&t).values().all(|&n| n == 2), "{name}");
                // Consistent orientation: every directed edge appears exactly once.
                let mut directed = std::collections::HashSet::new();
                for tri in &t {
                    for j in 0..3 {
                        assert!(directed.insert((tri[j], tri[(j + 1) % 3])), "{name}");
                    }
                }
                // Outward normals: the signed volume stays positive.
                let vol: f64 = t
                    .iter()
                    .map(|&[a, b, c]| {
                        let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
                        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                            + a[2] * (b[0] * c[1] - b[1] * c[0])
                    })
                    .sum();
                assert!(vol > 0.0, "{name}: {vol}");
            }
        }
    }

    #[test]
    fn midpoint_positions_are_exact() {
        let (p, t) = octahedron();
        let (p2, t2) = midpoint(&p, &t);
        assert_eq!(&p2[..p.len()], &p[..]);
        let mut edges: Vec<(u32, u32)> = edge_faces(&t).into_keys().collect();
        edges.sort_unstable();
        for (e, &(a, b)) in edges.iter().enumerate() {
            let (pa, pb) = (p[a as usize], p[b as usize]);
            let want: [f64; 3] = std::array::from_fn(|k| 0.5 * (pa[k] + pb[k]));
            assert_eq!(p2[p.len() + e], want);
        }
        // The children of triangle 0 = (0, 2, 4).
        let m = |a: u32, b: u32| {
            let key = (a.min(b), a.max(b));
            (p.len() + edges.iter().position(|&e| e == key).unwrap()) as u32
        };
        let (ab, bc, ca) = (m(0, 2), m(2, 4), m(4, 0));
        assert_eq!(
            &t2[..4],
            &[[0, ab, ca], [ab, 2, bc], [ca, bc, 4], [ab, bc, ca]]
        );
    }

    #[test]
    fn planar_meshes_stay_planar() {
        // An irregular flat mesh with holes, tilted into the plane z = 0.3x − 0.7y + 2.
        let m = alof::shapes::flat_irregular(40, 20, 2, 3);
        let plane = |x: f64, y: f64| 0.3 * x - 0.7 * y + 2.0;
        let p: Vec<[f64; 3]> = m
            .positions
            .iter()
            .map(|q| [q[0], q[1], plane(q[0], q[1])])
            .collect();
        for (name, step) in SCHEMES {
            let (mut p, mut t) = (p.clone(), m.triangles.clone());
            for _ in 0..2 {
                (p, t) = step(&p, &t);
            }
            for q in &p {
                assert!((q[2] - plane(q[0], q[1])).abs() < 1e-12, "{name}: {q:?}");
            }
            // Not folded: every triangle keeps its orientation in the plane.
            assert!(t.iter().all(|&tri| area2(&p, tri) > 0.0), "{name}");
        }
    }

    #[test]
    fn loop_on_a_regular_grid_reproduces_an_affine_function_on_interior_vertices() {
        // z = f(x, y) affine over the regular lattice: Loop's interior masks are symmetric
        // and sum to 1, so an interior vertex stays on the lattice refined by midpoints.
        let f = |x: f64, y: f64| 0.25 * x - 1.5 * y + 0.75;
        let (p, t) = grid(6);
        let p: Vec<[f64; 3]> = p.iter().map(|q| [q[0], q[1], f(q[0], q[1])]).collect();
        let (pl, tl) = loop_subdivide(&p, &t);
        let (pm, tm) = midpoint(&p, &t);
        assert_eq!(tl, tm);
        let boundary = boundary_vertices(&tl);
        let mut interior = 0;
        for (v, (ql, qm)) in pl.iter().zip(&pm).enumerate() {
            if boundary.binary_search(&(v as u32)).is_ok() {
                continue;
            }
            interior += 1;
            for k in 0..3 {
                assert!(
                    (ql[k] - qm[k]).abs() < 1e-13,
                    "vertex {v}: {ql:?} vs {qm:?}"
                );
            }
            assert!((ql[2] - f(ql[0], ql[1])).abs() < 1e-13);
        }
        assert_eq!(interior, 11 * 11);
    }

    #[test]
    fn the_boundary_of_a_flat_square_stays_on_the_square() {
        let n = 4.0;
        let on_side = |q: &[f64; 3]| {
            q[2] == 0.0
                && (0.0..=n).contains(&q[0])
                && (0.0..=n).contains(&q[1])
                && (q[0] == 0.0 || q[0] == n || q[1] == 0.0 || q[1] == n)
        };
        let corner = |q: &[f64; 3]| (q[0] == 0.0 || q[0] == n) && (q[1] == 0.0 || q[1] == n);
        let (p, t) = grid(4);

        // Midpoint: every boundary vertex on a side, corners included, for any number of steps.
        let (p3, t3) = Scheme::Midpoint.apply(p.clone(), t.clone(), 3);
        let b = boundary_vertices(&t3);
        assert_eq!(b.len(), 4 * 4 * 8);
        assert!(b.iter().all(|&v| on_side(&p3[v as usize])));

        // Loop, one step: the boundary vertices stay on the sides except the 4 corners, which
        // the boundary rule 1/8, 3/4, 1/8 moves inwards by (e1 + e2)/8 (the cubic B-spline of
        // the boundary polygon cuts the corners).
        let (p1, t1) = loop_subdivide(&p, &t);
        for &v in &boundary_vertices(&t1) {
            let q = p1[v as usize];
            if (v as usize) < p.len() && corner(&p[v as usize]) {
                let c = p[v as usize];
                let inward = [
                    if c[0] == 0.0 { 0.125 } else { -0.125 },
                    if c[1] == 0.0 { 0.125 } else { -0.125 },
                    0.0,
                ];
                assert_eq!(q, [c[0] + inward[0], c[1] + inward[1], 0.0]);
            } else {
                assert!(on_side(&q), "vertex {v}: {q:?}");
            }
        }
        // Loop, three steps: the boundary stays one loop of 4·4·8 edges inside the closed
        // square, in the plane.
        let (p3, t3) = Scheme::Loop.apply(p, t, 3);
        let boundary_edges = edge_faces(&t3).values().filter(|&&c| c == 1).count();
        assert_eq!(boundary_edges, 4 * 4 * 8);
        for &v in &boundary_vertices(&t3) {
            let q = p3[v as usize];
            assert!(q[2] == 0.0 && (0.0..=n).contains(&q[0]) && (0.0..=n).contains(&q[1]));
        }
    }

    #[test]
    fn loop_masks_on_a_closed_mesh() {
        // Octahedron: valence 4, β = 3/32, 1 − 4β = 5/8: an even vertex v goes to 5/8 v (its
        // four neighbours sum to 0); the odd vertex of edge (0, 2), opposite 4 and 5, goes to
        // 3/8 (e0 + e2) + 1/8 (e4 + e5) = 3/8 (e0 + e2).
        let (p, t) = octahedron();
        let (p2, _) = loop_subdivide(&p, &t);
        for v in 0..6 {
            assert_eq!(p2[v], p[v].map(|x| 0.625 * x));
        }
        let mut edges: Vec<(u32, u32)> = edge_faces(&t).into_keys().collect();
        edges.sort_unstable();
        let e = edges.iter().position(|&e| e == (0, 2)).unwrap();
        assert_eq!(p2[6 + e], [0.375, 0.375, 0.0]);
        // Tetrahedron: valence 3, β = 3/16, 1 − 3β = 7/16; the neighbours of vertex 0 sum to
        // −v0, so v0 goes to (7/16 − 3/16) v0 = v0 / 4.
        let (p, t) = tetrahedron();
        let (p2, _) = loop_subdivide(&p, &t);
        assert_eq!(p2[0], p[0].map(|x| 0.25 * x));
    }

    #[test]
    fn non_manifold_pinched_and_degenerate_inputs_do_not_panic() {
        // Three triangles on the edge (0, 1); a bow-tie at vertex 5 (4 boundary neighbours);
        // a triangle with a repeated index (10, 10, 11); vertex 12 in no triangle.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
            [5.0, 0.0, 0.0],
            [6.0, 1.0, 0.0],
            [6.0, -1.0, 0.0],
            [4.0, 1.0, 0.5],
            [4.0, -1.0, 0.5],
            [8.0, 0.0, 0.0],
            [9.0, 0.0, 0.0],
            [2.0, 2.0, 2.0],
        ];
        let t = vec![
            [0, 1, 2],
            [1, 0, 3],
            [0, 1, 4],
            [5, 6, 7],
            [5, 8, 9],
            [10, 10, 11],
        ];
        for (name, step) in SCHEMES {
            let (p2, t2) = step(&p, &t);
            assert_eq!(t2.len(), 4 * t.len(), "{name}");
            assert!(p2.iter().flatten().all(|x| x.is_finite()), "{name}");
        }
        let (p2, _) = loop_subdivide(&p, &t);
        // On the non-manifold edge, pinched, on a degenerate edge, in no triangle: in place.
        for v in [0, 1, 5, 10, 11, 12] {
            assert_eq!(p2[v], p[v], "vertex {v}");
        }
        // A regular boundary vertex of the bow-tie moves by the boundary rule.
        // 3/4 (6, 1, 0) + 1/8 ((5, 0, 0) + (6, −1, 0)).
        assert_eq!(p2[6], [5.875, 0.625, 0.0]);
        // The non-manifold edge (0, 1) is the first edge: its odd vertex is its midpoint.
        assert_eq!(p2[p.len()], [0.5, 0.0, 0.0]);
    }
}
