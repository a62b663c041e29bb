/* The change test of input derivatives (FMI 2 fmi2SetRealInputDerivatives): whether inputs
 * that changed at a communication point are a jump (solver_extrapolation.c) or small enough
 * for the NDF history to take (solver_ndf.c), and, when they are, their kink moved into the
 * history.
 *
 * A change of the inputs at the next communication point against the extrapolated u + du h
 * (and of du) is taken by the NDF when its linearized effect on the next step is below
 * SMALL_CHANGE of the tolerance (SMALL_MECHANICAL_CHANGE for a mechanical model, whose kink
 * the history takes to second order) (small_change), its kink in x' moved into the history
 * (move_kink); a larger change is a jump. Only changes of the inputs that x' depends on
 * (SolverModel.u_drives_x) count.
 */
#include <math.h>

#include "solver_internal.h"

#define SMALL_CHANGE 0.1              /* input changes that keep the NDF history (small_change) */
#define SMALL_MECHANICAL_CHANGE 100.0 /* the same for a model with a residual (move_kink) */

/* Whether the inputs a and b differ in an input that x' depends on: the others (a valve's port
 * pressures, which reach only its flows) do not change the integration. */
static int driving_inputs_differ(const SolverModel *model, const double *a, const double *b)
{
    for (int i = 0; i < model->nu; i++)
        if (model->u_drives_x[i] && a[i] != b[i]) return 1;
    return 0;
}

/* Whether this step's inputs or their derivatives differ from those the last step ended with. */
int inputs_changed(const Solver *s)
{
    return s->stepped != 0.0 && (driving_inputs_differ(&s->model, s->last_u, s->u)
                                 || driving_inputs_differ(&s->model, s->last_du, s->du));
}

/* x' (or, with a residual, r at the accelerations s->a) at s->x for the inputs w + dw h / 2,
 * their mean over a step h, into result. */
static void evaluate_inputs(Solver *s, const double *w, const double *dw, double h,
                            double *result)
{
    for (int i = 0; i < s->model.nu; i++) s->u_ramp[i] = w[i] + 0.5 * h * dw[i];
    s->u_eval = s->u_ramp;
    if (s->model.residual) evaluate_residual(s, s->x, s->a, result);
    else evaluate_derivatives(s, s->x, result);
    s->u_eval = s->u;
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
int small_change(Solver *s, double h, int order)
{
    const int n = s->model.nx, m = n / 2;
    const double c = h / s->alpha[order];
    renew_ndf_jacobian(s);
    if (s->lu_c != c) {
        s->lu_c = 0.0;
        if (factor_ndf(s, c)) return 0;
        s->lu_c = c;
    }
    evaluate_inputs(s, s->u, s->du, h, s->dy);
    evaluate_inputs(s, s->last_u, s->last_du, h, s->f);
    if (s->model.residual) {
        double *restrict dq = s->dy, *restrict dv = s->dy + m;
        for (int i = 0; i < m; i++) dv[i] = c * (s->dy[i] - s->f[i]);
        lu_solve(s->W + (size_t)ROWS * n * n, s->pivots + ROWS * n, m, dv);
        for (int i = 0; i < m; i++) dq[i] = c * dv[i];
    } else {
        for (int i = 0; i < n; i++) s->dy[i] = c * (s->dy[i] - s->f[i]);
        w_solve(s, ROWS, c, s->dy);
    }
    for (int i = 0; i < n; i++)
        if (!isfinite(s->dy[i])) return 0;
    set_scale(s, s->x);
    return rms_norm(n, s->dy, s->scale) <= (s->model.residual ? SMALL_MECHANICAL_CHANGE : SMALL_CHANGE);
}

/* Move the kink of a small input change into the history: x' changes at the communication
 * point by dx' = (the change small_change left in s->dy) / c, so the history's interpolant
 * continues as p(t) + (t - t_comm) dx', whose differences change in D[1] only: D[1] += h dx' =
 * alpha_k s->dy. In a mechanical model (x = [q; v], x' = [v; a]) only a changes, by da = -dv / c
 * (dv: the velocity rows of s->dy, from dr = -M da): v's interpolant gains (t - t_comm) da and
 * q's (t - t_comm)^2 da / 2, whose backward differences are -h^2 da / 2 (D[1]) and h^2 da (D[2],
 * where the order holds one). (Without the kink the chamber's and supply's errors at 1e-6 were
 * 3-4x larger; without the q terms the arm's, at SMALL_MECHANICAL_CHANGE, 2x.) */
void move_kink(Solver *s)
{
    const int n = s->model.nx, m = implicit_half(s);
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
