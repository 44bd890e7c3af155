//! Cleaning raw input into an oriented, manifold triangle mesh with maps back to the input.
//!
//! [`clean`] runs these steps, in this order (the first failing step decides the error):
//!
//! 0. **Contract check.** Face offsets must be consistent, every face must have at least 3
//!    indices, every index must be `< positions.len()` ([`Error::MalformedInput`]; the readers
//!    guarantee all this, only hand-built [`RawMesh`]es can break it).
//! 1. **Finite positions.** Every position *referenced by some face* must be finite, else
//!    [`Error::NonFinitePosition`] names the smallest such input vertex. An unreferenced
//!    non-finite vertex is simply dropped in step 7.
//! 2. **Fan triangulation.** Face `f` with vertices `v0..vk-1` gives the triangles
//!    `(v0, vi, vi+1)`, `i = 1..k-2`, each remembering `f` ([`CleanMesh::face_origin`]).
//!    Counts [`CleanReport::input_triangles`].
//! 3. **Drops**, each triangle counted once, in this priority:
//!    * a repeated vertex index ([`CleanReport::repeated_index_triangles`]);
//!    * zero area: `area <= zero_area_tolerance · d²`, `d` the bounding-box diagonal of the
//!      referenced vertices ([`CleanReport::zero_area_triangles`]); the area is computed in
//!      coordinates normalized by the bounding box (no overflow or underflow) from the two
//!      shortest edges (the corner opposite the longest edge), so sliver triangles far from
//!      the origin are measured accurately;
//!    * an exact duplicate of an earlier kept triangle: same vertex set, in any order or
//!      orientation; the first one is kept ([`CleanReport::duplicate_triangles`]).
//!
//!    No triangle left: [`Error::EmptyMesh`], saying why.
//! 4. **Edge manifoldness.** An undirected edge with 3 or more triangles is an error,
//!    [`Error::NonManifoldEdge`] with the input vertex indices of the first such edge in
//!    lexicographic `(min, max)` order, unless [`CleanOptions::cut_nonmanifold`]: then no
//!    triangle on such an edge is adjacent to another *through that edge*
//!    ([`CleanReport::nonmanifold_edges_cut`] counts these edges) and step 6 separates the
//!    sheets. Two sheets of a cut edge stay glued when they are joined around both end
//!    vertices by other edges (so they would share both end vertices whatever we do); such a
//!    pair is treated as an ordinary interior edge from then on (oriented consistently in step
//!    5, never more than 2 triangles).
//! 5. **Orientation.** Per connected component (triangles adjacent through interior edges),
//!    a breadth-first search from the component's smallest triangle flips triangles so that
//!    every interior edge is traversed in opposite directions by its two triangles; a
//!    contradiction is [`Error::NonOrientable`] (the input face of the triangle where it was
//!    found). The root keeps its input orientation, unless more than half of the component
//!    had to be flipped: then the whole component is flipped back, so that the majority keeps
//!    the input's orientation. [`CleanReport::reoriented_triangles`] counts the triangles whose
//!    orientation changed in the end. A flipped triangle `[a, b, c]` becomes `[a, c, b]`.
//! 6. **Pinched vertices.** The triangles around each vertex are grouped into fans (connected
//!    through interior edges incident to the vertex). A vertex with `k > 1` fans becomes `k`
//!    vertices with the same position and input origin; the fan holding the smallest triangle
//!    index comes first ([`CleanReport::pinched_vertices_split`] counts the vertices that had
//!    more than one fan). Vertices on a cut non-manifold edge are split the same way.
//! 7. **Compaction.** Input vertices no kept triangle uses are dropped
//!    ([`CleanReport::unreferenced_vertices`]). Output vertices are ordered by input vertex
//!    index, and the copies of a split vertex by fan (smallest triangle first), so the
//!    copies of a pinched vertex are consecutive. Output triangles keep the order of the input
//!    (face order, then fan order within a polygon).
//!
//! # Invariants of the result
//!
//! The [`TriMesh`] of a [`CleanMesh`] satisfies (and [`check_invariants`] checks):
//! * every position is finite, every index is `< n_vertices`, no triangle repeats an index;
//! * every vertex is used by some triangle;
//! * every undirected edge has 1 (boundary) or 2 (interior) triangles, and the two triangles
//!   of an interior edge traverse it in opposite directions (consistent orientation);
//! * the triangles around every vertex form a single fan: they are connected through the
//!   interior edges incident to that vertex (no pinched vertex);
//! * no two triangles have the same vertex set.
//!
//! # Cost
//!
//! Edges and duplicates are found with counting sorts bucketed by vertex (then tiny sorts per
//! bucket), fans with a union-find over triangle corners: `O(n log n)` at worst, flat arrays
//! only, no per-vertex allocation (time: docs/benchmarks.md, "Other timings").

use rayon::prelude::*;

use crate::Error;
use crate::dsu::Dsu;
use crate::geom::{cross3, dot3, norm3, sub3};
use crate::io::RawMesh;
use crate::mesh::TriMesh;

/// "No neighbour" / "unset" marker in the `u32` arrays.
const NONE: u32 = u32::MAX;

/// Largest triangle count: corner ids `3t + j` must fit in a `u32` below [`NONE`].
const MAX_TRIANGLES: usize = (u32::MAX as usize - 1) / 3;

/// Options for [`clean`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CleanOptions {
    /// Cut non-manifold edges (3+ faces) apart instead of failing. Default: false.
    pub cut_nonmanifold: bool,
    /// A triangle whose area is `<= zero_area_tolerance * d²` (d = bounding-box diagonal) is
    /// dropped as zero-area. Default: 1e-12 (the definition used in `../shared/meshes/MANIFEST.md`).
    pub zero_area_tolerance: f64,
}

impl Default for CleanOptions {
    fn default() -> Self {
        CleanOptions {
            cut_nonmanifold: false,
            zero_area_tolerance: 1e-12,
        }
    }
}

/// What cleaning changed, for warnings.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct CleanReport {
    /// Vertices in the input.
    pub input_vertices: usize,
    /// Faces (polygons) in the input.
    pub input_faces: usize,
    /// Triangles after fan-triangulating polygons.
    pub input_triangles: usize,
    /// Input vertices referenced by no kept triangle (dropped).
    pub unreferenced_vertices: usize,
    /// Triangles with a repeated vertex index (dropped).
    pub repeated_index_triangles: usize,
    /// Zero-area triangles (dropped).
    pub zero_area_triangles: usize,
    /// Exact duplicates of an earlier triangle, same vertex set (dropped).
    pub duplicate_triangles: usize,
    /// Triangles whose orientation was flipped to agree with their component.
    pub reoriented_triangles: usize,
    /// Pinched ("bow-tie") vertices split into one vertex per fan.
    pub pinched_vertices_split: usize,
    /// Non-manifold edges cut apart (only with `cut_nonmanifold`).
    pub nonmanifold_edges_cut: usize,
}

