//! A symmetric matrix stored in full (both triangles) compressed rows, and blocks of vectors
//! stored row-major, for the products of the multilevel eigensolver.
//!
//! The direct path stores B as its lower triangle only ([`crate::align::assemble`]); a
//! product with that form scatters into the rows of other columns and cannot be split over
//! threads without private accumulators. The full form costs twice the values (its size at 1M
//! vertices: docs/method.md, "The eigen solver") and gives a row-parallel, deterministic
//! product.

use rayon::prelude::*;

use crate::align::sparse::Csr;

/// Rows per parallel task in the products below.
pub(crate) const ROW_CHUNK: usize = 4096;

/// The sum of per-chunk partial sums, added in chunk order: the same whatever the thread
/// timing (a rayon `reduce` or `sum` adds in an order that depends on work stealing).
pub(crate) fn ordered_sum(partial: &[Vec<f64>], m: usize) -> Vec<f64> {
    let mut total = vec![0.0; m];
    for p in partial {
        total.iter_mut().zip(p).for_each(|(a, b)| *a += b);
    }
    total
}

/// `m` vectors of length `n`, row-major: entry (i, c) at `data[i * m + c]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Block {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) data: Vec<f64>,
}

impl Block {
    pub(crate) fn zeros(n: usize, m: usize) -> Block {
        Block {
            n,
            m,
            data: vec![0.0; n * m],
        }
    }

    pub(crate) fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.m..(i + 1) * self.m]
    }

    /// Column `c` as its own vector.
    pub(crate) fn column(&self, c: usize) -> Vec<f64> {
        (0..self.n).map(|i| self.data[i * self.m + c]).collect()
    }

    /// Removes every column's mean (projection onto 𝟏⊥).
    pub(crate) fn deflate_constant(&mut self) {
        self.deflate_constant_weighted(None);
    }

    /// Removes every column's component along 𝟏 in the inner product weighted by `mass`
    /// (x ← x − 𝟏 (mᵀx)/(mᵀ𝟏)); Euclidean (the mean) without weights.
    pub(crate) fn deflate_constant_weighted(&mut self, mass: Option<&[f64]>) {
        let m = self.m;
        let total: f64 = mass.map_or(self.n as f64, |w| w.iter().sum());
        let sums = self
            .data
            .par_chunks(ROW_CHUNK * m)
            .enumerate()
            .map(|(chunk, rows)| {
                let mut s = vec![0.0; m];
                for (r, row) in rows.chunks_exact(m).enumerate() {
                    let wi = mass.map_or(1.0, |w| w[chunk * ROW_CHUNK + r]);
                    s.iter_mut().zip(row).for_each(|(a, b)| *a += wi * b);
                }
                s
            })
            .collect::<Vec<_>>();
        let sums = ordered_sum(&sums, m);
        let means: Vec<f64> = sums.iter().map(|s| s / total).collect();
        self.data.par_chunks_mut(ROW_CHUNK * m).for_each(|chunk| {
            for row in chunk.chunks_exact_mut(m) {
                row.iter_mut().zip(&means).for_each(|(a, b)| *a -= b);
            }
        });
    }

    /// The m×m Gram matrix Aᵀ B (row-major), summed over row chunks in a fixed order.
    pub(crate) fn gram(a: &Block, b: &Block) -> Vec<f64> {
        assert_eq!(a.n, b.n);
        let (ma, mb) = (a.m, b.m);
        let partial: Vec<Vec<f64>> = a
            .data
            .par_chunks(ROW_CHUNK * ma)
            .zip(b.data.par_chunks(ROW_CHUNK * mb))
            .map(|(ca, cb)| {
                let mut g = vec![0.0; ma * mb];
                for (ra, rb) in ca.chunks_exact(ma).zip(cb.chunks_exact(mb)) {
                    for (p, &x) in ra.iter().enumerate() {
                        let gp = &mut g[p * mb..(p + 1) * mb];
                        gp.iter_mut().zip(rb).for_each(|(g, &y)| *g += x * y);
                    }
                }
                g
            })
            .collect();
        let mut g = vec![0.0; ma * mb];
        for p in &partial {
            g.iter_mut().zip(p).for_each(|(a, b)| *a += b);
        }
        g
    }

    /// self += alpha · other.
    pub(crate) fn axpy(&mut self, alpha: f64, other: &Block) {
        self.data
            .par_chunks_mut(ROW_CHUNK)
            .zip(other.data.par_chunks(ROW_CHUNK))
            .for_each(|(a, b)| a.iter_mut().zip(b).for_each(|(x, y)| *x += alpha * y));
    }
}

