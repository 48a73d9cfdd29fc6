//! One hexahedral block: its vertices, divisions and gradings, and the points, cells and side faces
//! of the structured grid it generates.

use super::edges::{CurvedEdge, V3};
use super::grading::Grading;

/// The 12 edges of a hex as vertex pairs: 4 along x, then 4 along y, then 4 along z
/// (OpenFOAM's hex model order, which `edgeGrading` follows).
pub const HEX_EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [3, 2],
    [7, 6],
    [4, 5],
    [0, 3],
    [1, 2],
    [5, 6],
    [4, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// The 6 faces of a hex (x-min, x-max, y-min, y-max, z-min, z-max), outward by the right-hand rule
/// (OpenFOAM's hex model).
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 4, 7, 3],
    [1, 2, 6, 5],
    [0, 1, 5, 4],
    [3, 7, 6, 2],
    [0, 3, 2, 1],
    [4, 5, 6, 7],
];

/// A block as read: 8 vertex labels, cell counts and the grading of each of its 12 edges.
#[derive(Clone, Debug)]
pub struct BlockSpec {
    /// Vertex labels in hex order.
    pub verts: [usize; 8],
    /// Cells along the local x, y, z directions.
    pub n: [usize; 3],
    /// Grading of each edge, in [`HEX_EDGES`] order.
    pub grading: Vec<Grading>,
    /// Optional cell zone name.
    pub zone: Option<String>,
}

/// The points of one block's grid (before merging with the other blocks).
#[derive(Clone, Debug)]
pub struct BlockGrid {
    /// Cells along x, y, z.
    pub n: [usize; 3],
    /// Points, i fastest, then j, then k.
    pub points: Vec<V3>,
}