/// A cleaned mesh and the maps back to the input.
///
/// # Invariants
///
/// `mesh` (checked by `check_invariants` in `mesh/clean.rs`):
/// * every position is finite, every index is `< n_vertices`, no triangle repeats an index;
/// * every vertex is used by some triangle;
/// * every undirected edge has 1 (boundary) or 2 (interior) triangles, and the two triangles
///   of an interior edge traverse it in opposite directions (consistent orientation);
/// * the triangles around every vertex form a single fan: they are connected through the
///   interior edges incident to that vertex (no pinched vertex);
/// * no two triangles have the same vertex set.
///
/// Order: vertices by input vertex (the copies of a split vertex are consecutive, the fan with
/// the smallest triangle first); triangles in input order (faces, then fan order in a polygon).
#[derive(Clone, Debug, PartialEq)]
pub struct CleanMesh {
    /// Oriented, edge- and vertex-manifold triangles, no unreferenced vertex.
    pub mesh: TriMesh,
    /// For each vertex of `mesh`, the input vertex it came from (split vertices share one).
    /// Non-decreasing: output vertices are ordered by input vertex.
    pub vertex_origin: Vec<u32>,
    /// For each triangle of `mesh`, the input face (polygon) it came from. Non-decreasing.
    pub face_origin: Vec<u32>,
    /// What was changed.
    pub report: CleanReport,
}

/// Cleans raw input into a [`CleanMesh`], in this order:
///
/// 1. positions referenced by a face must be finite (unreferenced ones are just dropped);
/// 2. polygons are fan-triangulated from their first vertex (`face_origin` remembers the face);
/// 3. triangles with a repeated index, zero area (`<= zero_area_tolerance · d²`, `d` the
///    bounding-box diagonal of the referenced vertices) or the vertex set of an earlier
///    triangle are dropped (counted in that priority);
/// 4. an edge with 3+ triangles is an error, or with `cut_nonmanifold` a boundary for each of
///    its triangles (except two sheets still joined around both end vertices, which stay glued);
/// 5. each edge-connected component is oriented consistently by a breadth-first search from its
///    smallest triangle, keeping the orientation of the majority of its triangles; a flipped
///    `[a, b, c]` becomes `[a, c, b]`;
/// 6. a vertex whose triangles form `k > 1` fans becomes `k` vertices;
/// 7. unreferenced vertices are dropped and vertices renumbered by input index.
///
/// [`CleanReport`] counts what each step changed.
///
/// # Errors
/// [`Error::MalformedInput`], [`Error::NonFinitePosition`], [`Error::EmptyMesh`],
/// [`Error::NonManifoldEdge`] (unless `options.cut_nonmanifold`), [`Error::NonOrientable`];
/// [`Error::Invariant`] would be an internal bug.
pub fn clean(raw: &RawMesh, options: &CleanOptions) -> Result<CleanMesh, Error> {
    let n_v = raw.positions.len();
    let n_f = raw.n_faces();
    let n_fan = validate(raw)?;
    let mut report = CleanReport {
        input_vertices: n_v,
        input_faces: n_f,
        input_triangles: n_fan,
        ..CleanReport::default()
    };

    // 1. Finite referenced positions, and their bounding box.
    let mut referenced = vec![false; n_v];
    for &i in &raw.face_indices {
        referenced[i as usize] = true;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (v, p) in raw.positions.iter().enumerate() {
        if !referenced[v] {
            continue;
        }
        if !p.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinitePosition {
                vertex: v as u32,
                position: *p,
            });
        }
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    drop(referenced);

    // 2. Fan triangulation.
    let mut fan = Vec::with_capacity(n_fan);
    let mut fan_face = Vec::with_capacity(n_fan);
    for f in 0..n_f {
        let face = raw.face(f);
        for i in 1..face.len() - 1 {
            fan.push([face[0], face[i], face[i + 1]]);
            fan_face.push(f as u32);
        }
    }

    // 3. Drops: repeated index, zero area, duplicates.
    const KEEP: u8 = 0;
    const REPEATED: u8 = 1;
    const ZERO: u8 = 2;
    let area = AreaTest::new(lo, hi, options.zero_area_tolerance);
    let mut status: Vec<u8> = fan
        .par_iter()
        .map(|&[a, b, c]| {
            if a == b || b == c || c == a {
                REPEATED
            } else if area.is_zero(&raw.positions, [a, b, c]) {
                ZERO
            } else {
                KEEP
            }
        })
        .collect();
    report.repeated_index_triangles = status.iter().filter(|&&s| s == REPEATED).count();
    report.zero_area_triangles = status.iter().filter(|&&s| s == ZERO).count();
    report.duplicate_triangles = mark_duplicates(&fan, n_v, &mut status);
    let mut tris = Vec::with_capacity(n_fan);
    let mut face_origin = Vec::with_capacity(n_fan);
    for ((t, f), s) in fan.iter().zip(&fan_face).zip(&status) {
        if *s == KEEP {
            tris.push(*t);
            face_origin.push(*f);
        }
    }
    drop((fan, fan_face, status));
    if tris.is_empty() {
        let why = if n_f == 0 {
            "the input has no faces".to_string()
        } else {
            format!(
                "all {n_f} faces are degenerate: {} triangles with a repeated vertex index, {} \
                 with zero area",
                report.repeated_index_triangles, report.zero_area_triangles
            )
        };
        return Err(Error::EmptyMesh(why));
    }
    let n_t = tris.len();

    // 4. Edges, adjacency through manifold edges, and fans (union-find over corners 3t + j).
    let edges = Edges::new(&tris, n_v);
    let mut nbr = vec![NONE; 3 * n_t];
    let mut corners = Dsu::new(3 * n_t);
    let mut cut_groups: Vec<(u32, u32, &[u64])> = Vec::new();
    for (a, b, hs) in edges.groups() {
        match *hs {
            [_] => {}
            [h1, h2] => {
                let (h1, h2) = (he_id(h1), he_id(h2));
                nbr[h1 as usize] = h2;
                nbr[h2 as usize] = h1;
                join_corners(&tris, &mut corners, h1, h2);
            }
            _ => {
                if !options.cut_nonmanifold {
                    return Err(Error::NonManifoldEdge {
                        a,
                        b,
                        faces: hs.len(),
                    });
                }
                cut_groups.push((a, b, hs));
            }
        }
    }
    report.nonmanifold_edges_cut = cut_groups.len();

    // 4b. Sheets of a cut edge that share both end fans stay glued: make them adjacent.
    let mut scratch: Vec<(u32, u32, u32)> = Vec::new();
    for &(a, b, hs) in &cut_groups {
        scratch.clear();
        for &e in hs {
            let h = he_id(e);
            let (t, k) = ((h / 3) as usize, (h % 3) as usize);
            let (ka, kb) = if tris[t][k] == a {
                (k, (k + 1) % 3)
            } else {
                ((k + 1) % 3, k)
            };
            let ca = corners.find((3 * t + ka) as u32);
            let cb = corners.find((3 * t + kb) as u32);
            scratch.push((ca, cb, h));
        }
        scratch.sort_unstable();
        let mut i = 0;
        while i < scratch.len() {
            let mut j = i + 1;
            while j < scratch.len() && scratch[j].0 == scratch[i].0 && scratch[j].1 == scratch[i].1
            {
                j += 1;
            }
            match j - i {
                1 => {}
                2 => {
                    let (h1, h2) = (scratch[i].2, scratch[i + 1].2);
                    nbr[h1 as usize] = h2;
                    nbr[h2 as usize] = h1;
                }
                n => {
                    return Err(Error::Invariant(format!(
                        "{n} sheets of the cut edge ({a}, {b}) share both end fans"
                    )));
                }
            }
            i = j;
        }
    }
    drop(cut_groups);
    drop(edges);

    // 5. Orientation.
    let flip = orient(&tris, &nbr, &face_origin)?;
    report.reoriented_triangles = flip.iter().filter(|&&f| f).count();
    drop(nbr);

    // 6–7. One output vertex per (input vertex, fan); ranks in order of the smallest triangle.
    let mut fan_count = vec![0u32; n_v];
    let mut class_rank = vec![NONE; 3 * n_t];
    let mut corner_rank = vec![0u32; 3 * n_t];
    for c in 0..3 * n_t {
        let r = corners.find(c as u32) as usize;
        if class_rank[r] == NONE {
            let v = tris[c / 3][c % 3] as usize;
            class_rank[r] = fan_count[v];
            fan_count[v] += 1;
        }
        corner_rank[c] = class_rank[r];
    }
    drop((class_rank, corners));
    let mut base = vec![0u32; n_v];
    let mut vertex_origin = Vec::new();
    let mut positions = Vec::new();
    for (v, &k) in fan_count.iter().enumerate() {
        base[v] = vertex_origin.len() as u32;
        match k {
            0 => report.unreferenced_vertices += 1,
            1 => {}
            _ => report.pinched_vertices_split += 1,
        }
        for _ in 0..k {
            vertex_origin.push(v as u32);
            positions.push(raw.positions[v]);
        }
    }
    let triangles: Vec<[u32; 3]> = tris
        .par_iter()
        .enumerate()
        .map(|(t, tri)| {
            let new = |j: usize| base[tri[j] as usize] + corner_rank[3 * t + j];
            if flip[t] {
                [new(0), new(2), new(1)]
            } else {
                [new(0), new(1), new(2)]
            }
        })
        .collect();

    let mesh = TriMesh {
        positions,
        triangles,
    };
    debug_assert_eq!(check_invariants(&mesh), Ok(()));
    Ok(CleanMesh {
        mesh,
        vertex_origin,
        face_origin,
        report,
    })
}

