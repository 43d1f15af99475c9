/* The Newmark time loop of ancf/dynamics.py (eqs. 58-62) for its three methods, "newton", "frozen-tangent" and
 * "split" (each step by the paper's split iteration, ancf/split.c),
 * compiled (ancf/compiled.py builds it with the system's C compiler and loads it with ctypes).
 *
 * One step t_n -> t_{n+1} of size h, Newmark's beta and gamma (eqs. 59, 60; ancf.dynamics BETA, GAMMA), fixed-frame coordinates e,
 * the prescribed angle phi(t) (eqs. 34-35), R = R(phi_{n+1}), P = I (x) R:
 *
 *   d   = e_n + h v_n + (1/2 - beta) h^2 a_n - e0(phi_{n+1})            predictor (eq. 60)
 *   b   = M P^T d / (beta h^2) + Q_g(floating) [- K_sigma u_n]            (M commutes with P)
 *   y   = A^{-1} b,   A = M / (beta h^2) + K                              (K_bar of eq. 62, constant)
 *   F   = u_E - R_b y_E - W_g g(u_E, lambda) = 0,  C(e0 + u, t) = 0        19 equations (docs/newmark_step.md)
 *   u   = P (y + Z R_b^T g),  u_E = the Newton solution,  a = (u - d) / (beta h^2),  v = v_n + h (a_n + a) / 2
 *
 * with E the 12 local coordinates (A1 r, A1 r_y, A2 r, A2 r_y; ancf/constraints.py), Z = A^{-1} E,
 * W = E^T Z, W_g = R_b W R_b^T, and g = Q_M - C_x^T lambda the local force (eqs. 29-36). The Newton
 * iteration is the method "newton" (exact tangent) or "frozen-tangent" (docs/newmark_step.md), with the
 * stopping rule of ancf/stopping.py. No system headers, no libm: cos and sin come in as arrays; the build needs only `cc`.
 */

#define N_EQ (N_LOCAL + N_CONS)  /* the Newton iteration's equations */

void constraint_terms(const double *x, const double *lam, double H, double moment, double px, double py,
                      double *C, double *J, double *g, double *G);       /* ancf/constraints.c */
void constraint_value(const double *x, double H, double px, double py, double *C);
#include "layout.h"                                                 /* the sizes and structs ancf/compiled.py checks */
#include "iteration.h"                                              /* ancf/iteration.c */

static double absd(double x) { return x < 0.0 ? -x : x; }

static double max_abs(const double *x, int n)          /* NaN if any is NaN */
{
    double m = 0.0;
    for (int i = 0; i < n; i++) {
        if (x[i] != x[i]) return x[i];
        if (absd(x[i]) > m) m = absd(x[i]);
    }
    return m;
}

/* y = R x (forward) or R^T x for every 3-vector, R = [[c, -s, 0], [s, c, 0], [0, 0, 1]] (problem.boom.frame) */
static void turn(double *y, const double *x, long n_vec, double c, double s, int forward)
{
    double sg = forward ? s : -s;
    for (long i = 0; i < n_vec; i++) {
        double x0 = x[3 * i], x1 = x[3 * i + 1];
        y[3 * i] = c * x0 - sg * x1;
        y[3 * i + 1] = sg * x0 + c * x1;
        y[3 * i + 2] = x[3 * i + 2];
    }
}

/* y += alpha (k (x) I_3) x */
static void csr_add(double *y, double alpha, const Csr *k, const double *x, long n_vec)
{
    for (long i = 0; i < n_vec; i++) {
        double y0 = 0.0, y1 = 0.0, y2 = 0.0;
        for (long j = k->ptr[i]; j < k->ptr[i + 1]; j++) {
            const double *xj = x + 3 * k->idx[j];
            y0 += k->val[j] * xj[0];
            y1 += k->val[j] * xj[1];
            y2 += k->val[j] * xj[2];
        }
        y[3 * i] += alpha * y0;
        y[3 * i + 1] += alpha * y1;
        y[3 * i + 2] += alpha * y2;
    }
}

