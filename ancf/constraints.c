/* The seven constraints of the luffing boom (eqs. 30-36) and the bending moment M_B (eqs. 26-29): their one
 * definition, on the 12 local coordinates x = [A1 r, A1 r_y, A2 r, A2 r_y] in the fixed frame
 * (ancf/constraints.py has the parameters, A2's prescribed pin position and the time derivatives, and
 * calls these; ancf/newmark_loop.c calls them in every iteration of every step).
 *
 * Our lambda is minus the paper's: the constraint force on x is -C_x^T lambda. Matrices are row-major.
 */

#include "layout.h"             /* N_LOCAL, N_CONS */

/* C(x, t): H = |O A1|, (px, py) = A2's prescribed position rho (cos(phi + chi), sin(phi + chi)) */
void constraint_value(const double *x, double H, double px, double py, double *C)
{
    double r0 = x[0], r1 = x[1], r2 = x[2], s0 = x[3], s1 = x[4], s2 = x[5];
    C[0] = r0 * s1 - r1 * s0;                    /* eq. 30: r_y at A1 parallel to r */
    C[1] = r0 * r0 + r1 * r1 + r2 * r2 - H * H;  /* eq. 31: |O A1| = H */
    C[2] = r2;                                   /* eq. 32: A1 in the plane r3 = 0 */
    C[3] = s2;                                   /* eq. 33: no torsion */
    C[4] = x[6] - px;                            /* eqs. 34, 35: A2 on its pin */
    C[5] = x[7] - py;
    C[6] = x[8];                                 /* eq. 36: A2 in the plane r3 = 0 */
}

/* C_x (7 x 12); it does not depend on t */
void constraint_jacobian(const double *x, double *J)
{
    for (int i = 0; i < N_CONS * N_LOCAL; i++) J[i] = 0.0;
    J[0 * N_LOCAL + 0] = x[4]; J[0 * N_LOCAL + 1] = -x[3];                 /* eq. 30 */
    J[0 * N_LOCAL + 3] = -x[1]; J[0 * N_LOCAL + 4] = x[0];
    J[1 * N_LOCAL + 0] = 2 * x[0]; J[1 * N_LOCAL + 1] = 2 * x[1]; J[1 * N_LOCAL + 2] = 2 * x[2];   /* eq. 31 */
    J[2 * N_LOCAL + 2] = J[3 * N_LOCAL + 5] = J[4 * N_LOCAL + 6] = 1.0;    /* eqs. 32-36: linear */
    J[5 * N_LOCAL + 7] = J[6 * N_LOCAL + 8] = 1.0;
}

/* H += scale sum_k lambda_k d^2 C_k / dx^2 (12 x 12, constant): only eqs. 30 and 31 are curved */
void add_constraint_curvature(const double *lam, double scale, double *H)
{
    double l0 = scale * lam[0], l1 = scale * lam[1];
    H[0 * N_LOCAL + 4] += l0; H[4 * N_LOCAL + 0] += l0;                    /* eq. 30: d^2 / dr1 dry2 */
    H[1 * N_LOCAL + 3] -= l0; H[3 * N_LOCAL + 1] -= l0;                    /*         d^2 / dr2 dry1 */
    H[0 * N_LOCAL + 0] += 2 * l1; H[1 * N_LOCAL + 1] += 2 * l1; H[2 * N_LOCAL + 2] += 2 * l1;   /* eq. 31 */
}

/* Q += Q_M (eq. 29): M_B / (r_y1^2 + r_y2^2) (-r_y2, r_y1, 0) on A2's r_y. The section at A2 turns by
 * theta = atan2(-r_y1, r_y2) about +r3 (eq. 27; theta = phi for the rigid boom), and Q_M is the gradient
 * of the virtual work M_B delta theta (eqs. 26, 28). */
void add_moment_force(const double *x, double moment, double *Q)
{
    double q0 = x[9], q1 = x[10], k = moment / (q0 * q0 + q1 * q1);
    Q[9] += -k * q1;
    Q[10] += k * q0;
}

/* D += dQ_M / dx (symmetric: Q_M is the gradient of M_B theta), in rows and columns 9, 10 */
void add_moment_stiffness(const double *x, double moment, double *D)
{
    double q0 = x[9], q1 = x[10], r2 = q0 * q0 + q1 * q1, k = moment / (r2 * r2);
    D[9 * N_LOCAL + 9] += 2 * k * q0 * q1;
    D[10 * N_LOCAL + 10] += -2 * k * q0 * q1;
    D[9 * N_LOCAL + 10] += k * (q1 * q1 - q0 * q0);
    D[10 * N_LOCAL + 9] += k * (q1 * q1 - q0 * q0);
}

/* What a Newton iteration needs: C, C_x, the local force g = Q_M - C_x^T lambda and, if G is not NULL,
 * its derivative G = dg/dx = dQ_M/dx - sum_k lambda_k C_k,xx */
void constraint_terms(const double *x, const double *lam, double H, double moment, double px, double py,
                      double *C, double *J, double *g, double *G)
{
    constraint_value(x, H, px, py, C);
    constraint_jacobian(x, J);
    for (int j = 0; j < N_LOCAL; j++) {
        double sum = 0.0;
        for (int k = 0; k < N_CONS; k++) sum += lam[k] * J[k * N_LOCAL + j];
        g[j] = -sum;
    }
    add_moment_force(x, moment, g);
    if (!G) return;
    for (int i = 0; i < N_LOCAL * N_LOCAL; i++) G[i] = 0.0;
    add_moment_stiffness(x, moment, G);
    add_constraint_curvature(lam, -1.0, G);
}
