//! A sparse symmetric positive definite solver for the projective-dynamics global step: reverse
//! Cuthill–McKee ordering, then Cholesky `L Lᵀ` in envelope (skyline) storage, factored once and
//! solved for three right-hand sides (x, y, z) at a time.
//!
//! In the envelope of a row every entry from its first nonzero to the diagonal is stored, and
//! the Cholesky factor fills in only there (George & Liu, *Computer Solution of Large Sparse
//! Positive Definite Systems*, 1981, ch. 4). Reverse Cuthill–McKee keeps the envelope of a mesh
//! Laplacian narrow: about twice the grid width for a cloth grid.

use std::collections::VecDeque;

use crate::error::{Error, Result};

/// Reverse Cuthill–McKee ordering of a graph given as adjacency lists: `order[k]` is the vertex
/// placed at position `k`. Each connected component starts from a pseudo-peripheral vertex
/// (the far end of repeated breadth-first searches from a vertex of least degree); neighbours
/// are visited by increasing degree, ties by index, so the ordering is deterministic.
pub fn reverse_cuthill_mckee(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut level = vec![usize::MAX; n];
    let mut by_degree: Vec<usize> = (0..n).collect();
    by_degree.sort_by_key(|&v| (adj[v].len(), v));
    for &seed in &by_degree {
        if placed[seed] {
            continue;
        }
        // Pseudo-peripheral start: move to the farthest vertex of least degree while the
        // eccentricity grows.
        let mut start = seed;
        let mut depth = 0;
        loop {
            let (far, d) = farthest(adj, start, &mut level);
            if d <= depth {
                break;
            }
            depth = d;
            start = far;
        }
        let first = order.len();
        let mut queue = VecDeque::from([start]);
        placed[start] = true;
        let mut next: Vec<usize> = Vec::new();
        while let Some(u) = queue.pop_front() {
            order.push(u);
            next.clear();
            next.extend(adj[u].iter().copied().filter(|&w| !placed[w]));
            next.sort_by_key(|&w| (adj[w].len(), w));
            next.dedup();
            for &w in &next {
                placed[w] = true;
                queue.push_back(w);
            }
        }
        order[first..].reverse();
    }
    order
}

/// The farthest vertex (by breadth-first levels; of least degree, then index, among the last
/// level) from `start`, and its level.
fn farthest(adj: &[Vec<usize>], start: usize, level: &mut [usize]) -> (usize, usize) {
    let mut seen = vec![start];
    level[start] = 0;
    let mut queue = VecDeque::from([start]);
    let mut last = 0;
    while let Some(u) = queue.pop_front() {
        last = level[u];
        for &w in &adj[u] {
            if level[w] == usize::MAX {
                level[w] = level[u] + 1;
                seen.push(w);
                queue.push_back(w);
            }
        }
    }
    let best = seen
        .iter()
        .copied()
        .filter(|&v| level[v] == last)
        .min_by_key(|&v| (adj[v].len(), v))
        .unwrap_or(start);
    for v in seen {
        level[v] = usize::MAX;
    }
    (best, last)
}

/// The Cholesky factor of a symmetric positive definite matrix in envelope storage, with the
/// ordering it was computed in.
#[derive(Debug, Clone)]
pub struct Envelope {
    /// `order[k]`: the unknown at position `k`.
    order: Vec<usize>,
    /// `position[u]`: where unknown `u` is.
    position: Vec<usize>,
    /// First stored column of each row (in the ordering).
    first: Vec<usize>,
    /// Where each row's stored entries start in `values`; the row ends at its diagonal.
    offset: Vec<usize>,
    values: Vec<f64>,
}

