//! Triangle scan conversion on a sample grid, with exact integer edge functions.
//!
//! Vertices are snapped to 1/256 of a sample; edge functions are then exact in `i64`, and the
//! top-left rule (an edge `a → b` of a counter-clockwise triangle owns the samples exactly on
//! it when `b.y < a.y`, or `b.y == a.y` and `b.x > a.x`) gives every sample centre on a shared
//! edge to exactly one of the two triangles: no cracks, no double coverage.

/// Subsample precision of the snapped vertices (per sample).
const SUB: f64 = 256.0;

/// Largest coordinate (in samples) accepted; farther triangles are skipped. With it the edge
/// functions stay below 2·(2·LIMIT·SUB)² ≈ 2.1e18 < i64::MAX.
const LIMIT: f64 = 2.0e6;

#[inline]
fn edge(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

#[inline]
fn owns_ties(a: [i64; 2], b: [i64; 2]) -> bool {
    b[1] < a[1] || (b[1] == a[1] && b[0] > a[0])
}

/// Calls `f(x, y, b)` for every sample (x, y) of the `width × height` grid whose centre
/// (x + ½, y + ½) lies in the triangle `v` (sample units), with the screen-space barycentric
/// weights `b` of the centre (b₀ + b₁ + b₂ = 1, `b[k]` the weight of `v[k]`), whatever the
/// triangle's orientation. Degenerate, non-finite and very far triangles draw nothing.
pub(crate) fn fill_triangle(
    v: [[f64; 2]; 3],
    width: usize,
    height: usize,
    mut f: impl FnMut(usize, usize, [f64; 3]),
) {
    if v.iter()
        .flatten()
        .any(|c| !c.is_finite() || c.abs() > LIMIT)
    {
        return;
    }
    let s = v.map(|p| [(p[0] * SUB).round() as i64, (p[1] * SUB).round() as i64]);
    let area = edge(s[0], s[1], s[2]);
    if area == 0 {
        return;
    }
    // Counter-clockwise in this (x right, y down) frame means area > 0; swap otherwise.
    let (order, s) = if area > 0 {
        ([0, 1, 2], s)
    } else {
        ([0, 2, 1], [s[0], s[2], s[1]])
    };
    let area = area.abs() as f64;
    let lo = |k: usize| s.iter().map(|p| p[k]).min().unwrap_or(0);
    let hi = |k: usize| s.iter().map(|p| p[k]).max().unwrap_or(0);
    // Samples whose centre x·SUB + SUB/2 lies in [min, max].
    let first = |m: i64| ((m - SUB as i64 / 2) as f64 / SUB).ceil().max(0.0) as usize;
    let last = |m: i64, n: usize| {
        let l = ((m - SUB as i64 / 2) as f64 / SUB).floor();
        if l < 0.0 {
            None
        } else {
            Some((l as usize).min(n.saturating_sub(1)))
        }
    };
    let (Some(x1), Some(y1)) = (last(hi(0), width), last(hi(1), height)) else {
        return;
    };
    let (x0, y0) = (first(lo(0)), first(lo(1)));
    if width == 0 || height == 0 || x0 > x1 || y0 > y1 {
        return;
    }
    let ties = [
        owns_ties(s[1], s[2]),
        owns_ties(s[2], s[0]),
        owns_ties(s[0], s[1]),
    ];
    let half = SUB as i64 / 2;
    let step = SUB as i64;
    for y in y0..=y1 {
        let py = y as i64 * step + half;
        for x in x0..=x1 {
            let p = [x as i64 * step + half, py];
            let w = [
                edge(s[1], s[2], p),
                edge(s[2], s[0], p),
                edge(s[0], s[1], p),
            ];
            let inside = (0..3).all(|k| w[k] > 0 || (w[k] == 0 && ties[k]));
            if inside {
                let mut b = [0.0; 3];
                for k in 0..3 {
                    b[order[k]] = w[k] as f64 / area;
                }
                f(x, y, b);
            }
        }
    }
}

/// The quad (two triangles) covering the segment a–b drawn `width` wide with square caps
/// (extended by `width / 2` beyond both ends), in sample units; `None` for a zero-length or
/// non-finite segment.
pub(crate) fn segment_quad(a: [f64; 2], b: [f64; 2], width: f64) -> Option<[[[f64; 2]; 3]; 2]> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = d[0].hypot(d[1]);
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let h = 0.5 * width;
    let t = [d[0] / len * h, d[1] / len * h];
    let n = [-t[1], t[0]];
    let p0 = [a[0] - t[0] + n[0], a[1] - t[1] + n[1]];
    let p1 = [a[0] - t[0] - n[0], a[1] - t[1] - n[1]];
    let p2 = [b[0] + t[0] - n[0], b[1] + t[1] - n[1]];
    let p3 = [b[0] + t[0] + n[0], b[1] + t[1] + n[1]];
    Some([[p0, p1, p2], [p0, p2, p3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage(tris: &[[[f64; 2]; 3]], w: usize, h: usize) -> Vec<u32> {
        let mut count = vec![0u32; w * h];
        for &t in tris {
            fill_triangle(t, w, h, |x, y, b| {
                assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-9);
                assert!(b.iter().all(|&v| v >= -1e-12));
                count[y * w + x] += 1;
            });
        }
        count
    }

    #[test]
    fn a_fan_covers_every_sample_exactly_once() {
        // 12 triangles around an off-grid centre, covering the square [0, 16]² exactly:
        // every sample centre must be covered once, shared edges and the centre included.
        let c = [7.5, 8.5];
        let ring = [
            [0.0, 0.0],
            [8.0, 0.0],
            [16.0, 0.0],
            [16.0, 8.5],
            [16.0, 16.0],
            [8.0, 16.0],
            [0.0, 16.0],
            [0.0, 8.5],
        ];
        let mut tris = Vec::new();
        for k in 0..ring.len() {
            let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
            // Alternate the orientation: the rule must not depend on it.
            if k % 2 == 0 {
                tris.push([c, a, b]);
            } else {
                tris.push([c, b, a]);
            }
        }
        let count = coverage(&tris, 16, 16);
        assert!(count.iter().all(|&n| n == 1), "{count:?}");
    }

    #[test]
    fn barycentrics_reproduce_the_sample_centre() {
        let v = [[1.2, 0.7], [9.9, 2.1], [3.3, 8.8]];
        let mut n = 0;
        fill_triangle(v, 12, 12, |x, y, b| {
            let px = b[0] * v[0][0] + b[1] * v[1][0] + b[2] * v[2][0];
            let py = b[0] * v[0][1] + b[1] * v[1][1] + b[2] * v[2][1];
            assert!((px - (x as f64 + 0.5)).abs() < 0.01 && (py - (y as f64 + 0.5)).abs() < 0.01);
            n += 1;
        });
        // Area 35.4 samples², so about 35 centres.
        assert!((30..=41).contains(&n), "{n}");
    }

    #[test]
    fn degenerate_and_non_finite_triangles_draw_nothing() {
        let mut n = 0;
        fill_triangle([[0.0, 0.0], [4.0, 4.0], [8.0, 8.0]], 10, 10, |_, _, _| {
            n += 1
        });
        fill_triangle(
            [[0.0, 0.0], [f64::NAN, 4.0], [8.0, 0.0]],
            10,
            10,
            |_, _, _| n += 1,
        );
        fill_triangle(
            [[-50.0, -50.0], [-40.0, -50.0], [-40.0, -40.0]],
            10,
            10,
            |_, _, _| n += 1,
        );
        fill_triangle(
            [[0.0, 0.0], [1e300, 0.0], [0.0, 1e300]],
            10,
            10,
            |_, _, _| n += 1,
        );
        assert_eq!(n, 0);
    }

    #[test]
    fn clipping_to_the_grid() {
        let count = coverage(&[[[-5.0, -5.0], [30.0, -5.0], [-5.0, 30.0]]], 8, 8);
        assert!(count.iter().all(|&n| n == 1));
    }

    #[test]
    fn segment_quad_is_as_wide_as_asked() {
        let q = segment_quad([2.0, 5.0], [12.0, 5.0], 2.0).unwrap();
        let count = coverage(&q, 16, 10);
        // Samples x 1..=12 (centres 1.5..12.5 within [1, 13]), y 4, 5 (centres within [4, 6]).
        let covered: usize = count.iter().map(|&n| n as usize).sum();
        assert_eq!(covered, 12 * 2);
        assert!(segment_quad([1.0, 1.0], [1.0, 1.0], 2.0).is_none());
    }
}
