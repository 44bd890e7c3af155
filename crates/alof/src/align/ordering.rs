//! A fill-reducing ordering for B: geometric nested dissection on the vertices' 3D positions.
//!
//! B couples every two vertices that share a 1-ring (Eq. 8), so its graph is the mesh's
//! distance-2 graph G². Nested dissection splits the vertex set by a plane through the median
//! of the longest bounding-box axis; the vertices of one side that have a G² neighbour on the
//! other form the separator, which is numbered after both halves, recursively. On a surface
//! mesh this is the ordering whose fill grows as N log N (George 1973), against AMD's larger
//! constant: the factor of B + δI is what dominates the pipeline at a million vertices.
//!
//! The result is postordered along its elimination tree, so that the supernodal factorization
//! sees each chain of the tree as contiguous columns.

use std::sync::atomic::{AtomicU32, Ordering as AtomicOrdering};

use faer::sparse::SparseColMat;

/// Subsets at or below this size are not split further; they are numbered along the axis of
/// their bounding box.
const LEAF: usize = 32;

/// Below this size the two halves are dissected on one thread.
const PARALLEL_ABOVE: usize = 20_000;

/// A permutation as faer wants it: `forward[new] = old`, `inverse[old] = new`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permutation {
    /// New position → original index.
    pub forward: Vec<u32>,
    /// Original index → new position.
    pub inverse: Vec<u32>,
}

/// The nested-dissection ordering of the symmetric matrix whose lower triangle is `a`, using
/// `points[i]` (any units) as the position of row/column `i`. `points.len()` must equal
/// `a.ncols()`.
pub fn nested_dissection(a: &SparseColMat<u32, f64>, points: &[[f64; 3]]) -> Permutation {
    let n = a.ncols();
    assert_eq!(points.len(), n, "one point per column");
    let col_ptr = a.symbolic().col_ptr();
    let row_idx = a.symbolic().row_idx();
    let graph = LowerGraph { col_ptr, row_idx };
    let labels: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let next_label = AtomicU32::new(1);
    let all: Vec<u32> = (0..n as u32).collect();
    let mut order = Vec::with_capacity(n);
    dissect(&graph, points, &labels, &next_label, all, &mut order);
    debug_assert_eq!(order.len(), n);
    postorder(&graph, order)
}

/// The lower triangle's pattern: column `c` lists rows `r ≥ c`.
struct LowerGraph<'a> {
    col_ptr: &'a [u32],
    row_idx: &'a [u32],
}

impl LowerGraph<'_> {
    fn column(&self, c: usize) -> &[u32] {
        &self.row_idx[self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize]
    }
}

