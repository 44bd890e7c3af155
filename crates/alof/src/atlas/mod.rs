//! A texture atlas of any mesh: charts cut where the flattening would stretch too much, each
//! flattened by the paper's method and refined (fold-free and overlap-free), then packed at
//! one texel density onto a texel grid with padding (`layout::pack_texels`, re-exported as [`crate::TexelOptions`] and its kin).
//!
//! clean (non-manifold edges cut apart, pinched vertices split, zero-area and duplicate
//! faces dropped: [`crate::mesh::clean`]) → components → per component: splits along creases
//! while a part is closed, has handles, or its paper map stretches more than
//! [`AtlasOptions::max_stretch`] (`atlas/charts.rs`) → each part flattened as `alof flatten` does
//! (the seam policy of [`crate::parameterize`]) → charts that fill their box poorly cut along
//! lines of their maps (`atlas/compact.rs`) → charts in surface units packed, UVs in [0, 1]² →
//! metrics.
//!
//! Where [`crate::parameterize`] makes one chart per component (the paper's job, seams only
//! where a component must be opened), [`atlas`] makes as many as the stretch bound asks for.

mod charts;
mod compact;
mod merge;
mod segment;

pub use charts::{
    MAX_PAIR_SPLIT_TRIANGLES, MAX_SPLIT_DEPTH, MIN_LINF_SPLIT_TRIANGLES, MIN_SPLIT_TRIANGLES,
};
pub use compact::{
    CUTS_PER_DIRECTION, DIRECTIONS, GOOD_FILL, MAX_PIECES_PER_CHART, MIN_GAIN, MIN_PIECE_TRIANGLES,
    SEAM_WEIGHT,
};
pub use merge::{MAX_ATTEMPTS_PER_CHART, MAX_MERGED_TRIANGLES, MERGE_BATCH, PAPER_EXCESS_FACTOR};
pub use segment::{LLOYD_ITERATIONS, SMOOTHING_ROUNDS, split_by_normals};

use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::Error;
use crate::cut::graph::EdgeGraph;
use crate::io::RawMesh;
use crate::layout::{PaddingCheck, TexelOptions, TexelPacking, check_texel_padding, pack_texels};
use crate::mesh::{CleanMesh, CleanOptions, clean, split_components};
use crate::pipeline::{
    ChartReport, Options, Parameterization, Timings, assemble_charts, check_valid, map_figures,
    place_chart_uvs,
};

/// Options of [`atlas`], every field with its default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct AtlasOptions {
    /// How each chart is flattened (default: [`Options::default`] with non-manifold edges cut
    /// apart; its `uv_scale`, `chart_gap`, `skip_closed` and `cut` are not used: every
    /// component is charted, the seam policy always runs and the packing places the charts).
    pub flatten: Options,
    /// A part whose paper map (aspect-corrected, before refinement) has a larger Sander L²
    /// stretch is split, unless its refined map passes (tested up to 20,000 triangles; see
    /// `atlas/charts.rs`) (default 1.03; ≥ 1, where 1 asks for developable charts).
    pub max_stretch: f64,
    /// A part whose paper map fails and whose refined map has a larger Sander L∞ stretch is
    /// split, down to [`MIN_SPLIT_TRIANGLES`] (default 2.5; a part whose paper map passes is
    /// not tested for L∞).
    pub max_stretch_inf: f64,
    /// The packing: atlas resolution (default 1024 texels), padding (default 2 texels) and
    /// texel density (default: the largest that fits).
    pub packing: TexelOptions,
    /// Merge adjacent charts after the splits where their union passes the bounds
    /// (`atlas/merge.rs`; default true).
    pub merge: bool,
    /// Cut charts that fill their bounding rectangle poorly into pieces that pack denser,
    /// keeping their UVs (`atlas/compact.rs`; default true). A piece's report keeps its
    /// chart's solve figures (eigenvalues, refinement) and has its own sizes, loops,
    /// distortion and overlap check.
    pub compact: bool,
    /// The price of a packing cut's seam against the atlas room it saves (default
    /// [`SEAM_WEIGHT`]): a cut is made where its relative gain in the atlas's cost exceeds
    /// this weight times its seam's 3D length over √(area of all charts) (`atlas/compact.rs`).
    /// 0 makes seams free (a cut still needs its least gain, and pieces within the limits of
    /// `atlas/compact.rs`); larger weights make fewer cuts, fewer charts and a lower
    /// utilization. Negative, NaN or infinite: no cut, as with `compact = false`.
    pub seam_weight: f64,
}

