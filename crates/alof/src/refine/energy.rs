//! Per-triangle Jacobians and the distortion energies minimised by the refinement.
//!
//! Each 3D triangle gets an isometric 2D frame (corner 0 at the origin, corner 1 on the +x
//! axis, corner 2 above it), so a UV map restricted to the triangle is the affine map with
//! Jacobian J = [∇u; ∇v] (2×2, UV units per length unit), ∇ the gradient in the frame. J has
//! positive determinant exactly when the UV triangle is counter-clockwise.
//!
//! Energies per triangle (A = 3D area, σ₁ ≥ σ₂ the singular values of J):
//! - symmetric Dirichlet (Smith & Schaefer 2015; SLIM, Rabinovich et al. 2017):
//!   A (‖J‖²_F + ‖J⁻¹‖²_F) = A (σ₁² + σ₂² + σ₁⁻² + σ₂⁻²), minimum 4A at an isometry, +∞ for
//!   det J ≤ 0 (a barrier against flips);
//! - ARAP: A ‖J − R‖²_F = A ((σ₁ − 1)² + (σ₂ − 1)²), R the closest rotation; finite for flipped
//!   triangles, so only the line search keeps the map fold-free.
//!
//! The total energy is reported per unit area (E / Σ A): 4 (symmetric Dirichlet) or 0 (ARAP) for
//! an isometry.

use rayon::prelude::*;

use crate::geom::{cross3, dot3, norm3, sub3};

/// Which energy the refinement minimises.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Energy {
    /// Symmetric Dirichlet (default).
    #[default]
    SymmetricDirichlet,
    /// As-rigid-as-possible.
    Arap,
}

impl Energy {
    /// The density's minimum, reached exactly at a rotation (an isometric triangle): 4 for
    /// the symmetric Dirichlet energy (σ₁² + σ₂² + σ₁⁻² + σ₂⁻² at σ = 1), 0 for ARAP.
    pub fn isometric_density(self) -> f64 {
        match self {
            Energy::SymmetricDirichlet => 4.0,
            Energy::Arap => 0.0,
        }
    }
}

/// Gradients of the three barycentric coordinate functions of every triangle in its own
/// isometric frame, and the 3D areas.
#[derive(Clone, Debug)]
pub struct Frames {
    /// ∇φ_i (i = 0, 1, 2) per triangle, in 1/length.
    pub grad: Vec<[[f64; 2]; 3]>,
    /// 3D area per triangle (length²).
    pub area: Vec<f64>,
}

/// The gradients ∇φ_i (i = 0, 1, 2; 1/length) of the barycentric coordinates of the 3D
/// triangle `p` in its isometric frame, and its area (length²); `None` for a degenerate
/// triangle (zero or non-finite area).
pub(crate) fn triangle_frame(p: [[f64; 3]; 3]) -> Option<([[f64; 2]; 3], f64)> {
    let e1 = sub3(p[1], p[0]);
    let e2 = sub3(p[2], p[0]);
    let l1 = norm3(e1);
    let c = cross3(e1, e2);
    let twice_area = norm3(c);
    if !(l1 > 0.0 && twice_area > 0.0 && twice_area.is_finite()) {
        return None;
    }
    // Local coordinates: q0 = 0, q1 = (l1, 0), q2 = (x2, y2), y2 > 0.
    let x2 = dot3(e1, e2) / l1;
    let y2 = twice_area / l1;
    let q = [[0.0, 0.0], [l1, 0.0], [x2, y2]];
    // ∇φ_i = perp(q_{i+2} − q_{i+1}) / (2A), perp(x, y) = (−y, x).
    let g = std::array::from_fn(|i| {
        let a = q[(i + 1) % 3];
        let b = q[(i + 2) % 3];
        [-(b[1] - a[1]) / twice_area, (b[0] - a[0]) / twice_area]
    });
    Some((g, 0.5 * twice_area))
}

