//! The relabelings that map a closed ring of markers (a towel's edge) onto itself.

/// The relabelings of a closed ring of `n` markers that map it onto itself as a polygon with the
/// given corner indices: cyclic shifts and reversals that send corners to corners and keep the
/// number of markers along each edge. A rectangle (unequal sides) has 4, a square 8.
///
/// Each returned permutation `p` relabels marker `i` as `p[i]`; the identity comes first.
pub fn ring_permutations(n: usize, corners: &[usize]) -> Vec<Vec<usize>> {
    let mut sorted: Vec<usize> = corners.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let is_corner = |i: usize| sorted.binary_search(&i).is_ok();
    let mut out = Vec::new();
    for reverse in [false, true] {
        for shift in 0..n {
            let p: Vec<usize> = (0..n)
                .map(|i| {
                    if reverse {
                        (shift + n - i) % n
                    } else {
                        (i + shift) % n
                    }
                })
                .collect();
            if (0..n).all(|i| is_corner(i) == is_corner(p[i])) {
                out.push(p);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_and_square_rings() {
        // 28 markers, sides of 9 and 5 segments: corners at 0, 9, 14, 23.
        assert_eq!(ring_permutations(28, &[0, 9, 14, 23]).len(), 4);
        // 28 markers, all sides 7 segments.
        assert_eq!(ring_permutations(28, &[0, 7, 14, 21]).len(), 8);
        assert_eq!(
            ring_permutations(28, &[0, 9, 14, 23])[0],
            (0..28).collect::<Vec<_>>()
        );
    }
}
