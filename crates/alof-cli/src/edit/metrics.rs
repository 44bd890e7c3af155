//! The editor's live metrics: L², L∞, flipped and zero-area triangles of a map, with the
//! definitions of `alof::metrics::distortion` (Sander et al. 2001, area-normalised; see that
//! module) but prepared once per mesh, so that one drag costs one pass of ~40 flops per
//! triangle instead of the full report (angles, conformal and area distortion, which need
//! `atan2` per corner and cost about ten times more).
//!
//! Per triangle the 3D side is kept as the Gram matrix of its edges e1 = p1 − p0,
//! e2 = p2 − p0 and its area; the metric tensor of the map UV → 3D is then
//! a = |S_s|², b = S_s·S_t, c = |S_t|² with S_s = cs1 e1 + cs2 e2, S_t = ct1 e1 + ct2 e2.

use rayon::prelude::*;

use alof::metrics::{DEGENERATE_3D_REL_TOL, ZERO_AREA_REL_TOL};

/// Triangles per work unit (fixed, so that sums do not depend on the thread count).
const CHUNK: usize = 8192;

/// The 3D data of one measured (non-degenerate) triangle.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v: [u32; 3],
    area: f64,
    /// |e1|², e1·e2, |e2|².
    gram: [f64; 3],
}

/// L², L∞ and fold counts of a map, as `alof::metrics::distortion` defines them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveFigures {
    /// Area-normalised L² stretch (1 = isometric up to scale; ∞ if every triangle has zero
    /// UV area).
    pub l2: f64,
    /// Area-normalised L∞ stretch (∞ as soon as one triangle has zero UV area).
    pub linf: f64,
    /// Triangles with negative signed UV area.
    pub flipped: usize,
    /// Triangles with (near) zero UV area.
    pub zero_area: usize,
    /// Triangles measured (all but the degenerate 3D ones).
    pub triangles: usize,
}

/// A mesh prepared for [`LiveMetrics::evaluate`].
#[derive(Clone, Debug)]
pub struct LiveMetrics {
    tris: Vec<Tri>,
    /// Triangles skipped as degenerate in 3D (they still count for the zero-area tolerance).
    degenerate: Vec<[u32; 3]>,
    area_3d: f64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn twice_area_uv(uv: &[[f64; 2]], v: [u32; 3]) -> f64 {
    let (p, q, r) = (uv[v[0] as usize], uv[v[1] as usize], uv[v[2] as usize]);
    (q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1])
}

#[derive(Clone, Copy, Default)]
struct Sums {
    uv_all: f64,
    uv_measured: f64,
}

#[derive(Clone, Copy, Default)]
struct Acc {
    l2: f64,
    weight: f64,
    gamma2_max: f64,
    flipped: usize,
    zero_area: usize,
}

