/* The numerical differentiation formulas (NDF, orders 1-5; Shampine and Reichelt, "The
 * MATLAB ODE Suite", SIAM J. Sci. Comput. 18, 1997, in the form of SciPy's BDF): the
 * variable-order, quasi-constant step multistep method of every communication step that
 * is neither affine nor after an input jump (solver.c), with its history.
 *
 * The history D[0..order+2] holds modified divided differences (D[0] = x, D[j] the j-th
 * backward difference at the step size h). A step predicts y0 = sum D[0..order] and solves
 * y - c f(y) - y0 + psi = 0, c = h / alpha_k, psi = sum_j gamma_j D[j] / alpha_k, by a
 * simplified Newton iteration with I - c J; for a mechanical model with a residual
 * r(x, u, a) (x = [q; v], x' = [v; a], r = 0 at the model's accelerations, dr/da = M) the v
 * rows are multiplied by M and the iteration solves (M + c R_v + c^2 R_q) dv = c (R_q e - r)
 * with R = dr/dx (implicit_correction): r needs neither M nor its factorization, so it is
 * cheaper than f. The Newton test follows CVODE (Hindmarsh et al., ACM TOMS 31, 2005): a
 * correction is accepted when its norm times the convergence rate estimate (carried from
 * step to step) is below NEWTON_COEFFICIENT of the error test, so most steps take one
 * evaluation. The local error is error_const_k times the total correction; after order + 1
 * steps at one step size the order moves by at most one, to the largest step that the error
 * estimates of orders k - 1, k, k + 1 allow, rounded down to span / k for a communication
 * step span (so the next communication steps of the same length need no change). J (or R)
 * is renewed after a failure or NDF_JACOBIAN_AGE accepted steps.
 */
#include <math.h>
#include <string.h>

#include "solver_internal.h"

#define NEWTON_ITERATIONS 4
#define NEWTON_COEFFICIENT 0.1        /* Newton error allowed, as a fraction of the error test */
#define NDF_JACOBIAN_AGE 25
#define MAX_GROWTH 10.0
#define KEEP_STEP 1.2                 /* NDF step-size changes below this factor are not made */

/* NDF constants (Shampine and Reichelt, Table 1). */
static const double KAPPA[MAX_ORDER + 2] = {0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0, 0.0};

/* The coefficients gamma_k, alpha_k and error_const_k of the orders 0..MAX_ORDER + 1. */
void ndf_constants(Solver *s)
{
    s->gamma[0] = 0.0;
    for (int k = 1; k <= MAX_ORDER + 1; k++) s->gamma[k] = s->gamma[k - 1] + 1.0 / k;
    for (int k = 0; k <= MAX_ORDER + 1; k++) {
        s->alpha[k] = (1.0 - KAPPA[k]) * s->gamma[k];
        s->error_const[k] = KAPPA[k] * s->gamma[k] + 1.0 / (k + 1);
    }
}

/* RMS norm of v / scale. */
double rms_norm(int n, const double *v, const double *scale)
{
    double sum = 0.0;
    for (int i = 0; i < n; i++) {
        const double e = v[i] / scale[i];
        sum += e * e;
    }
    return sqrt(sum / n);
}

/* Rescale the differences D[1..order] from step size h to factor * h (SciPy's change_D:
 * D <- (R U)^T D with R_ij = prod_{l <= i} (l - 1 - factor j) / l, U the same at factor 1;
 * D[0] = x does not change). s->table is free scratch while the NDF runs. */
