//! The colored block decomposition of the pair passes ([`Blocks`]): which cells each task
//! takes, and which tasks may run at once.

use super::spec::GridSpec;

impl GridSpec {
    /// The axes of the block decomposition: `(outer, middle)`, `(z, y)` in 3D and `(y, x)` in
    /// 2D (or a 3D box one cell thick).
    pub(super) fn block_axes(&self) -> (usize, usize) {
        if self.n[2] > 1 {
            (2, 1)
        } else {
            (1, 0)
        }
    }

    /// Blocks along one axis: as many of `reach` cells as fit (the cells shared out evenly,
    /// [`Blocks::span`]), so a cell's forward partners lie in its own block or the next. On a periodic axis with
    /// more than `colors` blocks the count is a multiple of `colors`, so blocks of one color
    /// never write to the same block across the wrap.
    fn blocks_along(&self, a: usize, colors: usize) -> usize {
        let b = (self.n[a] / self.reach).max(1);
        if self.periodic[a] && b > colors {
            b - b % colors
        } else {
            b
        }
    }

    /// The block decomposition of the scatter passes ([`Blocks`]).
    pub(crate) fn blocks(&self) -> Blocks {
        let (oa, ma) = self.block_axes();
        Blocks {
            count: [self.blocks_along(oa, 2), self.blocks_along(ma, 3)],
            cells: [self.n[oa], self.n[ma]],
            reach: self.reach,
        }
    }
}

/// The block decomposition of the scatter passes (density and forces).
///
/// Each pair of particles is visited once, from the particle whose cell comes first in the
/// forward stencil, and adds to both. The cells are cut into blocks of at least `reach` cells
/// along the outer and middle axes (`z`, `y` in 3D; `y`, `x` in 2D); a block's pairs reach only
/// its own block, the next along the outer axis and either neighbour along the middle one. So
/// blocks are colored by (outer index mod 2, middle index mod 3): blocks of one color write
/// to disjoint particles and may run at once, and the colors run one after the other. The
/// decomposition depends on the grid only, never on the number of threads, so every executor
/// sums in the same order and gets the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Blocks {
    /// Blocks along the outer and middle axes.
    pub count: [usize; 2],
    cells: [usize; 2],
    reach: usize,
}

impl Blocks {
    /// Number of colors (phases).
    pub const COLORS: usize = 6;

    /// Blocks of color `color` (in `0..COLORS`).
    pub fn in_color(&self, color: usize) -> usize {
        let (co, cm) = (color / 3, color % 3);
        let per = |n: usize, c: usize, k: usize| if c < n { (n - c).div_ceil(k) } else { 0 };
        per(self.count[0], co, 2) * per(self.count[1], cm, 3)
    }

    /// The `t`-th block of `color`: its `(outer, middle)` block coordinates.
    pub fn block(&self, color: usize, t: usize) -> (usize, usize) {
        let (co, cm) = (color / 3, color % 3);
        let per_m = if cm < self.count[1] {
            (self.count[1] - cm).div_ceil(3)
        } else {
            1
        };
        (co + 2 * (t / per_m), cm + 3 * (t % per_m))
    }

    /// The cell range of block `b` along axis `which` (0: outer, 1: middle). The cells are
    /// shared out evenly: every block has `n / count` cells (at least `reach`), and the first
    /// `n % count` one more, so consecutive blocks, which have different colors, take the
    /// extra cells in turn and every color has about the same work.
    pub fn span(&self, which: usize, b: usize) -> core::ops::Range<usize> {
        let (n, count) = (self.cells[which], self.count[which].max(1));
        let (base, extra) = (n / count, n % count);
        let start = b * base + b.min(extra);
        start..start + base + usize::from(b < extra)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Dim, Domain};
    use crate::grid::testing::brute;
    use crate::grid::{cell_pass, permute, sort_pass, GridView, Hits, Span, MAX_RANGES};
    use glam::DVec3;
    use proptest::prelude::*;

