//! Procedural meshes with known answers, for tests, benchmarks and the demo.
//!
//! Every generator is deterministic: the random ones take an explicit `seed` and draw from
//! SplitMix64 ([`SplitMix64`]), used counter-style for per-vertex
//! jitter (value of vertex *i* = the *i*-th output of the stream), so that the output does
//! not depend on the number of threads and stays the same across dependency upgrades.
//!
//! Sheets are built on a lattice of `(nx + 1) × (ny + 1)` vertices, vertex `(i, j)` having
//! index `j·(nx + 1) + i` before holes are cut. Quad `(i, j)` is split along the diagonal
//! `(i, j)–(i + 1, j + 1)` when `i + j` is even and along `(i + 1, j)–(i, j + 1)` otherwise
//! ("alternating diagonals", a union-jack pattern); triangles are counter-clockwise in the
//! `(i, j)` parameter plane.

use crate::mesh::TriMesh;
pub use crate::rng::SplitMix64;
use crate::rng::to_unit;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Lattice index of vertex (i, j).
#[inline]
fn vid(nx: usize, i: usize, j: usize) -> u32 {
    (j * (nx + 1) + i) as u32
}

/// The two triangles of quad (i, j), alternating diagonals, CCW in the (i, j) plane.
#[inline]
fn quad_triangles(nx: usize, i: usize, j: usize) -> [[u32; 3]; 2] {
    let v00 = vid(nx, i, j);
    let v10 = vid(nx, i + 1, j);
    let v01 = vid(nx, i, j + 1);
    let v11 = vid(nx, i + 1, j + 1);
    if (i + j) % 2 == 0 {
        [[v00, v10, v11], [v00, v11, v01]]
    } else {
        [[v00, v10, v01], [v10, v11, v01]]
    }
}

/// A full `nx × ny` lattice with positions `pos(i, j)` (no holes, nothing dropped).
fn param_grid(nx: usize, ny: usize, pos: impl Fn(usize, usize) -> [f64; 3] + Sync) -> TriMesh {
    if nx == 0 || ny == 0 {
        return TriMesh::default();
    }
    let positions: Vec<[f64; 3]> = (0..(nx + 1) * (ny + 1))
        .into_par_iter()
        .map(|v| pos(v % (nx + 1), v / (nx + 1)))
        .collect();
    let triangles: Vec<[u32; 3]> = (0..ny)
        .into_par_iter()
        .flat_map_iter(|j| (0..nx).flat_map(move |i| quad_triangles(nx, i, j)))
        .collect();
    TriMesh {
        positions,
        triangles,
    }
}

/// A circular hole in lattice coordinates (cells): lattice vertices strictly inside are
/// removed together with every triangle touching them.
#[derive(Clone, Copy, Debug)]
struct Hole {
    ci: f64,
    cj: f64,
    r: f64,
}

/// An `nx × ny` lattice with the given holes cut out and unreferenced vertices dropped;
/// `pos(i, j)` gives the position of the kept lattice vertex (i, j).
///
/// Cost O(nx·ny + Σ hole areas): every hole marks only the lattice points of its bounding
/// box. The removed vertex set of a hole is the set of lattice points inside a disk (a convex
/// set), which is what keeps the result free of pinched vertices (tested).
fn lattice_with_holes(
    nx: usize,
    ny: usize,
    holes: &[Hole],
    pos: impl Fn(usize, usize) -> [f64; 3] + Sync,
) -> TriMesh {
    if nx == 0 || ny == 0 {
        return TriMesh::default();
    }
    let n = (nx + 1) * (ny + 1);
    let mut removed = vec![false; n];
    for h in holes {
        let i0 = (h.ci - h.r).ceil().max(0.0) as usize;
        let i1 = ((h.ci + h.r).floor().max(0.0) as usize).min(nx);
        let j0 = (h.cj - h.r).ceil().max(0.0) as usize;
        let j1 = ((h.cj + h.r).floor().max(0.0) as usize).min(ny);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (di, dj) = (i as f64 - h.ci, j as f64 - h.cj);
                if di * di + dj * dj < h.r * h.r {
                    removed[vid(nx, i, j) as usize] = true;
                }
            }
        }
    }
    let removed = &removed;
    let mut triangles: Vec<[u32; 3]> = (0..ny)
        .into_par_iter()
        .flat_map_iter(|j| {
            (0..nx)
                .flat_map(move |i| quad_triangles(nx, i, j))
                .filter(|t| t.iter().all(|&v| !removed[v as usize]))
        })
        .collect();
    // Keep the referenced vertices, in lattice order.
    let mut new_id = vec![u32::MAX; n];
    for t in &triangles {
        for &v in t {
            new_id[v as usize] = 0;
        }
    }
    let mut kept: Vec<u32> = Vec::with_capacity(n);
    for (v, id) in new_id.iter_mut().enumerate() {
        if *id == 0 {
            *id = kept.len() as u32;
            kept.push(v as u32);
        }
    }
    let positions: Vec<[f64; 3]> = kept
        .par_iter()
        .map(|&v| {
            let v = v as usize;
            pos(v % (nx + 1), v / (nx + 1))
        })
        .collect();
    let new_id = &new_id;
    triangles.par_iter_mut().for_each(|t| {
        for v in t.iter_mut() {
            *v = new_id[*v as usize];
        }
    });
    TriMesh {
        positions,
        triangles,
    }
}

