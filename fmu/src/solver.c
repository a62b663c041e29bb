/* Embedded co-simulation solver for stiff models: two methods over one Jacobian.
 *
 * While the inputs are held (from one communication step to the next), a variable-order,
 * quasi-constant step multistep method: the numerical differentiation formulas (NDF,
 * orders 1-5; Shampine and Reichelt, "The MATLAB ODE Suite", SIAM J. Sci. Comput. 18,
 * 1997, in the form of SciPy's BDF). Its history D[0..order+2] holds modified divided
 * differences (D[0] = x, D[j] the j-th backward difference at the step size h). A step
 * predicts y0 = sum D[0..order] and solves y - c f(y) - y0 + psi = 0, c = h / alpha_k,
 * psi = sum_j gamma_j D[j] / alpha_k, by a simplified Newton iteration with I - c J; for
 * a mechanical model with a residual r(x, u, p, a) (x = [q; v], x' = [v; a], r = 0 at
 * the model's accelerations, dr/da = M) the v rows are multiplied by M and the iteration
 * solves (M + c R_v + c^2 R_q) dv = c (R_q e - r) with R = dr/dx (implicit_correction):
 * r needs neither M nor its factorization, so it is cheaper than f. The Newton test
 * follows CVODE (Hindmarsh et al., ACM TOMS 31, 2005): a correction is accepted when its
 * norm times the convergence rate estimate (carried from step to step) is below
 * NEWTON_COEFFICIENT of the error test, so most steps take one evaluation. The local
 * error is error_const_k times the total correction; after order + 1 steps at one step
 * size the order moves by at most one, to the largest step that the error estimates of
 * orders k - 1, k, k + 1 allow, rounded down to span / k for a communication step span
 * (so the next communication steps of the same length need no change). The history
 * restarts at order 1 when the states were set from outside or after an input jump.
 *
 * Input derivatives (FMI 2 fmi2SetRealInputDerivatives): the model sees u(t) = u + du (t -
 * t_comm) at every evaluation (inputs_at), J stays dx'/dx. A change of the inputs at the
 * next communication point against the extrapolated u + du h (and of du) is taken by the
 * NDF when its linearized effect on the next step is below SMALL_CHANGE of the tolerance
 * (SMALL_MECHANICAL_CHANGE for a mechanical model, whose kink the history takes to second
 * order) (small_change), its kink in x' moved into the history (move_kink); a larger change
 * is a jump. Without input derivatives every change is one.
 *
 * For the communication step right after the inputs changed (a jump in x', and a fast
 * transient of the stiff modes, that a multistep history spanning it would have to resolve
 * with tiny steps), a one-step method: linearly implicit Euler extrapolation with adaptive
 * order (SEULEX-like). One macro step of size H runs (I - h J)(y_{i+1} - y_i) = h f(y_i),
 * h = H / n_j, with n_j = j + 1 substeps, j = 0, 1, ..., and extrapolates (Aitken-Neville):
 * row j of the tableau gives order j + 1, the difference of its last two entries estimates
 * the error (Richardson). A step stops at the first row near the target row k whose
 * estimate passes (rows k - 1, k, k + 1) and is rejected early when the estimates do not
 * fall fast enough; the next target and step size minimize the work per unit step (Hairer
 * and Wanner, Solving ODEs II, Sec. IV.9; Deuflhard 1985), with k no lower than
 * lowest_target(rtol). The LU factors of each row's I - h J are kept while J and h do not
 * change.
 *
 * A model affine in its states (x' = A(u, p) x + b(u, p), ModelInfo.affine: the pneumatic
 * capacities and valves) whose inputs are held over the step takes none of these: its step is
 * exact, x + h phi1(h A) f(x) (affine_step). Only changes of the inputs that x' depends on
 * (ModelInfo.u_drives_x) count as changes.
 *
 * Both are W-methods in their Jacobian (the generated dense pamarm_jac, or pamarm_rjac for
 * R): it is kept while the steps succeed and renewed after a failure or NDF_JACOBIAN_AGE /
 * EXTRAPOLATION_JACOBIAN_AGE accepted steps. When J = [0 I; A B] (x = [q; q'], as in the
 * arm) only the Schur complement I - c B - c^2 A of half the size is factored. Errors use
 * the RMS norm with the scale atol_i + rtol |x_i|, atol_i = rtol * nominal_i. A
 * communication step is split into equal internal steps no longer than the proposed step
 * size, so the last one ends on the communication point; step sizes, orders and the
 * history carry over between steps.
 */
#include <math.h>
#include <string.h>

#include "model.h"