impl Frames {
    /// Builds the frames. Degenerate 3D triangles (zero area) get zero gradients and area, so
    /// they contribute nothing.
    pub fn new(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Frames {
        let (grad, area) = triangles
            .par_iter()
            .map(|t| {
                triangle_frame(t.map(|v| positions[v as usize])).unwrap_or(([[0.0; 2]; 3], 0.0))
            })
            .unzip();
        Frames { grad, area }
    }

    /// Frames of planar triangles whose rest shape is their own 2D shape `corners` (counter-
    /// clockwise), each with weight `weight` in place of its area (the scaffold's). A triangle
    /// whose twice area is below `min_twice_area` gets the rest shape of an equilateral
    /// triangle of that twice area instead, so that its gradients stay bounded.
    pub fn planar(corners: &[[[f64; 2]; 3]], weight: f64, min_twice_area: f64) -> Frames {
        let grad = corners
            .iter()
            .map(|q| {
                let twice_area = (q[1][0] - q[0][0]) * (q[2][1] - q[0][1])
                    - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]);
                let (q, twice_area) = if twice_area >= min_twice_area && twice_area > 0.0 {
                    (*q, twice_area)
                } else {
                    // Equilateral of twice area t: side s with s² √3 / 2 = t.
                    let t = min_twice_area.max(f64::MIN_POSITIVE);
                    let s = (2.0 * t / 3f64.sqrt()).sqrt();
                    ([[0.0, 0.0], [s, 0.0], [0.5 * s, 0.5 * 3f64.sqrt() * s]], t)
                };
                std::array::from_fn(|i| {
                    let a = q[(i + 1) % 3];
                    let b = q[(i + 2) % 3];
                    [-(b[1] - a[1]) / twice_area, (b[0] - a[0]) / twice_area]
                })
            })
            .collect();
        Frames {
            grad,
            area: vec![weight; corners.len()],
        }
    }

    /// These frames followed by `other`'s (for a mesh made of two triangle lists).
    pub fn concat(&self, other: &Frames) -> Frames {
        let mut grad = Vec::with_capacity(self.grad.len() + other.grad.len());
        grad.extend_from_slice(&self.grad);
        grad.extend_from_slice(&other.grad);
        let mut area = Vec::with_capacity(self.area.len() + other.area.len());
        area.extend_from_slice(&self.area);
        area.extend_from_slice(&other.area);
        Frames { grad, area }
    }

    /// The Jacobian J = [∇u; ∇v] of triangle `f` under the UV corners `q`.
    #[inline]
    pub fn jacobian(&self, f: usize, q: [[f64; 2]; 3]) -> [[f64; 2]; 2] {
        let g = &self.grad[f];
        let mut j = [[0.0; 2]; 2];
        for (qi, gi) in q.iter().zip(g) {
            for r in 0..2 {
                for c in 0..2 {
                    j[r][c] += qi[r] * gi[c];
                }
            }
        }
        j
    }
}

/// Energy density (per unit 3D area) of a Jacobian; +∞ for symmetric Dirichlet when det J ≤ 0.
#[inline]
pub fn density(energy: Energy, j: [[f64; 2]; 2]) -> f64 {
    let fro = j[0][0] * j[0][0] + j[0][1] * j[0][1] + j[1][0] * j[1][0] + j[1][1] * j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    match energy {
        Energy::SymmetricDirichlet => {
            if det > 0.0 {
                fro + fro / (det * det)
            } else {
                f64::INFINITY
            }
        }
        Energy::Arap => {
            let s = svd2(j);
            (s.sigma[0] - 1.0).powi(2) + (s.sigma[1] - 1.0).powi(2)
        }
    }
}

/// Total energy Σ A_f density(J_f) of a UV map (deterministic: fixed chunks summed in order).
pub fn total(energy: Energy, frames: &Frames, triangles: &[[u32; 3]], uv: &[[f64; 2]]) -> f64 {
    const CHUNK: usize = 4096;
    let parts: Vec<f64> = triangles
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, tris)| {
            tris.iter()
                .enumerate()
                .map(|(k, t)| {
                    let f = c * CHUNK + k;
                    let a = frames.area[f];
                    if a == 0.0 {
                        return 0.0;
                    }
                    a * density(energy, frames.jacobian(f, t.map(|v| uv[v as usize])))
                })
                .sum()
        })
        .collect();
    parts.iter().sum()
}