/// Up to `holes` disjoint circular holes in an `nx × ny` lattice, one per slot of a
/// `kx × ky` grid of slots; hole radius `radius_frac · s` with `s` the smaller slot side,
/// centre jittered by at most `0.1·s` from the slot centre. With `s ≥ 16` cells and
/// `radius_frac ≤ 0.25`, the removed regions (disk + 1 cell) stay ≥ 2 cells apart and ≥ 1 cell
/// from the outer boundary.
fn place_holes(nx: usize, ny: usize, holes: usize, radius_frac: f64, seed: u64) -> Vec<Hole> {
    if holes == 0 {
        return Vec::new();
    }
    let (kx, ky, sx, sy) = slot_layout(nx, ny, holes);
    let s = sx.min(sy);
    assert!(
        s >= MIN_SLOT,
        "shapes: {holes} holes need slots of at least 16 cells, but a {nx}×{ny} lattice gives {s:.1}"
    );
    let mut rng = SplitMix64::new(seed ^ 0x686F_6C65_7321); // "holes!"
    // Choose `holes` of the kx·ky slots (partial Fisher–Yates).
    let mut slots: Vec<usize> = (0..kx * ky).collect();
    for k in 0..holes {
        let pick = k + (rng.next_u64() % (slots.len() - k) as u64) as usize;
        slots.swap(k, pick);
    }
    let mut chosen = slots[..holes].to_vec();
    chosen.sort_unstable();
    chosen
        .into_iter()
        .map(|slot| {
            let (a, b) = (slot % kx, slot / kx);
            let ci = (a as f64 + 0.5) * sx + rng.range(-0.1, 0.1) * s;
            let cj = (b as f64 + 0.5) * sy + rng.range(-0.1, 0.1) * s;
            Hole {
                ci,
                cj,
                r: radius_frac * s,
            }
        })
        .collect()
}

/// Smallest slot side (cells) that keeps holes apart and away from the boundary.
const MIN_SLOT: f64 = 16.0;

/// Slot grid for `holes ≥ 1` holes on an `nx × ny` lattice: (kx, ky, slot width, slot height).
fn slot_layout(nx: usize, ny: usize, holes: usize) -> (usize, usize, f64, f64) {
    let kx = ((holes as f64 * nx as f64 / ny.max(1) as f64).sqrt().ceil() as usize).clamp(1, holes);
    let ky = holes.div_ceil(kx);
    (kx, ky, nx as f64 / kx as f64, ny as f64 / ky as f64)
}

/// Whether `holes` holes fit an `nx × ny` lattice (see [`place_holes`]).
fn holes_fit(nx: usize, ny: usize, holes: usize) -> bool {
    if holes == 0 {
        return true;
    }
    let (_, _, sx, sy) = slot_layout(nx, ny, holes);
    sx.min(sy) >= MIN_SLOT
}

/// Jitter offset (in cells) of lattice vertex `v`: uniform in the disk of radius `r`.
#[inline]
fn disk_jitter(seed: u64, v: u64, r: f64) -> [f64; 2] {
    let rad = r * to_unit(SplitMix64::at(seed, 2 * v)).sqrt();
    let ang = 2.0 * PI * to_unit(SplitMix64::at(seed, 2 * v + 1));
    let (s, c) = ang.sin_cos();
    [rad * c, rad * s]
}

/// Flat `width × height` rectangle `[0, width] × [0, height]` in the plane z = 0, with
/// `nx × ny` quads split along alternating diagonals: `(nx + 1)(ny + 1)` vertices,
/// `2·nx·ny` triangles, all counter-clockwise seen from +z (normal +z). Vertex (i, j) is at
/// `(i·width/nx, j·height/ny, 0)` with index `j·(nx + 1) + i`.
///
/// Known answer: the identity UV `(x, y)` is an isometry (L² = L∞ = 1). Empty mesh if `nx`
/// or `ny` is 0.
pub fn grid(nx: usize, ny: usize, width: f64, height: f64) -> TriMesh {
    let (hx, hy) = (width / nx.max(1) as f64, height / ny.max(1) as f64);
    param_grid(nx, ny, |i, j| [i as f64 * hx, j as f64 * hy, 0.0])
}

/// Flat (z = 0) irregular mesh: the lattice of `nx × ny` square cells of side
/// `h = 1/max(nx, ny)` covering `[0, nx·h] × [0, ny·h]` (fits the unit square), interior
/// vertices jittered uniformly in a disk of radius `0.3·h` (which keeps twice every signed
/// area ≥ 0.146·h², checked by brute force over the jitter extremes), boundary vertices left
/// on the straight boundary, and `holes` disjoint circular holes of radius `0.25·s` cut out
/// (`s` the side of the slot each hole is placed in, see below): the lattice vertices inside
/// a circle are removed with every triangle touching them, and unreferenced vertices are
/// dropped.
///
/// Known answer: a planar mesh with `1 + holes` boundary loops, Euler characteristic
/// `1 − holes`, no pinched vertex; the identity UV `(x, y)` is an isometry.
///
/// Panics if the holes do not fit: slots (a grid of about `holes` cells over the lattice)
/// must be at least 16 lattice cells on a side.
pub fn flat_irregular(nx: usize, ny: usize, holes: usize, seed: u64) -> TriMesh {
    let h = 1.0 / nx.max(ny).max(1) as f64;
    let hole_list = place_holes(nx, ny, holes, 0.25, seed);
    lattice_with_holes(nx, ny, &hole_list, |i, j| {
        let mut p = [i as f64 * h, j as f64 * h, 0.0];
        if i > 0 && i < nx && j > 0 && j < ny {
            let d = disk_jitter(seed, vid(nx, i, j) as u64, 0.3);
            p[0] += d[0] * h;
            p[1] += d[1] * h;
        }
        p
    })
}

