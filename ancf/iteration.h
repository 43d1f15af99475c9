/* What ancf's compiled iterations share (ancf/iteration.c): the dense solve of a Newton step and the rule by which
 * an iteration stops at its round-off floor (ancf/stopping.py Stagnation). */

typedef struct {                /* one measure of an iteration: stagnant once it has had no new minimum for window */
    long window;                /* iterations, a new minimum being below factor times the best so far */
    double factor;
    double best;                /* < 0: nothing recorded yet */
    long since;
} Stagnation;

Stagnation stagnation(long window, double factor);
long stagnant(Stagnation *s, double measure);
long dense_solve(long n, double *A, double *b);