/// Checks the invariants of [`CleanMesh::mesh`] that [`clean`] establishes: finite
/// positions, indices in range, no repeated index in a triangle, no unreferenced vertex, every
/// undirected edge with 1 or 2 triangles, interior edges traversed in opposite directions, one
/// fan of triangles around every vertex, no two triangles with the same vertex set.
///
/// # Errors
/// A message naming the first violation found.
pub fn check_invariants(mesh: &TriMesh) -> Result<(), String> {
    let n_v = mesh.positions.len();
    let n_t = mesh.triangles.len();
    if n_t > MAX_TRIANGLES {
        return Err(format!("{n_t} triangles: too many for 32-bit corner ids"));
    }
    for (v, p) in mesh.positions.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(format!("vertex {v} has a non-finite position {p:?}"));
        }
    }
    let mut used = vec![false; n_v];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri.iter().any(|&i| i as usize >= n_v) {
            return Err(format!("triangle {t} {tri:?} has an index >= {n_v}"));
        }
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            return Err(format!("triangle {t} {tri:?} repeats an index"));
        }
        for &i in tri {
            used[i as usize] = true;
        }
    }
    if let Some(v) = used.iter().position(|&u| !u) {
        return Err(format!("vertex {v} is used by no triangle"));
    }
    let mut dup = vec![0u8; n_t];
    if mark_duplicates(&mesh.triangles, n_v, &mut dup) > 0 {
        let t = dup.iter().position(|&s| s != 0).unwrap_or(0);
        return Err(format!(
            "triangle {t} {:?} duplicates an earlier one",
            mesh.triangles[t]
        ));
    }
    let edges = Edges::new(&mesh.triangles, n_v);
    let mut corners = Dsu::new(3 * n_t);
    for (a, b, hs) in edges.groups() {
        match *hs {
            [_] => {}
            [h1, h2] => {
                let (h1, h2) = (he_id(h1), he_id(h2));
                if join_corners(&mesh.triangles, &mut corners, h1, h2) {
                    return Err(format!(
                        "edge ({a}, {b}) is traversed in the same direction by triangles {} and {}",
                        h1 / 3,
                        h2 / 3
                    ));
                }
            }
            _ => return Err(format!("edge ({a}, {b}) has {} triangles", hs.len())),
        }
    }
    let mut seen_root = vec![false; 3 * n_t];
    let mut fans = vec![0u32; n_v];
    for c in 0..3 * n_t {
        let r = corners.find(c as u32) as usize;
        if !seen_root[r] {
            seen_root[r] = true;
            let v = mesh.triangles[c / 3][c % 3] as usize;
            fans[v] += 1;
            if fans[v] > 1 {
                return Err(format!(
                    "vertex {v} is pinched: its triangles form several fans"
                ));
            }
        }
    }
    Ok(())
}

/// Checks the [`RawMesh`] contract; returns the number of fan triangles.
fn validate(raw: &RawMesh) -> Result<usize, Error> {
    let bad = |reason: String| Err(Error::MalformedInput { reason });
    let offsets = &raw.face_offsets;
    if offsets.is_empty() {
        if !raw.face_indices.is_empty() {
            return bad("face_offsets is empty but face_indices is not".into());
        }
        return Ok(0);
    }
    if offsets[0] != 0 || offsets[offsets.len() - 1] != raw.face_indices.len() {
        return bad(format!(
            "face_offsets must run from 0 to {} (the length of face_indices), not from {} to {}",
            raw.face_indices.len(),
            offsets[0],
            offsets[offsets.len() - 1]
        ));
    }
    let n_f = raw.n_faces();
    if n_f > u32::MAX as usize {
        return bad(format!("{n_f} faces: more than 32-bit face indices allow"));
    }
    let n_v = raw.positions.len();
    let mut n_fan = 0usize;
    for f in 0..n_f {
        let (s, e) = (offsets[f], offsets[f + 1]);
        if e < s || e - s < 3 {
            return bad(format!(
                "face {f} has {} vertices (at least 3 needed)",
                e as isize - s as isize
            ));
        }
        n_fan += e - s - 2;
        if let Some(&i) = raw.face_indices[s..e].iter().find(|&&i| i as usize >= n_v) {
            return bad(format!(
                "face {f} uses vertex {i} but there are only {n_v} vertices"
            ));
        }
    }
    if n_fan > MAX_TRIANGLES {
        return bad(format!(
            "{n_fan} triangles: more than alof's limit of {MAX_TRIANGLES}"
        ));
    }
    Ok(n_fan)
}

