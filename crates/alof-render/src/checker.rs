//! Checkerboard views: the 3D mesh textured with a checkerboard through its UVs, from several
//! directions side by side (like Fig. 4c of the paper), rendered on the CPU.
//!
//! # The renderer
//!
//! * **Camera.** The first view looks at the mesh along the normal of its best-fit plane (the
//!   principal axis of least variance of the vertices), from the side most triangle normals
//!   face. Up is world +Y, or +Z when +Y is within 37° of the viewing direction, made
//!   orthogonal to it. View k turns this direction about the up axis by an azimuth (4 views:
//!   0°, 60°, 180°, 300°; in general the first of 0, 60, 180, 300, 120, 240, 30, 210, sorted)
//!   and raises it by the elevation. The camera is perspective (30° field of view) at a
//!   distance where the bounding sphere fits, and each view is zoomed and centred so that the
//!   projected mesh fills 92% of its square tile.
//! * **Rasterizer.** A z-buffer (1/z per sample) over `s × s` samples per pixel, the exact
//!   integer scan conversion of this crate, deferred shading: the nearest triangle and its
//!   perspective-correct barycentric weights per sample, then one shading pass.
//! * **Texture.** u, v are interpolated perspective-correctly; the square of the checkerboard
//!   is ⌊u·N⌋ + ⌊v·N⌋ mod 2 with N = `CheckerOptions::checks` squares per UV unit
//!   ([`CHECKER_LIGHT`] and [`CHECKER_DARK`]). Triangles with a non-finite UV corner are
//!   [`NO_UV_COLOR`]; flipped UV triangles are mixed 45% with [`crate::FLIP_COLOR`].
//! * **Shading.** Lambert + ambient, 0.28 + 0.72·max(0, n·l), with a light just above the
//!   camera (towards the eye + 0.3·up, so that views at opposite azimuths are lit alike) and
//!   smooth normals (area-weighted vertex normals; the face normal where they disagree with
//!   it). Back faces are shaded with the reversed normal, so open meshes look
//!   solid from behind, and are tinted towards [`BACK_TINT`] (30%) to tell them apart.

use alof::geom::{add3, cross3, dot3, norm3, scale3, sub3};
use rayon::prelude::*;

use crate::error::RenderError;
use crate::font::{self, LARGE_BOLD, SMALL};
use crate::image::{Canvas, Image};
use crate::layout::{BACKGROUND, FLIP_COLOR, NOTE_COLOR, TEXT_COLOR};
use crate::mesh::UvMesh;

/// The light squares of the checkerboard (before shading).
pub const CHECKER_LIGHT: [u8; 3] = [240, 236, 226];
/// The dark squares of the checkerboard (before shading).
pub const CHECKER_DARK: [u8; 3] = [38, 84, 176];
/// Triangles without finite UVs (before shading).
pub const NO_UV_COLOR: [u8; 3] = [165, 165, 165];
/// The tint of back faces.
pub const BACK_TINT: [u8; 3] = [150, 120, 90];

/// Height of the header strip above the tiles, in pixels.
const HEADER: u32 = 64;

/// Options of the checkerboard views.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CheckerOptions {
    /// Side of each view's square tile in pixels, 64 to 4096 (default 512).
    pub size: u32,
    /// Number of views, 1 to 8 (default 4); up to 4 per row.
    pub views: u32,
    /// Checker squares per UV unit; `None` (default): 20 across the longer side of the UV
    /// bounding box.
    pub checks: Option<f64>,
    /// Elevation of every view above the first view's plane, in degrees, −89 to 89
    /// (default 20).
    pub elevation_deg: f64,
    /// Title line (default: empty).
    pub title: String,
    /// Samples per pixel along each axis for antialiasing, 1 to 8 (default 2: 4 samples per
    /// pixel; times: docs/benchmarks.md, "`alof render`"); lowered where a view's buffers
    /// would pass 2²⁸ bytes.
    pub supersample: u32,
}

