//! Helpers shared by the integration tests.
#![allow(dead_code, unused_imports)] // each test file uses its own subset

#[path = "../../../alof-io/tests/paths/mod.rs"]
mod paths;

/// The shared test corpus `../shared/meshes` beside the repository (see
/// `paths::shared_meshes`: the tests that need it are ignored where it is missing).
pub use paths::shared_meshes;

/// Relative error of the best similarity (rotation, uniform scale, translation; no
/// reflection) taking `a` to `b`: sqrt(Σ|s a + t − b|² / Σ|b − b̄|²), in complex arithmetic.
pub fn similarity_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let n = a.len() as f64;
    let ma = a
        .iter()
        .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
    let mb = b
        .iter()
        .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
    let (mut num_re, mut num_im, mut den) = (0.0, 0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        let (ar, ai) = (p[0] - ma[0], p[1] - ma[1]);
        let (br, bi) = (q[0] - mb[0], q[1] - mb[1]);
        // (b) · conj(a)
        num_re += br * ar + bi * ai;
        num_im += bi * ar - br * ai;
        den += ar * ar + ai * ai;
    }
    let (sr, si) = (num_re / den, num_im / den);
    let (mut err, mut norm) = (0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        let (ar, ai) = (p[0] - ma[0], p[1] - ma[1]);
        let (br, bi) = (q[0] - mb[0], q[1] - mb[1]);
        err += (sr * ar - si * ai - br).powi(2) + (sr * ai + si * ar - bi).powi(2);
        norm += br * br + bi * bi;
    }
    (err / norm).sqrt()
}