/// The zero-area test in coordinates normalized by the bounding box.
struct AreaTest {
    /// Lower corner of the bounding box.
    lo: [f64; 3],
    /// Half of the largest bounding-box extent (0 when all points coincide).
    scale: f64,
    /// `2 · tolerance · d²` in normalized coordinates: the bound on `|cross|`.
    bound: f64,
}

impl AreaTest {
    fn new(lo: [f64; 3], hi: [f64; 3], tolerance: f64) -> Self {
        // Half extents cannot overflow, unlike `hi - lo`.
        let half = [0, 1, 2].map(|i| {
            if hi[i] >= lo[i] {
                hi[i] * 0.5 - lo[i] * 0.5
            } else {
                0.0
            }
        });
        let scale = half.iter().fold(0.0f64, |m, &h| m.max(h));
        // Normalized: q = (p − lo) / (2 · scale), so the diagonal is |half| / scale.
        let d2 = if scale > 0.0 {
            half.iter().map(|h| (h / scale).powi(2)).sum::<f64>()
        } else {
            0.0
        };
        AreaTest {
            lo,
            scale,
            bound: 2.0 * tolerance * d2,
        }
    }

    /// Normalized position: `(p − lo) / (2 · scale)`.
    fn normalized(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| (p[i] * 0.5 - self.lo[i] * 0.5) / self.scale)
    }

    fn is_zero(&self, positions: &[[f64; 3]], tri: [u32; 3]) -> bool {
        if self.scale == 0.0 {
            return true; // all referenced points coincide: every area is 0 = tolerance · 0²
        }
        let p = tri.map(|i| self.normalized(positions[i as usize]));
        let len2 = |e: [f64; 3]| dot3(e, e);
        // Edge k is opposite corner k; take the apex opposite the longest edge.
        let opp = [
            len2(sub3(p[2], p[1])),
            len2(sub3(p[0], p[2])),
            len2(sub3(p[1], p[0])),
        ];
        let apex = if opp[0] >= opp[1] && opp[0] >= opp[2] {
            0
        } else if opp[1] >= opp[2] {
            1
        } else {
            2
        };
        let u = sub3(p[(apex + 1) % 3], p[apex]);
        let w = sub3(p[(apex + 2) % 3], p[apex]);
        norm3(cross3(u, w)) <= self.bound
    }
}

/// Marks (status 3) every triangle with status 0 whose vertex set equals an earlier status-0
/// triangle's; returns how many were marked.
fn mark_duplicates(tris: &[[u32; 3]], n_v: usize, status: &mut [u8]) -> usize {
    let keys: Vec<u128> = tris
        .par_iter()
        .enumerate()
        .filter(|&(t, _)| status[t] == 0)
        .map(|(t, tri)| {
            let mut s = *tri;
            s.sort_unstable();
            (s[0] as u128) << 96 | (s[1] as u128) << 64 | (s[2] as u128) << 32 | t as u128
        })
        .collect();
    let keys = bucket_sort(keys, n_v);
    let mut n = 0;
    for w in keys.windows(2) {
        if w[0] >> 32 == w[1] >> 32 {
            status[(w[1] as u32) as usize] = 3;
            n += 1;
        }
    }
    n
}

/// Sorts keys whose top 32 bits are `< n_buckets`: a counting sort on the top 32 bits (a
/// vertex index in our uses, so the buckets are small), then a sort of each bucket. `O(n)` for
/// bounded vertex degrees.
fn bucket_sort(keys: Vec<u128>, n_buckets: usize) -> Vec<u128> {
    let bucket = |k: u128| (k >> 96) as usize;
    let mut start = vec![0usize; n_buckets + 1];
    for &k in &keys {
        start[bucket(k) + 1] += 1;
    }
    for b in 0..n_buckets {
        start[b + 1] += start[b];
    }
    let mut out = vec![0u128; keys.len()];
    for &k in &keys {
        let b = bucket(k);
        out[start[b]] = k;
        start[b] += 1;
    }
    drop(keys);
    out.par_chunk_by_mut(|a, b| a >> 96 == b >> 96)
        .for_each(|chunk| chunk.sort_unstable());
    out
}

/// The undirected edges of a triangle list: its half-edges grouped by edge.
///
/// Half-edge `3t + k` is edge `k` of triangle `t`, from corner `k` to corner `k + 1`. They are
/// bucketed by the smaller end vertex (a counting sort: `O(n)`, no comparison sort of the whole
/// list) and stored as `max << 32 | (3t + k)`, sorted within each bucket, so that the half-edges
/// of an edge are consecutive and in increasing triangle order.
pub(super) struct Edges {
    /// `items[start[a]..start[a + 1]]` are the half-edges whose smaller end is `a`.
    start: Vec<usize>,
    /// `max << 32 | half-edge id`.
    items: Vec<u64>,
}

impl Edges {
    /// The edges of `tris`, whose indices must be `< n_v`.
    pub(super) fn new(tris: &[[u32; 3]], n_v: usize) -> Self {
        let mut start = vec![0usize; n_v + 1];
        for tri in tris {
            for k in 0..3 {
                start[tri[k].min(tri[(k + 1) % 3]) as usize + 1] += 1;
            }
        }
        for a in 0..n_v {
            start[a + 1] += start[a];
        }
        let mut fill = start.clone();
        let mut items = vec![0u64; 3 * tris.len()];
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                items[*slot] = (a.max(b) as u64) << 32 | (3 * t + k) as u64;
                *slot += 1;
            }
        }
        drop(fill);
        sort_buckets(&mut items, &start);
        Edges { start, items }
    }

    /// Every undirected edge `(a, b)`, `a < b`, in increasing order, with its half-edges (in
    /// increasing triangle order; [`he_id`] gives their ids).
    pub(super) fn groups(&self) -> impl Iterator<Item = (u32, u32, &[u64])> + '_ {
        (0..self.start.len() - 1).flat_map(move |a| {
            let bucket = &self.items[self.start[a]..self.start[a + 1]];
            bucket
                .chunk_by(|x, y| x >> 32 == y >> 32)
                .map(move |hs| (a as u32, (hs[0] >> 32) as u32, hs))
        })
    }
}

/// Sorts each bucket `items[start[i] - start[0]..start[i + 1] - start[0]]`, in parallel for
/// large inputs.
fn sort_buckets(items: &mut [u64], start: &[usize]) {
    let n_buckets = start.len() - 1;
    if items.len() < 1 << 16 || n_buckets < 2 {
        for i in 0..n_buckets {
            items[start[i] - start[0]..start[i + 1] - start[0]].sort_unstable();
        }
        return;
    }
    let mid = n_buckets / 2;
    let (left, right) = items.split_at_mut(start[mid] - start[0]);
    rayon::join(
        || sort_buckets(left, &start[..=mid]),
        || sort_buckets(right, &start[mid..]),
    );
}

