//! Small numeric helpers that mirror numpy / scipy: pairwise summation, median, linear
//! percentile and the rectangular linear assignment (Hungarian) problem.

/// numpy's pairwise summation (`np.sum` of a contiguous float64 array): blocks of at most 128
/// values summed with 8 accumulators, halves combined recursively.  Using the same scheme keeps
/// the arc-length means bit-close to `score.py`.
pub(super) fn pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for &v in a {
            res += v;
        }
        res
    } else if n <= 128 {
        let mut r = [0.0f64; 8];
        r.copy_from_slice(&a[..8]);
        let mut i = 8;
        while i < n - (n % 8) {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            res += a[i];
            i += 1;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise_sum(&a[..n2]) + pairwise_sum(&a[n2..])
    }
}

/// `np.sum(x * w) / np.sum(w)`.
pub(super) fn wmean(x: impl Iterator<Item = f64>, w: &[f64]) -> f64 {
    let xw: Vec<f64> = x.zip(w).map(|(a, b)| a * b).collect();
    pairwise_sum(&xw) / pairwise_sum(w)
}

/// `np.mean(x)`.
pub(super) fn mean(x: &[f64]) -> f64 {
    pairwise_sum(x) / x.len() as f64
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    s
}

/// `np.median` of a non-empty slice (mean of the two middle values for an even count).
pub(super) fn median(v: &[f64]) -> f64 {
    let s = sorted(v);
    let n = s.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    }
}

/// `np.percentile(v, q)` with numpy's default `linear` method (including numpy's `_lerp`, which
/// interpolates from the upper value when the fraction is at least 0.5).
pub(super) fn percentile(v: &[f64], q: f64) -> f64 {
    let s = sorted(v);
    let n = s.len();
    if n == 0 {
        return f64::NAN;
    }
    let vi = (n - 1) as f64 * (q / 100.0);
    if vi >= (n - 1) as f64 {
        return s[n - 1];
    }
    let prev = vi.floor();
    let gamma = vi - prev;
    let i = prev as usize;
    let (a, b) = (s[i], s[i + 1]);
    let diff = b - a;
    if gamma >= 0.5 {
        b - diff * (1.0 - gamma)
    } else {
        a + diff * gamma
    }
}

/// Maximum-weight assignment on a dense `rows × cols` matrix (row-major), like
/// `scipy.optimize.linear_sum_assignment(-weight)`: returns `min(rows, cols)` pairs
/// `(row, col)` sorted by row.
///
/// Hand-written O(n²·m) Hungarian algorithm (shortest augmenting paths with potentials): the
/// matrices here are the significant-curve counts (a handful), and the weights are floats, which
/// `pathfinding::kuhn_munkres` does not take directly.
pub(super) fn max_weight_assignment(
    weight: &[f64],
    rows: usize,
    cols: usize,
) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    let transpose = rows > cols;
    let (n, m) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    // cost[i][j] for i < n (the smaller side), j < m, minimised.
    let cost = |i: usize, j: usize| -> f64 {
        if transpose {
            -weight[j * cols + i]
        } else {
            -weight[i * cols + j]
        }
    };
    // 1-based arrays as in the classic formulation; p[j] = row assigned to column j (0 = none).
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if used[j] {
                    continue;
                }
                let cur = cost(i0 - 1, j - 1) - u[i0] - v[j];
                if cur < minv[j] {
                    minv[j] = cur;
                    way[j] = j0;
                }
                if minv[j] < delta {
                    delta = minv[j];
                    j1 = j;
                }
            }
            if j1 == 0 {
                // only possible with non-finite weights; stop augmenting this row
                break;
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut pairs: Vec<(usize, usize)> = (1..=m)
        .filter(|&j| p[j] != 0)
        .map(|j| {
            let (i, jj) = (p[j] - 1, j - 1);
            if transpose {
                (jj, i)
            } else {
                (i, jj)
            }
        })
        .collect();
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy() {
        // np.percentile([1, 2, 3, 4], 95) = 3.85 ; np.median = 2.5
        let v = [4.0, 1.0, 3.0, 2.0];
        assert!((percentile(&v, 95.0) - 3.85).abs() < 1e-12);
        assert_eq!(median(&v), 2.5);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(percentile(&[7.0], 95.0), 7.0);
    }

    #[test]
    fn pairwise_sum_is_a_sum() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        assert_eq!(pairwise_sum(&v), 499_500.0);
    }

    #[test]
    fn assignment_maximises() {
        // rows: 2, cols: 3
        let w = [1.0, 5.0, 0.0, 4.0, 6.0, 0.0];
        assert_eq!(max_weight_assignment(&w, 2, 3), vec![(0, 1), (1, 0)]);
        // tall matrix
        let w = [1.0, 4.0, 5.0, 6.0, 0.0, 0.0];
        assert_eq!(max_weight_assignment(&w, 3, 2), vec![(0, 1), (1, 0)]);
    }
}