#define MAX_STEPS 1000000
#define ROWS 9                        /* extrapolation: rows of the tableau, orders 1..9 */
#define LU_COST 0.5                   /* one LU and its solves, in derivative evaluations */
#define EXTRAPOLATION_JACOBIAN_AGE 10
#define MAX_ORDER 5                   /* NDF */
#define HISTORY (MAX_ORDER + 3)       /* rows of D */
#define NEWTON_ITERATIONS 4
#define NEWTON_COEFFICIENT 0.1        /* Newton error allowed, as a fraction of the error test */
#define NDF_JACOBIAN_AGE 25
#define MAX_GROWTH 10.0
#define KEEP_STEP 1.2                 /* NDF step-size changes below this factor are not made */
#define SMALL_CHANGE 0.1              /* input changes that keep the NDF history (small_change) */
#define SMALL_MECHANICAL_CHANGE 100.0 /* the same for a model with a residual (move_kink) */

/* max and min of two numbers (fmax and fmin without their NaN rules, which make them
 * library calls at -O2; the solver compares finite values only). */
static inline double larger(double a, double b) { return a > b ? a : b; }
static inline double smaller(double a, double b) { return a < b ? a : b; }

/* NDF constants (Shampine and Reichelt, Table 1). */
static const double KAPPA[MAX_ORDER + 2] = {0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0, 0.0};

typedef struct {
    /* saved in FMU state snapshots (solver_save): */
    double h;            /* extrapolation: proposed next step size; 0 = choose one */
    double age;          /* accepted steps since J was evaluated; < 0 = J not valid */
    double order;        /* extrapolation: target row (lowest_target .. ROWS - 2); 0 = choose */
    double ndf_h;        /* NDF step size of the history D; 0 = no history */
    double ndf_order;    /* NDF order 1..MAX_ORDER */
    double equal_steps;  /* NDF steps since h or the order changed */
    double rate;         /* NDF Newton convergence rate estimate */
    double stepped;      /* 1 when u, du hold the inputs of the last step at its end */
    double r_age;        /* NDF steps since R was evaluated; < 0 = R not valid */
    double *J, *D, *u;   /* contiguous: J (n x n), D (HISTORY x n), u (nu), then du, R, a: */
    double *du;          /* the input derivatives of the last step (nu) */
    double *R;           /* [dr/dx dr/da] (m x (n + m)) of a model with a residual r */
    double *a;           /* the accelerations R was (is to be) evaluated at (m) */
    /* work: */
    double *f, *W, *y, *dy, *table, *d, *psi, *scale;
    double lu_h[ROWS];   /* extrapolation: substep of the factors in W + j n n; 0 = not valid */
    double lu_c;         /* NDF: c of the factors in W + ROWS n n; 0 = not valid */
    double gamma[MAX_ORDER + 2], alpha[MAX_ORDER + 2], error_const[MAX_ORDER + 2];
    int *pivots;
    int half;            /* m when J = [0 I; A B] (x = [q; q'], m = nx / 2), else 0 */
    int ramp;            /* this step's inputs have derivatives: u(t) = u + du (t - time) */
} Solver;

#define SAVED_SCALARS 9

/* m = nx / 2 when the model has a residual r(x, u, p, a) (x = [q; v], x' = [v; a]), else 0. */
static size_t implicit_half(const Instance *inst)
{
    return inst->info->res ? (size_t)inst->info->nx / 2 : 0;
}

static size_t saved_arrays(const Instance *inst)
{
    const size_t n = (size_t)inst->info->nx, m = implicit_half(inst);
    return n * (n + HISTORY) + 2 * (size_t)inst->info->nu + m * (n + m + 1);
}

void *solver_new(Instance *inst)
{
    const size_t n = (size_t)inst->info->nx;
    Solver *s = inst->alloc(1, sizeof(Solver));
    if (!s) return NULL;
    s->J = inst->alloc(saved_arrays(inst) + n * (7 + (ROWS + 1) * n + ROWS * ROWS) + 1,
                       sizeof(double));
    s->pivots = inst->alloc((ROWS + 1) * n + 1, sizeof(int));
    if (!s->J || !s->pivots) {
        solver_free(inst, s);
        return NULL;
    }
    s->D = s->J + n * n;
    s->u = s->D + HISTORY * n;
    s->du = s->u + inst->info->nu;
    s->R = s->du + inst->info->nu;
    s->a = s->R + implicit_half(inst) * (n + implicit_half(inst));
    s->f = s->J + saved_arrays(inst);
    s->y = s->f + n;
    s->dy = s->y + n;
    s->d = s->dy + n;
    s->psi = s->d + n;
    s->scale = s->psi + n;
    s->W = s->scale + n;
    s->table = s->W + (ROWS + 1) * n * n;
    s->gamma[0] = 0.0;
    for (int k = 1; k <= MAX_ORDER + 1; k++) s->gamma[k] = s->gamma[k - 1] + 1.0 / k;
    for (int k = 0; k <= MAX_ORDER + 1; k++) {
        s->alpha[k] = (1.0 - KAPPA[k]) * s->gamma[k];
        s->error_const[k] = KAPPA[k] * s->gamma[k] + 1.0 / (k + 1);
    }
    solver_restart(s);
    return s;
}