static void rescale(Solver *s, int order, double factor)
{
    const int n = s->model.nx;
    double R[MAX_ORDER + 1][MAX_ORDER + 1], U[MAX_ORDER + 1][MAX_ORDER + 1];
    for (int j = 1; j <= order; j++) {
        R[0][j] = U[0][j] = 1.0;
        for (int i = 1; i <= order; i++) {
            R[i][j] = R[i - 1][j] * (i - 1 - factor * j) / i;
            U[i][j] = U[i - 1][j] * (i - 1.0 - j) / i;
        }
    }
    double *next = s->table;
    memset(next, 0, sizeof(double) * (size_t)(order * n));
    for (int j = 1; j <= order; j++) {
        double *restrict row = next + (j - 1) * n;
        for (int i = 1; i <= order; i++) {
            double ru = 0.0;   /* (R U)_ij = sum over l >= 1 of R_il U_lj (R_i0 = 0) */
            for (int l = 1; l <= order; l++) ru += R[i][l] * U[l][j];
            const double *restrict d = s->D + i * n;
            for (int x = 0; x < n; x++) row[x] += ru * d[x];
        }
    }
    memcpy(s->D + n, next, sizeof(double) * (size_t)(order * n));
}

/* Error scale atol_i + rtol max(|x_i|, |y_i|). */
void set_scale(Solver *s, const double *y)
{
    const double rtol = s->tolerance;
    for (int i = 0; i < s->model.nx; i++) {
        const double a = fabs(s->x[i]), b = fabs(y[i]);
        s->scale[i] = rtol * (s->model.x_nominal[i] + (a > b ? a : b));
    }
}

/* A new history at s->x: order 1, D[1] = h f(x) (s->xdot holds f(x)), h from the
 * size of f and of its change over a trial step (Hairer, Norsett and Wanner, Solving ODEs I,
 * Sec. II.4). */
void start_history(Solver *s, double t, double span)
{
    const int n = s->model.nx;
    const double *f = s->xdot;
    set_scale(s, s->x);
    const double d0 = rms_norm(n, s->x, s->scale), d1 = rms_norm(n, f, s->scale);
    const double h0 = smaller(span, d0 < 1e-5 || d1 < 1e-5 ? 1e-6 : 0.01 * d0 / d1);
    for (int i = 0; i < n; i++) s->y[i] = s->x[i] + h0 * f[i];
    inputs_at(s, t + h0);
    evaluate_derivatives(s, s->y, s->f);
    for (int i = 0; i < n; i++) s->dy[i] = (s->f[i] - f[i]) / h0;
    const double d2 = larger(d1, rms_norm(n, s->dy, s->scale));
    const double h1 = d2 <= 1e-15 ? larger(1e-6, 1e-3 * h0) : sqrt(0.01 / d2);
    s->ndf_h = smaller(span, smaller(100.0 * h0, h1));
    memset(s->D, 0, sizeof(double) * (size_t)(HISTORY * n));
    memcpy(s->D, s->x, sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++) s->D[n + i] = s->ndf_h * f[i];
    s->ndf_order = 1.0;
    s->equal_steps = 0.0;
    memcpy(s->a, f + n / 2, sizeof(double) * (size_t)implicit_half(s));
}

/* Newton correction dy for y = y0 + d from x' = f(y): (I - c J) dy = c f(y) - psi - d.
 * Returns 0 when f is not finite. */
static int explicit_correction(Solver *s, double c)
{
    const int n = s->model.nx;
    evaluate_derivatives(s, s->y, s->f);
    for (int i = 0; i < n; i++) {
        if (!isfinite(s->f[i])) return 0;
        s->dy[i] = c * s->f[i] - s->psi[i] - s->d[i];
    }
    w_solve(s, ROWS, c, s->dy);
    return 1;
}

/* The same from the residual, y = [q; v]: with e = d_q + psi_q - c v (the q rows of the
 * NDF equation) and r = r(y, a), a = (d_v + psi_v) / c (the v rows multiplied by M),
 * (M + c R_v + c^2 R_q) dv = c (R_q e - r), dq = c dv - e, R = dr/dx at the last renewal.
 * Returns 0 when r is not finite. */
