/* ancf/split.c's condensation, condensed problem and stopping rule, shared with ancf/newmark_loop.c
 * (ancf/compiled.py has them field for field as ctypes Structures; layout.h includes this). */
#ifndef ANCF_SPLIT_H
#define ANCF_SPLIT_H

typedef struct {                /* ancf/split.py Condensation: A (floating frame) split by eq. 40 */
    long n_rest;                /* e_R's size; its global indices, e_D's (7) and X's positions within e_R (4) */
    const long *rest, *dependent, *forced;
    const long *d_local, *x_local;  /* e_D's (7) and X's (4) positions in the 12 local coordinates (ancf.split) */
    const double *A_DR;         /* 7 x n_rest */
    const double *Y;            /* -A_RR^{-1} A_RD, n_rest x 7 */
    const double *Z;            /* A_RR^{-1} E_X, n_rest x 4 */
    const double *S;            /* A_DD + A_DR Y, 7 x 7 */
    const double *T;            /* A_DR Z, 7 x 4 */
} Split;

typedef struct {                /* ancf/split.py Condensed, at one angle in the fixed frame */
    const double *x0;           /* the rigid boom's 12 local coordinates */
    const double *y0_X;         /* 4 */
    const double *Y_X;          /* 4 x 7 */
    const double *Z_X;          /* 4 x 4 */
    const double *S;            /* 7 x 7 */
    const double *T;            /* 7 x 4 */
    const double *h;            /* 7 */
    double hinge_offset, moment, pin_x, pin_y;   /* the constraints at this angle (ancf/constraints.py) */
    const long *d_local, *x_local;  /* as in Split */
} Condensed;

typedef struct {                /* eq. 56's parameter and when its fixed point stops (ancf/stopping.py) */
    double p, tol;
    long max_iter, window;
    double factor, stuck;
} SplitRule;

void condensed_turn(const Split *sp, double c, double s, double *P_D, double *P_X, double *Y_X, double *Z_X,
                    double *S_g, double *T_g);
void condensed_load(const Split *sp, const double *P_D, const double *P_X, const double *b, const double *y0,
                    double *y0_X, double *h);
void condensed_displacement(const Split *sp, const double *P_D, const double *P_X, const double *y0,
                            const double *u_D, const double *f_X, double *u_bar);
long paper_split(const Condensed *q, const SplitRule *rule, double *u_D, double *X, double *lam, double *f_R,
                 long *settled);

#endif
