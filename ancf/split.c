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
 * Matrices are row-major. No headers.
 */

#define N_D 7                              /* u_D: A1 r, A1 r_y3, A2 r (N1 of eq. 40) */
#define N_CONS 7
#define N_DELTA 14                         /* delta = (u_D, lambda) */
#define N_X 4                              /* X: A1 r_y1, r_y2, A2 r_y1, r_y2 */
#define N_LOCAL 12
#define N_PACK (1 + N_DELTA + N_DELTA * N_DELTA)
#define G(j) (1 + (j))                     /* a packed polynomial's g_j */
#define H(i, j) (1 + N_DELTA + N_DELTA * (i) + (j))   /* ... and its H_ij */

void constraint_value(const double *x, double H, double px, double py, double *C);       /* constraints.c */
void constraint_jacobian(const double *x, double *J);
long dense_solve(long n, double *A, double *b);                                           /* newmark_loop.c */

static const int D_LOCAL[N_D] = {0, 1, 2, 5, 6, 7, 8};    /* ancf/split.py D_LOCAL, X_LOCAL: positions in the */
static const int X_LOCAL[N_X] = {3, 4, 9, 10};            /* 12 local coordinates */

typedef struct {                /* ancf/split.py Condensed, at one angle in the fixed frame */
    const double *x0;           /* the rigid boom's 12 local coordinates */
    const double *y0_X;         /* 4 */
    const double *Y_X;          /* 4 x 7 */
    const double *Z_X;          /* 4 x 4 */
    const double *S;            /* 7 x 7 */
    const double *T;            /* 7 x 4 */
    const double *h;            /* 7 */
    double hinge_offset, moment, pin_x, pin_y;   /* the constraints at this angle (ancf/constraints.py) */
} Condensed;

typedef struct {                /* eq. 56's parameter and when its fixed point stops (ancf/stopping.py) */
    double p, tol;
    long max_iter, window;
    double factor, stuck;
} SplitRule;

static double absd(double x) { return x < 0.0 ? -x : x; }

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
    double best = -1.0;                                               /* ancf.stopping.Stagnation */
    long since = 0, it;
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
        if (change <= rule->tol) { *settled = 1; break; }
        if (best < 0.0 || change < rule->factor * best) { if (best < 0.0 || change < best) best = change; since = 0; }
        else since++;
        if (since >= rule->window && change <= rule->stuck) { *settled = 1; break; }
    }
    if (it > rule->max_iter) it = rule->max_iter;
    moment_series(q, Xp[2], Xp[3], m0, m1);                           /* f_R at the fixed point */
    /* the e_D row of eq. 51 and eqs. 30-36, eq. 57 put in, to first order at delta = 0: there lambda = 0, so
     * f_D = -C_e^T lambda on e_D is C_e(x(0))_D^T (-lambda), and C = C(x(0)) + C_e dx */
    double x[N_LOCAL], C0[N_CONS], J[N_CONS][N_LOCAL], A[N_DELTA][N_DELTA], rhs[N_DELTA];
    for (int i = 0; i < N_LOCAL; i++) x[i] = q->x0[i];
    for (int k = 0; k < N_X; k++) x[X_LOCAL[k]] += Xp[k][0];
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
            A[i][j] = (j < N_D ? q->S[N_D * i + j] : 0.0) + s + (j < N_D ? 0.0 : J[j - N_D][D_LOCAL[i]]);
        }
    }
    for (int i = 0; i < N_CONS; i++) {                                /* C(x(0)) + C_e dx */
        rhs[N_D + i] = C0[i];
        for (int j = 0; j < N_DELTA; j++) {
            double s = 0.0;
            for (int k = 0; k < N_X; k++) s += J[i][X_LOCAL[k]] * Xp[k][G(j)];
            A[N_D + i][j] = (j < N_D ? J[i][D_LOCAL[j]] : 0.0) + s;
        }
    }
    double row_scale[N_DELTA], col_scale[N_DELTA], d[N_DELTA];      /* equilibrated: forces and lengths mix */
    for (int i = 0; i < N_DELTA; i++) {
        row_scale[i] = 0.0;
        for (int j = 0; j < N_DELTA; j++) if (absd(A[i][j]) > row_scale[i]) row_scale[i] = absd(A[i][j]);
    }
    for (int j = 0; j < N_DELTA; j++) {
        col_scale[j] = 0.0;
        for (int i = 0; i < N_DELTA; i++) if (absd(A[i][j] / row_scale[i]) > col_scale[j]) col_scale[j] = absd(A[i][j] / row_scale[i]);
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
