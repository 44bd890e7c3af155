//! alof flattens triangle meshes into the plane: one UV per vertex, with the boundary left
//! free, by the method of Chen, Liu, Zhang and Wang, *Surface Parameterization via Aligning
//! Optimal Local Flattening* (ALOF), and a fold-free refinement of our own.
//!
//! # The pipeline ([`parameterize`])
//!
//! 1. **Clean** the raw mesh ([`clean`]): triangulate polygons, drop zero-area and duplicate
//!    faces, split pinched vertices, optionally cut non-manifold edges; every output vertex
//!    keeps its input number ([`CleanMesh::vertex_origin`]).
//! 2. **Charts**: split into connected components; cut handles, open closed components and
//!    cut seams where a chart's fold-free map fails ([`CutMode::Auto`]).
//! 3. **Optimal local flattening** (§3.2): each vertex's 1-ring flattened by a geodesic polar
//!    map (Eq. 1), its area weight ω_i and its local matrix W_i (Eqs. 3–4).
//! 4. **Alignment** (§3.3): B = Σ_i ω_i S_i W_i W_iᵀ S_iᵀ (Eq. 8), symmetric positive
//!    semi-definite with the constant vector in its kernel; the UVs are the eigenvectors of
//!    its 2nd and 3rd smallest eigenvalues (Eqs. 5–7), by shift-invert Lanczos on a sparse
//!    Cholesky factor, or a multilevel LOBPCG for large charts ([`Solver`]).
//! 5. **Beyond the paper**: a 2×2 aspect correction of the eigenvector pair, then a fold-free
//!    refinement (SLIM and projected Newton on the symmetric Dirichlet energy,
//!    [`RefineOptions`]); `Options::raw` skips both.
//! 6. **Layout and metrics**: charts packed and fitted into [0, 1]² ([`UvScale`]); Sander et
//!    al. (2001) L² and L∞ stretch, flipped and zero-area triangles, angle and area distortion
//!    ([`Distortion`]) per chart and for the whole map.
//!
//! Point and line constraints (§4–5), with the precomputed basis solutions that make
//! dragging a constraint a real-time update, are in [`constraints`]; metrics of any UV map in
//! [`metrics`]; the mesh readers and writers in [`io`].
//!
//! # Example
//!
//! A flat grid comes back as itself up to a similarity: stretch 1, nothing flipped.
//!
//! ```
//! use alof::{Options, io::RawMesh, parameterize};
//!
//! let n = 10; // an n × n grid of unit squares, two triangles each
//! let positions: Vec<[f64; 3]> = (0..=n)
//!     .flat_map(|j| (0..=n).map(move |i| [i as f64, j as f64, 0.0]))
//!     .collect();
//! let id = |i: u32, j: u32| j * (n + 1) + i;
//! let mut faces = Vec::new();
//! for j in 0..n {
//!     for i in 0..n {
//!         faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
//!         faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
//!     }
//! }
//! let raw = RawMesh::from_triangles(positions, &faces);
//! let map = parameterize(&raw, &Options::default())?;
//! assert!((map.distortion.l2 - 1.0).abs() < 1e-9);
//! assert_eq!(map.distortion.flipped, 0);
//! assert_eq!(map.uv.len(), 121);
//!
//! // As OBJ: the input's `v` lines in its own order, one `vt` per vertex of the cleaned mesh.
//! let path = std::env::temp_dir().join(format!("alof-doc-{}.obj", std::process::id()));
//! map.write_obj(&raw, &path)?;
//! std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Limitations
//!
//! - Seams ([`CutMode::Auto`]) are cut where topology or numerics need them: handle loops,
//!   a path that opens a closed component, paths to the outer loop from where the Tutte start
//!   collapses or the map overlaps itself. They follow shortest paths, not the places an
//!   artist would hide them, and a chart is not cut further to lower its distortion.
//! - Overlaps: a chart refined from an overlap-free start stays overlap-free (a scaffold
//!   around the chart, [`RefineOptions::prevent_overlaps`]). A chart whose start had to be
//!   untangled need not be; it gets a few seams through its overlap region, and where it
//!   still overlaps (or folds) it is split in two and each half flattened again, down to
//!   single triangles if need be ([`CutReport::splits`]). The output is then valid, at the
//!   price of more charts where a seam would have done.
//! - With [`CutMode::Off`] nothing is cut or split: a component for which no fold-free map is
//!   found is [`Error::DegenerateChart`], never a folded map (`RefineMode::Off` and
//!   `Options::raw` return the paper's map as it is).
//! - The multilevel eigen solve ([`Solver::Auto`] from 150,000 vertices) is built for mildly
//!   curved charts; on strongly curved ones it does not converge, and the direct solve runs
//!   after the failed attempt ([`ChartReport::eigen_fell_back`]).
//! - Constraints: 1 or 2 pins move the free map (a translation or a similarity); 3 or more
//!   pins and lines are refined with the constraints as soft targets, so they hold to a small
//!   residual (reported per constraint), not exactly. A chart with a line and fewer than 2
//!   pins is refined only from its constrained map; where that map folds or overlaps itself,
//!   it is kept as it is, with a warning.
//!
//! # Features
//!
//! - `shapes`: procedural test meshes (`shapes`: grids, caps, bumpy disks with holes).
//! - `stages`: the pipeline's stages as public modules (`align`, `cut`, `flatten`, `layout`,
//!   `mesh`, `pipeline`, `refine`), for benchmarks and tests of one stage; not a stable API.
//!
//! # Citation
//!
//! Zhonggui Chen, Ligang Liu, Zhengyue Zhang, Guojin Wang. *Surface Parameterization via
//! Aligning Optimal Local Flattening.* ACM Symposium on Solid and Physical Modeling, 2007.

