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

/// Counting sort of particles by the cells in `cell_of[..n]` into `order`, with
/// `cell_start` of length `cells + 1`. Stable: ascending index within each cell.
pub fn sort_pass(spec: &GridSpec, cell_of: &[u32], cell_start: &mut [u32], order: &mut [u32]) {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_gathers_and_keeps_the_order() {
        let mut order = std::vec![3u32, 0, 4, 1, 2, 5];
        let mut data = std::vec!['a', 'b', 'c', 'd', 'e', 'f'];
        permute(&mut order, &mut data);
        assert_eq!(data, std::vec!['d', 'a', 'e', 'b', 'c', 'f']);
        assert_eq!(order, std::vec![3, 0, 4, 1, 2, 5]);
    }
}
