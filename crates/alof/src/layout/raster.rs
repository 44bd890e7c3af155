//! Texel-grid atlas packing: charts placed rigidly on a `resolution × resolution` grid of
//! texels with at least `padding` empty texels between any two charts, as a texture atlas
//! needs (the layout of `alof atlas`, in the manner of xatlas).
//!
//! Units: chart points arrive in *surface units* (a chart's UV area ≈ its 3D area); a density
//! `s` in texels per unit maps them to texel coordinates, texel (i, j) being the square
//! [i, i + 1] × [j, j + 1]; the output UVs are texel coordinates / resolution, in [0, 1]².
//!
//! - [`pack_texels`] rasterizes each chart conservatively (every texel a triangle meets),
//!   tries it in 4 or 8 orientations (up to 20 for some rules) and drops it into the free
//!   place of the grid (holes included) with the lowest top and the fewest empty texels
//!   trapped under it, its raw footprint kept off the padded footprints of the charts already
//!   placed; where one greedy rule (chart order, score weight, orientations) does not place
//!   every chart, up to three others are tried; without a fixed density, it searches the
//!   largest one at which everything fits.
//! - [`check_texel_padding`] checks a packed atlas independently of the packer.

use super::pack::{convex_hull, min_area_rotation, min_square_rotation};
use crate::geom::signed_area_uv;
use rayon::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// Margin, in texels, by which the packer grows every texel square when it rasterizes: its
/// footprints contain those of [`check_texel_padding`] (δ = 0) despite the rounding of the
/// output UVs (≈ 1e-13 texels at resolution 2¹⁶).
const DELTA: f64 = 1e-7;
/// Most densities tried by the geometric descent of [`pack_texels`] (factor [`DESCENT`]).
const MAX_DESCENT: u32 = 40;
/// Factor between two densities of the descent: 0.9^40 ≈ 1.5 % of the upper bound.
const DESCENT: f64 = 0.9;
/// Bisection steps (on log s) after the descent: the density is then within a factor
/// 0.9^(1/2⁶) ≈ 0.9984 of the largest feasible one the packer finds (the utilization within
/// 0.33%; each bisection is a full packing when it succeeds, 0.15–0.6 s on the shared meshes).
const BISECTIONS: u32 = 6;
/// The rows of the taller grid in which a fixed density that does not fit is packed again to
/// report how many rows it needs, in units of the resolution.
const OVERFLOW_ROWS: u32 = 16;

/// Options of [`pack_texels`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct TexelOptions {
    /// Side of the atlas in texels. Default 1024.
    pub resolution: u32,
    /// Least number of empty texels between two charts (Chebyshev distance between their
    /// texels > padding). No margin is kept to the atlas border. Default 2.
    pub padding: u32,
    /// Fixed density in texels per surface unit; `None` (the default): the largest density at
    /// which all charts fit.
    pub texels_per_unit: Option<f64>,
}

impl TexelOptions {
    /// 1024 × 1024 texels, padding 2, automatic density.
    pub const DEFAULT: TexelOptions = TexelOptions {
        resolution: 1024,
        padding: 2,
        texels_per_unit: None,
    };

    /// With the atlas side `resolution` (texels).
    pub fn with_resolution(mut self, resolution: u32) -> Self {
        self.resolution = resolution;
        self
    }

    /// With `padding` empty texels between charts.
    pub fn with_padding(mut self, padding: u32) -> Self {
        self.padding = padding;
        self
    }

    /// With a fixed density (texels per surface unit), or `None` for the largest that fits.
    pub fn with_texels_per_unit(mut self, texels_per_unit: Option<f64>) -> Self {
        self.texels_per_unit = texels_per_unit;
        self
    }
}

impl Default for TexelOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What [`pack_texels`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelPacking {
    /// Density used, texels per surface unit (0 when there was no chart to place and none
    /// was given).
    pub texels_per_unit: f64,
    /// Side of the atlas in texels.
    pub resolution: u32,
    /// Least number of empty texels between two charts.
    pub padding: u32,
    /// Height of the packed area in texels (≤ resolution): the top of the highest chart box.
    pub rows_used: u32,
    /// Σ chart areas (exact triangle areas, in texels², i.e. surface area · s²) / resolution².
    pub utilization: f64,
    /// Angle each chart was turned by, radians in (−π, π] (0 for charts without points).
    pub rotations: Vec<f64>,
    /// Densities tried (each a packing attempt by one rule or, up to 128 charts, in the
    /// bisection and at a fixed density, up to four in turn): at most 1 + 40 (descent) + 6
    /// (bisection) = 47 with an automatic density, 1 with a fixed one.
    pub tries: u32,
}

/// Why [`pack_texels`] failed; nothing has moved then.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TexelError {
    /// `resolution` is 0.
    #[error("the atlas resolution is 0: give at least 1 texel (e.g. --resolution 1024)")]
    ZeroResolution,
    /// The fixed density is not a positive finite number.
    #[error("texels per unit {0} is not a positive finite number")]
    BadDensity(f64),
    /// `charts` and `triangles` differ in length.
    #[error("{charts} charts but {triangles} triangle lists: give one list per chart")]
    LengthMismatch {
        /// `charts.len()`.
        charts: usize,
        /// `triangles.len()`.
        triangles: usize,
    },
    /// A point is NaN or infinite.
    #[error("point {point} of chart {chart} is not finite ({position:?}): flatten it again")]
    NonFinite {
        /// Chart index.
        chart: usize,
        /// Point index in the chart.
        point: usize,
        /// Its coordinates.
        position: [f64; 2],
    },
    /// A triangle refers to a point the chart does not have.
    #[error(
        "triangle {triangle} of chart {chart} refers to point {index}, but the chart has {points} points"
    )]
    BadIndex {
        /// Chart index.
        chart: usize,
        /// Triangle index in the chart.
        triangle: usize,
        /// The offending point index.
        index: u32,
        /// Points of the chart.
        points: usize,
    },
    /// At the fixed density a chart's box is longer than the atlas side.
    #[error(
        "chart {chart} is {texels} texels long at {texels_per_unit} texels per unit, more than \
         --resolution {resolution}: lower the texels per unit or raise the resolution"
    )]
    ChartTooLarge {
        /// Chart index.
        chart: usize,
        /// Its longer box side in texels.
        texels: u32,
        /// The density asked for.
        texels_per_unit: f64,
        /// The atlas side.
        resolution: u32,
    },
    /// At the fixed density the charts do not fit in the atlas.
    #[error(
        "the charts need {} rows at {texels_per_unit} texels per unit, more than --resolution \
         {resolution}: lower the texels per unit or raise the resolution",
        rows.map_or_else(|| format!("more than {}", OVERFLOW_ROWS as u64 * *resolution as u64), |r| r.to_string())
    )]
    DoesNotFit {
        /// Rows the packer needed in a grid `resolution` wide (`None`: more than
        /// 16 · resolution).
        rows: Option<u32>,
        /// The density asked for.
        texels_per_unit: f64,
        /// The atlas side.
        resolution: u32,
    },
    /// No density tried lets all charts fit (too many charts for the resolution and the
    /// padding: each takes at least (1 + padding)² texels).
    #[error(
        "the {charts} charts do not fit in {resolution}×{resolution} texels with padding \
         {padding}, even at {texels_per_unit:.3e} texels per unit ({tries} densities tried): \
         raise the resolution or lower the padding"
    )]
    NoFit {
        /// Number of charts with points.
        charts: usize,
        /// The atlas side.
        resolution: u32,
        /// The padding.
        padding: u32,
        /// The smallest density tried.
        texels_per_unit: f64,
        /// Densities tried.
        tries: u32,
    },
}

/// What [`check_texel_padding`] found. The atlas is correct when [`PaddingCheck::is_ok`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PaddingCheck {
    /// Texels covered by some chart that lie within Chebyshev distance `padding` of a texel
    /// of another chart (a texel covered by two charts counts too).
    pub conflicting_texels: usize,
    /// UV points outside [0, 1]² or not finite.
    pub points_outside: usize,
    /// Triangles skipped: an index past `uv`, no chart in `chart_of_triangle`, the chart
    /// number `u32::MAX`, or a non-finite point.
    pub invalid_triangles: usize,
    /// Texels covered by at least one chart.
    pub covered_texels: usize,
    /// Two charts that come too close (at the first conflicting texel, in row-major order).
    pub first_conflict: Option<[u32; 2]>,
}

impl PaddingCheck {
    /// No conflict, no point outside, no invalid triangle.
    pub fn is_ok(&self) -> bool {
        self.conflicting_texels == 0 && self.points_outside == 0 && self.invalid_triangles == 0
    }
}

/// Calls `f(i, j)` for every texel (i, j) with i < `width`, j < `height` whose square
/// [i − δ, i + 1 + δ] × [j − δ, j + 1 + δ] meets the closed triangle `t` (texel coordinates),
/// by the separating-axis theorem: the two axes (the candidate texels are those of the
/// triangle's bounding box) and the three edge normals n, on which the triangle projects to
/// [min, max] of n·vertex and the square to n·centre ± (1/2 + δ)(|nₓ| + |n_y|). Slivers and
/// degenerate triangles mark every texel they touch (a point marks up to 4 texels when it
/// lies on texel corners). A box one texel wide or high is marked whole without tests.
fn for_each_texel(
    t: [[f64; 2]; 3],
    delta: f64,
    width: u32,
    height: u32,
    mut f: impl FnMut(u32, u32),
) {
    let lo = [0, 1].map(|k| t[0][k].min(t[1][k]).min(t[2][k]));
    let hi = [0, 1].map(|k| t[0][k].max(t[1][k]).max(t[2][k]));
    // Texels i with i − δ ≤ max and i + 1 + δ ≥ min.
    let first = [0, 1].map(|k| (lo[k] - 1.0 - delta).ceil());
    let last = [0, 1].map(|k| (hi[k] + delta).floor());
    let thin = first[0] == last[0] || first[1] == last[1];
    let (i0, i1) = (first[0].max(0.0), last[0].min(width as f64 - 1.0));
    let (j0, j1) = (first[1].max(0.0), last[1].min(height as f64 - 1.0));
    if !(i0 <= i1 && j0 <= j1) {
        return;
    }
    let (i0, i1, j0, j1) = (i0 as u32, i1 as u32, j0 as u32, j1 as u32);
    if thin {
        // The triangle lies within one column (row) and spans the rows (columns) of its box.
        for j in j0..=j1 {
            for i in i0..=i1 {
                f(i, j);
            }
        }
        return;
    }
    let axes = [0, 1, 2].map(|e| {
        let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
        let n = [a[1] - b[1], b[0] - a[0]];
        let (da, dc) = (n[0] * a[0] + n[1] * a[1], n[0] * c[0] + n[1] * c[1]);
        let r = (0.5 + delta) * (n[0].abs() + n[1].abs());
        (n, da.min(dc) - r, da.max(dc) + r)
    });
    for j in j0..=j1 {
        let cy = j as f64 + 0.5;
        for i in i0..=i1 {
            let cx = i as f64 + 0.5;
            if axes.iter().all(|&(n, lo, hi)| {
                let d = n[0] * cx + n[1] * cy;
                d >= lo && d <= hi
            }) {
                f(i, j);
            }
        }
    }
}

/// Calls `f(j, i₀, i₁)` for every row j < `height` of texels that the closed triangle `t`
/// (texel coordinates) meets, with the texels i₀ ≤ i ≤ i₁ (< `width`) of that row whose
/// square [i − δ, i + 1 + δ] × [j − δ, j + 1 + δ] it meets: the set [`for_each_texel`]
/// visits, row by row. A convex set meets an axis-parallel box exactly where its slice by the
/// box's slab of rows, y ∈ [j − δ, j + 1 + δ], meets the box's columns; that slice's x-extent
/// comes from the vertices inside the slab and the edges' crossings of its two lines. Cost
/// O(rows) per triangle whatever its size in texels.
fn for_each_texel_row(
    t: [[f64; 2]; 3],
    delta: f64,
    width: u32,
    height: u32,
    mut f: impl FnMut(u32, u32, u32),
) {
    let lo = t[0][1].min(t[1][1]).min(t[2][1]);
    let hi = t[0][1].max(t[1][1]).max(t[2][1]);
    let (j0, j1) = (
        (lo - 1.0 - delta).ceil().max(0.0),
        (hi + delta).floor().min(height as f64 - 1.0),
    );
    if j0 > j1 || width == 0 {
        return;
    }
    for j in j0 as u32..=j1 as u32 {
        let (y0, y1) = (j as f64 - delta, j as f64 + 1.0 + delta);
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for e in 0..3 {
            let (p, q) = (t[e], t[(e + 1) % 3]);
            if p[1] >= y0 && p[1] <= y1 {
                x0 = x0.min(p[0]);
                x1 = x1.max(p[0]);
            }
            for y in [y0, y1] {
                if (p[1] - y) * (q[1] - y) < 0.0 {
                    let x = p[0] + (y - p[1]) / (q[1] - p[1]) * (q[0] - p[0]);
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                }
            }
        }
        // Texels i with i − δ ≤ x1 and i + 1 + δ ≥ x0.
        let (i0, i1) = (
            (x0 - 1.0 - delta).ceil().max(0.0),
            (x1 + delta).floor().min(width as f64 - 1.0),
        );
        if i0 <= i1 {
            f(j, i0 as u32, i1 as u32);
        }
    }
}

