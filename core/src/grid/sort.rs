//! The counting sort into cell order: each particle's cell ([`cell_pass`]), the stable sort
//! ([`sort_pass`]) and the in-place move of a per-particle array into that order
//! ([`permute`]).

use super::spec::GridSpec;
use glam::DVec3;

/// Applies the cell sort to one per-particle array in place: `data[k]` becomes the old
/// `data[order[k]]`. Follows the permutation's cycles, marking visited slots in the top bit of
/// `order` (particle counts stay below 2³¹) and clearing the marks at the end, so `order` is
/// unchanged. Cost: one pass, plus one move per particle that changed place.
pub fn permute<T: Copy>(order: &mut [u32], data: &mut [T]) {
    const MARK: u32 = 1 << 31;
    for k in 0..order.len() {
        if order[k] & MARK != 0 || order[k] as usize == k {
            continue;
        }
        let tmp = data[k];
        let mut j = k;
        loop {
            let src = (order[j] & !MARK) as usize;
            order[j] |= MARK;
            if src == k {
                data[j] = tmp;
                break;
            }
            data[j] = data[src];
            j = src;
        }
    }
    for o in order.iter_mut() {
        *o &= !MARK;
    }
}

/// Computes each particle's cell for `pos[start..start + out.len()]` (a parallel pass).
pub fn cell_pass(spec: &GridSpec, pos: &[DVec3], start: usize, out: &mut [u32]) {
    for (k, c) in out.iter_mut().enumerate() {
        *c = spec.cell_of(pos[start + k]) as u32;
    }
}

/// Sorts the particles by the cells in `cell_of[..n]` into `order` (`order[k]` is the old
/// index of the particle that goes to place `k`), with `cell_start` of length `cells + 1`:
/// a counting sort by cell, then within each cell by `id` (ties by index).
///
/// The order within a cell is therefore a function of the cell's particles alone, not of the
/// order they came in: a process that holds only some of the particles (a rank of a
/// decomposed run with its ghosts) sorts those it holds exactly as the whole set sorts them,
/// so every pair is visited and every sum is taken in the same order. The counting sort keeps
/// the previous order, which was by id, so only particles that changed cells are out of
/// place: the insertion sort moves just those.
pub fn sort_pass(
    spec: &GridSpec,
    cell_of: &[u32],
    id: &[u32],
    cell_start: &mut [u32],
    order: &mut [u32],
) {
    let cells = spec.cells();
    let cell_start = &mut cell_start[..cells + 1];
    cell_start.fill(0);
    for &c in cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        cell_start[c + 1] += cell_start[c];
    }
    // Fill using cell_start[c] as a cursor, then shift back.
    for (i, &c) in cell_of.iter().enumerate() {
        let slot = &mut cell_start[c as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
    for c in (1..=cells).rev() {
        cell_start[c] = cell_start[c - 1];
    }
    cell_start[0] = 0;
    for c in 0..cells {
        let run = &mut order[cell_start[c] as usize..cell_start[c + 1] as usize];
        sort_by_id(run, id);
    }
}

/// Insertion sort of old indices by their particles' ids, stable (ties keep index order).
fn sort_by_id(run: &mut [u32], id: &[u32]) {
    for k in 1..run.len() {
        let x = run[k];
        let key = id[x as usize];
        let mut j = k;
        while j > 0 && id[run[j - 1] as usize] > key {
            run[j] = run[j - 1];
            j -= 1;
        }
        run[j] = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_within_a_cell_is_by_id_whatever_the_order_in() {
        let domain = crate::domain::Domain {
            lo: DVec3::ZERO,
            hi: DVec3::new(4.0, 4.0, 1.0),
            periodic: [false; 3],
        };
        let spec = GridSpec::new(&domain, crate::domain::Dim::Two, 1.0).expect("a small grid");
        // Particles 0..6 in cells 1, 0, 1, 1, 0, 1 with ids 9, 3, 2, 7, 1, 2.
        let cell_of = [1u32, 0, 1, 1, 0, 1];
        let id = [9u32, 3, 2, 7, 1, 2];
        let mut cell_start = std::vec![0u32; spec.cells() + 1];
        let mut order = [0u32; 6];
        sort_pass(&spec, &cell_of, &id, &mut cell_start, &mut order);
        // Cell 0: ids 1, 3; cell 1: ids 2, 2 (index 2 before 5), 7, 9.
        assert_eq!(order, [4, 1, 2, 5, 3, 0]);
        // A subset, in another order, sorts the same way.
        let (cell_of, id) = ([1u32, 1, 0], [9u32, 7, 3]);
        let mut order = [0u32; 3];
        sort_pass(&spec, &cell_of, &id, &mut cell_start, &mut order);
        assert_eq!(order, [2, 1, 0]);
    }

    #[test]
    fn permute_gathers_and_keeps_the_order() {
        let mut order = std::vec![3u32, 0, 4, 1, 2, 5];
        let mut data = std::vec!['a', 'b', 'c', 'd', 'e', 'f'];
        permute(&mut order, &mut data);
        assert_eq!(data, std::vec!['d', 'a', 'e', 'b', 'c', 'f']);
        assert_eq!(order, std::vec![3, 0, 4, 1, 2, 5]);
    }
}
