//! The polyMesh: points, faces, owner, neighbour and boundary patches, as OpenFOAM stores them.

use nalgebra::Vector3;

use crate::foam::Dict;

/// A list of variable-length label lists in two flat arrays (OpenFOAM's compact list).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CompactLists {
    /// Start of each list in `data`, plus the end: `offsets.len() == len() + 1`.
    pub offsets: Vec<usize>,
    /// Concatenated lists.
    pub data: Vec<usize>,
}

impl CompactLists {
    /// An empty list of lists.
    pub fn new() -> Self {
        CompactLists {
            offsets: vec![0],
            data: Vec::new(),
        }
    }

    /// Number of lists.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True if there is no list.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// List `i`.
    pub fn get(&self, i: usize) -> &[usize] {
        &self.data[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Appends a list.
    pub fn push(&mut self, list: &[usize]) {
        self.data.extend_from_slice(list);
        self.offsets.push(self.data.len());
    }

    /// Iterates over the lists.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &[usize]> + '_ {
        self.offsets.windows(2).map(move |w| &self.data[w[0]..w[1]])
    }
}

/// One boundary patch: a contiguous range of boundary faces.
#[derive(Clone, Debug)]
pub struct Patch {
    /// Patch name.
    pub name: String,
    /// Patch type (`patch`, `wall`, `empty`, `symmetry`, `symmetryPlane`, `wedge`, `cyclic`, ...).
    pub kind: String,
    /// First face.
    pub start: usize,
    /// Number of faces.
    pub size: usize,
    /// Groups (`inGroups`).
    pub in_groups: Vec<String>,
    /// Every other keyword of the patch's dictionary as read or to be written (`neighbourPatch`,
    /// `transform`, `physicalType`, ...), in order; `type`, `nFaces`, `startFace` and `inGroups` are not
    /// repeated here.
    pub extra: Dict,
}

/// A polyhedral mesh in OpenFOAM's face-based form.
#[derive(Clone, Debug, Default)]
pub struct PolyMesh {
    /// Points (m).
    pub points: Vec<Vector3<f64>>,
    /// Faces as point labels; internal faces first (upper-triangular order), then patch faces.
    pub faces: CompactLists,
    /// Owner cell of every face.
    pub owner: Vec<usize>,
    /// Neighbour cell of every internal face.
    pub neighbour: Vec<usize>,
    /// Boundary patches in order.
    pub patches: Vec<Patch>,
}

impl PolyMesh {
    /// Number of cells (one more than the largest owner or neighbour label).
    pub fn n_cells(&self) -> usize {
        let o = self.owner.iter().copied().max().map_or(0, |m| m + 1);
        let n = self.neighbour.iter().copied().max().map_or(0, |m| m + 1);
        o.max(n)
    }

    /// Number of internal faces.
    pub fn n_internal_faces(&self) -> usize {
        self.neighbour.len()
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }
}
