/* Symmetric banded matrices (ancf/band.py) in LAPACK's lower band storage: ab[d * n + j] = A[j + d][j],
 * d = 0 .. kd, j = 0 .. n - 1 - d. Cholesky A = L L^T in place, L in the same storage; solves with it;
 * y = A x. Right sides are n x nrhs, by rows. No system headers: sqrt is the compiler's (-fno-math-errno).
 */

static long band_width(long n, long kd, long j) { return kd < n - 1 - j ? kd : n - 1 - j; }

/* Right-looking, as LAPACK's dpbtf2: column j of L, then the trailing band updated by it.
 * 0, or j + 1 where the pivot A_jj is not positive (A is not positive definite). */
long band_cholesky(long n, long kd, double *ab)
{
    for (long j = 0; j < n; j++) {
        double pivot = ab[j];
        if (!(pivot > 0.0))
            return j + 1;
        pivot = __builtin_sqrt(pivot);
        ab[j] = pivot;
        long kn = band_width(n, kd, j);
        double inverse = 1.0 / pivot;
        for (long d = 1; d <= kn; d++)
            ab[d * n + j] *= inverse;
        for (long q = 1; q <= kn; q++) {            /* A[j + p][j + q] -= L[j + p][j] L[j + q][j], p >= q */
            double x = ab[q * n + j];
            for (long p = q; p <= kn; p++)
                ab[(p - q) * n + j + q] -= ab[p * n + j] * x;
        }
    }
    return 0;
}

/* b <- A^{-1} b with A = L L^T from band_cholesky: L y = b forward, L^T x = y backward. */
void band_solve(long n, long kd, const double *ab, long nrhs, double *b)
{
    for (long j = 0; j < n; j++) {
        long kn = band_width(n, kd, j);
        double *bj = b + j * nrhs;
        for (long r = 0; r < nrhs; r++) {
            bj[r] /= ab[j];
            for (long d = 1; d <= kn; d++)
                b[(j + d) * nrhs + r] -= ab[d * n + j] * bj[r];
        }
    }
    for (long j = n - 1; j >= 0; j--) {
        long kn = band_width(n, kd, j);
        double *bj = b + j * nrhs;
        for (long r = 0; r < nrhs; r++) {
            double s = bj[r];
            for (long d = 1; d <= kn; d++)
                s -= ab[d * n + j] * b[(j + d) * nrhs + r];
            bj[r] = s / ab[j];
        }
    }
}

/* y = A x, A symmetric: its lower band and, by symmetry, the upper. */
void band_multiply(long n, long kd, const double *ab, long nrhs, const double *x, double *y)
{
    for (long i = 0; i < n * nrhs; i++)
        y[i] = 0.0;
    for (long j = 0; j < n; j++) {
        long kn = band_width(n, kd, j);
        for (long r = 0; r < nrhs; r++) {
            double xj = x[j * nrhs + r], yj = ab[j] * xj;
            for (long d = 1; d <= kn; d++) {
                double a = ab[d * n + j];
                y[(j + d) * nrhs + r] += a * xj;
                yj += a * x[(j + d) * nrhs + r];
            }
            y[j * nrhs + r] += yj;
        }
    }
}
