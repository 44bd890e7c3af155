//! The score of any UV map over a polygon mesh (what `alof metrics` prints, and what the
//! benchmarks compare peers with): distortion, overlaps, charts, mirrored charts.
//!
//! Faces are fan-triangulated (corner 0 with corners k, k+1), in 3D and in UV alike, and
//! evaluated per face corner: a face corner's UV is `uv[face_uv_index]`, so maps with seams
//! (a vertex with different UVs in different faces) are scored as they are. The distortion
//! figures are [`super::distortion`] over (positions, triangles, UVs, UV triangles);
//! degenerate 3D triangles are skipped by it, as documented there. The overlap check and the
//! chart count ([`super::overlaps`], [`super::uv_charts`]) run on the UV triangles after
//! [`super::weld_uv_seams`]: UV entries that are the same point of the same 3D vertex count as
//! one UV vertex, whatever number of `vt` lines the exporter wrote. Charts whose total signed
//! UV area is negative are reported as mirrored ([`super::mirrored_charts`]): their triangles
//! count as flipped, though such a chart is a one-to-one map.

use std::time::{Duration, Instant};

use alof_io::{RawMesh, UvLayer};

use super::{
    Distortion, OverlapReport, distortion, mirrored_charts, overlaps, uv_chart_labels,
    weld_uv_seams,
};

/// Everything `alof metrics` measures on one UV map.
#[derive(Clone, Debug)]
pub struct UvMapScore {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Faces as stored.
    pub faces: usize,
    /// Triangles after fan triangulation.
    pub triangles: usize,
    /// UV points.
    pub uv_points: usize,
    /// Distortion figures (definitions in [`super`]).
    pub distortion: Distortion,
    /// Overlap check (definitions in [`super::overlaps`]).
    pub overlap: OverlapReport,
    /// UV charts: connected components of the (welded) UV triangles.
    pub charts: usize,
    /// Mirrored charts (negative total signed UV area; [`super::mirrored_charts`]).
    pub mirrored_charts: usize,
    /// Triangles in the mirrored charts.
    pub mirrored_triangles: usize,
    /// Time of the distortion figures.
    pub time_distortion: Duration,
    /// Time of seam welding, overlap check and chart count.
    pub time_overlap: Duration,
}

/// The fan triangulation of a polygon mesh and its UV layer ([`fan_triangles`]): the two
/// lists have one entry per triangle, in the same order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FanTriangles {
    /// The triangles as vertex indices (into the mesh's positions).
    pub triangles: Vec<[u32; 3]>,
    /// The same triangles as UV indices (into the layer's `uv`).
    pub uv_triangles: Vec<[u32; 3]>,
}

/// Fan-triangulates every face, in 3D and in UV alike: face `f` with corners c₀…c_{k−1}
/// gives (c₀, c_j, c_{j+1}) for j = 1…k−2, the faces in order.
pub fn fan_triangles(raw: &RawMesh, layer: &UvLayer) -> FanTriangles {
    let n = raw.face_indices.len().saturating_sub(2 * raw.n_faces());
    let mut tris = Vec::with_capacity(n);
    let mut uv_tris = Vec::with_capacity(n);
    for f in 0..raw.n_faces() {
        let (s, e) = (raw.face_offsets[f], raw.face_offsets[f + 1]);
        let v = &raw.face_indices[s..e];
        let t = &layer.face_uv_indices[s..e];
        for j in 1..v.len() - 1 {
            tris.push([v[0], v[j], v[j + 1]]);
            uv_tris.push([t[0], t[j], t[j + 1]]);
        }
    }
    FanTriangles {
        triangles: tris,
        uv_triangles: uv_tris,
    }
}

/// Scores the UV map `layer` of `raw` (see the module documentation).
pub fn score(raw: &RawMesh, layer: &UvLayer) -> UvMapScore {
    let FanTriangles {
        triangles: tris,
        uv_triangles: uv_tris,
    } = fan_triangles(raw, layer);
    let start = Instant::now();
    let distortion = distortion(&raw.positions, &tris, &layer.uv, &uv_tris);
    let time_distortion = start.elapsed();
    let start = Instant::now();
    let welded = weld_uv_seams(&tris, &layer.uv, &uv_tris);
    let overlap = overlaps(&layer.uv, &welded);
    let charts = uv_chart_labels(&welded);
    let mirrored = mirrored_charts(&layer.uv, &welded, charts.count, &charts.labels);
    let (mirrored_charts, mirrored_triangles) = (mirrored.charts, mirrored.triangles);
    let time_overlap = start.elapsed();
    UvMapScore {
        vertices: raw.positions.len(),
        faces: raw.n_faces(),
        triangles: tris.len(),
        uv_points: layer.uv.len(),
        distortion,
        overlap,
        charts: charts.count,
        mirrored_charts,
        mirrored_triangles,
        time_distortion,
        time_overlap,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_are_fan_triangulated_in_3d_and_uv_alike() {
        let raw = RawMesh {
            positions: vec![[0.0; 3]; 5],
            face_offsets: vec![0, 4, 7],
            face_indices: vec![0, 1, 2, 3, 1, 4, 2],
        };
        let layer = UvLayer {
            uv: vec![[0.0; 2]; 7],
            face_uv_indices: vec![10, 11, 12, 13, 14, 15, 16],
        };
        let fan = fan_triangles(&raw, &layer);
        assert_eq!(fan.triangles, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
        assert_eq!(
            fan.uv_triangles,
            vec![[10, 11, 12], [10, 12, 13], [14, 15, 16]]
        );
    }
}
