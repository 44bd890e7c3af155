//! The cleaned mesh as charts: split into connected components, each cut where the seam
//! policy says so ([`super::seams`]) and flattened. Both the free pipeline
//! ([`super::parameterize`]) and the constrained one ([`crate::constraints::Parameterizer`])
//! start from these charts.

use std::time::Instant;

use super::chart::flatten_chart;
use super::seams::{Piece, flatten_component};
use super::{ChartReport, Options, SkippedComponent, Timings};
use crate::Error;
use crate::cut::CutMode;
use crate::mesh::{CleanMesh, Component, TriMesh, split_components};
use crate::refine::RefinePath;

/// The charts of a cleaned mesh, and that mesh cut along their seams.
#[derive(Debug)]
pub(crate) struct Charts {
    /// The cleaned mesh cut along the seams: a vertex on a seam is one vertex per side, with
    /// `vertex_origin` still mapping every vertex to its input vertex (non-decreasing).
    pub mesh: CleanMesh,
    /// The parameterized charts, in component order.
    pub charts: Vec<Piece>,
    /// For each triangle of `mesh`: whether a chart holds it (false: skipped closed component).
    pub triangle_has_uv: Vec<bool>,
    /// Closed components dropped (only with [`Options::skip_closed`]).
    pub skipped_closed: Vec<SkippedComponent>,
    /// Time per stage, all charts.
    pub timings: Timings,
    /// Vertices added by cutting seams.
    pub seam_vertices: usize,
}

/// Splits `cleaned` into components and flattens each as one or more charts (cut by the seam
/// policy unless `options.raw` or [`CutMode::Off`]); keeps each chart's B when `keep_b`. The
/// charts' `vertices` and `triangles` are then numbers of [`Charts::mesh`].
///
/// # Errors
/// A closed component is [`Error::ClosedComponent`] (with its index among all components)
/// unless `options.skip_closed`; [`Error::EmptyMesh`] when every component was skipped;
/// [`Error::DegenerateChart`] where a refined chart still folds or has zero-area triangles;
/// the errors of the flattening.
pub(crate) fn build_charts(
    cleaned: CleanMesh,
    options: &Options,
    keep_b: bool,
) -> Result<Charts, Error> {
    let mut timings = Timings::default();
    let s = Instant::now();
    let components = split_components(&cleaned.mesh);
    timings.clean += s.elapsed();
    let mut pieces: Vec<Piece> = Vec::new();
    let mut piece_component = Vec::new();
    let mut skipped_closed = Vec::new();
    for (index, comp) in components.iter().enumerate() {
        let result = if options.raw || options.cut == CutMode::Off {
            flatten_chart(&comp.mesh, options, keep_b)
                .map(|flat| vec![Piece::whole(&comp.mesh, flat)])
        } else {
            flatten_component(&comp.mesh, options, keep_b, None)
        };
        match result {
            Ok(comp_pieces) => {
                for piece in &comp_pieces {
                    check_valid(index, &piece.flat.report)?;
                }
                for mut piece in comp_pieces {
                    timings.add(&piece.flat.timings);
                    piece.flat.report.component = index;
                    pieces.push(piece);
                    piece_component.push(index);
                }
            }
            Err(Error::ClosedComponent {
                n_vertices,
                n_triangles,
                ..
            }) => {
                if options.skip_closed {
                    skipped_closed.push(SkippedComponent {
                        component: index,
                        n_vertices,
                        n_triangles,
                    });
                } else {
                    return Err(Error::ClosedComponent {
                        component: index,
                        n_vertices,
                        n_triangles,
                    });
                }
            }
            Err(e) => return Err(e),
        }
    }
    if pieces.is_empty() {
        return Err(Error::EmptyMesh(format!(
            "all {} components are closed and were skipped",
            components.len()
        )));
    }
    let s = Instant::now();
    let cleaned_vertices = cleaned.mesh.n_vertices();
    let (mesh, triangle_has_uv) =
        assemble_charts(cleaned, &components, &mut pieces, &piece_component);
    let seam_vertices = mesh.mesh.n_vertices() - cleaned_vertices;
    timings.normalize += s.elapsed();
    Ok(Charts {
        mesh,
        charts: pieces,
        triangle_has_uv,
        skipped_closed,
        timings,
        seam_vertices,
    })
}