impl Default for CheckerOptions {
    fn default() -> Self {
        CheckerOptions {
            size: 512,
            views: 4,
            checks: None,
            elevation_deg: 20.0,
            title: String::new(),
            supersample: 2,
        }
    }
}

impl CheckerOptions {
    /// Sets [`CheckerOptions::size`].
    pub fn with_size(mut self, size: u32) -> Self {
        self.size = size;
        self
    }

    /// Sets [`CheckerOptions::views`].
    pub fn with_views(mut self, views: u32) -> Self {
        self.views = views;
        self
    }

    /// Sets [`CheckerOptions::checks`].
    pub fn with_checks(mut self, checks: Option<f64>) -> Self {
        self.checks = checks;
        self
    }

    /// Sets [`CheckerOptions::title`].
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Sets [`CheckerOptions::supersample`].
    pub fn with_supersample(mut self, supersample: u32) -> Self {
        self.supersample = supersample;
        self
    }

    /// Sets [`CheckerOptions::elevation_deg`].
    pub fn with_elevation_deg(mut self, elevation_deg: f64) -> Self {
        self.elevation_deg = elevation_deg;
        self
    }

    fn check(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::BadOption(m));
        if !(64..=4096).contains(&self.size) {
            return bad(format!(
                "view size {} px is out of range (64 to 4096)",
                self.size
            ));
        }
        if !(1..=8).contains(&self.views) {
            return bad(format!("{} views: 1 to 8 are possible", self.views));
        }
        if let Some(c) = self.checks
            && !(c.is_finite() && c > 0.0)
        {
            return bad(format!(
                "{c} checker squares per UV unit: a positive number is needed"
            ));
        }
        if !(self.elevation_deg.is_finite() && self.elevation_deg.abs() <= 89.0) {
            return bad(format!(
                "elevation {}° is out of range (−89 to 89)",
                self.elevation_deg
            ));
        }
        if !(1..=8).contains(&self.supersample) {
            return bad(format!(
                "supersampling {} is out of range (1 to 8)",
                self.supersample
            ));
        }
        Ok(())
    }
}

/// The checkerboard views and what was used to draw them.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct CheckerRender {
    /// The picture: a header strip, then the views in tiles of `size × size` pixels.
    pub image: Image,
    /// Checker squares per UV unit used.
    pub checks: f64,
    /// Each view's tile in the picture: x, y, width, height (pixels).
    pub tiles: Vec<[u32; 4]>,
    /// Each view's azimuth in degrees.
    pub azimuths: Vec<f64>,
    /// Triangles drawn (finite 3D corners).
    pub drawn: usize,
}

type V3 = [f64; 3];

fn normalize(a: V3) -> Option<V3> {
    let l = norm3(a);
    (l.is_finite() && l > 0.0).then(|| scale3(a, 1.0 / l))
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix (cyclic Jacobi).
fn smallest_eigenvector(mut a: [[f64; 3]; 3]) -> V3 {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= 1e-30 * (a[0][0].abs() + a[1][1].abs() + a[2][2].abs()) || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J with the rotation J in the (p, q) plane.
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            a[p] = [0, 1, 2].map(|k| c * row_p[k] - s * row_q[k]);
            a[q] = [0, 1, 2].map(|k| s * row_p[k] + c * row_q[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let k = (0..3)
        .min_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))
        .unwrap_or(2);
    [v[0][k], v[1][k], v[2][k]]
}

/// Rotates `v` about the unit axis `k` by `angle` radians (Rodrigues).
fn rotate(v: V3, k: V3, angle: f64) -> V3 {
    let (s, c) = angle.sin_cos();
    add3(
        add3(scale3(v, c), scale3(cross3(k, v), s)),
        scale3(k, dot3(k, v) * (1.0 - c)),
    )
}

/// The azimuths of `n` views, in degrees (module documentation).
fn azimuths(n: usize) -> Vec<f64> {
    let mut a: Vec<f64> = [0.0, 60.0, 180.0, 300.0, 120.0, 240.0, 30.0, 210.0]
        .into_iter()
        .take(n)
        .collect();
    a.sort_by(f64::total_cmp);
    a
}

fn mix(a: [f64; 3], b: [u8; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| a[k] + (f64::from(b[k]) - a[k]) * t)
}

/// Geometry shared by every view.
struct Scene<'a> {
    mesh: &'a UvMesh<'a>,
    drawable: Vec<usize>,
    face_normal: Vec<V3>,
    vertex_normal: Vec<V3>,
    flipped: Vec<bool>,
    center: V3,
    radius: f64,
    front: V3,
    up: V3,
    checks: f64,
}

