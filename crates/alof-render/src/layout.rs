//! The UV layout picture: triangles coloured by stretch, flips, boundaries, seams, legend.
//!
//! # What is drawn
//!
//! * **Stretch colour** of triangle T: σ·L²(T) from [`alof::metrics::stretch_per_triangle`],
//!   where L²(T) = sqrt((a + c)/2) is Sander's per-triangle stretch and σ² = Σ|A_uv| / Σ A₃
//!   over the triangles that are not degenerate in 3D, the area normalisation of
//!   [`alof::metrics::distortion`]: the A₃-weighted RMS of the coloured values is the L²
//!   printed on the picture. 1 is isometric; above 1 the triangle is shrunk
//!   in UV, below 1 enlarged. Colours: [`viridis`](crate::viridis) on a log scale over a range
//!   that is `LayoutOptions::range`, or by default [min(1, q₀.₀₁), max(1.05, q₀.₉₉)] (q the
//!   quantiles of the values; the range always holds 1 and spans a factor ≥ 1.05). Values
//!   outside the range get the end colours and are counted.
//! * **Flipped** triangles (negative signed UV area beyond the metrics' zero-area tolerance,
//!   as counted in [`alof::metrics::Distortion::flipped`]) are filled with [`FLIP_COLOR`] and
//!   outlined 1.5 px wide in it, drawn after all others so that a fold shows even when the
//!   flipped triangle lies under its neighbours or is smaller than a pixel.
//! * **Zero-area** UV triangles are drawn as their three edges, 1.5 px, in [`FLIP_COLOR`].
//! * Triangles that are **degenerate in 3D** (not measured by the metrics) are filled with
//!   [`UNMEASURED_COLOR`]; triangles with a **non-finite UV** corner are not drawn (counted in
//!   [`LayoutStats::non_finite_uv`] and named on the picture).
//! * **Boundary** edges: edges of exactly one UV triangle once seams are welded
//!   ([`alof::metrics::weld_uv_seams`]). Those that are also boundary edges in 3D (the mesh
//!   border and its holes) are drawn 2 px in [`BOUNDARY_COLOR`]; the others are **seams**
//!   (cuts made by the UV map), drawn 1.5 px in [`SEAM_COLOR`].
//! * The **wireframe** (every edge, 0.8 px, black at 22% opacity) with [`Wireframe::On`], or
//!   with [`Wireframe::Auto`] when triangles are at least 12 px across on average.
//!
//! The UV bounding box is scaled uniformly (aspect kept) so that its longer side is
//! `LayoutOptions::size` pixels, with `v` up, framed in light grey.

use alof::geom::signed_area_uv;
use alof::metrics::{
    Distortion, TriangleStretch, distortion, mirrored_charts, stretch_per_triangle,
    uv_chart_labels, weld_uv_seams,
};

use crate::colormap::{StretchScale, nice_ticks};
use crate::error::RenderError;
use crate::font::{self, LARGE, LARGE_BOLD, SMALL, SMALL_BOLD};
use crate::image::{Canvas, Image};
use crate::mesh::UvMesh;

/// Background colour of the pictures (white).
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Flipped and zero-area triangles (magenta: no viridis colour is near it).
pub const FLIP_COLOR: [u8; 3] = [255, 0, 255];
/// Boundary edges that are boundary edges in 3D too: the border and the holes (black).
pub const BOUNDARY_COLOR: [u8; 3] = [0, 0, 0];
/// Seams: UV boundary edges that are interior edges in 3D (orange).
pub const SEAM_COLOR: [u8; 3] = [255, 127, 14];
/// Triangles degenerate in 3D, which the metrics do not measure (grey).
pub const UNMEASURED_COLOR: [u8; 3] = [170, 170, 170];

pub(crate) const TEXT_COLOR: [u8; 3] = [25, 25, 25];
pub(crate) const NOTE_COLOR: [u8; 3] = [90, 90, 90];
pub(crate) const FRAME_COLOR: [u8; 3] = [205, 205, 205];
pub(crate) const WIRE_ALPHA: f32 = 0.22;

/// When to draw every triangle edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wireframe {
    /// When the triangles are at least 12 px across on average.
    #[default]
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

/// Options of the layout picture.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct LayoutOptions {
    /// Longer side of the UV plot in pixels, 64 to 8192 (default 1024). The picture adds the
    /// header above and the legend to the right.
    pub size: u32,
    /// Stretch range of the colour bar (its `lo` and `hi`, 0 < lo < hi, both finite); `None`
    /// (default): from the data (see the module documentation).
    pub range: Option<StretchScale>,
    /// Title line at the top (default: empty, no title line); cut to 120 characters.
    pub title: String,
    /// Wireframe (default [`Wireframe::Auto`]).
    pub wireframe: Wireframe,
    /// Samples per pixel along each axis for antialiasing, 1 to 8 (default 3); lowered where
    /// the plot's sample canvas would pass 2²⁸ samples.
    pub supersample: u32,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        LayoutOptions {
            size: 1024,
            range: None,
            title: String::new(),
            wireframe: Wireframe::Auto,
            supersample: 3,
        }
    }
}

