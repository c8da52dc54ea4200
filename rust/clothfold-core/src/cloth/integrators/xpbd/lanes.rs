//! The sweep with each group's springs in the lanes of AVX2 vectors: the same IEEE operations
//! as [`project_one`]'s, lane by lane (no fused multiply-add), so the same bits.

use std::arch::x86_64::*;

use nalgebra::Vector3;

use super::{project_one, Constraints, Group};

const _: () = assert!(std::mem::size_of::<Vector3<f64>>() == 3 * 8);

/// The x, y and z of particles `idx` of the packed coordinates `q`.
///
/// # Safety
/// Every `idx[k]` must be a particle of `q`, and the processor must have AVX2.
#[inline(always)]
unsafe fn load(q: *const f64, idx: &[u32; 4]) -> [__m256d; 3] {
    let at = |k: usize| q.add(3 * idx[k] as usize);
    let even = _mm256_insertf128_pd(
        _mm256_castpd128_pd256(_mm_loadu_pd(at(0))),
        _mm_loadu_pd(at(2)),
        1,
    );
    let odd = _mm256_insertf128_pd(
        _mm256_castpd128_pd256(_mm_loadu_pd(at(1))),
        _mm_loadu_pd(at(3)),
        1,
    );
    [
        _mm256_unpacklo_pd(even, odd),
        _mm256_unpackhi_pd(even, odd),
        _mm256_set_pd(*at(3).add(2), *at(2).add(2), *at(1).add(2), *at(0).add(2)),
    ]
}

/// Writes `v` to particles `idx` of `q`.
///
/// # Safety
/// As [`load`].
#[inline(always)]
unsafe fn store(q: *mut f64, idx: &[u32; 4], v: [__m256d; 3]) {
    let at = |k: usize| q.add(3 * idx[k] as usize);
    let even = _mm256_unpacklo_pd(v[0], v[1]);
    let odd = _mm256_unpackhi_pd(v[0], v[1]);
    _mm_storeu_pd(at(0), _mm256_castpd256_pd128(even));
    _mm_storeu_pd(at(2), _mm256_extractf128_pd(even, 1));
    _mm_storeu_pd(at(1), _mm256_castpd256_pd128(odd));
    _mm_storeu_pd(at(3), _mm256_extractf128_pd(odd, 1));
    let mut z = [0.0; 4];
    _mm256_storeu_pd(z.as_mut_ptr(), v[2]);
    for (k, &zk) in z.iter().enumerate() {
        *at(k).add(2) = zk;
    }
}

/// Projects a group's four springs at once.
///
/// # Safety
/// The group's particles must be particles of `p` and `x_prev`, and the processor must have
/// AVX2.
#[inline(always)]
unsafe fn project(g: &Group, p: *mut f64, x_prev: *const f64) {
    let pi = load(p, &g.i);
    let pj = load(p, &g.j);
    let xi = load(x_prev, &g.i);
    let xj = load(x_prev, &g.j);
    let d = [0, 1, 2].map(|c| _mm256_sub_pd(pj[c], pi[c]));
    let v =
        [0, 1, 2].map(|c| _mm256_add_pd(_mm256_sub_pd(_mm256_sub_pd(pj[c], xj[c]), pi[c]), xi[c]));
    let square = |a: [__m256d; 3], b: [__m256d; 3]| {
        _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
            _mm256_mul_pd(a[2], b[2]),
        )
    };
    let l = _mm256_sqrt_pd(square(d, d));
    let inv = _mm256_div_pd(_mm256_set1_pd(1.0), l);
    let n = d.map(|dc| _mm256_mul_pd(dc, inv));
    let relative = square(v, n);
    let rest = _mm256_load_pd(g.rest.as_ptr());
    let damping = _mm256_load_pd(g.damping.as_ptr());
    let inv_den = _mm256_load_pd(g.inv_denominator.as_ptr());
    let stretch = _mm256_add_pd(_mm256_sub_pd(l, rest), _mm256_mul_pd(damping, relative));
    let dl = _mm256_mul_pd(_mm256_xor_pd(stretch, _mm256_set1_pd(-0.0)), inv_den);
    let si = _mm256_mul_pd(_mm256_load_pd(g.wi.as_ptr()), dl);
    let sj = _mm256_mul_pd(_mm256_load_pd(g.wj.as_ptr()), dl);
    let zero = _mm256_setzero_pd();
    let active = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_NEQ_UQ>(inv_den, zero),
        _mm256_cmp_pd::<_CMP_NEQ_UQ>(l, zero),
    );
    let new_i = [0, 1, 2]
        .map(|c| _mm256_blendv_pd(pi[c], _mm256_sub_pd(pi[c], _mm256_mul_pd(n[c], si)), active));
    let new_j = [0, 1, 2]
        .map(|c| _mm256_blendv_pd(pj[c], _mm256_add_pd(pj[c], _mm256_mul_pd(n[c], sj)), active));
    store(p, &g.i, new_i);
    store(p, &g.j, new_j);
}

/// The sweep, groups in vector lanes.
///
/// # Safety
/// The processor must have AVX2 (the particles are checked).
#[target_feature(enable = "avx2")]
pub(super) unsafe fn sweep(
    c: &Constraints,
    w: &[f64],
    p: &mut [Vector3<f64>],
    x_prev: &[Vector3<f64>],
) {
    assert!(c.particles <= p.len() && c.particles <= x_prev.len() && c.particles <= w.len());
    for bounds in c.levels.windows(2) {
        let (q, x) = (p.as_mut_ptr() as *mut f64, x_prev.as_ptr() as *const f64);
        for g in &c.groups[bounds[0].0..bounds[1].0] {
            // SAFETY: every particle of every group is below `c.particles` (checked above),
            // a group's particles are distinct, and the processor has AVX2.
            unsafe { project(g, q, x) };
        }
        for r in &c.singles[bounds[0].1..bounds[1].1] {
            project_one(r, w, p, x_prev);
        }
    }
}
