//! Distortion metrics of a UV map (Sander, Snyder, Gortler, Hoppe 2001).
//!
//! Per triangle T, from the affine map UV → 3D with partial derivatives S_s, S_t:
//! a = S_s·S_s, b = S_s·S_t, c = S_t·S_t (the metric tensor G_T = [[a, b], [b, c]]),
//! Γ, γ = sqrt((a + c ± sqrt((a − c)² + 4b²)) / 2) (largest/smallest singular values),
//! L²(T) = sqrt((a + c) / 2). Mesh L² = sqrt(Σ A₃(T) L²(T)² / Σ A₃(T)), L∞ = max Γ,
//! both after scaling the UV map so that its total area equals the surface area (ideal: 1).
//!
//! # Normalisation
//!
//! Scaling every UV coordinate by k multiplies UV areas by k² and divides S_s, S_t by k, so
//! a, b, c are divided by k². The area-normalising scale is k² = Σ A₃ / Σ |A_uv|, i.e. the
//! normalised metric is σ²·(a, b, c) with σ² = Σ |A_uv| / Σ A₃ (sums over the measured
//! triangles, see below): Γ, γ and L²(T) are multiplied by σ, normalised UV areas are
//! |A_uv| / σ². A uniform scaling of the UVs therefore changes none of the figures.
//!
//! # Special triangles
//!
//! * **Degenerate 3D triangle**: 2·A₃ ≤ 1e-14 · (longest 3D edge)², i.e. collinear or
//!   coincident corners to working precision (scale-free), or a non-finite 3D area. It is
//!   skipped: counted in [`Distortion::degenerate_3d`] and in no other field (not in
//!   `n_triangles`, `flipped`, `zero_area`, nor in any sum, including the σ² normalisation).
//! * **Zero-area UV triangle**: |A_uv| ≤ 1e-14 · Σ|A_uv| (the sum over all triangles with a
//!   finite UV area), or a non-finite UV area, or a metric that overflows. Counted in
//!   [`Distortion::zero_area`]; its stretch is infinite, so L∞ is reported as
//!   `f64::INFINITY` as soon as one exists; it is left out of the L², conformal and area
//!   means (their sums *and* weights). It does enter the angle mean unless a UV coordinate is
//!   non-finite: its corner angles are atan2(0, dot) (0° or 180° for collinear corners, 0°
//!   at coincident ones), the third one being 180° minus the other two.
//! * **Flipped triangle**: A_uv < −(zero-area tolerance). Counted in [`Distortion::flipped`]
//!   and measured like any other triangle: a, b, c do not depend on the sign of A_uv
//!   (Sander's formulas use |A|), and |A_uv| enters the normalisation. Corner angles are
//!   unsigned, so a mirrored triangle scores no angle distortion by itself.
//!
//! No figure of [`Distortion`] is ever NaN. With no measured triangle at all (empty map, or
//! only degenerate 3D triangles) the figures are the ideal ones (l2 = linf = conformal = 1,
//! angle = area = 0) and `n_triangles == 0` says that nothing was measured. When every
//! measured triangle is zero-area, l2, linf, conformal and area_distortion are infinite.
//!
//! # Performance and determinism
//!
//! [`distortion`] makes two parallel passes (rayon) over fixed-size chunks of triangles;
//! chunk results are combined sequentially in chunk order, so the output is bit-identical
//! whatever the number of threads or their timing.

use rayon::prelude::*;

use crate::geom::{add3, cross3, dot2, dot3, norm3, scale3, sub2, sub3, twice_signed_area_uv};

mod live;
pub mod overlap;
mod score;
#[cfg(test)]
mod tests;

pub use live::{LiveFigures, LiveMetrics};
pub use overlap::{
    EdgePair, FAN_ANGLE_TOL, MirroredCharts, OverlapReport, TrianglePair, UvChartLabels,
    boundary_crossings, injective_by_boundary, mirrored_charts, overlaps, overlaps_of_chart,
    uv_chart_labels, uv_charts, weld_uv_seams,
};
pub use score::{FanTriangles, UvMapScore, fan_triangles, score};

/// Relative tolerance for zero-area UV triangles: |A_uv| ≤ `ZERO_AREA_REL_TOL` · Σ|A_uv|.
pub const ZERO_AREA_REL_TOL: f64 = 1e-14;

