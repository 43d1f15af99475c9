/* What ancf's compiled iterations share: the Newton step's dense solve (ancf/newmark_loop.c, ancf/split.c) and
 * ancf/stopping.py's Stagnation rule, their one C definition. No system headers. */

#include "iteration.h"

static double absd(double x) { return x < 0.0 ? -x : x; }

Stagnation stagnation(long window, double factor)
{
    Stagnation s = {window, factor, -1.0, 0};
    return s;
}

/* Record the measure of this iteration; 1 once it is stagnant (ancf.stopping.Stagnation.__call__) */
long stagnant(Stagnation *s, double measure)
{
    if (s->best < 0.0 || measure < s->factor * s->best) {
        if (s->best < 0.0 || measure < s->best) s->best = measure;
        s->since = 0;
    } else {
        s->since++;
    }
    return s->since >= s->window;
}

/* Gaussian elimination with partial pivoting (as LAPACK dgesv): A x = b for an n x n A (row-major), A
 * overwritten; 0 if singular. */
long dense_solve(long n, double *A, double *b)
{
    for (long k = 0; k < n; k++) {
        long piv = k;
        for (long i = k + 1; i < n; i++)
            if (absd(A[i * n + k]) > absd(A[piv * n + k])) piv = i;
        if (A[piv * n + k] == 0.0) return 0;
        if (piv != k) {
            for (long j = 0; j < n; j++) { double t = A[k * n + j]; A[k * n + j] = A[piv * n + j]; A[piv * n + j] = t; }
            double t = b[k]; b[k] = b[piv]; b[piv] = t;
        }
        double inv = 1.0 / A[k * n + k];
        for (long i = k + 1; i < n; i++) {
            double f = A[i * n + k] * inv;
            if (f == 0.0) continue;
            for (long j = k + 1; j < n; j++) A[i * n + j] -= f * A[k * n + j];
            b[i] -= f * b[k];
        }
    }
    for (long k = n - 1; k >= 0; k--) {
        double z = b[k];
        for (long j = k + 1; j < n; j++) z -= A[k * n + j] * b[j];
        b[k] = z / A[k * n + k];
    }
    return 1;
}