/// Cylinder patch of radius `radius`, angular extent `angle` (radians) and height `height`:
/// vertex (i, j) at `(r cos θᵢ, r sin θᵢ, zⱼ)` with `θᵢ = i·angle/nu`, `zⱼ = j·height/nv`
/// (`nu × nv` quads, alternating diagonals). Triangles are counter-clockwise seen from
/// outside (normals point away from the axis).
///
/// Known answer (developable): the smooth patch develops isometrically onto the
/// `angle·radius × height` rectangle; the mesh itself (every quad is a planar rectangle)
/// develops *exactly* onto the `nu·2r·sin(angle/(2nu)) × height` rectangle given by
/// [`cylinder_development`] (L² = L∞ = 1, no flip).
pub fn cylinder_patch(radius: f64, angle: f64, height: f64, nu: usize, nv: usize) -> TriMesh {
    let (dt, dz) = (angle / nu.max(1) as f64, height / nv.max(1) as f64);
    param_grid(nu, nv, |i, j| {
        let (s, c) = (i as f64 * dt).sin_cos();
        [radius * c, radius * s, j as f64 * dz]
    })
}

/// The exact isometric development of [`cylinder_patch`] with the same arguments, one UV per
/// vertex: vertex (i, j) at `(i·2r·sin(angle/(2nu)), j·height/nv)` (counter-clockwise).
pub fn cylinder_development(
    radius: f64,
    angle: f64,
    height: f64,
    nu: usize,
    nv: usize,
) -> Vec<[f64; 2]> {
    if nu == 0 || nv == 0 {
        return Vec::new();
    }
    let chord = 2.0 * radius * (angle / (2.0 * nu as f64)).sin();
    let dz = height / nv as f64;
    (0..(nu + 1) * (nv + 1))
        .map(|v| [(v % (nu + 1)) as f64 * chord, (v / (nu + 1)) as f64 * dz])
        .collect()
}

/// Truncated cone sector with the apex at the origin and the axis +z: `half_angle` α
/// (radians, between axis and surface, 0 < α < π/2), slant distance from the apex
/// ρ ∈ `[rho_min, rho_max]` (`rho_min > 0`: apex excluded), azimuth θ ∈ `[0, sector]`.
/// Vertex (i, j) at `ρⱼ (sin α cos θᵢ, sin α sin θᵢ, cos α)` with `θᵢ = i·sector/nu`,
/// `ρⱼ = rho_min + j·(rho_max − rho_min)/nv`; counter-clockwise seen from outside.
///
/// Known answer (developable): the smooth patch develops onto the annular sector of radii
/// `rho_min..rho_max` and opening angle `sector·sin α`; the mesh (every quad is a planar
/// trapezoid between two rulings) develops exactly onto the annular sector of opening
/// `nu·φ`, `φ = 2 asin(sin α · sin(sector/(2nu)))`, given by [`cone_development`].
pub fn cone_patch(
    half_angle: f64,
    rho_min: f64,
    rho_max: f64,
    sector: f64,
    nu: usize,
    nv: usize,
) -> TriMesh {
    assert!(
        rho_min > 0.0 && rho_max > rho_min,
        "cone_patch: need 0 < rho_min < rho_max"
    );
    let (sa, ca) = half_angle.sin_cos();
    let (dt, dr) = (
        sector / nu.max(1) as f64,
        (rho_max - rho_min) / nv.max(1) as f64,
    );
    param_grid(nu, nv, |i, j| {
        let (s, c) = (i as f64 * dt).sin_cos();
        let rho = rho_min + j as f64 * dr;
        [rho * sa * c, rho * sa * s, rho * ca]
    })
}

/// The exact isometric development of [`cone_patch`] with the same arguments, one UV per
/// vertex: vertex (i, j) at `ρⱼ (cos iφ, −sin iφ)` (rulings turning clockwise, which makes the
/// triangles counter-clockwise like the outward-facing 3D ones).
pub fn cone_development(
    half_angle: f64,
    rho_min: f64,
    rho_max: f64,
    sector: f64,
    nu: usize,
    nv: usize,
) -> Vec<[f64; 2]> {
    if nu == 0 || nv == 0 {
        return Vec::new();
    }
    let phi = 2.0 * (half_angle.sin() * (sector / (2.0 * nu as f64)).sin()).asin();
    let dr = (rho_max - rho_min) / nv as f64;
    (0..(nu + 1) * (nv + 1))
        .map(|v| {
            let (i, j) = (v % (nu + 1), v / (nu + 1));
            let rho = rho_min + j as f64 * dr;
            let (s, c) = (i as f64 * phi).sin_cos();
            [rho * c, -rho * s]
        })
        .collect()
}

/// Length of the [`twisted_strip`].
pub const TWISTED_STRIP_LENGTH: f64 = 10.0;
/// Width of the [`twisted_strip`].
pub const TWISTED_STRIP_WIDTH: f64 = 1.0;

