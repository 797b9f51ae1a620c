//! A dense complex LU factorisation with partial pivoting, for the small `n×n` systems
//! `A_k = K − (kω)² M + j kω C` (one per harmonic). Hand-written because the systems are tiny
//! (n ≈ 7) and solved millions of times: one buffer, no per-operation allocation.

use nalgebra::Complex;

pub type C64 = Complex<f64>;

/// `P A = L U` stored in place (unit lower `L` below the diagonal, `U` on and above it).
#[derive(Clone, Debug)]
pub struct ComplexLu {
    n: usize,
    /// Row-major.
    lu: Vec<C64>,
    pivot: Vec<usize>,
}

impl ComplexLu {
    /// Factorises the row-major `n×n` matrix `a`. `None` if it is singular.
    pub fn new(n: usize, mut lu: Vec<C64>) -> Option<ComplexLu> {
        debug_assert_eq!(lu.len(), n * n);
        let mut pivot = vec![0; n];
        for k in 0..n {
            let mut p = k;
            let mut best = lu[k * n + k].norm_sqr();
            for i in k + 1..n {
                let v = lu[i * n + k].norm_sqr();
                if v > best {
                    (p, best) = (i, v);
                }
            }
            if best == 0.0 || !best.is_finite() {
                return None;
            }
            pivot[k] = p;
            if p != k {
                let (top, bottom) = lu.split_at_mut(p * n);
                top[k * n..k * n + n].swap_with_slice(&mut bottom[..n]);
            }
            let inv = recip(lu[k * n + k]);
            let (upper, lower) = lu.split_at_mut((k + 1) * n);
            let pivot_row = &upper[k * n + k + 1..k * n + n];
            for row in lower.chunks_exact_mut(n) {
                let factor = row[k] * inv;
                row[k] = factor;
                for (x, &u) in row[k + 1..].iter_mut().zip(pivot_row) {
                    *x -= factor * u;
                }
            }
        }
        Some(ComplexLu { n, lu, pivot })
    }

    /// Solves `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [C64]) {
        let n = self.n;
        for (k, &p) in self.pivot.iter().enumerate() {
            b.swap(k, p);
        }
        for (i, row) in self.lu.chunks_exact(n).enumerate().skip(1) {
            let s = row[..i].iter().zip(&b[..i]).fold(b[i], |s, (l, x)| s - l * x);
            b[i] = s;
        }
        for (i, row) in self.lu.chunks_exact(n).enumerate().rev() {
            let s = row[i + 1..].iter().zip(&b[i + 1..]).fold(b[i], |s, (u, x)| s - u * x);
            b[i] = s / row[i];
        }
    }
}

/// `1/z` with one real division (`num_complex`'s `inv` and `/` take two).
#[inline]
fn recip(z: C64) -> C64 {
    let r = 1.0 / z.norm_sqr();
    C64::new(z.re * r, -z.im * r)
}

/// `|re| + |im|`, LAPACK's pivoting measure for complex numbers.
fn abs1(z: C64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// Householder reduction of a real symmetric `n×n` matrix (row-major `a`) to tridiagonal form,
/// `A = Q T Qᵀ`. Returns `(Q row-major, diagonal of T, sub-diagonal of T)`, signs kept.
pub fn tridiagonalize(n: usize, mut a: Vec<f64>) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        // Reflect x = A[k, k+1..] (= the column below the diagonal) onto −sign(x₀)‖x‖ e₁.
        let x = &a[k * n + k + 1..(k + 1) * n];
        let norm = x.iter().map(|t| t * t).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if x[0] > 0.0 { -norm } else { norm };
        let vk = &mut v[k + 1..];
        vk.copy_from_slice(x);
        vk[0] -= alpha;
        let vnorm = vk.iter().map(|t| t * t).sum::<f64>().sqrt();
        vk.iter_mut().for_each(|t| *t /= vnorm);
        // A ← A − v wᵀ − w vᵀ with w = 2(Av − (vᵀAv) v), on rows and columns k..n (v_k = 0).
        v[k] = 0.0;
        for (i, row) in a.chunks_exact(n).enumerate().skip(k) {
            w[i] = row[k + 1..].iter().zip(&v[k + 1..]).map(|(r, t)| r * t).sum();
        }
        let c: f64 = v[k + 1..].iter().zip(&w[k + 1..]).map(|(t, u)| t * u).sum();
        for (wi, vi) in w[k..].iter_mut().zip(&v[k..]) {
            *wi = 2.0 * (*wi - c * vi);
        }
        for (i, row) in a.chunks_exact_mut(n).enumerate().skip(k) {
            let (vi, wi) = (v[i], w[i]);
            for ((r, vj), wj) in row[k..].iter_mut().zip(&v[k..]).zip(&w[k..]) {
                *r -= vi * wj + wi * vj;
            }
        }
        // Q ← Q (I − 2 v vᵀ).
        for row in q.chunks_exact_mut(n) {
            let dot: f64 = row[k + 1..].iter().zip(&v[k + 1..]).map(|(r, t)| r * t).sum();
            for (r, t) in row[k + 1..].iter_mut().zip(&v[k + 1..]) {
                *r -= 2.0 * dot * t;
            }
        }
    }
    let diagonal = (0..n).map(|i| a[i * n + i]).collect();
    let sub = (0..n.saturating_sub(1)).map(|i| a[(i + 1) * n + i]).collect();
    (q, diagonal, sub)
}