impl Envelope {
    /// Factors the `n × n` symmetric matrix given by its diagonal and its strictly off-diagonal
    /// entries `(i, j, a_ij)` (each pair once, either order; repeated pairs add up).
    /// Fails with [`Error::InvalidArgument`] naming `what` when an index is out of range, a
    /// value is not finite or the matrix is not positive definite.
    pub fn factor(
        diagonal: &[f64],
        entries: &[(usize, usize, f64)],
        what: &str,
    ) -> Result<Envelope> {
        let n = diagonal.len();
        let mut adj = vec![Vec::new(); n];
        for &(i, j, a) in entries {
            if i >= n || j >= n || i == j || !a.is_finite() {
                return Err(Error::invalid(
                    what,
                    format!("bad off-diagonal entry ({i}, {j}, {a}) for size {n}"),
                ));
            }
            adj[i].push(j);
            adj[j].push(i);
        }
        let order = reverse_cuthill_mckee(&adj);
        let mut position = vec![0; n];
        for (k, &u) in order.iter().enumerate() {
            position[u] = k;
        }
        let mut first: Vec<usize> = (0..n).collect();
        for &(i, j, _) in entries {
            let (a, b) = (position[i].min(position[j]), position[i].max(position[j]));
            first[b] = first[b].min(a);
        }
        let mut offset = Vec::with_capacity(n + 1);
        let mut total = 0;
        for (r, &f) in first.iter().enumerate() {
            offset.push(total);
            total += r - f + 1;
        }
        offset.push(total);
        let mut values = vec![0.0; total];
        for (u, &d) in diagonal.iter().enumerate() {
            let r = position[u];
            values[offset[r] + r - first[r]] += d;
        }
        for &(i, j, a) in entries {
            let (c, r) = (position[i].min(position[j]), position[i].max(position[j]));
            values[offset[r] + c - first[r]] += a;
        }
        // Row-by-row (bordering) Cholesky: L[r][c] = (A[r][c] − Σ_k L[r][k] L[c][k]) / L[c][c].
        for r in 0..n {
            let (fr, or) = (first[r], offset[r]);
            for c in fr..r {
                let (fc, oc) = (first[c], offset[c]);
                let k0 = fr.max(fc);
                let mut sum = values[or + c - fr];
                for k in k0..c {
                    sum -= values[or + k - fr] * values[oc + k - fc];
                }
                values[or + c - fr] = sum / values[oc + c - fc];
            }
            let mut d = values[or + r - fr];
            for k in fr..r {
                d -= values[or + k - fr] * values[or + k - fr];
            }
            if !(d > 0.0 && d.is_finite()) {
                return Err(Error::invalid(
                    what,
                    format!(
                        "matrix is not positive definite (pivot {d:e} at row {})",
                        order[r]
                    ),
                ));
            }
            values[or + r - fr] = d.sqrt();
        }
        Ok(Envelope {
            order,
            position,
            first,
            offset,
            values,
        })
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Stored entries of the factor (its envelope).
    pub fn stored(&self) -> usize {
        self.values.len()
    }

    /// Solves `A x = b` in place for three right-hand sides at once (`b[u]` holds the three
    /// values of unknown `u`); `work` is scratch of any content, resized as needed.
    pub fn solve3(&self, b: &mut [[f64; 3]], work: &mut Vec<[f64; 3]>) {
        let n = self.len();
        work.clear();
        work.extend(self.order.iter().map(|&u| b[u]));
        let z = work.as_mut_slice();
        for r in 0..n {
            let (fr, or) = (self.first[r], self.offset[r]);
            let row = &self.values[or..or + r - fr + 1];
            let mut s = z[r];
            for (k, &l) in (fr..r).zip(row) {
                s[0] -= l * z[k][0];
                s[1] -= l * z[k][1];
                s[2] -= l * z[k][2];
            }
            let inv = 1.0 / row[r - fr];
            z[r] = [s[0] * inv, s[1] * inv, s[2] * inv];
        }
        for r in (0..n).rev() {
            let (fr, or) = (self.first[r], self.offset[r]);
            let row = &self.values[or..or + r - fr + 1];
            let inv = 1.0 / row[r - fr];
            let x = [z[r][0] * inv, z[r][1] * inv, z[r][2] * inv];
            z[r] = x;
            for (k, &l) in (fr..r).zip(row) {
                z[k][0] -= l * x[0];
                z[k][1] -= l * x[1];
                z[k][2] -= l * x[2];
            }
        }
        for (u, out) in b.iter_mut().enumerate() {
            *out = z[self.position[u]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn rcm_is_a_permutation_and_narrows_a_shuffled_grid() {
        // A 12 x 9 grid numbered in a scrambled order: RCM brings its bandwidth near the width.
        let (nx, ny) = (12, 9);
        let n = nx * ny;
        let label: Vec<usize> = (0..n).map(|k| (k * 37) % n).collect();
        let mut adj = vec![Vec::new(); n];
        for j in 0..ny {
            for i in 0..nx {
                let a = label[i + nx * j];
                if i + 1 < nx {
                    adj[a].push(label[i + 1 + nx * j]);
                    adj[label[i + 1 + nx * j]].push(a);
                }
                if j + 1 < ny {
                    adj[a].push(label[i + nx * (j + 1)]);
                    adj[label[i + nx * (j + 1)]].push(a);
                }
            }
        }
        let order = reverse_cuthill_mckee(&adj);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..n).collect::<Vec<_>>());
        let mut pos = vec![0; n];
        for (k, &u) in order.iter().enumerate() {
            pos[u] = k;
        }
        let band = (0..n)
            .flat_map(|u| adj[u].iter().map(move |&w| (u, w)))
            .map(|(u, w)| pos[u].abs_diff(pos[w]))
            .max()
            .unwrap();
        assert!(band <= 2 * nx.min(ny), "bandwidth {band}");
    }

    #[test]
    fn solves_random_sparse_spd_systems_like_a_dense_cholesky() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        for trial in 0..20 {
            let n = 1 + (uniform(&mut seed) * 60.0) as usize;
            // A weighted graph Laplacian plus a positive diagonal (as the global step has),
            // with a few disconnected pieces.
            let mut entries = Vec::new();
            let mut diagonal: Vec<f64> = (0..n).map(|_| 0.1 + uniform(&mut seed)).collect();
            for _ in 0..(2 * n) {
                let (i, j) = (
                    (uniform(&mut seed) * n as f64) as usize,
                    (uniform(&mut seed) * n as f64) as usize,
                );
                if i != j && uniform(&mut seed) < 0.8 {
                    let k = 1.0 + 1000.0 * uniform(&mut seed);
                    entries.push((i, j, -k));
                    diagonal[i] += k;
                    diagonal[j] += k;
                }
            }
            let mut dense = DMatrix::from_diagonal(&DVector::from_vec(diagonal.clone()));
            for &(i, j, a) in &entries {
                dense[(i, j)] += a;
                dense[(j, i)] += a;
            }
            let f = Envelope::factor(&diagonal, &entries, "test").unwrap();
            let mut b: Vec<[f64; 3]> = (0..n)
                .map(|_| [uniform(&mut seed), uniform(&mut seed), -uniform(&mut seed)])
                .collect();
            let rhs = b.clone();
            f.solve3(&mut b, &mut Vec::new());
            let chol = dense.clone().cholesky().unwrap();
            for c in 0..3 {
                let col = DVector::from_iterator(n, rhs.iter().map(|r| r[c]));
                let x = chol.solve(&col);
                for u in 0..n {
                    let scale = x.amax().max(1e-300);
                    assert!(
                        (b[u][c] - x[u]).abs() <= 1e-9 * scale,
                        "trial {trial}: {} vs {}",
                        b[u][c],
                        x[u]
                    );
                }
            }
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix_and_bad_entries() {
        let err = Envelope::factor(&[1.0, 1.0], &[(0, 1, 2.0)], "system").unwrap_err();
        assert!(err.to_string().contains("system"), "{err}");
        assert!(Envelope::factor(&[1.0], &[(0, 3, 1.0)], "system").is_err());
        assert!(Envelope::factor(&[1.0, 1.0], &[(0, 1, f64::NAN)], "system").is_err());
        assert!(Envelope::factor(&[-1.0], &[], "system").is_err());
    }
}