/// Relative tolerance for degenerate 3D triangles: 2·A₃ ≤ `DEGENERATE_3D_REL_TOL` · (longest
/// edge)².
pub const DEGENERATE_3D_REL_TOL: f64 = 1e-14;

/// Triangles per work unit of the parallel passes (fixed, for deterministic sums).
const CHUNK: usize = 4096;

/// Per-triangle quantities of a UV map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleDistortion {
    /// 3D area A₃(T) (input units²).
    pub area_3d: f64,
    /// Signed UV area (UV units², positive = counter-clockwise).
    pub signed_area_uv: f64,
    /// Metric tensor entries (a, b, c) of the map UV → 3D in the map's own UV units;
    /// `None` where the UV triangle has zero area.
    pub metric: Option<[f64; 3]>,
}

/// Whole-map figures, every field documented with its definition.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Distortion {
    /// Sander L² stretch, area-normalised (1 = isometric up to global scale):
    /// σ·sqrt(Σ A₃ L²(T)² / Σ A₃) over the measured, non-zero-area triangles;
    /// `f64::INFINITY` if every measured triangle is zero-area.
    pub l2: f64,
    /// Sander L∞ stretch (max Γ), area-normalised; `f64::INFINITY` if any measured triangle
    /// is zero-area in UV.
    pub linf: f64,
    /// Triangles with negative signed UV area (beyond the zero-area tolerance).
    pub flipped: usize,
    /// Triangles with (near) zero UV area (see the module documentation).
    pub zero_area: usize,
    /// Triangles measured (all but the degenerate 3D ones).
    pub n_triangles: usize,
    /// Triangles skipped because their 3D area is (near) zero or not finite.
    pub degenerate_3d: usize,
    /// Area-weighted (A₃) mean over triangles of the mean over its 3 corners of
    /// |angle_uv − angle_3d|, in degrees.
    pub angle_distortion_deg: f64,
    /// Area-weighted mean conformal distortion Γ/γ (1 = conformal), over the non-zero-area
    /// triangles.
    pub conformal: f64,
    /// Area-weighted mean of |ln(A_uv / A₃)| after area normalisation (0 = equiareal),
    /// over the non-zero-area triangles.
    pub area_distortion: f64,
}

/// 3D area and whether the triangle is degenerate (see the module documentation).
#[inline]
fn area_3d(p: &[[f64; 3]; 3]) -> (f64, bool) {
    let e1 = sub3(p[1], p[0]);
    let e2 = sub3(p[2], p[0]);
    let e3 = sub3(p[2], p[1]);
    let twice = norm3(cross3(e1, e2));
    let longest2 = dot3(e1, e1).max(dot3(e2, e2)).max(dot3(e3, e3));
    let degenerate = !(twice.is_finite() && twice > DEGENERATE_3D_REL_TOL * longest2);
    (0.5 * twice, degenerate)
}

#[inline]
fn gather(
    positions: &[[f64; 3]],
    uv: &[[f64; 2]],
    tri: [u32; 3],
    uv_tri: [u32; 3],
) -> ([[f64; 3]; 3], [[f64; 2]; 3]) {
    (
        [
            positions[tri[0] as usize],
            positions[tri[1] as usize],
            positions[tri[2] as usize],
        ],
        [
            uv[uv_tri[0] as usize],
            uv[uv_tri[1] as usize],
            uv[uv_tri[2] as usize],
        ],
    )
}

/// Metric tensor (a, b, c) of the affine map from the UV triangle `uv` to the 3D triangle `p`.
/// `None` where the UV triangle is degenerate.
///
/// Here "degenerate" means a signed UV area that is exactly zero or not finite, or a metric
/// with a non-finite entry (overflow); no tolerance is applied ([`per_triangle`] and
/// [`distortion`] add the relative zero-area tolerance of the module documentation).
/// The result does not depend on the orientation of the UV triangle.
pub fn metric_tensor(p: [[f64; 3]; 3], uv: [[f64; 2]; 3]) -> Option<[f64; 3]> {
    let d = twice_signed_area_uv(&uv);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let e1 = sub3(p[1], p[0]);
    let e2 = sub3(p[2], p[0]);
    let [cs1, cs2, ct1, ct2] = gradient_coefficients(&uv, d);
    let ss = add3(scale3(e1, cs1), scale3(e2, cs2));
    let st = add3(scale3(e1, ct1), scale3(e2, ct2));
    let m = [dot3(ss, ss), dot3(ss, st), dot3(st, st)];
    m.iter().all(|x| x.is_finite()).then_some(m)
}