/// LU factorisations with partial pivoting (LAPACK's `zgttrf`) of a family of `count` complex
/// tridiagonal `n×n` matrices, solved together by [`TridiagonalFamily::solve`] (`zgttrs`).
///
/// Stored element-major (`[i * count + m]` for matrix `m`): the members are independent, so the
/// loops run over the members innermost and the processor overlaps their dependency chains.
#[derive(Clone, Debug)]
pub struct TridiagonalFamily {
    n: usize,
    count: usize,
    lower: Vec<C64>,
    /// Reciprocals of U's diagonal.
    diagonal_inv: Vec<C64>,
    upper: Vec<C64>,
    upper2: Vec<C64>,
    swapped: Vec<bool>,
}

impl TridiagonalFamily {
    /// Factorises matrices with sub-diagonal `lower[i * count + m]` (row i+1, column i),
    /// `diagonal[i * count + m]` and super-diagonal `upper[i * count + m]` (row i, column i+1);
    /// `lower` and `upper` hold `(n − 1) · count` entries. `Err(m)` if member `m` is singular.
    pub fn new(n: usize, count: usize, mut lower: Vec<C64>, mut d: Vec<C64>, mut upper: Vec<C64>) -> Result<TridiagonalFamily, usize> {
        let zero = C64::new(0.0, 0.0);
        // Padded to n rows so that every row can be sliced alike.
        lower.resize(n * count, zero);
        upper.resize(n * count, zero);
        let mut upper2 = vec![zero; n * count];
        let mut swapped = vec![false; n.saturating_sub(1) * count];
        for i in 0..n.saturating_sub(1) {
            for m in 0..count {
                let (a, b) = (i * count + m, (i + 1) * count + m);
                if abs1(d[a]) >= abs1(lower[a]) {
                    if d[a] != zero {
                        let fact = lower[a] * recip(d[a]);
                        lower[a] = fact;
                        d[b] -= fact * upper[a];
                    }
                } else {
                    let fact = d[a] * recip(lower[a]);
                    d[a] = lower[a];
                    lower[a] = fact;
                    let temp = upper[a];
                    upper[a] = d[b];
                    d[b] = temp - fact * d[b];
                    if i + 2 < n {
                        upper2[a] = upper[b];
                        upper[b] = -fact * upper[b];
                    }
                    swapped[a] = true;
                }
            }
        }
        if let Some(e) = d.iter().position(|x| *x == zero || !x.re.is_finite() || !x.im.is_finite()) {
            return Err(e % count);
        }
        let diagonal_inv = d.iter().map(|&x| recip(x)).collect();
        Ok(TridiagonalFamily { n, count, lower, diagonal_inv, upper, upper2, swapped })
    }

    /// Solves `A_m x_m = b_m` for every member in place, `b[i * count + m]`.
    pub fn solve(&self, b: &mut [C64]) {
        let (n, c) = (self.n, self.count);
        for i in 0..n.saturating_sub(1) {
            let (head, tail) = b.split_at_mut((i + 1) * c);
            let (bi, bn) = (&mut head[i * c..], &mut tail[..c]);
            let (lower, swapped) = (&self.lower[i * c..(i + 1) * c], &self.swapped[i * c..(i + 1) * c]);
            for (((x, y), &l), &s) in bi.iter_mut().zip(bn.iter_mut()).zip(lower).zip(swapped) {
                if s {
                    let temp = *x;
                    *x = *y;
                    *y = temp - l * *x;
                } else {
                    *y -= l * *x;
                }
            }
        }
        for i in (0..n).rev() {
            let (head, tail) = b.split_at_mut((i + 1) * c);
            let bi = &mut head[i * c..];
            let range = i * c..(i + 1) * c;
            let (du, du2, inv) = (&self.upper[range.clone()], &self.upper2[range.clone()], &self.diagonal_inv[range]);
            if i + 2 < n {
                let (x1, x2) = tail[..2 * c].split_at(c);
                for m in 0..c {
                    bi[m] = (bi[m] - du[m] * x1[m] - du2[m] * x2[m]) * inv[m];
                }
            } else if i + 1 < n {
                for m in 0..c {
                    bi[m] = (bi[m] - du[m] * tail[m]) * inv[m];
                }
            } else {
                for m in 0..c {
                    bi[m] *= inv[m];
                }
            }
        }
    }

