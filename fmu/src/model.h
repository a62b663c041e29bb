/* The small model interface between the FMI adapters (fmi2.c, fmi3.c) and the model.
 *
 * Every pamarm FMU is x' = f(x, u, p), y = g(x, u, p) with checks c(x, u, p) >= 0. The
 * generated file model_data.c (CasADi C code of f, g, their Jacobians and c, plus the
 * ModelInfo below) is the only model-specific source; everything here is shared.
 *
 * Value references: 0 time, then states x, derivatives x', inputs u, outputs y,
 * parameters p and last the co-simulation tolerance, each block contiguous.
 *
 * doStep integrates with the embedded solver of solver.h, which sees the model only through
 * the functions model.c hands it: the dependency goes from the model to the solver.
 */
#ifndef PAMARM_MODEL_H
#define PAMARM_MODEL_H

#include <stddef.h>

#include "solver.h"

typedef enum { STATUS_OK = 0, STATUS_WARNING = 1, STATUS_DISCARD = 2, STATUS_ERROR = 3,
               STATUS_FATAL = 4 } Status;

/* A generated CasADi function: int f(const double **arg, double **res, int *iw, double *w, int mem). */
typedef int (*ModelFunction)(const double **arg, double **res, int *iw, double *w, int mem);

typedef struct {
    const char *name;
    const char *token;            /* GUID (FMI 2) / instantiationToken (FMI 3) */
    int nx, nu, ny, np, nc;
    const double *x_start, *u_start, *p_start;
    const double *x_nominal;
    const int *u_drives_x;        /* per input: 1 when x' depends on it (structurally) */
    int affine;                   /* 1 when x' = A(u, p) x + b(u, p) (dx'/dx free of x) */
    const double *u_min, *u_max, *p_min, *p_max;   /* -HUGE_VAL/HUGE_VAL where unbounded */
    const char *const *x_names, *const *u_names, *const *y_names, *const *p_names;
    const char *const *u_units, *const *p_units;   /* SI units of inputs and parameters */
    const char *const *check_messages;
    double default_tolerance;
    ModelFunction ode;            /* (x, u, p) -> x'                                  */
    ModelFunction out;            /* (x, u, p) -> y                                   */
    ModelFunction fwd;            /* (x, u, p, dx, du) -> (dx', dy): forward derivative */
    ModelFunction chk;            /* (x, u, p) -> c (nc)                              */
    ModelFunction jac;            /* (x, u, p) -> dx'/dx (nx x nx, column-major)      */
    /* mechanical models x = [q; v], x' = [v; a] (m = nx / 2), else NULL: */
    ModelFunction res;            /* (x, u, p, a) -> r (m), r = 0 at the a of ode     */
    ModelFunction rjac;           /* (x, u, p, a) -> [dr/dx dr/da] (m x (nx + m))     */
    int sz_arg, sz_res, sz_iw, sz_w;  /* work sizes covering every function above */
    /* > 0: a discrete-time model sampled every `sample` seconds (a controller updated once
     * per communication step): ode is then the update x_next = f(x, u, p), which doStep
     * applies once to a step of exactly that length; Co-Simulation only. 0: continuous. */
    double sample;
} ModelInfo;

extern const ModelInfo pamarm_model_info;

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_EVENT = 1 << 2,
    MODE_CONTINUOUS = 1 << 3,
    MODE_STEP = 1 << 4,
    MODE_TERMINATED = 1 << 5,
    MODE_ERROR = 1 << 6,
    MODE_CONFIGURATION = 1 << 7
} Mode;

typedef enum { INTERFACE_ME, INTERFACE_CS } Interface;

typedef struct Instance Instance;

/* What model_update recomputes: checks c, outputs y, derivatives x' (Instance.dirty). */
enum { STALE_CHECKS = 1, STALE_OUTPUTS = 2, STALE_DERIVATIVES = 4, STALE_ALL = 7 };

typedef void (*LogFunction)(Instance *inst, Status status, const char *category, const char *message);

/* Instance.magic of a live instance; model_free clears it, so that a second free of the same
 * instance (undefined behaviour by FMI 2 and FMI 3) is detected and ignored instead of freeing
 * the memory twice, as long as the importer's allocator has not handed that memory out again. */
#define INSTANCE_MAGIC 0x50414d49u /* "PAMI" */

/* The smallest communication step size doStep takes (s): a step of h <= 0 or h below it is an
 * Error (the solver's internal steps could not resolve it against the time's rounding). */
#define MIN_COMMUNICATION_STEP 1e-14

/* Relative deviation of a communication step from a discrete-time model's sample time that
 * doStep accepts (the importers' steps are the master step, rounded). */
#define SAMPLE_TOLERANCE 1e-9

/* The state that getFMUState/setFMUState save and restore (also the serialized form). */
typedef struct {
    double time, stop_time, tolerance;
    int stop_time_defined, mode;
    double *values;               /* x, u, du, p (nx + 2 nu + np) */
    double *solver;               /* solver_state_size() doubles */
} Snapshot;

