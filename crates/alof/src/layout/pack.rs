//! Packing of several charts tighter than [`super::shelf_pack`]: each chart turned to its
//! minimum-area bounding rectangle, then the rectangles placed by a skyline packer.

use super::bbox;

/// Convex hull of `pts` (finite points), counter-clockwise, without repeated or collinear
/// vertices: Andrew's monotone chain. Fewer than 3 vertices when the points are fewer than 3
/// distinct ones or all collinear.
pub(crate) fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(p.len() + 1);
    for &q in &p {
        while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(q);
    }
    let lower = h.len() + 1;
    for &q in p.iter().rev().skip(1) {
        while h.len() >= lower && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(q);
    }
    h.pop();
    h
}

/// The rotation (c, s) = (cos α, sin α) that turns the counter-clockwise hull `hull` (of 3
/// vertices or more) to its minimum-area bounding rectangle, by rotating calipers: for each
/// edge direction u, the rectangle spanned by the projections on u and on its normal, the
/// extreme vertices advancing around the hull with the edge (O(vertices) in all). The
/// identity is kept unless an edge direction gives an area smaller by a relative 1e-9
/// (already aligned charts are only translated); ties go to the first edge.
pub(crate) fn min_area_rotation(hull: &[[f64; 2]]) -> (f64, f64) {
    let m = hull.len();
    let along = |p: [f64; 2], u: [f64; 2]| p[0] * u[0] + p[1] * u[1];
    let across = |p: [f64; 2], u: [f64; 2]| p[1] * u[0] - p[0] * u[1];
    let (lo, hi) = bbox(hull).expect("a hull has points");
    let mut best = ((hi[0] - lo[0]) * (hi[1] - lo[1]), [1.0, 0.0]);
    // Extreme vertices for the current edge: largest and smallest projection on u, farthest
    // from the edge (the hull lies on the edge's left, the normal's side).
    let (mut right, mut left, mut far) = (None::<usize>, 0usize, 0usize);
    for k in 0..m {
        let (a, b) = (hull[k], hull[(k + 1) % m]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        let u = [dx / len, dy / len];
        let advance = |mut j: usize, better: &dyn Fn([f64; 2], [f64; 2]) -> bool| {
            for _ in 0..m {
                let next = (j + 1) % m;
                if !better(hull[next], hull[j]) {
                    break;
                }
                j = next;
            }
            j
        };
        let r = match right {
            Some(r) => advance(r, &|p, q| along(p, u) >= along(q, u)),
            None => {
                // First edge: a full scan.
                let arg = |key: &dyn Fn([f64; 2]) -> f64| {
                    (0..m).fold(0, |j, i| if key(hull[i]) > key(hull[j]) { i } else { j })
                };
                left = arg(&|p| -along(p, u));
                far = arg(&|p| across(p, u));
                arg(&|p| along(p, u))
            }
        };
        right = Some(r);
        left = advance(left, &|p, q| along(p, u) <= along(q, u));
        far = advance(far, &|p, q| across(p, u) >= across(q, u));
        let width = along(hull[r], u) - along(hull[left], u);
        let height = across(hull[far], u) - across(a, u);
        let area = width * height;
        if area < best.0 * (1.0 - 1e-9) {
            best = (area, u);
        }
    }
    // Rotating by −φ, where u = (cos φ, sin φ), maps u onto the x axis.
    (best.1[0], -best.1[1])
}

/// Angles sampled over a quarter turn by [`min_square_rotation`] (its objective has period
/// π/2), before the golden-section refinement around the best.
const SQUARE_SAMPLES: usize = 360;

/// Golden-section steps of [`min_square_rotation`] around its best sample (each shrinks the
/// bracket of two sample spacings by 0.618: 40 steps bring it below 1e-9 rad).
const SQUARE_REFINEMENTS: usize = 40;

/// The rotation (c, s) = (cos α, sin α) that turns the points `hull` (a convex hull) to their
/// smallest axis-aligned bounding *square*, side max(w(α), h(α)): what bounds a chart's
/// density in a square atlas of its own, and can be up to √2 smaller than the minimum-area
/// rectangle's longer side (an elongated chart laid along the diagonal). max(w, h) has period
/// π/2 in α; it is sampled at [`SQUARE_SAMPLES`] angles and refined by golden section
/// within a sample spacing of the best (a local minimum: the objective is piecewise smooth).
/// Deterministic; ties go to the smaller angle.
pub(crate) fn min_square_rotation(hull: &[[f64; 2]]) -> (f64, f64) {
    let side = |a: f64| {
        let (c, s) = (a.cos(), a.sin());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in hull {
            let q = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        (hi[0] - lo[0]).max(hi[1] - lo[1])
    };
    let step = std::f64::consts::FRAC_PI_2 / SQUARE_SAMPLES as f64;
    let mut best = (side(0.0), 0.0);
    for k in 1..SQUARE_SAMPLES {
        let a = k as f64 * step;
        let w = side(a);
        if w < best.0 {
            best = (w, a);
        }
    }
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (best.1 - step, best.1 + step);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (side(x1), side(x2));
    for _ in 0..SQUARE_REFINEMENTS {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = side(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = side(x2);
        }
    }
    for (f, x) in [(f1, x1), (f2, x2)] {
        if f < best.0 {
            best = (f, x);
        }
    }
    (best.1.cos(), best.1.sin())
}

/// Turns `chart` in place, rigidly about the centroid g of its finite points, p ↦ R(p − g),
/// to its minimum-area bounding rectangle, axis-aligned and landscape (width ≥ height; a
/// turn by 90° is exact). Charts whose finite points are fewer than 3 distinct ones or all
/// collinear are left as they are. Non-finite points are carried through the same map.
fn orient(chart: &mut [[f64; 2]]) {
    let finite: Vec<[f64; 2]> = chart
        .iter()
        .copied()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    let hull = convex_hull(&finite);
    if hull.len() < 3 {
        return;
    }
    let n = finite.len() as f64;
    let g = finite
        .iter()
        .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
    let g = [g[0] / n, g[1] / n];
    let centred: Vec<[f64; 2]> = hull.iter().map(|p| [p[0] - g[0], p[1] - g[1]]).collect();
    let (c, s) = min_area_rotation(&centred);
    if (c, s) != (1.0, 0.0) {
        for p in chart.iter_mut() {
            let (x, y) = (p[0] - g[0], p[1] - g[1]);
            *p = [c * x - s * y, s * x + c * y];
        }
    }
    let (lo, hi) = bbox(chart).expect("a hull of 3 points has a box");
    if hi[1] - lo[1] > hi[0] - lo[0] {
        for p in chart.iter_mut() {
            *p = [-p[1], p[0]];
        }
    }
}

/// A skyline over [0, `width`]: the top of the placed rectangles as steps `(x, y)`, each
/// from its x to the next step's x (the last to `width`), x strictly increasing from 0.
struct Skyline {
    steps: Vec<[f64; 2]>,
    width: f64,
}

impl Skyline {
    fn new(width: f64) -> Self {
        Skyline {
            steps: vec![[0.0, 0.0]],
            width,
        }
    }

    /// Index of the step containing x.
    fn step_at(&self, x: f64) -> usize {
        self.steps.partition_point(|s| s[0] <= x).max(1) - 1
    }

    fn end(&self, i: usize) -> f64 {
        self.steps.get(i + 1).map_or(self.width, |s| s[0])
    }

    /// The lowest y at which [x, x + w) lies on or above the skyline.
    fn rest(&self, x: f64, w: f64) -> f64 {
        let mut i = self.step_at(x);
        let mut y = self.steps[i][1];
        while i + 1 < self.steps.len() && self.steps[i + 1][0] < x + w {
            i += 1;
            y = y.max(self.steps[i][1]);
        }
        y
    }

    /// Raises the skyline over [x, x + w) to `top`.
    fn raise(&mut self, x: f64, w: f64, top: f64) {
        if w <= 0.0 {
            return;
        }
        let first = self.step_at(x);
        let mut last = first;
        while last + 1 < self.steps.len() && self.steps[last + 1][0] < x + w {
            last += 1;
        }
        let mut new = Vec::with_capacity(3);
        if self.steps[first][0] < x {
            new.push(self.steps[first]);
        }
        new.push([x, top]);
        if self.end(last) > x + w {
            new.push([x + w, self.steps[last][1]]);
        }
        self.steps.splice(first..=last, new);
        self.steps.dedup_by(|b, a| a[1] == b[1]);
    }
}

/// A rectangle's lower-left corner, and whether it is turned by 90°.
type Placement = ([f64; 2], bool);

/// Skyline placement of the rectangles `sizes` (in the order `order`) in a bin of width
/// `width`: each at the position, among the left ends of the skyline's steps and the right
/// ends (rectangle flush right), and in either orientation, that puts its top lowest, then
/// leftmost, then unturned. Returns each rectangle's lower-left corner and whether it is
/// turned, and the layout's (width, height).
fn skyline(sizes: &[[f64; 2]], order: &[usize], width: f64) -> (Vec<Placement>, [f64; 2]) {
    let mut sky = Skyline::new(width);
    let mut placed = vec![([0.0, 0.0], false); sizes.len()];
    let mut extent = [0.0f64, 0.0f64];
    for &i in order {
        let mut best: Option<(f64, f64, bool, f64)> = None;
        for turned in [false, true] {
            let [w, h] = if turned {
                [sizes[i][1], sizes[i][0]]
            } else {
                sizes[i]
            };
            if turned && w == h {
                continue;
            }
            for k in 0..sky.steps.len() {
                for x in [sky.steps[k][0], sky.end(k) - w] {
                    if !(x >= 0.0 && x + w <= width) {
                        continue;
                    }
                    let y = sky.rest(x, w);
                    let better = best.is_none_or(|(bt, bx, _, _)| (y + h, x) < (bt, bx));
                    if better {
                        best = Some((y + h, x, turned, y));
                    }
                }
            }
        }
        let (top, x, turned, y) = best.expect("the bin is at least as wide as every rectangle");
        let w = if turned { sizes[i][1] } else { sizes[i][0] };
        sky.raise(x, w, top);
        placed[i] = ([x, y], turned);
        extent = [extent[0].max(x + w), extent[1].max(top)];
    }
    (placed, extent)
}

/// Packs the charts (each a list of UV points, in surface units) more tightly than
/// [`super::shelf_pack`], moving each chart rigidly (rotation and translation, no reflection,
/// no scaling: distortion is unchanged), with `gap` between the charts' bounding rectangles
/// (in the charts' units).
///
/// 1. Each chart is turned about the centroid of its finite points to its minimum-area
///    bounding rectangle (convex hull by Andrew's monotone chain, then rotating calipers over
///    the hull's edge directions), axis-aligned and landscape (width ≥ height). Charts whose
///    finite points are fewer than 3 distinct ones or all collinear are not turned.
/// 2. The rectangles, each grown by `gap` in width and height, are placed by a skyline
///    packer, by decreasing height, then area, then chart index: each goes where its top is
///    lowest (then leftmost), at a left or right end of a skyline step, as it is or turned by
///    a further exact 90°. The bin width is `f·L` for a few factors f ∈ [1, 1.4], with
///    `L = max(sqrt(Σ grown areas), longest grown side)` a lower bound of the square side;
///    the layout with the smallest max(width, height) is kept (the first on ties).
///
/// The layout's lower-left corner is the origin. The charts' axis-aligned bounding boxes,
/// which are their turned rectangles, are at least `gap` apart along x or along y (up to the
/// rounding of one translation). The result is deterministic (no hashing; ties by index).
///
/// As for [`super::shelf_pack`]: boxes consider the finite points only; a chart without any
/// (empty, or all NaN) is left untouched and takes no room; non-finite points follow their
/// chart's motion; a negative or non-finite `gap` counts as 0.
pub fn pack(charts: &mut [Vec<[f64; 2]>], gap: f64) {
    let gap = if gap.is_finite() && gap > 0.0 {
        gap
    } else {
        0.0
    };
    for chart in charts.iter_mut() {
        orient(chart);
    }
    let boxes: Vec<Option<([f64; 2], [f64; 2])>> = charts.iter().map(|c| bbox(c)).collect();
    let sizes: Vec<[f64; 2]> = boxes
        .iter()
        .map(|b| {
            b.map_or([0.0, 0.0], |(lo, hi)| {
                [hi[0] - lo[0] + gap, hi[1] - lo[1] + gap]
            })
        })
        .collect();
    let mut order: Vec<usize> = (0..charts.len()).filter(|&i| boxes[i].is_some()).collect();
    if order.is_empty() {
        return;
    }
    order.sort_by(|&a, &b| {
        let (sa, sb) = (sizes[a], sizes[b]);
        sb[1]
            .total_cmp(&sa[1])
            .then((sb[0] * sb[1]).total_cmp(&(sa[0] * sa[1])))
            .then(a.cmp(&b))
    });
    let area: f64 = order.iter().map(|&i| sizes[i][0] * sizes[i][1]).sum();
    let longest = order
        .iter()
        .map(|&i| sizes[i][0].max(sizes[i][1]))
        .fold(0.0, f64::max);
    let bound = area.sqrt().max(longest);
    let mut best: Option<(f64, Vec<Placement>)> = None;
    for f in [1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.4] {
        let (placed, extent) = skyline(&sizes, &order, (f * bound).max(longest));
        let side = extent[0].max(extent[1]);
        if best.as_ref().is_none_or(|(s, _)| side < *s) {
            best = Some((side, placed));
        }
    }
    let placed = best.expect("at least one width is tried").1;
    for &i in &order {
        let (lo, hi) = boxes[i].expect("placed charts have a box");
        let ([x, y], turned) = placed[i];
        if turned {
            let (dx, dy) = (x + hi[1], y - lo[0]);
            for p in charts[i].iter_mut() {
                *p = [dx - p[1], p[0] + dy];
            }
        } else {
            let (dx, dy) = (x - lo[0], y - lo[1]);
            for p in charts[i].iter_mut() {
                *p = [p[0] + dx, p[1] + dy];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::shelf_pack;
    use super::super::tests::check_separated;
    use super::*;
    use crate::shapes::SplitMix64;
    use std::f64::consts::PI;

    fn rotate(p: [f64; 2], a: f64) -> [f64; 2] {
        let (s, c) = a.sin_cos();
        [c * p[0] - s * p[1], s * p[0] + c * p[1]]
    }

    /// `local` turned by `a` about the origin, then moved by `o`.
    fn placed(local: impl IntoIterator<Item = [f64; 2]>, a: f64, o: [f64; 2]) -> Vec<[f64; 2]> {
        local
            .into_iter()
            .map(|p| {
                let q = rotate(p, a);
                [q[0] + o[0], q[1] + o[1]]
            })
            .collect()
    }

    /// `n` rectangles w × h (sides in [0.05, 5]) turned by a random angle and moved anywhere
    /// in [−100, 100]², as their 4 corners plus up to 20 points inside.
    fn rotated_rectangles(n: usize, seed: u64) -> Vec<Vec<[f64; 2]>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let (w, h) = (rng.range(0.05, 5.0), rng.range(0.05, 5.0));
                let a = rng.range(0.0, 2.0 * PI);
                let o = [rng.range(-100.0, 100.0), rng.range(-100.0, 100.0)];
                let k = (rng.next_u64() % 21) as usize;
                let mut local = vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]];
                local.extend((0..k).map(|_| [w * rng.next_f64(), h * rng.next_f64()]));
                placed(local, a, o)
            })
            .collect()
    }

    /// `n` clouds of 3 to 40 random points in turned boxes: hulls of any shape.
    fn random_clouds(n: usize, seed: u64) -> Vec<Vec<[f64; 2]>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let (w, h) = (rng.range(0.01, 5.0), rng.range(0.01, 5.0));
                let a = rng.range(0.0, 2.0 * PI);
                let o = [rng.range(-100.0, 100.0), rng.range(-100.0, 100.0)];
                let k = 3 + (rng.next_u64() % 38) as usize;
                let local: Vec<[f64; 2]> = (0..k)
                    .map(|_| [w * rng.next_f64(), h * rng.next_f64()])
                    .collect();
                placed(local, a, o)
            })
            .collect()
    }

    /// `n` strips of length 8 to 12 and width 0.05 to 0.2, near the diagonal (40° to 50°).
    fn diagonal_strips(n: usize, seed: u64) -> Vec<Vec<[f64; 2]>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|i| {
                let (l, t) = (rng.range(8.0, 12.0), rng.range(0.05, 0.2));
                let a = rng.range(40.0, 50.0).to_radians();
                let o = [i as f64 * 3.0, 0.0];
                let mut local = vec![[0.0, 0.0], [l, 0.0], [l, t], [0.0, t]];
                local.extend((0..10).map(|_| [l * rng.next_f64(), t * rng.next_f64()]));
                placed(local, a, o)
            })
            .collect()
    }

    fn hull_area(chart: &[[f64; 2]]) -> f64 {
        let finite: Vec<[f64; 2]> = chart
            .iter()
            .copied()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .collect();
        let h = convex_hull(&finite);
        let n = h.len();
        (1..n)
            .map(|k| {
                let (a, b) = (h[k], h[(k + 1) % n]);
                let (a, b) = (
                    [a[0] - h[0][0], a[1] - h[0][1]],
                    [b[0] - h[0][0], b[1] - h[0][1]],
                );
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0
    }

    fn box_area(chart: &[[f64; 2]]) -> f64 {
        bbox(chart).map_or(0.0, |(lo, hi)| (hi[0] - lo[0]) * (hi[1] - lo[1]))
    }

    /// Checks the packed `after` against `before`: boxes pairwise ≥ `gap` apart along x or y,
    /// each chart moved rigidly without reflection (pairwise distances kept to 1e-12 of the
    /// chart's size, signed hull area kept), the layout's lower-left corner at the origin.
    /// Returns the layout's square side max(width, height).
    fn check(before: &[Vec<[f64; 2]>], after: &[Vec<[f64; 2]>], gap: f64) -> f64 {
        check_separated(after, gap, 1e-9);
        for (c, b) in after.iter().zip(before) {
            assert_eq!(c.len(), b.len());
            let Some((lo, hi)) = bbox(b) else {
                assert!(c.iter().zip(b).all(|(p, q)| p == q || p[0].is_nan()));
                continue;
            };
            let size = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
            for i in 0..b.len() {
                for j in i + 1..b.len() {
                    let d0 = (b[i][0] - b[j][0]).hypot(b[i][1] - b[j][1]);
                    let d1 = (c[i][0] - c[j][0]).hypot(c[i][1] - c[j][1]);
                    if d0.is_finite() {
                        assert!((d1 - d0).abs() <= 1e-12 * size, "distance {d0} -> {d1}");
                    }
                }
            }
            let (a0, a1) = (hull_area(b), hull_area(c));
            assert!(
                (a1 - a0).abs() <= 1e-12 * size * size,
                "hull area {a0} -> {a1}"
            );
            if c.len() >= 3 && b.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
                let cross = |p: &[[f64; 2]]| {
                    (p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                        - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
                };
                let (x0, x1) = (cross(b), cross(c));
                assert!(
                    (x1 - x0).abs() <= 1e-12 * size * size,
                    "orientation {x0} -> {x1}"
                );
            }
        }
        let all: Vec<[f64; 2]> = after.iter().flatten().copied().collect();
        let (lo, hi) = bbox(&all).unwrap_or(([0.0; 2], [0.0; 2]));
        assert!(
            lo[0].abs() < 1e-9 && lo[1].abs() < 1e-9,
            "lower-left {lo:?}"
        );
        (hi[0] - lo[0]).max(hi[1] - lo[1])
    }

    /// (Σ hull areas / side², Σ box areas / side², side) of `pack` and of `shelf_pack`.
    fn compare(charts: &[Vec<[f64; 2]>], gap: f64) -> ([f64; 3], [f64; 3]) {
        let hulls: f64 = charts.iter().map(|c| hull_area(c)).sum();
        let mut packed = charts.to_vec();
        pack(&mut packed, gap);
        let side = check(charts, &packed, gap);
        let rects: f64 = packed.iter().map(|c| box_area(c)).sum();
        let mut shelved = charts.to_vec();
        shelf_pack(&mut shelved, gap);
        let shelf_side = check(charts, &shelved, gap);
        let boxes: f64 = charts.iter().map(|c| box_area(c)).sum();
        (
            [hulls / (side * side), rects / (side * side), side],
            [
                hulls / (shelf_side * shelf_side),
                boxes / (shelf_side * shelf_side),
                shelf_side,
            ],
        )
    }

    #[test]
    fn convex_hull_and_min_area_rectangle() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        assert_eq!(
            convex_hull(&square),
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        );
        assert_eq!(convex_hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).len(), 2);
        assert_eq!(convex_hull(&[[1.0, 1.0]; 3]).len(), 1);
        // An axis-aligned chart is not turned.
        assert_eq!(min_area_rotation(&convex_hull(&square)), (1.0, 0.0));
        // Turned rectangles and clouds: the turned box is the rectangle, and no angle of a
        // fine sweep gives a smaller box.
        for (k, c) in rotated_rectangles(30, 1).into_iter().enumerate() {
            let w = (c[1][0] - c[0][0]).hypot(c[1][1] - c[0][1]);
            let h = (c[3][0] - c[0][0]).hypot(c[3][1] - c[0][1]);
            let mut t = c.clone();
            orient(&mut t);
            let (lo, hi) = bbox(&t).unwrap();
            assert!(hi[0] - lo[0] >= hi[1] - lo[1], "landscape");
            assert!(
                ((hi[0] - lo[0]) * (hi[1] - lo[1]) - w * h).abs() <= 1e-9 * w * h,
                "{k}"
            );
        }
        for c in random_clouds(30, 2) {
            let mut t = c.clone();
            orient(&mut t);
            let a = box_area(&t);
            for step in 0..720 {
                let r: Vec<[f64; 2]> = c
                    .iter()
                    .map(|&p| rotate(p, step as f64 * PI / 720.0))
                    .collect();
                assert!(
                    a <= box_area(&r) * (1.0 + 1e-9),
                    "angle {step}: {} < {a}",
                    box_area(&r)
                );
            }
        }
    }

    /// Rotating calipers against all edge directions tried in full, on hulls of many vertices.
    #[test]
    fn calipers_match_brute_force() {
        let mut rng = SplitMix64::new(21);
        for _ in 0..40 {
            let (rx, ry) = (rng.range(0.1, 3.0), rng.range(0.1, 3.0));
            let a = rng.range(0.0, PI);
            let n = 3 + (rng.next_u64() % 400) as usize;
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    let t = rng.range(0.0, 2.0 * PI);
                    let r = rng.range(0.9, 1.0);
                    rotate([rx * r * t.cos(), ry * r * t.sin()], a)
                })
                .collect();
            let hull = convex_hull(&pts);
            if hull.len() < 3 {
                continue;
            }
            let area = |c: f64, s: f64| {
                let r: Vec<[f64; 2]> = hull
                    .iter()
                    .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
                    .collect();
                box_area(&r)
            };
            let brute = (0..hull.len())
                .map(|k| {
                    let (p, q) = (hull[k], hull[(k + 1) % hull.len()]);
                    let l = (q[0] - p[0]).hypot(q[1] - p[1]);
                    area((q[0] - p[0]) / l, -(q[1] - p[1]) / l)
                })
                .fold(box_area(&hull), f64::min);
            let (c, s) = min_area_rotation(&hull);
            assert!((c.hypot(s) - 1.0).abs() < 1e-15);
            assert!(
                area(c, s) <= brute * (1.0 + 1e-9),
                "{} vs {brute}",
                area(c, s)
            );
        }
    }

    #[test]
    fn smallest_square_of_a_rectangle_is_at_45_degrees() {
        // A w × h rectangle turned by θ has the box w|cos θ| + h|sin θ| by w|sin θ| + h|cos θ|:
        // the larger side is least at 45°, (w + h)/√2 (here 3.5355 against 4 when axis-aligned).
        for a in [0.0, 0.3, 1.2, 2.9] {
            let corners =
                [[-2.0, -0.5], [2.0, -0.5], [2.0, 0.5], [-2.0, 0.5]].map(|p| rotate(p, a));
            let hull = convex_hull(&corners);
            let (c, s) = min_square_rotation(&hull);
            assert!((c.hypot(s) - 1.0).abs() < 1e-15);
            let turned: Vec<[f64; 2]> = hull
                .iter()
                .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
                .collect();
            let (lo, hi) = bbox(&turned).unwrap();
            let side = (hi[0] - lo[0]).max(hi[1] - lo[1]);
            let want = 5.0 / 2f64.sqrt();
            assert!(
                (side - want).abs() < 1e-9,
                "angle {a}: side {side}, want {want}"
            );
        }
        // A square is its own smallest square: the side stays 1 (within the refinement).
        let unit = convex_hull(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        let (c, s) = min_square_rotation(&unit);
        let turned: Vec<[f64; 2]> = unit
            .iter()
            .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
            .collect();
        let (lo, hi) = bbox(&turned).unwrap();
        assert!((hi[0] - lo[0]).max(hi[1] - lo[1]) < 1.0 + 1e-12);
    }

    #[test]
    fn pack_random_rectangles_beats_shelf_pack() {
        for seed in 0..4u64 {
            for gap in [0.0, 0.05, 0.5] {
                let charts = rotated_rectangles(50, seed);
                let (p, s) = compare(&charts, gap);
                eprintln!("rectangles seed {seed} gap {gap}: pack {p:?}, shelf {s:?}");
                assert!(p[0] > s[0] && p[0] >= 0.55, "pack {p:?} vs shelf {s:?}");
                if gap == 0.0 {
                    assert!(p[0] >= 0.8, "utilization {p:?}");
                }
            }
        }
    }

    #[test]
    fn pack_random_clouds_beats_shelf_pack() {
        for seed in 0..4u64 {
            let charts = random_clouds(150, seed);
            let (p, s) = compare(&charts, 0.05);
            eprintln!("clouds seed {seed}: pack {p:?}, shelf {s:?}");
            assert!(p[0] > s[0] && p[1] >= 0.8, "pack {p:?} vs shelf {s:?}");
        }
    }

    #[test]
    fn pack_turns_squares_and_diagonal_strips() {
        let mut rng = SplitMix64::new(9);
        let squares: Vec<Vec<[f64; 2]>> = (0..40)
            .map(|i| {
                let (a, l) = (rng.range(0.0, PI / 2.0), rng.range(1.0, 2.0));
                [[0.0, 0.0], [l, 0.0], [l, l], [0.0, l]]
                    .map(|p| {
                        let q = rotate(p, a);
                        [q[0] + 5.0 * i as f64, q[1]]
                    })
                    .to_vec()
            })
            .collect();
        let (p, s) = compare(&squares, 0.02);
        eprintln!("squares: pack {p:?}, shelf {s:?}");
        assert!(
            p[0] >= 0.75 && p[0] > 1.3 * s[0],
            "pack {p:?} vs shelf {s:?}"
        );
        let strips = diagonal_strips(40, 4);
        let (p, s) = compare(&strips, 0.02);
        eprintln!("strips: pack {p:?}, shelf {s:?}");
        assert!(p[2] < 0.5 * s[2], "side {} vs shelf {}", p[2], s[2]);
    }

    #[test]
    fn pack_is_deterministic() {
        let mut a = random_clouds(80, 7);
        a.extend(rotated_rectangles(40, 8));
        let mut b = a.clone();
        pack(&mut a, 0.1);
        pack(&mut b, 0.1);
        assert_eq!(a, b);
        // Equal rectangles: placed by index, the first at the origin.
        let mut same: Vec<Vec<[f64; 2]>> = (0..4)
            .map(|k| {
                vec![
                    [k as f64 * 7.0, 3.0],
                    [k as f64 * 7.0 + 2.0, 4.0],
                    [k as f64 * 7.0, 4.0],
                ]
            })
            .collect();
        pack(&mut same, 0.0);
        assert_eq!(same[0][0], [0.0, 0.0]);
        check(&same.clone(), &same, 0.0);
    }

    #[test]
    fn pack_degenerate_inputs() {
        let mut none: Vec<Vec<[f64; 2]>> = Vec::new();
        pack(&mut none, 1.0);
        let before = vec![
            vec![],
            vec![[3.0, 4.0]],
            vec![[f64::NAN, 1.0]],
            vec![[1.0, 1.0], [2.0, 2.0], [f64::NAN, f64::NAN]],
            vec![[-1.0, -1.0], [-1.0, -1.0]],
            vec![[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]],
        ];
        let mut charts = before.clone();
        pack(&mut charts, f64::NAN);
        assert!(charts[0].is_empty());
        assert!(charts[2][0][0].is_nan() && charts[2][0][1] == 1.0);
        assert!(charts[3][2][0].is_nan());
        // Fewer than 3 distinct points, or collinear ones: translated only.
        for k in [3, 5] {
            let d = [
                charts[k][0][0] - before[k][0][0],
                charts[k][0][1] - before[k][0][1],
            ];
            for (p, q) in charts[k].iter().zip(&before[k]).take(2) {
                assert_eq!([p[0] - q[0], p[1] - q[1]], d);
            }
        }
        check(&before, &charts, 0.0);
        let neg = random_clouds(20, 3);
        let mut packed = neg.clone();
        pack(&mut packed, -5.0);
        check(&neg, &packed, 0.0);
        let mut inf = neg.clone();
        pack(&mut inf, f64::INFINITY);
        assert_eq!(inf, packed);
    }
}