/// Twisted strip: a `L × W` strip (L = 10, W = 1) along the x axis, twisted about it by
/// `turns` full turns (a piece of helicoid): vertex (i, j) at `(x, w cos kx, w sin kx)` with
/// `x = i·L/n_along`, `w = −W/2 + j·W/n_across`, `k = 2π·turns/L`.
///
/// Known answers: not developable for `turns ≠ 0` (Gaussian curvature
/// `K = −k²/(1 + k²w²)²`), the straight strip for `turns = 0`; smooth area
/// `L·(h·sqrt(1 + k²h²) + asinh(kh)/k)` with `h = W/2` (→ `L·W` as k → 0), see
/// [`twisted_strip_area`]; the mesh area converges to it at second order as both steps are
/// refined (from above or below depending on the aspect of the cells).
pub fn twisted_strip(n_along: usize, n_across: usize, turns: f64) -> TriMesh {
    let k = 2.0 * PI * turns / TWISTED_STRIP_LENGTH;
    let dx = TWISTED_STRIP_LENGTH / n_along.max(1) as f64;
    let dw = TWISTED_STRIP_WIDTH / n_across.max(1) as f64;
    param_grid(n_along, n_across, |i, j| {
        let x = i as f64 * dx;
        let w = -0.5 * TWISTED_STRIP_WIDTH + j as f64 * dw;
        let (s, c) = (k * x).sin_cos();
        [x, w * c, w * s]
    })
}

/// Smooth area of the [`twisted_strip`] with `turns` turns (see there).
pub fn twisted_strip_area(turns: f64) -> f64 {
    let k = 2.0 * PI * turns / TWISTED_STRIP_LENGTH;
    let h = 0.5 * TWISTED_STRIP_WIDTH;
    if k.abs() < 1e-12 {
        return TWISTED_STRIP_LENGTH * TWISTED_STRIP_WIDTH;
    }
    let k = k.abs();
    TWISTED_STRIP_LENGTH * (h * (1.0 + k * k * h * h).sqrt() + (k * h).asinh() / k)
}

/// Half-width of the [`bumpy_disk_with_holes`] sheet (its "radius").
pub const BUMPY_HALF_WIDTH: f64 = 1.0;

/// Hole radius of [`bumpy_disk_with_holes`], as a fraction of the slot side.
const BUMPY_HOLE_RADIUS: f64 = 0.15;

/// Cells per side of the [`bumpy_disk_with_holes`] lattice for a vertex target.
fn bumpy_lattice_size(target_vertices: usize, holes: usize) -> usize {
    // Expected fraction of the lattice area removed by the holes.
    let kx = ((holes as f64).sqrt().ceil() as usize).max(1);
    let ky = holes.div_ceil(kx).max(1);
    let frac = holes as f64 * PI * (BUMPY_HOLE_RADIUS / kx.max(ky) as f64).powi(2);
    (((target_vertices as f64 / (1.0 - frac).max(0.5)).sqrt() - 1.0).round() as usize).max(1)
}

/// The largest number of holes that [`bumpy_disk_with_holes`] accepts for `target_vertices`
/// (1 at 1k vertices, 36 at 10k, 400 at 100k, 4096 at 1M), for callers that take the
/// hole count from a user.
pub fn bumpy_disk_max_holes(target_vertices: usize) -> usize {
    let fits = |holes: usize| {
        let n = bumpy_lattice_size(target_vertices, holes);
        holes_fit(n, n, holes)
    };
    let mut h = 0;
    while fits(h + 1) {
        h += 1;
    }
    h
}

/// Number of Gaussian bumps of [`bumpy_disk_with_holes`].
const BUMPS: usize = 6;

/// Benchmark sheet: a topological disk — the square `[−1, 1]²` (half-width 1, its "radius")
/// — lifted by a height field of 6 Gaussian bumps and dents `z = Σ Aₖ exp(−|p − cₖ|²/(2σₖ²))`
/// (|Aₖ| ∈ [0.06, 0.12], σₖ ∈ [0.25, 0.45], centres in `[−0.8, 0.8]²`: amplitude ≈ 10% of the
/// radius, mildly curved), triangulated as an `n × n` lattice with interior vertices jittered
/// in a disk of radius 0.25 cell (xy), and `holes` circular holes of radius `0.15·s` (slot
/// side `s`, as in [`flat_irregular`]). `n` is chosen so that the vertex count is close to
/// `target_vertices` (within a few % above 1000 vertices).
///
/// Known answer: `1 + holes` boundary loops, Euler characteristic `1 − holes`, every
/// triangle counter-clockwise seen from +z (its xy projection has positive area). O(n)
/// time, parallel (rayon; time: docs/benchmarks.md, "Other timings").
///
/// Panics if the holes do not fit (slots under 16 cells, e.g. many holes on a small mesh):
/// check against [`bumpy_disk_max_holes`] first.
pub fn bumpy_disk_with_holes(target_vertices: usize, holes: usize, seed: u64) -> TriMesh {
    let n = bumpy_lattice_size(target_vertices, holes);
    let hole_list = place_holes(n, n, holes, BUMPY_HOLE_RADIUS, seed);

    let mut rng = SplitMix64::new(seed ^ 0x6275_6D70_7321); // "bumps!"
    let bumps: Vec<[f64; 4]> = (0..BUMPS)
        .map(|_| {
            let cx = rng.range(-0.8, 0.8);
            let cy = rng.range(-0.8, 0.8);
            let sigma = rng.range(0.25, 0.45);
            let amp = rng.range(0.06, 0.12) * if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
            [cx, cy, -0.5 / (sigma * sigma), amp]
        })
        .collect();
    let h = 2.0 * BUMPY_HALF_WIDTH / n as f64;
    let jitter_seed = seed ^ 0x6A69_7474_6572; // "jitter"
    lattice_with_holes(n, n, &hole_list, |i, j| {
        let (mut x, mut y) = (
            i as f64 * h - BUMPY_HALF_WIDTH,
            j as f64 * h - BUMPY_HALF_WIDTH,
        );
        if i > 0 && i < n && j > 0 && j < n {
            let d = disk_jitter(jitter_seed, vid(n, i, j) as u64, 0.25);
            x += d[0] * h;
            y += d[1] * h;
        }
        let z = bumps
            .iter()
            .map(|&[cx, cy, e, a]| a * (e * ((x - cx) * (x - cx) + (y - cy) * (y - cy))).exp())
            .sum();
        [x, y, z]
    })
}