impl LiveMetrics {
    /// Prepares the triangles `triangles` (indices into `positions`, and into the UVs later).
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> LiveMetrics {
        let mut tris = Vec::with_capacity(triangles.len());
        let mut degenerate = Vec::new();
        let mut area_3d = 0.0;
        for &v in triangles {
            let p = v.map(|i| positions[i as usize]);
            let (e1, e2, e3) = (sub(p[1], p[0]), sub(p[2], p[0]), sub(p[2], p[1]));
            let (g11, g12, g22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
            // Same test as the library: 2·A₃ ≤ tol · longest edge², via the cross product.
            let c = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let twice = dot(c, c).sqrt();
            let longest2 = g11.max(g22).max(dot(e3, e3));
            if twice.is_finite() && twice > DEGENERATE_3D_REL_TOL * longest2 {
                area_3d += 0.5 * twice;
                tris.push(Tri {
                    v,
                    area: 0.5 * twice,
                    gram: [g11, g12, g22],
                });
            } else {
                degenerate.push(v);
            }
        }
        LiveMetrics {
            tris,
            degenerate,
            area_3d,
        }
    }

    /// The figures of the map `uv` (one UV per vertex).
    pub fn evaluate(&self, uv: &[[f64; 2]]) -> LiveFigures {
        // Pass 1: UV areas (all triangles with a finite UV area for the tolerance, the
        // measured ones for the normalisation).
        let parts: Vec<Sums> = self
            .tris
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut s = Sums::default();
                for t in chunk {
                    let a = 0.5 * twice_area_uv(uv, t.v).abs();
                    if a.is_finite() {
                        s.uv_all += a;
                        s.uv_measured += a;
                    }
                }
                s
            })
            .collect();
        let mut sums = parts.iter().fold(Sums::default(), |a, b| Sums {
            uv_all: a.uv_all + b.uv_all,
            uv_measured: a.uv_measured + b.uv_measured,
        });
        for &v in &self.degenerate {
            let a = 0.5 * twice_area_uv(uv, v).abs();
            if a.is_finite() {
                sums.uv_all += a;
            }
        }
        let tol = ZERO_AREA_REL_TOL * sums.uv_all;
        let sigma2 = if self.area_3d > 0.0 {
            sums.uv_measured / self.area_3d
        } else {
            1.0
        };
        // Pass 2: the metric tensor of every measured triangle.
        let parts: Vec<Acc> = self
            .tris
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut acc = Acc::default();
                for t in chunk {
                    let d = twice_area_uv(uv, t.v);
                    let auv = 0.5 * d.abs();
                    let metric = (auv.is_finite() && auv > tol)
                        .then(|| {
                            let [p, q, r] = t.v.map(|i| uv[i as usize]);
                            let inv = 1.0 / d;
                            let (cs1, cs2) = ((r[1] - p[1]) * inv, (p[1] - q[1]) * inv);
                            let (ct1, ct2) = ((p[0] - r[0]) * inv, (q[0] - p[0]) * inv);
                            let [g11, g12, g22] = t.gram;
                            let a = cs1 * cs1 * g11 + 2.0 * cs1 * cs2 * g12 + cs2 * cs2 * g22;
                            let b =
                                cs1 * ct1 * g11 + (cs1 * ct2 + cs2 * ct1) * g12 + cs2 * ct2 * g22;
                            let c = ct1 * ct1 * g11 + 2.0 * ct1 * ct2 * g12 + ct2 * ct2 * g22;
                            [a, b, c]
                        })
                        .filter(|m| m.iter().all(|x| x.is_finite()));
                    match metric {
                        None => acc.zero_area += 1,
                        Some([a, b, c]) => {
                            if d < 0.0 {
                                acc.flipped += 1;
                            }
                            let g2 = 0.5 * (a + c + ((a - c) * (a - c) + 4.0 * b * b).sqrt());
                            acc.weight += t.area;
                            acc.l2 += t.area * 0.5 * (a + c);
                            acc.gamma2_max = acc.gamma2_max.max(g2);
                        }
                    }
                }
                acc
            })
            .collect();
        let acc = parts.iter().fold(Acc::default(), |a, b| Acc {
            l2: a.l2 + b.l2,
            weight: a.weight + b.weight,
            gamma2_max: a.gamma2_max.max(b.gamma2_max),
            flipped: a.flipped + b.flipped,
            zero_area: a.zero_area + b.zero_area,
        });
        let measured = self.tris.len();
        let l2 = if measured == 0 {
            1.0
        } else if acc.weight > 0.0 {
            (sigma2 * acc.l2 / acc.weight).sqrt()
        } else {
            f64::INFINITY
        };
        let linf = if measured == 0 {
            1.0
        } else if acc.zero_area > 0 {
            f64::INFINITY
        } else {
            (sigma2 * acc.gamma2_max).sqrt()
        };
        LiveFigures {
            l2,
            linf,
            flipped: acc.flipped,
            zero_area: acc.zero_area,
            triangles: measured,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alof::metrics::distortion;
    use alof::shapes::{SplitMix64, bumpy_disk_with_holes};

    fn close(a: f64, b: f64) -> bool {
        (a == b) || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    /// The live figures equal the library's on a smooth map, a map with folds and zero-area
    /// triangles, and a mesh with degenerate 3D triangles.
    #[test]
    fn live_figures_equal_the_library_distortion() {
        let mesh = bumpy_disk_with_holes(3000, 2, 5);
        let mut positions = mesh.positions.clone();
        let mut triangles = mesh.triangles.clone();
        // A degenerate 3D triangle (a sliver made of three collinear new points).
        let n = positions.len() as u32;
        positions.extend([[0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [2.0, 0.0, 5.0]]);
        triangles.push([n, n + 1, n + 2]);
        let base: Vec<[f64; 2]> = positions.iter().map(|p| [p[0] * 1.3, p[1] * 0.7]).collect();
        let mut folded = base.clone();
        let mut rng = SplitMix64::new(9);
        for p in folded.iter_mut().take(2000) {
            p[0] += rng.range(-0.05, 0.05);
            p[1] += rng.range(-0.05, 0.05);
        }
        // Two zero-area triangles: collapse a triangle's corners onto one point.
        let mut zero = base.clone();
        let t = triangles[10];
        zero[t[1] as usize] = zero[t[0] as usize];
        let live = LiveMetrics::new(&positions, &triangles);
        for (what, uv) in [("plain", &base), ("folded", &folded), ("zero", &zero)] {
            let want = distortion(&positions, &triangles, uv, &triangles);
            let got = live.evaluate(uv);
            assert!(
                close(got.l2, want.l2),
                "{what}: l2 {} vs {}",
                got.l2,
                want.l2
            );
            assert!(
                close(got.linf, want.linf),
                "{what}: linf {} vs {}",
                got.linf,
                want.linf
            );
            assert_eq!(got.flipped, want.flipped, "{what}");
            assert_eq!(got.zero_area, want.zero_area, "{what}");
            assert_eq!(got.triangles, want.n_triangles, "{what}");
        }
        assert!(distortion(&positions, &triangles, &folded, &triangles).flipped > 10);
        assert!(live.evaluate(&zero).zero_area > 0 && live.evaluate(&zero).linf.is_infinite());
    }
}