impl Default for AtlasOptions {
    fn default() -> Self {
        let flatten = Options::default().with_clean(CleanOptions {
            cut_nonmanifold: true,
            ..CleanOptions::default()
        });
        AtlasOptions {
            flatten,
            max_stretch: 1.03,
            max_stretch_inf: 2.5,
            packing: TexelOptions::default(),
            merge: true,
            compact: true,
            seam_weight: SEAM_WEIGHT,
        }
    }
}

impl AtlasOptions {
    /// The seam weight the packing cuts run with: `None` where they do not run (`compact`
    /// off, or a negative, NaN or infinite [`AtlasOptions::seam_weight`]).
    pub fn packing_cut_weight(&self) -> Option<f64> {
        let w = self.seam_weight;
        (self.compact && w >= 0.0 && w.is_finite()).then_some(w)
    }
}

/// The result of [`atlas`].
#[derive(Clone, Debug)]
pub struct Atlas {
    /// The map, as [`crate::parameterize`] returns one: the cleaned mesh cut along every
    /// seam, one UV per vertex in [0, 1]² (texel coordinates over the resolution), a report
    /// per chart, the whole map's distortion and overlap check.
    pub map: Parameterization,
    /// What the packing did: density, rotations, utilization.
    pub packing: TexelPacking,
    /// The padding and the unit square checked on the output UVs, independently of the
    /// packer ([`check_texel_padding`]: every chart rasterized again at the resolution).
    pub padding_check: PaddingCheck,
    /// Splits made for the stretch bounds, closed components and handles (each a seam between
    /// two or more pieces; the seam policy's own seams are in the charts' reports).
    pub splits: usize,
    /// Pairs of adjacent charts merged after the splits, their union within the bounds
    /// (`atlas/merge.rs`): charts = pieces of the splits − merges + packing cuts.
    pub merges: usize,
    /// Pieces added by cutting charts that packed poorly along lines of their maps, their UVs
    /// kept (`atlas/compact.rs`).
    pub packing_cuts: usize,
    /// Total 3D length of the seams (input units): the edges of the cleaned mesh that are
    /// boundary edges of the output map but not of the cleaned mesh.
    pub seam_length: f64,
    /// Wall-clock time of the whole call. The parts are charted in parallel, so the stage
    /// times of `map.timings` (summed over charts) add up to more than this.
    pub elapsed: Duration,
    /// Wall-clock time of the packing cuts' search (`atlas/compact.rs`; zero without packing
    /// cuts), counted in `map.timings.normalize`.
    pub packing_cuts_time: Duration,
    /// Wall-clock time of the packing (`layout::pack_texels`: the density search), counted in
    /// `map.timings.normalize`.
    pub packing_time: Duration,
}

/// Makes a texture atlas of a raw mesh (see the module documentation).
///
/// # Errors
/// Those of [`crate::mesh::clean`]; [`Error::DegenerateChart`] where a chart still folds;
/// [`Error::Packing`] where the charts cannot be packed at the requested density and
/// resolution; the errors of the flattening.
pub fn atlas(raw: &RawMesh, options: &AtlasOptions) -> Result<Atlas, Error> {
    let s = Instant::now();
    let cleaned = clean(raw, &options.flatten.clean)?;
    let clean_time = s.elapsed();
    let mut result = atlas_clean(cleaned, options)?;
    result.map.timings.clean += clean_time;
    result.elapsed = s.elapsed();
    Ok(result)
}