void solver_free(Instance *inst, void *solver)
{
    Solver *s = solver;
    inst->dealloc(s->J);
    inst->dealloc(s->pivots);
    inst->dealloc(s);
}

static void forget_factors(Solver *s)
{
    for (int j = 0; j < ROWS; j++) s->lu_h[j] = 0.0;
    s->lu_c = 0.0;
}

void solver_restart(void *solver)
{
    Solver *s = solver;
    s->h = 0.0;
    s->age = -1.0;
    s->order = 0.0;
    s->ndf_h = 0.0;
    s->ndf_order = 1.0;
    s->equal_steps = 0.0;
    s->rate = 1.0;
    s->stepped = 0.0;
    s->r_age = -1.0;
    forget_factors(s);
}

size_t solver_state_size(const Instance *inst)
{
    return SAVED_SCALARS + saved_arrays(inst);
}

void solver_save(const Instance *inst, const void *solver, double *state)
{
    const Solver *s = solver;
    const double scalars[SAVED_SCALARS] = {s->h, s->age, s->order, s->ndf_h, s->ndf_order,
                                           s->equal_steps, s->rate, s->stepped, s->r_age};
    memcpy(state, scalars, sizeof scalars);
    memcpy(state + SAVED_SCALARS, s->J, sizeof(double) * saved_arrays(inst));
}

static void find_structure(const Instance *inst, Solver *s);

void solver_load(const Instance *inst, void *solver, const double *state)
{
    Solver *s = solver;
    s->h = state[0];
    s->age = state[1];
    s->order = state[2];
    s->ndf_h = state[3];
    s->ndf_order = state[4];
    s->equal_steps = state[5];
    s->rate = state[6];
    s->stepped = state[7];
    s->r_age = state[8];
    memcpy(s->J, state + SAVED_SCALARS, sizeof(double) * saved_arrays(inst));
    find_structure(inst, s);
}

/* Set s->half when the upper half of J is exactly [0 I] (a mechanical model x = [q; q'],
 * x' = [q'; a(q, q')]); forget the factors. */
static void find_structure(const Instance *inst, Solver *s)
{
    const int n = inst->info->nx, m = n / 2;
    s->half = n % 2 == 0 ? m : 0;
    for (int c = 0; c < n && s->half; c++)
        for (int i = 0; i < m; i++)
            if (s->J[c * n + i] != (c == i + m ? 1.0 : 0.0)) s->half = 0;
    forget_factors(s);
}

/* J = df/dx at inst->x when it is not valid. */
static void renew_jacobian(Instance *inst, Solver *s)
{
    if (s->age >= 0.0) return;
    model_evaluate(inst, inst->info->jac, inst->x, s->J);
    s->age = 0.0;
    s->rate = 1.0;
    find_structure(inst, s);
}

/* LU factorization with partial pivoting of the column-major n x n matrix A in place. */
static int lu_factor(double *A, int *pivots, int n)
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
static void lu_solve(const double *A, const int *pivots, int n, double *restrict b)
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
 * I - c B - c^2 A (m x m, 8x fewer operations). Returns 0 or -1 (singular). */
