/* Linearly implicit Euler extrapolation with adaptive order (SEULEX-like), the one-step
 * method for the communication step right after the inputs jumped (solver.c).
 *
 * One macro step of size H runs (I - h J)(y_{i+1} - y_i) = h f(y_i), h = H / n_j, with
 * n_j = j + 1 substeps, j = 0, 1, ..., and extrapolates (Aitken-Neville): row j of the
 * tableau gives order j + 1, the difference of its last two entries estimates the error
 * (Richardson). A step stops at the first row near the target row k whose estimate passes
 * (rows k - 1, k, k + 1) and is rejected early when the estimates do not fall fast enough;
 * the next target and step size minimize the work per unit step (Hairer and Wanner, Solving
 * ODEs II, Sec. IV.9; Deuflhard 1985), with k no lower than lowest_target(rtol). The LU
 * factors of each row's I - h J are kept while J and h do not change (solver_linear.c); J
 * is renewed after a failure or EXTRAPOLATION_JACOBIAN_AGE accepted steps.
 */
#include <math.h>
#include <string.h>

#include "solver_internal.h"

#define LU_COST 0.5                   /* one LU and its solves, in derivative evaluations */
#define EXTRAPOLATION_JACOBIAN_AGE 10

/* T(j, k) of the extrapolation tableau: n values each. */
#define T(j, k) (s->table + ((j) * ROWS + (k)) * n)

/* Row j of the tableau for a macro step of size h from s->x at t (f = f(t, x) given): j + 1
 * linearly implicit Euler substeps, then the extrapolation. With ramped inputs the substeps
 * solve (I - hs J) dy = hs f + hs^2 f_t (f_t in s->psi): the method on the autonomous system
 * (x, t) with the time column of its Jacobian (Hairer and Wanner, Sec. IV.9; without it the
 * arm at 1e-6 needs twice the work). Returns 0, or -1 when W is singular or a value is not
 * finite. */
static int tableau_row(Solver *s, double t, double h, int j)
{
    const int n = s->model.nx, steps = j + 1;
    const double hs = h / steps;
    if (s->lu_h[j] != hs) {
        s->lu_h[j] = 0.0;
        if (w_factor(s, j, hs)) return -1;
        s->lu_h[j] = hs;
    }
    memcpy(s->y, s->x, sizeof(double) * (size_t)n);
    for (int m = 0; m < steps; m++) {
        if (m == 0) memcpy(s->dy, s->f, sizeof(double) * (size_t)n);
        else {
            inputs_at(s, t + m * hs);
            evaluate_derivatives(s, s->y, s->dy);
        }
        for (int i = 0; i < n; i++) s->dy[i] *= hs;
        if (s->ramp)   /* the time column of the autonomous system's Jacobian */
            for (int i = 0; i < n; i++) s->dy[i] += hs * hs * s->psi[i];
        w_solve(s, j, hs, s->dy);
        for (int i = 0; i < n; i++) s->y[i] += s->dy[i];
    }
    for (int i = 0; i < n; i++)
        if (!isfinite(s->y[i])) return -1;
    memcpy(T(j, 0), s->y, sizeof(double) * (size_t)n);
    for (int k = 1; k <= j; k++) {
        const double ratio = (double)(j + 1) / (j + 1 - k) - 1.0;
        for (int i = 0; i < n; i++)
            T(j, k)[i] = T(j, k - 1)[i] + (T(j, k - 1)[i] - T(j - 1, k - 1)[i]) / ratio;
    }
    return 0;
}

/* Scaled RMS of T(j, j) - T(j, j - 1), the error estimate of the order-j value. */
static double row_error(const Solver *s, int j)
{
    const int n = s->model.nx;
    const double rtol = s->tolerance;
    double sum = 0.0;
    for (int i = 0; i < n; i++) {
        const double x1 = T(j, j)[i];
        const double scale = rtol * (s->model.x_nominal[i] + larger(fabs(s->x[i]), fabs(x1)));
        const double e = (x1 - T(j, j - 1)[i]) / scale;
        sum += e * e;
    }
    return sqrt(sum / n);
}

/* Work of rows 0..j: derivative evaluations (f(x) included) and LU factorizations. */
static double row_work(int j)
{
    return 1.0 + j * (j + 1) / 2.0 + LU_COST * (j + 1);
}

/* Step size for which row j's error estimate err would be about 1/2 (local order j + 1). */
static double optimal_step(double h, double err, int j)
{
    const double factor = 0.94 * pow(0.65 / larger(err, 1e-10), 1.0 / (j + 1));
    return h * smaller(4.0, larger(0.05, factor));
}