    /// Sorts `pos` by cell as the simulation does and returns the sorted positions and grid.
    fn sorted(
        spec: &GridSpec,
        pos: &[DVec3],
    ) -> (std::vec::Vec<DVec3>, std::vec::Vec<u32>, std::vec::Vec<u32>) {
        let mut cell_of = std::vec![0u32; pos.len()];
        cell_pass(spec, pos, 0, &mut cell_of);
        let mut cell_start = std::vec![0u32; spec.cells() + 1];
        let mut order = std::vec![0u32; pos.len()];
        let ids: std::vec::Vec<u32> = (0..pos.len() as u32).collect();
        sort_pass(spec, &cell_of, &ids, &mut cell_start, &mut order);
        let mut p = pos.to_vec();
        permute(&mut order, &mut p);
        let mut cells = cell_of.clone();
        permute(&mut order, &mut cells);
        (p, cells, cell_start)
    }

    proptest! {
        #[test]
        fn pair_blocks_visit_each_pair_once_and_colors_write_disjoint_particles(
            pts in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..300),
            px in any::<bool>(), py in any::<bool>(), pz in any::<bool>(),
            three in any::<bool>(),
            lx in 0.5f64..9.0, ly in 0.5f64..9.0, lz in 0.5f64..7.0,
            reach in 1usize..=2,
        ) {
            let dim = if three { Dim::Three } else { Dim::Two };
            let fit = |l: f64, p: bool| if p { 3.0 + 0.5 * l } else { l };
            let (lx, ly, lz) = (fit(lx, px), fit(ly, py), fit(lz, pz));
            let domain = Domain { lo: DVec3::ZERO, hi: DVec3::new(lx, ly, lz), periodic: [px, py, pz] };
            let spec = GridSpec::with_reach(&domain, dim, 1.0, reach).unwrap();
            let pos: std::vec::Vec<DVec3> = pts.iter().map(|&(a, b, c)| {
                let mut p = DVec3::new(a * lx, b * ly, c * lz);
                if dim == Dim::Two { p.z = 0.0; }
                p
            }).collect();
            let (pos, cell_of, cell_start) = sorted(&spec, &pos);
            let view = GridView { spec, cell_start: &cell_start, cell_of: &cell_of };
            // Cells ascend within the sorted arrays.
            prop_assert!(cell_of.windows(2).all(|w| w[0] <= w[1]));
            let blocks = spec.blocks();
            let mut found = std::vec::Vec::new();
            let mut hits = Hits::default();
            let mut spans = [Span { start: 0, end: 0, shift: DVec3::ZERO }; MAX_RANGES];
            let mut owner = std::vec![usize::MAX; pos.len()];
            let mut total_blocks = 0;
            for color in 0..Blocks::COLORS {
                owner.fill(usize::MAX);
                total_blocks += blocks.in_color(color);
                for t in 0..blocks.in_color(color) {
                    let mut writes = std::vec::Vec::new();
                    view.for_each_cell_in_block(blocks.block(color, t).0, blocks.block(color, t).1, |c| {
                        let m = view.forward_spans(c, &mut spans);
                        for i in cell_start[c] as usize..cell_start[c + 1] as usize {
                            writes.push(i);
                            for (s, sp) in spans[..m].iter().enumerate() {
                                let lo = if s == 0 { i + 1 } else { sp.start as usize };
                                view.scan(pos[i] - sp.shift, &pos, lo, sp.end as usize, &mut hits, |j, d, r2| {
                                    let md = domain.min_image(pos[i], pos[j]);
                                    assert!((d - md).length() < 1e-9);
                                    assert!((r2 - md.length_squared()).abs() < 1e-12);
                                    found.push((i.min(j), i.max(j)));
                                    writes.push(j);
                                });
                            }
                        }
                    });
                    for j in writes {
                        // No other block of this color writes to j.
                        prop_assert!(owner[j] == usize::MAX || owner[j] == t, "color {} blocks {} and {} both write {}", color, owner[j], t, j);
                        owner[j] = t;
                    }
                }
            }
            prop_assert_eq!(total_blocks, blocks.count[0] * blocks.count[1]);
            found.sort_unstable();
            let mut expected: std::vec::Vec<(usize, usize)> =
                brute(&domain, &pos, 1.0).into_iter().filter(|&(i, j)| i < j).collect();
            expected.sort_unstable();
            prop_assert_eq!(found, expected);
        }
    }
}