static int factor(const Instance *inst, Solver *s, int slot, double c)
{
    const int n = inst->info->nx, m = s->half;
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
static void solve(const Instance *inst, const Solver *s, int slot, double c, double *b)
{
    const int n = inst->info->nx, m = s->half;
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

/* Let the generated functions see the inputs at time t of the current step (the explicit
 * time dependence of x' = f(x, u(t), p); the Jacobians stay those with respect to x). */
static void inputs_at(Instance *inst, const Solver *s, double t)
{
    if (!s->ramp) return;
    model_inputs_at(inst, t, inst->u_ramp);
    inst->u_eval = inst->u_ramp;
}

/* ---- linearly implicit Euler extrapolation (after an input jump) ---------------------- */

/* T(j, k) of the extrapolation tableau: n values each. */
#define T(j, k) (s->table + ((j) * ROWS + (k)) * n)

/* Row j of the tableau for a macro step of size h from inst->x at t (f = f(t, x) given): j + 1
 * linearly implicit Euler substeps, then the extrapolation. With ramped inputs the substeps
 * solve (I - hs J) dy = hs f + hs^2 f_t (f_t in s->psi): the method on the autonomous system
 * (x, t) with the time column of its Jacobian (Hairer and Wanner, Sec. IV.9; without it the
 * arm at 1e-6 needs twice the work). Returns 0, or -1 when W is singular or a value is not
 * finite. */
static int tableau_row(Instance *inst, Solver *s, double t, double h, int j)
{
    const int n = inst->info->nx, steps = j + 1;
    const double hs = h / steps;
    if (s->lu_h[j] != hs) {
        s->lu_h[j] = 0.0;
        if (factor(inst, s, j, hs)) return -1;
        s->lu_h[j] = hs;
    }
    memcpy(s->y, inst->x, sizeof(double) * (size_t)n);
    for (int m = 0; m < steps; m++) {
        if (m == 0) memcpy(s->dy, s->f, sizeof(double) * (size_t)n);
        else {
            inputs_at(inst, s, t + m * hs);
            model_evaluate(inst, inst->info->ode, s->y, s->dy);
        }
        for (int i = 0; i < n; i++) s->dy[i] *= hs;
        if (s->ramp)   /* the time column of the autonomous system's Jacobian */
            for (int i = 0; i < n; i++) s->dy[i] += hs * hs * s->psi[i];
        solve(inst, s, j, hs, s->dy);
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
static double row_error(const Instance *inst, const Solver *s, int j)
{
    const int n = inst->info->nx;
    const double rtol = inst->tolerance;
    double sum = 0.0;
    for (int i = 0; i < n; i++) {
        const double x1 = T(j, j)[i];
        const double scale = rtol * (inst->info->x_nominal[i] + larger(fabs(inst->x[i]), fabs(x1)));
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
static Status extrapolation_integrate(Instance *inst, Solver *s, double t, double t_end)
{
    const int n = inst->info->nx;
    double h = s->h > 0.0 ? s->h : 1e-2 * (t_end - t);   /* proposed step size */
    const int lowest = lowest_target(inst->tolerance);
    int k = s->order > 0.0 ? (int)s->order : lowest;
    double errors[ROWS], hopt[ROWS], work[ROWS];   /* hopt, work: only where needed */
    int fresh = 1;   /* f is evaluated at the current x: solver_integrate left f(x) in xdot */
    memcpy(s->f, inst->xdot, sizeof(double) * (size_t)n);
    for (int steps = 0; t < t_end; steps++) {
        if (steps >= MAX_STEPS)
            return model_error(inst, "%s: more than %d internal steps before t=%g",
                               inst->instance_name, MAX_STEPS, t_end);
        const double pieces = larger(1.0, ceil((t_end - t) / h * (1.0 - 1e-9)));
        const int last = pieces == 1.0;
        const double h_try = (t_end - t) / pieces;
        if (!fresh) {
            inputs_at(inst, s, t);
            model_evaluate(inst, inst->info->ode, inst->x, s->f);
            fresh = 1;
        }
        if (s->ramp) {   /* f_t by a difference over the macro step, into the NDF work psi */
            inputs_at(inst, s, t + h_try);
            model_evaluate(inst, inst->info->ode, inst->x, s->psi);
            for (int i = 0; i < n; i++) s->psi[i] = (s->psi[i] - s->f[i]) / h_try;
        }
        if (s->age >= EXTRAPOLATION_JACOBIAN_AGE) s->age = -1.0;
        renew_jacobian(inst, s);
        int accepted = -1, failed = 0, top = 0;   /* top: last row with an estimate */
        for (int j = 0; j <= k + 1 && j < ROWS; j++) {
            if (tableau_row(inst, s, t, h_try, j)) {
                failed = 1;
                break;
            }
            if (j == 0) continue;
            top = j;
            const double err = errors[j] = row_error(inst, s, j);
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
            memcpy(inst->x, T(top, top), sizeof(double) * (size_t)n);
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
                return model_error(inst, "%s: step size %g too small at t=%g (tolerance %g)",
                                   inst->instance_name, h, t, inst->tolerance);
        }
    }
    s->h = h;
    s->order = k;
    return STATUS_OK;
}

/* ---- exact steps of a model affine in its states (inputs held) ------------------------ */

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
 * VECTOR_NORM. inst->xdot holds f(x); the work matrices (3 (n + 1)^2 doubles) are the
 * extrapolation's W and tableau, which follow each other. */
static Status affine_step(Instance *inst, Solver *s, double h)
{
    const int n = inst->info->nx, k = n + 1;
    double *restrict B = s->W, *restrict E = B + k * k, *restrict work = E + k * k;
    model_evaluate(inst, inst->info->jac, inst->x, s->J);
    s->age = -1.0;   /* J holds at this step's inputs only */
    forget_factors(s);
    double size = 0.0, column = 0.0;   /* 1-norms of h A and of h f */
    for (int j = 0; j < n; j++) {
        double sum = 0.0;
        for (int i = 0; i < n; i++) sum += fabs(h * s->J[j * n + i]);
        size = larger(size, sum);
        column += fabs(h * inst->xdot[j]);
    }
    if (!isfinite(size) || !isfinite(column))
        return model_error(inst, "%s: x' or its Jacobian is not finite at t=%g",
                           inst->instance_name, inst->time);
    if (column == 0.0) return STATUS_OK;   /* at rest: x' = 0 stays 0 */
    const int squarings = size > VECTOR_NORM ? (int)ceil(log2(size / SQUARED_NORM)) : 0;
    const double scale = ldexp(h, -squarings), norm_B = ldexp(size, -squarings);
    const double sigma = column / larger(norm_B, SQUARED_NORM);   /* h f's column at B's size */
    for (int j = 0; j < n; j++) {
        for (int i = 0; i < n; i++) B[j * k + i] = scale * s->J[j * n + i];
        B[j * k + n] = 0.0;
    }
    for (int i = 0; i < n; i++) B[n * k + i] = scale * inst->xdot[i] / sigma;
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
    for (int i = 0; i < n; i++) inst->x[i] += sigma * result[i];
    for (int i = 0; i < n; i++)
        if (!isfinite(inst->x[i]))
            return model_error(inst, "%s: the exact step from t=%g is not finite",
                               inst->instance_name, inst->time);
    return STATUS_OK;
}

/* ---- numerical differentiation formulas (inputs held) ------------------------------- */

/* RMS norm of v / scale. */
static double norm(int n, const double *v, const double *scale)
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
static void rescale(const Instance *inst, Solver *s, int order, double factor)
{
    const int n = inst->info->nx;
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
static void set_scale(const Instance *inst, Solver *s, const double *y)
{
    const double rtol = inst->tolerance;
    for (int i = 0; i < inst->info->nx; i++) {
        const double a = fabs(inst->x[i]), b = fabs(y[i]);
        s->scale[i] = rtol * (inst->info->x_nominal[i] + (a > b ? a : b));
    }
}

/* A new history at inst->x: order 1, D[1] = h f(x) (inst->xdot holds f(x)), h from the
 * size of f and of its change over a trial step (Hairer, Norsett and Wanner, Solving ODEs I,
 * Sec. II.4). */
static void start(Instance *inst, Solver *s, double t, double span)
{
    const int n = inst->info->nx;
    const double *f = inst->xdot;
    set_scale(inst, s, inst->x);
    const double d0 = norm(n, inst->x, s->scale), d1 = norm(n, f, s->scale);
    const double h0 = smaller(span, d0 < 1e-5 || d1 < 1e-5 ? 1e-6 : 0.01 * d0 / d1);
    for (int i = 0; i < n; i++) s->y[i] = inst->x[i] + h0 * f[i];
    inputs_at(inst, s, t + h0);
    model_evaluate(inst, inst->info->ode, s->y, s->f);
    for (int i = 0; i < n; i++) s->dy[i] = (s->f[i] - f[i]) / h0;
    const double d2 = larger(d1, norm(n, s->dy, s->scale));
    const double h1 = d2 <= 1e-15 ? larger(1e-6, 1e-3 * h0) : sqrt(0.01 / d2);
    s->ndf_h = smaller(span, smaller(100.0 * h0, h1));
    memset(s->D, 0, sizeof(double) * (size_t)(HISTORY * n));
    memcpy(s->D, inst->x, sizeof(double) * (size_t)n);
    for (int i = 0; i < n; i++) s->D[n + i] = s->ndf_h * f[i];
    s->ndf_order = 1.0;
    s->equal_steps = 0.0;
    memcpy(s->a, f + n / 2, sizeof(double) * implicit_half(inst));
}

/* Newton correction dy for y = y0 + d from x' = f(y): (I - c J) dy = c f(y) - psi - d.
 * Returns 0 when f is not finite. */
static int explicit_correction(Instance *inst, Solver *s, double c)
{
    const int n = inst->info->nx;
    model_evaluate(inst, inst->info->ode, s->y, s->f);
    for (int i = 0; i < n; i++) {
        if (!isfinite(s->f[i])) return 0;
        s->dy[i] = c * s->f[i] - s->psi[i] - s->d[i];
    }
    solve(inst, s, ROWS, c, s->dy);
    return 1;
}

/* The same from the residual, y = [q; v]: with e = d_q + psi_q - c v (the q rows of the
 * NDF equation) and r = r(y, a), a = (d_v + psi_v) / c (the v rows multiplied by M),
 * (M + c R_v + c^2 R_q) dv = c (R_q e - r), dq = c dv - e, R = dr/dx at the last renewal.
 * Returns 0 when r is not finite. */
static int implicit_correction(Instance *inst, Solver *s, double c)
{
    const int n = inst->info->nx, m = n / 2;
    double *restrict e = s->dy, *restrict dv = s->dy + m, *restrict r = s->f, *restrict a = s->f + m;
    for (int i = 0; i < m; i++) {
        e[i] = s->d[i] + s->psi[i] - c * s->y[m + i];
        a[i] = (s->d[m + i] + s->psi[m + i]) / c;
    }
    model_evaluate_at(inst, inst->info->res, s->y, a, r);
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
static int factor_ndf(const Instance *inst, Solver *s, double c)
{
    const int n = inst->info->nx, m = n / 2;
    if (!inst->info->res) return factor(inst, s, ROWS, c);
    double *W = s->W + (size_t)ROWS * n * n;
    for (int col = 0; col < m; col++)
        for (int i = 0; i < m; i++)
            W[col * m + i] = s->R[(n + col) * m + i] + c * s->R[(m + col) * m + i]
                             + c * c * s->R[col * m + i];
    return lu_factor(W, s->pivots + ROWS * n, m);
}

/* The NDF's iteration matrix data at the history's x when not valid: J (pamarm_jac), or R
 * (pamarm_rjac at the accelerations s->a) for a model with a residual. */
static void renew_ndf_jacobian(Instance *inst, Solver *s)
{
    if (!inst->info->res) {
        renew_jacobian(inst, s);
        return;
    }
    if (s->r_age >= 0.0) return;
    model_evaluate_at(inst, inst->info->rjac, s->D, s->a, s->R);
    s->r_age = 0.0;
    s->rate = 1.0;
    s->lu_c = 0.0;
}

/* Simplified Newton iteration for the step: returns 1 when it converged (y, d set). */
static int newton(Instance *inst, Solver *s, int order, double c)
{
    const int n = inst->info->nx;
    const double tolerance = NEWTON_COEFFICIENT / s->error_const[order];
    double previous = 0.0;
    memset(s->d, 0, sizeof(double) * (size_t)n);
    for (int k = 0; k < NEWTON_ITERATIONS; k++) {
        if (!(inst->info->res ? implicit_correction(inst, s, c) : explicit_correction(inst, s, c)))
            return 0;
        const double size = norm(n, s->dy, s->scale);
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
static Status ndf_integrate(Instance *inst, Solver *s, double t, double t_end)
{
    const int n = inst->info->nx;
    const double span = t_end - t;
    int order = (int)s->ndf_order;
    for (int steps = 0; t < t_end; steps++) {
        if (steps >= MAX_STEPS)
            return model_error(inst, "%s: more than %d internal steps before t=%g",
                               inst->instance_name, MAX_STEPS, t_end);
        /* equal pieces of at most h up to t_end (h kept when it already fits) */
        const double pieces = larger(1.0, ceil((t_end - t) / s->ndf_h * (1.0 - 1e-9)));
        const int last = pieces == 1.0;
        const double landing = (t_end - t) / pieces;
        if (landing < s->ndf_h * (1.0 - 1e-9)) {
            rescale(inst, s, order, landing / s->ndf_h);
            s->ndf_h = landing;
            s->equal_steps = 0.0;
        }
        const double h = s->ndf_h;
        if (h < 1e-14 * larger(1.0, fabs(t)))
            return model_error(inst, "%s: step size %g too small at t=%g (tolerance %g)",
                               inst->instance_name, h, t, inst->tolerance);
        renew_ndf_jacobian(inst, s);
        double *age = inst->info->res ? &s->r_age : &s->age;   /* of J or R */
        const double c = h / s->alpha[order];
        int singular = 0;
        if (s->lu_c != c) {
            s->lu_c = 0.0;
            singular = factor_ndf(inst, s, c);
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
        set_scale(inst, s, s->y);
        inputs_at(inst, s, last ? t_end : t + h);
        if (singular || !newton(inst, s, order, c)) {
            if (*age > 0.0) {
                *age = -1.0;   /* retry with a fresh Jacobian */
            } else {
                rescale(inst, s, order, 0.25);
                s->ndf_h *= 0.25;
                s->equal_steps = 0.0;
            }
            continue;
        }
        set_scale(inst, s, s->y);
        const double error = s->error_const[order] * norm(n, s->d, s->scale);
        if (error > 1.0) {
            const double shrink = larger(0.2, 0.9 * pow(error, -1.0 / (order + 1)));
            rescale(inst, s, order, shrink);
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
        memcpy(inst->x, s->D, sizeof(double) * (size_t)n);
        for (int i = 0; i < (int)implicit_half(inst); i++)   /* where R is renewed next */
            s->a[i] = (s->d[n / 2 + i] + s->psi[n / 2 + i]) / c;
        *age += 1.0;
        if (*age >= NDF_JACOBIAN_AGE) *age = -1.0;
        s->equal_steps += 1.0;
        if (s->equal_steps < order + 1) continue;
        /* order and step size for the next steps */
        const double low = order > 1 ? s->error_const[order - 1] * norm(n, s->D + order * n, s->scale)
                                     : HUGE_VAL;
        const double high = order < MAX_ORDER
                          ? s->error_const[order + 1] * norm(n, s->D + (order + 2) * n, s->scale)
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
        if (h_new != h) rescale(inst, s, order, h_new / h);
        s->ndf_h = h_new;
        s->equal_steps = 0.0;
    }
    s->ndf_order = order;
    return STATUS_OK;
}

/* x' (or, with a residual, r at the accelerations s->a) at inst->x for the inputs w + dw h / 2,
 * their mean over a step h, into result. */
static void evaluate_inputs(Instance *inst, const Solver *s, const double *w, const double *dw,
                            double h, double *result)
{
    for (int i = 0; i < inst->info->nu; i++) inst->u_ramp[i] = w[i] + 0.5 * h * dw[i];
    inst->u_eval = inst->u_ramp;
    if (inst->info->res) model_evaluate_at(inst, inst->info->res, inst->x, s->a, result);
    else model_evaluate(inst, inst->info->ode, inst->x, result);
    inst->u_eval = inst->u;
}

/* Whether changed inputs may be taken by the NDF (keeping its history, or starting one at
 * order 1 with a step h of the whole communication step): the master's new u differs from
 * the extrapolated u + du h_comm by a jump (and du by a change of slope) whose effect on the
 * solution of the next NDF step, the linearized change c (I - c J)^-1 df (df: the change of
 * x' at the inputs' mean over the step; with a residual c (M + c R_v + c^2 R_q)^-1 dr in the
 * velocities, c times that in the positions), is below SMALL_CHANGE in the error norm: a
 * kink in x' that small is below what the steps' error estimates control anyway, and so is
 * the transient of the stiff modes it excites. A mechanical model's kink (in a only) enters
 * the history to second order in q (move_kink): on three_section_motions (arm at 1e-5,
 * 1 ms) its error against a 1e-8 run is 1.5e-4 of max |q| for limits from 30 to 300, that
 * of the NDF at 1e-5 without changes (7.4e-5 on the arm's default scenario), against 1.8e-5
 * at 0.1, where every step is a jump (3x the work); hence SMALL_MECHANICAL_CHANGE. The
 * iteration matrix is the one the next step uses; two evaluations of x' (or r). Leaves the
 * change in s->dy (for move_kink). */
static int small_change(Instance *inst, Solver *s, double h, int order)
{
    const int n = inst->info->nx, m = n / 2;
    const double c = h / s->alpha[order];
    renew_ndf_jacobian(inst, s);
    if (s->lu_c != c) {
        s->lu_c = 0.0;
        if (factor_ndf(inst, s, c)) return 0;
        s->lu_c = c;
    }
    evaluate_inputs(inst, s, inst->u, inst->du, h, s->dy);
    evaluate_inputs(inst, s, s->u, s->du, h, s->f);
    if (inst->info->res) {
        double *restrict dq = s->dy, *restrict dv = s->dy + m;
        for (int i = 0; i < m; i++) dv[i] = c * (s->dy[i] - s->f[i]);
        lu_solve(s->W + (size_t)ROWS * n * n, s->pivots + ROWS * n, m, dv);
        for (int i = 0; i < m; i++) dq[i] = c * dv[i];
    } else {
        for (int i = 0; i < n; i++) s->dy[i] = c * (s->dy[i] - s->f[i]);
        solve(inst, s, ROWS, c, s->dy);
    }
    for (int i = 0; i < n; i++)
        if (!isfinite(s->dy[i])) return 0;
    set_scale(inst, s, inst->x);
    return norm(n, s->dy, s->scale) <= (inst->info->res ? SMALL_MECHANICAL_CHANGE : SMALL_CHANGE);
}

/* Move the kink of a small input change into the history: x' changes at the communication
 * point by dx' = (the change small_change left in s->dy) / c, so the history's interpolant
 * continues as p(t) + (t - t_comm) dx', whose differences change in D[1] only: D[1] += h dx' =
 * alpha_k s->dy. In a mechanical model (x = [q; v], x' = [v; a]) only a changes, by da = -dv / c
 * (dv: the velocity rows of s->dy, from dr = -M da): v's interpolant gains (t - t_comm) da and
 * q's (t - t_comm)^2 da / 2, whose backward differences are -h^2 da / 2 (D[1]) and h^2 da (D[2],
 * where the order holds one). (Without the kink the chamber's and supply's errors at 1e-6 were
 * 3-4x larger; without the q terms the arm's, at SMALL_MECHANICAL_CHANGE, 2x.) */
static void move_kink(const Instance *inst, Solver *s)
{
    const int n = inst->info->nx, m = (int)implicit_half(inst);
    const double alpha = s->alpha[(int)s->ndf_order];
    double *restrict first = s->D + n;
    if (m) {
        const double c = s->ndf_h / alpha;
        double *restrict second = s->D + 2 * n;
        for (int i = 0; i < m; i++) {
            first[m + i] -= alpha * s->dy[m + i];   /* dr = -M da */
            first[i] += 0.5 * alpha * alpha * c * s->dy[m + i];   /* q'' = a: -h^2 da / 2 */
            if (s->ndf_order >= 2) second[i] -= alpha * alpha * c * s->dy[m + i];   /* +h^2 da */
        }
    } else
        for (int i = 0; i < n; i++) first[i] += alpha * s->dy[i];
}

/* Whether the inputs a and b differ in an input that x' depends on: the others (a valve's port
 * pressures, which reach only its flows) do not change the integration. */
static int driving_inputs_differ(const ModelInfo *info, const double *a, const double *b)
{
    for (int i = 0; i < info->nu; i++)
        if (info->u_drives_x[i] && a[i] != b[i]) return 1;
    return 0;
}

static Status integrate(Instance *inst, Solver *s, double t, double t_end)
{
    const int n = inst->info->nx;
    Status status;
    if (inst->info->affine && !s->ramp) {
        s->ndf_h = 0.0;
        if ((status = model_update_parts(inst, STALE_DERIVATIVES))) return status;
        return affine_step(inst, s, t_end - t);
    }
    const int changed = s->stepped != 0.0 && (driving_inputs_differ(inst->info, s->u, inst->u)
                                              || driving_inputs_differ(inst->info, s->du, inst->du));
    const int continued = s->ndf_h > 0.0 && !memcmp(s->D, inst->x, sizeof(double) * (size_t)n);
    /* both the extrapolation and a new history start from x' = f(x) */
    if (!continued) {
        if ((status = model_update_parts(inst, STALE_DERIVATIVES))) return status;
        /* where a new history's (and small_change's) iteration matrix is evaluated */
        memcpy(s->D, inst->x, sizeof(double) * (size_t)n);
        memcpy(s->a, inst->xdot + n / 2, sizeof(double) * implicit_half(inst));
    }
    /* without input derivatives every change is a jump, as the inputs are then steps */
    const int small = changed && s->ramp && (continued ? small_change(inst, s, s->ndf_h, (int)s->ndf_order)
                                                       : small_change(inst, s, t_end - t, 1));
    const int jump = changed && !small;
    if (small && continued) move_kink(inst, s);
    if (jump) {
        if ((status = model_update_parts(inst, STALE_DERIVATIVES))) return status;
        status = extrapolation_integrate(inst, s, t, t_end);
        s->ndf_h = 0.0;   /* the history starts again after the jump */
        return status;
    }
    if (!continued) start(inst, s, t, t_end - t);
    return ndf_integrate(inst, s, t, t_end);
}

Status solver_integrate(Instance *inst, double t_end)
{
    Solver *s = inst->solver;
    const int nu = inst->info->nu;
    const double t = inst->time;
    if (inst->info->nx == 0 || t_end <= t) return STATUS_OK;
    s->ramp = 0;
    for (int i = 0; i < nu; i++) s->ramp |= inst->info->u_drives_x[i] && inst->du[i] != 0.0;
    const Status status = integrate(inst, s, t, t_end);
    inst->u_eval = inst->u;
    model_inputs_at(inst, t_end, s->u);   /* what the inputs will be at t_end */
    memcpy(s->du, inst->du, sizeof(double) * (size_t)nu);
    s->stepped = 1.0;
    return status;
}