/* x = A^{-1} x with A = L L^T: LAPACK dpbtrs's two sweeps, on L's nonzeros only, each row's sum gathered (no
 * stores that the next row waits for) and the diagonal's reciprocal multiplied. A falls apart into independent
 * sets of coordinates, so most of its band is zero in L too. */
static void cholesky_solve(long n, const Csr *lower, const Csr *upper, const double *inv, double *x)
{
    for (long j = 0; j < n; j++) {                                      /* L z = x */
        double z = x[j];
        for (long k = lower->ptr[j]; k < lower->ptr[j + 1]; k++) z -= lower->val[k] * x[lower->idx[k]];
        x[j] = z * inv[j];
    }
    for (long j = n - 1; j >= 0; j--) {                                 /* L^T x = z */
        double z = x[j];
        for (long k = upper->ptr[j]; k < upper->ptr[j + 1]; k++) z -= upper->val[k] * x[upper->idx[k]];
        x[j] = z * inv[j];
    }
}

/* Newton on the condensed step (docs/newmark_step.md). Returns the iterations, or -1 (no convergence)
 * or -2 (singular); res = {max |F|, max |C|} at the end. */
static int iterate(const Problem *p, const double *x0, const double *y_loc, double W_g[N_LOCAL][N_LOCAL],
                   double px, double py, double *u, double *lam, double *g, double *res)
{
    double tol_u = p->tol * p->length, tol_c = p->constraint_tol * p->length;
    double C[N_CONS], J[N_CONS][N_LOCAL], G[N_LOCAL][N_LOCAL], F[N_LOCAL], x[N_LOCAL];   /* row-major */
    double A[N_EQ][N_EQ], rhs[N_EQ];
    Stagnation stall = stagnation(p->window, p->factor);                /* ancf.stopping.Stagnation */
    for (int it = 0; it <= p->max_iter; it++) {
        for (int i = 0; i < N_LOCAL; i++) x[i] = x0[i] + u[i];
        constraint_terms(x, lam, p->hinge_offset, p->moment, px, py, &C[0], &J[0][0], g, p->exact ? &G[0][0] : 0);
        for (int i = 0; i < N_LOCAL; i++) {
            double sum = 0.0;
            for (int j = 0; j < N_LOCAL; j++) sum += W_g[i][j] * g[j];
            F[i] = u[i] - y_loc[i] - sum;
        }
        double f_res = max_abs(F, N_LOCAL), c_res = max_abs(C, N_CONS);
        res[0] = f_res; res[1] = c_res;
        if (f_res <= tol_u && c_res <= tol_c) return it;
        double measure = (f_res > c_res ? f_res : c_res) / p->length;
        if (stagnant(&stall, measure) && measure <= p->stuck) return it;
        if (it == p->max_iter) break;
        for (int i = 0; i < N_EQ; i++)                                   /* d(F, C) / d(u_E, lambda) */
            for (int j = 0; j < N_EQ; j++) A[i][j] = (i == j && i < N_LOCAL) ? 1.0 : 0.0;
        for (int k = 0; k < N_LOCAL; k++)                                /* - W_g G (G is sparse) */
            for (int j = 0; j < N_LOCAL && p->exact; j++)
                if (G[k][j] != 0.0)
                    for (int i = 0; i < N_LOCAL; i++) A[i][j] -= W_g[i][k] * G[k][j];
        for (int k = 0; k < N_CONS; k++)                                 /* W_g J^T and J (J is sparse) */
            for (int j = 0; j < N_LOCAL; j++)
                if (J[k][j] != 0.0) {
                    for (int i = 0; i < N_LOCAL; i++) A[i][N_LOCAL + k] += W_g[i][j] * J[k][j];
                    A[N_LOCAL + k][j] = J[k][j];
                }
        for (int i = 0; i < N_LOCAL; i++) rhs[i] = -F[i];
        for (int k = 0; k < N_CONS; k++) rhs[N_LOCAL + k] = -C[k];
        if (!dense_solve(N_EQ, &A[0][0], rhs)) return -2;
        for (int i = 0; i < N_LOCAL; i++) u[i] += rhs[i];
        for (int k = 0; k < N_CONS; k++) lam[k] += rhs[N_LOCAL + k];
    }
    return -1;
}