impl LayoutOptions {
    /// Sets [`LayoutOptions::size`].
    pub fn with_size(mut self, size: u32) -> Self {
        self.size = size;
        self
    }

    /// Sets [`LayoutOptions::range`].
    pub fn with_range(mut self, range: Option<StretchScale>) -> Self {
        self.range = range;
        self
    }

    /// Sets [`LayoutOptions::title`].
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Sets [`LayoutOptions::wireframe`].
    pub fn with_wireframe(mut self, wireframe: Wireframe) -> Self {
        self.wireframe = wireframe;
        self
    }

    /// Sets [`LayoutOptions::supersample`].
    pub fn with_supersample(mut self, supersample: u32) -> Self {
        self.supersample = supersample;
        self
    }

    fn check(&self) -> Result<(), RenderError> {
        if !(64..=8192).contains(&self.size) {
            return Err(RenderError::BadOption(format!(
                "layout size {} px is out of range (64 to 8192)",
                self.size
            )));
        }
        if !(1..=8).contains(&self.supersample) {
            return Err(RenderError::BadOption(format!(
                "supersampling {} is out of range (1 to 8)",
                self.supersample
            )));
        }
        if let Some(StretchScale { lo, hi }) = self.range
            && StretchScale::new(lo, hi).is_none()
        {
            return Err(RenderError::BadOption(format!(
                "stretch range {lo}:{hi} is not usable: it needs 0 < LO < HI, both finite"
            )));
        }
        Ok(())
    }
}

/// What the layout picture shows, in numbers.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct LayoutStats {
    /// The whole-map figures of [`alof::metrics::distortion`] over every triangle (the
    /// L², L∞, flipped and zero-area counts printed on the picture).
    pub distortion: Distortion,
    /// The colour scale used.
    pub scale: StretchScale,
    /// Coloured triangles whose stretch is above the scale (drawn in its top colour).
    pub above: usize,
    /// Coloured triangles whose stretch is below the scale (drawn in its bottom colour).
    pub below: usize,
    /// Triangles filled (stretch colour, flip colour or grey).
    pub filled: usize,
    /// Triangles not drawn because a UV corner is NaN or infinite.
    pub non_finite_uv: usize,
    /// Triangles degenerate in 3D (drawn grey, not measured).
    pub unmeasured: usize,
    /// UV charts (connected components of the welded UV triangles).
    pub charts: usize,
    /// Charts whose total signed UV area is negative ([`alof::metrics::mirrored_charts`]):
    /// one-to-one but reflected, so every triangle of theirs counts as flipped.
    pub mirrored_charts: usize,
    /// Boundary edges that are boundary edges in 3D (border and holes).
    pub boundary_edges: usize,
    /// Seam edges (UV boundary edges interior in 3D).
    pub seam_edges: usize,
    /// Lower-left corner of the UV bounding box of the drawn triangles (UV units).
    pub uv_min: [f64; 2],
    /// Upper-right corner of the UV bounding box (UV units).
    pub uv_max: [f64; 2],
    /// Whether the wireframe was drawn.
    pub wireframe: bool,
    /// Picture pixel of the UV point (`uv_min[0]`, `uv_max[1]`), the top-left corner of the
    /// UV bounding box.
    pub origin_px: [f64; 2],
    /// Pixels per UV unit (the same along u and v).
    pub pixels_per_uv: f64,
}

impl LayoutStats {
    /// Where the UV point `uv` lands in the picture, in pixels (x right, y down; pixel
    /// (i, j) covers [i, i + 1) × [j, j + 1)).
    pub fn pixel_of(&self, uv: [f64; 2]) -> [f64; 2] {
        [
            self.origin_px[0] + (uv[0] - self.uv_min[0]) * self.pixels_per_uv,
            self.origin_px[1] + (self.uv_max[1] - uv[1]) * self.pixels_per_uv,
        ]
    }
}

/// The layout picture and its figures.
#[derive(Clone, Debug)]
pub struct LayoutRender {
    /// The picture.
    pub image: Image,
    /// Its figures.
    pub stats: LayoutStats,
}

/// How a triangle is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Fill {
    /// Stretch colour.
    Stretch(f64),
    /// Flip colour (stretch kept for the statistics).
    Flipped,
    /// Three edges in the flip colour.
    ZeroArea,
    /// Grey.
    Unmeasured,
}

/// One drawable triangle, corners in picture pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tri {
    pub p: [[f64; 2]; 3],
    pub fill: Fill,
}

/// Positions of the parts of the picture, in pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    pub width: u32,
    pub height: u32,
    /// The plot box (frame included): left, top, width, height.
    pub plot: [i64; 4],
    /// Left edge of the legend, top of the legend.
    pub legend: [i64; 2],
    /// Height of the colour bar.
    pub bar_height: i64,
    /// Where the figures line and the title go (top of each text line).
    pub title_y: i64,
    pub figures_y: i64,
}

/// Everything the PNG and the SVG draw, in picture pixels.
pub(crate) struct Scene {
    pub tris: Vec<Tri>,
    pub wire: Vec<[[f64; 2]; 2]>,
    pub boundary: Vec<[[f64; 2]; 2]>,
    pub seams: Vec<[[f64; 2]; 2]>,
    pub stats: LayoutStats,
    pub frame: Frame,
    pub title: String,
}

