//! Merging an atlas's charts after the splits: two adjacent charts of one component become
//! one where the union's refined map passes both stretch bounds (the test itself is
//! `Charter::merged` in `atlas/charts.rs`; this module holds the order and the bookkeeping).
//!
//! The splits are made top-down, each on one part, so two pieces that two different splits
//! separated (a piece peeled off early and its neighbour several levels later, or the slivers
//! of an L∞ split) may well fit together under the bounds. Candidates are the pairs of
//! adjacent charts, longest shared seam (3D length) first, ties by chart numbers. A pair is
//! merged when their union
//! - has a boundary and no handle (a disk with holes), and its normals agree at least
//!   [`super::charts::MIN_NORMAL_AGREEMENT`];
//! - has at most [`MAX_MERGED_TRIANGLES`] triangles;
//! - has a paper map (§3, aspect-corrected, not refined) whose L² excess, L² − 1, is at most
//!   [`PAPER_EXCESS_FACTOR`] times the bound's (a cheap test before the refinement; flips and
//!   overlaps are allowed, the refinement starts over from a Tutte map then);
//! - and its final map (the seam policy's flattening with the refinement on, as every chart
//!   gets) is one chart that passes both bounds, L² ≤ `max_stretch` and L∞ ≤
//!   `max_stretch_inf`, with no flip, zero-area triangle or overlap.
//!
//! Pairs are tested [`MERGE_BATCH`] at a time, in parallel, each batch the next candidates
//! in that order whose charts are disjoint. The merged chart takes the lower number of the two
//! and its pairs with the two charts' other neighbours become candidates (their shared lengths
//! summed). A pair that fails is not tried again unless one side has grown since. At most [`MAX_ATTEMPTS_PER_CHART`] ×
//! (charts at the start) pairs are tried; each success removes a chart, so the loop ends.
//! The order is fixed, so the result is deterministic.

use std::collections::{BTreeMap, BinaryHeap};

use rayon::prelude::*;

use crate::cut::graph::{EdgeGraph, NONE};
use crate::mesh::TriMesh;
use crate::pipeline::{Part, Piece, Timings};

/// A union with more triangles is not tried (a part that large whose paper map fails is split
/// without the refined test, `MAX_REFINED_TEST_TRIANGLES` in `atlas/charts.rs`).
pub const MAX_MERGED_TRIANGLES: usize = 20_000;

/// A union whose paper map's L² excess (L² − 1) is more than this many times the bound's (L²
/// above 4 at the default 1.03; mostly folded maps, L² = ∞) is not refined to be tested. At 3
/// (until session 15) it kept unions that the refinement brings within the bounds from being
/// tried (`42400-IDGH.stl`: 45 charts and seams 452 at 3, 34 and 356 at 100); without it,
/// `motorBike.obj.gz` took 31 s instead of 20 s (102 charts instead of 129).
pub const PAPER_EXCESS_FACTOR: f64 = 100.0;

/// Pairs tested at once (in parallel), on disjoint charts: a constant, not the thread count,
/// so that the merges do not depend on the machine.
pub const MERGE_BATCH: usize = 4;

/// Pairs tried per chart at the start, at most (the bound of the merge loop).
pub const MAX_ATTEMPTS_PER_CHART: usize = 4;