/// A camera: position and orthonormal basis (right, up, back = towards the camera).
#[derive(Clone, Copy)]
struct Camera {
    eye: V3,
    right: V3,
    up: V3,
    back: V3,
}

/// Renders the checkerboard views (see the module documentation).
///
/// Errors: options out of range, no triangle with finite 3D corners, all vertices at one
/// point. Non-finite UVs are drawn grey, not an error.
pub fn render_checker(mesh: &UvMesh, opts: &CheckerOptions) -> Result<CheckerRender, RenderError> {
    opts.check()?;
    let n = mesh.n_triangles();
    let drawable: Vec<usize> = (0..n)
        .filter(|&t| mesh.corners(t).iter().flatten().all(|c| c.is_finite()))
        .collect();
    if drawable.is_empty() {
        return Err(RenderError::NothingToDraw(if n == 0 {
            "the mesh has no triangles".into()
        } else {
            format!("none of the {n} triangles has finite 3D corners")
        }));
    }
    let positions = mesh.positions();
    let mut used = vec![false; positions.len()];
    let mut face_normal = vec![[0.0; 3]; n];
    let mut vertex_normal = vec![[0.0; 3]; positions.len()];
    let mut total_normal = [0.0; 3];
    for &t in &drawable {
        let p = mesh.corners(t);
        let nrm = cross3(sub3(p[1], p[0]), sub3(p[2], p[0]));
        total_normal = add3(total_normal, nrm);
        face_normal[t] = normalize(nrm).unwrap_or([0.0; 3]);
        for &v in &mesh.triangles()[t] {
            used[v as usize] = true;
            vertex_normal[v as usize] = add3(vertex_normal[v as usize], nrm);
        }
    }
    for nv in &mut vertex_normal {
        *nv = normalize(*nv).unwrap_or([0.0; 3]);
    }
    let used_points: Vec<V3> = positions
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(p, _)| *p)
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &used_points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let center = scale3(add3(lo, hi), 0.5);
    let radius = used_points
        .iter()
        .map(|p| norm3(sub3(*p, center)))
        .fold(0.0, f64::max);
    if !(radius.is_finite() && radius > 0.0) {
        return Err(RenderError::NothingToDraw(
            "every vertex is at the same point (or the mesh is too large to frame)".into(),
        ));
    }
    let mut cov = [[0.0; 3]; 3];
    for p in &used_points {
        let d = scale3(sub3(*p, center), 1.0 / radius);
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += d[i] * d[j];
            }
        }
    }
    let mut front = normalize(smallest_eigenvector(cov)).unwrap_or([0.0, 0.0, 1.0]);
    if dot3(front, total_normal) < 0.0 {
        front = scale3(front, -1.0);
    }
    let world_up = if front[1].abs() < 0.8 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let up =
        normalize(sub3(world_up, scale3(front, dot3(world_up, front)))).unwrap_or([0.0, 1.0, 0.0]);

    let flipped: Vec<bool> = (0..n)
        .map(|t| {
            let q = mesh.uv_corners(t);
            (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1])
                < 0.0
        })
        .collect();
    let checks = opts.checks.unwrap_or_else(|| {
        let mut ulo = [f64::INFINITY; 2];
        let mut uhi = [f64::NEG_INFINITY; 2];
        for &t in &drawable {
            for q in mesh.uv_corners(t) {
                if q.iter().all(|c| c.is_finite()) {
                    for k in 0..2 {
                        ulo[k] = ulo[k].min(q[k]);
                        uhi[k] = uhi[k].max(q[k]);
                    }
                }
            }
        }
        let extent = (uhi[0] - ulo[0]).max(uhi[1] - ulo[1]);
        if extent.is_finite() && extent > 0.0 {
            20.0 / extent
        } else {
            20.0
        }
    });

    let scene = Scene {
        mesh,
        drawable,
        face_normal,
        vertex_normal,
        flipped,
        center,
        radius,
        front,
        up,
        checks,
    };
    let az = azimuths(opts.views as usize);
    let elevation = opts.elevation_deg.to_radians();
    let size = opts.size;
    let s =
        crate::image::fit_supersample(opts.supersample as usize, size as usize, size as usize, 19);
    let tiles_img: Vec<Image> = az
        .par_iter()
        .map(|&a| {
            let dir = rotate(scene.front, scene.up, a.to_radians());
            let back = normalize(add3(
                scale3(dir, elevation.cos()),
                scale3(scene.up, elevation.sin()),
            ))
            .unwrap_or(dir);
            let right = normalize(cross3(scene.up, back)).unwrap_or([1.0, 0.0, 0.0]);
            let cam_up = cross3(back, right);
            let distance = scene.radius / (15f64.to_radians()).sin() * 1.1;
            let camera = Camera {
                eye: add3(scene.center, scale3(back, distance)),
                right,
                up: cam_up,
                back,
            };
            render_view(&scene, &camera, size as usize, s)
        })
        .collect();

    let cols = (opts.views as usize).min(4);
    let rows = (opts.views as usize).div_ceil(4);
    let mut image = Image::new(cols as u32 * size, HEADER + rows as u32 * size, BACKGROUND);
    let mut tiles = Vec::new();
    for (k, (tile, a)) in tiles_img.iter().zip(&az).enumerate() {
        let (x, y) = ((k % 4) as u32 * size, HEADER + (k / 4) as u32 * size);
        image.paste(tile, x, y);
        tiles.push([x, y, size, size]);
        let label = if *a == 0.0 {
            "front".to_string()
        } else if *a == 180.0 {
            "back".to_string()
        } else {
            format!("azimuth {a:.0}°")
        };
        font::draw_text(
            &mut image,
            i64::from(x) + 10,
            i64::from(y + size) - 26,
            &label,
            SMALL,
            NOTE_COLOR,
        );
        if k > 0 && k % 4 != 0 {
            image.fill_rect(
                i64::from(x),
                i64::from(y),
                i64::from(x) + 1,
                i64::from(y + size),
                [225; 3],
            );
        }
    }
    let title_y = 8;
    if !opts.title.is_empty() {
        let title = font::clip(
            &opts.title,
            (image.width() as usize).saturating_sub(24) / 11,
        );
        font::draw_text(&mut image, 12, title_y, &title, LARGE_BOLD, TEXT_COLOR);
    }
    let note = format!(
        "checkerboard {} squares per UV unit | elevation {:.0}° | back faces tinted brown | flipped UV triangles magenta",
        short(checks),
        opts.elevation_deg
    );
    font::draw_text(&mut image, 12, title_y + 30, &note, SMALL, NOTE_COLOR);
    Ok(CheckerRender {
        image,
        checks,
        tiles,
        azimuths: az,
        drawn: scene.drawable.len(),
    })
}