/// The coefficients [cs1, cs2, ct1, ct2] of the partial derivatives of the affine map from
/// the UV triangle `uv` (twice its signed area `d`, non-zero) to a 3D triangle with edges
/// e1 = p1 − p0, e2 = p2 − p0: S_s = cs1 e1 + cs2 e2, S_t = ct1 e1 + ct2 e2.
///
/// With corners (s_i, t_i) ↦ q_i: S_s = (q1(t2−t3) + q2(t3−t1) + q3(t1−t2)) / d, written with
/// edge vectors (the coefficients sum to zero), and likewise S_t.
#[inline]
fn gradient_coefficients(uv: &[[f64; 2]; 3], d: f64) -> [f64; 4] {
    let (s1, t1) = (uv[0][0], uv[0][1]);
    let (s2, t2) = (uv[1][0], uv[1][1]);
    let (s3, t3) = (uv[2][0], uv[2][1]);
    let inv = 1.0 / d;
    [
        (t3 - t1) * inv,
        (t1 - t2) * inv,
        (s1 - s3) * inv,
        (s2 - s1) * inv,
    ]
}

/// Largest squared singular value Γ² of a metric (a, b, c).
#[inline]
fn gamma_max_sq(m: [f64; 3]) -> f64 {
    let [a, b, c] = m;
    0.5 * (a + c + ((a - c) * (a - c) + 4.0 * b * b).sqrt())
}

/// The normalisation σ² = Σ|A_uv| / Σ A₃ over the measured triangles (1 without any).
#[inline]
fn sigma2(uv_measured: f64, area3_measured: f64) -> f64 {
    if area3_measured > 0.0 {
        uv_measured / area3_measured
    } else {
        1.0
    }
}

/// Mesh L² and L∞ from the sums over the regular triangles (raw UV units): `weight` = Σ A₃,
/// `l2_sum` = Σ A₃ (a + c)/2, `gamma2_max` = max Γ²; the ideal 1 without any measured
/// triangle, infinite where the module documentation says.
#[inline]
fn stretch_figures(
    measured: usize,
    weight: f64,
    l2_sum: f64,
    zero_area: usize,
    gamma2_max: f64,
    sigma2: f64,
) -> (f64, f64) {
    let l2 = if measured == 0 {
        1.0
    } else if weight > 0.0 {
        (sigma2 * l2_sum / weight).sqrt()
    } else {
        f64::INFINITY
    };
    let linf = if measured == 0 {
        1.0
    } else if zero_area > 0 {
        f64::INFINITY
    } else {
        (sigma2 * gamma2_max).sqrt()
    };
    (l2, linf)
}

fn check_lengths(triangles: &[[u32; 3]], uv_triangles: &[[u32; 3]]) {
    assert_eq!(
        triangles.len(),
        uv_triangles.len(),
        "metrics: triangles and uv_triangles must have the same length"
    );
}

/// Σ|A_uv| over all triangles with a finite UV area, summed deterministically.
fn total_uv_area(uv: &[[f64; 2]], uv_triangles: &[[u32; 3]]) -> f64 {
    let parts: Vec<f64> = uv_triangles
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut s = 0.0;
            for t in chunk {
                let q = [uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]];
                let a = 0.5 * twice_signed_area_uv(&q).abs();
                if a.is_finite() {
                    s += a;
                }
            }
            s
        })
        .collect();
    parts.iter().sum()
}