/// The id `3t + k` of a half-edge from [`Edges::groups`].
pub(super) fn he_id(item: u64) -> u32 {
    item as u32
}

/// Joins the corners at both ends of the shared edge of half-edges `h1`, `h2`; returns whether
/// the two triangles traverse the edge in the same direction.
fn join_corners(tris: &[[u32; 3]], corners: &mut Dsu, h1: u32, h2: u32) -> bool {
    let (t1, k1) = (h1 / 3, h1 % 3);
    let (t2, k2) = (h2 / 3, h2 % 3);
    let next = |k: u32| (k + 1) % 3;
    let same = tris[t1 as usize][k1 as usize] == tris[t2 as usize][k2 as usize];
    let (m1, m2) = if same { (k2, next(k2)) } else { (next(k2), k2) };
    corners.union(3 * t1 + k1, 3 * t2 + m1);
    corners.union(3 * t1 + next(k1), 3 * t2 + m2);
    same
}

/// Step 5: which triangles to flip so that every adjacent pair traverses its edge oppositely.
fn orient(tris: &[[u32; 3]], nbr: &[u32], face_origin: &[u32]) -> Result<Vec<bool>, Error> {
    let n_t = tris.len();
    let mut flip = vec![false; n_t];
    let mut visited = vec![false; n_t];
    let mut queue: Vec<u32> = Vec::with_capacity(n_t);
    for root in 0..n_t {
        if visited[root] {
            continue;
        }
        let start = queue.len();
        visited[root] = true;
        queue.push(root as u32);
        let mut head = start;
        while head < queue.len() {
            let t = queue[head] as usize;
            head += 1;
            for k in 0..3 {
                let o = nbr[3 * t + k];
                if o == NONE {
                    continue;
                }
                let (u, ku) = ((o / 3) as usize, (o % 3) as usize);
                let same_direction = tris[u][ku] == tris[t][k];
                let wanted = flip[t] ^ same_direction;
                if !visited[u] {
                    visited[u] = true;
                    flip[u] = wanted;
                    queue.push(u as u32);
                } else if flip[u] != wanted {
                    return Err(Error::NonOrientable {
                        face: face_origin[u],
                    });
                }
            }
        }
        let component = &queue[start..];
        let flipped = component.iter().filter(|&&t| flip[t as usize]).count();
        if 2 * flipped > component.len() {
            for &t in component {
                flip[t as usize] = !flip[t as usize];
            }
        }
    }
    Ok(flip)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(positions: Vec<[f64; 3]>, faces: &[&[u32]]) -> RawMesh {
        let mut face_offsets = vec![0];
        let mut face_indices = Vec::new();
        for f in faces {
            face_indices.extend_from_slice(f);
            face_offsets.push(face_indices.len());
        }
        RawMesh {
            positions,
            face_offsets,
            face_indices,
        }
    }

    fn grid(nx: usize, ny: usize) -> Vec<[f64; 3]> {
        let mut p = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                p.push([i as f64, j as f64, 0.0]);
            }
        }
        p
    }

    /// Triangles of an `nx × ny` grid (vertex `i + (nx+1) j`), counter-clockwise.
    fn grid_tris(nx: usize, ny: usize) -> Vec<[u32; 3]> {
        let v = |i: usize, j: usize| (i + (nx + 1) * j) as u32;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                t.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                t.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        t
    }

    fn opts(cut: bool) -> CleanOptions {
        CleanOptions {
            cut_nonmanifold: cut,
            ..CleanOptions::default()
        }
    }

    /// The input vertices of output triangle `t`.
    fn back(c: &CleanMesh, t: usize) -> [u32; 3] {
        c.mesh.triangles[t].map(|v| c.vertex_origin[v as usize])
    }

    fn same_cycle(a: [u32; 3], b: [u32; 3]) -> bool {
        (0..3).any(|r| a == [b[r], b[(r + 1) % 3], b[(r + 2) % 3]])
    }

    #[test]
    fn clean_mesh_is_unchanged() {
        let r = RawMesh::from_triangles(grid(3, 2), &grid_tris(3, 2));
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.mesh.triangles, grid_tris(3, 2));
        assert_eq!(c.mesh.positions, r.positions);
        assert_eq!(c.vertex_origin, (0..12).collect::<Vec<u32>>());
        assert_eq!(c.face_origin, (0..12).collect::<Vec<u32>>());
        let expected = CleanReport {
            input_vertices: 12,
            input_faces: 12,
            input_triangles: 12,
            ..CleanReport::default()
        };
        assert_eq!(c.report, expected);
        check_invariants(&c.mesh).unwrap();
    }

    #[test]
    fn polygons_are_fan_triangulated_with_face_origin() {
        // A quad (face 0) and a pentagon (face 1) sharing the edge (1, 2).
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [3.0, 1.0, 0.0],
            [2.0, 2.0, 0.0],
        ];
        let r = raw(p, &[&[0, 1, 2, 3], &[2, 1, 4, 5, 6]]);
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.input_faces, 2);
        assert_eq!(c.report.input_triangles, 5);
        assert_eq!(c.face_origin, vec![0, 0, 1, 1, 1]);
        assert_eq!(
            c.mesh.triangles,
            vec![[0, 1, 2], [0, 2, 3], [2, 1, 4], [2, 4, 5], [2, 5, 6]]
        );
        check_invariants(&c.mesh).unwrap();
    }

    #[test]
    fn repeated_index_triangles_are_dropped_and_counted() {
        let r = raw(
            grid(1, 1),
            &[&[0, 1, 2], &[0, 0, 3], &[3, 2, 3], &[0, 2, 3]],
        );
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.repeated_index_triangles, 2);
        assert_eq!(c.report.zero_area_triangles, 0);
        assert_eq!(c.face_origin, vec![0, 3]);
        assert_eq!(c.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn zero_area_triangles_are_dropped_and_counted() {
        // Vertex 4 is on the segment 0–1 (collinear), vertex 5 coincides with vertex 2 up to
        // 1e-9 (area ~ 5e-10 < 1e-12 · d² is false: d² = 2, so kept), vertex 6 lies within
        // 1e-14 of the line 1–2 far from the origin: zero-area.
        let mut p = grid(1, 1); // 0 (0,0) 1 (1,0) 2 (0,1) 3 (1,1)
        p.push([0.5, 0.0, 0.0]); // 4
        p.push([0.0, 1.0 + 1e-9, 0.0]); // 5
        p.push([1.0, 0.5 + 1e-14, 1e-14]); // 6: on the line x = 1 between 1 and 3
        let r = raw(
            p,
            &[&[0, 1, 3], &[0, 4, 1], &[0, 3, 2], &[2, 3, 5], &[1, 6, 3]],
        );
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.zero_area_triangles, 2);
        assert_eq!(c.face_origin, vec![0, 2, 3]);
        // The tolerance is relative to the bounding box: the same mesh scaled by 1e200 or
        // 1e-200 drops the same triangles.
        for s in [1e200, 1e-200] {
            let mut r2 = r.clone();
            for q in &mut r2.positions {
                *q = q.map(|x| x * s);
            }
            let c2 = clean(&r2, &CleanOptions::default()).unwrap();
            assert_eq!(c2.report.zero_area_triangles, 2, "scale {s}");
        }
        // A larger tolerance also drops the thin triangle 2–3–5.
        let loose = CleanOptions {
            zero_area_tolerance: 1e-8,
            ..CleanOptions::default()
        };
        assert_eq!(clean(&r, &loose).unwrap().report.zero_area_triangles, 3);
    }

    #[test]
    fn duplicate_triangles_are_dropped_keeping_the_first() {
        let r = raw(
            grid(1, 1),
            &[
                &[0, 1, 3],
                &[3, 0, 1],
                &[0, 3, 2],
                &[1, 0, 3],
                &[2, 3, 0],
                &[0, 1, 3],
            ],
        );
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.duplicate_triangles, 4);
        assert_eq!(c.face_origin, vec![0, 2]);
        assert_eq!(c.report.reoriented_triangles, 0);
        check_invariants(&c.mesh).unwrap();
    }

    #[test]
    fn all_degenerate_is_empty_mesh_saying_why() {
        let mut p = grid(1, 1);
        p.push([2.0, 0.0, 0.0]);
        let r = raw(p, &[&[0, 0, 1], &[0, 1, 4], &[2, 3, 3, 2]]);
        match clean(&r, &CleanOptions::default()) {
            Err(Error::EmptyMesh(why)) => {
                assert!(why.contains("all 3 faces are degenerate"), "{why}");
                assert!(
                    why.contains("3 triangles with a repeated vertex index, 1 with zero area"),
                    "{why}"
                );
            }
            other => panic!("{other:?}"),
        }
        match clean(&RawMesh::default(), &CleanOptions::default()) {
            Err(Error::EmptyMesh(why)) => assert!(why.contains("no faces"), "{why}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nan_on_a_referenced_vertex_is_an_error_naming_it() {
        let mut p = grid(1, 1);
        p[3] = [1.0, f64::NAN, 0.0];
        let r = RawMesh::from_triangles(p, &[[0, 1, 3], [0, 3, 2]]);
        match clean(&r, &CleanOptions::default()) {
            Err(Error::NonFinitePosition {
                vertex: 3,
                position,
            }) => assert!(position[1].is_nan()),
            other => panic!("{other:?}"),
        }
        // Also when the only face using it is degenerate.
        let mut p = grid(1, 1);
        p.push([f64::INFINITY, 0.0, 0.0]);
        let r = raw(p, &[&[0, 1, 3], &[4, 4, 0]]);
        assert!(matches!(
            clean(&r, &CleanOptions::default()),
            Err(Error::NonFinitePosition { vertex: 4, .. })
        ));
    }

    #[test]
    fn nan_on_an_unreferenced_vertex_is_dropped() {
        let mut p = vec![[f64::NAN; 3]];
        p.extend(grid(1, 1));
        p.push([f64::NEG_INFINITY, 0.0, 0.0]);
        let r = RawMesh::from_triangles(p, &[[1, 2, 4], [1, 4, 3]]);
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.unreferenced_vertices, 2);
        assert_eq!(c.vertex_origin, vec![1, 2, 3, 4]);
        assert_eq!(c.mesh.triangles, vec![[0, 1, 3], [0, 3, 2]]);
        check_invariants(&c.mesh).unwrap();
    }

    #[test]
    fn malformed_input_is_an_error() {
        let r = raw(grid(1, 1), &[&[0, 1, 7]]);
        match clean(&r, &CleanOptions::default()) {
            Err(Error::MalformedInput { reason }) => {
                assert!(reason.contains("face 0 uses vertex 7"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
        let r = raw(grid(1, 1), &[&[0, 1, 2], &[0, 1]]);
        assert!(matches!(
            clean(&r, &CleanOptions::default()),
            Err(Error::MalformedInput { .. })
        ));
        let mut r = raw(grid(1, 1), &[&[0, 1, 2]]);
        r.face_offsets = vec![0, 4];
        assert!(matches!(
            clean(&r, &CleanOptions::default()),
            Err(Error::MalformedInput { .. })
        ));
    }

    /// Three triangles on the edge between input vertices 7 and 2 (a "book" of 3 pages),
    /// vertex numbering shuffled, plus an unrelated manifold square elsewhere.
    fn book() -> RawMesh {
        let mut p = vec![[0.0; 3]; 9];
        p[7] = [0.0, 0.0, 0.0];
        p[2] = [0.0, 0.0, 1.0];
        p[5] = [1.0, 0.0, 0.5];
        p[0] = [-1.0, 0.0, 0.5];
        p[8] = [0.0, 1.0, 0.5];
        p[1] = [5.0, 0.0, 0.0];
        p[3] = [6.0, 0.0, 0.0];
        p[4] = [6.0, 1.0, 0.0];
        p[6] = [5.0, 1.0, 0.0];
        RawMesh::from_triangles(p, &[[1, 3, 4], [7, 5, 2], [2, 0, 7], [1, 4, 6], [8, 2, 7]])
    }

    #[test]
    fn nonmanifold_edge_error_names_input_vertices() {
        match clean(&book(), &CleanOptions::default()) {
            Err(Error::NonManifoldEdge { a, b, faces }) => {
                assert_eq!((a.min(b), a.max(b), faces), (2, 7, 3));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nonmanifold_edge_cut_satisfies_invariants() {
        let c = clean(&book(), &opts(true)).unwrap();
        check_invariants(&c.mesh).unwrap();
        assert_eq!(c.report.nonmanifold_edges_cut, 1);
        // Each page gets its own copies of 2 and 7: 3 fans at each.
        assert_eq!(c.report.pinched_vertices_split, 2);
        assert_eq!(c.mesh.n_vertices(), 9 + 4);
        assert_eq!(c.vertex_origin.iter().filter(|&&v| v == 2).count(), 3);
        assert_eq!(c.vertex_origin.iter().filter(|&&v| v == 7).count(), 3);
        assert_eq!(
            c.vertex_origin.windows(2).filter(|w| w[0] > w[1]).count(),
            0,
            "sorted"
        );
        for t in 0..c.mesh.n_triangles() {
            let f = c.face_origin[t] as usize;
            assert!(same_cycle(
                back(&c, t),
                [0, 1, 2].map(|k| book().face(f)[k])
            ));
        }
    }

    #[test]
    fn cut_edge_sheets_glued_around_both_ends_stay_one_edge() {
        // A closed tetrahedron 0123 plus a fin (0, 1, 4) on its edge (0, 1): cutting (0, 1)
        // must leave the tetrahedron closed and detach the fin.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, -1.0, -1.0],
        ];
        let tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let mut tris = tet.to_vec();
        tris.insert(1, [0, 1, 4]);
        let r = RawMesh::from_triangles(p.clone(), &tris);
        let c = clean(&r, &opts(true)).unwrap();
        check_invariants(&c.mesh).unwrap();
        assert_eq!(c.report.nonmanifold_edges_cut, 1);
        assert_eq!(c.report.pinched_vertices_split, 2);
        assert_eq!(c.report.reoriented_triangles, 0);
        let tet_only = clean(&RawMesh::from_triangles(p, &tet), &CleanOptions::default()).unwrap();
        // The tetrahedron's four triangles share vertices as before.
        let tet_out: Vec<[u32; 3]> = [0, 2, 3, 4].iter().map(|&t| back(&c, t)).collect();
        assert_eq!(tet_out, tet_only.mesh.triangles);
        let fin = c.mesh.triangles[1];
        for t in [0, 2, 3, 4] {
            assert!(
                c.mesh.triangles[t].iter().all(|v| !fin.contains(v)),
                "fin detached"
            );
        }
    }

    #[test]
    fn cut_edge_closing_a_moebius_band_is_non_orientable() {
        // A Möbius band with three rows of vertices (the middle row is interior) whose seam
        // edge between middle vertices also carries a fin. Cutting the fin off leaves the two
        // band triangles of that edge glued (their fans around both ends still join them), so
        // the band stays non-orientable.
        let n = 6;
        let v = |i: usize, r: usize| (3 * i + r) as u32;
        let mut p = Vec::new();
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            for r in 0..3 {
                let off = 0.4 * (1.0 - r as f64);
                let (dr, dz) = (off * (a / 2.0).cos(), off * (a / 2.0).sin());
                p.push([(2.0 + dr) * a.cos(), (2.0 + dr) * a.sin(), dz]);
            }
        }
        p.push([0.0, 0.0, 5.0]);
        let mut tris = Vec::new();
        for i in 0..n {
            for r in 0..2 {
                let (a, b) = (v(i, r), v(i, r + 1));
                // After a full turn the rows are reversed.
                let (c, d) = if i + 1 == n {
                    (v(0, 2 - r), v(0, 1 - r))
                } else {
                    (v(i + 1, r), v(i + 1, r + 1))
                };
                tris.push([a, b, d]);
                tris.push([a, d, c]);
            }
        }
        tris.push([v(n - 1, 1), v(0, 1), (3 * n) as u32]);
        let r = RawMesh::from_triangles(p, &tris);
        assert!(matches!(
            clean(&r, &CleanOptions::default()),
            Err(Error::NonManifoldEdge { .. })
        ));
        let got = clean(&r, &opts(true));
        assert!(matches!(got, Err(Error::NonOrientable { .. })), "{got:?}");
        // Without the fin it is the plain Möbius band.
        tris.pop();
        let r = RawMesh::from_triangles(r.positions, &tris);
        assert!(matches!(
            clean(&r, &CleanOptions::default()),
            Err(Error::NonOrientable { .. })
        ));
    }

    /// Checks every interior edge of `mesh` is traversed in opposite directions.
    fn assert_consistent(mesh: &TriMesh) {
        let edges = Edges::new(&mesh.triangles, mesh.n_vertices());
        for (a, b, hs) in edges.groups() {
            if let [h1, h2] = *hs {
                let (h1, h2) = (he_id(h1) as usize, he_id(h2) as usize);
                let (t1, k1, t2, k2) = (h1 / 3, h1 % 3, h2 / 3, h2 % 3);
                assert_ne!(
                    mesh.triangles[t1][k1], mesh.triangles[t2][k2],
                    "edge ({a}, {b})"
                );
            }
        }
    }

    #[test]
    fn strip_with_one_flipped_triangle_is_reoriented() {
        let mut tris = grid_tris(4, 1);
        tris[3].swap(1, 2);
        let r = RawMesh::from_triangles(grid(4, 1), &tris);
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.reoriented_triangles, 1);
        assert_consistent(&c.mesh);
        check_invariants(&c.mesh).unwrap();
        assert_eq!(c.mesh.triangles, grid_tris(4, 1));
        // Flipping the root (triangle 0) flips it back, not the other seven.
        let mut tris = grid_tris(4, 1);
        tris[0].swap(0, 1);
        let c = clean(
            &RawMesh::from_triangles(grid(4, 1), &tris),
            &CleanOptions::default(),
        )
        .unwrap();
        assert_eq!(c.report.reoriented_triangles, 1);
        assert_consistent(&c.mesh);
        assert!(same_cycle(c.mesh.triangles[0], grid_tris(4, 1)[0]));
        // Two components flipped independently: the mostly-flipped one keeps its majority.
        let mut tris = grid_tris(4, 1);
        for t in &mut tris[2..] {
            t.swap(1, 2);
        }
        let c = clean(
            &RawMesh::from_triangles(grid(4, 1), &tris),
            &CleanOptions::default(),
        )
        .unwrap();
        assert_eq!(c.report.reoriented_triangles, 2);
        assert_consistent(&c.mesh);
        assert_eq!(c.mesh.triangles[2..], tris[2..]);
    }

    #[test]
    fn moebius_strip_is_non_orientable() {
        let n = 8;
        let mut p = Vec::new();
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let h = a / 2.0;
            let (r, z) = (0.4 * h.cos(), 0.4 * h.sin());
            p.push([(2.0 + r) * a.cos(), (2.0 + r) * a.sin(), z]);
            p.push([(2.0 - r) * a.cos(), (2.0 - r) * a.sin(), -z]);
        }
        let mut tris = Vec::new();
        for i in 0..n {
            let (a, b) = (2 * i as u32, 2 * i as u32 + 1);
            let (c, d) = if i + 1 == n { (1, 0) } else { (a + 2, b + 2) };
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
        let r = RawMesh::from_triangles(p, &tris);
        match clean(&r, &CleanOptions::default()) {
            Err(Error::NonOrientable { face }) => assert!((face as usize) < tris.len()),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bow_tie_vertex_is_split() {
        let p = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let r = RawMesh::from_triangles(p, &[[0, 1, 2], [0, 3, 4]]);
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.pinched_vertices_split, 1);
        assert_eq!(c.vertex_origin, vec![0, 0, 1, 2, 3, 4]);
        assert_eq!(c.mesh.triangles, vec![[0, 2, 3], [1, 4, 5]]);
        assert_eq!(c.mesh.positions[0], c.mesh.positions[1]);
        check_invariants(&c.mesh).unwrap();
    }

    #[test]
    fn two_fans_touching_at_a_vertex_of_a_larger_mesh_are_split() {
        // Two 2×2 grids (9 vertices each) touching at one corner: the first grid's corner 8
        // is the second grid's corner 0.
        let mut p = grid(2, 2);
        p.extend(
            grid(2, 2)
                .iter()
                .skip(1)
                .map(|q| [q[0] + 2.0, q[1] + 2.0, 0.0]),
        );
        let mut tris = grid_tris(2, 2);
        let shift = |v: u32| if v == 0 { 8 } else { v + 8 };
        tris.extend(grid_tris(2, 2).iter().map(|t| t.map(shift)));
        let r = RawMesh::from_triangles(p, &tris);
        let c = clean(&r, &CleanOptions::default()).unwrap();
        assert_eq!(c.report.pinched_vertices_split, 1);
        assert_eq!(c.mesh.n_vertices(), 18);
        let copies: Vec<usize> = (0..18).filter(|&v| c.vertex_origin[v] == 8).collect();
        assert_eq!(copies, vec![8, 9]);
        // The fan with the smallest triangle (the first grid) keeps the first copy.
        assert!(c.mesh.triangles[..8].iter().any(|t| t.contains(&8)));
        assert!(c.mesh.triangles[8..].iter().all(|t| !t.contains(&8)));
        assert!(c.mesh.triangles[8..].iter().any(|t| t.contains(&9)));
        check_invariants(&c.mesh).unwrap();
        assert!(
            check_invariants(&TriMesh {
                positions: r.positions.clone(),
                triangles: tris
            })
            .is_err()
        );
    }

    #[test]
    fn check_invariants_rejects_broken_meshes() {
        let p = grid(1, 1);
        let bad = |tris: Vec<[u32; 3]>| {
            check_invariants(&TriMesh {
                positions: p.clone(),
                triangles: tris,
            })
        };
        assert!(bad(vec![[0, 1, 3], [0, 3, 2]]).is_ok());
        assert!(
            bad(vec![[0, 1, 3], [0, 2, 3]])
                .unwrap_err()
                .contains("same direction")
        );
        assert!(
            bad(vec![[0, 1, 3]])
                .unwrap_err()
                .contains("used by no triangle")
        );
        assert!(
            bad(vec![[0, 1, 3], [0, 3, 3], [0, 3, 2]])
                .unwrap_err()
                .contains("repeats")
        );
        assert!(
            bad(vec![[0, 1, 3], [0, 3, 2], [2, 3, 0]])
                .unwrap_err()
                .contains("duplicates")
        );
    }

    mod prop {
        use super::*;
        use proptest::prelude::*;

        fn soup() -> impl Strategy<Value = RawMesh> {
            (4usize..9).prop_flat_map(|n_v| {
                let positions = proptest::collection::vec(
                    (-4i32..5, -4i32..5, -4i32..5)
                        .prop_map(|(x, y, z)| [x as f64, y as f64, z as f64]),
                    n_v,
                );
                let face = proptest::collection::vec(0..n_v as u32, 3..6);
                let faces = proptest::collection::vec(
                    prop_oneof![4 => face.clone().prop_map(|f| f[..3].to_vec()), 1 => face],
                    1..14,
                );
                (positions, faces).prop_map(|(positions, faces)| {
                    let refs: Vec<&[u32]> = faces.iter().map(|f| f.as_slice()).collect();
                    raw(positions, &refs)
                })
            })
        }

        /// A soup built from a grid's triangles with random flips, removals and extra faces.
        fn flipped_grid() -> impl Strategy<Value = RawMesh> {
            let tris = grid_tris(3, 3);
            (
                proptest::collection::vec(any::<bool>(), tris.len()),
                proptest::collection::vec(any::<bool>(), tris.len()),
                proptest::collection::vec(proptest::array::uniform3(0u32..16), 0..3),
            )
                .prop_map(move |(flips, keep, extra)| {
                    let mut t: Vec<[u32; 3]> = tris
                        .iter()
                        .zip(flips.iter().zip(&keep))
                        .filter(|(_, (_, k))| **k)
                        .map(|(t, (f, _))| if *f { [t[0], t[2], t[1]] } else { *t })
                        .collect();
                    t.extend(extra);
                    let mut p = grid(3, 3);
                    for (i, q) in p.iter_mut().enumerate() {
                        q[2] = ((i * 7) % 5) as f64 * 0.3;
                    }
                    RawMesh::from_triangles(p, &t)
                })
        }

        fn check(r: &RawMesh) -> Result<(), TestCaseError> {
            for cut in [false, true] {
                match clean(r, &opts(cut)) {
                    Err(Error::NonManifoldEdge { a, b, faces }) => {
                        prop_assert!(!cut);
                        prop_assert!(faces >= 3 && a < b);
                    }
                    Err(Error::NonOrientable { face }) => {
                        prop_assert!((face as usize) < r.n_faces())
                    }
                    Err(Error::EmptyMesh(_)) => {}
                    Err(e) => prop_assert!(false, "unexpected error {e}"),
                    Ok(c) => {
                        if let Err(e) = check_invariants(&c.mesh) {
                            prop_assert!(false, "{e}\n{c:?}");
                        }
                        let rep = &c.report;
                        prop_assert_eq!(
                            rep.input_triangles
                                - rep.repeated_index_triangles
                                - rep.zero_area_triangles
                                - rep.duplicate_triangles,
                            c.mesh.n_triangles()
                        );
                        let mut reversed = 0;
                        for t in 0..c.mesh.n_triangles() {
                            let face = r.face(c.face_origin[t] as usize);
                            let got = back(&c, t);
                            let fans: Vec<[u32; 3]> = (1..face.len() - 1)
                                .map(|i| [face[0], face[i], face[i + 1]])
                                .collect();
                            // The kept triangle is the face's first fan triangle with its
                            // vertex set (later ones are duplicates).
                            let mut set = got;
                            set.sort_unstable();
                            let first = fans.iter().find(|f| {
                                let mut s = **f;
                                s.sort_unstable();
                                s == set
                            });
                            prop_assert!(
                                first.is_some(),
                                "triangle {t} {got:?} not in face {face:?}"
                            );
                            let first = *first.unwrap();
                            let fwd = same_cycle(got, first);
                            let rev = same_cycle([got[0], got[2], got[1]], first);
                            prop_assert!(fwd || rev, "triangle {t} {got:?} not in face {face:?}");
                            if !fwd {
                                reversed += 1;
                            }
                        }
                        prop_assert_eq!(reversed, rep.reoriented_triangles);
                        for (v, &o) in c.vertex_origin.iter().enumerate() {
                            prop_assert_eq!(c.mesh.positions[v], r.positions[o as usize]);
                        }
                        let used = {
                            let mut u = vec![false; r.positions.len()];
                            for &o in &c.vertex_origin {
                                u[o as usize] = true;
                            }
                            u.iter().filter(|&&x| x).count()
                        };
                        prop_assert_eq!(used + rep.unreferenced_vertices, r.positions.len());
                    }
                }
            }
            Ok(())
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(600))]
            #[test]
            fn random_soups_clean_or_fail_cleanly(r in soup()) {
                check(&r)?;
            }

            #[test]
            fn flipped_grids_clean_or_fail_cleanly(r in flipped_grid()) {
                check(&r)?;
            }
        }
    }
}
