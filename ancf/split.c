/* The paper's split iteration (section 2.5, eqs. 51-57) on the condensed equations of ancf/split.py: its one
 * definition, for the statics (ancf.statics.split_iteration) and every Newmark step of the paper's method
 * (ancf.dynamics). docs/split_iteration.md derives it.
 *
 * With delta = (u_D, lambda) (14 unknowns), every quantity is a polynomial of second order in delta,
 * c + g delta + delta^T H delta / 2, its coefficients packed as c, g (14), H (14 x 14, by rows): N_PACK values.
 * X = A1's and A2's (r_y1, r_y2) beyond the rigid boom; the fixed point of eq. 56 on X's coefficients,
 *
 *     X <- X + (1 - p) [y0_X + Y_X u_D + Z_X f_R(X, delta) - X],    f_R = (arm force at A1, Q_M at A2),
 *
 * then the e_D row of eq. 51 and eqs. 30-36 with eq. 57 put in, linearized at delta = 0 and solved for delta.
 * Matrices are row-major. No system headers.
 */

#include "layout.h"                        /* N_LOCAL, N_CONS; split.h's structs */

#define N_D 7                              /* u_D: A1 r, A1 r_y3, A2 r (N1 of eq. 40) */
#define N_DELTA 14                         /* delta = (u_D, lambda) */
#define N_X 4                              /* X: A1 r_y1, r_y2, A2 r_y1, r_y2 */
#define N_PACK (1 + N_DELTA + N_DELTA * N_DELTA)
#define G(j) (1 + (j))                     /* a packed polynomial's g_j */
#define H(i, j) (1 + N_DELTA + N_DELTA * (i) + (j))   /* ... and its H_ij */

void constraint_value(const double *x, double H, double px, double py, double *C);       /* constraints.c */
void constraint_jacobian(const double *x, double *J);

#include "iteration.h"                     /* dense_solve, the Stagnation rule */

static double absd(double x) { return x < 0.0 ? -x : x; }

/* out = P_l M P_r^T for an m x n M, P_l m x m, P_r n x n (m, n <= 7) */
static void turned(double *out, const double *P_l, const double *M, const double *P_r, int m, int n)
{
    double t[7 * 7];
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) {
            double sum = 0.0;
            for (int k = 0; k < m; k++) sum += P_l[i * m + k] * M[k * n + j];
            t[i * n + j] = sum;
        }
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) {
            double sum = 0.0;
            for (int k = 0; k < n; k++) sum += t[i * n + k] * P_r[j * n + k];
            out[i * n + j] = sum;
        }
}

/* ancf/split.py at_angle: P_D (7 x 7) and P_X (4 x 4), P = I (x) R(phi) on e_D (A1 r, A1 r_y3, A2 r) and on X
 * (two (r_y1, r_y2) pairs), R's cos c and sin s; the blocks turned into the fixed frame: Y_X = P_X Y[X] P_D^T,
 * Z_X = P_X Z[X] P_X^T, S_g = P_D S P_D^T, T_g = P_D T P_X^T. */
void condensed_turn(const Split *sp, double c, double s, double *P_D, double *P_X, double *Y_X, double *Z_X,
                    double *S_g, double *T_g)
{
    double R2[4] = {c, -s, s, c};
    for (int i = 0; i < 49; i++) P_D[i] = 0.0;
    for (int i = 0; i < 16; i++) P_X[i] = 0.0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            P_D[i * 7 + j] = P_D[(4 + i) * 7 + 4 + j] = R2[2 * i + j];
            P_X[i * 4 + j] = P_X[(2 + i) * 4 + 2 + j] = R2[2 * i + j];
        }
    P_D[2 * 7 + 2] = P_D[3 * 7 + 3] = P_D[6 * 7 + 6] = 1.0;
    double Yf[4 * 7], Zf[4 * 4];
    for (int k = 0; k < 4; k++) {
        for (int j = 0; j < 7; j++) Yf[k * 7 + j] = sp->Y[sp->forced[k] * 7 + j];
        for (int j = 0; j < 4; j++) Zf[k * 4 + j] = sp->Z[sp->forced[k] * 4 + j];
    }
    turned(Y_X, P_X, Yf, P_D, 4, 7);
    turned(Z_X, P_X, Zf, P_X, 4, 4);
    turned(S_g, P_D, sp->S, P_D, 7, 7);
    turned(T_g, P_D, sp->T, P_X, 7, 4);
}