/// Spherical cap of radius `radius` around the north pole, polar angles `0..=polar_angle`
/// (radians, 0 < polar_angle < π), with `n_rings` rings: ring k (k = 1..=n) at polar angle
/// `k·polar_angle/n` carries `6k` equally spaced vertices, plus the pole: `1 + 3n(n + 1)`
/// vertices, `6n²` triangles, counter-clockwise seen from outside, one boundary loop of `6n`
/// edges.
///
/// Known answers: smooth area `2π R² (1 − cos polar_angle)`; Gaussian curvature `1/R²`
/// everywhere, so no flattening is isometric (strongly curved: expect stretch and, for
/// methods that allow it, folds).
pub fn spherical_cap(radius: f64, polar_angle: f64, n_rings: usize) -> TriMesh {
    assert!(
        polar_angle > 0.0 && polar_angle < PI,
        "spherical_cap: need 0 < polar_angle < π"
    );
    let n = n_rings.max(1);
    let mut positions = Vec::with_capacity(1 + 3 * n * (n + 1));
    positions.push([0.0, 0.0, radius]);
    for k in 1..=n {
        let (st, ct) = (k as f64 * polar_angle / n as f64).sin_cos();
        for m in 0..6 * k {
            let (sp, cp) = (2.0 * PI * m as f64 / (6 * k) as f64).sin_cos();
            positions.push([radius * st * cp, radius * st * sp, radius * ct]);
        }
    }
    // First index of ring k (ring 0 = the pole).
    let start = |k: usize| if k == 0 { 0 } else { 1 + 3 * (k - 1) * k };
    let mut triangles = Vec::with_capacity(6 * n * n);
    for m in 0..6 {
        triangles.push([0, (1 + m) as u32, (1 + (m + 1) % 6) as u32]);
    }
    for k in 1..n {
        // Zip ring k (inner, a = 6k vertices) with ring k + 1 (outer, b = 6k + 6) by azimuth.
        let (a, b) = (6 * k, 6 * (k + 1));
        let (sa, sb) = (start(k), start(k + 1));
        let (mut i, mut j) = (0usize, 0usize);
        while i < a || j < b {
            // Compare the azimuths of the next inner and outer vertices: (i+1)/a vs (j+1)/b.
            let take_inner = j == b || (i < a && (i + 1) * b < (j + 1) * a);
            let (ai, bj) = ((sa + i % a) as u32, (sb + j % b) as u32);
            if take_inner {
                triangles.push([ai, bj, (sa + (i + 1) % a) as u32]);
                i += 1;
            } else {
                triangles.push([ai, bj, (sb + (j + 1) % b) as u32]);
                j += 1;
            }
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// Unit hemisphere (`spherical_cap(1.0, π/2, n_rings)`): open, strongly curved, boundary on
/// the equator; smooth area 2π.
pub fn hemisphere(n_rings: usize) -> TriMesh {
    spherical_cap(1.0, 0.5 * PI, n_rings)
}

/// A tube of radius 1 and length `length` around the z axis, welded around: an annulus whose
/// uniform Tutte embedding shrinks the far end by about e^(−2π·length/circumference) per unit.
pub fn open_tube(n_around: usize, n_along: usize, length: f64) -> TriMesh {
    let mut positions = Vec::new();
    for k in 0..=n_along {
        for j in 0..n_around {
            let a = std::f64::consts::TAU * j as f64 / n_around as f64;
            positions.push([a.cos(), a.sin(), length * k as f64 / n_along as f64]);
        }
    }
    let id = |k: usize, j: usize| (k * n_around + j % n_around) as u32;
    let mut triangles = Vec::new();
    for k in 0..n_along {
        for j in 0..n_around {
            triangles.push([id(k, j), id(k, j + 1), id(k + 1, j + 1)]);
            triangles.push([id(k, j), id(k + 1, j + 1), id(k + 1, j)]);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// Closed torus: tube radius `minor` around a circle of radius `major` in the plane z = 0,
/// `nu` vertices around the big circle and `nv` around the tube (`nu, nv ≥ 3`), each quad
/// split along one diagonal; outward normals. Vertex (i, j) has index `j·nu + i` and sits at
/// angle 2πi/nu around z and 2πj/nv around the tube, j = 0 on the outer equator.
///
/// Known answers: genus 1, no boundary, χ = 0 (V = nu·nv, E = 3·nu·nv, F = 2·nu·nv); smooth
/// area 4π²·major·minor. No planar map of it is fold-free without a cut.
pub fn torus(major: f64, minor: f64, nu: usize, nv: usize) -> TriMesh {
    assert!(nu >= 3 && nv >= 3, "torus: need nu, nv >= 3");
    let positions = (0..nu * nv)
        .map(|v| {
            let (i, j) = (v % nu, v / nu);
            let (su, cu) = (2.0 * PI * i as f64 / nu as f64).sin_cos();
            let (sv, cv) = (2.0 * PI * j as f64 / nv as f64).sin_cos();
            let r = major + minor * cv;
            [r * cu, r * su, minor * sv]
        })
        .collect();
    let id = |i: usize, j: usize| ((j % nv) * nu + i % nu) as u32;
    let triangles = (0..nv)
        .flat_map(|j| {
            (0..nu).flat_map(move |i| {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                [[a, b, c], [a, c, d]]
            })
        })
        .collect();
    TriMesh {
        positions,
        triangles,
    }
}

/// The regular octahedron with vertices ±eₓ, ±e_y, ±e_z (6 vertices, 8 triangles, closed,
/// outward-facing counter-clockwise triangles).
pub fn octahedron() -> TriMesh {
    TriMesh {
        positions: vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        triangles: vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ],
    }
}

/// Closed UV sphere of radius `radius`: two poles and `n_rings − 1` rings of `n_around`
/// vertices (`n_around ≥ 3`, `n_rings ≥ 2`), outward normals.
///
/// Known answers: genus 0, no boundary, V = 2 + n_around·(n_rings − 1),
/// F = 2·n_around·(n_rings − 1); smooth area 4π·radius².
pub fn uv_sphere(radius: f64, n_around: usize, n_rings: usize) -> TriMesh {
    assert!(
        n_around >= 3 && n_rings >= 2,
        "uv_sphere: need n_around >= 3, n_rings >= 2"
    );
    let mut positions = vec![[0.0, 0.0, radius]];
    for k in 1..n_rings {
        let (st, ct) = (PI * k as f64 / n_rings as f64).sin_cos();
        for m in 0..n_around {
            let (sp, cp) = (2.0 * PI * m as f64 / n_around as f64).sin_cos();
            positions.push([radius * st * cp, radius * st * sp, radius * ct]);
        }
    }
    let south = positions.len() as u32;
    positions.push([0.0, 0.0, -radius]);
    let ring = |k: usize, m: usize| (1 + (k - 1) * n_around + m % n_around) as u32;
    let mut triangles = Vec::with_capacity(2 * n_around * (n_rings - 1));
    for m in 0..n_around {
        triangles.push([0, ring(1, m), ring(1, m + 1)]);
        triangles.push([south, ring(n_rings - 1, m + 1), ring(n_rings - 1, m)]);
    }
    for k in 1..n_rings - 1 {
        for m in 0..n_around {
            let (a, b) = (ring(k, m), ring(k, m + 1));
            let (c, d) = (ring(k + 1, m), ring(k + 1, m + 1));
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{cross3, dot3, sub3};
    use crate::metrics;
    use std::collections::HashMap;

    fn normal(m: &TriMesh, t: usize) -> [f64; 3] {
        let [a, b, c] = m.corners(t);
        cross3(sub3(b, a), sub3(c, a))
    }
    fn centroid(m: &TriMesh, t: usize) -> [f64; 3] {
        let [a, b, c] = m.corners(t);
        [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ]
    }
    fn area(m: &TriMesh) -> f64 {
        (0..m.n_triangles())
            .map(|t| 0.5 * dot3(normal(m, t), normal(m, t)).sqrt())
            .sum()
    }
    /// Twice the signed area of the xy projection of triangle t.
    fn xy_area2(m: &TriMesh, t: usize) -> f64 {
        normal(m, t)[2]
    }

    /// Structure of a mesh: checks it is an oriented edge-manifold with no pinched vertex
    /// and no unreferenced vertex, and returns (boundary edges, boundary loops, χ).
    fn structure(m: &TriMesh) -> (usize, usize, i64) {
        let mut half: HashMap<(u32, u32), usize> = HashMap::new();
        let mut used = vec![false; m.n_vertices()];
        for t in &m.triangles {
            assert!(
                t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
                "repeated vertex in {t:?}"
            );
            for k in 0..3 {
                used[t[k] as usize] = true;
                let e = (t[k], t[(k + 1) % 3]);
                *half.entry(e).or_default() += 1;
            }
        }
        assert!(used.iter().all(|&u| u), "unreferenced vertex");
        assert!(
            half.values().all(|&c| c == 1),
            "a directed edge is used twice (non-manifold or misoriented)"
        );
        // Boundary half-edges: no twin. Each boundary vertex must start exactly one.
        let mut next: HashMap<u32, u32> = HashMap::new();
        for &(a, b) in half.keys() {
            if !half.contains_key(&(b, a)) {
                assert!(next.insert(a, b).is_none(), "pinched vertex {a}");
            }
        }
        let n_boundary = next.len();
        let mut seen: HashMap<u32, bool> = HashMap::new();
        let mut loops = 0;
        let mut starts: Vec<u32> = next.keys().copied().collect();
        starts.sort_unstable();
        for s in starts {
            if seen.contains_key(&s) {
                continue;
            }
            loops += 1;
            let mut v = s;
            loop {
                seen.insert(v, true);
                v = next[&v];
                if v == s {
                    break;
                }
                assert!(!seen.contains_key(&v), "boundary walk re-enters a loop");
            }
        }
        let n_edges = (half.len() + n_boundary) / 2;
        let chi = m.n_vertices() as i64 - n_edges as i64 + m.n_triangles() as i64;
        (n_boundary, loops, chi)
    }

    #[test]
    fn grid_counts_orientation_structure() {
        let m = grid(4, 3, 2.0, 1.5);
        assert_eq!(m.n_vertices(), 20);
        assert_eq!(m.n_triangles(), 24);
        assert!((0..m.n_triangles()).all(|t| xy_area2(&m, t) > 0.0));
        assert!(m.positions.iter().all(|p| p[2] == 0.0));
        assert!((area(&m) - 3.0).abs() < 1e-12);
        assert_eq!(m.positions[vid(4, 4, 3) as usize], [2.0, 1.5, 0.0]);
        assert_eq!(structure(&m), (14, 1, 1));
        assert_eq!(grid(0, 5, 1.0, 1.0), TriMesh::default());
    }

    #[test]
    fn grid_alternates_diagonals() {
        let m = grid(2, 1, 2.0, 1.0);
        // Quad (0, 0): diagonal 0–4; quad (1, 0): diagonal 2–4.
        assert_eq!(
            m.triangles,
            vec![[0, 1, 4], [0, 4, 3], [1, 2, 4], [2, 5, 4]]
        );
    }

    #[test]
    fn flat_irregular_without_holes() {
        let (nx, ny) = (30, 20);
        let m = flat_irregular(nx, ny, 0, 3);
        assert_eq!(m.n_vertices(), 31 * 21);
        assert_eq!(m.n_triangles(), 2 * 30 * 20);
        let h = 1.0 / 30.0;
        let min2 = (0..m.n_triangles())
            .map(|t| xy_area2(&m, t))
            .fold(f64::INFINITY, f64::min);
        assert!(min2 > 0.146 * h * h, "min twice area {min2}");
        assert!(m.positions.iter().all(|p| p[2] == 0.0));
        // Straight boundary, so the area is exactly the rectangle's.
        assert!((area(&m) - 1.0 * 20.0 / 30.0).abs() < 1e-12);
        assert_eq!(structure(&m).1, 1);
        // Interior vertices did move.
        assert_ne!(m.positions[vid(nx, 5, 5) as usize], [5.0 * h, 5.0 * h, 0.0]);
    }

    #[test]
    fn flat_irregular_with_holes_has_one_loop_per_hole() {
        for seed in 0..12u64 {
            for holes in [1usize, 2, 3, 5, 8] {
                let m = flat_irregular(90, 70, holes, seed);
                let (_, loops, chi) = structure(&m);
                assert_eq!(loops, 1 + holes, "seed {seed} holes {holes}");
                assert_eq!(chi, 1 - holes as i64);
                assert!((0..m.n_triangles()).all(|t| xy_area2(&m, t) > 0.0));
                assert!(m.n_triangles() < 2 * 90 * 70);
            }
        }
    }

    #[test]
    fn flat_irregular_is_deterministic() {
        assert_eq!(flat_irregular(40, 40, 3, 9), flat_irregular(40, 40, 3, 9));
        assert_ne!(flat_irregular(40, 40, 3, 9), flat_irregular(40, 40, 3, 10));
    }

    #[test]
    #[should_panic(expected = "holes need slots")]
    fn flat_irregular_rejects_holes_that_do_not_fit() {
        flat_irregular(20, 20, 4, 0);
    }

    /// Every disk position and radius (≥ 2 cells) gives one clean hole on the lattice.
    #[test]
    fn lattice_holes_never_pinch() {
        let mut r = 2.0;
        while r < 8.0 {
            for a in 0..6 {
                for b in 0..6 {
                    let hole = Hole {
                        ci: 12.0 + a as f64 / 6.0,
                        cj: 12.0 + b as f64 / 6.0,
                        r,
                    };
                    let m = lattice_with_holes(24, 24, &[hole], |i, j| [i as f64, j as f64, 0.0]);
                    let (_, loops, chi) = structure(&m);
                    assert_eq!((loops, chi), (2, 0), "hole {hole:?}");
                }
            }
            r += 0.23;
        }
    }

    #[test]
    fn cylinder_matches_its_development() {
        let (r, ang, h, nu, nv) = (2.0, 2.5, 3.0, 24, 9);
        let m = cylinder_patch(r, ang, h, nu, nv);
        assert_eq!(m.n_vertices(), 25 * 10);
        assert_eq!(m.n_triangles(), 2 * 24 * 9);
        for t in 0..m.n_triangles() {
            let c = centroid(&m, t);
            assert!(
                dot3(normal(&m, t), [c[0], c[1], 0.0]) > 0.0,
                "normal points inward"
            );
        }
        let uv = cylinder_development(r, ang, h, nu, nv);
        for tri in &m.triangles {
            for k in 0..3 {
                let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                let d3 = dot3(
                    sub3(m.positions[a], m.positions[b]),
                    sub3(m.positions[a], m.positions[b]),
                )
                .sqrt();
                let d2 = ((uv[a][0] - uv[b][0]).powi(2) + (uv[a][1] - uv[b][1]).powi(2)).sqrt();
                assert!((d3 - d2).abs() < 1e-12, "edge {a}-{b}: {d3} vs {d2}");
            }
        }
        let d = metrics::distortion(&m.positions, &m.triangles, &uv, &m.triangles);
        assert!(
            (d.l2 - 1.0).abs() < 1e-12 && (d.linf - 1.0).abs() < 1e-12,
            "{d:?}"
        );
        assert_eq!((d.flipped, d.zero_area), (0, 0));
        // The developed rectangle: chord width → arc width angle·r as nu grows.
        let width = uv[nu][0];
        assert!((width - ang * r).abs() < ang * r * (ang / nu as f64).powi(2) / 24.0 * 1.01);
        assert_eq!(structure(&m).1, 1);
    }

    #[test]
    fn cone_matches_its_development() {
        let (al, r0, r1, sec, nu, nv) = (0.6, 0.5, 2.0, 4.0, 30, 8);
        let m = cone_patch(al, r0, r1, sec, nu, nv);
        assert_eq!(m.n_vertices(), 31 * 9);
        for t in 0..m.n_triangles() {
            let c = centroid(&m, t);
            assert!(
                dot3(normal(&m, t), [c[0], c[1], 0.0]) > 0.0,
                "normal points inward"
            );
        }
        let uv = cone_development(al, r0, r1, sec, nu, nv);
        let d = metrics::distortion(&m.positions, &m.triangles, &uv, &m.triangles);
        assert!(
            (d.l2 - 1.0).abs() < 1e-12 && (d.linf - 1.0).abs() < 1e-12,
            "{d:?}"
        );
        assert_eq!((d.flipped, d.zero_area), (0, 0));
        assert!(d.angle_distortion_deg < 1e-9);
        // Mesh development opening ≈ sector·sin α.
        let last = uv[nu];
        let opening = (-last[1]).atan2(last[0]);
        assert!((opening - sec * al.sin()).abs() < 1e-2, "{opening}");
        assert_eq!(structure(&m).1, 1);
    }

    #[test]
    fn twisted_strip_area_and_structure() {
        let flat = twisted_strip(20, 4, 0.0);
        assert!((area(&flat) - 10.0).abs() < 1e-12);
        let m = twisted_strip(400, 40, 1.0);
        assert_eq!(m.n_vertices(), 401 * 41);
        assert_eq!(m.n_triangles(), 2 * 400 * 40);
        let (a, exact) = (area(&m), twisted_strip_area(1.0));
        assert!((a - exact).abs() / exact < 1e-4, "{a} vs {exact}");
        // Second-order convergence: halving both steps divides the error by about 4.
        let coarse = area(&twisted_strip(200, 20, 1.0));
        assert!((coarse - exact).abs() > 3.0 * (a - exact).abs());
        assert!(exact > 10.0);
        assert_eq!(structure(&m), (2 * 400 + 2 * 40, 1, 1));
    }

    #[test]
    fn hemisphere_counts_orientation_area() {
        let n = 12;
        let m = hemisphere(n);
        assert_eq!(m.n_vertices(), 1 + 3 * n * (n + 1));
        assert_eq!(m.n_triangles(), 6 * n * n);
        for t in 0..m.n_triangles() {
            assert!(
                dot3(normal(&m, t), centroid(&m, t)) > 0.0,
                "triangle {t} faces inward"
            );
        }
        assert_eq!(structure(&m), (6 * n, 1, 1));
        let a = area(&m);
        assert!(a < 2.0 * PI && a > 0.99 * 2.0 * PI, "{a}");
        let cap = spherical_cap(2.0, PI / 3.0, 10);
        let exact = 2.0 * PI * 4.0 * (1.0 - 0.5);
        assert!((area(&cap) - exact).abs() / exact < 1e-2);
        assert_eq!(structure(&cap).1, 1);
    }

    #[test]
    fn bumpy_disk_counts_structure_orientation() {
        for (target, holes) in [(10_000usize, 0usize), (10_000, 5), (100_000, 12)] {
            let m = bumpy_disk_with_holes(target, holes, 42);
            let rel = (m.n_vertices() as f64 - target as f64).abs() / target as f64;
            assert!(
                rel < 0.05,
                "{} vertices for target {target}",
                m.n_vertices()
            );
            let (_, loops, chi) = structure(&m);
            assert_eq!((loops, chi), (1 + holes, 1 - holes as i64));
            assert!((0..m.n_triangles()).all(|t| xy_area2(&m, t) > 0.0));
            let zmax = m.positions.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
            assert!(zmax > 0.03 && zmax < 0.5, "zmax {zmax}");
            assert!(
                m.positions
                    .iter()
                    .all(|p| p[0].abs() <= 1.0 && p[1].abs() <= 1.0)
            );
        }
        assert_eq!(
            bumpy_disk_with_holes(5000, 3, 1),
            bumpy_disk_with_holes(5000, 3, 1)
        );
        assert_ne!(
            bumpy_disk_with_holes(5000, 3, 1),
            bumpy_disk_with_holes(5000, 3, 2)
        );
    }

    #[test]
    fn bumpy_disk_max_holes_is_the_limit() {
        for target in [300usize, 5_000, 40_000] {
            let max = bumpy_disk_max_holes(target);
            let m = bumpy_disk_with_holes(target, max, 3);
            assert_eq!(structure(&m).1, 1 + max);
            let n = bumpy_lattice_size(target, max + 1);
            assert!(!holes_fit(n, n, max + 1), "{} holes fit {target}", max + 1);
        }
        for target in [1_000usize, 10_000, 100_000, 1_000_000] {
            println!(
                "bumpy_disk_max_holes({target}) = {}",
                bumpy_disk_max_holes(target)
            );
        }
    }

    #[test]
    #[should_panic(expected = "holes need slots")]
    fn bumpy_disk_rejects_holes_that_do_not_fit() {
        bumpy_disk_with_holes(5_000, bumpy_disk_max_holes(5_000) + 1, 0);
    }

    /// `cargo test -p alof --release --lib shapes::tests::bumpy_disk_timing -- --ignored --nocapture`
    #[test]
    #[ignore = "timing, run in release"]
    fn bumpy_disk_timing() {
        for target in [10_000usize, 100_000, 1_000_000, 4_000_000] {
            let t0 = std::time::Instant::now();
            let m = bumpy_disk_with_holes(target, 9, 7);
            let dt = t0.elapsed();
            println!(
                "bumpy_disk_with_holes({target}, 9): {} V, {} T in {dt:?}",
                m.n_vertices(),
                m.n_triangles()
            );
            if target == 1_000_000 && !cfg!(debug_assertions) {
                assert!(dt.as_secs_f64() < 1.0);
            }
        }
    }
}