    /// Solves every member against the same right-hand side `rhs` (length n); the solutions
    /// come back member-major (`x[m * n + i]`).
    pub fn solve_shared(&self, rhs: &[C64]) -> Vec<C64> {
        let (n, c) = (self.n, self.count);
        let mut b: Vec<C64> = Vec::with_capacity(n * c);
        for &v in rhs {
            b.extend(std::iter::repeat_n(v, c));
        }
        self.solve(&mut b);
        let mut out = vec![C64::new(0.0, 0.0); c * n];
        for (i, row) in b.chunks_exact(c).enumerate() {
            for (m, &v) in row.iter().enumerate() {
                out[m * n + i] = v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn solves_like_nalgebra_on_a_matrix_that_needs_pivoting() {
        let n = 5;
        let a = DMatrix::from_fn(n, n, |i, j| C64::new(((i * 7 + j * 3) % 5) as f64 - 2.0, if i == j { 0.0 } else { 0.1 * (i + j) as f64 }));
        let b: Vec<C64> = (0..n).map(|i| C64::new(i as f64, 1.0 - i as f64)).collect();
        let row_major: Vec<C64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
        let lu = ComplexLu::new(n, row_major).expect("regular");
        let mut x = b.clone();
        lu.solve_in_place(&mut x);
        let expected = a.clone().lu().solve(&nalgebra::DVector::from_vec(b)).unwrap();
        for (u, v) in x.iter().zip(expected.iter()) {
            assert!((u - v).norm() < 1e-12 * v.norm().max(1.0), "{u} vs {v}");
        }
    }

    #[test]
    fn tridiagonal_family_solves_like_dense_lu_with_and_without_pivoting() {
        let n = 7;
        for shift in [0.0, 3.0, -50.0] {
            let lower: Vec<C64> = (0..n - 1).map(|i| C64::new(5.0 + i as f64, 0.3)).collect();
            let upper: Vec<C64> = (0..n - 1).map(|i| C64::new(-2.0 + 0.5 * i as f64, -0.1)).collect();
            let diagonal: Vec<C64> = (0..n).map(|i| C64::new(shift + (i % 3) as f64 - 1.0, 0.01)).collect();
            let dense = DMatrix::from_fn(n, n, |i, j| match j as isize - i as isize {
                0 => diagonal[i],
                1 => upper[i],
                -1 => lower[j],
                _ => C64::new(0.0, 0.0),
            });
            let b: Vec<C64> = (0..n).map(|i| C64::new(1.0 + i as f64, -(i as f64))).collect();
            let expected = dense.lu().solve(&nalgebra::DVector::from_vec(b.clone())).unwrap();
            // Member 0: a well-conditioned matrix; member 1: the one under test.
            let interleave = |first: C64, v: &[C64]| v.iter().flat_map(|&x| [first, x]).collect::<Vec<_>>();
            let one = C64::new(1.0, 0.0);
            let family = TridiagonalFamily::new(n, 2, interleave(one, &lower), interleave(one + one + one, &diagonal), interleave(one, &upper)).expect("regular");
            let x = &family.solve_shared(&b)[n..];
            for (u, v) in x.iter().zip(expected.iter()) {
                assert!((u - v).norm() < 1e-12 * v.norm().max(1.0), "shift {shift}: {u} vs {v}");
            }
        }
    }

    #[test]
    fn tridiagonal_reduction_recomposes_the_matrix() {
        let n = 7;
        let a: Vec<f64> = (0..n * n).map(|e| { let (i, j) = (e / n, e % n); ((i * j + i + j) % 7) as f64 - 3.0 + if i == j { 10.0 } else { 0.0 } }).collect();
        let (q, d, e) = tridiagonalize(n, a.clone());
        let qm = DMatrix::from_row_slice(n, n, &q);
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { d[i] } else if i == j + 1 { e[j] } else if j == i + 1 { e[i] } else { 0.0 });
        let back = &qm * t * qm.transpose();
        let orth = &qm * qm.transpose() - DMatrix::identity(n, n);
        assert!(orth.norm() < 1e-14, "Q orthogonal");
        for (x, y) in back.iter().zip(DMatrix::from_row_slice(n, n, &a).iter()) {
            assert!((x - y).abs() < 1e-13, "{x} vs {y}");
        }
    }

    #[test]
    fn singular_matrix_is_refused() {
        let z = C64::new(0.0, 0.0);
        let one = C64::new(1.0, 0.0);
        assert!(ComplexLu::new(2, vec![one, one, one, one]).is_none());
        assert!(ComplexLu::new(2, vec![z, z, z, one]).is_none());
    }
}
