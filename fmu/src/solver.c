/* Embedded co-simulation solver for stiff models (solver.h): its life cycle, its saved
 * state, and the choice of a method for each communication step.
 *
 * Three methods, each in its own file:
 * - solver_affine.c: a model affine in its states (x' = A(u, p) x + b(u, p), SolverModel.
 *   affine: the pneumatic capacities and valves) whose inputs are held over the step takes
 *   an exact step;
 * - solver_extrapolation.c: the communication step right after the inputs jumped (a jump in
 *   x', and a fast transient of the stiff modes, that a multistep history spanning it would
 *   have to resolve with tiny steps) takes a one-step method, linearly implicit Euler
 *   extrapolation;
 * - solver_ndf.c: every other step, a variable-order multistep method (NDF) whose history
 *   carries over from step to step; it restarts at order 1 when the states were set from
 *   outside or after an input jump.
 * solver_change.c decides whether changed inputs are a jump or small enough for the NDF
 * history to take (only with input derivatives; without them every change is a jump, as
 * the inputs are then steps; only changes of the inputs that x' depends on, SolverModel.
 * u_drives_x, count). solver_linear.c holds the linear algebra they share.
 *
 * Input derivatives (FMI 2 fmi2SetRealInputDerivatives): the model sees u(t) = u + du (t -
 * t_comm) at every evaluation (inputs_at), J stays dx'/dx.
 *
 * The extrapolation and the NDF are W-methods in their Jacobian (SolverModel.jacobian, or
 * SolverModel.residual_jacobian for R = dr/dx): it is kept while the steps succeed and
 * renewed after a failure or after a number of accepted steps (NDF_JACOBIAN_AGE,
 * EXTRAPOLATION_JACOBIAN_AGE). Errors use the RMS norm with the scale atol_i + rtol |x_i|,
 * atol_i = rtol * nominal_i. A communication step is split into equal internal steps no
 * longer than the proposed step size, so the last one ends on the communication point; step
 * sizes, orders and the history carry over between steps.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "solver_internal.h"

#define SAVED_SCALARS 9
#define MESSAGE_LENGTH 256

/* The doubles of the saved arrays: J, D, last_u, last_du, R and a. */
static size_t saved_arrays(const Solver *s)
{
    const size_t n = (size_t)s->model.nx, m = (size_t)implicit_half(s);
    return n * (n + HISTORY) + 2 * (size_t)s->model.nu + m * (n + m + 1);
}

Solver *solver_new(const SolverModel *model)
{
    const size_t n = (size_t)model->nx, nu = (size_t)model->nu;
    Solver *s = model->alloc(1, sizeof(Solver));
    if (!s) return NULL;
    s->model = *model;
    const size_t saved = saved_arrays(s), m = (size_t)implicit_half(s);
    s->J = model->alloc(saved + n + nu + n * (7 + (ROWS + 1) * n + ROWS * ROWS) + 1,
                        sizeof(double));
    s->pivots = model->alloc((ROWS + 1) * n + 1, sizeof(int));
    if (!s->J || !s->pivots) {
        solver_free(s);
        return NULL;
    }
    s->D = s->J + n * n;
    s->last_u = s->D + HISTORY * n;
    s->last_du = s->last_u + nu;
    s->R = s->last_du + nu;
    s->a = s->R + m * (n + m);
    s->xdot = s->J + saved;
    s->u_ramp = s->xdot + n;
    s->f = s->u_ramp + nu;
    s->y = s->f + n;
    s->dy = s->y + n;
    s->d = s->dy + n;
    s->psi = s->d + n;
    s->scale = s->psi + n;
    s->W = s->scale + n;
    s->table = s->W + (ROWS + 1) * n * n;
    ndf_constants(s);
    solver_restart(s);
    return s;
}

void solver_free(Solver *s)
{
    s->model.dealloc(s->J);
    s->model.dealloc(s->pivots);
    s->model.dealloc(s);
}