/// A `width × height` bit raster, row-major, `words` u64 per row, bit i of a row in word
/// i / 64 at bit i % 64.
struct Bitmap {
    width: u32,
    height: u32,
    words: usize,
    bits: Vec<u64>,
}

impl Bitmap {
    fn new(width: u32, height: u32) -> Self {
        let words = (width as usize).div_ceil(64);
        Bitmap {
            width,
            height,
            words,
            bits: vec![0; words * height as usize],
        }
    }

    #[cfg(test)]
    fn set(&mut self, i: u32, j: u32) {
        self.bits[j as usize * self.words + i as usize / 64] |= 1 << (i % 64);
    }

    /// Sets texels i₀ ≤ i ≤ i₁ of row j.
    fn set_span(&mut self, j: u32, i0: u32, i1: u32) {
        let row = &mut self.bits[j as usize * self.words..(j as usize + 1) * self.words];
        let (w0, w1) = (i0 as usize / 64, i1 as usize / 64);
        for (w, word) in row.iter_mut().enumerate().take(w1 + 1).skip(w0) {
            let mut m = !0u64;
            if w == w0 {
                m &= !0u64 << (i0 % 64);
            }
            if w == w1 && i1 % 64 != 63 {
                m &= (1u64 << (i1 % 64 + 1)) - 1;
            }
            *word |= m;
        }
    }

    /// The runs [lo, hi] (inclusive) of set texels of every row, `runs[starts[j]..starts[j + 1]]`
    /// for row j, from the words (O(words + runs)).
    fn row_runs(&self) -> (Vec<u32>, Vec<[u32; 2]>) {
        let mut starts = Vec::with_capacity(self.height as usize + 1);
        let mut runs = Vec::new();
        for j in 0..self.height {
            starts.push(runs.len() as u32);
            let row = &self.bits[j as usize * self.words..(j as usize + 1) * self.words];
            let mut open: Option<u32> = None;
            for (w, &word) in row.iter().enumerate() {
                let base = w as u32 * 64;
                let mut i = 0u32;
                while i < 64 {
                    let rest = word >> i;
                    let run = if open.is_some() {
                        rest.trailing_ones()
                    } else {
                        rest.trailing_zeros()
                    };
                    let run = run.min(64 - i);
                    if run == 0 {
                        // The bit at i starts (or ends) a run.
                        match open {
                            None => open = Some(base + i),
                            Some(a) => {
                                runs.push([a, base + i - 1]);
                                open = None;
                            }
                        }
                        continue;
                    }
                    i += run;
                }
            }
            if let Some(a) = open {
                runs.push([a, self.width - 1]);
            }
        }
        starts.push(runs.len() as u32);
        (starts, runs)
    }

    /// The runs of set texels of every column, as [`Bitmap::row_runs`] gives those of rows.
    fn column_runs(&self) -> (Vec<u32>, Vec<[u32; 2]>) {
        let mut starts = Vec::with_capacity(self.width as usize + 1);
        let mut runs = Vec::new();
        for i in 0..self.width {
            starts.push(runs.len() as u32);
            let (w, bit) = (i as usize / 64, i % 64);
            let mut open: Option<u32> = None;
            for j in 0..self.height {
                let set = self.bits[j as usize * self.words + w] >> bit & 1 == 1;
                match (set, open) {
                    (true, None) => open = Some(j),
                    (false, Some(a)) => {
                        runs.push([a, j - 1]);
                        open = None;
                    }
                    _ => {}
                }
            }
            if let Some(a) = open {
                runs.push([a, self.height - 1]);
            }
        }
        starts.push(runs.len() as u32);
        (starts, runs)
    }

    #[cfg(test)]
    fn get(&self, i: u32, j: u32) -> bool {
        self.bits[j as usize * self.words + i as usize / 64] >> (i % 64) & 1 == 1
    }
}

/// A chart's texel footprint in one orientation, in its own `width × height` frame, as the
/// sorted, disjoint runs `[lo, hi]` (inclusive rows) of each column: column c's runs are
/// `spans[starts[c]..starts[c + 1]]`.
struct Footprint {
    width: u32,
    height: u32,
    starts: Vec<u32>,
    spans: Vec<[u32; 2]>,
    texels: u64,
}

impl Footprint {
    fn column(&self, c: u32) -> &[[u32; 2]] {
        &self.spans[self.starts[c as usize] as usize..self.starts[c as usize + 1] as usize]
    }
}

/// The footprint of `base` turned `k` quarter turns counter-clockwise within its box: texel
/// (i, j) of the base goes to (h − 1 − j, i) per turn (h the base's height), as the points
/// go (x, y) ↦ (h − y, x) (see [`turn_point`]).
#[cfg(test)]
fn turned_footprint(base: &Bitmap, k: u8) -> Footprint {
    let (bw, bh) = (base.width, base.height);
    let (width, height) = if k % 2 == 0 { (bw, bh) } else { (bh, bw) };
    // The base texel shown at (i, j) of the turned frame.
    let source = |i: u32, j: u32| match k {
        0 => (i, j),
        1 => (j, bh - 1 - i),
        2 => (bw - 1 - i, bh - 1 - j),
        _ => (bw - 1 - j, i),
    };
    let mut starts = Vec::with_capacity(width as usize + 1);
    let mut spans = Vec::new();
    let mut texels = 0u64;
    for i in 0..width {
        starts.push(spans.len() as u32);
        let mut run: Option<u32> = None;
        for j in 0..height {
            let (si, sj) = source(i, j);
            match (base.get(si, sj), run) {
                (true, None) => run = Some(j),
                (false, Some(a)) => {
                    spans.push([a, j - 1]);
                    texels += (j - a) as u64;
                    run = None;
                }
                _ => {}
            }
        }
        if let Some(a) = run {
            spans.push([a, height - 1]);
            texels += (height - a) as u64;
        }
    }
    starts.push(spans.len() as u32);
    Footprint {
        width,
        height,
        starts,
        spans,
        texels,
    }
}

/// The footprints of `base` turned 0, 1, 2 and 3 quarter turns counter-clockwise within its
/// box, as [`turned_footprint`] makes them one by one, from the runs of its rows and columns:
/// turned once, column i is base row h − 1 − i (rows of the turned frame = base columns);
/// twice, column i is base column w − 1 − i read downwards; three times, column i is base
/// row i read from its right end.
fn turned_footprints(base: &Bitmap) -> [Footprint; 4] {
    let (bw, bh) = (base.width, base.height);
    let columns = base.column_runs();
    let rows = base.row_runs();
    let build = |width: u32,
                 height: u32,
                 (starts, runs): &(Vec<u32>, Vec<[u32; 2]>),
                 pick: &dyn Fn(u32) -> u32,
                 flip: Option<u32>| {
        let mut fp_starts = Vec::with_capacity(width as usize + 1);
        let mut spans = Vec::with_capacity(runs.len());
        let mut texels = 0u64;
        for i in 0..width {
            fp_starts.push(spans.len() as u32);
            let src = pick(i) as usize;
            let line = &runs[starts[src] as usize..starts[src + 1] as usize];
            match flip {
                None => spans.extend_from_slice(line),
                Some(len) => {
                    spans.extend(line.iter().rev().map(|r| [len - 1 - r[1], len - 1 - r[0]]))
                }
            }
            texels += line.iter().map(|r| (r[1] - r[0] + 1) as u64).sum::<u64>();
        }
        fp_starts.push(spans.len() as u32);
        Footprint {
            width,
            height,
            starts: fp_starts,
            spans,
            texels,
        }
    };
    [
        build(bw, bh, &columns, &|i| i, None),
        build(bh, bw, &rows, &|i| bh - 1 - i, None),
        build(bw, bh, &columns, &|i| bw - 1 - i, Some(bh)),
        build(bh, bw, &rows, &|i| i, Some(bw)),
    ]
}

/// Point `p` of a box `size` (texels, integer sides) turned `k` quarter turns
/// counter-clockwise within the box: (x, y) ↦ (h − y, x) per turn, h the current height.
#[inline]
fn turn_point(p: [f64; 2], size: [u32; 2], k: u8) -> [f64; 2] {
    let (w, h) = (size[0] as f64, size[1] as f64);
    match k {
        0 => p,
        1 => [h - p[1], p[0]],
        2 => [w - p[0], h - p[1]],
        _ => [p[1], w - p[0]],
    }
}

/// A chart ready to be rasterized at any density, in one of its orientations
/// ([`Prepared::variants`]): its points turned about their centroid, `r = R(p − g)` (surface
/// units), and their bounding box.
struct Prepared {
    turned: Vec<[f64; 2]>,
    /// One of the [`EXTRA_ANGLES`] orientations, tried only by the rules that ask for them
    /// ([`Rule::every_angle`]).
    extra: bool,
    lo: [f64; 2],
    size: [f64; 2],
    angle: f64,
    /// Σ |triangle area|, surface units².
    area: f64,
}

/// A square orientation is kept beside the minimum-area rectangle's only where it shrinks the
/// chart's longer side by more than this fraction.
const SQUARE_GAIN: f64 = 1e-3;
/// Orientations between the minimum-area rectangle's quarter turns that [`Rule::every_angle`]
/// adds: the rectangle's orientation turned by k · π / 8, k = 1, 2, 3 (with the quarter
/// turns, every 22.5°).
const EXTRA_ANGLES: usize = 3;

impl Prepared {
    /// The chart's orientations tried by the packer: turned about its centroid to its
    /// minimum-area rectangle (first), and, where that shrinks its longer side by more than
    /// [`SQUARE_GAIN`], to its smallest bounding square ([`min_square_rotation`]), which an
    /// elongated chart reaches near the diagonal; then, with `extra`, the [`EXTRA_ANGLES`]
    /// orientations between the rectangle's quarter turns (flagged `extra`).
    fn variants(points: &[[f64; 2]], triangles: &[[u32; 3]], extra: bool) -> Vec<Self> {
        let hull = convex_hull(points);
        let n = points.len().max(1) as f64;
        let g = points
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0] / n, s[1] + p[1] / n]);
        let area = triangles
            .iter()
            .map(|t| signed_area_uv(t.map(|v| points[v as usize])).abs())
            .sum();
        if hull.len() < 3 {
            return vec![Prepared::turned(points, g, (1.0, 0.0), area, false)];
        }
        let centred: Vec<[f64; 2]> = hull.iter().map(|p| [p[0] - g[0], p[1] - g[1]]).collect();
        let (c, s) = min_area_rotation(&centred);
        let base = Prepared::turned(points, g, (c, s), area, false);
        let square = Prepared::turned(points, g, min_square_rotation(&centred), area, false);
        let mut variants = if square.longer_side() < base.longer_side() * (1.0 - SQUARE_GAIN) {
            vec![base, square]
        } else {
            vec![base]
        };
        let angle = s.atan2(c);
        for k in (1..=EXTRA_ANGLES).filter(|_| extra) {
            let a = angle + FRAC_PI_2 * k as f64 / (EXTRA_ANGLES + 1) as f64;
            variants.push(Prepared::turned(points, g, (a.cos(), a.sin()), area, true));
        }
        variants
    }

    /// The longer side of the chart's bounding box in this orientation (surface units).
    fn longer_side(&self) -> f64 {
        self.size[0].max(self.size[1])
    }

    /// The chart turned by (c, s) = (cos α, sin α) about `g`; `area` its Σ |triangle area|
    /// (the same in every orientation) and `extra` the flag of [`Prepared::extra`].
    fn turned(
        points: &[[f64; 2]],
        g: [f64; 2],
        (c, s): (f64, f64),
        area: f64,
        extra: bool,
    ) -> Self {
        let turned: Vec<[f64; 2]> = points
            .iter()
            .map(|p| {
                let (x, y) = (p[0] - g[0], p[1] - g[1]);
                [c * x - s * y, s * x + c * y]
            })
            .collect();
        let (lo, hi) = super::bbox(&turned).unwrap_or(([0.0; 2], [0.0; 2]));
        Prepared {
            turned,
            extra,
            lo,
            size: [hi[0] - lo[0], hi[1] - lo[1]],
            angle: s.atan2(c),
            area,
        }
    }

    /// The texel box of the chart at density `s` (base orientation) and the offset that
    /// centres the chart in it: sides ⌈s·size + 4δ⌉, so that the points keep ≥ 2δ from the
    /// box's sides.
    fn frame(&self, s: f64) -> ([u32; 2], [f64; 2]) {
        let size =
            [0, 1].map(|k| (s * self.size[k] + 4.0 * DELTA).ceil().min(u32::MAX as f64) as u32);
        let offset = [0, 1].map(|k| (size[k] as f64 - s * self.size[k]) / 2.0);
        (size, offset)
    }

    /// Texel coordinates of the points at density `s` in the base frame.
    fn texel_points(&self, s: f64, offset: [f64; 2]) -> Vec<[f64; 2]> {
        self.turned
            .iter()
            .map(|p| {
                [
                    s * (p[0] - self.lo[0]) + offset[0],
                    s * (p[1] - self.lo[1]) + offset[1],
                ]
            })
            .collect()
    }
}