struct Instance {
    unsigned magic;               /* INSTANCE_MAGIC while the instance lives */
    const ModelInfo *info;
    const char *real_type;        /* the FMI name of the model's variable type in messages:
                                     "Real" (FMI 2) or "Float64" (FMI 3) */
    Interface interface;
    Mode mode;
    const char *instance_name;
    char *name_copy;
    LogFunction log;
    void *environment;            /* the importer's environment pointer */
    void *logger;                 /* the importer's logger function */
    int logging_on;
    double time, stop_time, tolerance;
    int stop_time_defined;
    double *x, *u, *p, *xdot, *y, *c;
    double *du;                   /* input derivatives du/dt at the communication point (CS) */
    double *seed, *sens;          /* [dx; du] and [dx'; dy] of a forward derivative */
    int dirty;                    /* STALE_* bits: what must be recomputed */
    const double **arg;
    double **res;
    int *iw;
    double *w;
    Solver *solver;               /* the embedded co-simulation solver (solver.h) */
    void *(*alloc)(size_t count, size_t size);
    void (*dealloc)(void *pointer);
};

Instance *model_instantiate(const char *instance_name, Interface interface, const char *real_type,
                            void *(*alloc)(size_t, size_t), void (*dealloc)(void *),
                            LogFunction log, void *environment, void *logger, int logging_on);
/* Whether inst is a live instance of model_instantiate (not NULL, not freed). */
int model_is_instance(const Instance *inst);
/* Free the instance; a NULL or an already freed instance is ignored (INSTANCE_MAGIC). */
void model_free(Instance *inst);
void model_reset(Instance *inst);

/* Log at error level and return STATUS_ERROR; printf-style. */
Status model_error(Instance *inst, const char *format, ...) __attribute__((format(printf, 2, 3)));
void model_log_call(Instance *inst, const char *format, ...) __attribute__((format(printf, 2, 3)));
/* Name of a mode for messages ("Step Mode"), as the FMI standards call it. */
const char *model_mode_name(Mode mode);

/* Set/get by value reference; setting checks the mode, finiteness and min/max, and a refusal
 * names the variable, its FMI type (Instance.real_type) and its valid range. */
Status model_set_float64(Instance *inst, unsigned vr, double value);
Status model_get_float64(Instance *inst, unsigned vr, double *value);
/* Input derivatives (FMI 2 fmi2SetRealInputDerivatives, order 1): u(t) = u + du (t - time)
 * during the next doSteps, until set again. */
Status model_set_input_derivative(Instance *inst, unsigned vr, int order, double value);
/* Recompute x', y and the checks when inputs or states changed; error if a check fails
 * or a value is not finite. */
Status model_update(Instance *inst);
Status model_set_states(Instance *inst, const double *x, size_t n);
Status model_get_states(Instance *inst, double *x, size_t n);
Status model_get_derivatives(Instance *inst, double *dx, size_t n);
Status model_get_nominals(Instance *inst, double *nominals, size_t n);
/* Directional derivative: sensitivity of the unknowns to the knowns (states, inputs). */
Status model_directional_derivative(Instance *inst, const unsigned *unknowns, size_t n_unknown,
                                    const unsigned *knowns, size_t n_known,
                                    const double *seed, double *sensitivity);
Status model_adjoint_derivative(Instance *inst, const unsigned *unknowns, size_t n_unknown,
                                const unsigned *knowns, size_t n_known,
                                const double *seed, double *sensitivity);
/* ME time; integrators may probe past the stop time, so only doStep enforces it. */
Status model_set_time(Instance *inst, double time);

/* Co-simulation: integrate from the current time to t + h with the embedded solver; a
 * discrete-time model (ModelInfo.sample > 0) instead takes its update once, for h equal to
 * its sample time within SAMPLE_TOLERANCE (relative), and refuses other step sizes. */
Status model_do_step(Instance *inst, double t, double h);

/* FMU state: allocate, copy in/out, free, serialize. */
Snapshot *model_snapshot_new(Instance *inst);
void model_snapshot_take(Instance *inst, Snapshot *s);
void model_snapshot_restore(Instance *inst, const Snapshot *s);
void model_snapshot_free(Instance *inst, Snapshot *s);
size_t model_snapshot_size(const Instance *inst);
void model_snapshot_serialize(const Instance *inst, const Snapshot *s, unsigned char *bytes);
Status model_snapshot_deserialize(Instance *inst, const unsigned char *bytes, size_t size, Snapshot *s);

/* Value-reference layout. */
#define VR_TIME 0u
#define VR_X(info) 1u
#define VR_DX(info) (1u + (unsigned)(info)->nx)
#define VR_U(info) (1u + 2u * (unsigned)(info)->nx)
#define VR_Y(info) (VR_U(info) + (unsigned)(info)->nu)
#define VR_P(info) (VR_Y(info) + (unsigned)(info)->ny)
#define VR_TOL(info) (VR_P(info) + (unsigned)(info)->np)
#define VR_END(info) (VR_TOL(info) + 1u)

#endif