/// ∂e/∂J of the energy density at J (R: J's closest rotation): symmetric Dirichlet
/// 2 (J − J⁻ᵀ J⁻¹ J⁻ᵀ) = U diag(2 (σᵢ − σᵢ⁻³)) Vᵀ, ARAP 2 (J − R).
pub fn density_gradient(energy: Energy, j: [[f64; 2]; 2], r: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    match energy {
        Energy::Arap => std::array::from_fn(|a| std::array::from_fn(|b| 2.0 * (j[a][b] - r[a][b]))),
        Energy::SymmetricDirichlet => {
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            // J⁻ᵀ = cof(J) / det.
            let it = [
                [j[1][1] / det, -j[1][0] / det],
                [-j[0][1] / det, j[0][0] / det],
            ];
            let mul = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| -> [[f64; 2]; 2] {
                std::array::from_fn(|x| {
                    std::array::from_fn(|y| a[x][0] * b[0][y] + a[x][1] * b[1][y])
                })
            };
            // J⁻¹ = (J⁻ᵀ)ᵀ.
            let inv = [[it[0][0], it[1][0]], [it[0][1], it[1][1]]];
            let m = mul(mul(it, inv), it);
            std::array::from_fn(|a| std::array::from_fn(|b| 2.0 * (j[a][b] - m[a][b])))
        }
    }
}

/// Signed singular value decomposition of a 2×2 matrix: J = U diag(σ) Vᵀ with U, V rotations
/// (by angles `u_angle`, `v_angle`), σ₁ ≥ |σ₂|, σ₂ < 0 iff det J < 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Svd2 {
    /// Rotation angle of U.
    pub u_angle: f64,
    /// Rotation angle of V.
    pub v_angle: f64,
    /// Signed singular values.
    pub sigma: [f64; 2],
}

/// Closed-form 2×2 SVD (Blinn's construction).
pub fn svd2(j: [[f64; 2]; 2]) -> Svd2 {
    let e = 0.5 * (j[0][0] + j[1][1]);
    let f = 0.5 * (j[0][0] - j[1][1]);
    let g = 0.5 * (j[1][0] + j[0][1]);
    let h = 0.5 * (j[1][0] - j[0][1]);
    let q = (e * e + h * h).sqrt();
    let r = (f * f + g * g).sqrt();
    let a1 = g.atan2(f);
    let a2 = h.atan2(e);
    Svd2 {
        u_angle: 0.5 * (a2 + a1),
        v_angle: 0.5 * (a1 - a2),
        sigma: [q + r, q - r],
    }
}

/// The rotation by `angle` as a row-major 2×2 matrix.
pub fn rotation(angle: f64) -> [[f64; 2]; 2] {
    let (s, c) = angle.sin_cos();
    [[c, -s], [s, c]]
}

/// SLIM's local step for one triangle: the closest rotation R = U Vᵀ and the weight matrix
/// W = U diag(w₁, w₂) Uᵀ with w_i² = (∂E/∂σ_i) / (2 (σ_i − 1)) — for symmetric Dirichlet
/// w_i² = (1 + σ_i)(1 + σ_i²) / σ_i³ (its limit 4 at σ = 1), for ARAP w = 1 — so that
/// ‖W (J − R)‖² is the energy's quadratic proxy at J (Rabinovich et al. 2017, §4).
pub fn local_step(energy: Energy, j: [[f64; 2]; 2]) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
    // `svd2`'s construction without its angles: with e, f, g, h as there, R = U Vᵀ is the
    // rotation by a₂ = atan2(h, e), and U diag(w₁, w₂) Uᵀ = w̄ I + δ [[cos 2θ, sin 2θ],
    // [sin 2θ, −cos 2θ]] with w̄, δ = (w₁ ± w₂)/2 and 2θ = a₁ + a₂, a₁ = atan2(g, f): the unit
    // vectors (e, h)/q and (f, g)/r and their complex product give the cosines and sines.
    let e = 0.5 * (j[0][0] + j[1][1]);
    let f = 0.5 * (j[0][0] - j[1][1]);
    let g = 0.5 * (j[1][0] + j[0][1]);
    let h = 0.5 * (j[1][0] - j[0][1]);
    let q = e.hypot(h);
    let r = f.hypot(g);
    // atan2(0, 0) = 0: the direction of a zero vector is angle 0.
    let unit = |x: f64, y: f64, len: f64| {
        if len > 0.0 {
            [x / len, y / len]
        } else {
            [1.0, 0.0]
        }
    };
    let [c2, s2] = unit(e, h, q);
    let [c1, s1] = unit(f, g, r);
    let rot = [[c2, -s2], [s2, c2]];
    let sigma = [q + r, q - r];
    let w = match energy {
        Energy::Arap => [1.0, 1.0],
        Energy::SymmetricDirichlet => sigma.map(|x| {
            let x = x.max(1e-8);
            ((1.0 + x) * (1.0 + x * x) / (x * x * x)).sqrt()
        }),
    };
    let (cos2t, sin2t) = (c1 * c2 - s1 * s2, s1 * c2 + c1 * s2);
    let (mean, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[0] - w[1]));
    let wm = [
        [mean + half * cos2t, half * sin2t],
        [half * sin2t, mean - half * cos2t],
    ];
    (rot, wm)
}