/* ancf/split.py with_load: the blocks of the right side b (floating frame, n_dof) from y0 = A_RR^{-1} b_R:
 * y0_X = P_X y0[X], h = P_D (b_D - A_DR y0) */
void condensed_load(const Split *sp, const double *P_D, const double *P_X, const double *b, const double *y0,
                    double *y0_X, double *h)
{
    double bD[7];
    for (int i = 0; i < 4; i++) {
        double sum = 0.0;
        for (int j = 0; j < 4; j++) sum += P_X[i * 4 + j] * y0[sp->forced[j]];
        y0_X[i] = sum;
    }
    for (int i = 0; i < 7; i++) {
        double sum = 0.0;
        for (long j = 0; j < sp->n_rest; j++) sum += sp->A_DR[i * sp->n_rest + j] * y0[j];
        bD[i] = b[sp->dependent[i]] - sum;
    }
    for (int i = 0; i < 7; i++) {
        double sum = 0.0;
        for (int j = 0; j < 7; j++) sum += P_D[i * 7 + j] * bD[j];
        h[i] = sum;
    }
}

/* ancf/split.py displacement: u_bar = e - e0 in the floating frame (n_dof), e_D = P_D^T u_D given, e_R from its
 * row of eq. 51, y0 + Y e_D + Z P_X^T f_X */
void condensed_displacement(const Split *sp, const double *P_D, const double *P_X, const double *y0,
                            const double *u_D, const double *f_X, double *u_bar)
{
    double uD[7], f[4];
    for (int i = 0; i < 7; i++) {
        double sum = 0.0;
        for (int j = 0; j < 7; j++) sum += P_D[j * 7 + i] * u_D[j];
        uD[i] = sum;
    }
    for (int i = 0; i < 4; i++) {
        double sum = 0.0;
        for (int j = 0; j < 4; j++) sum += P_X[j * 4 + i] * f_X[j];
        f[i] = sum;
    }
    for (int i = 0; i < 7; i++) u_bar[sp->dependent[i]] = uD[i];
    for (long i = 0; i < sp->n_rest; i++) {
        double sum = 0.0;
        for (int j = 0; j < 7; j++) sum += sp->Y[i * 7 + j] * uD[j];
        double sum2 = 0.0;
        for (int j = 0; j < 4; j++) sum2 += sp->Z[i * 4 + j] * f[j];
        u_bar[sp->rest[i]] = y0[i] + sum + sum2;
    }
}

/* The moment of eq. 29 on A2's r_y1, r_y2 (m0, m1) to second order in delta, from the coefficients of X's rows
 * 2, 3 (A2's r_y1, r_y2 beyond x0). As a complex number Q_1 + i Q_2 = i M_B / w with w = r_y1 - i r_y2 at A2
 * (our way of writing eq. 29), and 1 / (w0 + d) = 1 / w0 - d / w0^2 + d^2 / w0^3 + O(d^3). */
static void moment_series(const Condensed *q, const double *X2, const double *X3, double *m0, double *m1)
{
    double ar = q->x0[9] + X2[0], ai = -q->x0[10] - X3[0];            /* w0 */
    double sr = ar * ar - ai * ai, si = 2.0 * ar * ai;                 /* w0^2 */
    double tr = sr * ar - si * ai, ti = sr * ai + si * ar;             /* w0^3 */
    double k = q->moment;                                              /* i M_B */
    double n2 = sr * sr + si * si, n3 = tr * tr + ti * ti, n1 = ar * ar + ai * ai;
    double c1r = -k * si / n2, c1i = -k * sr / n2;                     /* -i M_B / w0^2 */
    double c2r = 2.0 * k * ti / n3, c2i = 2.0 * k * tr / n3;           /* 2 i M_B / w0^3 */
    for (int j = 0; j < N_PACK; j++) {                                 /* -i M_B w / w0^2, w = X2 - i X3 */
        double wr = X2[j], wi = -X3[j];
        m0[j] = c1r * wr - c1i * wi;
        m1[j] = c1r * wi + c1i * wr;
    }
    m0[0] = k * ai / n1;                                               /* i M_B / w0 */
    m1[0] = k * ar / n1;
    for (int a = 0; a < N_DELTA; a++)                                  /* + 2 i M_B / w0^3 w_g w_g^T */
        for (int b = 0; b < N_DELTA; b++) {
            double pr = X2[G(a)] * X2[G(b)] - X3[G(a)] * X3[G(b)], pi = -(X2[G(a)] * X3[G(b)] + X3[G(a)] * X2[G(b)]);
            m0[H(a, b)] += c2r * pr - c2i * pi;
            m1[H(a, b)] += c2r * pi + c2i * pr;
        }
}