/// Per-triangle figures. `uv_triangles[t]` indexes `uv` for the corners of `triangles[t]`
/// (equal to `triangles` for a map without seams).
///
/// `metric` is `None` for zero-area UV triangles in the sense of the module documentation
/// (relative tolerance 1e-14 of the total UV area). Panics if the two triangle lists differ
/// in length or an index is out of range.
pub fn per_triangle(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
) -> Vec<TriangleDistortion> {
    check_lengths(triangles, uv_triangles);
    let tol = ZERO_AREA_REL_TOL * total_uv_area(uv, uv_triangles);
    per_triangle_map(positions, triangles, uv, uv_triangles, |p, q| {
        let (area_3d, _) = area_3d(&p);
        let signed_area_uv = 0.5 * twice_signed_area_uv(&q);
        let metric = if signed_area_uv.is_finite() && signed_area_uv.abs() > tol {
            metric_tensor(p, q)
        } else {
            None
        };
        TriangleDistortion {
            area_3d,
            signed_area_uv,
            metric,
        }
    })
}

/// `f` of the 3D and UV corners of every triangle, in parallel, in triangle order.
fn per_triangle_map<T: Send>(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
    f: impl Fn([[f64; 3]; 3], [[f64; 2]; 3]) -> T + Sync,
) -> Vec<T> {
    triangles
        .par_iter()
        .zip(uv_triangles.par_iter())
        .map(|(&tri, &uv_tri)| {
            let (p, q) = gather(positions, uv, tri, uv_tri);
            f(p, q)
        })
        .collect()
}

/// Sums of the first pass.
#[derive(Clone, Copy, Default)]
struct AreaSums {
    /// Σ|A_uv| over all triangles with a finite UV area (for the zero-area tolerance).
    uv_all: f64,
    /// Σ A₃ over the measured triangles.
    area3_measured: f64,
    /// Σ|A_uv| over the measured triangles with a finite UV area.
    uv_measured: f64,
}

/// The sums of [`AreaSums`] over all triangles, in parallel over fixed chunks added in chunk
/// order (deterministic).
fn area_sums(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
) -> AreaSums {
    let parts = per_chunk(
        positions,
        triangles,
        uv,
        uv_triangles,
        |s: &mut AreaSums, p, q| {
            let auv = 0.5 * twice_signed_area_uv(&q).abs();
            let finite_uv = auv.is_finite();
            if finite_uv {
                s.uv_all += auv;
            }
            let (a3, degenerate) = area_3d(&p);
            if !degenerate {
                s.area3_measured += a3;
                if finite_uv {
                    s.uv_measured += auv;
                }
            }
        },
    );
    parts.iter().fold(AreaSums::default(), |acc, s| AreaSums {
        uv_all: acc.uv_all + s.uv_all,
        area3_measured: acc.area3_measured + s.area3_measured,
        uv_measured: acc.uv_measured + s.uv_measured,
    })
}

/// One accumulator per chunk of [`CHUNK`] triangles, filled in parallel by `f` with the 3D and
/// UV corners of each triangle of the chunk in order; the accumulators in chunk order, so that
/// folding them in order is deterministic.
fn per_chunk<A: Default + Send>(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
    f: impl Fn(&mut A, [[f64; 3]; 3], [[f64; 2]; 3]) + Sync,
) -> Vec<A> {
    triangles
        .par_chunks(CHUNK)
        .zip(uv_triangles.par_chunks(CHUNK))
        .map(|(tc, uc)| {
            let mut acc = A::default();
            for (&tri, &uv_tri) in tc.iter().zip(uc) {
                let (p, q) = gather(positions, uv, tri, uv_tri);
                f(&mut acc, p, q);
            }
            acc
        })
        .collect()
}

/// The area-normalised stretch of one triangle, from [`stretch_per_triangle`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TriangleStretch {
    /// Degenerate in 3D (see the module documentation): not measured.
    Degenerate3d,
    /// Zero UV area (see the module documentation): infinite stretch.
    ZeroArea,
    /// A measured triangle with a non-zero UV area.
    Measured {
        /// σ·L²(T), the triangle's Sander L² stretch under the area normalisation of the
        /// whole map (1 = isometric up to the global scale).
        l2: f64,
        /// Whether its signed UV area is negative.
        flipped: bool,
    },
}