/// [`atlas`] on an already cleaned mesh.
pub fn atlas_clean(cleaned: CleanMesh, options: &AtlasOptions) -> Result<Atlas, Error> {
    let start = Instant::now();
    let mut timings = Timings::default();
    let s = Instant::now();
    let components = split_components(&cleaned.mesh);
    timings.clean += s.elapsed();
    if components.is_empty() {
        return Err(Error::EmptyMesh("no triangle to chart".to_string()));
    }
    let cleaned_boundary = boundary_length(&cleaned.mesh);
    let charted: Vec<Result<charts::MergedCharts, Error>> = components
        .par_iter()
        .map(|c| {
            charts::chart_component(
                &c.mesh,
                &options.flatten,
                options.max_stretch,
                options.max_stretch_inf,
                options.merge,
            )
        })
        .collect();
    let mut pieces = Vec::new();
    let mut piece_component = Vec::new();
    let (mut splits, mut merges) = (0, 0);
    for (index, c) in charted.into_iter().enumerate() {
        let c = c.map_err(|e| match e {
            Error::ClosedComponent { .. } => Error::ClosedComponent {
                component: index,
                n_vertices: components[index].mesh.n_vertices(),
                n_triangles: components[index].mesh.n_triangles(),
            },
            e => e,
        })?;
        merges += c.merges;
        let c = c.charts;
        splits += c.splits;
        for mut piece in c.pieces {
            check_valid(index, &piece.flat.report)?;
            timings.add(&piece.flat.timings);
            piece.flat.report.component = index;
            pieces.push(piece);
            piece_component.push(index);
        }
    }
    let s = Instant::now();
    let packing_cuts = options.packing_cut_weight().map_or(0, |w| {
        compact::compact_pieces(
            &mut pieces,
            &mut piece_component,
            options.packing.resolution,
            options.packing.padding,
            options.packing.texels_per_unit,
            [options.max_stretch, options.max_stretch_inf],
            w,
        )
    });
    let packing_cuts_time = s.elapsed();
    let cleaned_vertices = cleaned.mesh.n_vertices();
    let (cleaned, triangle_has_uv) =
        assemble_charts(cleaned, &components, &mut pieces, &piece_component);
    let seam_vertices = cleaned.mesh.n_vertices() - cleaned_vertices;
    let mut chart_uvs: Vec<Vec<[f64; 2]>> = pieces
        .iter_mut()
        .map(|p| std::mem::take(&mut p.flat.uv))
        .collect();
    let chart_triangles: Vec<Vec<[u32; 3]>> =
        pieces.iter().map(|p| p.mesh.triangles.clone()).collect();
    let packing_start = Instant::now();
    let packing =
        pack_texels(&mut chart_uvs, &chart_triangles, &options.packing).map_err(Error::Packing)?;
    let packing_time = packing_start.elapsed();
    drop(chart_triangles);
    let mesh = &cleaned.mesh;
    let uv = place_chart_uvs(mesh.n_vertices(), &pieces, chart_uvs);
    let (charts, pieces_triangles): (Vec<ChartReport>, Vec<Vec<u32>>) = pieces
        .into_iter()
        .map(|p| (p.flat.report, p.triangles))
        .unzip();
    timings.normalize += s.elapsed();
    let s = Instant::now();
    let (distortion, overlaps) = map_figures(mesh, &uv, &triangle_has_uv, None);
    let seam_length = 0.5 * (boundary_length(mesh) - cleaned_boundary).max(0.0);
    let mut chart_of_triangle = vec![u32::MAX; mesh.n_triangles()];
    for (c, piece) in pieces_triangles.iter().enumerate() {
        for &t in piece {
            chart_of_triangle[t as usize] = c as u32;
        }
    }
    let padding_check = check_texel_padding(
        &uv,
        &mesh.triangles,
        &chart_of_triangle,
        packing.resolution,
        packing.padding,
    );
    timings.metrics += s.elapsed();
    Ok(Atlas {
        map: Parameterization {
            mesh: cleaned,
            uv,
            triangle_has_uv,
            charts,
            skipped_closed: Vec::new(),
            timings,
            distortion,
            overlaps,
            seam_vertices,
        },
        packing,
        padding_check,
        splits,
        merges,
        packing_cuts,
        seam_length,
        elapsed: start.elapsed(),
        packing_cuts_time,
        packing_time,
    })
}

/// Total 3D length of the boundary edges of `mesh` (input units).
fn boundary_length(mesh: &crate::mesh::TriMesh) -> f64 {
    let graph = EdgeGraph::new(mesh);
    (0..graph.n_edges())
        .filter(|&e| graph.is_boundary(e as u32))
        .map(|e| graph.length[e])
        .sum()
}