static int implicit_correction(Solver *s, double c)
{
    const int n = s->model.nx, m = n / 2;
    double *restrict e = s->dy, *restrict dv = s->dy + m, *restrict r = s->f, *restrict a = s->f + m;
    for (int i = 0; i < m; i++) {
        e[i] = s->d[i] + s->psi[i] - c * s->y[m + i];
        a[i] = (s->d[m + i] + s->psi[m + i]) / c;
    }
    evaluate_residual(s, s->y, a, r);
    for (int i = 0; i < m; i++) {
        if (!isfinite(r[i])) return 0;
        dv[i] = -r[i];
    }
    for (int col = 0; col < m; col++) {
        const double *restrict rq = s->R + col * m;
        const double ec = e[col];
        for (int i = 0; i < m; i++) dv[i] += rq[i] * ec;
    }
    for (int i = 0; i < m; i++) dv[i] *= c;
    lu_solve(s->W + (size_t)ROWS * n * n, s->pivots + ROWS * n, m, dv);
    for (int i = 0; i < m; i++) e[i] = c * dv[i] - e[i];
    return 1;
}

/* Factor the NDF iteration matrix for c into block ROWS of W: I - c J, or with a residual
 * M + c R_v + c^2 R_q. Returns 0 or -1 (singular). */
int factor_ndf(Solver *s, double c)
{
    const int n = s->model.nx, m = n / 2;
    if (!s->model.residual) return w_factor(s, ROWS, c);
    double *W = s->W + (size_t)ROWS * n * n;
    for (int col = 0; col < m; col++)
        for (int i = 0; i < m; i++)
            W[col * m + i] = s->R[(n + col) * m + i] + c * s->R[(m + col) * m + i]
                             + c * c * s->R[col * m + i];
    return lu_factor(W, s->pivots + ROWS * n, m);
}

/* The NDF's iteration matrix data at the history's x when not valid: J (SolverModel.
 * jacobian), or R (SolverModel.residual_jacobian at the accelerations s->a) for a model with
 * a residual. */
void renew_ndf_jacobian(Solver *s)
{
    if (!s->model.residual) {
        renew_jacobian(s);
        return;
    }
    if (s->r_age >= 0.0) return;
    evaluate_residual_jacobian(s, s->D, s->a, s->R);
    s->r_age = 0.0;
    s->rate = 1.0;
    s->lu_c = 0.0;
}

/* Simplified Newton iteration for the step: returns 1 when it converged (y, d set). */
static int newton(Solver *s, int order, double c)
{
    const int n = s->model.nx;
    const double tolerance = NEWTON_COEFFICIENT / s->error_const[order];
    double previous = 0.0;
    memset(s->d, 0, sizeof(double) * (size_t)n);
    for (int k = 0; k < NEWTON_ITERATIONS; k++) {
        if (!(s->model.residual ? implicit_correction(s, c) : explicit_correction(s, c)))
            return 0;
        const double size = rms_norm(n, s->dy, s->scale);
        if (k > 0) {
            const double rate = size / previous;
            if (rate > 2.0) return 0;   /* diverging */
            s->rate = larger(0.3 * s->rate, rate);
        }
        for (int i = 0; i < n; i++) {
            s->y[i] += s->dy[i];
            s->d[i] += s->dy[i];
        }
        if (size * smaller(1.0, s->rate) <= tolerance) return 1;
        previous = size;
    }
    return 0;
}