/// Appends the nested-dissection order of `set` to `out`.
fn dissect(
    graph: &LowerGraph<'_>,
    points: &[[f64; 3]],
    labels: &[AtomicU32],
    next_label: &AtomicU32,
    mut set: Vec<u32>,
    out: &mut Vec<u32>,
) {
    let axis = longest_axis(points, &set);
    if set.len() <= LEAF {
        set.sort_unstable_by(|&a, &b| key(points, a, axis).total_cmp(&key(points, b, axis)));
        out.extend_from_slice(&set);
        return;
    }
    let mid = set.len() / 2;
    set.select_nth_unstable_by(mid, |&a, &b| {
        key(points, a, axis).total_cmp(&key(points, b, axis))
    });
    // Four labels per split: the two sides, and each side's vertices next to the other side
    // (candidates). Every edge {r, c} inside the set is stored once, in column min(r, c).
    let base = next_label.fetch_add(4, AtomicOrdering::Relaxed);
    let side_of = |l: u32| -> Option<u32> { (l >= base && l < base + 4).then(|| (l - base) % 2) };
    for (k, &v) in set.iter().enumerate() {
        let l = if k < mid { base } else { base + 1 };
        labels[v as usize].store(l, AtomicOrdering::Relaxed);
    }
    let mut candidates = [0usize; 2];
    for &c in &set {
        let mut lc = labels[c as usize].load(AtomicOrdering::Relaxed);
        let sc = side_of(lc).expect("a vertex of the set");
        for &r in graph.column(c as usize) {
            let lr = labels[r as usize].load(AtomicOrdering::Relaxed);
            let Some(sr) = side_of(lr) else { continue };
            if sr == sc {
                continue;
            }
            if lc < base + 2 {
                lc = base + 2 + sc;
                labels[c as usize].store(lc, AtomicOrdering::Relaxed);
                candidates[sc as usize] += 1;
            }
            if lr < base + 2 {
                labels[r as usize].store(base + 2 + sr, AtomicOrdering::Relaxed);
                candidates[sr as usize] += 1;
            }
        }
    }
    // The smaller candidate set is the separator; the other side's candidates stay on it.
    let sep_side = if candidates[0] <= candidates[1] { 0 } else { 1 };
    let mut low = Vec::with_capacity(mid);
    let mut high = Vec::with_capacity(set.len() - mid);
    let mut sep = Vec::new();
    for &v in &set {
        let l = labels[v as usize].load(AtomicOrdering::Relaxed);
        let side = (l - base) % 2;
        if l >= base + 2 && side == sep_side {
            sep.push(v);
        } else if side == 0 {
            low.push(v);
        } else {
            high.push(v);
        }
    }
    drop(set);
    if low.is_empty() || high.is_empty() {
        // One side is empty: every vertex of it had a G² neighbour across the cut and became
        // a separator candidate (a strip narrower than two rings), or all points share the
        // cut position. Splitting further gains nothing: number the rest along the axis.
        let mut rest = low;
        rest.extend(high);
        rest.extend(sep);
        rest.sort_unstable_by(|&a, &b| key(points, a, axis).total_cmp(&key(points, b, axis)));
        out.extend_from_slice(&rest);
        return;
    }
    let (n_low, n_high) = (low.len(), high.len());
    if n_low + n_high > PARALLEL_ABOVE {
        let mut out_high = Vec::with_capacity(n_high);
        rayon::join(
            || dissect(graph, points, labels, next_label, low, out),
            || dissect(graph, points, labels, next_label, high, &mut out_high),
        );
        out.extend_from_slice(&out_high);
    } else {
        dissect(graph, points, labels, next_label, low, out);
        dissect(graph, points, labels, next_label, high, out);
    }
    let sep_axis = longest_axis(points, &sep);
    sep.sort_unstable_by(|&a, &b| key(points, a, sep_axis).total_cmp(&key(points, b, sep_axis)));
    out.extend_from_slice(&sep);
}

/// Coordinate `axis` of vertex `v`.
fn key(points: &[[f64; 3]], v: u32, axis: usize) -> f64 {
    points[v as usize][axis]
}