/* The largest change of a coefficient relative to the coefficient's size (the largest over X's 4 rows), 0 where
 * no coefficient changed, inf where one changed whose size is 0. */
static double relative_change(const double change[N_X][N_PACK], const double value[N_X][N_PACK])
{
    double largest = 0.0;
    for (int j = 0; j < N_PACK; j++) {
        double a = 0.0, b = 0.0;
        for (int k = 0; k < N_X; k++) {
            if (absd(change[k][j]) > a) a = absd(change[k][j]);
            if (absd(value[k][j]) > b) b = absd(value[k][j]);
        }
        if (a == 0.0) continue;
        if (b == 0.0) return __builtin_inf();
        if (a / b > largest) largest = a / b;
    }
    return largest;
}

static double evaluate(const double *P, const double *d)              /* c + g d + d^T H d / 2 */
{
    double linear = 0.0, quadratic = 0.0;
    for (int i = 0; i < N_DELTA; i++) {
        linear += P[G(i)] * d[i];
        double row = 0.0;
        for (int j = 0; j < N_DELTA; j++) row += P[H(i, j)] * d[j];
        quadratic += row * d[i];
    }
    return P[0] + linear + 0.5 * quadratic;
}

/* The split iteration of one condensed problem q: u_D (7), X (4), lambda (7) and f_R (4) at the solved delta, the
 * iterations of eq. 56 (the return value, or -1 if the last linear system is singular) and settled: 1 if its
 * fixed point settled within rule->max_iter (every coefficient's change below tol of its size, or stagnant at
 * round-off below stuck). */