// The stage modules: public with the `stages` feature, crate-private without it. Written out
// (not by a macro) so that `cargo fmt` sees them.

/// Global alignment (§3.3): B, its storage forms and its spectrum.
#[cfg(feature = "stages")]
pub mod align;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod align;
pub mod atlas;
pub mod constraints;
/// Seams: cutting handles, closed components and collapsing regions open.
#[cfg(feature = "stages")]
pub mod cut;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod cut;
mod dsu;
pub mod error;
/// Optimal local flattening of a 1-ring (§3.2).
#[cfg(feature = "stages")]
pub mod flatten;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod flatten;
pub mod geom;
mod grid;
/// Packing charts and fitting them into the unit square.
#[cfg(feature = "stages")]
pub mod layout;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod layout;
/// Meshes: cleaning, components, topology.
#[cfg(feature = "stages")]
pub mod mesh;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod mesh;
pub mod metrics;
/// The whole job: raw mesh in, UVs and a report out.
#[cfg(feature = "stages")]
pub mod pipeline;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod pipeline;
/// The fold-free refinement (beyond the paper).
#[cfg(feature = "stages")]
pub mod refine;
#[cfg(not(feature = "stages"))]
#[allow(dead_code, unused_imports)]
pub(crate) mod refine;
mod rng;
#[cfg(feature = "shapes")]
pub mod shapes;
#[cfg(all(not(feature = "shapes"), test))]
pub(crate) mod shapes;

pub use align::aspect::Normalization;
pub use align::factor::OrderingKind;
pub use align::spectrum::{EigenMethod, EigenOptions, MultilevelOptions, Solver};
pub use alof_io as io;
pub use atlas::{Atlas, AtlasOptions, atlas};
pub use constraints::{ConstraintError, Constraints, Parameterizer, Warning};
pub use cut::{CutMode, CutReport};
pub use error::Error;
pub use layout::{
    PaddingCheck, TexelError, TexelOptions, TexelPacking, check_texel_padding, pack_texels,
};
pub use mesh::{CleanMesh, CleanOptions, CleanReport, TriMesh, clean};
pub use metrics::{Distortion, OverlapReport, distortion};
pub use pipeline::{
    ChartReport, ObjArrays, Options, Parameterization, SkippedComponent, Timings, UvScale,
    parameterize, parameterize_clean,
};
pub use refine::{Energy, RefineMode, RefineOptions, RefinePath, RefineReport};