/// A candidate pair: shared seam length, then the lower and the higher chart number, with the
/// generations of both (a pair is stale once either chart has changed).
#[derive(Clone, Copy, PartialEq)]
struct Candidate {
    length: f64,
    a: usize,
    b: usize,
    generation: (u32, u32),
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // The longest seam first; then the lowest chart numbers.
        self.length
            .total_cmp(&other.length)
            .then(other.a.cmp(&self.a))
            .then(other.b.cmp(&self.b))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// Merges the charts `pieces` of one component (`mesh`, whose vertex and triangle numbers the
/// pieces carry) as the module documentation says, `merged` testing a union (its triangles,
/// the component's numbers) and giving its chart where it passes, with the time of the tests
/// that failed; returns the charts left and the number of merges.
pub(super) fn merge_pieces(
    mesh: &TriMesh,
    pieces: Vec<Piece>,
    merged: impl Fn(&[u32]) -> (Option<Piece>, Timings) + Sync,
) -> (Vec<Piece>, usize) {
    if pieces.len() < 2 {
        return (pieces, 0);
    }
    let graph = EdgeGraph::new(mesh);
    let mut chart_of = vec![usize::MAX; mesh.n_triangles()];
    for (c, p) in pieces.iter().enumerate() {
        for &t in &p.triangles {
            chart_of[t as usize] = c;
        }
    }
    // Shared seam length of every adjacent pair (a < b).
    let mut shared: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); pieces.len()];
    for (e, f) in graph.faces.iter().enumerate() {
        if f[1] == NONE {
            continue;
        }
        let (p, q) = (chart_of[f[0] as usize], chart_of[f[1] as usize]);
        if p != q && p != usize::MAX && q != usize::MAX {
            *shared[p].entry(q).or_default() += graph.length[e];
            *shared[q].entry(p).or_default() += graph.length[e];
        }
    }
    let mut pieces: Vec<Option<_>> = pieces.into_iter().map(Some).collect();
    let mut generation = vec![0u32; pieces.len()];
    let mut heap = BinaryHeap::new();
    for (a, row) in shared.iter().enumerate() {
        for (&b, &length) in row.range(a + 1..) {
            heap.push(Candidate {
                length,
                a,
                b,
                generation: (0, 0),
            });
        }
    }
    let budget = MAX_ATTEMPTS_PER_CHART * pieces.len();
    let (mut attempts, mut merges) = (0, 0);
    let mut spent = Timings::default();
    while attempts < budget {
        // The next batch: up to MERGE_BATCH current candidates on disjoint charts, in the
        // heap's order; the ones that share a chart with the batch wait for the next.
        let (mut batch, mut waiting) = (Vec::new(), Vec::new());
        while batch.len() < MERGE_BATCH && attempts + batch.len() < budget {
            let Some(c) = heap.pop() else {
                break;
            };
            let current = pieces[c.a].is_some()
                && pieces[c.b].is_some()
                && (generation[c.a], generation[c.b]) == c.generation;
            if !current {
                continue;
            }
            if batch
                .iter()
                .any(|b: &Candidate| [b.a, b.b].iter().any(|&x| x == c.a || x == c.b))
            {
                waiting.push(c);
            } else {
                batch.push(c);
            }
        }
        heap.extend(waiting);
        if batch.is_empty() {
            break;
        }
        attempts += batch.len();
        let unions: Vec<Vec<u32>> = batch
            .iter()
            .map(|c| {
                let (a, b) = (&pieces[c.a], &pieces[c.b]);
                let (a, b) = (a.as_ref().expect("current"), b.as_ref().expect("current"));
                a.triangles.iter().chain(&b.triangles).copied().collect()
            })
            .collect();
        let tested: Vec<(Option<Piece>, Timings)> = unions.par_iter().map(|t| merged(t)).collect();
        for (c, (union, time)) in batch.iter().zip(tested) {
            spent.add(&time);
            let Some(union) = union else {
                continue;
            };
            // The union is chart a; b is gone, its neighbours are a's.
            pieces[c.a] = Some(union);
            pieces[c.b] = None;
            generation[c.a] += 1;
            merges += 1;
            let row_b = std::mem::take(&mut shared[c.b]);
            for (&n, &length) in &row_b {
                shared[n].remove(&c.b);
                if n != c.a {
                    *shared[c.a].entry(n).or_default() += length;
                    *shared[n].entry(c.a).or_default() += length;
                }
            }
            shared[c.a].remove(&c.b);
            for (&n, &length) in &shared[c.a] {
                let (a, b) = (c.a.min(n), c.a.max(n));
                heap.push(Candidate {
                    length,
                    a,
                    b,
                    generation: (generation[a], generation[b]),
                });
            }
        }
    }
    let mut pieces: Vec<_> = pieces.into_iter().flatten().collect();
    if let Some(first) = pieces.first_mut() {
        first.flat.timings.add(&spent);
    }
    (pieces, merges)
}

/// The part of `mesh` made of `triangles` (its numbers, sorted here), its vertices numbered in
/// the order they first appear.
pub(super) fn part_of(mesh: &TriMesh, triangles: &[u32]) -> Part {
    let mut triangles = triangles.to_vec();
    triangles.sort_unstable();
    let mut local = vec![u32::MAX; mesh.n_vertices()];
    let mut vertices = Vec::new();
    let tris: Vec<[u32; 3]> = triangles
        .iter()
        .map(|&t| {
            mesh.triangles[t as usize].map(|v| {
                if local[v as usize] == u32::MAX {
                    local[v as usize] = vertices.len() as u32;
                    vertices.push(v);
                }
                local[v as usize]
            })
        })
        .collect();
    Part {
        mesh: TriMesh {
            positions: vertices
                .iter()
                .map(|&v| mesh.positions[v as usize])
                .collect(),
            triangles: tris,
        },
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_come_longest_seam_first_then_lowest_numbers() {
        let c = |length, a, b| Candidate {
            length,
            a,
            b,
            generation: (0, 0),
        };
        let mut heap: BinaryHeap<Candidate> =
            [c(1.0, 0, 1), c(2.0, 3, 4), c(2.0, 1, 4), c(2.0, 1, 2)]
                .into_iter()
                .collect();
        let order: Vec<(usize, usize)> =
            std::iter::from_fn(|| heap.pop().map(|c| (c.a, c.b))).collect();
        assert_eq!(order, [(1, 2), (1, 4), (3, 4), (0, 1)]);
    }

    #[test]
    fn a_part_keeps_the_component_numbers() {
        let mesh = TriMesh {
            positions: (0..5).map(|i| [i as f64, 0.0, 0.0]).collect(),
            triangles: vec![[0, 1, 2], [1, 3, 2], [2, 3, 4]],
        };
        let part = part_of(&mesh, &[2, 1]);
        assert_eq!(part.triangles, [1, 2]);
        assert_eq!(part.vertices, [1, 3, 2, 4]);
        assert_eq!(part.mesh.triangles, [[0, 1, 2], [2, 1, 3]]);
        for (t, &orig) in part.triangles.iter().enumerate() {
            let back = part.mesh.triangles[t].map(|v| part.vertices[v as usize]);
            assert_eq!(back, mesh.triangles[orig as usize]);
        }
    }
}