/// Per triangle, its area-normalised L² stretch σ·L²(T), with σ, the degenerate-3D and the
/// zero-area tests of [`distortion`] (module documentation). Arguments as for
/// [`per_triangle`]; panics if the two triangle lists differ in length or an index is out of
/// range.
pub fn stretch_per_triangle(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
) -> Vec<TriangleStretch> {
    check_lengths(triangles, uv_triangles);
    let sums = area_sums(positions, triangles, uv, uv_triangles);
    let tol = ZERO_AREA_REL_TOL * sums.uv_all;
    let sigma = sigma2(sums.uv_measured, sums.area3_measured).sqrt();
    per_triangle_map(positions, triangles, uv, uv_triangles, |p, q| {
        if area_3d(&p).1 {
            return TriangleStretch::Degenerate3d;
        }
        let twice_auv = twice_signed_area_uv(&q);
        let auv = 0.5 * twice_auv.abs();
        match (auv.is_finite() && auv > tol).then(|| metric_tensor(p, q)) {
            Some(Some(m)) => TriangleStretch::Measured {
                l2: sigma * (0.5 * (m[0] + m[2])).sqrt(),
                flipped: twice_auv < 0.0,
            },
            _ => TriangleStretch::ZeroArea,
        }
    })
}

/// Accumulators of the second pass (raw, un-normalised UV units where it matters).
#[derive(Clone, Copy, Default)]
struct Acc {
    measured: usize,
    degenerate: usize,
    flipped: usize,
    zero_area: usize,
    /// Σ A₃ over the regular (measured, non-zero-area) triangles.
    w_regular: f64,
    /// Σ A₃ (a + c)/2 over the regular triangles (raw metric).
    l2_sum: f64,
    /// max Γ² over the regular triangles (raw metric).
    gamma2_max: f64,
    /// Σ A₃ Γ/γ over the regular triangles.
    conformal_sum: f64,
    /// Σ A₃ |ln(|A_uv| / (σ² A₃))| over the regular triangles.
    area_sum: f64,
    /// Σ A₃ over the triangles entering the angle mean.
    w_angle: f64,
    /// Σ A₃ · (mean corner angle error in radians).
    angle_sum: f64,
}

impl Acc {
    fn merge(mut self, o: &Acc) -> Acc {
        self.measured += o.measured;
        self.degenerate += o.degenerate;
        self.flipped += o.flipped;
        self.zero_area += o.zero_area;
        self.w_regular += o.w_regular;
        self.l2_sum += o.l2_sum;
        self.gamma2_max = self.gamma2_max.max(o.gamma2_max);
        self.conformal_sum += o.conformal_sum;
        self.area_sum += o.area_sum;
        self.w_angle += o.w_angle;
        self.angle_sum += o.angle_sum;
        self
    }
}

/// Mean over the three corners of |angle_uv − angle_3d| (radians); NaN for non-finite UVs.
///
/// A corner's angle is atan2(|cross|, dot) of its two edges, |cross| being twice the
/// triangle's area. The difference of two such angles is the angle of the rotated vector:
/// Δ = atan2(c_u d_g − d_u c_g, d_u d_g + c_u c_g), exact since both angles lie in [0, π];
/// the angles of a triangle sum to π, so the third difference is −(Δ₀ + Δ₁).
#[inline]
fn mean_angle_error(p: &[[f64; 3]; 3], twice_a3: f64, q: &[[f64; 2]; 3], twice_auv: f64) -> f64 {
    let e01 = sub3(p[1], p[0]);
    let e02 = sub3(p[2], p[0]);
    let e12 = sub3(p[2], p[1]);
    // Corner 0: e01·e02; corner 1: (p0 − p1)·(p2 − p1) = −e01·e12.
    let (g0, g1) = (dot3(e01, e02), -dot3(e01, e12));
    let f01 = sub2(q[1], q[0]);
    let (u0, u1) = (dot2(f01, sub2(q[2], q[0])), -dot2(f01, sub2(q[2], q[1])));
    let (cg, cu) = (twice_a3, twice_auv.abs());
    let d0 = (cu * g0 - u0 * cg).atan2(u0 * g0 + cu * cg);
    let d1 = (cu * g1 - u1 * cg).atan2(u1 * g1 + cu * cg);
    (d0.abs() + d1.abs() + (d0 + d1).abs()) / 3.0
}

