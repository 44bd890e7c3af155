//! Welding of corners with bit-identical positions into shared vertices (the STL and glTF
//! readers: STL lists every triangle's own corners, glTF splits vertices at seams).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use crate::error::{PResult, ParseError};
use crate::raw::RawMesh;

/// Welds corners with bit-identical positions into shared vertices.
pub(crate) struct Welder {
    pub(crate) mesh: RawMesh,
    index: HashMap<Key, u32, BuildHasherDefault<KeyHasher>>,
}

impl Welder {
    pub(crate) fn new(vertices: usize, faces: usize) -> Self {
        Welder {
            mesh: RawMesh::with_capacity(vertices, faces, 3 * faces),
            index: HashMap::with_capacity_and_hasher(vertices, Default::default()),
        }
    }

    pub(crate) fn finish(self) -> PResult<RawMesh> {
        if self.mesh.positions.len() >= u32::MAX as usize {
            return Err(ParseError::eof(format!(
                "more than {} distinct vertices",
                u32::MAX - 1
            )));
        }
        Ok(self.mesh)
    }

    /// Appends a face corner at `p` to the face being built.
    #[inline]
    pub(crate) fn corner(&mut self, p: [f64; 3]) {
        let i = self.vertex(p);
        self.mesh.face_indices.push(i);
    }

    /// The index of the vertex at `p`, added to the mesh's positions if it is new.
    #[inline]
    pub(crate) fn vertex(&mut self, p: [f64; 3]) -> u32 {
        // `x + 0.0` maps -0.0 to 0.0 and leaves every other value (NaN included) alone.
        let key = Key(p.map(|x| (x + 0.0).to_bits()));
        // Saturates: more than u32::MAX vertices is an error once the file is read.
        let next = u32::try_from(self.mesh.positions.len()).unwrap_or(u32::MAX);
        let i = *self.index.entry(key).or_insert(next);
        if i == next {
            self.mesh.positions.push(p);
        }
        i
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 3]);

impl Hash for Key {
    #[inline]
    fn hash<H: Hasher>(&self, h: &mut H) {
        for v in self.0 {
            h.write_u64(v);
        }
    }
}

/// A fast non-cryptographic hasher for the weld map (the std SipHash costs more than the rest of
/// the binary STL reader). Floats converted from f32 have zero low bits, so the result is mixed
/// with the murmur3 finaliser.
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(23) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }

    #[inline]
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}