/// The coordinate axis (0, 1, 2) along which the points of `set` spread most (of their
/// bounding box). The covariance's principal axis does not give less fill consistently
/// (measurements: docs/method.md, "The factor's ordering").
fn longest_axis(points: &[[f64; 3]], set: &[u32]) -> usize {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &v in set {
        let p = points[v as usize];
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let mut axis = 0;
    for d in 1..3 {
        if hi[d] - lo[d] > hi[axis] - lo[axis] {
            axis = d;
        }
    }
    axis
}

/// Reorders `order` (new → old) by a postorder of the elimination tree of the permuted matrix,
/// which leaves the fill unchanged and makes every chain of the tree contiguous.
fn postorder(graph: &LowerGraph<'_>, order: Vec<u32>) -> Permutation {
    let n = order.len();
    let mut inverse = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        inverse[old as usize] = new as u32;
    }
    // Upper pattern of the permuted matrix by columns: for new column k, the rows i < k.
    let mut count = vec![0u32; n + 1];
    for c in 0..n {
        let nc = inverse[c];
        for &r in graph.column(c) {
            let nr = inverse[r as usize];
            if nr != nc {
                count[nr.max(nc) as usize + 1] += 1;
            }
        }
    }
    for k in 0..n {
        count[k + 1] += count[k];
    }
    let mut fill = count.clone();
    let mut rows = vec![0u32; count[n] as usize];
    for c in 0..n {
        let nc = inverse[c];
        for &r in graph.column(c) {
            let nr = inverse[r as usize];
            if nr != nc {
                let (hi, lo) = (nr.max(nc) as usize, nr.min(nc));
                rows[fill[hi] as usize] = lo;
                fill[hi] += 1;
            }
        }
    }
    drop(fill);
    // Liu's elimination-tree algorithm with path compression.
    const NONE: u32 = u32::MAX;
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &i in &rows[count[k] as usize..count[k + 1] as usize] {
            let mut j = i as usize;
            while ancestor[j] != NONE && ancestor[j] != k as u32 {
                let next = ancestor[j] as usize;
                ancestor[j] = k as u32;
                j = next;
            }
            if ancestor[j] == NONE {
                ancestor[j] = k as u32;
                parent[j] = k as u32;
            }
        }
    }
    drop(rows);
    drop(ancestor);
    // Children lists (ascending), then an iterative depth-first postorder from each root.
    let mut child_count = vec![0u32; n + 1];
    for &p in &parent {
        if p != NONE {
            child_count[p as usize + 1] += 1;
        }
    }
    for k in 0..n {
        child_count[k + 1] += child_count[k];
    }
    let mut next = child_count.clone();
    let mut children = vec![0u32; child_count[n] as usize];
    for (k, &p) in parent.iter().enumerate() {
        if p != NONE {
            children[next[p as usize] as usize] = k as u32;
            next[p as usize] += 1;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack: Vec<(u32, u32)> = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push((root as u32, child_count[root]));
        while let Some(&mut (node, ref mut cursor)) = stack.last_mut() {
            if *cursor < child_count[node as usize + 1] {
                let c = children[*cursor as usize];
                *cursor += 1;
                stack.push((c, child_count[c as usize]));
            } else {
                post.push(node);
                stack.pop();
            }
        }
    }
    debug_assert_eq!(post.len(), n);
    let forward: Vec<u32> = post.iter().map(|&k| order[k as usize]).collect();
    for (new, &old) in forward.iter().enumerate() {
        inverse[old as usize] = new as u32;
    }
    Permutation { forward, inverse }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::assemble::assemble;
    use crate::align::factor::{BEST_OF_BOTH_FROM, Factor, FillOrdering, OrderingKind, Symbolic};
    use crate::align::patch::Patches;
    use crate::align::sparse::{diagonal_positions, mean_diagonal, symmetric_matvec};
    use crate::mesh::{Topology, TriMesh};
    use crate::shapes::{bumpy_disk_with_holes, grid, spherical_cap};
    use faer::{Mat, Par};

    /// B + 1e-8·mean(diag B)·I of `mesh`: positive definite, B's pattern.
    fn shifted_b(mesh: &TriMesh) -> SparseColMat<u32, f64> {
        let topo = Topology::build(mesh).unwrap();
        let mut b = assemble(&Patches::build(mesh, &topo), &topo);
        let d = 1e-8 * mean_diagonal(&b);
        for k in diagonal_positions(&b) {
            b.val_mut()[k] += d;
        }
        b
    }

    fn assert_permutation(p: &Permutation, n: usize) {
        assert_eq!(p.forward.len(), n);
        assert_eq!(p.inverse.len(), n);
        let mut seen = vec![false; n];
        for (new, &old) in p.forward.iter().enumerate() {
            assert!(!seen[old as usize], "{old} appears twice");
            seen[old as usize] = true;
            assert_eq!(p.inverse[old as usize] as usize, new);
        }
    }

    #[test]
    fn is_a_permutation_on_meshes_of_every_shape() {
        for mesh in [
            grid(1, 1, 1.0, 1.0),
            grid(40, 3, 1.0, 0.1),
            bumpy_disk_with_holes(3_000, 3, 5),
            spherical_cap(1.0, 2.5, 30),
        ] {
            let b = shifted_b(&mesh);
            let p = nested_dissection(&b, &mesh.positions);
            assert_permutation(&p, mesh.positions.len());
        }
        // All points on one spot: nothing can be split, still a permutation.
        let mut flat = grid(12, 12, 1.0, 1.0);
        let b = shifted_b(&flat);
        flat.positions.iter_mut().for_each(|p| *p = [0.5; 3]);
        assert_permutation(&nested_dissection(&b, &flat.positions), 169);
    }

    #[test]
    fn postorder_leaves_every_subtree_contiguous() {
        // In a postorder every column's parent comes after it, and a column's subtree ends at
        // the column: the etree of the permuted pattern must satisfy parent(k) > k, with the
        // columns of each subtree forming the range that ends at its root.
        let mesh = bumpy_disk_with_holes(4_000, 2, 9);
        let b = shifted_b(&mesh);
        let p = nested_dissection(&b, &mesh.positions);
        let n = p.forward.len();
        let g = LowerGraph {
            col_ptr: b.symbolic().col_ptr(),
            row_idx: b.symbolic().row_idx(),
        };
        // Recompute the elimination tree of the permuted pattern (Liu, no compression: small).
        let mut upper: Vec<Vec<usize>> = vec![Vec::new(); n];
        for c in 0..n {
            for &r in g.column(c) {
                let (nr, nc) = (p.inverse[r as usize] as usize, p.inverse[c] as usize);
                if nr != nc {
                    upper[nr.max(nc)].push(nr.min(nc));
                }
            }
        }
        let mut parent = vec![usize::MAX; n];
        let mut ancestor = vec![usize::MAX; n];
        for (k, rows) in upper.iter().enumerate() {
            for &i in rows {
                let mut j = i;
                while ancestor[j] != usize::MAX && ancestor[j] != k {
                    let next = ancestor[j];
                    ancestor[j] = k;
                    j = next;
                }
                if ancestor[j] == usize::MAX {
                    ancestor[j] = k;
                    parent[j] = k;
                }
            }
        }
        let mut first = (0..n).collect::<Vec<_>>();
        for k in 0..n {
            assert!(parent[k] == usize::MAX || parent[k] > k);
            if parent[k] != usize::MAX {
                first[parent[k]] = first[parent[k]].min(first[k]);
            }
        }
        // Subtree of k = [first[k], k]; contiguity: every column in it descends from k.
        for (k, &start) in first.iter().enumerate() {
            for j in start..k {
                let mut a = j;
                while a < k {
                    a = parent[a];
                }
                assert_eq!(
                    a, k,
                    "column {j} lies in the range of {k}'s subtree but not in it"
                );
            }
        }
    }

    #[test]
    fn halves_the_factorization_work_on_a_large_flat_disk_and_solves_exactly() {
        let mesh = bumpy_disk_with_holes(BEST_OF_BOTH_FROM + 10_000, 3, 7);
        let b = shifted_b(&mesh);
        let amd = Symbolic::analyze_with(&b, FillOrdering::Amd).unwrap();
        let nd =
            Symbolic::analyze_with(&b, FillOrdering::NestedDissection(&mesh.positions)).unwrap();
        let best = Symbolic::analyze_with(&b, FillOrdering::Best(&mesh.positions)).unwrap();
        assert_eq!(amd.ordering(), OrderingKind::Amd);
        assert_eq!(nd.ordering(), OrderingKind::NestedDissection);
        // Nested dissection needs well below AMD's flops on a flat disk of this size
        // (measurements: docs/method.md, "The factor's ordering").
        assert!(
            nd.factor_flops() < 0.8 * amd.factor_flops(),
            "nested dissection {:.3e} flops, AMD {:.3e}",
            nd.factor_flops(),
            amd.factor_flops()
        );
        assert_eq!(best.ordering(), OrderingKind::NestedDissection);
        // The factor solves the system whatever the ordering.
        let n = b.ncols();
        let x: Vec<f64> = (0..n).map(|i| ((i * 37) % 101) as f64 / 101.0).collect();
        let mut bx = vec![0.0; n];
        symmetric_matvec(&b, &x, &mut bx);
        let factor = Factor::new(&nd, &b, Par::Seq).unwrap();
        let mut rhs = Mat::<f64>::from_fn(n, 1, |i, _| bx[i]);
        factor.solve_in_place(rhs.as_mut());
        let err = (0..n)
            .map(|i| (rhs[(i, 0)] - x[i]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "max error {err:.3e}");
    }

    #[test]
    fn best_keeps_amd_where_it_is_cheaper_and_on_small_meshes() {
        // A closed-up sphere-like cap: curved, where the plane cuts are long.
        let cap = spherical_cap(1.0, 2.8, 140);
        assert!(
            cap.positions.len() >= BEST_OF_BOTH_FROM,
            "{}",
            cap.positions.len()
        );
        let b = shifted_b(&cap);
        let amd = Symbolic::analyze_with(&b, FillOrdering::Amd).unwrap();
        let nd =
            Symbolic::analyze_with(&b, FillOrdering::NestedDissection(&cap.positions)).unwrap();
        let best = Symbolic::analyze_with(&b, FillOrdering::Best(&cap.positions)).unwrap();
        let min = amd.factor_flops().min(nd.factor_flops());
        assert_eq!(best.factor_flops(), min);
        let small = grid(30, 30, 1.0, 1.0);
        let b = shifted_b(&small);
        let s = Symbolic::analyze_with(&b, FillOrdering::Best(&small.positions)).unwrap();
        assert_eq!(s.ordering(), OrderingKind::Amd);
        // A point count that does not match is an error, not a panic.
        assert!(Symbolic::analyze_with(&b, FillOrdering::Best(&small.positions[1..])).is_err());
    }
}