/// [`mean_angle_error`] for zero-area UV triangles, with explicit angles (the rotated-vector
/// form would see coincident UV corners as exact).
#[cold]
fn mean_angle_error_zero_area(p: &[[f64; 3]; 3], twice_a3: f64, q: &[[f64; 2]; 3]) -> f64 {
    let angles = |c: f64, d0: f64, d1: f64| {
        // `+ 0.0` turns −0 into +0: atan2(0, −0) would be 180°.
        let (a0, a1) = (c.atan2(d0 + 0.0), c.atan2(d1 + 0.0));
        [a0, a1, std::f64::consts::PI - a0 - a1]
    };
    let e01 = sub3(p[1], p[0]);
    let g = angles(
        twice_a3,
        dot3(e01, sub3(p[2], p[0])),
        -dot3(e01, sub3(p[2], p[1])),
    );
    let f01 = sub2(q[1], q[0]);
    let cu = twice_signed_area_uv(q).abs();
    let u = angles(
        cu,
        dot2(f01, sub2(q[2], q[0])),
        -dot2(f01, sub2(q[2], q[1])),
    );
    ((u[0] - g[0]).abs() + (u[1] - g[1]).abs() + (u[2] - g[2]).abs()) / 3.0
}

/// Whole-map distortion figures (see [`Distortion`] and the module documentation for the
/// treatment of degenerate, zero-area and flipped triangles).
///
/// Panics if the two triangle lists differ in length or an index is out of range.
pub fn distortion(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    uv: &[[f64; 2]],
    uv_triangles: &[[u32; 3]],
) -> Distortion {
    check_lengths(triangles, uv_triangles);

    // Pass 1: areas, for the zero-area tolerance and the normalisation σ².
    let sums = area_sums(positions, triangles, uv, uv_triangles);
    let tol = ZERO_AREA_REL_TOL * sums.uv_all;
    let sigma2 = sigma2(sums.uv_measured, sums.area3_measured);
    let ln_sigma2 = sigma2.ln();

    // Pass 2: everything else.
    let parts = per_chunk(
        positions,
        triangles,
        uv,
        uv_triangles,
        |acc: &mut Acc, p, q| {
            let (a3, degenerate) = area_3d(&p);
            if degenerate {
                acc.degenerate += 1;
                return;
            }
            acc.measured += 1;
            let twice_auv = twice_signed_area_uv(&q);
            let auv = 0.5 * twice_auv.abs();
            let metric = if auv.is_finite() && auv > tol {
                metric_tensor(p, q)
            } else {
                None
            };
            let e = if metric.is_some() {
                mean_angle_error(&p, 2.0 * a3, &q, twice_auv)
            } else {
                mean_angle_error_zero_area(&p, 2.0 * a3, &q)
            };
            if e.is_finite() {
                acc.w_angle += a3;
                acc.angle_sum += a3 * e;
            }
            match metric {
                None => acc.zero_area += 1,
                Some(m) => {
                    if twice_auv < 0.0 {
                        acc.flipped += 1;
                    }
                    let g2 = gamma_max_sq(m);
                    acc.w_regular += a3;
                    acc.l2_sum += a3 * 0.5 * (m[0] + m[2]);
                    acc.gamma2_max = acc.gamma2_max.max(g2);
                    // Γγ = sqrt(ac − b²) = A₃/|A_uv|, so Γ/γ = Γ²|A_uv|/A₃ (stable).
                    acc.conformal_sum += a3 * (g2 * auv / a3).max(1.0);
                    acc.area_sum += a3 * ((auv / a3).ln() - ln_sigma2).abs();
                }
            }
        },
    );
    let acc = parts.iter().fold(Acc::default(), |a, b| a.merge(b));

    let (l2, linf) = stretch_figures(
        acc.measured,
        acc.w_regular,
        acc.l2_sum,
        acc.zero_area,
        acc.gamma2_max,
        sigma2,
    );
    let (conformal, area_distortion) = if acc.measured == 0 {
        (1.0, 0.0)
    } else if acc.w_regular > 0.0 {
        (
            acc.conformal_sum / acc.w_regular,
            acc.area_sum / acc.w_regular,
        )
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    let angle_distortion_deg = if acc.w_angle > 0.0 {
        (acc.angle_sum / acc.w_angle).to_degrees()
    } else {
        0.0
    };
    Distortion {
        l2,
        linf,
        flipped: acc.flipped,
        zero_area: acc.zero_area,
        n_triangles: acc.measured,
        degenerate_3d: acc.degenerate,
        angle_distortion_deg,
        conformal,
        area_distortion,
    }
}
