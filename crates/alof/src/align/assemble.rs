//! Assembly of the alignment matrix B = Σ_i ω_i S_i W_i W_iᵀ S_iᵀ (Eq. 8) in CSC form.
//!
//! Vertex j lies in patch i exactly when i = j or i is a ring neighbour of j, so column j of B
//! gathers the columns of the local matrices of the patches {j} ∪ ring(j): its rows are the
//! vertices within graph distance 2 of j. Each column is built on its own — gather its
//! (row, value) pairs, sort the few dozen of them, merge equal rows — in parallel over blocks of
//! columns, then the blocks are concatenated. There is no global triplet sort.
//!
//! Only the lower triangle (rows ≥ column) is stored: B is symmetric, faer's Cholesky reads
//! one triangle, and the upper half would cost its memory again in B and in the permuted copy
//! the factorization makes of its input (sizes: docs/method.md, "The eigen solver").

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use crate::align::patch::Patches;
use crate::align::sparse::Csr;
use crate::mesh::Topology;

struct Block {
    counts: Vec<u32>,
    rows: Vec<u32>,
    vals: Vec<f64>,
}

/// Assembles the lower triangle of B (N×N; rows ≥ column, sorted within each column; every
/// diagonal entry stored).
pub fn assemble(patches: &Patches, topo: &Topology) -> SparseColMat<u32, f64> {
    let n = patches.len();
    let (col_ptr, row_idx, values) = assemble_columns(patches, topo, true);
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, values)
}

/// Assembles all of B (both triangles) in compressed rows, for the multilevel solve: B is
/// symmetric, so its columns, built exactly as in [`assemble`], are its rows.
pub fn assemble_full(patches: &Patches, topo: &Topology) -> Csr {
    let (ptr, idx, val) = assemble_columns(patches, topo, false);
    Csr {
        ptr: ptr.into_iter().map(|p| p as usize).collect(),
        idx,
        val,
    }
}

type Columns = (Vec<u32>, Vec<u32>, Vec<f64>);

