//! Laying out several charts side by side without overlap, and fitting UVs into [0, 1]².

mod pack;
mod raster;
pub use pack::pack;
pub(crate) use pack::{convex_hull, min_area_rotation, min_square_rotation};
pub use raster::{
    PaddingCheck, TexelError, TexelOptions, TexelPacking, check_texel_padding, pack_texels,
};

/// Bounding box (min, max) of the points of `chart` whose coordinates are finite (NaN and
/// infinite points are ignored); `None` if there is no such point.
fn bbox(chart: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2])> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in chart
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
    {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// Places the charts (each a list of UV points, in surface units) on shelves, left to right,
/// rows bottom to top, with `gap` between bounding boxes (in the charts' units), translating
/// each chart only (no rotation, no scaling).
///
/// Charts are taken by decreasing bounding-box height (a stable sort: equal heights keep their
/// input order, so the result is deterministic); a new shelf starts when the next chart would
/// pass the target width `W = max(widest chart, 1.1·sqrt(Σ (w + gap)(h + gap)))`, which makes
/// the whole layout roughly square. Each shelf is as tall as its first (tallest) chart; the
/// layout's lower-left corner is the origin. Bounding boxes of different charts are then at
/// least `gap` apart along x or along y (up to the rounding of one translation).
///
/// Bounding boxes consider the finite points only; a chart without any (empty, or all NaN) is
/// left untouched and takes no room. A negative or non-finite `gap` counts as 0.
pub fn shelf_pack(charts: &mut [Vec<[f64; 2]>], gap: f64) {
    let gap = if gap.is_finite() && gap > 0.0 {
        gap
    } else {
        0.0
    };
    let boxes: Vec<Option<([f64; 2], [f64; 2])>> = charts.iter().map(|c| bbox(c)).collect();
    let size = |i: usize| {
        let (lo, hi) = boxes[i].expect("only charts with a box are placed");
        [hi[0] - lo[0], hi[1] - lo[1]]
    };
    let mut order: Vec<usize> = (0..charts.len()).filter(|&i| boxes[i].is_some()).collect();
    order.sort_by(|&a, &b| size(b)[1].total_cmp(&size(a)[1]));
    let widest = order.iter().map(|&i| size(i)[0]).fold(0.0, f64::max);
    let area: f64 = order
        .iter()
        .map(|&i| (size(i)[0] + gap) * (size(i)[1] + gap))
        .sum();
    let width = widest.max(1.1 * area.sqrt());

    let (mut x, mut y, mut shelf_h) = (0.0f64, 0.0f64, 0.0f64);
    let mut shelf_empty = true;
    for i in order {
        let [w, h] = size(i);
        if !shelf_empty && x + w > width {
            y += shelf_h + gap;
            x = 0.0;
            shelf_h = 0.0;
        }
        let lo = boxes[i].expect("placed charts have a box").0;
        let (dx, dy) = (x - lo[0], y - lo[1]);
        for p in charts[i].iter_mut() {
            p[0] += dx;
            p[1] += dy;
        }
        x += w + gap;
        shelf_h = shelf_h.max(h);
        shelf_empty = false;
    }
}

/// Uniformly scales and translates `uv` so that its bounding box fits [0, 1]², keeping the
/// aspect ratio, with the box's lower-left corner at the origin. Returns (scale, offset).
///
/// With `lo` the box's lower-left corner and `e` its larger side, `scale = 1/e` and
/// `offset = −lo/e`: new = old·scale + offset up to rounding. The points are computed as
/// `(old − lo)/e`, which lands them exactly in [0, 1] (the longer side spans exactly [0, 1]).
///
/// Degenerate input, never NaN: with no finite point (empty slice, or all NaN/infinite) nothing
/// changes and `(1.0, [0.0, 0.0])` is returned; when the box has zero size (all points equal)
/// the points are only translated to the origin, returning `(1.0, −lo)`. Non-finite points are
/// ignored by the box and carried through the same formula.
pub fn fit_unit_square(uv: &mut [[f64; 2]]) -> (f64, [f64; 2]) {
    let Some((lo, hi)) = bbox(uv) else {
        return (1.0, [0.0, 0.0]);
    };
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if !(extent > 0.0 && extent.is_finite()) {
        for p in uv.iter_mut() {
            p[0] -= lo[0];
            p[1] -= lo[1];
        }
        return (1.0, [-lo[0], -lo[1]]);
    }
    for p in uv.iter_mut() {
        p[0] = (p[0] - lo[0]) / extent;
        p[1] = (p[1] - lo[1]) / extent;
    }
    (1.0 / extent, [-lo[0] / extent, -lo[1] / extent])
}

/// The charts' layout in one call, as [`crate::parameterize`] and the constrained maps both do
/// it: with two or more charts [`pack`] with `gap` (charts turned to their minimum-area
/// rectangles, skyline-packed), a single chart only moved to the origin ([`shelf_pack`]: it
/// keeps the orientation of the aspect correction, its principal axis along u); then, with
/// `unit_square`, the similarity of [`fit_unit_square`] over all the charts' points applied to
/// each, x ↦ s·x + o.
pub fn pack_and_fit(charts: &mut [Vec<[f64; 2]>], gap: f64, unit_square: bool) {
    if charts.iter().filter(|c| bbox(c).is_some()).count() >= 2 {
        pack(charts, gap);
    } else {
        shelf_pack(charts, gap);
    }
    if !unit_square {
        return;
    }
    let mut all: Vec<[f64; 2]> = charts.iter().flatten().copied().collect();
    let (scale, offset) = fit_unit_square(&mut all);
    for p in charts.iter_mut().flatten() {
        *p = [p[0] * scale + offset[0], p[1] * scale + offset[1]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::SplitMix64;

    fn random_charts(n: usize, seed: u64) -> Vec<Vec<[f64; 2]>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let (w, h) = (rng.range(0.01, 5.0), rng.range(0.01, 5.0));
                let (ox, oy) = (rng.range(-100.0, 100.0), rng.range(-100.0, 100.0));
                let k = 1 + (rng.next_u64() % 20) as usize;
                let mut c: Vec<[f64; 2]> = (0..k)
                    .map(|_| [ox + w * rng.next_f64(), oy + h * rng.next_f64()])
                    .collect();
                // Make the box exactly w × h.
                c.push([ox, oy]);
                c.push([ox + w, oy + h]);
                c
            })
            .collect()
    }

    /// Asserts that all boxes are pairwise separated by at least `gap` (minus `eps`) along x or
    /// y, and returns the overall box.
    pub(super) fn check_separated(
        charts: &[Vec<[f64; 2]>],
        gap: f64,
        eps: f64,
    ) -> ([f64; 2], [f64; 2]) {
        let boxes: Vec<_> = charts.iter().filter_map(|c| bbox(c)).collect();
        for (a, (alo, ahi)) in boxes.iter().enumerate() {
            for (blo, bhi) in &boxes[a + 1..] {
                let sep_x = (blo[0] - ahi[0]).max(alo[0] - bhi[0]);
                let sep_y = (blo[1] - ahi[1]).max(alo[1] - bhi[1]);
                assert!(
                    sep_x >= gap - eps || sep_y >= gap - eps,
                    "boxes {alo:?}..{ahi:?} and {blo:?}..{bhi:?} closer than {gap}"
                );
            }
        }
        let all: Vec<[f64; 2]> = charts.iter().flatten().copied().collect();
        bbox(&all).unwrap()
    }

    #[test]
    fn shelf_pack_random_charts_do_not_overlap() {
        for seed in 0..5u64 {
            for gap in [0.0, 0.05, 0.5] {
                let mut charts = random_charts(150, seed);
                let before = charts.clone();
                shelf_pack(&mut charts, gap);
                let (lo, hi) = check_separated(&charts, gap, 1e-9);
                assert!(
                    lo[0].abs() < 1e-9 && lo[1].abs() < 1e-9,
                    "lower-left {lo:?}"
                );
                let aspect = (hi[0] - lo[0]) / (hi[1] - lo[1]);
                assert!((0.5..2.0).contains(&aspect), "aspect {aspect}");
                // Translation only: in-chart differences are unchanged.
                for (c, b) in charts.iter().zip(&before) {
                    let (d0, e0) = ([c[0][0] - b[0][0], c[0][1] - b[0][1]], c);
                    for (p, q) in e0.iter().zip(b) {
                        assert!((p[0] - q[0] - d0[0]).abs() < 1e-9);
                        assert!((p[1] - q[1] - d0[1]).abs() < 1e-9);
                    }
                }
                // Packing efficiency: the charts' boxes fill a fair part of the layout.
                let used: f64 = before
                    .iter()
                    .map(|c| {
                        let (l, h) = bbox(c).unwrap();
                        (h[0] - l[0]) * (h[1] - l[1])
                    })
                    .sum();
                assert!(used / ((hi[0] - lo[0]) * (hi[1] - lo[1])) > 0.4);
            }
        }
    }

    #[test]
    fn shelf_pack_is_deterministic_and_sorted_by_height() {
        let mut a = random_charts(60, 11);
        let mut b = a.clone();
        shelf_pack(&mut a, 0.1);
        shelf_pack(&mut b, 0.1);
        assert_eq!(a, b);
        // Equal heights keep the input order along the first shelf.
        let mut same: Vec<Vec<[f64; 2]>> = (0..4)
            .map(|k| vec![[k as f64 * 7.0, 3.0], [k as f64 * 7.0 + 1.0, 4.0]])
            .collect();
        shelf_pack(&mut same, 0.25);
        // Target width 1.1·sqrt(4·1.25²) = 2.75: two charts per shelf.
        let corners: Vec<[f64; 2]> = same.iter().map(|c| c[0]).collect();
        assert_eq!(
            corners,
            vec![[0.0, 0.0], [1.25, 0.0], [0.0, 1.25], [1.25, 1.25]]
        );
        // The tallest chart goes first, at the origin.
        let mut two = vec![vec![[5.0, 5.0], [6.0, 6.0]], vec![[0.0, 0.0], [1.0, 3.0]]];
        shelf_pack(&mut two, 0.0);
        assert_eq!(two[1][0], [0.0, 0.0]);
        assert_eq!(two[0][0], [1.0, 0.0]);
    }

    #[test]
    fn shelf_pack_degenerate_inputs() {
        let mut none: Vec<Vec<[f64; 2]>> = Vec::new();
        shelf_pack(&mut none, 1.0);
        let mut charts = vec![
            vec![],
            vec![[3.0, 4.0]],
            vec![[f64::NAN, 1.0]],
            vec![[1.0, 1.0], [2.0, 2.0], [f64::NAN, f64::NAN]],
            vec![[-1.0, -1.0], [-1.0, -1.0]],
        ];
        shelf_pack(&mut charts, f64::NAN);
        assert!(charts[0].is_empty());
        assert!(charts[2][0][0].is_nan() && charts[2][0][1] == 1.0);
        assert_eq!(charts[3][0], [0.0, 0.0]);
        assert!(charts[3][2][0].is_nan());
        check_separated(&charts, 0.0, 1e-12);
        let mut neg = random_charts(20, 3);
        shelf_pack(&mut neg, -5.0);
        check_separated(&neg, 0.0, 1e-9);
    }

    #[test]
    fn fit_unit_square_rectangle() {
        let mut uv = vec![[2.0, -1.0], [5.0, 0.0], [3.0, -0.5]];
        let (s, o) = fit_unit_square(&mut uv);
        assert!((s - 1.0 / 3.0).abs() < 1e-15);
        assert!((o[0] + 2.0 / 3.0).abs() < 1e-15 && (o[1] - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(uv[0], [0.0, 0.0]);
        assert_eq!(uv[1], [1.0, 1.0 / 3.0]);
        let old = [[2.0, -1.0], [5.0, 0.0], [3.0, -0.5]];
        for (p, q) in uv.iter().zip(&old) {
            assert!((p[0] - (q[0] * s + o[0])).abs() < 1e-14);
            assert!((p[1] - (q[1] * s + o[1])).abs() < 1e-14);
        }
    }

    #[test]
    fn fit_unit_square_random_points_stay_inside() {
        let mut rng = SplitMix64::new(5);
        for _ in 0..50 {
            let scale = 10f64.powf(rng.range(-6.0, 6.0));
            let mut uv: Vec<[f64; 2]> = (0..100)
                .map(|_| [rng.range(-1.0, 3.0) * scale, rng.range(7.0, 8.0) * scale])
                .collect();
            let old = uv.clone();
            let (s, o) = fit_unit_square(&mut uv);
            assert!(
                uv.iter()
                    .all(|p| (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]))
            );
            let max = uv.iter().map(|p| p[0].max(p[1])).fold(0.0, f64::max);
            assert_eq!(max, 1.0);
            for (p, q) in uv.iter().zip(&old) {
                assert!((p[0] - (q[0] * s + o[0])).abs() < 1e-12);
                assert!((p[1] - (q[1] * s + o[1])).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn fit_unit_square_degenerate() {
        let mut empty: Vec<[f64; 2]> = Vec::new();
        assert_eq!(fit_unit_square(&mut empty), (1.0, [0.0, 0.0]));
        let mut same = vec![[2.0, 3.0]; 4];
        assert_eq!(fit_unit_square(&mut same), (1.0, [-2.0, -3.0]));
        assert!(same.iter().all(|p| *p == [0.0, 0.0]));
        let mut nan = vec![[f64::NAN, 1.0]];
        assert_eq!(fit_unit_square(&mut nan), (1.0, [0.0, 0.0]));
        let mut mixed = vec![[f64::NAN, 0.0], [1.0, 1.0], [3.0, 2.0]];
        let (s, _) = fit_unit_square(&mut mixed);
        assert_eq!(s, 0.5);
        assert_eq!(mixed[2], [1.0, 0.5]);
        assert!(mixed[0][0].is_nan());
    }
}