impl BlockGrid {
    /// Label of grid point (i, j, k).
    #[inline]
    pub fn label(&self, i: usize, j: usize, k: usize) -> usize {
        i + j * (self.n[0] + 1) + k * (self.n[0] + 1) * (self.n[1] + 1)
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// The 8 local point labels of each cell, cells i fastest.
    pub fn cells(&self) -> Vec<[usize; 8]> {
        let [ni, nj, nk] = self.n;
        let mut out = Vec::with_capacity(ni * nj * nk);
        for k in 0..nk {
            for j in 0..nj {
                for i in 0..ni {
                    out.push([
                        self.label(i, j, k),
                        self.label(i + 1, j, k),
                        self.label(i + 1, j + 1, k),
                        self.label(i, j + 1, k),
                        self.label(i, j, k + 1),
                        self.label(i + 1, j, k + 1),
                        self.label(i + 1, j + 1, k + 1),
                        self.label(i, j + 1, k + 1),
                    ]);
                }
            }
        }
        out
    }

    /// The grid faces (local point labels) on block side `side` (0..6, [`HEX_FACES`] order), in
    /// blockMesh's order.
    pub fn side_faces(&self, side: usize) -> Vec<[usize; 4]> {
        let [ni, nj, nk] = self.n;
        let l = |i, j, k| self.label(i, j, k);
        let mut f = Vec::new();
        match side {
            0 | 1 => {
                let i = if side == 0 { 0 } else { ni };
                for k in 0..nk {
                    for j in 0..nj {
                        f.push(if side == 0 {
                            [
                                l(i, j, k),
                                l(i, j, k + 1),
                                l(i, j + 1, k + 1),
                                l(i, j + 1, k),
                            ]
                        } else {
                            [
                                l(i, j, k),
                                l(i, j + 1, k),
                                l(i, j + 1, k + 1),
                                l(i, j, k + 1),
                            ]
                        });
                    }
                }
            }
            2 | 3 => {
                let j = if side == 2 { 0 } else { nj };
                for i in 0..ni {
                    for k in 0..nk {
                        f.push(if side == 2 {
                            [
                                l(i, j, k),
                                l(i + 1, j, k),
                                l(i + 1, j, k + 1),
                                l(i, j, k + 1),
                            ]
                        } else {
                            [
                                l(i, j, k),
                                l(i, j, k + 1),
                                l(i + 1, j, k + 1),
                                l(i + 1, j, k),
                            ]
                        });
                    }
                }
            }
            _ => {
                let k = if side == 4 { 0 } else { nk };
                for i in 0..ni {
                    for j in 0..nj {
                        f.push(if side == 4 {
                            [
                                l(i, j, k),
                                l(i, j + 1, k),
                                l(i + 1, j + 1, k),
                                l(i + 1, j, k),
                            ]
                        } else {
                            [
                                l(i, j, k),
                                l(i + 1, j, k),
                                l(i + 1, j + 1, k),
                                l(i, j + 1, k),
                            ]
                        });
                    }
                }
            }
        }
        f
    }
}

/// Points and parameters of each of the 12 edges of a block, and whether any edge is curved.
fn edge_points(
    spec: &BlockSpec,
    vertices: &[V3],
    edges: &[CurvedEdge],
) -> ([Vec<V3>; 12], [Vec<f64>; 12], bool) {
    let mut pts: [Vec<V3>; 12] = Default::default();
    let mut ws: [Vec<f64>; 12] = Default::default();
    let mut curved = false;
    for (e, pair) in HEX_EDGES.iter().enumerate() {
        let (a, b) = (spec.verts[pair[0]], spec.verts[pair[1]]);
        let n = spec.n[e / 4];
        let g = &spec.grading[e];
        let found = edges.iter().find_map(|c| match c.compare(a, b) {
            0 => None,
            s => Some((c, s)),
        });
        match found {
            Some((c, 1)) => {
                let t = g.divisions(n);
                pts[e] = t.iter().map(|&l| c.position(l)).collect();
                ws[e] = t;
                curved = true;
            }
            Some((c, _)) => {
                // The curve runs the other way: divide it with the inverse grading and flip.
                let t = g.inverse().divisions(n);
                let p: Vec<V3> = t.iter().map(|&l| c.position(l)).collect();
                pts[e] = p.into_iter().rev().collect();
                ws[e] = t.iter().rev().map(|&l| 1.0 - l).collect();
                curved = true;
            }
            None => {
                let t = g.divisions(n);
                let (pa, pb) = (vertices[a], vertices[b]);
                pts[e] = t.iter().map(|&l| pa + l * (pb - pa)).collect();
                ws[e] = t;
            }
        }
    }
    (pts, ws, curved)
}

/// Generates the grid points of a block by blockMesh's transfinite weighting of its 12 edges.
pub fn block_grid(spec: &BlockSpec, vertices: &[V3], edges: &[CurvedEdge]) -> BlockGrid {
    let [ni, nj, nk] = spec.n;
    let mut g = BlockGrid {
        n: spec.n,
        points: vec![V3::zeros(); (ni + 1) * (nj + 1) * (nk + 1)],
    };
    let c: Vec<V3> = spec.verts.iter().map(|&v| vertices[v]).collect();
    let (p000, p100, p110, p010) = (c[0], c[1], c[2], c[3]);
    let (p001, p101, p111, p011) = (c[4], c[5], c[6], c[7]);
    let (p, w, curved) = edge_points(spec, vertices, edges);

    for k in 0..=nk {
        for j in 0..=nj {
            for i in 0..=ni {
                let idx = g.label(i, j, k);
                let corner = (i == 0 || i == ni) && (j == 0 || j == nj) && (k == 0 || k == nk);
                if corner {
                    continue;
                }
                let (w0, w1, w2, w3) = (w[0][i], w[1][i], w[2][i], w[3][i]);
                let (w4, w5, w6, w7) = (w[4][j], w[5][j], w[6][j], w[7][j]);
                let (w8, w9, w10, w11) = (w[8][k], w[9][k], w[10][k], w[11][k]);

                let mut wx = [
                    (1.0 - w0) * (1.0 - w4) * (1.0 - w8) + w0 * (1.0 - w5) * (1.0 - w9),
                    (1.0 - w1) * w4 * (1.0 - w11) + w1 * w5 * (1.0 - w10),
                    (1.0 - w2) * w7 * w11 + w2 * w6 * w10,
                    (1.0 - w3) * (1.0 - w7) * w8 + w3 * (1.0 - w6) * w9,
                ];
                let s = wx[0] + wx[1] + wx[2] + wx[3];
                wx.iter_mut().for_each(|x| *x /= s);

                let mut wy = [
                    (1.0 - w4) * (1.0 - w0) * (1.0 - w8) + w4 * (1.0 - w1) * (1.0 - w11),
                    (1.0 - w5) * w0 * (1.0 - w9) + w5 * w1 * (1.0 - w10),
                    (1.0 - w6) * w3 * w9 + w6 * w2 * w10,
                    (1.0 - w7) * (1.0 - w3) * w8 + w7 * (1.0 - w2) * w11,
                ];
                let s = wy[0] + wy[1] + wy[2] + wy[3];
                wy.iter_mut().for_each(|x| *x /= s);

                let mut wz = [
                    (1.0 - w8) * (1.0 - w0) * (1.0 - w4) + w8 * (1.0 - w3) * (1.0 - w7),
                    (1.0 - w9) * w0 * (1.0 - w5) + w9 * w3 * (1.0 - w6),
                    (1.0 - w10) * w1 * w5 + w10 * w2 * w6,
                    (1.0 - w11) * (1.0 - w1) * w4 + w11 * (1.0 - w2) * w7,
                ];
                let s = wz[0] + wz[1] + wz[2] + wz[3];
                wz.iter_mut().for_each(|x| *x /= s);

                // Points on the straight edges.
                let ex = [
                    p000 + (p100 - p000) * w0,
                    p010 + (p110 - p010) * w1,
                    p011 + (p111 - p011) * w2,
                    p001 + (p101 - p001) * w3,
                ];
                let ey = [
                    p000 + (p010 - p000) * w4,
                    p100 + (p110 - p100) * w5,
                    p101 + (p111 - p101) * w6,
                    p001 + (p011 - p001) * w7,
                ];
                let ez = [
                    p000 + (p001 - p000) * w8,
                    p100 + (p101 - p100) * w9,
                    p110 + (p111 - p110) * w10,
                    p010 + (p011 - p010) * w11,
                ];

                let mut x = (wx[0] * ex[0]
                    + wx[1] * ex[1]
                    + wx[2] * ex[2]
                    + wx[3] * ex[3]
                    + wy[0] * ey[0]
                    + wy[1] * ey[1]
                    + wy[2] * ey[2]
                    + wy[3] * ey[3]
                    + wz[0] * ez[0]
                    + wz[1] * ez[1]
                    + wz[2] * ez[2]
                    + wz[3] * ez[3])
                    / 3.0;

                if curved {
                    // Move by each edge's deviation from its straight chord, with the same weights.
                    let mut cor = V3::zeros();
                    for e in 0..4 {
                        cor += wx[e] * (p[e][i] - ex[e]);
                    }
                    for e in 0..4 {
                        cor += wy[e] * (p[4 + e][j] - ey[e]);
                    }
                    for e in 0..4 {
                        cor += wz[e] * (p[8 + e][k] - ez[e]);
                    }
                    x += cor;
                }
                g.points[idx] = x;
            }
        }
    }
    let corners = [
        (0, 0, 0),
        (ni, 0, 0),
        (ni, nj, 0),
        (0, nj, 0),
        (0, 0, nk),
        (ni, 0, nk),
        (ni, nj, nk),
        (0, nj, nk),
    ];
    for (v, &(i, j, k)) in corners.iter().enumerate() {
        let idx = g.label(i, j, k);
        g.points[idx] = c[v];
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> Vec<V3> {
        [
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [1., 1., 1.],
            [0., 1., 1.],
        ]
        .iter()
        .map(|p| V3::new(p[0], p[1], p[2]))
        .collect()
    }

    #[test]
    fn uniform_cube_grid() {
        let spec = BlockSpec {
            verts: [0, 1, 2, 3, 4, 5, 6, 7],
            n: [2, 3, 4],
            grading: vec![Grading::simple(1.0); 12],
            zone: None,
        };
        let g = block_grid(&spec, &unit_cube(), &[]);
        assert_eq!(g.points.len(), 3 * 4 * 5);
        for k in 0..=4 {
            for j in 0..=3 {
                for i in 0..=2 {
                    let p = g.points[g.label(i, j, k)];
                    let want = V3::new(i as f64 / 2.0, j as f64 / 3.0, k as f64 / 4.0);
                    assert!((p - want).norm() < 1e-15, "{i} {j} {k}: {p}");
                }
            }
        }
        assert_eq!(g.cells().len(), 24);
        assert_eq!(g.side_faces(0).len(), 12);
        assert_eq!(g.side_faces(4).len(), 6);
    }

    #[test]
    fn graded_cube_first_and_last_cells() {
        let spec = BlockSpec {
            verts: [0, 1, 2, 3, 4, 5, 6, 7],
            n: [5, 1, 1],
            grading: (0..12)
                .map(|e| Grading::simple(if e < 4 { 8.0 } else { 1.0 }))
                .collect(),
            zone: None,
        };
        let g = block_grid(&spec, &unit_cube(), &[]);
        let x: Vec<f64> = (0..=5).map(|i| g.points[g.label(i, 1, 0)].x).collect();
        let first = x[1] - x[0];
        let last = x[5] - x[4];
        assert!((last / first - 8.0).abs() < 1e-12);
    }
}