fn assemble_columns(patches: &Patches, topo: &Topology, lower_only: bool) -> Columns {
    let n = patches.len();
    const CHUNK: usize = 1024;
    let blocks: Vec<Block> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let range = c * CHUNK..((c + 1) * CHUNK).min(n);
            let mut block = Block {
                counts: Vec::with_capacity(range.len()),
                rows: Vec::with_capacity(range.len() * if lower_only { 12 } else { 24 }),
                vals: Vec::with_capacity(range.len() * if lower_only { 12 } else { 24 }),
            };
            let mut pairs: Vec<(u32, u32, f64)> = Vec::with_capacity(64);
            for j in range {
                pairs.clear();
                let mut add_patch = |i: usize| {
                    let verts = patches.vertices(i);
                    let a = verts
                        .iter()
                        .position(|&v| v as usize == j)
                        .expect("j in patch i");
                    for (b, &row) in verts.iter().enumerate() {
                        if !lower_only || row as usize >= j {
                            let seq = pairs.len() as u32;
                            pairs.push((row, seq, patches.entry(i, b, a)));
                        }
                    }
                };
                add_patch(j);
                for &i in topo.ring(j) {
                    add_patch(i as usize);
                }
                // Equal rows keep their patch order (the sequence number breaks ties), so the
                // lower triangle sums the same numbers in the same order with and without the
                // upper one: `assemble` and `assemble_full` give bit-equal entries.
                pairs.sort_unstable_by_key(|p| (p.0, p.1));
                let before = block.rows.len();
                for &(row, _, val) in &pairs {
                    if block.rows.len() > before && *block.rows.last().expect("non-empty") == row {
                        *block.vals.last_mut().expect("non-empty") += val;
                    } else {
                        block.rows.push(row);
                        block.vals.push(val);
                    }
                }
                block.counts.push((block.rows.len() - before) as u32);
            }
            block
        })
        .collect();
    let nnz: usize = blocks.iter().map(|b| b.rows.len()).sum();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(nnz);
    let mut values = Vec::with_capacity(nnz);
    col_ptr.push(0u32);
    for b in blocks {
        for c in b.counts {
            let last = *col_ptr.last().expect("non-empty");
            col_ptr.push(last + c);
        }
        row_idx.extend(b.rows);
        values.extend(b.vals);
    }
    (col_ptr, row_idx, values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::sparse::{mean_diagonal, symmetric_matvec, symmetric_to_dense};
    use crate::mesh::TriMesh;
    use crate::rng::SplitMix64;
    use crate::shapes::{cone_patch, flat_irregular, spherical_cap};

    fn build(mesh: &TriMesh) -> (Patches, Topology, SparseColMat<u32, f64>) {
        let topo = Topology::build(mesh).unwrap();
        let patches = Patches::build(mesh, &topo);
        let b = assemble(&patches, &topo);
        (patches, topo, b)
    }

    /// ‖(X − x_0 𝟏ᵀ) − L Q‖²_F minimised over L by the normal equations (independent of the
    /// closed form used in assembly).
    fn patch_residual(x: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
        let y: Vec<[f64; 2]> = x.iter().map(|p| [p[0] - x[0][0], p[1] - x[0][1]]).collect();
        let (mut qq, mut yq) = ([[0.0; 2]; 2], [[0.0; 2]; 2]);
        for (yp, qp) in y.iter().zip(q) {
            for r in 0..2 {
                for c in 0..2 {
                    qq[r][c] += qp[r] * qp[c];
                    yq[r][c] += yp[r] * qp[c];
                }
            }
        }
        let det = qq[0][0] * qq[1][1] - qq[0][1] * qq[1][0];
        let inv = [
            [qq[1][1] / det, -qq[0][1] / det],
            [-qq[1][0] / det, qq[0][0] / det],
        ];
        let l = |r: usize, c: usize| yq[r][0] * inv[0][c] + yq[r][1] * inv[1][c];
        y.iter()
            .zip(q)
            .map(|(yp, qp)| {
                (0..2)
                    .map(|r| (yp[r] - l(r, 0) * qp[0] - l(r, 1) * qp[1]).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    #[test]
    fn energy_identity_holds_on_a_random_map() {
        // Σ_i ω_i ‖T S_i W_i‖²_F (computed patch by patch by least squares) = tr(T B Tᵀ).
        let mesh = spherical_cap(1.0, 1.2, 8);
        let (patches, _, b) = build(&mesh);
        let mut rng = SplitMix64::new(7);
        let t: Vec<[f64; 2]> = (0..mesh.n_vertices())
            .map(|_| [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)])
            .collect();
        let mut direct = 0.0;
        for i in 0..patches.len() {
            let x: Vec<[f64; 2]> = patches.vertices(i).iter().map(|&v| t[v as usize]).collect();
            direct += patches.weight(i) * patch_residual(&x, patches.local_coords(i));
        }
        let mut quad = 0.0;
        for c in 0..2 {
            let x: Vec<f64> = t.iter().map(|p| p[c]).collect();
            let mut bx = vec![0.0; x.len()];
            symmetric_matvec(&b, &x, &mut bx);
            quad += x.iter().zip(&bx).map(|(a, b)| a * b).sum::<f64>();
        }
        assert!(
            (direct - quad).abs() <= 1e-10 * direct,
            "{direct} vs {quad}"
        );
    }

    #[test]
    fn b_equals_the_sum_of_local_matrices_is_psd_and_kills_constants() {
        let mesh = spherical_cap(1.0, 1.0, 5);
        let (patches, _, b) = build(&mesh);
        let n = mesh.n_vertices();
        // Only the lower triangle is stored.
        let col_ptr = b.symbolic().col_ptr();
        for j in 0..n {
            for &i in &b.symbolic().row_idx()[col_ptr[j] as usize..col_ptr[j + 1] as usize] {
                assert!(i as usize >= j);
            }
        }
        // Dense Σ_i S_i (ω_i W_i W_iᵀ) S_iᵀ, scattered patch by patch, both triangles.
        let mut full = faer::Mat::<f64>::zeros(n, n);
        for i in 0..patches.len() {
            let verts = patches.vertices(i);
            let m = patches.local_matrix(i);
            let k = verts.len();
            for a in 0..k {
                for c in 0..k {
                    full[(verts[a] as usize, verts[c] as usize)] += m[a * k + c];
                }
            }
        }
        let d = symmetric_to_dense(&b);
        let scale = mean_diagonal(&b);
        for i in 0..n {
            let row_sum: f64 = (0..n).map(|j| d[(i, j)]).sum();
            assert!(row_sum.abs() < 1e-12 * scale, "row {i}: B·1 = {row_sum}");
            for j in 0..n {
                assert!(
                    (d[(i, j)] - full[(i, j)]).abs() <= 1e-14 * scale,
                    "({i}, {j})"
                );
                assert!((full[(i, j)] - full[(j, i)]).abs() <= 1e-14 * scale);
            }
        }
        // The matvec from the lower triangle is the dense product.
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut y = vec![0.0; n];
        symmetric_matvec(&b, &x, &mut y);
        for i in 0..n {
            let yi: f64 = (0..n).map(|j| full[(i, j)] * x[j]).sum();
            assert!((y[i] - yi).abs() <= 1e-12 * scale);
        }
        let ev = d.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        assert!(ev[0] > -1e-12 * scale, "smallest eigenvalue {}", ev[0]);
        // Curved: only the constants are null.
        assert!(ev[1] > 1e-6 * scale, "λ2 = {}", ev[1]);
    }

    #[test]
    fn flat_and_developable_coordinates_are_in_the_null_space() {
        let flat = flat_irregular(12, 9, 0, 3);
        let (_, _, b) = build(&flat);
        let scale = mean_diagonal(&b);
        for c in 0..2 {
            let x: Vec<f64> = flat.positions.iter().map(|p| p[c]).collect();
            let mut bx = vec![0.0; x.len()];
            symmetric_matvec(&b, &x, &mut bx);
            let norm = bx.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(norm < 1e-12 * scale, "B x_{c} = {norm}");
        }
        // A cone sector is developable: its development is null too.
        let cone = cone_patch(1.0, 0.4, 2.0, 1.2, 12, 6);
        let (_, _, b) = build(&cone);
        let d = symmetric_to_dense(&b);
        let ev = d.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        let scale = mean_diagonal(&b);
        assert!(
            ev[2].abs() < 1e-10 * scale,
            "third eigenvalue {} (scale {scale})",
            ev[2]
        );
        assert!(ev[3] > 1e-8 * scale);
    }
}
