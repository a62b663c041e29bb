/* Private to the solver files (solver.c, solver_*.c): the Solver's data and the functions
 * one method file calls in another. Nothing outside the solver includes it; model.c and
 * the FMI adapters see solver.h only.
 */
#ifndef PAMARM_SOLVER_INTERNAL_H
#define PAMARM_SOLVER_INTERNAL_H

#include "solver.h"

#define MAX_STEPS 1000000             /* internal steps per communication step */
#define ROWS 9                        /* extrapolation: rows of the tableau, orders 1..9 */
#define MAX_ORDER 5                   /* NDF */
#define HISTORY (MAX_ORDER + 3)       /* NDF: rows of the history D */

/* max and min of two numbers (fmax and fmin without their NaN rules, which make them
 * library calls at -O2; the solver compares finite values only). */
static inline double larger(double a, double b) { return a > b ? a : b; }
static inline double smaller(double a, double b) { return a < b ? a : b; }

struct Solver {
    SolverModel model;
    /* this step (solver_integrate): */
    double time;         /* the communication point it starts from */
    double tolerance;    /* relative tolerance rtol */
    double *x;           /* the model's states, advanced in place */
    const double *u, *du; /* the inputs at `time` and their derivatives */
    const double *u_eval; /* the inputs the model's functions see: u, or u_ramp */
    int ramp;            /* the inputs have derivatives: u(t) = u + du (t - time) */
    /* saved in FMU state snapshots (solver_save): */
    double h;            /* extrapolation: proposed next step size; 0 = choose one */
    double age;          /* accepted steps since J was evaluated; < 0 = J not valid */
    double order;        /* extrapolation: target row (lowest_target .. ROWS - 2); 0 = choose */
    double ndf_h;        /* NDF step size of the history D; 0 = no history */
    double ndf_order;    /* NDF order 1..MAX_ORDER */
    double equal_steps;  /* NDF steps since h or the order changed */
    double rate;         /* NDF Newton convergence rate estimate */
    double stepped;      /* 1 when last_u, last_du hold the inputs of the last step at its end */
    double r_age;        /* NDF steps since R was evaluated; < 0 = R not valid */
    double *J, *D;       /* contiguous: J (n x n), D (HISTORY x n), then last_u, last_du, R, a: */
    double *last_u;      /* the inputs at the end of the last step (nu) */
    double *last_du;     /* the input derivatives of the last step (nu) */
    double *R;           /* [dr/dx dr/da] (m x (n + m)) of a model with a residual r */
    double *a;           /* the accelerations R was (is to be) evaluated at (m) */
    /* work: */
    double *xdot;        /* x' at the step's start (SolverModel.derivatives_at_start) */
    double *u_ramp;      /* the inputs at a time inside the step (inputs_at) */
    double *f, *W, *y, *dy, *table, *d, *psi, *scale;
    double lu_h[ROWS];   /* extrapolation: substep of the factors in W + j n n; 0 = not valid */
    double lu_c;         /* NDF: c of the factors in W + ROWS n n; 0 = not valid */
    double gamma[MAX_ORDER + 2], alpha[MAX_ORDER + 2], error_const[MAX_ORDER + 2];
    int *pivots;
    int half;            /* m when J = [0 I; A B] (x = [q; q'], m = nx / 2), else 0 */
};

/* The model's functions at the inputs of this moment of the step (u_eval). */
static inline void evaluate_derivatives(const Solver *s, const double *x, double *dx)
{
    s->model.derivatives(s->model.context, x, s->u_eval, dx);
}

static inline void evaluate_jacobian(const Solver *s, const double *x, double *J)
{
    s->model.jacobian(s->model.context, x, s->u_eval, J);
}

static inline void evaluate_residual(const Solver *s, const double *x, const double *a, double *r)
{
    s->model.residual(s->model.context, x, s->u_eval, a, r);
}

static inline void evaluate_residual_jacobian(const Solver *s, const double *x, const double *a,
                                              double *R)
{
    s->model.residual_jacobian(s->model.context, x, s->u_eval, a, R);
}

/* m = nx / 2 when the model has a residual r(x, u, a) (x = [q; v], x' = [v; a]), else 0. */
static inline int implicit_half(const Solver *s)
{
    return s->model.residual ? s->model.nx / 2 : 0;
}

/* solver.c: report a failure (printf-style) through SolverModel.error; returns -1. */
int solver_fail(const Solver *s, const char *format, ...) __attribute__((format(printf, 2, 3)));
/* solver.c: let the model's functions see the inputs at time t of the step (the explicit
 * time dependence of x' = f(x, u(t)); the Jacobians stay those with respect to x). */
void inputs_at(Solver *s, double t);

/* solver_linear.c: dense LU, and W = I - c J in block `slot` of s->W (slots 0..ROWS - 1:
 * the extrapolation's rows, ROWS: the NDF) with its Schur complement when J = [0 I; A B]. */
int lu_factor(double *A, int *pivots, int n);
void lu_solve(const double *A, const int *pivots, int n, double *restrict b);
int w_factor(Solver *s, int slot, double c);
void w_solve(const Solver *s, int slot, double c, double *b);
void find_structure(Solver *s);
void renew_jacobian(Solver *s);
void forget_factors(Solver *s);

/* solver_affine.c: the exact step of a model affine in its states. */
int affine_step(Solver *s, double h);

/* solver_extrapolation.c: the one-step method after an input jump. */
int extrapolation_integrate(Solver *s, double t, double t_end);

/* solver_ndf.c: the multistep method and its history. */
void ndf_constants(Solver *s);
double rms_norm(int n, const double *v, const double *scale);
void set_scale(Solver *s, const double *y);
int factor_ndf(Solver *s, double c);
void renew_ndf_jacobian(Solver *s);
void start_history(Solver *s, double t, double span);
int ndf_integrate(Solver *s, double t, double t_end);

/* solver_change.c: whether changed inputs keep the NDF history. */
int inputs_changed(const Solver *s);
int small_change(Solver *s, double h, int order);
void move_kink(Solver *s);

#endif
