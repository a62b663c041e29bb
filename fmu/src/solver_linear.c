/* Linear algebra of the solver's implicit methods: the Jacobian J = dx'/dx and its
 * structure, dense LU factors, and the iteration matrices W = I - c J of the extrapolation
 * (one per tableau row) and of the NDF.
 *
 * When J = [0 I; A B] (x = [q; q'], as in the arm) only the Schur complement I - c B -
 * c^2 A of half the size is factored (8x fewer operations). The factors in each slot of
 * s->W are kept while J and c do not change (s->lu_h, s->lu_c).
 */
#include <math.h>

#include "solver_internal.h"

/* LU factorization with partial pivoting of the column-major n x n matrix A in place.
 * Returns 0 or -1 (singular). */
int lu_factor(double *A, int *pivots, int n)
{
    for (int k = 0; k < n; k++) {
        double *restrict ck = A + k * n;
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(ck[i]) > fabs(ck[p])) p = i;
        pivots[k] = p;
        if (ck[p] == 0.0 || !isfinite(ck[p])) return -1;
        if (p != k)
            for (int j = 0; j < n; j++) {
                double t = A[j * n + k];
                A[j * n + k] = A[j * n + p];
                A[j * n + p] = t;
            }
        const double inverse = 1.0 / ck[k];
        for (int i = k + 1; i < n; i++) ck[i] *= inverse;
        for (int j = k + 1; j < n; j++) {
            double *restrict cj = A + j * n;
            const double a = cj[k];
            for (int i = k + 1; i < n; i++) cj[i] -= ck[i] * a;
        }
    }
    return 0;
}

/* Solve A x = b in place with the factors of lu_factor (whole rows were swapped, so all
 * interchanges are applied to b before the forward substitution). */
void lu_solve(const double *A, const int *pivots, int n, double *restrict b)
{
    for (int k = 0; k < n; k++) {
        int p = pivots[k];
        if (p != k) {
            double t = b[k];
            b[k] = b[p];
            b[p] = t;
        }
    }
    for (int k = 0; k < n; k++) {
        const double *restrict ck = A + k * n;
        const double bk = b[k];
        for (int i = k + 1; i < n; i++) b[i] -= ck[i] * bk;
    }
    for (int k = n - 1; k >= 0; k--) {
        const double *restrict ck = A + k * n;
        const double bk = b[k] /= ck[k];
        for (int i = 0; i < k; i++) b[i] -= ck[i] * bk;
    }
}

/* Factor I - c J into block `slot` of W: with J = [0 I; A B] only the Schur complement
 * I - c B - c^2 A (m x m). Returns 0 or -1 (singular). */
int w_factor(Solver *s, int slot, double c)
{
    const int n = s->model.nx, m = s->half;
    double *W = s->W + (size_t)slot * n * n;
    if (m) {
        for (int col = 0; col < m; col++)
            for (int i = 0; i < m; i++)
                W[col * m + i] = (col == i) - c * s->J[(m + col) * n + m + i]
                                 - c * c * s->J[col * n + m + i];
        return lu_factor(W, s->pivots + slot * n, m);
    }
    for (int i = 0; i < n * n; i++) W[i] = -c * s->J[i];
    for (int i = 0; i < n; i++) W[i * n + i] += 1.0;
    return lu_factor(W, s->pivots + slot * n, n);
}

/* Solve (I - c J) y = b in place with the factors in block `slot`: with J = [0 I; A B],
 * S y2 = b2 + c A b1 and y1 = b1 + c y2. */
void w_solve(const Solver *s, int slot, double c, double *b)
{
    const int n = s->model.nx, m = s->half;
    const double *W = s->W + (size_t)slot * n * n;
    if (!m) {
        lu_solve(W, s->pivots + slot * n, n, b);
        return;
    }
    for (int col = 0; col < m; col++) {
        const double *restrict a = s->J + col * n + m;
        const double bc = c * b[col];
        for (int i = 0; i < m; i++) b[m + i] += a[i] * bc;
    }
    lu_solve(W, s->pivots + slot * n, m, b + m);
    for (int i = 0; i < m; i++) b[i] += c * b[m + i];
}

void forget_factors(Solver *s)
{
    for (int j = 0; j < ROWS; j++) s->lu_h[j] = 0.0;
    s->lu_c = 0.0;
}

/* Set s->half when the upper half of J is exactly [0 I] (a mechanical model x = [q; q'],
 * x' = [q'; a(q, q')]); forget the factors. */
void find_structure(Solver *s)
{
    const int n = s->model.nx, m = n / 2;
    s->half = n % 2 == 0 ? m : 0;
    for (int c = 0; c < n && s->half; c++)
        for (int i = 0; i < m; i++)
            if (s->J[c * n + i] != (c == i + m ? 1.0 : 0.0)) s->half = 0;
    forget_factors(s);
}

/* J = dx'/dx at the states when it is not valid. */
void renew_jacobian(Solver *s)
{
    if (s->age >= 0.0) return;
    evaluate_jacobian(s, s->x, s->J);
    s->age = 0.0;
    s->rate = 1.0;
    find_structure(s);
}
