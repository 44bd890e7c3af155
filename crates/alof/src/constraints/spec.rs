//! The user's constraints, in the input file's vertex numbering and the user's UV units.

use super::ConstraintError;

/// "Vertex `vertex` goes to `uv`": a soft point constraint t_i = c (§4, Eq. 9).
#[derive(Clone, Debug, PartialEq)]
pub struct PointConstraint {
    /// 0-based position in the input file's vertex list. A vertex that cleaning split (a pinched
    /// vertex) is pinned in all its copies.
    pub vertex: u64,
    /// The target c (UV units of the output).
    pub uv: [f64; 2],
    /// Relative weight w > 0 (default 1): the penalty is μ² w ‖t − c‖².
    pub weight: f64,
    /// Optional label, used in messages and reports.
    pub name: Option<String>,
}

impl PointConstraint {
    /// A pin of weight 1 without a name.
    pub fn new(vertex: u64, uv: [f64; 2]) -> PointConstraint {
        PointConstraint {
            vertex,
            uv,
            weight: 1.0,
            name: None,
        }
    }
}

/// "These vertices lie on the line a·t = d" (§5, Fig. 7): one least-squares row per vertex,
/// the position along the line is free.
#[derive(Clone, Debug, PartialEq)]
pub struct LineConstraint {
    /// Input vertices (any order, each once).
    pub vertices: Vec<u64>,
    /// The normal a (any non-zero length; normalised together with `offset`).
    pub normal: [f64; 2],
    /// The offset d of a·t = d (UV units times |a|).
    pub offset: f64,
    /// Relative weight w > 0 (default 1) of every row.
    pub weight: f64,
    /// Optional label.
    pub name: Option<String>,
}

impl LineConstraint {
    /// The line through `p` and `q` (p ≠ q): normal a = (q − p)⊥ / |q − p| (turned +90°),
    /// d = a·p.
    pub fn through(vertices: Vec<u64>, p: [f64; 2], q: [f64; 2]) -> LineConstraint {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len = dx.hypot(dy);
        let normal = if len > 0.0 {
            [-dy / len, dx / len]
        } else {
            [0.0, 0.0]
        };
        LineConstraint {
            vertices,
            normal,
            offset: normal[0] * p[0] + normal[1] * p[1],
            weight: 1.0,
            name: None,
        }
    }

    /// The line with a unit normal (a/|a|, d/|a|); `None` if |a| is zero or not finite.
    pub fn unit(&self) -> Option<UnitLine> {
        let len = self.normal[0].hypot(self.normal[1]);
        (len > 0.0 && len.is_finite()).then(|| UnitLine {
            normal: [self.normal[0] / len, self.normal[1] / len],
            offset: self.offset / len,
        })
    }
}

/// A line n·t = d of the UV plane with |n| = 1 ([`LineConstraint::unit`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitLine {
    /// The unit normal n.
    pub normal: [f64; 2],
    /// The offset d: the signed distance of the line from the origin along n (UV units).
    pub offset: f64,
}

/// "These vertices are spread along the segment P → Q by arc length": vertex k of the chain
/// goes to P + s_k (Q − P), s_k its 3D arc length along the chain (consecutive vertices joined
/// by straight lines) divided by the chain's length, so s = 0 at the first vertex and 1 at the
/// last. Point constraints underneath.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentConstraint {
    /// The chain, in order (at least 2 vertices, each once).
    pub vertices: Vec<u64>,
    /// P, where the first vertex goes.
    pub from: [f64; 2],
    /// Q, where the last vertex goes.
    pub to: [f64; 2],
    /// Relative weight w > 0 (default 1) of every vertex.
    pub weight: f64,
    /// Optional label.
    pub name: Option<String>,
}

impl SegmentConstraint {
    /// A segment of weight 1 without a name.
    pub fn new(vertices: Vec<u64>, from: [f64; 2], to: [f64; 2]) -> SegmentConstraint {
        SegmentConstraint {
            vertices,
            from,
            to,
            weight: 1.0,
            name: None,
        }
    }
}

/// All constraints of one solve. Empty: the free (eigen) solution.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Constraints {
    /// Point constraints (pins).
    pub points: Vec<PointConstraint>,
    /// Line constraints.
    pub lines: Vec<LineConstraint>,
    /// Segment constraints.
    pub segments: Vec<SegmentConstraint>,
}