/// Triangles per task of the parallel rasterization (their bitmaps are OR-ed).
const RASTER_CHUNK: usize = 1 << 16;

/// The conservative footprint (δ = [`DELTA`]) of `triangles` over `points` in a `size` box.
fn rasterize(points: &[[f64; 2]], triangles: &[[u32; 3]], size: [u32; 2]) -> Bitmap {
    let draw = |tris: &[[u32; 3]]| {
        let mut bm = Bitmap::new(size[0], size[1]);
        for t in tris {
            let t = t.map(|v| points[v as usize]);
            for_each_texel_row(t, DELTA, size[0], size[1], |j, i0, i1| {
                bm.set_span(j, i0, i1)
            });
        }
        bm
    };
    if triangles.len() <= RASTER_CHUNK {
        return draw(triangles);
    }
    triangles
        .par_chunks(RASTER_CHUNK)
        .map(draw)
        .reduce_with(|mut a, b| {
            for (x, y) in a.bits.iter_mut().zip(&b.bits) {
                *x |= y;
            }
            a
        })
        .expect("more than one chunk")
}

/// Gap lengths 2⁰ … 2¹¹ of which [`Atlas`] keeps each column's lowest.
const GAP_LEVELS: usize = 12;

/// The grid being filled: column-major bits of the *padded* (dilated) footprints placed so
/// far, `words` u64 per column; per column, its floors (`floors[x][k]`: the lowest row at
/// which a run of at least 2ᵏ empty rows starts, `height` if none; k = 0 gives the lowest
/// empty row) and its top (its highest occupied row + 1, 0 when empty).
struct Atlas {
    width: u32,
    height: u32,
    words: usize,
    cols: Vec<u64>,
    floors: Vec<[u32; GAP_LEVELS]>,
    top: Vec<u32>,
}

/// The level of [`Atlas::floors`] that bounds where a run of `len` ≥ 1 rows can go: the
/// largest k with 2ᵏ ≤ len.
#[inline]
fn gap_level(len: u32) -> usize {
    (31 - len.leading_zeros() as usize).min(GAP_LEVELS - 1)
}

impl Atlas {
    fn new(width: u32, height: u32) -> Self {
        let words = (height as usize).div_ceil(64);
        Atlas {
            width,
            height,
            words,
            cols: vec![0; words * width as usize],
            floors: vec![column_floors(&vec![0; words], height); width as usize],
            top: vec![0; width as usize],
        }
    }

    fn column(&self, x: u32) -> &[u64] {
        &self.cols[x as usize * self.words..(x as usize + 1) * self.words]
    }

    /// The highest occupied row of column `x` within rows [lo, hi] (hi < height).
    fn highest(&self, x: u32, lo: u32, hi: u32) -> Option<u32> {
        let col = self.column(x);
        let (wl, wh) = (lo as usize / 64, hi as usize / 64);
        for w in (wl..=wh).rev() {
            let mut m = col[w];
            if w == wh && hi % 64 != 63 {
                m &= (1u64 << (hi % 64 + 1)) - 1;
            }
            if w == wl {
                m &= !0u64 << (lo % 64);
            }
            if m != 0 {
                return Some(w as u32 * 64 + 63 - m.leading_zeros());
            }
        }
        None
    }

    /// Marks rows [lo, hi] (hi < height) of column `x` as occupied.
    fn fill(&mut self, x: u32, lo: u32, hi: u32) {
        let base = x as usize * self.words;
        let (wl, wh) = (lo as usize / 64, hi as usize / 64);
        for w in wl..=wh {
            let mut m = !0u64;
            if w == wh && hi % 64 != 63 {
                m &= (1u64 << (hi % 64 + 1)) - 1;
            }
            if w == wl {
                m &= !0u64 << (lo % 64);
            }
            self.cols[base + w] |= m;
        }
    }

    /// The range [y₀, y₁] in which the lowest free y of `fp`, its left column at x, lies
    /// ([`Atlas::lowest_fit`]): y₀ = max over columns c of (floor_k − a_c) and
    /// y₁ = max (top − a_c), a_c the bottom of column c's first run, of ℓ_c rows, and
    /// floor_k the column's lowest start of 2ᵏ empty rows, k = ⌊log₂ ℓ_c⌋ ([`gap_level`]).
    /// Below y₀ a first run finds no such stretch of empty rows to lie in; at y₁ every run is
    /// above everything.
    fn fit_range(&self, fp: &Footprint, x: u32) -> [u32; 2] {
        let (mut y, mut above) = (0u32, 0u32);
        for c in 0..fp.width {
            if let Some(run) = fp.column(c).first() {
                let xc = (x + c) as usize;
                let floor = self.floors[xc][gap_level(run[1] - run[0] + 1)];
                y = y.max(floor.saturating_sub(run[0]));
                above = above.max(self.top[xc].saturating_sub(run[0]));
            }
        }
        [y, above.max(y)]
    }

    /// The y₀ of [`Atlas::fit_range`] over some columns of a footprint only, `samples` their
    /// (column, bottom of its first run, [`gap_level`] of that run's length): a lower bound
    /// of the lowest free y.
    fn fit_bound(&self, samples: &[(u32, u32, usize)], x: u32) -> u32 {
        samples.iter().fold(0, |y, &(c, a, level)| {
            y.max(self.floors[(x + c) as usize][level].saturating_sub(a))
        })
    }

    /// The lowest y ≤ `max_y` at which `fp`, its left column at x, meets no occupied texel,
    /// if any, `range` its [`Atlas::fit_range`]. From y₀, a fixed point: a run [a, b] of
    /// column c meeting occupied rows, the highest at h, forbids every y ∈ [y, h − a], so y
    /// jumps to h − a + 1 (y₁ at most); the columns are visited cyclically from the last one
    /// that collided, until all pass at the same y.
    fn lowest_fit(&self, fp: &Footprint, x: u32, range: [u32; 2], max_y: u32) -> Option<u32> {
        let [mut y, above] = range;
        let (mut c, mut clean) = (0u32, 0u32);
        while clean < fp.width && y < above {
            if y > max_y {
                return None;
            }
            // The lowest y' ≥ y at which every run of column c is free.
            let runs = fp.column(c);
            let start = y;
            let mut i = 0;
            let mut passed = 0;
            while passed < runs.len() && y <= max_y {
                let r = runs[i];
                match self.highest(x + c, r[0] + y, r[1] + y) {
                    Some(h) => {
                        y = h - r[0] + 1;
                        passed = 0;
                    }
                    None => {
                        passed += 1;
                        i = (i + 1) % runs.len();
                    }
                }
            }
            clean = if y == start { clean + 1 } else { 1 };
            c = (c + 1) % fp.width;
        }
        (y <= max_y).then_some(y)
    }

    /// The empty texels that `fp` placed at (x, y) would trap: in each of its columns, those
    /// between the bottom of its first run and the highest occupied texel below it (or the
    /// atlas's bottom row).
    #[cfg(test)]
    fn trapped(&self, fp: &Footprint, x: u32, y: u32) -> u64 {
        self.trapped_within(fp, x, y, u64::MAX).expect("no limit")
    }

    /// [`Atlas::trapped`], or `None` as soon as it exceeds `limit`.
    fn trapped_within(&self, fp: &Footprint, x: u32, y: u32, limit: u64) -> Option<u64> {
        let mut sum = 0u64;
        for c in 0..fp.width {
            let Some(run) = fp.column(c).first() else {
                continue;
            };
            let a = run[0] + y;
            let below = match a {
                0 => 0,
                _ => self.highest(x + c, 0, a - 1).map_or(0, |h| h + 1),
            };
            sum += (a - below) as u64;
            if sum > limit {
                return None;
            }
        }
        Some(sum)
    }

    /// Occupies the footprint `fp` placed at (x, y), dilated by `padding` (Chebyshev: each
    /// run grown by `padding` rows and copied to the `padding` columns on either side), and
    /// updates the floors and tops.
    fn place(&mut self, fp: &Footprint, x: u32, y: u32, padding: u32) {
        for c in 0..fp.width {
            let xc = x + c;
            for r in fp.column(c) {
                let lo = (y + r[0]).saturating_sub(padding);
                let hi = (y + r[1]).saturating_add(padding).min(self.height - 1);
                for xx in
                    xc.saturating_sub(padding)..=xc.saturating_add(padding).min(self.width - 1)
                {
                    self.fill(xx, lo, hi);
                }
            }
        }
        let end = (x + fp.width).saturating_add(padding).min(self.width);
        for xx in x.saturating_sub(padding)..end {
            let col = self.column(xx);
            let floors = column_floors(col, self.height);
            let top = (0..self.words)
                .rev()
                .find(|&w| col[w] != 0)
                .map_or(0, |w| w as u32 * 64 + 64 - col[w].leading_zeros());
            self.floors[xx as usize] = floors;
            self.top[xx as usize] = top;
        }
    }
}

/// A column's [`Atlas::floors`]: for each k, the lowest row at which 2ᵏ or more empty rows
/// start (`height` if none), from one scan of its runs of empty rows.
fn column_floors(col: &[u64], height: u32) -> [u32; GAP_LEVELS] {
    let mut floors = [height; GAP_LEVELS];
    // The first row ≥ r whose bit is `bit` (height if none).
    let next = |mut r: u32, bit: bool| {
        while r < height {
            let w = col[r as usize / 64] >> (r % 64);
            let run = if bit {
                w.trailing_zeros()
            } else {
                w.trailing_ones()
            };
            if run == 0 {
                return r;
            }
            // Runs to the word's end continue in the next word (and stop at its high bits).
            r += run.min(64 - r % 64);
        }
        height
    };
    let (mut r, mut set) = (0u32, 0usize);
    while set < GAP_LEVELS {
        let start = next(r, false);
        if start >= height {
            break;
        }
        let end = next(start, true).min(height);
        // The first run of at least 2ᵏ empty rows for every k up to this run's level.
        let level = gap_level(end - start);
        for floor in floors.iter_mut().take(level + 1).skip(set) {
            *floor = start;
        }
        set = set.max(level + 1);
        r = end;
    }
    floors
}

/// Where a chart went: `turns` quarter turns of its base frame, box lower-left at texel `at`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placement {
    /// Which of the chart's orientations ([`Prepared::variants`]).
    variant: u8,
    turns: u8,
    at: [u32; 2],
}

/// A packing attempt at one density.
struct Attempt {
    placements: Vec<Placement>,
    /// Per chart and orientation: the frame's box and offset at this density.
    frames: Vec<Vec<([u32; 2], [f64; 2])>>,
    rows_used: u32,
}

/// Candidate columns per task of [`best_place`].
const PLACE_CHUNK: usize = 16;

/// The order in which a [`Rule`] places the charts (decreasing, ties by index).
#[derive(Clone, Copy, Debug, PartialEq)]
enum ChartOrder {
    /// By chart area.
    Area,
    /// By the area of the minimum-area rectangle.
    BoxArea,
    /// By the shorter side of the minimum-area rectangle.
    ShorterSide,
}

/// One greedy packing: the charts in `order`, each at the place of lowest score
/// top + `trapped_weight` · trapped / width ([`best_place`]), in the base orientations and,
/// with `every_angle`, the [`EXTRA_ANGLES`] ones too.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rule {
    order: ChartOrder,
    trapped_weight: f64,
    every_angle: bool,
}