/* The multistep integration from t to t_end with the history in s (module comment). */
int ndf_integrate(Solver *s, double t, double t_end)
{
    const int n = s->model.nx;
    const double span = t_end - t;
    int order = (int)s->ndf_order;
    for (int steps = 0; t < t_end; steps++) {
        if (steps >= MAX_STEPS)
            return solver_fail(s, "more than %d internal steps before t=%g", MAX_STEPS, t_end);
        /* equal pieces of at most h up to t_end (h kept when it already fits) */
        const double pieces = larger(1.0, ceil((t_end - t) / s->ndf_h * (1.0 - 1e-9)));
        const int last = pieces == 1.0;
        const double landing = (t_end - t) / pieces;
        if (landing < s->ndf_h * (1.0 - 1e-9)) {
            rescale(s, order, landing / s->ndf_h);
            s->ndf_h = landing;
            s->equal_steps = 0.0;
        }
        const double h = s->ndf_h;
        if (h < 1e-14 * larger(1.0, fabs(t)))
            return solver_fail(s, "step size %g too small at t=%g (tolerance %g)", h, t,
                               s->tolerance);
        renew_ndf_jacobian(s);
        double *age = s->model.residual ? &s->r_age : &s->age;   /* of J or R */
        const double c = h / s->alpha[order];
        int singular = 0;
        if (s->lu_c != c) {
            s->lu_c = 0.0;
            singular = factor_ndf(s, c);
            if (!singular) s->lu_c = c;
        }
        /* prediction y0 = sum D[0..order], psi = sum gamma_j D[j] / alpha_k */
        double *restrict y = s->y, *restrict psi = s->psi;
        memcpy(y, s->D, sizeof(double) * (size_t)n);
        memset(psi, 0, sizeof(double) * (size_t)n);
        for (int j = 1; j <= order; j++) {
            const double *restrict row = s->D + j * n;
            const double weight = s->gamma[j] / s->alpha[order];
            for (int i = 0; i < n; i++) {
                y[i] += row[i];
                psi[i] += weight * row[i];
            }
        }
        set_scale(s, s->y);
        inputs_at(s, last ? t_end : t + h);
        if (singular || !newton(s, order, c)) {
            if (*age > 0.0) {
                *age = -1.0;   /* retry with a fresh Jacobian */
            } else {
                rescale(s, order, 0.25);
                s->ndf_h *= 0.25;
                s->equal_steps = 0.0;
            }
            continue;
        }
        set_scale(s, s->y);
        const double error = s->error_const[order] * rms_norm(n, s->d, s->scale);
        if (error > 1.0) {
            const double shrink = larger(0.2, 0.9 * pow(error, -1.0 / (order + 1)));
            rescale(s, order, shrink);
            s->ndf_h *= shrink;
            s->equal_steps = 0.0;
            continue;
        }
        /* accepted: update the differences */
        t = last ? t_end : t + h;
        for (int i = 0; i < n; i++) {
            s->D[(order + 2) * n + i] = s->d[i] - s->D[(order + 1) * n + i];
            s->D[(order + 1) * n + i] = s->d[i];
        }
        for (int j = order; j >= 0; j--) {
            double *restrict row = s->D + j * n;
            const double *restrict next = row + n;
            for (int i = 0; i < n; i++) row[i] += next[i];
        }
        memcpy(s->x, s->D, sizeof(double) * (size_t)n);
        for (int i = 0; i < implicit_half(s); i++)   /* where R is renewed next */
            s->a[i] = (s->d[n / 2 + i] + s->psi[n / 2 + i]) / c;
        *age += 1.0;
        if (*age >= NDF_JACOBIAN_AGE) *age = -1.0;
        s->equal_steps += 1.0;
        if (s->equal_steps < order + 1) continue;
        /* order and step size for the next steps */
        const double low = order > 1 ? s->error_const[order - 1] * rms_norm(n, s->D + order * n, s->scale)
                                     : HUGE_VAL;
        const double high = order < MAX_ORDER
                          ? s->error_const[order + 1] * rms_norm(n, s->D + (order + 2) * n, s->scale)
                          : HUGE_VAL;
        double growth[3];
        growth[0] = low == HUGE_VAL ? 0.0 : pow(larger(low, 1e-10), -1.0 / order);
        growth[1] = pow(larger(error, 1e-10), -1.0 / (order + 1));
        growth[2] = high == HUGE_VAL ? 0.0 : pow(larger(high, 1e-10), -1.0 / (order + 2));
        int best = 1;
        for (int i = 0; i < 3; i++)
            if (growth[i] > growth[best]) best = i;
        const double grow = smaller(MAX_GROWTH, 0.9 * growth[best]);
        if (best == 1 && grow < KEEP_STEP) continue;
        /* steps of span / k fit every communication step of this length without a change */
        const double h_new = span / ceil(span / (grow * h) * (1.0 - 1e-9));
        if (best == 1 && h_new == h) continue;
        order += best - 1;
        s->ndf_order = order;
        if (h_new != h) rescale(s, order, h_new / h);
        s->ndf_h = h_new;
        s->equal_steps = 0.0;
    }
    s->ndf_order = order;
    return 0;
}