impl Csr {
    /// Y = A X for a block X (at most [`MAX_BLOCK`] columns).
    pub(crate) fn apply(&self, x: &Block) -> Block {
        let mut y = Block::zeros(x.n, x.m);
        self.apply_into(x, &mut y);
        y
    }

    /// y = A x, overwriting `y` (same shape as `x`).
    pub(crate) fn apply_into(&self, x: &Block, y: &mut Block) {
        match x.m {
            1 => self.apply_m::<1>(&x.data, &mut y.data),
            2 => self.apply_m::<2>(&x.data, &mut y.data),
            3 => self.apply_m::<3>(&x.data, &mut y.data),
            4 => self.apply_m::<4>(&x.data, &mut y.data),
            m => panic!("block of {m} columns: at most {MAX_BLOCK}"),
        }
    }

    /// Σ_j a_ij x_j for one row, M columns at once.
    #[inline]
    pub(crate) fn row_product<const M: usize>(&self, i: usize, x: &[f64]) -> [f64; M] {
        let mut acc = [0.0; M];
        for k in self.ptr[i]..self.ptr[i + 1] {
            let (j, v) = (self.idx[k] as usize, self.val[k]);
            let xj = &x[j * M..j * M + M];
            for c in 0..M {
                acc[c] += v * xj[c];
            }
        }
        acc
    }

    fn apply_m<const M: usize>(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(ROW_CHUNK * M)
            .enumerate()
            .for_each(|(chunk, out)| {
                let start = chunk * ROW_CHUNK;
                for (r, yr) in out.chunks_exact_mut(M).enumerate() {
                    yr.copy_from_slice(&self.row_product::<M>(start + r, x));
                }
            });
    }

    /// out = b − A x, overwriting `out`.
    pub(crate) fn residual_into(&self, b: &Block, x: &Block, out: &mut Block) {
        fn go<const M: usize>(a: &Csr, b: &[f64], x: &[f64], out: &mut [f64]) {
            out.par_chunks_mut(ROW_CHUNK * M)
                .zip(b.par_chunks(ROW_CHUNK * M))
                .enumerate()
                .for_each(|(chunk, (o, bc))| {
                    let start = chunk * ROW_CHUNK;
                    for (r, (or, br)) in o.chunks_exact_mut(M).zip(bc.chunks_exact(M)).enumerate() {
                        let ax = a.row_product::<M>(start + r, x);
                        for c in 0..M {
                            or[c] = br[c] - ax[c];
                        }
                    }
                });
        }
        match x.m {
            1 => go::<1>(self, &b.data, &x.data, &mut out.data),
            2 => go::<2>(self, &b.data, &x.data, &mut out.data),
            3 => go::<3>(self, &b.data, &x.data, &mut out.data),
            4 => go::<4>(self, &b.data, &x.data, &mut out.data),
            m => panic!("block of {m} columns: at most {MAX_BLOCK}"),
        }
    }
}

/// The widest block the sparse products take.
pub(crate) const MAX_BLOCK: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::assemble::assemble;
    use crate::align::patch::Patches;
    use crate::align::sparse::symmetric_matvec;
    use crate::mesh::Topology;
    use crate::shapes::spherical_cap;

    #[test]
    fn full_rows_multiply_like_the_lower_triangle_and_convert_back() {
        let mesh = spherical_cap(1.0, 1.0, 12);
        let topo = Topology::build(&mesh).unwrap();
        let b = assemble(&Patches::build(&mesh, &topo), &topo);
        let full = Csr::from_lower(&b);
        let n = b.ncols();
        assert_eq!(full.nnz(), 2 * b.val().len() - n);
        let x = Block {
            n,
            m: 2,
            data: (0..2 * n)
                .map(|k| ((k * 7919) % 101) as f64 - 50.0)
                .collect(),
        };
        let y = full.apply(&x);
        for c in 0..2 {
            let mut want = vec![0.0; n];
            symmetric_matvec(&b, &x.column(c), &mut want);
            let got = y.column(c);
            for (a, b) in got.iter().zip(&want) {
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
        let back = full.to_lower();
        assert_eq!(back.symbolic().col_ptr(), b.symbolic().col_ptr());
        assert_eq!(back.symbolic().row_idx(), b.symbolic().row_idx());
        assert_eq!(back.val(), b.val());
        for i in 0..n {
            let row = &full.idx[full.ptr[i]..full.ptr[i + 1]];
            assert!(row.windows(2).all(|w| w[0] < w[1]), "row {i} sorted");
        }
    }
}