/// Fails with [`Error::DegenerateChart`] where the refinement ran and the chart's map still
/// has flipped or zero-area triangles (with the refinement off, or `raw`, the paper's map is
/// what was asked for, and it is written as it is).
pub(crate) fn check_valid(component: usize, report: &ChartReport) -> Result<(), Error> {
    let Some(refine) = report.refine.as_ref().filter(|r| r.path != RefinePath::Off) else {
        return Ok(());
    };
    let d = &report.distortion;
    if d.flipped == 0 && d.zero_area == 0 {
        return Ok(());
    }
    Err(Error::DegenerateChart {
        component,
        n_vertices: report.n_vertices,
        n_triangles: report.n_triangles,
        flipped: d.flipped,
        zero_area: d.zero_area,
        why: refine
            .failure
            .clone()
            .unwrap_or_else(|| format!("refinement path {:?}", refine.path)),
    })
}

/// The cleaned mesh with the charts' cuts applied: a vertex of the cleaned mesh becomes one
/// vertex per chart vertex copied from it (one, where nothing was cut; kept once in a skipped
/// component). The new vertices are numbered by cleaned vertex, so `vertex_origin` stays
/// non-decreasing and, with no cut, the mesh is unchanged. Triangles keep their numbers.
/// Renumbers each piece's `vertices` and `triangles` into the returned mesh; returns the
/// mesh and which triangles have UVs.
pub(crate) fn assemble_charts(
    cleaned: CleanMesh,
    components: &[Component],
    pieces: &mut [Piece],
    piece_component: &[usize],
) -> (CleanMesh, Vec<bool>) {
    let n_v = cleaned.mesh.n_vertices();
    // (cleaned vertex, piece, local vertex); piece = u32::MAX for vertices in no chart.
    let mut copies: Vec<(u32, u32, u32)> = Vec::with_capacity(n_v);
    let mut charted = vec![false; n_v];
    for (p, piece) in pieces.iter().enumerate() {
        let comp = &components[piece_component[p]];
        for (local, &cv) in piece.vertices.iter().enumerate() {
            let v = comp.vertices[cv as usize];
            charted[v as usize] = true;
            copies.push((v, p as u32, local as u32));
        }
    }
    copies.extend(
        (0..n_v as u32)
            .filter(|&v| !charted[v as usize])
            .map(|v| (v, u32::MAX, 0)),
    );
    copies.sort_unstable();
    // New id of each piece's local vertex and of each uncharted vertex.
    let mut new_of_local: Vec<Vec<u32>> =
        pieces.iter().map(|p| vec![0; p.vertices.len()]).collect();
    let mut new_of_uncharted = vec![u32::MAX; n_v];
    let mut positions = Vec::with_capacity(copies.len());
    let mut vertex_origin = Vec::with_capacity(copies.len());
    for (id, &(v, p, local)) in copies.iter().enumerate() {
        positions.push(cleaned.mesh.positions[v as usize]);
        vertex_origin.push(cleaned.vertex_origin[v as usize]);
        if p == u32::MAX {
            new_of_uncharted[v as usize] = id as u32;
        } else {
            new_of_local[p as usize][local as usize] = id as u32;
        }
    }
    let mut triangles: Vec<[u32; 3]> = cleaned
        .mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| new_of_uncharted[v as usize]))
        .collect();
    let mut triangle_has_uv = vec![false; triangles.len()];
    for ((p, piece), new_ids) in pieces.iter_mut().enumerate().zip(new_of_local) {
        let comp = &components[piece_component[p]];
        for (local_t, ct) in piece.triangles.iter_mut().enumerate() {
            let t = comp.triangles[*ct as usize] as usize;
            triangles[t] = piece.mesh.triangles[local_t].map(|v| new_ids[v as usize]);
            triangle_has_uv[t] = true;
            *ct = t as u32;
        }
        piece.vertices = new_ids;
    }
    let mesh = TriMesh {
        positions,
        triangles,
    };
    (
        CleanMesh {
            mesh,
            vertex_origin,
            ..cleaned
        },
        triangle_has_uv,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::spherical_cap;

    #[test]
    fn a_refined_chart_that_still_folds_is_an_error_naming_its_component() {
        let mesh = spherical_cap(1.0, 1.0, 8);
        let flat = flatten_chart(&mesh, &Options::default(), false).unwrap();
        let mut report = flat.report;
        assert!(check_valid(3, &report).is_ok());
        report.distortion.flipped = 2;
        report.distortion.zero_area = 1;
        let err = check_valid(3, &report).unwrap_err().to_string();
        assert!(err.starts_with("component 3 ("), "{err}");
        assert!(err.contains("2 flipped and 1 zero-area"), "{err}");
        // The paper's map, asked for as it is, is written with its folds.
        report.refine.as_mut().unwrap().path = RefinePath::Off;
        assert!(check_valid(3, &report).is_ok());
        report.refine = None;
        assert!(check_valid(3, &report).is_ok());
    }
}
