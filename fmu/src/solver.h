/* The embedded co-simulation solver's interface: what model.c (doStep, FMU state
 * snapshots) and the FMI adapters (a restart after initialization) call.
 *
 * The solver does not know the model layer of model.h: the model describes itself once, in
 * a SolverModel (its sizes and its functions, called back with the model's own context),
 * and hands its states and inputs to each solver_integrate. So the dependency goes one way,
 * model -> solver, like the Reference FMUs' split between the FMI adapters, the model code
 * and the co-simulation solver. The methods are in solver.c (which chooses one per step)
 * and the solver_*.c files it names.
 */
#ifndef PAMARM_SOLVER_H
#define PAMARM_SOLVER_H

#include <stddef.h>

/* The model as the solver sees it: x' = f(x, u) with its Jacobian dx'/dx (the parameters
 * stay inside the model's functions) and, for a mechanical model (x = [q; v], x' = [v; a],
 * m = nx / 2 positions), a residual r(x, u, a) (m) that is zero at the accelerations a of
 * f: r needs no mass matrix and no factorization of it, so it is cheaper than f. Matrices
 * are dense and column-major. Every function gets `context` back as its first argument. */
typedef struct {
    int nx, nu;                   /* states, inputs */
    const double *x_nominal;      /* per state: its size, atol_i = rtol * x_nominal_i */
    const int *u_drives_x;        /* per input: 1 when x' depends on it (structurally) */
    int affine;                   /* 1 when x' = A(u) x + b(u): dx'/dx free of x */
    void *context;
    /* f(x, u) into dx (nx) */
    void (*derivatives)(void *context, const double *x, const double *u, double *dx);
    /* dx'/dx at (x, u) into J (nx x nx) */
    void (*jacobian)(void *context, const double *x, const double *u, double *J);
    /* mechanical models only, else NULL: r(x, u, a) into r (m), and [dr/dx dr/da] into
     * R (m x (nx + m)) */
    void (*residual)(void *context, const double *x, const double *u, const double *a, double *r);
    void (*residual_jacobian)(void *context, const double *x, const double *u, const double *a,
                              double *R);
    /* f at the states and the inputs solver_integrate was given, into dx (nx), checked by
     * the model; nonzero (and reported by the model) when it is not finite */
    int (*derivatives_at_start)(void *context, double *dx);
    /* report why solver_integrate fails; the message names no instance */
    void (*error)(void *context, const char *message);
    void *(*alloc)(size_t count, size_t size);   /* zeroed memory, NULL when there is none */
    void (*dealloc)(void *pointer);
} SolverModel;

typedef struct Solver Solver;

/* A solver for the model (copied), or NULL when memory is short. */
Solver *solver_new(const SolverModel *model);
void solver_free(Solver *s);
/* Forget the step sizes, orders, history and Jacobians: the next step starts afresh. */
void solver_restart(Solver *s);

/* The solver's state (step sizes, orders, history, Jacobians, the last step's inputs) as
 * doubles, for FMU state snapshots: its size, a copy out and a copy in. */
size_t solver_state_size(const Solver *s);
void solver_save(const Solver *s, double *state);
void solver_load(Solver *s, const double *state);

/* Integrate the states x (nx, in place) from t to t_end at the relative tolerance rtol,
 * the model seeing the inputs u + du (t' - t) at each time t' of the step (du = 0: inputs
 * held). Returns 0, or -1 after reporting the failure through SolverModel.error. */
int solver_integrate(Solver *s, double t, double t_end, double rtol, double *x,
                     const double *u, const double *du);

#endif