const MARGIN: i64 = 24;
const PAD: i64 = 12;
const LEGEND_WIDTH: i64 = 300;
const BAR_WIDTH: i64 = 26;
const BAR_TOP: i64 = 48;
pub(crate) const ROW: i64 = 24;

impl Scene {
    /// The figures line.
    pub fn figures(&self) -> String {
        let d = &self.stats.distortion;
        let linf = if d.linf.is_finite() {
            format!("{:.3}", d.linf)
        } else {
            "∞".to_string()
        };
        let l2 = if d.l2.is_finite() {
            format!("{:.4}", d.l2)
        } else {
            "∞".to_string()
        };
        format!(
            "L² {l2}   L∞ {linf}   flipped {}   zero-area {}   |   {} triangles, {} chart{}",
            d.flipped,
            d.zero_area,
            d.n_triangles + d.degenerate_3d,
            self.stats.charts,
            if self.stats.charts == 1 { "" } else { "s" }
        )
    }

    /// Legend rows below the colour bar: (kind, text), kind 0 = filled square in the colour,
    /// 1 = line in the colour, 2 = text only.
    pub fn legend_rows(&self) -> Vec<(u8, [u8; 3], String)> {
        let s = &self.stats;
        let d = &s.distortion;
        let mut rows = vec![
            (0, FLIP_COLOR, format!("flipped ({})", d.flipped)),
            (1, FLIP_COLOR, format!("zero-area ({})", d.zero_area)),
            (
                1,
                BOUNDARY_COLOR,
                format!("boundary ({} edges)", s.boundary_edges),
            ),
            (1, SEAM_COLOR, format!("seam ({} edges)", s.seam_edges)),
        ];
        if s.mirrored_charts > 0 {
            rows.push((
                2,
                NOTE_COLOR,
                format!(
                    "{} mirrored chart{} (reflected)",
                    s.mirrored_charts,
                    if s.mirrored_charts == 1 { "" } else { "s" }
                ),
            ));
        }
        if s.unmeasured > 0 {
            rows.push((
                0,
                UNMEASURED_COLOR,
                format!("degenerate in 3D ({})", s.unmeasured),
            ));
        }
        if s.non_finite_uv > 0 {
            rows.push((
                2,
                NOTE_COLOR,
                format!("{} with NaN/inf UV: not drawn", s.non_finite_uv),
            ));
        }
        if s.above > 0 {
            rows.push((2, NOTE_COLOR, format!("{} above the bar's top", s.above)));
        }
        if s.below > 0 {
            rows.push((2, NOTE_COLOR, format!("{} below the bar's bottom", s.below)));
        }
        rows.push((
            2,
            NOTE_COLOR,
            format!("u {} .. {}", short(s.uv_min[0]), short(s.uv_max[0])),
        ));
        rows.push((
            2,
            NOTE_COLOR,
            format!("v {} .. {}", short(s.uv_min[1]), short(s.uv_max[1])),
        ));
        rows
    }

    /// Tick values and labels of the colour bar, with their y in pixels.
    pub fn ticks(&self) -> Vec<(i64, String)> {
        let scale = self.stats.scale;
        let top = self.frame.legend[1] + BAR_TOP;
        let h = self.frame.bar_height;
        let target = (h / 50).clamp(3, 8) as usize;
        let mut ticks: Vec<(i64, String)> = nice_ticks(scale.lo, scale.hi, target)
            .into_iter()
            .map(|tick| {
                let y = top + h - 1 - ((h - 1) as f64 * scale.position(tick.value)).round() as i64;
                (y, tick.label)
            })
            .collect();
        // Ticks too close for their labels: keep every other one.
        while ticks.windows(2).any(|w| (w[0].0 - w[1].0).abs() < 18) && ticks.len() > 2 {
            ticks = ticks.into_iter().step_by(2).collect();
        }
        // The ends of the bar, labelled with 3 significant digits where there is room.
        for (y, v) in [(top + h - 1, scale.lo), (top, scale.hi)] {
            if ticks.iter().all(|(ty, _)| (ty - y).abs() >= 18) {
                ticks.push((y, significant(v)));
            }
        }
        ticks.sort_by_key(|t| std::cmp::Reverse(t.0));
        ticks
    }
}

/// `v` with 3 significant digits.
fn significant(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return format!("{v}");
    }
    let decimals = (2 - v.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// A compact number for the legend.
fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        format!("{v:.3}")
    } else {
        format!("{v:.3e}")
    }
}

