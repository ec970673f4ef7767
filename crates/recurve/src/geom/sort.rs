//! A stable counting sort in parallel parts, for binning points into grid cells or bands.
//!
//! Written here because the two binning passes it serves (the bucket grid's bands, the
//! occupancy grid's cells) need its exact layout, a stable sort by key whatever the thread
//! count, and no general sort is as cheap: it reads the items twice and writes them once.

use rayon::prelude::*;

/// Sorts `items` by `key` (below `keys`), stably, into `emit(index, item)` values: returns
/// the start of every key's run (`keys + 1` entries, the last the item count) and the sorted
/// values. With `parts` above 1, each of that many consecutive parts of the items counts its
/// items per key, and the runs are laid out key by key and within a key part by part, so
/// that every part writes into slices of its own: the same output as one pass in input
/// order. Costs a count array and a slice per key and part.
pub(crate) fn counting_sort<T, O>(
    items: &[T],
    keys: usize,
    parts: usize,
    key: impl Fn(&T) -> usize + Sync,
    emit: impl Fn(usize, &T) -> O + Sync,
) -> (Vec<usize>, Vec<O>)
where
    T: Sync,
    O: Copy + Default + Send + Sync,
{
    let chunk = items.len().div_ceil(parts.max(1)).max(1);
    let counts: Vec<Vec<usize>> = items
        .par_chunks(chunk)
        .map(|part| {
            let mut n = vec![0usize; keys];
            for item in part {
                n[key(item)] += 1;
            }
            n
        })
        .collect();
    let mut start = vec![0usize; keys + 1];
    for k in 0..keys {
        start[k + 1] = start[k] + counts.iter().map(|n| n[k]).sum::<usize>();
    }
    let mut sorted = par_filled(items.len(), O::default());
    let mut slices: Vec<Vec<&mut [O]>> = (0..counts.len())
        .map(|_| Vec::with_capacity(keys))
        .collect();
    let mut rest = sorted.as_mut_slice();
    for k in 0..keys {
        for (part, n) in counts.iter().enumerate() {
            let (mine, tail) = rest.split_at_mut(n[k]);
            slices[part].push(mine);
            rest = tail;
        }
    }
    items
        .par_chunks(chunk)
        .zip(slices)
        .enumerate()
        .for_each(|(p, (part, mut own))| {
            let mut next = vec![0usize; keys];
            for (m, item) in part.iter().enumerate() {
                let k = key(item);
                own[k][next[k]] = emit(p * chunk + m, item);
                next[k] += 1;
            }
        });
    (start, sorted)
}

/// `vec![value; n]`, written in parallel when large. `vec!` writes every element from one
/// thread (only all-zero primitives get zeroed pages from the allocator), and for the point
/// arrays of a few million points that write, with its page faults, was a serial stretch
/// of 0.03 s in the middle of parallel passes (4M points, two threads).
pub(crate) fn par_filled<O: Copy + Send + Sync>(n: usize, value: O) -> Vec<O> {
    if n < PAR_FILL_MIN {
        return vec![value; n];
    }
    let mut out = Vec::new();
    (0..n)
        .into_par_iter()
        .with_min_len(PAR_FILL_MIN)
        .map(|_| value)
        .collect_into_vec(&mut out);
    out
}

/// [`par_filled`] writes at least this many elements per task.
const PAR_FILL_MIN: usize = 1 << 16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_and_the_same_for_any_part_count() {
        let items: Vec<u32> = (0..1000u32).map(|i| (i * 7919) % 13).collect();
        let (start1, one) = counting_sort(&items, 13, 1, |&v| v as usize, |i, _| i as u32);
        for parts in [2, 3, 7] {
            let (start, many) = counting_sort(&items, 13, parts, |&v| v as usize, |i, _| i as u32);
            assert_eq!(start, start1);
            assert_eq!(many, one);
        }
        // Keys ascend; within a key, the input order.
        for w in one.windows(2) {
            let (a, b) = (items[w[0] as usize], items[w[1] as usize]);
            assert!(a < b || (a == b && w[0] < w[1]));
        }
        assert_eq!(start1[13], 1000);
    }

    #[test]
    fn par_filled_equals_vec() {
        for n in [0, 5, PAR_FILL_MIN, 3 * PAR_FILL_MIN + 7] {
            assert_eq!(par_filled(n, 7u32), vec![7u32; n]);
        }
    }
}