/* K_sigma's two coefficients at phi (cos c, sin s) and the multipliers lam (ancf.geometric.DynamicSigma):
 * gravity's component along the rigid axis e_x(phi), g_x, and the pin force's, F_A2 . e_x, F_A2 = -lambda
 * of eqs. 34-36 */
void sigma_coefficients(double gravity, double c, double s, const double *lam, double *out)
{
    out[0] = -gravity * s;
    out[1] = -(lam[4] * c + lam[5] * s);
}

/* A step's start (eqs. 59, 60) at phi_{n+1} (cos c, sin s) from phi_n (c_n, s_n): e0 = e0(phi_{n+1}), the
 * predictor d = e_n + h v_n + (1/2 - beta) h^2 a_n - e0 (fixed frame) and b = m P^T d / (beta h^2) +
 * q (x) R^T g, minus K_sigma u_n in the second-order model, u_n the floating-frame displacement at t_n or
 * sigma_u if given. work: n_dof doubles. */
void newmark_predict(const Problem *p, double c, double s, double c_n, double s_n, const double *e,
                     const double *v, const double *a, const double *lam, const double *sigma_u, double *e0,
                     double *d, double *b, double *work)
{
    long n = 3 * p->n_vec;
    double h = p->h, c0 = 1.0 / (p->beta * h * h);
    turn(e0, p->e0_bar, p->n_vec, c, s, 1);                              /* e0(phi_{n+1}) */
    for (long i = 0; i < n; i++)                                         /* eq. 60's predictor */
        d[i] = e[i] + h * v[i] + (0.5 - p->beta) * h * h * a[i] - e0[i];
    turn(work, d, p->n_vec, c, s, 0);                                    /* P^T d */
    double gb0 = -p->gravity * s, gb1 = -p->gravity * c;                /* R^T (0, -g, 0) */
    for (long i = 0; i < p->n_vec; i++) {
        b[3 * i] = p->weight[i] * gb0;
        b[3 * i + 1] = p->weight[i] * gb1;
        b[3 * i + 2] = 0.0;
    }
    csr_add(b, c0, &p->mass, work, p->n_vec);
    if (!p->second_order) return;
    if (sigma_u) {
        for (long i = 0; i < n; i++) work[i] = sigma_u[i];
    } else {                                                             /* u_n, floating frame of phi_n */
        turn(work, e, p->n_vec, c_n, s_n, 0);
        for (long i = 0; i < n; i++) work[i] -= p->e0_bar[i];
    }
    double coef[2];
    sigma_coefficients(p->gravity, c, s, lam, coef);
    csr_add(b, -coef[0], &p->k_load, work, p->n_vec);                   /* b -= K_sigma u_n */
    csr_add(b, -coef[1], &p->k_pin, work, p->n_vec);
}

/* A step's end: a = (u - d) / (beta h^2) (eq. 60 solved for a), v (eq. 59), e = e0 + u; u = e - e0(phi_{n+1}) */
void newmark_update(const Problem *p, const double *u, const double *d, const double *e0, double *e, double *v,
                    double *a)
{
    double h = p->h, c0 = 1.0 / (p->beta * h * h);
    for (long i = 0; i < 3 * p->n_vec; i++) {
        double a_new = c0 * (u[i] - d[i]);
        v[i] += h * ((1.0 - p->gamma) * a[i] + p->gamma * a_new);
        a[i] = a_new;
        e[i] = e0[i] + u[i];
    }
}

/* One step's eq. 62 by the paper's split iteration (ancf/split.py at_angle, with_load, displacement; ancf/split.c
 * paper_split) at phi (cos c, sin s): b the floating-frame right side, e0 = e0(phi); u = e - e0 (fixed frame)
 * and lambda out; the iterations of eq. 56, -2 (singular) or -3 (its fixed point did not settle); res[1] = max |C|
 * at the result. work: 2 n_dof doubles. */