long paper_split(const Condensed *q, const SplitRule *rule, double *u_D, double *X, double *lam, double *f_R,
                 long *settled)
{
    double base[N_X][N_PACK], Xp[N_X][N_PACK], update[N_X][N_PACK], f[N_X][N_PACK];
    double *arm0 = f[0], *arm1 = f[1], *m0 = f[2], *m1 = f[3];
    for (int k = 0; k < N_X; k++)
        for (int j = 0; j < N_PACK; j++) { arm0[j] = 0.0; arm1[j] = 0.0; Xp[k][j] = 0.0; }
    /* -C_e^T lambda on A1's r_y1, r_y2: lambda_1 (r_2, -r_1), r = x0 + u_D's A1 r (eq. 30 is bilinear) */
    arm0[G(7)] = q->x0[1]; arm0[H(7, 1)] = arm0[H(1, 7)] = 1.0;
    arm1[G(7)] = -q->x0[0]; arm1[H(7, 0)] = arm1[H(0, 7)] = -1.0;
    for (int k = 0; k < N_X; k++) {                                   /* y0_X + Y_X u_D + Z_X (arm force, 0) */
        const double *Z = q->Z_X + N_X * k;
        for (int j = 0; j < N_PACK; j++) base[k][j] = Z[0] * arm0[j] + Z[1] * arm1[j];
        base[k][0] += q->y0_X[k];
        for (int j = 0; j < N_D; j++) base[k][G(j)] += q->Y_X[N_D * k + j];
    }
    Stagnation stall = stagnation(rule->window, rule->factor);        /* ancf.stopping.Stagnation */
    long it;
    *settled = 0;
    for (it = 1; it <= rule->max_iter; it++) {
        moment_series(q, Xp[2], Xp[3], m0, m1);
        for (int k = 0; k < N_X; k++) {                               /* eq. 56 with p = 0, minus X */
            const double *Z = q->Z_X + N_X * k;
            for (int j = 0; j < N_PACK; j++) {
                update[k][j] = base[k][j] + (Z[2] * m0[j] + Z[3] * m1[j]) - Xp[k][j];
                Xp[k][j] += (1.0 - rule->p) * update[k][j];           /* eq. 56 */
            }
        }
        double change = relative_change(update, Xp);
        if (change <= rule->tol || (stagnant(&stall, change) && change <= rule->stuck)) { *settled = 1; break; }
    }
    if (it > rule->max_iter) it = rule->max_iter;
    moment_series(q, Xp[2], Xp[3], m0, m1);                           /* f_R at the fixed point */
    /* the e_D row of eq. 51 and eqs. 30-36, eq. 57 put in, to first order at delta = 0: there lambda = 0, so
     * f_D = -C_e^T lambda on e_D is C_e(x(0))_D^T (-lambda), and C = C(x(0)) + C_e dx */
    double x[N_LOCAL], C0[N_CONS], J[N_CONS][N_LOCAL], A[N_DELTA][N_DELTA], rhs[N_DELTA];
    for (int i = 0; i < N_LOCAL; i++) x[i] = q->x0[i];
    for (int k = 0; k < N_X; k++) x[q->x_local[k]] += Xp[k][0];
    constraint_value(x, q->hinge_offset, q->pin_x, q->pin_y, C0);
    constraint_jacobian(x, &J[0][0]);
    for (int i = 0; i < N_D; i++) {                                   /* S u_D + T f_R - h - f_D */
        const double *T = q->T + N_X * i;
        double c = 0.0;
        for (int k = 0; k < N_X; k++) c += T[k] * f[k][0];
        rhs[i] = c - q->h[i];
        for (int j = 0; j < N_DELTA; j++) {
            double s = 0.0;
            for (int k = 0; k < N_X; k++) s += T[k] * f[k][G(j)];
            A[i][j] = (j < N_D ? q->S[N_D * i + j] : 0.0) + s + (j < N_D ? 0.0 : J[j - N_D][q->d_local[i]]);
        }
    }
    for (int i = 0; i < N_CONS; i++) {                                /* C(x(0)) + C_e dx */
        rhs[N_D + i] = C0[i];
        for (int j = 0; j < N_DELTA; j++) {
            double s = 0.0;
            for (int k = 0; k < N_X; k++) s += J[i][q->x_local[k]] * Xp[k][G(j)];
            A[N_D + i][j] = (j < N_D ? J[i][q->d_local[j]] : 0.0) + s;
        }
    }
    double row_scale[N_DELTA], col_scale[N_DELTA], d[N_DELTA];      /* equilibrated: forces and lengths mix */
    for (int i = 0; i < N_DELTA; i++) {
        row_scale[i] = 0.0;
        for (int j = 0; j < N_DELTA; j++) if (absd(A[i][j]) > row_scale[i]) row_scale[i] = absd(A[i][j]);
    }
    for (int j = 0; j < N_DELTA; j++) {
        col_scale[j] = 0.0;
        for (int i = 0; i < N_DELTA; i++) {
            double a = absd(A[i][j] / row_scale[i]);
            if (a > col_scale[j]) col_scale[j] = a;
        }
    }
    for (int i = 0; i < N_DELTA; i++) {
        for (int j = 0; j < N_DELTA; j++) A[i][j] = A[i][j] / row_scale[i] / col_scale[j];
        d[i] = -rhs[i] / row_scale[i];
    }
    if (!dense_solve(N_DELTA, &A[0][0], d))
        return -1;
    for (int j = 0; j < N_DELTA; j++) d[j] /= col_scale[j];
    for (int i = 0; i < N_D; i++) u_D[i] = d[i];
    for (int i = 0; i < N_CONS; i++) lam[i] = d[N_D + i];
    for (int k = 0; k < N_X; k++) {
        X[k] = evaluate(Xp[k], d);
        f_R[k] = evaluate(f[k], d);
    }
    return it;
}
