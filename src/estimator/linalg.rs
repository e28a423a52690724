//! Dense linear algebra on fixed-size matrices that nalgebra's generic API does not give
//! const-generic code: symmetric eigen-decompositions, the nearest SPD matrix with bounded
//! eigenvalues, and a balanced matrix exponential.

use nalgebra::{balancing, SMatrix, SVector};

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: returns (V, λ)
/// with A = V diag(λ) Vᵀ. Written here because nalgebra's `symmetric_eigen` needs
/// type-level dimension bounds that const-generic code cannot state; for the 4×4 and 5×5
/// matrices of this crate a few sweeps reach machine precision.
pub fn symmetric_eigen<const N: usize>(
    a: &SMatrix<f64, N, N>,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let mut a = (a + a.transpose()) * 0.5;
    let mut v = SMatrix::<f64, N, N>::identity();
    for _sweep in 0..50 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)].powi(2))
            .sum();
        let scale: f64 = a.diagonal().map(|d| d * d).sum();
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // Rotation angle that zeroes a[p,q] (Golub & Van Loan, Alg. 8.4.1).
                let tau = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let t = if tau == 0.0 { 1.0 } else { t };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..N {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    (v, a.diagonal())
}

/// √(a² + b²) without overflow (Numerical Recipes' `pythag`; libm's hypot costs more).
fn pythag(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    if a > b {
        a * (1.0 + (b / a) * (b / a)).sqrt()
    } else if b == 0.0 {
        0.0
    } else {
        b * (1.0 + (a / b) * (a / b)).sqrt()
    }
}