impl Constraints {
    /// No constraint at all.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty() && self.lines.is_empty() && self.segments.is_empty()
    }

    /// Pins only.
    pub fn from_points(points: Vec<PointConstraint>) -> Constraints {
        Constraints {
            points,
            ..Constraints::default()
        }
    }

    /// Ok when `other` constrains the same vertices with the same weights and line directions,
    /// so that a prepared solve can be reused for it (only targets, offsets and segment end
    /// points may differ).
    pub fn same_structure(&self, other: &Constraints) -> Result<(), ConstraintError> {
        let changed = |what: String| Err(ConstraintError::StructureChanged(what));
        if self.points.len() != other.points.len()
            || self.lines.len() != other.lines.len()
            || self.segments.len() != other.segments.len()
        {
            return changed(format!(
                "{}/{}/{} points/lines/segments prepared, {}/{}/{} given",
                self.points.len(),
                self.lines.len(),
                self.segments.len(),
                other.points.len(),
                other.lines.len(),
                other.segments.len()
            ));
        }
        for (k, (a, b)) in self.points.iter().zip(&other.points).enumerate() {
            if a.vertex != b.vertex || a.weight != b.weight {
                return changed(format!("point #{k}: other vertex or weight"));
            }
        }
        for (k, (a, b)) in self.lines.iter().zip(&other.lines).enumerate() {
            let same_dir = match (a.unit(), b.unit()) {
                (Some(la), Some(lb)) => la.normal == lb.normal,
                _ => false,
            };
            if a.vertices != b.vertices || a.weight != b.weight || !same_dir {
                return changed(format!(
                    "line #{k}: other vertices, weight or direction (a new direction needs a \
                     new factorization)"
                ));
            }
        }
        for (k, (a, b)) in self.segments.iter().zip(&other.segments).enumerate() {
            if a.vertices != b.vertices || a.weight != b.weight {
                return changed(format!("segment #{k}: other vertices or weight"));
            }
        }
        Ok(())
    }
}

/// Which constraint, for messages and reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// An entry of [`Constraints::points`].
    Point,
    /// An entry of [`Constraints::lines`].
    Line,
    /// An entry of [`Constraints::segments`].
    Segment,
}

impl ConstraintKind {
    /// "point", "line", "segment".
    pub fn as_str(self) -> &'static str {
        match self {
            ConstraintKind::Point => "point",
            ConstraintKind::Line => "line",
            ConstraintKind::Segment => "segment",
        }
    }
}

/// `point #3 ("nose")`, `line #0`, …
pub(crate) fn describe(kind: ConstraintKind, index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) => format!("{} #{index} ({n})", kind.as_str()),
        None => format!("{} #{index}", kind.as_str()),
    }
}

/// Checks every number of every constraint: finite targets, offsets and directions, positive
/// finite weights, non-empty chains, no vertex twice within a line or segment and no vertex
/// pinned twice. Vertex existence is checked against the mesh later.
pub fn validate_values(c: &Constraints) -> Result<(), ConstraintError> {
    let finite2 = |p: [f64; 2]| p[0].is_finite() && p[1].is_finite();
    let bad =
        |constraint: String, reason: String| Err(ConstraintError::BadValue { constraint, reason });
    let check_weight = |who: &str, w: f64| {
        if w.is_finite() && w > 0.0 {
            Ok(())
        } else {
            bad(
                who.to_string(),
                format!("weight {w} must be a finite number > 0"),
            )
        }
    };
    let mut pinned: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for (k, p) in c.points.iter().enumerate() {
        let who = format!(
            "{} (vertex {})",
            describe(ConstraintKind::Point, k, p.name.as_deref()),
            p.vertex
        );
        if !finite2(p.uv) {
            return bad(who, format!("target {:?} is not finite", p.uv));
        }
        check_weight(&who, p.weight)?;
        if let Some(&first) = pinned.get(&p.vertex) {
            let q = &c.points[first];
            return Err(ConstraintError::Duplicate {
                first: describe(ConstraintKind::Point, first, q.name.as_deref()),
                second: describe(ConstraintKind::Point, k, p.name.as_deref()),
                vertex: p.vertex,
            });
        }
        pinned.insert(p.vertex, k);
    }
    for (k, l) in c.lines.iter().enumerate() {
        let who = describe(ConstraintKind::Line, k, l.name.as_deref());
        if !finite2(l.normal) || !l.offset.is_finite() {
            return bad(
                who,
                format!(
                    "normal {:?} and offset {} must be finite",
                    l.normal, l.offset
                ),
            );
        }
        check_weight(&who, l.weight)?;
        if l.unit().is_none() {
            return Err(ConstraintError::Degenerate {
                constraint: who,
                reason: "the line has no direction (zero normal, or coincident points)".into(),
            });
        }
        if l.vertices.is_empty() {
            return Err(ConstraintError::Degenerate {
                constraint: who,
                reason: "no vertex: list the vertices that must lie on the line".into(),
            });
        }
        no_repeats(&who, &l.vertices)?;
    }
    for (k, s) in c.segments.iter().enumerate() {
        let who = describe(ConstraintKind::Segment, k, s.name.as_deref());
        if !finite2(s.from) || !finite2(s.to) {
            return bad(
                who,
                format!("end points {:?} → {:?} must be finite", s.from, s.to),
            );
        }
        check_weight(&who, s.weight)?;
        if s.vertices.len() < 2 {
            return Err(ConstraintError::Degenerate {
                constraint: who,
                reason: format!(
                    "{} vertex: a segment needs a chain of at least 2",
                    s.vertices.len()
                ),
            });
        }
        no_repeats(&who, &s.vertices)?;
    }
    Ok(())
}

fn no_repeats(who: &str, vertices: &[u64]) -> Result<(), ConstraintError> {
    let mut seen: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for (j, &v) in vertices.iter().enumerate() {
        if let Some(&first) = seen.get(&v) {
            return Err(ConstraintError::Duplicate {
                first: format!("{who}, entry {first}"),
                second: format!("entry {j}"),
                vertex: v,
            });
        }
        seen.insert(v, j);
    }
    Ok(())
}