fn short(v: f64) -> String {
    if (0.01..1e5).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// The barycentric weights in 3D of the point whose screen-space weights are `b`, for corners
/// at inverse depths `iz` (1/z): b_k·iz_k / Σ b_j·iz_j. Attributes interpolated with these
/// weights (UVs, normals) are perspective-correct.
fn perspective_correct(b: [f64; 3], iz: [f64; 3]) -> [f64; 3] {
    let z = dot3(b, iz);
    [b[0] * iz[0] / z, b[1] * iz[1] / z, b[2] * iz[2] / z]
}

/// One view: z-buffer pass, then shading, resolved to `size × size` pixels.
fn render_view(scene: &Scene, cam: &Camera, size: usize, s: usize) -> Image {
    let mesh = scene.mesh;
    let positions = mesh.positions();
    let focal = 1.0 / 15f64.to_radians().tan();
    // Camera-space projection of every used vertex: (x/z, y/z) with z the depth.
    let project = |p: V3| -> (f64, f64, f64) {
        let q = sub3(p, cam.eye);
        let z = -dot3(q, cam.back);
        (
            focal * dot3(q, cam.right) / z,
            focal * dot3(q, cam.up) / z,
            z,
        )
    };
    let mut projected = vec![(0.0, 0.0, 0.0); positions.len()];
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut seen = vec![false; positions.len()];
    for &t in &scene.drawable {
        for &v in &mesh.triangles()[t] {
            let v = v as usize;
            if !seen[v] {
                seen[v] = true;
                let pr = project(positions[v]);
                projected[v] = pr;
                lo = [lo[0].min(pr.0), lo[1].min(pr.1)];
                hi = [hi[0].max(pr.0), hi[1].max(pr.1)];
            }
        }
    }
    let side = (size * s) as f64;
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-12);
    let zoom = 0.92 * side / extent;
    let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let to_screen = |pr: (f64, f64, f64)| -> [f64; 2] {
        [
            side / 2.0 + (pr.0 - mid[0]) * zoom,
            side / 2.0 - (pr.1 - mid[1]) * zoom,
        ]
    };
    let n_samples = size * s * size * s;
    let width = size * s;
    let mut inv_z = vec![0.0f32; n_samples];
    let mut owner = vec![u32::MAX; n_samples];
    let mut bary = vec![[0.0f32; 2]; n_samples];
    for &t in &scene.drawable {
        let tri = mesh.triangles()[t];
        let pr = tri.map(|v| projected[v as usize]);
        if pr.iter().any(|p| p.2.is_nan() || p.2 <= 0.0) {
            continue;
        }
        let iz = pr.map(|p| 1.0 / p.2);
        let screen = pr.map(to_screen);
        crate::raster::fill_triangle(screen, width, width, |x, y, b| {
            let i = y * width + x;
            let z = dot3(b, iz);
            if z as f32 > inv_z[i] {
                inv_z[i] = z as f32;
                owner[i] = t as u32;
                let c = perspective_correct(b, iz);
                bary[i] = [c[0] as f32, c[1] as f32];
            }
        });
    }
    let light = normalize(add3(cam.back, scale3(cam.up, 0.3))).unwrap_or(cam.back);
    // Front- or back-facing, per triangle (a plane faces the eye or not, wherever on it).
    let mut facing = vec![true; mesh.n_triangles()];
    for &t in &scene.drawable {
        let p0 = positions[mesh.triangles()[t][0] as usize];
        facing[t] = dot3(scene.face_normal[t], sub3(cam.eye, p0)) >= 0.0;
    }
    let mut canvas = Canvas::new(width, width, BACKGROUND);
    // Lighting of triangle t at 3D weights b: 0.28 + 0.72·max(0, n·l), n the smooth normal
    // (the face normal where the vertex normals disagree with it), reversed on back faces.
    let shade = |t: usize, b: [f64; 3]| -> f64 {
        let tri = mesh.triangles()[t];
        let fnorm = scene.face_normal[t];
        let vn = tri.map(|v| scene.vertex_normal[v as usize]);
        let smooth = normalize(add3(
            add3(scale3(vn[0], b[0]), scale3(vn[1], b[1])),
            scale3(vn[2], b[2]),
        ));
        let mut normal = match smooth {
            Some(nv) if dot3(nv, fnorm) > 0.3 => nv,
            _ => fnorm,
        };
        if !facing[t] {
            normal = scale3(normal, -1.0);
        }
        0.28 + 0.72 * dot3(normal, light).max(0.0)
    };
    // Unshaded colour of triangle t (UV corners q) at 3D weights b.
    let base = |t: usize, q: &[[f64; 2]; 3], b: [f64; 3]| -> [f64; 3] {
        let u = b[0] * q[0][0] + b[1] * q[1][0] + b[2] * q[2][0];
        let v = b[0] * q[0][1] + b[1] * q[1][1] + b[2] * q[2][1];
        let texture = if u.is_finite() && v.is_finite() {
            // Parity of ⌊u·N⌋ + ⌊v·N⌋ (saturating casts: far-away UVs stay finite).
            let cell =
                ((u * scene.checks).floor() as i64).wrapping_add((v * scene.checks).floor() as i64);
            if cell & 1 == 0 {
                CHECKER_LIGHT
            } else {
                CHECKER_DARK
            }
        } else {
            NO_UV_COLOR
        };
        let mut color = texture.map(f64::from);
        if scene.flipped[t] {
            color = mix(color, FLIP_COLOR, 0.45);
        }
        if !facing[t] {
            color = mix(color, BACK_TINT, 0.3);
        }
        color
    };
    let weights = |i: usize| -> [f64; 3] {
        let [b0, b1] = bary[i].map(f64::from);
        [b0, b1, 1.0 - b0 - b1]
    };
    let put = |c: [f64; 3], k: f64| c.map(|c| (c * k + 0.5).clamp(0.0, 255.0) as u8);
    // Per pixel: where all its samples show one triangle, the lighting (smooth across the
    // pixel) is computed once, at the samples' mean weights; the texture is still looked up
    // per sample, so checker edges stay antialiased.
    let mut index = Vec::with_capacity(s * s);
    for py in 0..size {
        for px in 0..size {
            index.clear();
            for j in 0..s {
                let row = (py * s + j) * width + px * s;
                index.extend(row..row + s);
            }
            let first = owner[index[0]];
            if first != u32::MAX && index.iter().all(|&i| owner[i] == first) {
                let t = first as usize;
                let q = mesh.uv_corners(t);
                let mut mean = [0.0; 3];
                for &i in &index {
                    let b = weights(i);
                    mean = [mean[0] + b[0], mean[1] + b[1], mean[2] + b[2]];
                }
                let k = shade(t, mean.map(|m| m / index.len() as f64));
                for &i in &index {
                    canvas.samples[i] = put(base(t, &q, weights(i)), k);
                }
            } else {
                for &i in &index {
                    let t = owner[i];
                    if t == u32::MAX {
                        continue;
                    }
                    let t = t as usize;
                    let b = weights(i);
                    canvas.samples[i] = put(base(t, &mesh.uv_corners(t), b), shade(t, b));
                }
            }
        }
    }
    canvas.resolve(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_finds_the_axis_of_least_variance() {
        // Points spread along x and y, thin along the direction (1, 1, 1)/√3 rotated…
        let a = [[4.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.01]];
        let v = smallest_eigenvector(a);
        assert!((v[2].abs() - 1.0).abs() < 1e-12, "{v:?}");
        // A rotated matrix: R diag(3, 2, 0.1) Rᵀ with R a rotation about z by 30°.
        let (s, c) = 30f64.to_radians().sin_cos();
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let d = [0.1, 3.0, 2.0];
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum();
            }
        }
        let v = smallest_eigenvector(m);
        assert!((dot3(v, [c, s, 0.0]).abs() - 1.0).abs() < 1e-10, "{v:?}");
    }

    #[test]
    fn perspective_correction_recovers_the_3d_weights() {
        // A triangle at very different depths, projected with x/z, y/z.
        let p = [[-1.0, -1.0, 2.0], [3.0, -0.5, 9.0], [0.5, 2.0, 4.0]];
        let project = |q: V3| [q[0] / q[2], q[1] / q[2]];
        let s = p.map(project);
        let iz = p.map(|q| 1.0 / q[2]);
        for w in [[0.2, 0.3, 0.5], [0.6, 0.3, 0.1], [1.0 / 3.0; 3]] {
            let q = add3(
                add3(scale3(p[0], w[0]), scale3(p[1], w[1])),
                scale3(p[2], w[2]),
            );
            let sq = project(q);
            // Screen-space barycentrics of the projected point.
            let area = |a, b, c| alof::geom::twice_signed_area_uv(&[a, b, c]);
            let total = area(s[0], s[1], s[2]);
            let b = [
                area(sq, s[1], s[2]) / total,
                area(s[0], sq, s[2]) / total,
                area(s[0], s[1], sq) / total,
            ];
            // Without the correction the weights are wrong…
            assert!((b[0] - w[0]).abs() + (b[1] - w[1]).abs() > 1e-2);
            // …with it they are the 3D ones.
            let c = perspective_correct(b, iz);
            for k in 0..3 {
                assert!((c[k] - w[k]).abs() < 1e-12, "{c:?} vs {w:?}");
            }
        }
    }

    /// A flat n × n grid on [0, 1]² with UV = (x, y).
    type Grid = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[f64; 2]>);

    fn grid(n: usize) -> Grid {
        let m = alof::shapes::grid(n, n, 1.0, 1.0);
        let uv = m.positions.iter().map(|p| [p[0], p[1]]).collect();
        (m.positions, m.triangles, uv)
    }

    fn is_dark(c: [u8; 3]) -> bool {
        // Dark squares: blue dominant.
        i32::from(c[2]) > i32::from(c[0]) + 40
    }

    fn is_light(c: [u8; 3]) -> bool {
        // Light squares: near-neutral and bright, but not the background.
        c != BACKGROUND && c[0] > 120 && (i32::from(c[0]) - i32::from(c[2])).abs() < 40
    }

    fn tile_pixels(r: &CheckerRender, k: usize) -> Vec<(u32, u32, [u8; 3])> {
        let [x0, y0, w, h] = r.tiles[k];
        let mut out = Vec::new();
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                out.push((x - x0, y - y0, r.image.get(x, y).unwrap()));
            }
        }
        out
    }

    #[test]
    fn a_flat_square_fills_the_tile_with_both_checker_colours() {
        let (p, t, uv) = grid(8);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let opts = CheckerOptions::default()
            .with_size(160)
            .with_views(1)
            .with_elevation_deg(0.0)
            .with_checks(Some(4.0));
        let r = render_checker(&mesh, &opts).unwrap();
        assert_eq!((r.image.width(), r.image.height()), (160, 160 + HEADER));
        assert_eq!(r.checks, 4.0);
        let px = tile_pixels(&r, 0);
        // Seen head-on, the square's silhouette spans 92% of the tile.
        let covered: Vec<&(u32, u32, [u8; 3])> = px.iter().filter(|p| p.2 != BACKGROUND).collect();
        let xs = covered.iter().map(|p| p.0);
        let (lo, hi) = (xs.clone().min().unwrap(), xs.max().unwrap());
        assert!((hi - lo + 1).abs_diff(147) <= 3, "{lo}..{hi}");
        // Corners of the tile are background; both checker colours are inside.
        assert_eq!(r.image.get(0, HEADER), Some(BACKGROUND));
        assert_eq!(r.image.get(159, HEADER + 159), Some(BACKGROUND));
        let dark = covered.iter().filter(|p| is_dark(p.2)).count();
        let light = covered.iter().filter(|p| is_light(p.2)).count();
        assert!(dark > 3000 && light > 3000, "dark {dark}, light {light}");
        // 4 × 4 squares: the squares alternate along a row through the middle.
        let row: Vec<bool> = px
            .iter()
            .filter(|p| p.1 == 80 && p.2 != BACKGROUND)
            .map(|p| is_dark(p.2))
            .collect();
        let changes = row.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, 3, "{row:?}");
    }

    #[test]
    fn back_faces_are_shaded_and_tinted() {
        let (p, t, uv) = grid(4);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let opts = CheckerOptions::default()
            .with_size(96)
            .with_views(3)
            .with_checks(Some(1.0));
        let r = render_checker(&mesh, &opts).unwrap();
        assert_eq!(r.azimuths, vec![0.0, 60.0, 180.0]);
        let front = r.image.get(r.tiles[0][0] + 48, r.tiles[0][1] + 48).unwrap();
        let back = r.image.get(r.tiles[2][0] + 48, r.tiles[2][1] + 48).unwrap();
        assert_ne!(back, BACKGROUND, "the back of an open sheet is drawn");
        assert!(back.iter().any(|&c| c > 40), "and lit: {back:?}");
        assert_ne!(front, back);
    }

    #[test]
    fn flipped_and_uv_less_triangles_are_marked() {
        let (p, t, mut uv) = grid(2);
        let mut uv_t = t.clone();
        for tri in &mut uv_t {
            tri.swap(1, 2); // every triangle flipped
        }
        let mesh = UvMesh::new(&p, &t, &uv, &uv_t).unwrap();
        let opts = CheckerOptions::default()
            .with_size(64)
            .with_views(1)
            .with_elevation_deg(0.0);
        let r = render_checker(&mesh, &opts).unwrap();
        let c = r.image.get(32, HEADER + 32).unwrap();
        assert!(c[0] > c[1] + 40 && c[2] > c[1] + 40, "magenta mix: {c:?}");
        uv.iter_mut().for_each(|q| *q = [f64::NAN; 2]);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let r = render_checker(&mesh, &opts).unwrap();
        let c = r.image.get(32, HEADER + 32).unwrap();
        assert!(c[0] == c[1] && c[1] == c[2] && c[0] > 60, "grey: {c:?}");
    }

    #[test]
    fn bad_inputs_and_options_are_errors() {
        let (mut p, t, uv) = grid(2);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        for opts in [
            CheckerOptions::default().with_size(8),
            CheckerOptions::default().with_views(0),
            CheckerOptions::default().with_views(9),
            CheckerOptions::default().with_checks(Some(0.0)),
            CheckerOptions::default().with_checks(Some(f64::NAN)),
            CheckerOptions::default().with_elevation_deg(90.0),
        ] {
            assert!(matches!(
                render_checker(&mesh, &opts),
                Err(RenderError::BadOption(_))
            ));
        }
        p.iter_mut().for_each(|q| *q = [1.0, 2.0, 3.0]);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        assert!(matches!(
            render_checker(&mesh, &CheckerOptions::default()),
            Err(RenderError::NothingToDraw(_))
        ));
        p.iter_mut().for_each(|q| *q = [f64::NAN; 3]);
        let mesh = UvMesh::new(&p, &t, &uv, &t).unwrap();
        let e = render_checker(&mesh, &CheckerOptions::default()).unwrap_err();
        assert!(e.to_string().contains("finite 3D corners"), "{e}");
    }

    #[test]
    fn azimuths_are_sorted_and_spread() {
        assert_eq!(azimuths(1), vec![0.0]);
        assert_eq!(azimuths(2), vec![0.0, 60.0]);
        assert_eq!(azimuths(4), vec![0.0, 60.0, 180.0, 300.0]);
        assert_eq!(azimuths(8).len(), 8);
    }

    #[test]
    fn rotation_keeps_length_and_axis() {
        let k = [0.0, 1.0, 0.0];
        let r = rotate([1.0, 0.0, 0.0], k, std::f64::consts::FRAC_PI_2);
        assert!((r[0]).abs() < 1e-12 && (r[2] + 1.0).abs() < 1e-12, "{r:?}");
    }
}