/// Computes what the layout picture shows (shared by the PNG and the SVG).
pub(crate) fn prepare(mesh: &UvMesh, opts: &LayoutOptions) -> Result<Scene, RenderError> {
    opts.check()?;
    let n = mesh.n_triangles();
    if n == 0 {
        return Err(RenderError::NothingToDraw(
            "the mesh has no triangles".into(),
        ));
    }
    let (pos, tris, uv, uv_tris) = (
        mesh.positions(),
        mesh.triangles(),
        mesh.uv(),
        mesh.uv_triangles(),
    );
    // σ·L²(T) per triangle, with the metrics' area normalisation (module documentation).
    let stretch = stretch_per_triangle(pos, tris, uv, uv_tris);
    let dist = distortion(pos, tris, uv, uv_tris);

    let finite: Vec<bool> = (0..n)
        .map(|t| mesh.uv_corners(t).iter().flatten().all(|c| c.is_finite()))
        .collect();
    let non_finite_uv = finite.iter().filter(|f| !**f).count();
    if non_finite_uv == n {
        return Err(RenderError::NothingToDraw(format!(
            "none of the {n} triangles has finite texture coordinates (NaN or infinite UVs)"
        )));
    }
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for t in (0..n).filter(|&t| finite[t]) {
        for q in mesh.uv_corners(t) {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
    }
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let extent = w.max(h);
    if !(extent.is_finite() && extent > 0.0 && extent > 1e-300) {
        return Err(RenderError::DegenerateExtent {
            width: w,
            height: h,
        });
    }

    // Fill kinds and stretch values.
    let mut fills = Vec::with_capacity(n);
    let mut values = Vec::new();
    let mut unmeasured = 0;
    for t in 0..n {
        if !finite[t] {
            fills.push(None);
            continue;
        }
        let fill = match stretch[t] {
            TriangleStretch::Degenerate3d => {
                unmeasured += 1;
                Fill::Unmeasured
            }
            TriangleStretch::ZeroArea => Fill::ZeroArea,
            TriangleStretch::Measured { l2: s, flipped } => {
                if s.is_finite() && s > 0.0 {
                    values.push(s);
                }
                if flipped {
                    Fill::Flipped
                } else {
                    Fill::Stretch(s)
                }
            }
        };
        fills.push(Some(fill));
    }
    let scale = match opts.range {
        Some(StretchScale { lo: a, hi: b }) => StretchScale::new(a, b).ok_or_else(|| {
            RenderError::BadOption(format!("stretch range {a}:{b} is not usable"))
        })?,
        None => auto_scale(&mut values.clone()),
    };
    let above = values.iter().filter(|&&v| v > scale.hi).count();
    let below = values.iter().filter(|&&v| v < scale.lo).count();

    // Geometry of the picture.
    let size = f64::from(opts.size);
    let k = size / extent;
    let pw = ((w * k).round() as i64).max(1);
    let ph = ((h * k).round() as i64).max(1);
    let title_y = MARGIN - 8;
    let figures_y = if opts.title.is_empty() {
        title_y
    } else {
        title_y + 30
    };
    let plot_top = figures_y + 36;
    let plot = [MARGIN, plot_top, pw + 2 * PAD, ph + 2 * PAD];
    let bar_height = ((ph as f64 * 0.5) as i64).clamp(180, 420);
    let legend = [MARGIN + plot[2] + 36, plot_top];
    let to_px = |q: [f64; 2]| -> [f64; 2] {
        [
            (plot[0] + PAD) as f64 + (q[0] - lo[0]) * k,
            (plot[1] + PAD) as f64 + (hi[1] - q[1]) * k,
        ]
    };

    let mut tris = Vec::with_capacity(n - non_finite_uv);
    for (t, fill) in fills.iter().enumerate() {
        if let Some(fill) = *fill {
            tris.push(Tri {
                p: mesh.uv_corners(t).map(to_px),
                fill,
            });
        }
    }

    // Edges: boundary, seams, wireframe.
    let welded = weld_uv_seams(mesh.triangles(), uv, uv_tris);
    let charts = uv_chart_labels(&welded);
    let mirrored_charts = mirrored_charts(uv, &welded, charts.count, &charts.labels).charts;
    let mut uv_edges: Vec<([u32; 2], [u32; 2], usize, usize)> = Vec::with_capacity(3 * n);
    let mut d3_edges: Vec<[u32; 2]> = Vec::with_capacity(3 * n);
    for t in (0..n).filter(|&t| finite[t]) {
        for e in 0..3 {
            let (a, b) = (e, (e + 1) % 3);
            let key = sorted(welded[t][a], welded[t][b]);
            let key3 = sorted(mesh.triangles()[t][a], mesh.triangles()[t][b]);
            uv_edges.push((key, key3, t, e));
            d3_edges.push(key3);
        }
    }
    uv_edges.sort_unstable();
    d3_edges.sort_unstable();
    let d3_count = |key: [u32; 2]| {
        let first = d3_edges.partition_point(|e| *e < key);
        d3_edges[first..].iter().take_while(|e| **e == key).count()
    };
    let mut wire = Vec::new();
    let mut boundary = Vec::new();
    let mut seams = Vec::new();
    let mut i = 0;
    while i < uv_edges.len() {
        let mut j = i + 1;
        while j < uv_edges.len() && uv_edges[j].0 == uv_edges[i].0 {
            j += 1;
        }
        let (_, key3, t, e) = uv_edges[i];
        let q = mesh.uv_corners(t);
        let seg = [to_px(q[e]), to_px(q[(e + 1) % 3])];
        if j - i == 1 {
            if d3_count(key3) == 1 {
                boundary.push(seg);
            } else {
                seams.push(seg);
            }
        }
        wire.push(seg);
        i = j;
    }

    let drawn = tris.len();
    let uv_area: f64 = (0..n)
        .filter(|&t| finite[t])
        .map(|t| signed_area_uv(mesh.uv_corners(t)).abs())
        .filter(|a| a.is_finite())
        .sum();
    let mean_side_px = (2.0 * uv_area / drawn.max(1) as f64).sqrt() * k;
    let wireframe = match opts.wireframe {
        Wireframe::On => true,
        Wireframe::Off => false,
        Wireframe::Auto => mean_side_px >= 12.0,
    };
    if !wireframe {
        wire.clear();
    }

    let stats = LayoutStats {
        distortion: dist,
        scale,
        above,
        below,
        filled: tris.iter().filter(|t| t.fill != Fill::ZeroArea).count(),
        non_finite_uv,
        unmeasured,
        charts: charts.count,
        mirrored_charts,
        boundary_edges: boundary.len(),
        seam_edges: seams.len(),
        uv_min: lo,
        uv_max: hi,
        wireframe,
        origin_px: [(plot[0] + PAD) as f64, (plot[1] + PAD) as f64],
        pixels_per_uv: k,
    };
    let mut scene = Scene {
        tris,
        wire,
        boundary,
        seams,
        stats,
        frame: Frame {
            width: 0,
            height: 0,
            plot,
            legend,
            bar_height,
            title_y,
            figures_y,
        },
        title: crate::font::clip(&opts.title, 120),
    };
    let rows = scene.legend_rows().len() as i64;
    let legend_bottom = legend[1] + BAR_TOP + bar_height + 24 + rows * ROW;
    let header_width = MARGIN
        + LARGE
            .width(&scene.figures())
            .max(LARGE_BOLD.width(&scene.title))
        + MARGIN;
    let width = (legend[0] + LEGEND_WIDTH).max(header_width);
    let height = (plot[1] + plot[3]).max(legend_bottom) + MARGIN;
    scene.frame.width = width as u32;
    scene.frame.height = height as u32;
    Ok(scene)
}

fn sorted(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// The default colour range (module documentation).
fn auto_scale(values: &mut [f64]) -> StretchScale {
    if values.is_empty() {
        return StretchScale { lo: 1.0, hi: 1.05 };
    }
    values.sort_unstable_by(f64::total_cmp);
    let q = |p: f64| values[((values.len() - 1) as f64 * p).round() as usize];
    let lo = q(0.01).min(1.0);
    let hi = q(0.99).max(1.05).max(lo * 1.05);
    StretchScale { lo, hi }
}

/// Renders the layout picture (see the module documentation).
///
/// Errors: a mesh without triangles, no triangle with finite UVs, a UV bounding box without
/// extent, options out of range. Zero-area and NaN UV triangles are not errors.
pub fn render_layout(mesh: &UvMesh, opts: &LayoutOptions) -> Result<LayoutRender, RenderError> {
    let scene = prepare(mesh, opts)?;
    let [_, _, pw, ph] = scene.frame.plot;
    let s = crate::image::fit_supersample(opts.supersample as usize, pw as usize, ph as usize, 3);
    let image = draw(&scene, s);
    Ok(LayoutRender {
        image,
        stats: scene.stats,
    })
}

fn draw(scene: &Scene, s: usize) -> Image {
    let f = &scene.frame;
    let mut img = Image::new(f.width, f.height, BACKGROUND);
    let [px, py, pw, ph] = f.plot;
    // The plot on a supersampled canvas covering the plot box; picture pixel (x, y) is
    // sample ((x − px)·s, (y − py)·s).
    let mut canvas = Canvas::new(pw as usize * s, ph as usize * s, BACKGROUND);
    let sf = s as f64;
    let map = |q: [f64; 2]| [(q[0] - px as f64) * sf, (q[1] - py as f64) * sf];
    // Frame.
    let corners = [
        [0.5, 0.5],
        [pw as f64 - 0.5, 0.5],
        [pw as f64 - 0.5, ph as f64 - 0.5],
        [0.5, ph as f64 - 0.5],
    ];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        canvas.stroke(
            [a[0] * sf, a[1] * sf],
            [b[0] * sf, b[1] * sf],
            sf,
            FRAME_COLOR,
            1.0,
        );
    }
    let scale = scene.stats.scale;
    for t in &scene.tris {
        let color = match t.fill {
            Fill::Stretch(v) => scale.color(v),
            Fill::Unmeasured => UNMEASURED_COLOR,
            Fill::Flipped | Fill::ZeroArea => continue,
        };
        canvas.fill(t.p.map(map), color, 1.0);
    }
    for seg in &scene.wire {
        canvas.stroke(map(seg[0]), map(seg[1]), 0.8 * sf, [0, 0, 0], WIRE_ALPHA);
    }
    for t in &scene.tris {
        match t.fill {
            Fill::Flipped => {
                let p = t.p.map(map);
                canvas.fill(p, FLIP_COLOR, 1.0);
                for k in 0..3 {
                    canvas.stroke(p[k], p[(k + 1) % 3], 1.5 * sf, FLIP_COLOR, 1.0);
                }
            }
            Fill::ZeroArea => {
                let p = t.p.map(map);
                for k in 0..3 {
                    canvas.stroke(p[k], p[(k + 1) % 3], 1.5 * sf, FLIP_COLOR, 1.0);
                }
            }
            _ => {}
        }
    }
    for seg in &scene.seams {
        canvas.stroke(map(seg[0]), map(seg[1]), 1.5 * sf, SEAM_COLOR, 1.0);
    }
    for seg in &scene.boundary {
        canvas.stroke(map(seg[0]), map(seg[1]), 2.0 * sf, BOUNDARY_COLOR, 1.0);
    }
    img.paste(&canvas.resolve(s), px as u32, py as u32);

    // Header.
    if !scene.title.is_empty() {
        font::draw_text(
            &mut img,
            MARGIN,
            f.title_y,
            &scene.title,
            LARGE_BOLD,
            TEXT_COLOR,
        );
    }
    font::draw_text(
        &mut img,
        MARGIN,
        f.figures_y,
        &scene.figures(),
        LARGE,
        TEXT_COLOR,
    );

    // Legend: heading, colour bar with ticks, rows.
    let [lx, ly] = f.legend;
    font::draw_text(
        &mut img,
        lx,
        ly,
        "L² stretch per triangle",
        SMALL_BOLD,
        TEXT_COLOR,
    );
    font::draw_text(
        &mut img,
        lx,
        ly + 20,
        "(area-normalised, log scale)",
        SMALL,
        NOTE_COLOR,
    );
    let top = ly + BAR_TOP;
    let h = f.bar_height;
    for j in 0..h {
        let t = (h - 1 - j) as f64 / (h - 1) as f64;
        let c = crate::colormap::viridis(t);
        img.fill_rect(lx, top + j, lx + BAR_WIDTH, top + j + 1, c);
    }
    outline(
        &mut img,
        lx - 1,
        top - 1,
        lx + BAR_WIDTH + 1,
        top + h + 1,
        NOTE_COLOR,
    );
    for (y, label) in scene.ticks() {
        img.fill_rect(lx + BAR_WIDTH + 1, y, lx + BAR_WIDTH + 7, y + 1, TEXT_COLOR);
        font::draw_text(
            &mut img,
            lx + BAR_WIDTH + 11,
            y - 9,
            &label,
            SMALL,
            TEXT_COLOR,
        );
    }
    let mut y = top + h + 24;
    for (kind, color, text) in scene.legend_rows() {
        match kind {
            0 => img.fill_rect(lx, y + 3, lx + 18, y + 15, color),
            1 => img.fill_rect(lx, y + 8, lx + 18, y + 10, color),
            _ => {}
        }
        let x = if kind == 2 { lx } else { lx + 26 };
        let c = if kind == 2 { NOTE_COLOR } else { TEXT_COLOR };
        font::draw_text(&mut img, x, y, &text, SMALL, c);
        y += ROW;
    }
    img
}

fn outline(img: &mut Image, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
    img.fill_rect(x0, y0, x1, y0 + 1, c);
    img.fill_rect(x0, y1 - 1, x1, y1, c);
    img.fill_rect(x0, y0, x0 + 1, y1, c);
    img.fill_rect(x1 - 1, y0, x1, y1, c);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colormap::viridis;

    /// A flat n × n grid on [0, 1]² with UV = (x, y).
    type Grid = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[f64; 2]>);

    fn grid(n: usize) -> Grid {
        let m = alof::shapes::grid(n, n, 1.0, 1.0);
        let uv = m.positions.iter().map(|p| [p[0], p[1]]).collect();
        (m.positions, m.triangles, uv)
    }

    fn centroid(q: [[f64; 2]; 3]) -> [f64; 2] {
        [
            (q[0][0] + q[1][0] + q[2][0]) / 3.0,
            (q[0][1] + q[1][1] + q[2][1]) / 3.0,
        ]
    }

    fn pixel(img: &Image, p: [f64; 2]) -> [u8; 3] {
        img.get(p[0].floor() as u32, p[1].floor() as u32).unwrap()
    }

    fn close(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
        (0..3).all(|k| (i32::from(a[k]) - i32::from(b[k])).abs() <= tol)
    }

    #[test]
    fn coloured_values_are_the_metrics_stretch() {
        // A curved patch mapped by its parameter domain: stretch varies over the triangles.
        let m = alof::shapes::cylinder_patch(1.0, 2.0, 1.5, 12, 8);
        let uv: Vec<[f64; 2]> = (0..=8)
            .flat_map(|j| (0..=12).map(move |i| [i as f64 / 12.0 * 0.7, j as f64 / 8.0 * 1.5]))
            .collect();
        assert_eq!(uv.len(), m.positions.len());
        let mesh = UvMesh::new(&m.positions, &m.triangles, &uv, &m.triangles).unwrap();
        let scene = prepare(&mesh, &LayoutOptions::default()).unwrap();
        let per = alof::metrics::per_triangle(&m.positions, &m.triangles, &uv, &m.triangles);
        let (mut num, mut den) = (0.0, 0.0);
        for (t, tri) in scene.tris.iter().enumerate() {
            let Fill::Stretch(s) = tri.fill else {
                panic!("{:?}", tri.fill)
            };
            num += per[t].area_3d * s * s;
            den += per[t].area_3d;
        }
        // The A₃-weighted RMS of the coloured values is the metrics' L².
        let l2 = (num / den).sqrt();
        assert!(
            (l2 - scene.stats.distortion.l2).abs() < 1e-12,
            "{l2} vs {}",
            scene.stats.distortion.l2
        );
        assert!(scene.stats.distortion.l2 > 1.01);
        // The range holds 1 and the data's spread.
        assert!(scene.stats.scale.lo <= 1.0 && scene.stats.scale.hi >= 1.05);
    }

    #[test]
    fn a_flipped_triangle_gets_the_flip_colour_at_its_centroid() {
        let (p, t, uv) = grid(6);
        let mut uv_t = t.clone();
        let flipped = 25;
        uv_t[flipped].swap(1, 2);
        let mesh = UvMesh::new(&p, &t, &uv, &uv_t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(300)).unwrap();
        assert_eq!(r.stats.distortion.flipped, 1);
        let c = centroid(mesh.uv_corners(flipped));
        assert_eq!(pixel(&r.image, r.stats.pixel_of(c)), FLIP_COLOR);
        // Its neighbours far from it keep the stretch colour of an isometry (1.0).
        let other = centroid(mesh.uv_corners(3));
        let expected = r.stats.scale.color(1.0);
        assert!(close(pixel(&r.image, r.stats.pixel_of(other)), expected, 2));
        // Without the flip, no pixel has the flip colour.
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(300)).unwrap();
        assert_eq!(r.stats.distortion.flipped, 0);
        let [x0, y0] = r.stats.pixel_of([0.0, 1.0]);
        let [x1, y1] = r.stats.pixel_of([1.0, 0.0]);
        for y in y0 as u32..y1 as u32 {
            for x in x0 as u32..x1 as u32 {
                assert_ne!(r.image.get(x, y), Some(FLIP_COLOR));
            }
        }
    }

    #[test]
    fn a_mirrored_chart_is_named() {
        let (p, t, uv) = grid(3);
        let mirrored: Vec<[f64; 2]> = uv.iter().map(|q| [-q[0], q[1]]).collect();
        let mesh = UvMesh::new(&p, &t, &mirrored, &t).unwrap();
        let scene = prepare(&mesh, &LayoutOptions::default().with_size(100)).unwrap();
        assert_eq!(scene.stats.mirrored_charts, 1);
        assert_eq!(scene.stats.distortion.flipped, t.len());
        assert!(
            scene
                .legend_rows()
                .iter()
                .any(|r| r.2 == "1 mirrored chart (reflected)")
        );
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let scene = prepare(&mesh, &LayoutOptions::default().with_size(100)).unwrap();
        assert_eq!(scene.stats.mirrored_charts, 0);
    }

    #[test]
    fn picture_size_follows_the_option_and_the_aspect() {
        let (p, t, mut uv) = grid(4);
        for q in &mut uv {
            q[1] *= 0.5; // a 2:1 layout
        }
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(400)).unwrap();
        assert!((r.stats.pixels_per_uv - 400.0).abs() < 1e-9);
        // Corners of the UV box land PAD inside the plot frame.
        let a = r.stats.pixel_of([0.0, 0.5]);
        let b = r.stats.pixel_of([1.0, 0.0]);
        assert_eq!(b[0] - a[0], 400.0);
        assert_eq!(b[1] - a[1], 200.0);
        assert!(r.image.width() as f64 > b[0] + LEGEND_WIDTH as f64);
        // The plot area outside the triangles is background, inside is coloured.
        assert_eq!(pixel(&r.image, [a[0] - 4.0, a[1] + 50.0]), BACKGROUND);
        assert_ne!(pixel(&r.image, [a[0] + 100.0, a[1] + 100.0]), BACKGROUND);
    }

    #[test]
    fn seams_and_boundaries_are_told_apart() {
        // Cut the grid along x = 0.5 in UV: triangles right of it get their own, shifted
        // texture coordinates, so the cut is a seam and there are two charts.
        let n = 4;
        let (p, t, uv) = grid(n);
        let mut uv2 = uv.clone();
        uv2.extend(uv.iter().map(|q| [q[0] + 0.25, q[1]]));
        let shift = uv.len() as u32;
        let uv_t: Vec<[u32; 3]> = t
            .iter()
            .map(|tri| {
                let cx: f64 = tri.iter().map(|&v| p[v as usize][0]).sum::<f64>() / 3.0;
                if cx > 0.5 {
                    tri.map(|v| v + shift)
                } else {
                    *tri
                }
            })
            .collect();
        let mesh = UvMesh::new(&p, &t, &uv2, &uv_t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(500)).unwrap();
        assert_eq!(r.stats.charts, 2);
        // Both sides of the cut are seams: 2 × n edges; the square's border is 4n edges.
        assert_eq!(r.stats.seam_edges, 2 * n);
        assert_eq!(r.stats.boundary_edges, 4 * n);
        // The middle of a seam edge is orange, the middle of a border edge black.
        let seam_mid = r.stats.pixel_of([0.5, 0.375]);
        let c = pixel(&r.image, seam_mid);
        assert!(
            c[0] > 220 && (100..200).contains(&c[1]) && c[2] < 130,
            "{c:?}"
        );
        let border_mid = r.stats.pixel_of([0.125, 0.0]);
        assert!(
            close(pixel(&r.image, border_mid), BOUNDARY_COLOR, 60),
            "{:?}",
            pixel(&r.image, border_mid)
        );
    }

    #[test]
    fn nan_uvs_are_left_out_and_counted() {
        let (p, t, mut uv) = grid(4);
        uv[6] = [f64::NAN, 0.3];
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(200)).unwrap();
        let with_6 = t.iter().filter(|tri| tri.contains(&6)).count();
        assert_eq!(r.stats.non_finite_uv, with_6);
        assert_eq!(r.stats.filled, t.len() - with_6);
        // Every UV NaN: a clear error.
        let nan = vec![[f64::NAN, f64::NAN]; uv.len()];
        let mesh = UvMesh::new(&p, &t, &nan, &t).unwrap();
        let e = render_layout(&mesh, &LayoutOptions::default()).unwrap_err();
        assert!(matches!(e, RenderError::NothingToDraw(_)));
        assert!(e.to_string().contains("finite texture coordinates"), "{e}");
    }

    #[test]
    fn zero_area_triangles_are_drawn_as_edges_in_the_flip_colour() {
        let (p, t, mut uv) = grid(3);
        // Collapse the UV of one interior vertex onto a neighbour's: its triangles with that
        // neighbour become zero-area.
        uv[5] = uv[6];
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(300)).unwrap();
        assert!(r.stats.distortion.zero_area >= 1);
        assert!(r.stats.distortion.linf.is_infinite());
        // Magenta at the collapsed vertex, where the zero-area triangles' edges meet.
        let c = pixel(&r.image, r.stats.pixel_of(uv[6]));
        assert!(c[0] > 150 && c[1] < 100 && c[2] > 150, "{c:?}");
    }

    #[test]
    fn degenerate_layouts_and_options_are_errors_not_panics() {
        let (p, t, _) = grid(2);
        let point = vec![[0.5, 0.5]; p.len()];
        let mesh = UvMesh::new(&p, &t, &point, &t).unwrap();
        assert!(matches!(
            render_layout(&mesh, &LayoutOptions::default()),
            Err(RenderError::DegenerateExtent { .. })
        ));
        let huge: Vec<[f64; 2]> = (0..p.len())
            .map(|i| [if i % 2 == 0 { -1e308 } else { 1e308 }, 0.0])
            .collect();
        let mesh = UvMesh::new(&p, &t, &huge, &t).unwrap();
        assert!(render_layout(&mesh, &LayoutOptions::default()).is_err());
        let empty = UvMesh::new(&p, &[], &point, &[]).unwrap();
        assert!(matches!(
            render_layout(&empty, &LayoutOptions::default()),
            Err(RenderError::NothingToDraw(_))
        ));
        let (p, t, uv) = grid(2);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        for opts in [
            LayoutOptions::default().with_size(10),
            LayoutOptions::default().with_supersample(0),
            LayoutOptions::default().with_range(Some(StretchScale { lo: 2.0, hi: 1.0 })),
            LayoutOptions::default().with_range(Some(StretchScale {
                lo: f64::NAN,
                hi: 1.0,
            })),
        ] {
            assert!(matches!(
                render_layout(&mesh, &opts),
                Err(RenderError::BadOption(_))
            ));
        }
        // A collinear layout (every triangle zero-area) is drawn, not refused.
        let line: Vec<[f64; 2]> = p.iter().map(|q| [q[0] + q[1], 0.0]).collect();
        let mesh = UvMesh::new(&p, &t, &line, &t).unwrap();
        let r = render_layout(&mesh, &LayoutOptions::default().with_size(100)).unwrap();
        assert_eq!(r.stats.distortion.zero_area, t.len());
    }

    #[test]
    fn the_legend_shows_the_colour_bar_from_bottom_to_top() {
        let (p, t, uv) = grid(3);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let opts = LayoutOptions::default().with_size(300).with_title("grid");
        let scene = prepare(&mesh, &opts).unwrap();
        let img = draw(&scene, 2);
        let [lx, ly] = scene.frame.legend;
        let top = ly + BAR_TOP;
        let x = (lx + BAR_WIDTH / 2) as u32;
        assert_eq!(img.get(x, top as u32), Some(viridis(1.0)));
        assert_eq!(
            img.get(x, (top + scene.frame.bar_height - 1) as u32),
            Some(viridis(0.0))
        );
        assert!(scene.ticks().len() >= 3);
        assert!(
            scene
                .figures()
                .starts_with("L² 1.0000   L∞ 1.000   flipped 0   zero-area 0")
        );
    }
}
