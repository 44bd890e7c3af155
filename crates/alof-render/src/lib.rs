//! Pictures of UV maps, drawn on the CPU with no GPU and no display.
//!
//! Two pictures, both from a [`UvMesh`] (3D triangles plus per-corner UV triangles, so maps
//! with seams and several charts are drawn as they are):
//!
//! | picture | function | what it shows |
//! |---|---|---|
//! | UV layout, PNG | [`render_layout`] | every UV triangle coloured by its L² stretch (Sander et al. 2001, from [`alof::metrics::per_triangle`], area-normalised, log colour scale, viridis), flipped triangles in [`FLIP_COLOR`], the 3D boundary (border and holes) in black, seams in orange, a legend with a colour bar, numeric ticks and the L², L∞ and flip counts of [`alof::metrics::distortion`] |
//! | UV layout, SVG | [`layout_svg`] | the same picture as vector graphics: one `<polygon>` per drawn triangle |
//! | checker views | [`render_checker`] | the 3D mesh from several directions, textured with a checkerboard through its UVs: a z-buffered rasterizer with perspective-correct UV interpolation, Lambert + ambient shading, back faces shaded too |
//!
//! Images are [`Image`]s (8-bit RGB) that encode to PNG ([`Image::write_png`]) and decode back
//! ([`Image::decode_png`]).
//!
//! Pixel conventions: `x` to the right, `y` down, origin at the top-left corner of the image;
//! UV `v` points up in the layout picture. Sizes in options are pixels of the final image.
//! Edges are antialiased by supersampling (every pixel averages `s × s` samples).
//!
//! # Example
//!
//! ```
//! use alof_render::{LayoutOptions, UvMesh, render_layout};
//!
//! // Two triangles of a unit square, mapped to UV as they are.
//! let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
//! let uv = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
//! let triangles = [[0, 1, 2], [0, 2, 3]];
//! let mesh = UvMesh::new(&positions, &triangles, &uv, &triangles).unwrap();
//! let layout = render_layout(&mesh, &LayoutOptions::default().with_size(200)).unwrap();
//! assert_eq!(layout.stats.distortion.flipped, 0);
//! assert!((layout.stats.distortion.l2 - 1.0).abs() < 1e-12);
//! let mut png = Vec::new();
//! layout.image.write_png(&mut png).unwrap();
//! assert_eq!(alof_render::Image::decode_png(&png).unwrap(), layout.image);
//! ```

mod checker;
mod colormap;
mod error;
mod font;
mod image;
mod layout;
mod mesh;
mod raster;
mod svg;

pub use checker::{
    BACK_TINT, CHECKER_DARK, CHECKER_LIGHT, CheckerOptions, CheckerRender, NO_UV_COLOR,
    render_checker,
};
pub use colormap::{StretchScale, Tick, nice_ticks, viridis};
pub use error::RenderError;
pub use image::Image;
pub use layout::{
    BACKGROUND, BOUNDARY_COLOR, FLIP_COLOR, LayoutOptions, LayoutRender, LayoutStats, SEAM_COLOR,
    UNMEASURED_COLOR, Wireframe, render_layout,
};
pub use mesh::UvMesh;
pub use svg::{LayoutSvg, layout_svg};