/* Lowest target row for the relative tolerance rtol: 2 at 1e-3, 3 at 1e-4, 5 at 1e-5, 6 from
 * 1e-6 on (measured on the arm's default scenario: a lower one costs up to 1.5x more work,
 * a higher one up to 2x at loose tolerances). */
static int lowest_target(double rtol)
{
    const long k = lround(-1.5 * log10(rtol) - 3.0);
    return k < 2 ? 2 : k > 6 ? 6 : (int)k;
}

/* One-step integration from t to t_end (module comment). */
int extrapolation_integrate(Solver *s, double t, double t_end)
{
    const int n = s->model.nx;
    double h = s->h > 0.0 ? s->h : 1e-2 * (t_end - t);   /* proposed step size */
    const int lowest = lowest_target(s->tolerance);
    int k = s->order > 0.0 ? (int)s->order : lowest;
    double errors[ROWS], hopt[ROWS], work[ROWS];   /* hopt, work: only where needed */
    int fresh = 1;   /* f is evaluated at the current x: integrate left f(x) in xdot */
    memcpy(s->f, s->xdot, sizeof(double) * (size_t)n);
    for (int steps = 0; t < t_end; steps++) {
        if (steps >= MAX_STEPS)
            return solver_fail(s, "more than %d internal steps before t=%g", MAX_STEPS, t_end);
        const double pieces = larger(1.0, ceil((t_end - t) / h * (1.0 - 1e-9)));
        const int last = pieces == 1.0;
        const double h_try = (t_end - t) / pieces;
        if (!fresh) {
            inputs_at(s, t);
            evaluate_derivatives(s, s->x, s->f);
            fresh = 1;
        }
        if (s->ramp) {   /* f_t by a difference over the macro step, into the NDF work psi */
            inputs_at(s, t + h_try);
            evaluate_derivatives(s, s->x, s->psi);
            for (int i = 0; i < n; i++) s->psi[i] = (s->psi[i] - s->f[i]) / h_try;
        }
        if (s->age >= EXTRAPOLATION_JACOBIAN_AGE) s->age = -1.0;
        renew_jacobian(s);
        int accepted = -1, failed = 0, top = 0;   /* top: last row with an estimate */
        for (int j = 0; j <= k + 1 && j < ROWS; j++) {
            if (tableau_row(s, t, h_try, j)) {
                failed = 1;
                break;
            }
            if (j == 0) continue;
            top = j;
            const double err = errors[j] = row_error(s, j);
            if (j < k - 1) continue;
            if (err <= 1.0) {
                accepted = j;
                break;
            }
            /* the estimates fall by about (j + 1)^-2 ... per further row: give up early */
            const double need = j == k - 1 ? pow((k + 1.0) * (k + 2.0) / 2.0, 2.0)
                              : j == k ? pow(k + 2.0, 2.0) : 1.0;
            if (err > need) break;
        }
        for (int j = accepted >= 0 && top >= 2 ? top - 1 : 1; j <= top; j++) {
            hopt[j] = optimal_step(h_try, errors[j], j);
            work[j] = row_work(j) / hopt[j];
        }
        if (accepted >= 0) {
            memcpy(s->x, T(top, top), sizeof(double) * (size_t)n);
            t = last ? t_end : t + h_try;
            int next = top;
            if (top >= 2 && work[top - 1] < 0.9 * work[top]) next = top - 1;
            else if (top == k + 1 || (top >= k && work[top] < 0.9 * work[top - 1]))
                next = top + 1 < ROWS - 1 ? top + 1 : top;
            if (next < lowest) next = lowest;
            if (next > ROWS - 2) next = ROWS - 2;
            double h_new = next <= top ? hopt[next] : hopt[top] * row_work(next) / row_work(top);
            h = h_new >= h_try && h_new <= 1.2 * h ? larger(h, h_try) : h_new;   /* keep the factors */
            k = next;
            fresh = 0;
            s->age += 1.0;
        } else {
            if (s->age > 0.0 && !failed) {
                s->age = -1.0;   /* retry with a fresh Jacobian first */
                h = h_try;
            } else {
                if (failed || top < 1) h = 0.25 * h_try;
                else {
                    int best = 1;
                    for (int i = 2; i <= top; i++)
                        if (work[i] < work[best]) best = i;
                    k = best < k ? best : k;
                    if (k < lowest) k = lowest;
                    h = smaller(hopt[k < top ? k : top], 0.9 * h_try);
                }
                if (s->age > 0.0) s->age = -1.0;
            }
            if (h < 1e-14 * larger(1.0, fabs(t)))
                return solver_fail(s, "step size %g too small at t=%g (tolerance %g)", h, t,
                                   s->tolerance);
        }
    }
    s->h = h;
    s->order = k;
    return 0;
}