/// One eigen-pair (λ, E) of a 2×2-Jacobian Hessian: eigenvalue and unit eigen-matrix.
pub type Mode = (f64, [[f64; 2]; 2]);

/// Gradient and projected Hessian of the symmetric Dirichlet density e(J) = ‖J‖²_F + ‖J⁻¹‖²_F
/// with respect to J, for the projected Newton steps of [`super::slim::minimize`].
///
/// With J = U diag(σ₁, σ₂) Vᵀ and f(σ) = Σ_i (σ_i² + σ_i⁻²), f_i = ∂f/∂σ_i = 2 (σ_i − σ_i⁻³):
/// ∂e/∂J = U diag(f₁, f₂) Vᵀ. The Hessian has the closed-form eigensystem of Smith, de Goes,
/// Kim 2019 ("Analytic eigensystems for isotropic distortion energies"), with the eigenvectors
/// E_k of unit Frobenius norm:
/// - scalings E = U diag(1, 0) Vᵀ, U diag(0, 1) Vᵀ: λ = ∂²f/∂σ_i² = 2 + 6 σ_i⁻⁴ (f has no
///   mixed term);
/// - flip E = U [[0, 1], [1, 0]] Vᵀ / √2: λ = (f₁ − f₂)/(σ₁ − σ₂)
///   = 2 + 2 (σ₁² + σ₁σ₂ + σ₂²)/(σ₁³σ₂³) > 0 (the quotient in a form without cancellation);
/// - twist E = U [[0, −1], [1, 0]] Vᵀ / √2: λ = (f₁ + f₂)/(σ₁ + σ₂)
///   = 2 − 2 (σ₁⁻³ + σ₂⁻³)/(σ₁ + σ₂), negative where the triangle is compressed; it is
///   clamped to 0, which makes the Hessian positive semi-definite (projected Newton; the
///   clamp takes fewer iterations than |λ|: docs/method.md, "The refinement's parameters").
///
/// Returns (∂e/∂J, [(λ_k, E_k)]). σ is clamped to 1e-8 as in [`local_step`].
pub fn newton_step(j: [[f64; 2]; 2]) -> ([[f64; 2]; 2], [Mode; 4]) {
    let s = svd2(j);
    let [s1, s2] = s.sigma.map(|x| x.max(1e-8));
    let u = rotation(s.u_angle);
    let v = rotation(s.v_angle);
    let uv = |d: [[f64; 2]; 2]| -> [[f64; 2]; 2] {
        // U d Vᵀ
        let mut m = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                let mut acc = 0.0;
                for k in 0..2 {
                    for l in 0..2 {
                        acc += u[a][k] * d[k][l] * v[b][l];
                    }
                }
                m[a][b] = acc;
            }
        }
        m
    };
    let f1 = 2.0 * (s1 - 1.0 / (s1 * s1 * s1));
    let f2 = 2.0 * (s2 - 1.0 / (s2 * s2 * s2));
    let grad = uv([[f1, 0.0], [0.0, f2]]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let l_scale1 = 2.0 + 6.0 / (s1 * s1 * s1 * s1);
    let l_scale2 = 2.0 + 6.0 / (s2 * s2 * s2 * s2);
    let c3 = 1.0 / (s1 * s1 * s1 * s2 * s2 * s2);
    let l_flip = 2.0 + 2.0 * (s1 * s1 + s1 * s2 + s2 * s2) * c3;
    let inv3 = 1.0 / (s1 * s1 * s1) + 1.0 / (s2 * s2 * s2);
    let l_twist = (2.0 - 2.0 * inv3 / (s1 + s2)).max(0.0);
    (
        grad,
        [
            (l_scale1, uv([[1.0, 0.0], [0.0, 0.0]])),
            (l_scale2, uv([[0.0, 0.0], [0.0, 1.0]])),
            (l_flip, uv([[0.0, h], [h, 0.0]])),
            (l_twist, uv([[0.0, -h], [h, 0.0]])),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mul(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
        std::array::from_fn(|r| std::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c]))
    }

    #[test]
    fn svd2_reconstructs_the_matrix() {
        for j in [
            [[2.0, 0.3], [-0.4, 0.5]],
            [[0.0, -1.0], [1.0, 0.0]],
            [[1.0, 2.0], [3.0, -4.0]],
        ] {
            let s = svd2(j);
            let back = mul(
                mul(rotation(s.u_angle), [[s.sigma[0], 0.0], [0.0, s.sigma[1]]]),
                {
                    let v = rotation(s.v_angle);
                    [[v[0][0], v[1][0]], [v[0][1], v[1][1]]]
                },
            );
            for r in 0..2 {
                for c in 0..2 {
                    assert!((back[r][c] - j[r][c]).abs() < 1e-12, "{j:?} -> {back:?}");
                }
            }
            assert!(s.sigma[0] >= s.sigma[1].abs());
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            assert!((s.sigma[0] * s.sigma[1] - det).abs() < 1e-12);
        }
    }

    #[test]
    fn frames_give_the_identity_jacobian_for_an_isometric_map() {
        // A 3D triangle and its own frame coordinates as UVs, rotated: J is a rotation.
        let p = vec![[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.5, 1.5, 2.0]];
        let frames = Frames::new(&p, &[[0, 1, 2]]);
        let l1 = 2.0f64;
        let e2 = [0.5, 1.5, 1.0];
        let x2 = e2[0] * 2.0 / l1;
        let y2 = (2.0f64 * 2.0 * (1.5f64.powi(2) + 1.0)).sqrt() / l1;
        let rot = rotation(0.7);
        let q = [[0.0, 0.0], [l1, 0.0], [x2, y2]].map(|a| {
            [
                rot[0][0] * a[0] + rot[0][1] * a[1],
                rot[1][0] * a[0] + rot[1][1] * a[1],
            ]
        });
        let j = frames.jacobian(0, q);
        for r in 0..2 {
            for c in 0..2 {
                assert!((j[r][c] - rot[r][c]).abs() < 1e-12);
            }
        }
        assert!((density(Energy::SymmetricDirichlet, j) - 4.0).abs() < 1e-12);
        assert!(density(Energy::Arap, j).abs() < 1e-20);
        // Mirrored: infinite symmetric Dirichlet energy.
        let mirrored = q.map(|a| [-a[0], a[1]]);
        assert!(density(Energy::SymmetricDirichlet, frames.jacobian(0, mirrored)).is_infinite());
    }

    /// The angle-free local step equals the construction from `svd2`'s angles.
    #[test]
    fn local_step_equals_its_construction_from_the_svd_angles() {
        let by_angles = |energy: Energy, j: [[f64; 2]; 2]| {
            let s = svd2(j);
            let w = match energy {
                Energy::Arap => [1.0, 1.0],
                Energy::SymmetricDirichlet => s.sigma.map(|x| {
                    let x = x.max(1e-8);
                    ((1.0 + x) * (1.0 + x * x) / (x * x * x)).sqrt()
                }),
            };
            let u = rotation(s.u_angle);
            let wm: [[f64; 2]; 2] = std::array::from_fn(|a| {
                std::array::from_fn(|b| u[a][0] * w[0] * u[b][0] + u[a][1] * w[1] * u[b][1])
            });
            (rotation(s.u_angle - s.v_angle), wm)
        };
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut cases = vec![
            [[1.0, 0.0], [0.0, 1.0]],
            [[2.0, 0.0], [0.0, 2.0]],
            [[0.3, -1.2], [1.2, 0.3]],
            [[1.0, 2.0], [3.0, -4.0]],
            [[1e-9, 0.0], [0.0, 3.0]],
            // q = 0: e = h = 0.
            [[1.0, 0.0], [0.0, -1.0]],
        ];
        cases.extend(
            (0..2000)
                .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| 2.0 * rng.symmetric()))),
        );
        for j in cases {
            for energy in [Energy::SymmetricDirichlet, Energy::Arap] {
                let (r, w) = local_step(energy, j);
                let (r0, w0) = by_angles(energy, j);
                let scale = w0.iter().flatten().fold(1.0f64, |m, x| m.max(x.abs()));
                for a in 0..2 {
                    for b in 0..2 {
                        assert!((r[a][b] - r0[a][b]).abs() < 1e-12, "R of {j:?}");
                        assert!((w[a][b] - w0[a][b]).abs() < 1e-12 * scale, "W of {j:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn local_step_weights_make_the_proxy_match_the_energy_curvature() {
        // At J = diag(σ, σ) the proxy weight² is (1+σ)(1+σ²)/σ³; at σ = 1 it is 4.
        let (r, w) = local_step(Energy::SymmetricDirichlet, [[1.0, 0.0], [0.0, 1.0]]);
        assert!((r[0][0] - 1.0).abs() < 1e-15 && r[0][1].abs() < 1e-15);
        assert!((w[0][0] - 2.0).abs() < 1e-6 && (w[1][1] - 2.0).abs() < 1e-6);
        let (_, w) = local_step(Energy::SymmetricDirichlet, [[2.0, 0.0], [0.0, 2.0]]);
        assert!((w[0][0] * w[0][0] - 3.0 * 5.0 / 8.0).abs() < 1e-12);
    }

    #[test]
    fn newton_step_matches_finite_differences_of_the_density() {
        let e = |j: [[f64; 2]; 2]| density(Energy::SymmetricDirichlet, j);
        let at = |j: [[f64; 2]; 2], a: usize, da: f64, b: usize, db: f64| {
            let mut m = j;
            m[a / 2][a % 2] += da;
            m[b / 2][b % 2] += db;
            e(m)
        };
        // Stretched (σ ≈ 1.8, 1.3: every eigenvalue positive, so nothing is clamped).
        let j = [[1.5, 0.4], [-0.3, 1.4]];
        let (grad, eig) = newton_step(j);
        let h = 1e-4;
        for a in 0..4 {
            let fd = (at(j, a, h, 0, 0.0) - at(j, a, -h, 0, 0.0)) / (2.0 * h);
            assert!((fd - grad[a / 2][a % 2]).abs() < 1e-6, "gradient {a}");
            for b in 0..4 {
                let fd = (at(j, a, h, b, h) - at(j, a, h, b, -h) - at(j, a, -h, b, h)
                    + at(j, a, -h, b, -h))
                    / (4.0 * h * h);
                let hess: f64 = eig
                    .iter()
                    .map(|(l, m)| l * m[a / 2][a % 2] * m[b / 2][b % 2])
                    .sum();
                assert!((fd - hess).abs() < 1e-4 * (1.0 + hess.abs()), "H[{a}][{b}]");
            }
        }
        // The eigenvectors are orthonormal (Frobenius inner product).
        for (k, (_, p)) in eig.iter().enumerate() {
            for (l, (_, q)) in eig.iter().enumerate() {
                let dot: f64 = (0..4).map(|a| p[a / 2][a % 2] * q[a / 2][a % 2]).sum();
                assert!((dot - if k == l { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // Compressed: the twist eigenvalue would be negative and is clamped.
        let (_, eig) = newton_step([[0.5, 0.0], [0.0, 0.4]]);
        assert!(eig.iter().all(|(l, _)| *l >= 0.0) && eig[3].0 == 0.0);
    }

    #[test]
    fn gradient_is_the_derivative_of_the_density() {
        let j = [[1.3, 0.4], [-0.2, 0.8]];
        for energy in [Energy::SymmetricDirichlet, Energy::Arap] {
            let (r, _) = local_step(energy, j);
            let g = density_gradient(energy, j, r);
            for a in 0..2 {
                for b in 0..2 {
                    let h = 1e-6;
                    let mut plus = j;
                    let mut minus = j;
                    plus[a][b] += h;
                    minus[a][b] -= h;
                    let fd = (density(energy, plus) - density(energy, minus)) / (2.0 * h);
                    assert!(
                        (fd - g[a][b]).abs() < 1e-6,
                        "{energy:?} ({a},{b}): {fd} against {}",
                        g[a][b]
                    );
                }
            }
        }
    }
}
