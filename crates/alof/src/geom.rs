//! Small vector helpers on `[f64; 3]` (3D positions) and `[f64; 2]` (UV points), and the
//! triangle areas and the quadratic roots the stages share.
//!
//! Every helper evaluates its formula in the order written in its documentation (component 0
//! first), so results are the same bit for bit wherever it is used.

/// a − b.
#[inline]
pub fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a + b.
#[inline]
pub fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// k·a.
#[inline]
pub fn scale3(a: [f64; 3], k: f64) -> [f64; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// a·b = a₀b₀ + a₁b₁ + a₂b₂.
#[inline]
pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b.
#[inline]
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// |a| = sqrt(a·a).
#[inline]
pub fn norm3(a: [f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}

/// a − b.
#[inline]
pub(crate) fn sub2(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// a·b = a₀b₀ + a₁b₁.
#[inline]
pub(crate) fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The 2D cross product a₀b₁ − a₁b₀ (positive when b is counter-clockwise of a).
#[inline]
pub(crate) fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Σ aᵢbᵢ over two slices (in index order; the shorter length).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Area of a 3D triangle, |(p₁ − p₀) × (p₂ − p₀)| / 2 (input units²).
#[inline]
pub fn triangle_area_3d(p: [[f64; 3]; 3]) -> f64 {
    0.5 * norm3(cross3(sub3(p[1], p[0]), sub3(p[2], p[0])))
}

/// Twice the signed area of a UV triangle, (q₁ − q₀) × (q₂ − q₀) (positive =
/// counter-clockwise).
#[inline]
pub fn twice_signed_area_uv(q: &[[f64; 2]; 3]) -> f64 {
    cross2(sub2(q[1], q[0]), sub2(q[2], q[0]))
}

/// Signed area of a UV triangle (UV units², positive = counter-clockwise).
#[inline]
pub fn signed_area_uv(q: [[f64; 2]; 3]) -> f64 {
    0.5 * twice_signed_area_uv(&q)
}

/// The real roots of c2 t² + c1 t + c0 (numerically stable formulas), NaN where there is
/// none (also both for the zero polynomial). A negative discriminant down to
/// −`graze`·c1² counts as a double root (a grazing contact); `graze` = 0 is exact.
pub(crate) fn quadratic_roots(c2: f64, c1: f64, c0: f64, graze: f64) -> [f64; 2] {
    let mut roots = [f64::NAN; 2];
    let scale = c2.abs().max(c1.abs()).max(c0.abs());
    if scale == 0.0 {
        return roots;
    }
    if c2.abs() <= 1e-14 * scale {
        if c1 != 0.0 {
            roots[0] = -c0 / c1;
        }
        return roots;
    }
    let mut disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        if disc < -graze * c1 * c1 {
            return roots;
        }
        disc = 0.0;
    }
    let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
    roots[0] = q / c2;
    if q != 0.0 {
        roots[1] = c0 / q;
    }
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn areas_and_products() {
        let p = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]];
        assert_eq!(triangle_area_3d(p), 3.0);
        assert_eq!(cross3([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(norm3([3.0, 4.0, 12.0]), 13.0);
        let q = [[0.0, 0.0], [2.0, 0.0], [0.0, 3.0]];
        assert_eq!(signed_area_uv(q), 3.0);
        assert_eq!(signed_area_uv([q[0], q[2], q[1]]), -3.0);
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]), 32.0);
    }

    #[test]
    fn quadratic_roots_stable_and_grazing() {
        // (t − 1)(t − 3) = t² − 4t + 3.
        let mut r = quadratic_roots(1.0, -4.0, 3.0, 0.0);
        r.sort_by(f64::total_cmp);
        assert_eq!(r, [1.0, 3.0]);
        // Linear, none, grazing.
        assert_eq!(quadratic_roots(0.0, 2.0, -4.0, 0.0)[0], 2.0);
        assert!(
            quadratic_roots(1.0, 0.0, 1.0, 0.0)
                .iter()
                .all(|t| t.is_nan())
        );
        let g = quadratic_roots(1.0, -2.0, 1.0 + 1e-15, 1e-12);
        assert!((g[0] - 1.0).abs() < 1e-7, "{g:?}");
    }
}