/// The packing rules tried at each density, in turn, until one packs every chart (the
/// first alone in the descent of [`largest_density`], all in its bisection and at a fixed
/// density; only the first beyond [`RULE_CHARTS`] charts). Greedy packing is sensitive to order and score: on the
/// charts `alof atlas` makes of the 15 shared meshes (repacked alone, 1024 texels, padding
/// 2), 36 rules (6 orders × weights 0.75, 1.5, 3 × with or without every 22.5°) each gave
/// a mean utilization of 0.673–0.746, the first rule below (the one used alone before)
/// 0.745, and the best of the 36 per mesh 0.760; the best of these four (chosen greedily
/// from the 36) 0.757. Tried in turn at every density of the bisection, they reach 0.758,
/// with 2–4 times the packing time.
///
/// The first rule's trapped weight, 1.5, was measured on 13 of those meshes against the
/// lowest top alone (w = 0: mean utilization 0.667; w = 0.5, 1, 1.5, 2, 3: 0.677, 0.681,
/// 0.682, 0.681, 0.672).
const RULES: [Rule; 4] = [
    Rule {
        order: ChartOrder::Area,
        trapped_weight: 1.5,
        every_angle: false,
    },
    Rule {
        order: ChartOrder::BoxArea,
        trapped_weight: 3.0,
        every_angle: true,
    },
    Rule {
        order: ChartOrder::ShorterSide,
        trapped_weight: 1.5,
        every_angle: false,
    },
    Rule {
        order: ChartOrder::ShorterSide,
        trapped_weight: 3.0,
        every_angle: true,
    },
];

/// Beyond this many charts only the first of [`RULES`] is tried: each rule costs a packing
/// attempt at every density it fails at, and many small charts fill the gaps whatever the
/// order (`motorBike.obj.gz`, 206 charts: 0.710 by the first rule, 0.717 by the best of 36).
const RULE_CHARTS: usize = 128;

/// Candidates per parallel block of [`best_place`]: the blocks are visited in the order of
/// their lower bounds, and the search stops at the first block whose bound exceeds the best
/// score found.
const PLACE_BLOCK: usize = 256;

/// Columns of a footprint (at most) over which [`best_place`] bounds a candidate's lowest
/// free y from below before it sorts the candidates.
const BOUND_COLUMNS: u32 = 16;

/// The best place of a chart, `fps` its footprints (4 quarter turns per orientation, in the
/// order of [`Prepared::variants`]; `None` for an orientation too large for the grid or not
/// tried by the rule):
/// (score, k, x, y), k the footprint's index, over every footprint and every column x at its
/// lowest free y ([`Atlas::lowest_fit`]), with the lowest score
/// top + `trapped_weight` · trapped / width (rows; trapped: the empty texels left under
/// the chart, [`Atlas::trapped`]), then the smallest k (the first orientation, the fewest
/// turns), then the smallest x; `None` where it fits nowhere.
///
/// Branch and bound: every candidate's score is at least y₀ + height, y₀ bounded from below
/// over at most [`BOUND_COLUMNS`] of its columns ([`Atlas::fit_bound`]) and then
/// over all ([`Atlas::fit_range`]); the candidates are visited by increasing bound, in parallel
/// blocks sharing the best score found so far, and one is skipped only where its bound
/// exceeds that score (ties are kept), so the minimum, and the layout, do not depend on the
/// threads.
fn best_place(
    atlas: &Atlas,
    fps: &[Option<&Footprint>],
    trapped_weight: f64,
) -> Option<(u32, u8, u32, u32)> {
    use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
    let (width, height) = (atlas.width, atlas.height);
    let pairs: Vec<(u8, u32)> = fps
        .iter()
        .enumerate()
        .filter_map(|(k, fp)| fp.map(|fp| (k, fp)))
        .filter(|(_, fp)| fp.width <= width && fp.height <= height)
        .flat_map(|(k, fp)| (0..=width - fp.width).map(move |x| (k as u8, x)))
        .collect();
    let footprint = |k: u8| fps[k as usize].expect("a candidate's footprint");
    // Per footprint, at most BOUND_COLUMNS of its columns for the first bound.
    let samples: Vec<Vec<(u32, u32, usize)>> = fps
        .iter()
        .map(|fp| {
            let Some(fp) = fp else { return Vec::new() };
            let stride = fp.width.div_ceil(BOUND_COLUMNS).max(1);
            (0..fp.width)
                .step_by(stride as usize)
                .filter_map(|c| {
                    let run = fp.column(c).first()?;
                    Some((c, run[0], gap_level(run[1] - run[0] + 1)))
                })
                .collect()
        })
        .collect();
    // (lower bound, k, x), by increasing bound.
    let mut candidates: Vec<(u32, u8, u32)> = pairs
        .par_iter()
        .with_min_len(PLACE_CHUNK)
        .filter_map(|&(k, x)| {
            let fp = footprint(k);
            let y0 = atlas.fit_bound(&samples[k as usize], x);
            (y0 <= height - fp.height).then_some((y0 + fp.height, k, x))
        })
        .collect();
    candidates.par_sort_unstable();
    let bound = AtomicU32::new(u32::MAX);
    let mut best: Option<(u32, u8, u32, u32)> = None;
    for block in candidates.chunks(PLACE_BLOCK) {
        if block[0].0 > bound.load(Relaxed) {
            break;
        }
        let found = block
            .par_iter()
            .with_min_len(PLACE_CHUNK)
            .filter_map(|&(lower, k, x)| {
                let fp = footprint(k);
                let top = bound.load(Relaxed);
                if lower > top {
                    return None;
                }
                let range = atlas.fit_range(fp, x);
                if range[0] + fp.height > top {
                    return None;
                }
                let max_y = (height - fp.height).min(top - fp.height);
                let y = atlas.lowest_fit(fp, x, range, max_y)?;
                // Above this many trapped texels the score exceeds `top` (y + height ≤ top;
                // an excess of over one row at the weight, on the safe side of the rounding).
                let slack = (top - (y + fp.height)) as f64 + 1.0;
                // (`as` saturates: no limit at a weight of 0.)
                let limit = if trapped_weight > 0.0 {
                    (slack * fp.width as f64 / trapped_weight) as u64
                } else {
                    u64::MAX
                };
                let trapped = atlas.trapped_within(fp, x, y, limit)? as f64;
                let score =
                    y + fp.height + (trapped_weight * trapped / fp.width as f64).round() as u32;
                bound.fetch_min(score, Relaxed);
                Some((score, k, x, y))
            })
            .min();
        best = match (best, found) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
    }
    best
}

/// The charts of one [`Rule`]: its order (indices into the variants) and the rule.
struct Ordered {
    order: Vec<usize>,
    rule: &'static Rule,
}

/// The [`RULES`] tried on `charts` charts: all of them up to [`RULE_CHARTS`], else the first.
fn rules_for(charts: usize) -> &'static [Rule] {
    if charts <= RULE_CHARTS {
        &RULES
    } else {
        &RULES[..1]
    }
}

/// The rules tried on the charts `order` ([`rules_for`]; indices into `variants`), each with
/// the charts in its order.
fn ordered_rules(variants: &[Vec<Prepared>], order: &[usize]) -> Vec<Ordered> {
    rules_for(order.len())
        .iter()
        .map(|rule| {
            let key = |i: usize| {
                let p = &variants[i][0];
                match rule.order {
                    ChartOrder::Area => p.area,
                    ChartOrder::BoxArea => p.size[0] * p.size[1],
                    ChartOrder::ShorterSide => p.size[0].min(p.size[1]),
                }
            };
            let mut order = order.to_vec();
            order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
            Ordered { order, rule }
        })
        .collect()
}

/// Packs the charts at density `s` into a grid `width` wide and `height` high by each of
/// `rules` in turn ([`place_all`]), and returns the first packing that places them all
/// (`None` where none does). Each chart's footprints (4 quarter turns of each orientation
/// whose box fits the grid) are rasterized once for all the rules, the [`EXTRA_ANGLES`] ones
/// when the first rule that asks for them is reached.
fn attempt(
    variants: &[Vec<Prepared>],
    triangles: &[Vec<[u32; 3]>],
    rules: &[Ordered],
    s: f64,
    width: u32,
    height: u32,
    padding: u32,
) -> Option<Attempt> {
    let frames: Vec<Vec<([u32; 2], [f64; 2])>> = variants
        .iter()
        .map(|v| v.iter().map(|p| p.frame(s)).collect())
        .collect();
    let fits = |f: &([u32; 2], [f64; 2])| f.0[0].max(f.0[1]) <= width.min(height);
    // Every chart must fit in a base orientation: the automatic density's upper bound and the
    // fixed density's size check see to it (the extra orientations are not needed for that).
    let charts = &rules.first()?.order;
    let base_fits = |i: usize| {
        let mut base = variants[i].iter().zip(&frames[i]).filter(|(p, _)| !p.extra);
        base.any(|(_, f)| fits(f))
    };
    if charts.iter().any(|&i| !base_fits(i)) {
        return None;
    }
    // Per chart (by index), 4 footprints per orientation; `None` for an orientation too large
    // for the grid or not rasterized (yet).
    let mut footprints: Vec<Vec<Option<Footprint>>> = (0..variants.len())
        .map(|i| (0..4 * variants[i].len()).map(|_| None).collect())
        .collect();
    let rasterize_all = |footprints: &mut Vec<Vec<Option<Footprint>>>, extra: bool| {
        footprints.par_iter_mut().enumerate().for_each(|(i, fps)| {
            for (v, (p, frame)) in variants[i].iter().zip(&frames[i]).enumerate() {
                if p.extra != extra || !fits(frame) {
                    continue;
                }
                let (size, offset) = *frame;
                let base = rasterize(&p.texel_points(s, offset), &triangles[i], size);
                for (k, fp) in turned_footprints(&base).into_iter().enumerate() {
                    fps[4 * v + k] = Some(fp);
                }
            }
        });
    };
    rasterize_all(&mut footprints, false);
    // Too many texels for the grid even at each chart's smallest base footprint: no rule can
    // place them all (an extra orientation could have fewer texels, by about its outline,
    // which matters only at a utilization near 1).
    let texels: u64 = charts
        .iter()
        .map(|&i| {
            let fps = footprints[i].iter().flatten();
            fps.map(|fp| fp.texels).min().unwrap_or(0)
        })
        .sum();
    if texels > width as u64 * height as u64 {
        return None;
    }
    let mut extras = false;
    for ordered in rules {
        if ordered.rule.every_angle && !extras {
            rasterize_all(&mut footprints, true);
            extras = true;
        }
        let hide = !ordered.rule.every_angle;
        let shown: Vec<Vec<Option<&Footprint>>> = footprints
            .iter()
            .enumerate()
            .map(|(i, fps)| {
                fps.iter()
                    .enumerate()
                    .map(|(k, fp)| fp.as_ref().filter(|_| !(hide && variants[i][k / 4].extra)))
                    .collect()
            })
            .collect();
        let placed = place_all(
            &shown,
            &ordered.order,
            ordered.rule.trapped_weight,
            width,
            height,
            padding,
        );
        if let Some((placements, rows_used)) = placed {
            return Some(Attempt {
                placements,
                frames,
                rows_used,
            });
        }
    }
    None
}

/// Places the charts `order` one after the other on an empty `width × height` grid, each
/// in its footprints `footprints[i]` (4 quarter turns per orientation, `None` where not
/// tried), at its best place ([`best_place`] with `trapped_weight`), and keeps `padding`
/// texels around it; `None` as soon as one does not fit. Returns each chart's placement
/// (indexed by chart) and the rows used.
fn place_all(
    footprints: &[Vec<Option<&Footprint>>],
    order: &[usize],
    trapped_weight: f64,
    width: u32,
    height: u32,
    padding: u32,
) -> Option<(Vec<Placement>, u32)> {
    let mut atlas = Atlas::new(width, height);
    let mut placements = vec![
        Placement {
            variant: 0,
            turns: 0,
            at: [0, 0]
        };
        footprints.len()
    ];
    let mut rows_used = 0u32;
    for &i in order {
        let fps = &footprints[i];
        let (_, k, x, y) = best_place(&atlas, fps, trapped_weight)?;
        let fp = fps[k as usize].expect("the footprint placed");
        atlas.place(fp, x, y, padding);
        placements[i] = Placement {
            variant: k / 4,
            turns: k % 4,
            at: [x, y],
        };
        rows_used = rows_used.max(y + fp.height);
    }
    Some((placements, rows_used))
}