void solver_restart(Solver *s)
{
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

size_t solver_state_size(const Solver *s)
{
    return SAVED_SCALARS + saved_arrays(s);
}

void solver_save(const Solver *s, double *state)
{
    const double scalars[SAVED_SCALARS] = {s->h, s->age, s->order, s->ndf_h, s->ndf_order,
                                           s->equal_steps, s->rate, s->stepped, s->r_age};
    memcpy(state, scalars, sizeof scalars);
    memcpy(state + SAVED_SCALARS, s->J, sizeof(double) * saved_arrays(s));
}

void solver_load(Solver *s, const double *state)
{
    s->h = state[0];
    s->age = state[1];
    s->order = state[2];
    s->ndf_h = state[3];
    s->ndf_order = state[4];
    s->equal_steps = state[5];
    s->rate = state[6];
    s->stepped = state[7];
    s->r_age = state[8];
    memcpy(s->J, state + SAVED_SCALARS, sizeof(double) * saved_arrays(s));
    find_structure(s);
}

int solver_fail(const Solver *s, const char *format, ...)
{
    char message[MESSAGE_LENGTH];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    s->model.error(s->model.context, message);
    return -1;
}

void inputs_at(Solver *s, double t)
{
    if (!s->ramp) return;
    const double elapsed = t - s->time;
    for (int i = 0; i < s->model.nu; i++) s->u_ramp[i] = s->u[i] + s->du[i] * elapsed;
    s->u_eval = s->u_ramp;
}

/* One communication step from t to t_end: the method for it (module comment). */
static int integrate(Solver *s, double t, double t_end)
{
    const int n = s->model.nx;
    if (s->model.affine && !s->ramp) {
        s->ndf_h = 0.0;
        if (s->model.derivatives_at_start(s->model.context, s->xdot)) return -1;
        return affine_step(s, t_end - t);
    }
    const int changed = inputs_changed(s);
    const int continued = s->ndf_h > 0.0 && !memcmp(s->D, s->x, sizeof(double) * (size_t)n);
    /* both the extrapolation and a new history start from x' = f(x) */
    if (!continued) {
        if (s->model.derivatives_at_start(s->model.context, s->xdot)) return -1;
        /* where a new history's (and small_change's) iteration matrix is evaluated */
        memcpy(s->D, s->x, sizeof(double) * (size_t)n);
        memcpy(s->a, s->xdot + n / 2, sizeof(double) * (size_t)implicit_half(s));
    }
    const int small = changed && s->ramp && (continued ? small_change(s, s->ndf_h, (int)s->ndf_order)
                                                       : small_change(s, t_end - t, 1));
    const int jump = changed && !small;
    if (small && continued) move_kink(s);
    if (jump) {
        if (s->model.derivatives_at_start(s->model.context, s->xdot)) return -1;
        const int status = extrapolation_integrate(s, t, t_end);
        s->ndf_h = 0.0;   /* the history starts again after the jump */
        return status;
    }
    if (!continued) start_history(s, t, t_end - t);
    return ndf_integrate(s, t, t_end);
}

int solver_integrate(Solver *s, double t, double t_end, double rtol, double *x,
                     const double *u, const double *du)
{
    const int nu = s->model.nu;
    if (s->model.nx == 0 || t_end <= t) return 0;
    s->time = t;
    s->tolerance = rtol;
    s->x = x;
    s->u = u;
    s->du = du;
    s->u_eval = u;
    s->ramp = 0;
    for (int i = 0; i < nu; i++) s->ramp |= s->model.u_drives_x[i] && du[i] != 0.0;
    const int status = integrate(s, t, t_end);
    for (int i = 0; i < nu; i++) s->last_u[i] = u[i] + du[i] * (t_end - t);   /* u at t_end */
    memcpy(s->last_du, du, sizeof(double) * (size_t)nu);
    s->stepped = 1.0;
    return status;
}
