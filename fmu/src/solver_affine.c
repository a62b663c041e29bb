/* The exact step of a model affine in its states (x' = A(u, p) x + b(u, p), SolverModel.
 * affine: the pneumatic capacities and valves) while its inputs are held over the step:
 * x + h phi1(h A) f(x), through the exponential of one (n + 1) x (n + 1) matrix. It needs
 * neither a history nor an error estimate, so solver.c takes it before any other method.
 */
#include <math.h>
#include <string.h>

#include "solver_internal.h"

#define VECTOR_NORM 2.0      /* up to this |B|_1 exp(B) e_n is summed on a vector */
#define SQUARED_NORM 0.25    /* above it, B is scaled to this norm and exp(B) squared */

/* C = A B for column-major k x k matrices. */
static void multiply(int k, const double *restrict A, const double *restrict B, double *restrict C)
{
    for (int j = 0; j < k; j++) {
        double *restrict cj = C + j * k;
        for (int i = 0; i < k; i++) cj[i] = 0.0;
        for (int l = 0; l < k; l++) {
            const double b = B[j * k + l];
            const double *restrict al = A + l * k;
            for (int i = 0; i < k; i++) cj[i] += al[i] * b;
        }
    }
}

/* Degree d of the Taylor polynomial of exp at |B|_1 = size whose remainder bound
 * size^(d + 1) / (d + 1)! e^size (relative) is below 1e-17. */
static int taylor_degree(double size)
{
    double remainder = size * exp(size);
    int degree = 0;
    while (remainder > 1e-17 && degree < 60) {
        degree++;
        remainder *= size / (degree + 1);
    }
    return degree;
}

/* x(t + h) = x + h phi1(h A) f(x) for x' = A x + b (A, b constant while the inputs are held):
 * sigma times the last column of exp(B), B = [h A, h f / sigma; 0 0] (Higham, Functions of
 * Matrices, 2008, Sec. 10.7.4), by its Taylor series, with scaling and squaring when |h A| >
 * VECTOR_NORM. s->xdot holds f(x); the work matrices (3 (n + 1)^2 doubles) are the
 * extrapolation's W and tableau, which follow each other. */
int affine_step(Solver *s, double h)
{
    const int n = s->model.nx, k = n + 1;
    double *restrict B = s->W, *restrict E = B + k * k, *restrict work = E + k * k;
    evaluate_jacobian(s, s->x, s->J);
    s->age = -1.0;   /* J holds at this step's inputs only */
    forget_factors(s);
    double size = 0.0, column = 0.0;   /* 1-norms of h A and of h f */
    for (int j = 0; j < n; j++) {
        double sum = 0.0;
        for (int i = 0; i < n; i++) sum += fabs(h * s->J[j * n + i]);
        size = larger(size, sum);
        column += fabs(h * s->xdot[j]);
    }
    if (!isfinite(size) || !isfinite(column))
        return solver_fail(s, "x' or its Jacobian is not finite at t=%g", s->time);
    if (column == 0.0) return 0;   /* at rest: x' = 0 stays 0 */
    const int squarings = size > VECTOR_NORM ? (int)ceil(log2(size / SQUARED_NORM)) : 0;
    const double scale = ldexp(h, -squarings), norm_B = ldexp(size, -squarings);
    const double sigma = column / larger(norm_B, SQUARED_NORM);   /* h f's column at B's size */
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) B[j * k + i] = scale * s->J[j * n + i];
        B[j * k + n] = 0.0;
    }
    for (int i = 0; i < n; i++) B[n * k + i] = scale * s->xdot[i] / sigma;
    B[n * k + n] = 0.0;
    const int degree = taylor_degree(larger(norm_B, SQUARED_NORM));
    const double *result;
    if (!squarings) {   /* exp(B) e_n = e_n + B (e_n + B / 2 (e_n + ...)) by Horner on a vector */
        double *v = E, *w = work;
        for (int i = 0; i < k; i++) v[i] = i == n;
        for (int d = degree; d >= 1; d--) {
            for (int i = 0; i < k; i++) w[i] = i == n;
            for (int j = 0; j < k; j++) {
                const double vj = v[j] / d;
                for (int i = 0; i < n; i++) w[i] += B[j * k + i] * vj;
            }
            double *swap = v;
            v = w;
            w = swap;
        }
        result = v;
    } else {   /* exp(B) = I + B (I + B / 2 (I + ...)) on matrices, squared */
        for (int i = 0; i < k * k; i++) E[i] = i % (k + 1) == 0;
        for (int d = degree; d >= 1; d--) {
            multiply(k, B, E, work);
            for (int i = 0; i < k * k; i++) E[i] = work[i] / d + (i % (k + 1) == 0);
        }
        for (int q = 0; q < squarings; q++) {
            multiply(k, E, E, work);
            memcpy(E, work, sizeof(double) * (size_t)(k * k));
        }
        result = E + n * k;
    }
    for (int i = 0; i < n; i++) s->x[i] += sigma * result[i];
    for (int i = 0; i < n; i++)
        if (!isfinite(s->x[i]))
            return solver_fail(s, "the exact step from t=%g is not finite", s->time);
    return 0;
}