/// The largest density at which `try_at` packs, searched from the upper bound `hi`: steps by
/// [`DESCENT`] down until a packing succeeds (at most [`MAX_DESCENT`]), then [`BISECTIONS`]
/// bisections of log s between the success and the last failure. Returns the density and its
/// packing (`None` where no density succeeded), the densities tried, and the smallest one
/// tried.
fn largest_density(
    try_at: impl Fn(f64, bool) -> Option<Attempt>,
    hi: f64,
) -> (Option<(f64, Attempt)>, u32, f64) {
    let mut tries = 0;
    let mut best: Option<(f64, Attempt)> = None;
    let mut failed: Option<f64> = None;
    let mut smallest = hi;
    let mut s = hi;
    for _ in 0..=MAX_DESCENT {
        tries += 1;
        smallest = s;
        if let Some(a) = try_at(s, true) {
            best = Some((s, a));
            break;
        }
        failed = Some(s);
        s *= DESCENT;
    }
    if let (Some(mut lo), Some(mut up)) = (best.as_ref().map(|b| b.0), failed) {
        for _ in 0..BISECTIONS {
            let mid = (lo * up).sqrt();
            tries += 1;
            smallest = smallest.min(mid);
            match try_at(mid, false) {
                Some(a) => {
                    lo = mid;
                    best = Some((mid, a));
                }
                None => up = mid,
            }
        }
    }
    (best, tries, smallest)
}

/// Packs the charts on a `resolution × resolution` texel grid, rigidly (rotation and
/// translation: no reflection, no scaling beyond the common density, so distortion is
/// unchanged), with at least `padding` empty texels between any two charts.
///
/// `charts[i]` are chart i's points in surface units, `triangles[i]` its triangles as indices
/// into `charts[i]`. On success every point is replaced by its packed position in [0, 1]²:
/// texel coordinates (continuous, not snapped) / resolution.
///
/// 1. **Footprint.** At density s (texels per unit) a chart's texels are those its closed
///    triangles meet, so even slivers thinner than a texel mark what they cross: row by
///    row, the texels under the x-extent of the triangle's slice by the row
///    (`for_each_texel_row`, O(rows) per triangle; [`check_texel_padding`] finds the same
///    set by separating axes, texel by texel). The footprint's 4 quarter turns come from the
///    runs of its rows and columns. The chart is centred in a texel box of sides
///    ⌈s·w + 4δ⌉ × ⌈s·h + 4δ⌉ (w × h its rectangle, δ = 1e-7 texels).
/// 2. **Orientations.** Each chart is turned about its centroid to its minimum-area
///    rectangle (convex hull, rotating calipers: `layout::pack`) and, where that shrinks its
///    longer side by more than 0.1%, also to its smallest bounding square (sampled rotations
///    refined by golden section: an elongated chart near the diagonal, up to √2 shorter); each
///    box is tried in 4 exact quarter turns (x, y) ↦ (h − y, x), whose footprints are the
///    turned bitmaps. All orientations are tried in one search (two searches, the
///    minimum-area orientations alone and then all, took twice the time for a mean
///    utilization 0.002 higher). Some rules (below) also try the minimum-area rectangle's
///    orientation turned by 22.5°, 45° and 67.5°, each in its 4 quarter turns.
/// 3. **Placement**, by a rule (`RULES`): the charts in its order (by decreasing area,
///    box area or shorter side; ties by index). Each is tried in every orientation of the
///    rule and quarter turn at every column x, at the lowest y where its raw footprint meets
///    none of the placed footprints dilated by `padding` (Chebyshev): holes under overhangs
///    and concavities are used. The lowest score wins: the chart's top plus w × the empty
///    texels it traps under itself per column of its width (rows; w = 1.5 or 3 by the rule),
///    then the first orientation and the fewest turns, then the smallest x. Against the
///    lowest top alone, the trapped texels raised the mean utilization on the shared meshes'
///    charts from 0.667 to 0.682 (6 bisections). The search is a branch and bound
///    (`best_place`) whose result is that of the exhaustive one. Two charts' texels are then
///    more than `padding` apart in Chebyshev distance. Boxes lie inside the grid (no margin
///    to the border). At one density the rules are tried in turn until one places every
///    chart (4 rules up to 128 charts, else the first alone; the footprints are rasterized
///    once for all): the mean utilization of the 15 shared meshes' atlases goes 0.744 →
///    0.758 (BENCHMARKS-atlas.md), for 2–4 times the packing time.
/// 4. **Density.** With `texels_per_unit: Some(s)`, s is used as given. With `None`: the
///    upper bound is `min(resolution / sqrt(Σ areas), (resolution − 10⁻³) / longest side)`
///    (utilization 1; every chart fits in its most compact orientation); from it, steps by a
///    factor 0.9 down until a packing succeeds (≤ 40, by the first rule alone), then 6
///    bisections of log s between the last failure and the success (every rule). At most 47
///    densities tried, each rule stopping at the first chart that does not fit.
///
/// Charts without points take no room (rotation 0). A chart's points that no triangle uses
/// follow its motion and stay inside its box. The result is deterministic (parallel
/// rasterization, charts placed one after the other, each at the minimum of its candidate
/// places searched in parallel, ties by index).
///
/// Errors ([`TexelError`]): resolution 0, a bad fixed density, mismatched lengths, a
/// non-finite point, a triangle index out of range; with a fixed density, a chart larger than
/// the atlas or charts that need more rows (reported); with the automatic density, no density
/// found (too many charts for the resolution and the padding). Nothing moves on error.
pub fn pack_texels(
    charts: &mut [Vec<[f64; 2]>],
    triangles: &[Vec<[u32; 3]>],
    options: &TexelOptions,
) -> Result<TexelPacking, TexelError> {
    let (resolution, padding) = (options.resolution, options.padding);
    if resolution == 0 {
        return Err(TexelError::ZeroResolution);
    }
    if let Some(s) = options.texels_per_unit {
        if !(s > 0.0 && s.is_finite()) {
            return Err(TexelError::BadDensity(s));
        }
    }
    if charts.len() != triangles.len() {
        return Err(TexelError::LengthMismatch {
            charts: charts.len(),
            triangles: triangles.len(),
        });
    }
    for (chart, (pts, tris)) in charts.iter().zip(triangles).enumerate() {
        if let Some(point) = pts
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(TexelError::NonFinite {
                chart,
                point,
                position: pts[point],
            });
        }
        for (triangle, t) in tris.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&v| v as usize >= pts.len()) {
                return Err(TexelError::BadIndex {
                    chart,
                    triangle,
                    index,
                    points: pts.len(),
                });
            }
        }
    }
    let order: Vec<usize> = (0..charts.len())
        .filter(|&i| !charts[i].is_empty())
        .collect();
    // The extra orientations only where a rule tried tries them.
    let every_angle = rules_for(order.len()).iter().any(|r| r.every_angle);
    let variants: Vec<Vec<Prepared>> = charts
        .par_iter()
        .zip(triangles)
        .map(|(p, t)| Prepared::variants(p, t, every_angle))
        .collect();
    let rules = ordered_rules(&variants, &order);
    // Summed by decreasing area (the first rule's order), as the packing's density is found.
    let area: f64 = rules
        .first()
        .map_or(0.0, |r| r.order.iter().map(|&i| variants[i][0].area).sum());
    // A chart's longer side in its most compact orientation (the one that bounds s).
    // (The base orientations: the square one is the least longer side over every angle.)
    let side = |i: usize| {
        variants[i]
            .iter()
            .filter(|p| !p.extra)
            .map(Prepared::longer_side)
            .fold(f64::INFINITY, f64::min)
    };
    let longest = order.iter().map(|&i| side(i)).fold(0.0, f64::max);
    // With `first`, the first rule alone (the descent); else every rule in turn.
    let try_at = |s: f64, height: u32, first: bool| {
        let rules = if first { &rules[..1] } else { &rules[..] };
        attempt(&variants, triangles, rules, s, resolution, height, padding)
    };

    let mut tries = 0u32;
    let (s, packed) = if order.is_empty() {
        let s = options.texels_per_unit.unwrap_or(0.0);
        (s, None)
    } else if let Some(s) = options.texels_per_unit {
        for &i in &order {
            let size = variants[i]
                .iter()
                .filter(|p| !p.extra)
                .map(|p| p.frame(s).0)
                .min_by_key(|size| size[0].max(size[1]))
                .expect("every chart has an orientation");
            if size[0].max(size[1]) > resolution {
                return Err(TexelError::ChartTooLarge {
                    chart: i,
                    texels: size[0].max(size[1]),
                    texels_per_unit: s,
                    resolution,
                });
            }
        }
        tries += 1;
        match try_at(s, resolution, false) {
            Some(a) => (s, Some(a)),
            None => {
                let tall = resolution.saturating_mul(OVERFLOW_ROWS);
                let rows = try_at(s, tall, false).map(|a| a.rows_used);
                return Err(TexelError::DoesNotFit {
                    rows,
                    texels_per_unit: s,
                    resolution,
                });
            }
        }
    } else {
        let r = resolution as f64;
        let hi = (r / area.sqrt()).min((r - 1e-3) / longest);
        // Only degenerate charts (points, or a zero-length side): any density will do.
        let hi = if hi.is_finite() && hi > 0.0 { hi } else { 1.0 };
        let (best, searched, smallest) =
            largest_density(|s, descent| try_at(s, resolution, descent), hi);
        tries += searched;
        let Some((s, kept)) = best else {
            return Err(TexelError::NoFit {
                charts: order.len(),
                resolution,
                padding,
                texels_per_unit: smallest,
                tries,
            });
        };
        (s, Some(kept))
    };

    let mut rotations = vec![0.0; charts.len()];
    let mut rows_used = 0;
    if let Some(a) = packed {
        rows_used = a.rows_used;
        let r = resolution as f64;
        for &i in &order {
            let Placement { variant, turns, at } = a.placements[i];
            let chosen = &variants[i][variant as usize];
            let (size, offset) = a.frames[i][variant as usize];
            let pts = chosen.texel_points(s, offset);
            for (p, q) in charts[i].iter_mut().zip(pts) {
                let t = turn_point(q, size, turns);
                *p = [(t[0] + at[0] as f64) / r, (t[1] + at[1] as f64) / r];
            }
            let mut angle = chosen.angle + turns as f64 * FRAC_PI_2;
            while angle > std::f64::consts::PI {
                angle -= 2.0 * std::f64::consts::PI;
            }
            rotations[i] = angle;
        }
    }
    Ok(TexelPacking {
        texels_per_unit: s,
        resolution,
        padding,
        rows_used,
        utilization: area * s * s / (resolution as f64 * resolution as f64),
        rotations,
        tries,
    })
}