static int split_step(const Problem *p, double c, double s, double px, double py, const double *b, const double *e0,
                      double *u, double *lam, double *res, double *work)
{
    long n = 3 * p->n_vec, nr = p->split_blocks.n_rest;
    const Split *sp = &p->split_blocks;
    double P_D[49], P_X[16], Y_X[4 * 7], Z_X[4 * 4], S_g[7 * 7], T_g[7 * 4], y0_X[4], h[7];
    condensed_turn(sp, c, s, P_D, P_X, Y_X, Z_X, S_g, T_g);
    double *y0 = work, *u_bar = work + n;                               /* y0 = A_RR^{-1} b_R */
    for (long i = 0; i < nr; i++) y0[i] = b[sp->rest[i]];
    cholesky_solve(nr, &p->rest_lower, &p->rest_upper, p->rest_inv_diag, y0);
    condensed_load(sp, P_D, P_X, b, y0, y0_X, h);
    double x0[N_LOCAL], u_D[7], X[4], f_X[4];
    for (int i = 0; i < N_LOCAL; i++) x0[i] = e0[p->local[i]];
    Condensed q = {x0, y0_X, Y_X, Z_X, S_g, T_g, h, p->hinge_offset, p->moment, px, py, sp->d_local, sp->x_local};
    long settled = 0;
    long its = paper_split(&q, &p->split_rule, u_D, X, lam, f_X, &settled);
    if (its < 0) return -2;
    if (!settled) return -3;
    condensed_displacement(sp, P_D, P_X, y0, u_D, f_X, u_bar);
    turn(u, u_bar, p->n_vec, c, s, 1);                                  /* u = e - e0(phi) */
    double x[N_LOCAL], C[N_CONS];
    for (int i = 0; i < N_LOCAL; i++) x[i] = x0[i] + u[p->local[i]];
    constraint_value(x, p->hinge_offset, px, py, C);
    res[1] = max_abs(C, N_CONS);
    return (int)its;
}

/* One step's eq. 62 by Newton or the frozen tangent (docs/newmark_step.md) at phi (cos c, sin s), the angle's pin
 * (px, py): b the floating-frame right side in, u = e - e0 (fixed frame) out in its place; d the predictor, a
 * the last acceleration, e0 = e0(phi); lambda updated. The iterations, or -1 / -2 (`iterate`); res = {max |F|,
 * max |C|}. y: n_dof doubles of work. */
static int newton_step(const Problem *p, double c, double s, double px, double py, double *b, const double *d,
                       const double *a, const double *e0, double *lam, double *res, double *y)
{
    long n = 3 * p->n_vec;
    double h = p->h;
    for (long i = 0; i < n; i++) y[i] = b[i];
    cholesky_solve(n, &p->lower, &p->upper, p->inv_diag, y);        /* y = A^{-1} b, floating frame */
    double x0[N_LOCAL], y_loc[N_LOCAL], u_loc[N_LOCAL], g[N_LOCAL], gb[N_LOCAL], W_g[N_LOCAL][N_LOCAL];
    for (int i = 0; i < N_LOCAL; i++) x0[i] = e0[p->local[i]];
    for (int i = 0; i < N_LOCAL; i += 3) {                           /* R_b y_E */
        double t0 = y[p->local[i]], t1 = y[p->local[i + 1]];
        y_loc[i] = c * t0 - s * t1;
        y_loc[i + 1] = s * t0 + c * t1;
        y_loc[i + 2] = y[p->local[i + 2]];
    }
    for (int I = 0; I < N_LOCAL; I += 3)                             /* W_g = R_b W R_b^T, block by block */
        for (int J = 0; J < N_LOCAL; J += 3) {
            double T[3][3];                                          /* T = R W_IJ */
            for (int j = 0; j < 3; j++) {
                double w0 = p->W[I * N_LOCAL + J + j], w1 = p->W[(I + 1) * N_LOCAL + J + j];
                T[0][j] = c * w0 - s * w1;
                T[1][j] = s * w0 + c * w1;
                T[2][j] = p->W[(I + 2) * N_LOCAL + J + j];
            }
            for (int i = 0; i < 3; i++) {                            /* T R^T */
                W_g[I + i][J] = c * T[i][0] - s * T[i][1];
                W_g[I + i][J + 1] = s * T[i][0] + c * T[i][1];
                W_g[I + i][J + 2] = T[i][2];
            }
        }
    for (int i = 0; i < N_LOCAL; i++)                                /* the guess: a_{n+1} = a_n */
        u_loc[i] = d[p->local[i]] + p->beta * h * h * a[p->local[i]];
    int its = iterate(p, x0, y_loc, W_g, px, py, u_loc, lam, g, res);
    if (its < 0) return its;
    for (int i = 0; i < N_LOCAL; i += 3) {                           /* R_b^T g */
        gb[i] = c * g[i] + s * g[i + 1];
        gb[i + 1] = -s * g[i] + c * g[i + 1];
        gb[i + 2] = g[i + 2];
    }
    for (long i = 0; i < n; i++) {                                   /* y + Z R_b^T g */
        double sum = 0.0;
        for (long k = p->Z.ptr[i]; k < p->Z.ptr[i + 1]; k++) sum += p->Z.val[k] * gb[p->Z.idx[k]];
        y[i] += sum;
    }
    double *u = b;                                                   /* b is no longer needed */
    turn(u, y, p->n_vec, c, s, 1);                                   /* u = e - e0(phi) */
    for (int i = 0; i < N_LOCAL; i++) u[p->local[i]] = u_loc[i];     /* keeps e on C = 0 exactly */
    return its;
}