/// Eigen-decomposition of a symmetric matrix by Householder tridiagonalization and the
/// implicit QL algorithm (Numerical Recipes' tred2 + tqli, 0-based), (V, λ) with
/// A = V diag(λ) Vᵀ in no particular order. Cheaper than [`symmetric_eigen`]'s Jacobi
/// sweeps for the 4×4 covariances projected at every step; None if QL has not converged in
/// 30 iterations per eigenvalue, where the caller falls back to Jacobi.
fn symmetric_eigen_ql<const N: usize>(
    m: &SMatrix<f64, N, N>,
) -> Option<(SMatrix<f64, N, N>, SVector<f64, N>)> {
    let mut z = [[0.0_f64; N]; N];
    for (i, row) in z.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = 0.5 * (m[(i, j)] + m[(j, i)]);
        }
    }
    let (mut d, mut e) = ([0.0_f64; N], [0.0_f64; N]);
    // tred2: z becomes the orthogonal transformation, d and e the tridiagonal matrix.
    for i in (1..N).rev() {
        let l = i - 1;
        let mut h = 0.0;
        let scale: f64 = if l > 0 {
            z[i][..i].iter().map(|v| v.abs()).sum()
        } else {
            0.0
        };
        if l == 0 || scale == 0.0 {
            e[i] = z[i][l];
        } else {
            for v in z[i][..i].iter_mut() {
                *v /= scale;
                h += *v * *v;
            }
            let f = z[i][l];
            let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
            e[i] = scale * g;
            h -= f * g;
            z[i][l] = f - g;
            let mut f = 0.0;
            for j in 0..i {
                z[j][i] = z[i][j] / h;
                let mut g = 0.0;
                for (zjk, zik) in z[j][..=j].iter().zip(&z[i][..=j]) {
                    g += zjk * zik;
                }
                for (row, zik) in z[j + 1..i].iter().zip(&z[i][j + 1..i]) {
                    g += row[j] * zik;
                }
                e[j] = g / h;
                f += e[j] * z[i][j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                let f = z[i][j];
                let g = e[j] - hh * f;
                e[j] = g;
                for k in 0..=j {
                    z[j][k] -= f * e[k] + g * z[i][k];
                }
            }
        }
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for i in 0..N {
        if d[i] != 0.0 {
            for j in 0..i {
                let g: f64 = (0..i).map(|k| z[i][k] * z[k][j]).sum();
                for row in z[..i].iter_mut() {
                    row[j] -= g * row[i];
                }
            }
        }
        d[i] = z[i][i];
        z[i][i] = 1.0;
        for row in z[..i].iter_mut() {
            row[i] = 0.0;
        }
        z[i][..i].fill(0.0);
    }
    // tqli: implicit QL with Wilkinson-type shifts, rotations accumulated into z.
    for i in 1..N {
        e[i - 1] = e[i];
    }
    e[N - 1] = 0.0;
    for l in 0..N {
        let mut iterations = 0;
        loop {
            let mut m = l;
            while m < N - 1 && e[m].abs() > f64::EPSILON * (d[m].abs() + d[m + 1].abs()) {
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            if iterations > 30 {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = pythag(g, 1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut underflow = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = pythag(f, g);
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                for row in z.iter_mut() {
                    let f = row[i + 1];
                    row[i + 1] = s * row[i] + c * f;
                    row[i] = c * row[i] - s * f;
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Some((
        SMatrix::<f64, N, N>::from_fn(|i, j| z[i][j]),
        SVector::<f64, N>::from_fn(|i, _| d[i]),
    ))
}

/// Symmetric eigenvalue clipping: the nearest (Frobenius) symmetric matrix with
/// eigenvalues in `[lo, hi]`. Non-finite input falls back to `lo·I`.
pub fn project_spd<const N: usize>(m: &SMatrix<f64, N, N>, lo: f64, hi: f64) -> SMatrix<f64, N, N> {
    if !m.iter().all(|v| v.is_finite()) {
        return SMatrix::<f64, N, N>::identity() * lo;
    }
    // Fast path, the common case at every step: when sym − lo·I and hi·I − sym are both
    // positive definite, every eigenvalue already lies in (lo, hi) and the projection is the
    // symmetrized matrix itself. Two Cholesky factorizations certify that for a fraction of
    // the cost of an eigen-decomposition.
    let sym = (m + m.transpose()) * 0.5;
    let eye = SMatrix::<f64, N, N>::identity();
    if (sym - eye * lo).cholesky().is_some() && (eye * hi - sym).cholesky().is_some() {
        return sym;
    }
    let (v, lambda) = symmetric_eigen_ql(m).unwrap_or_else(|| symmetric_eigen(m));
    let clipped = SMatrix::<f64, N, N>::from_diagonal(&lambda.map(|l| l.clamp(lo, hi)));
    let r = v * clipped * v.transpose();
    (r + r.transpose()) * 0.5
}

/// exp(M) of the actuator's augmented 7×7 matrix [[A, b], [0, 0]]·dt, balanced first: the
/// actuator mixes radians, metres and newtons over 14 orders of magnitude, and balancing
/// keeps scaling-and-squaring accurate. Concrete in size: nalgebra's `exp` needs dimension
/// bounds that const-generic code cannot state.
pub fn expm_balanced(m: &SMatrix<f64, 7, 7>) -> SMatrix<f64, 7, 7> {
    let mut b = *m;
    let d = balancing::balance_parlett_reinsch(&mut b);
    let mut e = b.exp();
    balancing::unbalance(&mut e, &d);
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix4;

    /// Deterministic uniform numbers in [−0.5, 0.5) (an LCG: no test dependency on a seeded RNG).
    fn uniform_from(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The eigen-decomposition path of `project_spd`, without the Cholesky fast path.
    fn project_by_eigen(m: &Matrix4<f64>, lo: f64, hi: f64) -> Matrix4<f64> {
        let (v, lambda) = symmetric_eigen(m);
        let r = v * Matrix4::from_diagonal(&lambda.map(|l| l.clamp(lo, hi))) * v.transpose();
        (r + r.transpose()) * 0.5
    }

    #[test]
    fn ql_and_jacobi_agree_on_eigenpairs() {
        // Spectra spanning 9 decades (as P and Q̂ do), a diagonal, a repeated eigenvalue
        // and the zero matrix. Both decompositions must reconstruct A and be orthogonal to
        // 1e-13 (a few hundred ε: the Householder/QL and Jacobi error bounds), and give the
        // same sorted eigenvalues to 1e-13·‖A‖.
        let mut uniform = uniform_from(3);
        let mut cases: Vec<Matrix4<f64>> = (0..200)
            .map(|i| {
                let a = Matrix4::from_fn(|_, _| uniform());
                let d = Matrix4::from_diagonal(&nalgebra::Vector4::new(
                    1.0,
                    1e-3,
                    -1e-5,
                    1e-9 * i as f64,
                ));
                a * d * a.transpose()
            })
            .collect();
        cases.push(Matrix4::from_diagonal(&nalgebra::Vector4::new(
            3.0, -1.0, 2.0, 0.5,
        )));
        cases.push(Matrix4::repeat(0.99) + Matrix4::identity() * 0.01);
        cases.push(Matrix4::zeros());
        for m in &cases {
            let norm = m.abs().max().max(1e-300);
            let (vq, lq) = symmetric_eigen_ql(m).expect("QL converges");
            let (vj, lj) = symmetric_eigen(m);
            for (v, l) in [(vq, lq), (vj, lj)] {
                assert!(
                    (v * Matrix4::from_diagonal(&l) * v.transpose() - m)
                        .abs()
                        .max()
                        <= 1e-13 * norm
                );
                assert!((v.transpose() * v - Matrix4::identity()).abs().max() <= 1e-13);
            }
            let (mut a, mut b) = (lq.as_slice().to_vec(), lj.as_slice().to_vec());
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-13 * norm, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn cholesky_fast_path_agrees_with_eigenvalue_clipping() {
        // Covariances inside the bounds (fast path), straddling them and outside (eigen
        // path): the two must agree to rounding, 1e-13 relative to the bound (the Jacobi
        // reconstruction V Λ Vᵀ itself carries errors of a few ε·‖m‖).
        let mut uniform = uniform_from(1);
        for scale in [1e-6, 1e-3, 0.1, 0.5, 2.0] {
            for _ in 0..50 {
                let a = Matrix4::from_fn(|_, _| uniform());
                let m = a * a.transpose() * scale + Matrix4::identity() * 1e-9;
                for (lo, hi) in [(0.0, 1.0), (1e-8, 1e-2), (1e-4, 1e4)] {
                    let fast = project_spd(&m, lo, hi);
                    let slow = project_by_eigen(&m, lo, hi);
                    let err = (fast - slow).abs().max();
                    assert!(
                        err <= 1e-13 * hi.max(m.abs().max()),
                        "scale {scale} [{lo}, {hi}]: {err:e}"
                    );
                }
            }
        }
    }
}