/// Checks a packed atlas independently of [`pack_texels`]: rasterizes every triangle at
/// `resolution` (texel coordinates uv · resolution; texel (i, j) is covered when the closed
/// triangle meets the closed square [i, i + 1] × [j, j + 1], as the packer but with δ = 0)
/// and counts the covered texels that have a texel of another chart within Chebyshev
/// distance `padding` (window minimum and maximum of the chart numbers over the
/// (2·padding + 1)² square, separably), and the points outside [0, 1]².
///
/// `uv`: all points; `triangles`: indices into `uv`; `chart_of_triangle[t]`: the chart of
/// triangle t. Cost O(resolution² · (padding + 1)) time, 16 bytes per texel.
pub fn check_texel_padding(
    uv: &[[f64; 2]],
    triangles: &[[u32; 3]],
    chart_of_triangle: &[u32],
    resolution: u32,
    padding: u32,
) -> PaddingCheck {
    let mut out = PaddingCheck {
        points_outside: uv
            .iter()
            .filter(|p| !((0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1])))
            .count(),
        ..PaddingCheck::default()
    };
    let n = resolution as usize;
    if n == 0 {
        return out;
    }
    // Per texel: smallest chart number covering it, and largest + 1 (0: none).
    let mut lo = vec![u32::MAX; n * n];
    let mut hi = vec![0u32; n * n];
    let r = resolution as f64;
    for (t, tri) in triangles.iter().enumerate() {
        let chart = chart_of_triangle.get(t).copied().unwrap_or(u32::MAX);
        let pts = tri.map(|v| uv.get(v as usize).copied());
        let [Some(a), Some(b), Some(c)] = pts else {
            out.invalid_triangles += 1;
            continue;
        };
        let t = [a, b, c].map(|p| [p[0] * r, p[1] * r]);
        if chart == u32::MAX || !t.iter().flatten().all(|x| x.is_finite()) {
            out.invalid_triangles += 1;
            continue;
        }
        for_each_texel(t, 0.0, resolution, resolution, |i, j| {
            let k = j as usize * n + i as usize;
            lo[k] = lo[k].min(chart);
            hi[k] = hi[k].max(chart + 1);
        });
    }
    let p = padding.min(resolution) as usize;
    let window = |src: &[u32], pick: fn(u32, u32) -> u32, empty: u32| {
        let mut rows = vec![empty; n * n];
        for j in 0..n {
            for i in 0..n {
                let row = &src[j * n + i.saturating_sub(p)..j * n + (i + p).min(n - 1) + 1];
                rows[j * n + i] = row.iter().fold(empty, |m, &v| pick(m, v));
            }
        }
        let mut square = vec![empty; n * n];
        for j in 0..n {
            for jj in j.saturating_sub(p)..=(j + p).min(n - 1) {
                for i in 0..n {
                    square[j * n + i] = pick(square[j * n + i], rows[jj * n + i]);
                }
            }
        }
        square
    };
    let wlo = window(&lo, u32::min, u32::MAX);
    let whi = window(&hi, u32::max, 0);
    for k in 0..n * n {
        if hi[k] == 0 {
            continue;
        }
        out.covered_texels += 1;
        if wlo[k] + 1 < whi[k] {
            out.conflicting_texels += 1;
            out.first_conflict.get_or_insert([wlo[k], whi[k] - 1]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::SplitMix64;
    use std::f64::consts::PI;

    /// A chart: points (surface units) and triangles.
    type Chart = (Vec<[f64; 2]>, Vec<[u32; 3]>);

    /// `c` turned by `a` about the origin, then moved by `o`.
    fn moved((pts, tris): Chart, a: f64, o: [f64; 2]) -> Chart {
        let (s, c) = a.sin_cos();
        let pts = pts
            .iter()
            .map(|p| [c * p[0] - s * p[1] + o[0], s * p[0] + c * p[1] + o[1]])
            .collect();
        (pts, tris)
    }

    /// A fan around the centre over the CCW polygon `ring`.
    fn fan(ring: Vec<[f64; 2]>) -> Chart {
        let k = ring.len() as u32;
        let mut pts = vec![[0.0, 0.0]];
        pts.extend(ring);
        let tris = (0..k).map(|i| [0, 1 + i, 1 + (i + 1) % k]).collect();
        (pts, tris)
    }

    /// A convex polygon: `k` points on an ellipse (radii rx, ry) at sorted random angles.
    fn convex(rng: &mut SplitMix64, rx: f64, ry: f64, k: usize) -> Chart {
        let mut t: Vec<f64> = (0..k).map(|_| rng.range(0.0, 2.0 * PI)).collect();
        t.sort_by(f64::total_cmp);
        fan(t.iter().map(|a| [rx * a.cos(), ry * a.sin()]).collect())
    }

    /// A regular 24-gon of radius `r`.
    fn disc(r: f64) -> Chart {
        fan((0..24)
            .map(|i| {
                let a = i as f64 * PI / 12.0;
                [r * a.cos(), r * a.sin()]
            })
            .collect())
    }

    /// A lattice of (nx + 1) × (ny + 1) points, spacing `h`, and the two triangles of each
    /// cell (i, j) that `keep` accepts. Unused lattice points stay in the chart.
    fn lattice(nx: u32, ny: u32, h: [f64; 2], keep: impl Fn(u32, u32) -> bool) -> Chart {
        let pts = (0..=ny)
            .flat_map(|j| (0..=nx).map(move |i| [i as f64 * h[0], j as f64 * h[1]]))
            .collect();
        let v = |i: u32, j: u32| j * (nx + 1) + i;
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if keep(i, j) {
                    tris.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                    tris.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
                }
            }
        }
        (pts, tris)
    }

    /// An L: a square of side `side` without its upper-right quarter (area 3/4 of its box).
    fn l_shape(side: f64) -> Chart {
        lattice(4, 4, [side / 4.0; 2], |i, j| i < 2 || j < 2)
    }

    /// A mix of random convex polygons, L-shapes, discs, slivers and one long thin strip, each
    /// turned and moved anywhere.
    fn mixed_charts(n: usize, seed: u64) -> Vec<Chart> {
        let mut rng = SplitMix64::new(seed);
        let mut charts: Vec<Chart> = (0..n)
            .map(|i| {
                let size = rng.range(0.2, 3.0);
                let ry = size * rng.range(0.2, 1.0);
                let c = match i % 5 {
                    0 => convex(&mut rng, size, ry, 3 + i % 17),
                    1 => l_shape(size),
                    2 => disc(size / 2.0),
                    // A sliver: thinner than a texel at any density tried here.
                    3 => (
                        vec![[0.0, 0.0], [size, 0.0], [size / 3.0, 1e-4 * size]],
                        vec![[0, 1, 2]],
                    ),
                    _ => lattice(3, 2, [size / 3.0, size / 4.0], |_, _| true),
                };
                let a = rng.range(0.0, 2.0 * PI);
                moved(c, a, [rng.range(-50.0, 50.0), rng.range(-50.0, 50.0)])
            })
            .collect();
        charts.push(moved(
            lattice(60, 1, [0.1, 0.05], |_, _| true),
            0.3,
            [5.0, 5.0],
        ));
        charts
    }

    /// Points of several charts, triangles of several charts.
    type Split = (Vec<Vec<[f64; 2]>>, Vec<Vec<[u32; 3]>>);

    fn split(charts: &[Chart]) -> Split {
        charts.iter().cloned().unzip()
    }

    /// Packs `charts`, then checks the result: [`check_texel_padding`] clean at the packing's
    /// resolution and padding, every chart moved rigidly without reflection (distances
    /// scaled back by resolution / s kept to 1e-9 of the chart's size, each triangle's
    /// signed area kept), the figures of the packing consistent.
    fn pack_and_check(
        charts: &[Chart],
        options: &TexelOptions,
    ) -> (TexelPacking, Vec<Vec<[f64; 2]>>) {
        let (mut uv, tris) = split(charts);
        let packing = pack_texels(&mut uv, &tris, options).expect("the charts fit");
        let (all, all_tris, chart_of) = flatten(&uv, &tris);
        let check = check_texel_padding(
            &all,
            &all_tris,
            &chart_of,
            packing.resolution,
            packing.padding,
        );
        assert!(check.is_ok(), "{check:?}");
        assert!(packing.rows_used <= packing.resolution);
        assert!(packing.tries <= 1 + MAX_DESCENT + BISECTIONS);
        let scale = packing.resolution as f64 / packing.texels_per_unit;
        let mut area = 0.0;
        for (k, ((before, t), after)) in charts.iter().zip(&uv).enumerate() {
            let Some((lo, hi)) = super::super::bbox(before) else {
                continue;
            };
            let size = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
            // The reported rotation is the one the points went through: the direction from the
            // first point to the farthest one turned by it.
            let far = (1..before.len()).max_by(|&i, &j| {
                let d = |i: usize| (before[i][0] - before[0][0]).hypot(before[i][1] - before[0][1]);
                d(i).total_cmp(&d(j))
            });
            if let Some(j) = far.filter(|&j| before[j] != before[0]) {
                let angle = |p: &[[f64; 2]]| (p[j][1] - p[0][1]).atan2(p[j][0] - p[0][0]);
                let turn = (angle(after) - angle(before) - packing.rotations[k])
                    .rem_euclid(2.0 * std::f64::consts::PI);
                let off = turn.min(2.0 * std::f64::consts::PI - turn);
                assert!(
                    off < 1e-9,
                    "chart {k}: rotation {} is off by {off}",
                    packing.rotations[k]
                );
            }
            for i in 0..before.len() {
                for j in i + 1..before.len() {
                    let d0 = (before[i][0] - before[j][0]).hypot(before[i][1] - before[j][1]);
                    let d1 = (after[i][0] - after[j][0]).hypot(after[i][1] - after[j][1]) * scale;
                    assert!((d1 - d0).abs() <= 1e-9 * size, "distance {d0} -> {d1}");
                }
            }
            let signed = |p: &[[f64; 2]], t: &[u32; 3]| {
                let [a, b, c] = t.map(|v| p[v as usize]);
                ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
            };
            for t in t {
                let (a0, a1) = (signed(before, t), signed(after, t) * scale * scale);
                assert!((a1 - a0).abs() <= 1e-9 * size * size, "area {a0} -> {a1}");
                area += a0.abs();
            }
        }
        let expected = area * packing.texels_per_unit.powi(2) / (packing.resolution as f64).powi(2);
        assert!((packing.utilization - expected).abs() <= 1e-9 * expected.max(1e-300));
        assert!(packing.utilization <= 1.0);
        (packing, uv)
    }

    /// A thin strip alone in the atlas packs along the diagonal: its longer side is 8 units, so
    /// the minimum-area orientation allows at most 1024 / 8 = 128 texels per unit, and the
    /// square one (8.5/√2 ≈ 6.01 units) up to ≈ 170 (the first density its search tries).
    #[test]
    fn a_thin_strip_packs_along_the_diagonal() {
        let strip: Chart = (
            vec![[0.0, 0.0], [8.0, 0.0], [8.0, 0.5], [0.0, 0.5]],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let (packing, _) = pack_and_check(&[strip], &TexelOptions::default());
        assert!(
            packing.texels_per_unit > 160.0 && packing.texels_per_unit < 171.0,
            "{packing:?}"
        );
        let turned = packing.rotations[0].rem_euclid(FRAC_PI_2);
        assert!((turned - FRAC_PI_2 / 2.0).abs() < 0.05, "{packing:?}");
    }

    #[test]
    fn conservative_raster_marks_every_touched_texel() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..300 {
            let scale = 10f64.powf(rng.range(-2.0, 1.0));
            let c = [rng.range(2.0, 14.0), rng.range(2.0, 14.0)];
            let mut t = [[0.0; 2]; 3];
            for p in &mut t {
                *p = [
                    c[0] + scale * rng.range(-1.0, 1.0),
                    c[1] + scale * rng.range(-1.0, 1.0),
                ];
            }
            if rng.next_u64() % 4 == 0 {
                // A sliver: the third vertex almost on the first edge.
                let u = rng.next_f64();
                t[2] = [
                    t[0][0] + u * (t[1][0] - t[0][0]),
                    t[0][1] + u * (t[1][1] - t[0][1]) + 1e-9,
                ];
            }
            let mut bm = Bitmap::new(16, 16);
            for_each_texel(t, 0.0, 16, 16, |i, j| bm.set(i, j));
            // Samples of the triangle (barycentric) lie in marked texels.
            for _ in 0..400 {
                let (mut a, mut b) = (rng.next_f64(), rng.next_f64());
                if a + b > 1.0 {
                    (a, b) = (1.0 - a, 1.0 - b);
                }
                let p = [0, 1].map(|k| t[0][k] + a * (t[1][k] - t[0][k]) + b * (t[2][k] - t[0][k]));
                if !(p[0] >= 0.0 && p[1] >= 0.0 && p[0] < 16.0 && p[1] < 16.0) {
                    continue;
                }
                let (i, j) = (p[0].floor() as u32, p[1].floor() as u32);
                assert!(
                    bm.get(i, j),
                    "{t:?}: sample {p:?} in unmarked texel ({i}, {j})"
                );
            }
            // Marked texels meet the triangle's box.
            for j in 0..16 {
                for i in 0..16 {
                    if bm.get(i, j) {
                        let lo = [0, 1].map(|k| t[0][k].min(t[1][k]).min(t[2][k]));
                        let hi = [0, 1].map(|k| t[0][k].max(t[1][k]).max(t[2][k]));
                        assert!(i as f64 <= hi[0] && i as f64 + 1.0 >= lo[0]);
                        assert!(j as f64 <= hi[1] && j as f64 + 1.0 >= lo[1]);
                    }
                }
            }
        }
        // The edge-normal axis at work: the triangle below x + y = 3.5 marks the texels whose
        // lower-left corner (i, j) has i + j < 3.5, not the other texels of its box.
        let mut bm = Bitmap::new(4, 4);
        for_each_texel([[0.0, 0.0], [3.5, 0.0], [0.0, 3.5]], 0.0, 4, 4, |i, j| {
            bm.set(i, j)
        });
        for j in 0..4 {
            for i in 0..4 {
                assert_eq!(bm.get(i, j), i + j <= 3, "texel ({i}, {j})");
            }
        }
    }

    #[test]
    fn random_charts_keep_padding_and_move_rigidly() {
        for seed in 0..3u64 {
            for (resolution, padding) in [(256, 0), (512, 2), (512, 5)] {
                let charts = mixed_charts(40, seed);
                let options = TexelOptions::DEFAULT
                    .with_resolution(resolution)
                    .with_padding(padding);
                let (p, uv) = pack_and_check(&charts, &options);
                eprintln!(
                    "seed {seed} {resolution}/{padding}: utilization {:.3}, s {:.2}, rows {}, tries {}",
                    p.utilization, p.texels_per_unit, p.rows_used, p.tries
                );
                assert!(
                    uv.iter()
                        .flatten()
                        .all(|q| (0.0..=1.0).contains(&q[0]) && (0.0..=1.0).contains(&q[1]))
                );
            }
        }
    }

    /// `n` random squares (side 1 to 1.5) and discs (diameter 1 to 1.5), turned and moved.
    fn squares_and_discs(n: usize, seed: u64) -> Vec<Chart> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|i| {
                let side = rng.range(1.0, 1.5);
                let c = if i % 2 == 0 {
                    lattice(2, 2, [side / 2.0; 2], |_, _| true)
                } else {
                    disc(side / 2.0)
                };
                let a = rng.range(0.0, 2.0 * PI);
                moved(c, a, [rng.range(-50.0, 50.0), rng.range(-50.0, 50.0)])
            })
            .collect()
    }

    #[test]
    fn many_similar_charts_fill_the_atlas() {
        let options = TexelOptions::DEFAULT.with_resolution(1024).with_padding(2);
        // Squares and discs: the discs alone cover at most π/(2√3) ≈ 0.907 of the plane
        // (hexagonal packing), so 0.75 with padding and conservative rasterization is
        // a tight packing, not a loose one.
        let (p, _) = pack_and_check(&squares_and_discs(200, 1), &options);
        eprintln!(
            "200 squares/discs: utilization {:.3}, tries {}",
            p.utilization, p.tries
        );
        assert!(p.utilization >= 0.70, "{p:?}");
        // L-shapes cover 3/4 of their bounding box: a packer of bounding boxes stays below
        // 0.75; interlocking them (concavities, holes) goes above.
        let mut rng = SplitMix64::new(2);
        let ls: Vec<Chart> = (0..200)
            .map(|_| {
                let c = l_shape(rng.range(1.0, 1.5));
                moved(c, rng.range(0.0, 2.0 * PI), [rng.range(-9.0, 9.0); 2])
            })
            .collect();
        let (p, _) = pack_and_check(&ls, &options.clone().with_padding(1));
        // The bounding-rectangle packer with the same gap (1 texel at that density, plus the
        // texel of the conservative rasterization) on the same charts.
        let mut boxed: Vec<Vec<[f64; 2]>> = ls.iter().map(|c| c.0.clone()).collect();
        super::super::pack(&mut boxed, 2.0 / p.texels_per_unit);
        let all: Vec<[f64; 2]> = boxed.iter().flatten().copied().collect();
        let (lo, hi) = super::super::bbox(&all).unwrap();
        let side = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let area: f64 = ls
            .iter()
            .flat_map(|(pts, tris)| {
                tris.iter().map(move |t| {
                    let [a, b, c] = t.map(|v| pts[v as usize]);
                    ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs() / 2.0
                })
            })
            .sum();
        let boxes = area / (side * side);
        eprintln!(
            "200 L-shapes: utilization {:.3} (bounding rectangles {boxes:.3}), tries {}",
            p.utilization, p.tries
        );
        assert!(p.utilization > boxes + 0.05, "{p:?} vs {boxes}");
    }

    /// (points, triangles, chart of triangle) of packed charts, all in one list.
    fn flatten(
        uv: &[Vec<[f64; 2]>],
        tris: &[Vec<[u32; 3]>],
    ) -> (Vec<[f64; 2]>, Vec<[u32; 3]>, Vec<u32>) {
        let (mut all, mut all_tris, mut chart_of) = (Vec::new(), Vec::new(), Vec::new());
        for (c, (pts, t)) in uv.iter().zip(tris).enumerate() {
            let base = all.len() as u32;
            all.extend_from_slice(pts);
            all_tris.extend(t.iter().map(|t| t.map(|v| v + base)));
            chart_of.extend(std::iter::repeat_n(c as u32, t.len()));
        }
        (all, all_tris, chart_of)
    }

    /// The rows' spans of the packer's raster and the checker's texel-by-texel test mark the
    /// same texels: with a margin δ = 1e-7 either way, each contains the other.
    #[test]
    fn row_spans_mark_what_the_texel_test_marks() {
        let mut rng = SplitMix64::new(8);
        let (w, h) = (40u32, 40u32);
        let mut same = 0;
        for n in 0..2000 {
            let scale = 10f64.powf(rng.range(-2.0, 1.5));
            let c = [rng.range(-2.0, 42.0), rng.range(-2.0, 42.0)];
            let mut t = [[0.0; 2]; 3];
            for p in &mut t {
                *p = [
                    c[0] + scale * rng.range(-1.0, 1.0),
                    c[1] + scale * rng.range(-1.0, 1.0),
                ];
            }
            match n % 5 {
                // A sliver, a segment, a point, vertices on texel corners.
                0 => t[2] = [0.5 * (t[0][0] + t[1][0]), 0.5 * (t[0][1] + t[1][1]) + 1e-9],
                1 => t[2] = t[1],
                2 => t = [t[0]; 3],
                3 => t = t.map(|p| p.map(f64::round)),
                _ => {}
            }
            let raster = |delta: f64, rows: bool| {
                let mut bm = Bitmap::new(w, h);
                if rows {
                    for_each_texel_row(t, delta, w, h, |j, i0, i1| bm.set_span(j, i0, i1));
                } else {
                    for_each_texel(t, delta, w, h, |i, j| bm.set(i, j));
                }
                bm.bits
            };
            let within = |a: &[u64], b: &[u64]| a.iter().zip(b).all(|(x, y)| x & !y == 0);
            assert!(within(&raster(0.0, false), &raster(1e-7, true)), "{t:?}");
            assert!(within(&raster(0.0, true), &raster(1e-7, false)), "{t:?}");
            same += (raster(0.0, true) == raster(0.0, false)) as u32;
        }
        // Ties decided by rounding aside, the sets are the same.
        assert!(same >= 1990, "{same} of 2000 identical");
    }

    /// The 4 footprints from the rows' and columns' runs are those turned texel by texel, on
    /// random bitmaps across word boundaries.
    #[test]
    fn footprints_from_runs_match_the_turned_bitmaps() {
        let mut rng = SplitMix64::new(9);
        for (bw, bh) in [
            (1, 1),
            (1, 7),
            (63, 2),
            (64, 64),
            (65, 3),
            (130, 70),
            (200, 129),
        ] {
            let mut bm = Bitmap::new(bw, bh);
            let density = rng.range(0.05, 0.95);
            for j in 0..bh {
                for i in 0..bw {
                    if rng.next_f64() < density {
                        bm.set(i, j);
                    }
                }
            }
            let fast = turned_footprints(&bm);
            for (k, f) in fast.iter().enumerate() {
                let slow = turned_footprint(&bm, k as u8);
                assert_eq!(
                    (f.width, f.height, f.texels),
                    (slow.width, slow.height, slow.texels)
                );
                assert_eq!(
                    (&f.starts, &f.spans),
                    (&slow.starts, &slow.spans),
                    "{bw}×{bh}, turn {k}"
                );
            }
        }
    }

    /// Whether row r of a column is occupied.
    fn occupied(col: &[u64], r: u32) -> bool {
        col[r as usize / 64] >> (r % 64) & 1 == 1
    }

    #[test]
    fn column_floors_are_the_lowest_runs_of_empty_rows() {
        let mut rng = SplitMix64::new(21);
        for height in [1u32, 63, 64, 65, 200, 1024, 5000] {
            for _ in 0..30 {
                let mut col = vec![0u64; (height as usize).div_ceil(64)];
                for _ in 0..rng.next_u64() % 12 {
                    let a = (rng.next_u64() % height as u64) as u32;
                    let len = 1 + (rng.next_u64() % 300) as u32;
                    for r in a..(a + len).min(height) {
                        col[r as usize / 64] |= 1 << (r % 64);
                    }
                }
                let floors = column_floors(&col, height);
                for (k, &floor) in floors.iter().enumerate() {
                    let need = 1u32 << k;
                    let lowest = (0..height)
                        .find(|&r| r + need <= height && (r..r + need).all(|q| !occupied(&col, q)))
                        .unwrap_or(height);
                    assert_eq!(floor, lowest, "height {height}, level {k}");
                }
            }
        }
        assert_eq!(gap_level(1), 0);
        assert_eq!(gap_level(7), 2);
        assert_eq!(gap_level(8), 3);
        assert_eq!(gap_level(u32::MAX), GAP_LEVELS - 1);
    }

    /// The 4 quarter turns of a random convex chart's footprint, about `size` texels across.
    fn random_footprints(rng: &mut SplitMix64, size: f64) -> Vec<Option<Footprint>> {
        let (rx, ry) = (rng.range(0.2, 1.0) * size, rng.range(0.2, 1.0) * size);
        let (pts, tris) = convex(rng, rx, ry, 9);
        let (lo, hi) = super::super::bbox(&pts).unwrap();
        let box_size = [0, 1].map(|k| (hi[k] - lo[k] + 1.0).ceil() as u32);
        let pts: Vec<[f64; 2]> = pts
            .iter()
            .map(|p| [p[0] - lo[0] + 0.5, p[1] - lo[1] + 0.5])
            .collect();
        let base = rasterize(&pts, &tris, box_size);
        (0..4).map(|k| Some(turned_footprint(&base, k))).collect()
    }

    /// Whether `fp` at (x, y) meets an occupied texel of `atlas`, texel by texel.
    fn collides(atlas: &Atlas, fp: &Footprint, x: u32, y: u32) -> bool {
        (0..fp.width).any(|c| {
            fp.column(c)
                .iter()
                .any(|r| (r[0]..=r[1]).any(|j| occupied(atlas.column(x + c), y + j)))
        })
    }

    /// The branch and bound of `best_place` (sampled bounds, blocks by increasing bound)
    /// finds the minimum of an exhaustive search, whose lowest free places are checked texel
    /// by texel, in atlases filled at random.
    #[test]
    fn best_place_is_the_exhaustive_minimum() {
        let mut rng = SplitMix64::new(5);
        // Wide enough for 4 footprints × ~380 columns: about 6 blocks of candidates.
        let (width, height) = (400u32, 160u32);
        for round in 0..12 {
            let mut atlas = Atlas::new(width, height);
            for _ in 0..(4 + round * 2) {
                let fps = random_footprints(&mut rng, 30.0);
                let fp = fps[0].as_ref().unwrap();
                let x = (rng.next_u64() % (width - fp.width + 1) as u64) as u32;
                let y = (rng.next_u64() % (height - fp.height + 1) as u64) as u32;
                atlas.place(fp, x, y, 2);
            }
            let fps = random_footprints(&mut rng, 20.0);
            // Slots a rule does not try (`None`) among the footprints, as `attempt` hides them.
            let slots = [Some(0), None, Some(1), None, None, Some(2), Some(3)];
            let refs: Vec<Option<&Footprint>> = slots
                .iter()
                .map(|i| i.and_then(|i: usize| fps[i].as_ref()))
                .collect();
            // Every free place: (k, x, y, height, width, trapped texels).
            let mut places = Vec::new();
            for (k, fp) in refs.iter().enumerate() {
                let Some(fp) = fp else { continue };
                for x in 0..=width - fp.width {
                    let lowest = (0..=height - fp.height).find(|&y| !collides(&atlas, fp, x, y));
                    let found = atlas.lowest_fit(fp, x, atlas.fit_range(fp, x), height - fp.height);
                    assert_eq!(found, lowest, "round {round}, footprint {k}, x {x}");
                    if let Some(y) = lowest {
                        let trapped = atlas.trapped(fp, x, y) as f64;
                        places.push((k as u8, x, y, fp.height, fp.width, trapped));
                    }
                }
            }
            // Every rule's weight, and 0 (no pruning by the trapped texels).
            let mut weights: Vec<f64> = RULES.iter().map(|r| r.trapped_weight).collect();
            weights.push(0.0);
            weights.sort_by(f64::total_cmp);
            weights.dedup();
            for weight in weights {
                let exhaustive = places
                    .iter()
                    .map(|&(k, x, y, h, w, trapped)| {
                        let score = y + h + (weight * trapped / w as f64).round() as u32;
                        (score, k, x, y)
                    })
                    .min();
                let found = best_place(&atlas, &refs, weight);
                assert_eq!(found, exhaustive, "round {round}, weight {weight}");
            }
        }
    }

    /// The later rules pack, at the density the search found, charts that the first rule
    /// alone does not: on some of 12 random sets (each packing checked by `pack_and_check`),
    /// some of them with a chart in one of the extra orientations. Beyond [`RULE_CHARTS`]
    /// charts the first rule alone is tried.
    #[test]
    fn later_rules_pack_what_the_first_does_not() {
        let (resolution, padding) = (256u32, 2u32);
        let options = TexelOptions::DEFAULT
            .with_resolution(resolution)
            .with_padding(padding);
        let (mut helped, mut turned) = (0, 0);
        for seed in 0..12u64 {
            let charts = mixed_charts(24, seed);
            let (p, _) = pack_and_check(&charts, &options);
            let (uv, tris) = split(&charts);
            let variants: Vec<Vec<Prepared>> = uv
                .iter()
                .zip(&tris)
                .map(|(p, t)| Prepared::variants(p, t, true))
                .collect();
            let order: Vec<usize> = (0..uv.len()).filter(|&i| !uv[i].is_empty()).collect();
            let rules = ordered_rules(&variants, &order);
            assert_eq!(rules.len(), RULES.len());
            let s = p.texels_per_unit;
            let by = |rules: &[Ordered]| {
                attempt(&variants, &tris, rules, s, resolution, resolution, padding)
            };
            if by(&rules[..1]).is_none() {
                helped += 1;
                let packed = by(&rules).expect("the density the search found fits");
                let extra = |&i: &usize| variants[i][packed.placements[i].variant as usize].extra;
                if order.iter().any(extra) {
                    turned += 1;
                }
            }
        }
        eprintln!(
            "the later rules packed {helped} of 12 random sets where the first did not, \
             {turned} of them with an extra orientation"
        );
        assert!(helped >= 3 && turned >= 1, "{helped} {turned}");

        let many = mixed_charts(RULE_CHARTS, 1);
        let (uv, tris) = split(&many);
        assert_eq!(uv.len(), RULE_CHARTS + 1);
        let variants: Vec<Vec<Prepared>> = uv
            .iter()
            .zip(&tris)
            .map(|(p, t)| Prepared::variants(p, t, false))
            .collect();
        assert!(variants.iter().flatten().all(|p| !p.extra));
        let order: Vec<usize> = (0..uv.len()).collect();
        assert_eq!(ordered_rules(&variants, &order).len(), 1);
        assert_eq!(ordered_rules(&variants, &order[1..]).len(), RULES.len());
    }

    #[test]
    fn a_small_chart_goes_into_a_hole() {
        // A 10 × 10 frame around a 6 × 6 hole fills the 64² atlas at 6.3 texels per unit; the
        // 4 × 4 square (25.2 texels + padding) fits only in the hole.
        let frame = lattice(5, 5, [2.0; 2], |i, j| {
            !(1..4).contains(&i) || !(1..4).contains(&j)
        });
        let square = moved(lattice(1, 1, [4.0; 2], |_, _| true), 0.0, [30.0, 0.0]);
        let charts = vec![square, frame];
        let options = TexelOptions::DEFAULT
            .with_resolution(64)
            .with_padding(2)
            .with_texels_per_unit(Some(6.3));
        let (p, uv) = pack_and_check(&charts, &options);
        assert_eq!(p.tries, 1);
        // The square's centre is the frame's.
        let centre = |c: &[[f64; 2]]| {
            let (lo, hi) = super::super::bbox(c).unwrap();
            [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]
        };
        let (a, b) = (centre(&uv[0]), centre(&uv[1]));
        assert!(
            (a[0] - b[0]).abs() < 0.1 && (a[1] - b[1]).abs() < 0.1,
            "{a:?} {b:?}"
        );
    }

    #[test]
    fn fixed_density_errors_and_fits() {
        let charts = squares_and_discs(30, 4);
        let (mut uv, tris) = split(&charts);
        let before = uv.clone();
        let big = TexelOptions::DEFAULT
            .with_resolution(128)
            .with_texels_per_unit(Some(40.0));
        match pack_texels(&mut uv, &tris, &big) {
            Err(TexelError::DoesNotFit {
                rows: Some(rows), ..
            }) => assert!(rows > 128, "{rows}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(uv, before, "nothing moves on error");
        let e = pack_texels(
            &mut uv,
            &tris,
            &big.clone().with_texels_per_unit(Some(200.0)),
        )
        .unwrap_err();
        assert!(
            matches!(e, TexelError::ChartTooLarge { texels, .. } if texels > 128),
            "{e}"
        );
        assert!(e.to_string().contains("raise the resolution"), "{e}");
        // A density that fits is used as given.
        let (p, _) = pack_and_check(&charts, &big.clone().with_texels_per_unit(Some(10.0)));
        assert_eq!((p.texels_per_unit, p.tries), (10.0, 1));
    }

    #[test]
    fn single_huge_chart_fills_the_atlas() {
        let square = moved(lattice(30, 30, [0.1; 2], |_, _| true), 0.7, [3.0, -2.0]);
        let (p, _) = pack_and_check(&[square], &TexelOptions::DEFAULT.with_resolution(256));
        assert!(p.utilization > 0.99, "{p:?}");
        // Turned back by 0.7 (to the square's own axes), up to quarter turns.
        let r = (p.rotations[0] + 0.7).rem_euclid(PI / 2.0);
        assert!(r < 1e-9 || PI / 2.0 - r < 1e-9, "{}", p.rotations[0]);
        let (p, _) = pack_and_check(&[disc(3.0)], &TexelOptions::DEFAULT.with_resolution(300));
        assert!(p.utilization > 0.75, "{p:?}");
    }

    #[test]
    fn empty_and_degenerate_input() {
        let mut none: Vec<Vec<[f64; 2]>> = Vec::new();
        let p = pack_texels(&mut none, &[], &TexelOptions::DEFAULT).unwrap();
        assert_eq!((p.rows_used, p.utilization, p.tries), (0, 0.0, 0));
        // Charts without points, without triangles, or collapsed to a point or a segment.
        let charts: Vec<Chart> = vec![
            (vec![], vec![]),
            (vec![[3.0, 4.0], [5.0, 4.0]], vec![]),
            (vec![[1.0, 1.0]; 3], vec![[0, 1, 2]]),
            (vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], vec![[0, 1, 2]]),
            disc(1.0),
        ];
        let (p, uv) = pack_and_check(&charts, &TexelOptions::DEFAULT.with_resolution(64));
        assert!(uv[0].is_empty() && p.rotations[0] == 0.0);
        assert!(
            uv.iter()
                .flatten()
                .all(|q| (0.0..=1.0).contains(&q[0]) && (0.0..=1.0).contains(&q[1]))
        );
        // Bad input.
        let (mut uv, tris) = split(&charts);
        let e = |uv: &mut [Vec<[f64; 2]>], tris: &[Vec<[u32; 3]>], o: TexelOptions| {
            pack_texels(uv, tris, &o).unwrap_err()
        };
        assert_eq!(
            e(&mut uv, &tris, TexelOptions::DEFAULT.with_resolution(0)),
            TexelError::ZeroResolution
        );
        assert!(matches!(
            e(
                &mut uv,
                &tris,
                TexelOptions::DEFAULT.with_texels_per_unit(Some(-1.0))
            ),
            TexelError::BadDensity(_)
        ));
        assert!(matches!(
            e(&mut uv, &tris[1..], TexelOptions::DEFAULT),
            TexelError::LengthMismatch { .. }
        ));
        let mut bad_tris = tris.clone();
        bad_tris[4][2] = [0, 1, 99];
        assert!(matches!(
            e(&mut uv, &bad_tris, TexelOptions::DEFAULT),
            TexelError::BadIndex {
                chart: 4,
                triangle: 2,
                index: 99,
                ..
            }
        ));
        uv[4][3][1] = f64::NAN;
        assert!(matches!(
            e(&mut uv, &tris, TexelOptions::DEFAULT),
            TexelError::NonFinite {
                chart: 4,
                point: 3,
                ..
            }
        ));
    }

    #[test]
    fn padding_0_and_8() {
        let charts = mixed_charts(30, 5);
        let o = TexelOptions::DEFAULT.with_resolution(512);
        let (p0, _) = pack_and_check(&charts, &o.clone().with_padding(0));
        let (p8, uv8) = pack_and_check(&charts, &o.clone().with_padding(8));
        eprintln!(
            "padding 0: {:.3}, padding 8: {:.3}",
            p0.utilization, p8.utilization
        );
        assert!(p8.utilization < p0.utilization && p8.texels_per_unit < p0.texels_per_unit);
        // The padding-8 atlas passes the check at padding 8, so at every smaller padding.
        let (_, tris) = split(&charts);
        let (all, t, of) = flatten(&uv8, &tris);
        assert!(check_texel_padding(&all, &t, &of, 512, 3).is_ok());
    }

    #[test]
    fn check_finds_charts_too_close() {
        // Two squares in texel units at resolution 16: [2, 4]² (texels 1..=4 touched, closed
        // squares) and [5.5, 7.5] × [2, 4] (texels 5..=7): adjacent texels, Chebyshev 1.
        let r = 16.0;
        let sq = |x0: f64| {
            [[x0, 2.0], [x0 + 2.0, 2.0], [x0 + 2.0, 4.0], [x0, 4.0]].map(|p| [p[0] / r, p[1] / r])
        };
        let mut uv: Vec<[f64; 2]> = sq(2.0).into_iter().chain(sq(5.5)).collect();
        let tris = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let of = [0, 0, 1, 1];
        let c = check_texel_padding(&uv, &tris, &of, 16, 2);
        assert!(
            c.conflicting_texels > 0 && c.first_conflict == Some([0, 1]),
            "{c:?}"
        );
        assert_eq!(c.covered_texels, 16 + 12);
        assert!(check_texel_padding(&uv, &tris, &of, 16, 0).is_ok());
        // Overlap counts even without padding; so do points outside and bad triangles.
        let c = check_texel_padding(&uv, &tris, &[0, 0, 0, 1], 16, 0);
        assert!(c.conflicting_texels > 0, "{c:?}");
        uv[0][0] = -0.01;
        let c = check_texel_padding(&uv, &[[0, 1, 2], [0, 1, 99]], &[0], 16, 0);
        assert_eq!((c.points_outside, c.invalid_triangles), (1, 1));
    }

    #[test]
    fn packing_is_deterministic() {
        let charts = mixed_charts(50, 9);
        let o = TexelOptions::DEFAULT.with_resolution(512);
        let (pa, a) = pack_and_check(&charts, &o);
        let (pb, b) = pack_and_check(&charts, &o);
        assert_eq!(pa, pb);
        let bits = |v: &[Vec<[f64; 2]>]| -> Vec<u64> {
            v.iter()
                .flatten()
                .flat_map(|p| p.map(f64::to_bits))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
    }

    #[test]
    fn density_search_is_bounded() {
        // 100 charts need at least 100 · (1 + 2·2)²... more than the 8 × 8 texels: no density
        // fits, and the search stops after its bounded tries.
        let charts = squares_and_discs(100, 6);
        let (mut uv, tris) = split(&charts);
        let o = TexelOptions::DEFAULT.with_resolution(8).with_padding(2);
        match pack_texels(&mut uv, &tris, &o) {
            Err(e @ TexelError::NoFit { tries, .. }) => {
                assert_eq!(tries, 1 + MAX_DESCENT, "{e}");
                assert!(e.to_string().contains("raise the resolution"));
            }
            other => panic!("{other:?}"),
        }
    }

    /// Pack times (release: `cargo test --release -- --ignored --nocapture measure`): 50
    /// charts of 20k triangles in all, and one chart of 1M triangles, at 1024².
    #[test]
    #[ignore]
    fn measure_pack_times() {
        let mut rng = SplitMix64::new(12);
        let many: Vec<Chart> = (0..50)
            .map(|i| {
                let n = 16;
                let (w, h) = (rng.range(0.5, 3.0), rng.range(0.5, 3.0));
                let c = if i % 2 == 0 {
                    lattice(n, n, [w / n as f64, h / n as f64], |_, _| true)
                } else {
                    lattice(n, n, [w / n as f64; 2], |i, j| i < n / 2 || j < n / 2)
                };
                moved(c, rng.range(0.0, 2.0 * PI), [0.0, 0.0])
            })
            .collect();
        let n: usize = many.iter().map(|c| c.1.len()).sum();
        let t = std::time::Instant::now();
        let (mut uv, tris) = split(&many);
        let p = pack_texels(&mut uv, &tris, &TexelOptions::DEFAULT).unwrap();
        eprintln!(
            "50 charts, {n} triangles: {:?}, utilization {:.3}, tries {}",
            t.elapsed(),
            p.utilization,
            p.tries
        );
        let (mut pts, tris) = lattice(707, 707, [1.0 / 707.0; 2], |_, _| true);
        for p in &mut pts {
            p[0] += 0.1 * (3.0 * p[1]).sin();
        }
        let t = std::time::Instant::now();
        let (mut uv, tris) = (vec![pts], vec![tris]);
        let p = pack_texels(&mut uv, &tris, &TexelOptions::DEFAULT).unwrap();
        eprintln!(
            "1 chart, {} triangles: {:?}, utilization {:.3}, tries {}",
            tris[0].len(),
            t.elapsed(),
            p.utilization,
            p.tries
        );
    }
}
