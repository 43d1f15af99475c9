/* The sizes and structs that ancf's C files share with ancf/compiled.py, in one place: ancf/compiled.py has each
 * struct as a ctypes Structure, field for field, and at load compares its sizes with what layout() (newmark_loop.c)
 * reports of these, so that a struct changed on one side only is an error, not memory corruption. */
#ifndef ANCF_LAYOUT_H
#define ANCF_LAYOUT_H

#define N_LOCAL 12              /* A1 r, A1 r_y, A2 r, A2 r_y: what the constraints and the moment touch (ancf/constraints.py) */
#define N_CONS 7                /* the seven constraints, eqs. 30-36 */

#include "split.h"              /* Split, Condensed, SplitRule (ancf/split.c) */

typedef struct {                /* a sparse matrix by rows (or by columns): row i's entries val[ptr[i] .. ptr[i + 1]) in
                                   the columns idx[...]; for csr_add a scalar matrix k (of k (x) I_3), n_vec rows */
    const long *ptr;
    const long *idx;
    const double *val;
} Csr;

typedef struct {
    long n_vec;                 /* 4 N nodal 3-vectors; n_dof = 3 n_vec */
    Csr lower;                  /* A = L L^T (cholesky_solve): L's nonzeros below the diagonal by rows, */
    Csr upper;                  /* ... and by columns (L^T's above it by rows), each in ascending columns, */
    const double *inv_diag;     /* ... and 1 / L_jj */
    Csr mass;                   /* m, M = m (x) I_3 */
    const double *weight;       /* q, Q_g = q (x) g */
    Csr Z;                      /* A^{-1} E, n_dof x 12, by rows, nonzeros only */
    const double *W;            /* E^T A^{-1} E, 12 x 12 */
    const long *local;          /* E as 12 indices */
    const double *e0_bar;       /* e0(0), the rigid boom in the floating frame */
    long second_order;          /* 1: K_sigma = (g_x k_load + F_A2 . e_x k_pin) (x) I_3 (ancf.geometric.DynamicSigma) */
    Csr k_load, k_pin;
    double gravity;             /* m/s^2, along -r2 */
    double hinge_offset;        /* H (eq. 31) */
    double moment;              /* M_B (eq. 29) */
    double length;              /* L, for the tolerances */
    double h;                   /* the step */
    double beta, gamma;         /* Newmark's (ancf.dynamics BETA, GAMMA: 1/4, 1/2) */
    double tol;                 /* |F| <= tol L */
    double constraint_tol;      /* |C| <= constraint_tol L */
    long max_iter;
    long exact;                 /* 1: exact tangent (newton), 0: frozen tangent */
    long tip;                   /* index of the tip's r1 */
    long window;                /* ancf/stopping.py, the iteration's Stagnation(window, factor), and STUCK */
    double factor;
    double stuck;
    long split;                 /* 1: each step by the paper's split iteration (ancf/split.c) on A split by eq. 40 */
    SplitRule split_rule;       /* ... its p and stopping rule */
    Split split_blocks;         /* ... A's condensation (ancf/split.h) */
    Csr rest_lower, rest_upper; /* ... and A_RR = L L^T as A's factor above (cholesky_solve) */
    const double *rest_inv_diag;
} Problem;

typedef struct {                /* the per-level inputs of one interval, level 0 its start */
    const double *c, *s;        /* cos phi, sin phi at each level */
    const double *pin_x, *pin_y;  /* A2's prescribed position (eqs. 34, 35) at each level */
} Levels;

/* layout(out): N_LOCAL, N_CONS and the sizes of Csr, Problem, Levels, Split, Condensed, SplitRule, in this order */
#define LAYOUT_COUNT 8
void layout(long *out);

#endif