/* Steps 1..count of an interval from its level 0 by Newton, the frozen tangent or the paper's split iteration
 * (p->split), the state (e, v, a, lambda) updated in place; work holds 6 n_dof doubles. Per step k: w[k],
 * max |C| [k], iterations[k], lambda[k] (7). sigma_u: the floating-frame displacement K_sigma acts on in the
 * first step (NULL: the last step's u_n, as in every later step). Returns 0, or the step (1-based) that failed
 * with its code in fail[0] (-1 no convergence, -2 singular, -3 the split iteration's fixed point unsettled) and
 * its residuals max |F|, max |C| in fail[1], fail[2]. */
/* What ancf/compiled.py checks at load against its ctypes Structures: out[0 .. LAYOUT_COUNT) (layout.h). */
void layout(long *out)
{
    long sizes[LAYOUT_COUNT] = {N_LOCAL, N_CONS, sizeof(Csr), sizeof(Problem), sizeof(Levels), sizeof(Split),
                                sizeof(Condensed), sizeof(SplitRule)};
    for (int i = 0; i < LAYOUT_COUNT; i++) out[i] = sizes[i];
}

long newmark_steps(const Problem *p, const Levels *lv, long count, double *e, double *v, double *a,
                   double *lam, const double *sigma_u, double *w, double *residual, long *iterations,
                   double *multipliers, double *work, double *fail)
{
    long n = 3 * p->n_vec;
    double *d = work, *y = work + n, *b = work + 2 * n, *e0 = work + 3 * n, *scratch = work + 4 * n;
    for (long k = 1; k <= count; k++) {
        double c = lv->c[k], s = lv->s[k];
        newmark_predict(p, c, s, lv->c[k - 1], lv->s[k - 1], e, v, a, lam, k == 1 ? sigma_u : 0, e0, d, b,
                        scratch);
        double res[2] = {0.0, 0.0};
        double *u = p->split ? y : b;                                    /* where each method leaves u */
        int its = p->split ? split_step(p, c, s, lv->pin_x[k], lv->pin_y[k], b, e0, u, lam, res, scratch)
                           : newton_step(p, c, s, lv->pin_x[k], lv->pin_y[k], b, d, a, e0, lam, res, y);
        if (its < 0) {
            fail[0] = its; fail[1] = res[0]; fail[2] = res[1];
            return k;
        }
        newmark_update(p, u, d, e0, e, v, a);
        w[k] = -s * e[p->tip] + c * e[p->tip + 1] - p->hinge_offset;     /* w, section 5 */
        residual[k] = res[1];
        iterations[k] = its;
        for (int j = 0; j < N_CONS; j++) multipliers[N_CONS * k + j] = lam[j];
    }
    return 0;
}
