/* Model-independent core: values by value reference, evaluation of the generated
 * functions, checks, directional derivatives, FMU state snapshots and serialization, and
 * the model's side of the seam to the embedded solver (a SolverModel of solver.h, whose
 * functions evaluate the generated code for the solver). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

#define MESSAGE_LENGTH 512

static void log_message(Instance *inst, Status status, const char *category,
                        const char *format, va_list args)
{
    char message[MESSAGE_LENGTH];
    vsnprintf(message, sizeof message, format, args);
    for (char *c = message; *c; c++)   /* FMI 2 loggers treat the message as a format */
        if (*c == '%') *c = '#';
    if (inst->log) inst->log(inst, status, category, message);
}

Status model_error(Instance *inst, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    log_message(inst, STATUS_ERROR, "logStatusError", format, args);
    va_end(args);
    return STATUS_ERROR;
}

void model_log_call(Instance *inst, const char *format, ...)
{
    if (!inst->logging_on) return;
    va_list args;
    va_start(args, format);
    log_message(inst, STATUS_OK, "logAll", format, args);
    va_end(args);
}

/* Evaluate a generated function of (x, u, p) at the states x, the inputs u and the
 * instance's parameters. */
static void evaluate(Instance *inst, ModelFunction function, const double *x, const double *u,
                     double *result)
{
    inst->arg[0] = x;
    inst->arg[1] = u;
    inst->arg[2] = inst->p;
    inst->res[0] = result;
    function(inst->arg, inst->res, inst->iw, inst->w, 0);
}

/* Forward derivative [dx'; dy] = d[x'; y]/d[x; u] [dx; du] at the states x. */
static void forward(Instance *inst, const double *x, const double *seed, double *sensitivity)
{
    const ModelInfo *info = inst->info;
    inst->arg[0] = x;
    inst->arg[1] = inst->u;
    inst->arg[2] = inst->p;
    inst->arg[3] = seed;
    inst->arg[4] = seed + info->nx;
    inst->res[0] = sensitivity;
    inst->res[1] = sensitivity + info->nx;
    info->fwd(inst->arg, inst->res, inst->iw, inst->w, 0);
}

/* model_update for the parts in `parts` (STALE_* bits) only: doStep checks its inputs and
 * leaves x' to the solver, which needs it only when it starts a new history. */
static Status update_parts(Instance *inst, int parts)
{
    const ModelInfo *info = inst->info;
    const int stale = inst->dirty & parts;
    if ((stale & STALE_CHECKS) && info->nc) {
        evaluate(inst, info->chk, inst->x, inst->u, inst->c);
        for (int i = 0; i < info->nc; i++)
            if (!(inst->c[i] >= 0.0))
                return model_error(inst, "%s: %s (check value %g at t=%g)", inst->instance_name,
                                   info->check_messages[i], inst->c[i], inst->time);
    }
    inst->dirty &= ~(stale & STALE_CHECKS);
    if ((stale & STALE_DERIVATIVES) && info->nx) {
        evaluate(inst, info->ode, inst->x, inst->u, inst->xdot);
        for (int i = 0; i < info->nx; i++)
            if (!isfinite(inst->xdot[i]))
                return model_error(inst, "%s: derivative of %s is not finite at t=%g",
                                   inst->instance_name, info->x_names[i], inst->time);
    }
    inst->dirty &= ~(stale & STALE_DERIVATIVES);
    if ((stale & STALE_OUTPUTS) && info->ny) {
        evaluate(inst, info->out, inst->x, inst->u, inst->y);
        for (int i = 0; i < info->ny; i++)
            if (!isfinite(inst->y[i]))
                return model_error(inst, "%s: output %s is not finite at t=%g",
                                   inst->instance_name, info->y_names[i], inst->time);
    }
    inst->dirty &= ~(stale & STALE_OUTPUTS);
    return STATUS_OK;
}

Status model_update(Instance *inst)
{
    return update_parts(inst, STALE_ALL);
}

/* ---- the model as the solver sees it (SolverModel of solver.h; context: the Instance) ---- */

static void callback_derivatives(void *context, const double *x, const double *u, double *dx)
{
    Instance *inst = context;
    evaluate(inst, inst->info->ode, x, u, dx);
}

static void callback_jacobian(void *context, const double *x, const double *u, double *J)
{
    Instance *inst = context;
    evaluate(inst, inst->info->jac, x, u, J);
}

static void callback_residual(void *context, const double *x, const double *u, const double *a,
                              double *r)
{
    Instance *inst = context;
    inst->arg[3] = a;
    evaluate(inst, inst->info->res, x, u, r);
}

static void callback_residual_jacobian(void *context, const double *x, const double *u,
                                       const double *a, double *R)
{
    Instance *inst = context;
    inst->arg[3] = a;
    evaluate(inst, inst->info->rjac, x, u, R);
}

/* x' at the states and the held inputs, from the instance's cache when it is current. */
static int callback_derivatives_at_start(void *context, double *dx)
{
    Instance *inst = context;
    if (update_parts(inst, STALE_DERIVATIVES)) return -1;
    memcpy(dx, inst->xdot, sizeof(double) * (size_t)inst->info->nx);
    return 0;
}

static void callback_error(void *context, const char *message)
{
    Instance *inst = context;
    model_error(inst, "%s: %s", inst->instance_name, message);
}

static Solver *new_solver(Instance *inst)
{
    const ModelInfo *info = inst->info;
    const SolverModel model = {
        .nx = info->nx, .nu = info->nu, .x_nominal = info->x_nominal,
        .u_drives_x = info->u_drives_x, .affine = info->affine, .context = inst,
        .derivatives = callback_derivatives, .jacobian = callback_jacobian,
        .residual = info->res ? callback_residual : NULL,
        .residual_jacobian = info->rjac ? callback_residual_jacobian : NULL,
        .derivatives_at_start = callback_derivatives_at_start, .error = callback_error,
        .alloc = inst->alloc, .dealloc = inst->dealloc};
    return solver_new(&model);
}

Instance *model_instantiate(const char *instance_name, Interface interface, const char *real_type,
                            void *(*alloc)(size_t, size_t), void (*dealloc)(void *),
                            LogFunction log, void *environment, void *logger, int logging_on)
{
    const ModelInfo *info = &pamarm_model_info;
    Instance *inst = alloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->magic = INSTANCE_MAGIC;
    inst->info = info;
    inst->real_type = real_type;
    inst->interface = interface;
    inst->alloc = alloc;
    inst->dealloc = dealloc;
    inst->log = log;
    inst->environment = environment;
    inst->logger = logger;
    inst->logging_on = logging_on;
    size_t name_length = strlen(instance_name ? instance_name : "") + 1;
    size_t n_values = (size_t)(2 * info->nx + info->nu + info->ny + info->np + info->nc);
    size_t n_jac = (size_t)(2 * info->nx + info->nu + info->ny);
    inst->name_copy = alloc(name_length, 1);
    inst->x = alloc(n_values + n_jac + (size_t)info->nu + 1, sizeof(double));
    inst->arg = alloc((size_t)info->sz_arg + 1, sizeof(double *));
    inst->res = alloc((size_t)info->sz_res + 1, sizeof(double *));
    inst->iw = alloc((size_t)info->sz_iw + 1, sizeof(int));
    inst->w = alloc((size_t)info->sz_w + 1, sizeof(double));
    if (!inst->name_copy || !inst->x || !inst->arg || !inst->res || !inst->iw || !inst->w) {
        model_free(inst);
        return NULL;
    }
    memcpy(inst->name_copy, instance_name ? instance_name : "", name_length);
    inst->instance_name = inst->name_copy;
    if (info->sample > 0.0 && interface == INTERFACE_ME) {
        model_error(inst, "%s: a discrete-time model (sample time %g s) has no Model Exchange "
                    "interface: instantiate it for Co-Simulation", inst->instance_name, info->sample);
        model_free(inst);
        return NULL;
    }
    inst->xdot = inst->x + info->nx;
    inst->u = inst->xdot + info->nx;
    inst->y = inst->u + info->nu;
    inst->p = inst->y + info->ny;
    inst->c = inst->p + info->np;
    inst->seed = inst->c + info->nc;
    inst->sens = inst->seed + info->nx + info->nu;
    inst->du = inst->sens + info->nx + info->ny;
    inst->solver = new_solver(inst);
    if (!inst->solver) {
        model_free(inst);
        return NULL;
    }
    model_reset(inst);
    return inst;
}

int model_is_instance(const Instance *inst)
{
    return inst && inst->magic == INSTANCE_MAGIC;
}

void model_free(Instance *inst)
{
    if (!model_is_instance(inst)) return;
    inst->magic = 0;
    void (*dealloc)(void *) = inst->dealloc;
    if (inst->solver) solver_free(inst->solver);
    dealloc(inst->w);
    dealloc(inst->iw);
    dealloc(inst->res);
    dealloc(inst->arg);
    dealloc(inst->x);
    dealloc(inst->name_copy);
    dealloc(inst);
}

void model_reset(Instance *inst)
{
    const ModelInfo *info = inst->info;
    memcpy(inst->x, info->x_start, sizeof(double) * (size_t)info->nx);
    memcpy(inst->u, info->u_start, sizeof(double) * (size_t)info->nu);
    memset(inst->du, 0, sizeof(double) * (size_t)info->nu);
    memcpy(inst->p, info->p_start, sizeof(double) * (size_t)info->np);
    inst->time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->tolerance = info->default_tolerance;
    inst->mode = MODE_INSTANTIATED;
    inst->dirty = STALE_ALL;
    solver_restart(inst->solver);
}

/* Refuse a value that is not finite or outside [min, max] (-HUGE_VAL/HUGE_VAL: unbounded),
 * naming the variable, its unit ("" when dimensionless), its FMI type, its kind ("input") and
 * the valid range: "arm: p[1]=1e+12 Pa is above its maximum 722325 Pa (Real input, valid
 * range [0, 722325] Pa)". */
static Status check_range(Instance *inst, const char *kind, const char *name, const char *unit,
                          double value, double min, double max)
{
    const char *space = *unit ? " " : "";
    if (!isfinite(value))
        return model_error(inst, "%s: %s=%g is not a finite number (%s %s)", inst->instance_name,
                           name, value, inst->real_type, kind);
    if (value < min || value > max)
        return model_error(inst, "%s: %s=%g%s%s is %s its %s %g%s%s (%s %s, valid range [%g, %g]%s%s)",
                           inst->instance_name, name, value, space, unit,
                           value < min ? "below" : "above", value < min ? "minimum" : "maximum",
                           value < min ? min : max, space, unit, inst->real_type, kind, min, max,
                           space, unit);
    return STATUS_OK;
}

Status model_set_float64(Instance *inst, unsigned vr, double value)
{
    const ModelInfo *info = inst->info;
    const int before_init = (inst->mode & (MODE_INSTANTIATED | MODE_INITIALIZATION)) != 0;
    Status status;
    if (vr >= VR_X(info) && vr < VR_DX(info)) {
        unsigned i = vr - VR_X(info);
        if (!before_init)
            return model_error(inst, "%s: %s state %s can only be set before initialization ends",
                               inst->instance_name, inst->real_type, info->x_names[i]);
        if ((status = check_range(inst, "state", info->x_names[i], "", value, -HUGE_VAL, HUGE_VAL)))
            return status;
        inst->x[i] = value;
    } else if (vr >= VR_U(info) && vr < VR_Y(info)) {
        unsigned i = vr - VR_U(info);
        if ((status = check_range(inst, "input", info->u_names[i], info->u_units[i], value,
                                  info->u_min[i], info->u_max[i])))
            return status;
        inst->u[i] = value;
    } else if (vr >= VR_P(info) && vr < VR_TOL(info)) {
        unsigned i = vr - VR_P(info);
        if (!before_init)
            return model_error(inst, "%s: %s parameter %s is fixed after initialization",
                               inst->instance_name, inst->real_type, info->p_names[i]);
        if ((status = check_range(inst, "parameter", info->p_names[i], info->p_units[i], value,
                                  info->p_min[i], info->p_max[i])))
            return status;
        inst->p[i] = value;
    } else if (vr == VR_TOL(info)) {
        if (!before_init)
            return model_error(inst, "%s: %s parameter solver_tolerance is fixed after initialization",
                               inst->instance_name, inst->real_type);
        if ((status = check_range(inst, "parameter", "solver_tolerance", "", value, 1e-15, 1.0)))
            return status;
        inst->tolerance = value;
    } else {
        return model_error(inst, "%s: value reference %u is not a settable %s variable",
                           inst->instance_name, vr, inst->real_type);
    }
    inst->dirty = STALE_ALL;
    return STATUS_OK;
}

Status model_set_input_derivative(Instance *inst, unsigned vr, int order, double value)
{
    const ModelInfo *info = inst->info;
    if (vr < VR_U(info) || vr >= VR_Y(info))
        return model_error(inst, "%s: value reference %u is not an input: no input derivative",
                           inst->instance_name, vr);
    const char *name = info->u_names[vr - VR_U(info)];
    if (order != 1)
        return model_error(inst, "%s: derivative order %d of %s: only order 1 is supported",
                           inst->instance_name, order, name);
    if (!isfinite(value))
        return model_error(inst, "%s: derivative of %s is %g, not finite", inst->instance_name,
                           name, value);
    inst->du[vr - VR_U(info)] = value;
    return STATUS_OK;
}

Status model_get_float64(Instance *inst, unsigned vr, double *value)
{
    const ModelInfo *info = inst->info;
    if (vr >= VR_END(info))
        return model_error(inst, "%s: value reference %u is not a %s variable of this FMU",
                           inst->instance_name, vr, inst->real_type);
    if (vr >= VR_DX(info) && vr < VR_U(info)) {
        Status status = model_update(inst);
        if (status) return status;
    }
    if (vr >= VR_Y(info) && vr < VR_P(info)) {   /* outputs need no x' (the arm's costs 2 us) */
        Status status = update_parts(inst, STALE_CHECKS | STALE_OUTPUTS);
        if (status) return status;
    }
    if (vr == VR_TIME) *value = inst->time;
    else if (vr < VR_DX(info)) *value = inst->x[vr - VR_X(info)];
    else if (vr < VR_U(info)) *value = inst->xdot[vr - VR_DX(info)];
    else if (vr < VR_Y(info)) *value = inst->u[vr - VR_U(info)];
    else if (vr < VR_P(info)) *value = inst->y[vr - VR_Y(info)];
    else if (vr < VR_TOL(info)) *value = inst->p[vr - VR_P(info)];
    else *value = inst->tolerance;
    return STATUS_OK;
}

Status model_set_states(Instance *inst, const double *x, size_t n)
{
    if (n != (size_t)inst->info->nx)
        return model_error(inst, "%s: %zu continuous states given, the model has %d",
                           inst->instance_name, n, inst->info->nx);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return model_error(inst, "%s: state %s=%g is not finite", inst->instance_name,
                               inst->info->x_names[i], x[i]);
    memcpy(inst->x, x, sizeof(double) * n);
    inst->dirty = STALE_ALL;
    return STATUS_OK;
}

Status model_get_states(Instance *inst, double *x, size_t n)
{
    if (n != (size_t)inst->info->nx)
        return model_error(inst, "%s: %zu continuous states asked, the model has %d",
                           inst->instance_name, n, inst->info->nx);
    memcpy(x, inst->x, sizeof(double) * n);
    return STATUS_OK;
}

Status model_get_derivatives(Instance *inst, double *dx, size_t n)
{
    if (n != (size_t)inst->info->nx)
        return model_error(inst, "%s: %zu derivatives asked, the model has %d",
                           inst->instance_name, n, inst->info->nx);
    Status status = model_update(inst);
    if (status) return status;
    memcpy(dx, inst->xdot, sizeof(double) * n);
    return STATUS_OK;
}

Status model_get_nominals(Instance *inst, double *nominals, size_t n)
{
    if (n != (size_t)inst->info->nx)
        return model_error(inst, "%s: %zu nominals asked, the model has %d",
                           inst->instance_name, n, inst->info->nx);
    memcpy(nominals, inst->info->x_nominal, sizeof(double) * n);
    return STATUS_OK;
}

Status model_set_time(Instance *inst, double time)
{
    if (!isfinite(time))
        return model_error(inst, "%s: time %g is not finite", inst->instance_name, time);
    inst->time = time;
    return STATUS_OK;
}

/* Row of an unknown (derivative or output) and column of a known (state or input). */
static int unknown_row(const ModelInfo *info, unsigned vr)
{
    if (vr >= VR_DX(info) && vr < VR_U(info)) return (int)(vr - VR_DX(info));
    if (vr >= VR_Y(info) && vr < VR_P(info)) return info->nx + (int)(vr - VR_Y(info));
    return -1;
}

static int known_column(const ModelInfo *info, unsigned vr)
{
    if (vr >= VR_X(info) && vr < VR_DX(info)) return (int)(vr - VR_X(info));
    if (vr >= VR_U(info) && vr < VR_Y(info)) return info->nx + (int)(vr - VR_U(info));
    return -1;
}

static Status check_references(Instance *inst, const unsigned *unknowns, size_t n_unknown,
                               const unsigned *knowns, size_t n_known)
{
    const ModelInfo *info = inst->info;
    if ((n_unknown && !unknowns) || (n_known && !knowns))
        return model_error(inst, "%s: value reference array is NULL", inst->instance_name);
    for (size_t i = 0; i < n_unknown; i++)
        if (unknown_row(info, unknowns[i]) < 0)
            return model_error(inst, "%s: value reference %u is not a derivative or an output",
                               inst->instance_name, unknowns[i]);
    for (size_t j = 0; j < n_known; j++)
        if (known_column(info, knowns[j]) < 0)
            return model_error(inst, "%s: value reference %u is not a state or an input",
                               inst->instance_name, knowns[j]);
    return model_update(inst);
}

Status model_directional_derivative(Instance *inst, const unsigned *unknowns, size_t n_unknown,
                                    const unsigned *knowns, size_t n_known,
                                    const double *seed, double *sensitivity)
{
    Status status = check_references(inst, unknowns, n_unknown, knowns, n_known);
    if (status) return status;
    const ModelInfo *info = inst->info;
    memset(inst->seed, 0, sizeof(double) * (size_t)(info->nx + info->nu));
    for (size_t j = 0; j < n_known; j++) inst->seed[known_column(info, knowns[j])] += seed[j];
    forward(inst, inst->x, inst->seed, inst->sens);
    for (size_t i = 0; i < n_unknown; i++) sensitivity[i] = inst->sens[unknown_row(info, unknowns[i])];
    return STATUS_OK;
}

Status model_adjoint_derivative(Instance *inst, const unsigned *unknowns, size_t n_unknown,
                                const unsigned *knowns, size_t n_known,
                                const double *seed, double *sensitivity)
{
    Status status = check_references(inst, unknowns, n_unknown, knowns, n_known);
    if (status) return status;
    const ModelInfo *info = inst->info;
    for (size_t j = 0; j < n_known; j++) {
        memset(inst->seed, 0, sizeof(double) * (size_t)(info->nx + info->nu));
        inst->seed[known_column(info, knowns[j])] = 1.0;
        forward(inst, inst->x, inst->seed, inst->sens);
        double sum = 0.0;
        for (size_t i = 0; i < n_unknown; i++) sum += inst->sens[unknown_row(info, unknowns[i])] * seed[i];
        sensitivity[j] = sum;
    }
    return STATUS_OK;
}

Status model_do_step(Instance *inst, double t, double h)
{
    const double eps = 1e-12 * fmax(1.0, fabs(t));
    if (!isfinite(t) || !isfinite(h))
        return model_error(inst, "%s: communication point %g and step size %g must be finite",
                           inst->instance_name, t, h);
    if (!(h >= MIN_COMMUNICATION_STEP))
        return model_error(inst, "%s: communication step size %g s is below the minimum %g s "
                           "(it must be > 0)", inst->instance_name, h, MIN_COMMUNICATION_STEP);
    if (fabs(t - inst->time) > 1e3 * eps)
        return model_error(inst, "%s: communication point %g differs from the FMU time %g",
                           inst->instance_name, t, inst->time);
    if (inst->stop_time_defined && t + h > inst->stop_time + 1e3 * eps)
        return model_error(inst, "%s: step to %g goes past the stop time %g",
                           inst->instance_name, t + h, inst->stop_time);
    Status status = update_parts(inst, STALE_CHECKS);
    if (status) return status;
    const double sample = inst->info->sample;
    if (sample > 0.0) {
        if (fabs(h - sample) > SAMPLE_TOLERANCE * sample)
            return model_error(inst, "%s: communication step size %g s differs from the sample "
                               "time %g s of this discrete-time model (one update per step)",
                               inst->instance_name, h, sample);
        status = update_parts(inst, STALE_DERIVATIVES);   /* x' holds the update x_next */
        if (status) return status;
        memcpy(inst->x, inst->xdot, sizeof(double) * (size_t)inst->info->nx);
        inst->time = t + h;
        inst->dirty = STALE_ALL;
        return update_parts(inst, STALE_CHECKS | STALE_OUTPUTS);
    }
    if (solver_integrate(inst->solver, inst->time, t + h, inst->tolerance, inst->x, inst->u,
                         inst->du))
        return STATUS_ERROR;
    const double elapsed = t + h - inst->time;   /* the inputs continue their ramps */
    for (int i = 0; i < inst->info->nu; i++) inst->u[i] += inst->du[i] * elapsed;
    inst->time = t + h;
    inst->dirty = STALE_ALL;
    return update_parts(inst, STALE_CHECKS | STALE_OUTPUTS);
}

Snapshot *model_snapshot_new(Instance *inst)
{
    Snapshot *s = inst->alloc(1, sizeof(Snapshot));
    if (!s) return NULL;
    s->values = inst->alloc((size_t)(inst->info->nx + 2 * inst->info->nu + inst->info->np) +
                            solver_state_size(inst->solver) + 1, sizeof(double));
    if (!s->values) {
        inst->dealloc(s);
        return NULL;
    }
    s->solver = s->values + inst->info->nx + 2 * inst->info->nu + inst->info->np;
    return s;
}

void model_snapshot_free(Instance *inst, Snapshot *s)
{
    if (!s) return;
    inst->dealloc(s->values);
    inst->dealloc(s);
}

void model_snapshot_take(Instance *inst, Snapshot *s)
{
    const ModelInfo *info = inst->info;
    s->time = inst->time;
    s->stop_time = inst->stop_time;
    s->stop_time_defined = inst->stop_time_defined;
    s->tolerance = inst->tolerance;
    solver_save(inst->solver, s->solver);
    s->mode = (int)inst->mode;
    memcpy(s->values, inst->x, sizeof(double) * (size_t)info->nx);
    memcpy(s->values + info->nx, inst->u, sizeof(double) * (size_t)info->nu);
    memcpy(s->values + info->nx + info->nu, inst->du, sizeof(double) * (size_t)info->nu);
    memcpy(s->values + info->nx + 2 * info->nu, inst->p, sizeof(double) * (size_t)info->np);
}

void model_snapshot_restore(Instance *inst, const Snapshot *s)
{
    const ModelInfo *info = inst->info;
    inst->time = s->time;
    inst->stop_time = s->stop_time;
    inst->stop_time_defined = s->stop_time_defined;
    inst->tolerance = s->tolerance;
    solver_load(inst->solver, s->solver);
    inst->mode = (Mode)s->mode;
    memcpy(inst->x, s->values, sizeof(double) * (size_t)info->nx);
    memcpy(inst->u, s->values + info->nx, sizeof(double) * (size_t)info->nu);
    memcpy(inst->du, s->values + info->nx + info->nu, sizeof(double) * (size_t)info->nu);
    memcpy(inst->p, s->values + info->nx + 2 * info->nu, sizeof(double) * (size_t)info->np);
    inst->dirty = STALE_ALL;
}

/* Serialized form: magic, the counts and the mode, then the scalars, the values and the
 * solver state as doubles. */
#define SNAPSHOT_MAGIC 0x50414d41u /* "PAMA" */
#define SNAPSHOT_HEADER 5
#define SNAPSHOT_SCALARS 4

static size_t snapshot_doubles(const Instance *inst)
{
    const ModelInfo *info = inst->info;
    return (size_t)(info->nx + 2 * info->nu + info->np) + solver_state_size(inst->solver);
}

size_t model_snapshot_size(const Instance *inst)
{
    return SNAPSHOT_HEADER * sizeof(unsigned) + (SNAPSHOT_SCALARS + snapshot_doubles(inst)) * sizeof(double);
}

void model_snapshot_serialize(const Instance *inst, const Snapshot *s, unsigned char *bytes)
{
    const ModelInfo *info = inst->info;
    unsigned header[SNAPSHOT_HEADER] = {SNAPSHOT_MAGIC, (unsigned)info->nx, (unsigned)info->nu,
                                        (unsigned)info->np, (unsigned)s->mode};
    double scalars[SNAPSHOT_SCALARS] = {s->time, s->stop_time, (double)s->stop_time_defined,
                                        s->tolerance};
    memcpy(bytes, header, sizeof header);
    memcpy(bytes + sizeof header, scalars, sizeof scalars);
    memcpy(bytes + sizeof header + sizeof scalars, s->values, sizeof(double) * snapshot_doubles(inst));
}

Status model_snapshot_deserialize(Instance *inst, const unsigned char *bytes, size_t size, Snapshot *s)
{
    const ModelInfo *info = inst->info;
    unsigned header[SNAPSHOT_HEADER];
    double scalars[SNAPSHOT_SCALARS];
    if (!bytes || size != model_snapshot_size(inst))
        return model_error(inst, "%s: serialized FMU state has %zu bytes, expected %zu",
                           inst->instance_name, size, model_snapshot_size(inst));
    memcpy(header, bytes, sizeof header);
    if (header[0] != SNAPSHOT_MAGIC || header[1] != (unsigned)info->nx ||
        header[2] != (unsigned)info->nu || header[3] != (unsigned)info->np)
        return model_error(inst, "%s: serialized FMU state belongs to another model", inst->instance_name);
    memcpy(scalars, bytes + sizeof header, sizeof scalars);
    s->mode = (int)header[4];
    s->time = scalars[0];
    s->stop_time = scalars[1];
    s->stop_time_defined = scalars[2] != 0.0;
    s->tolerance = scalars[3];
    memcpy(s->values, bytes + sizeof header + sizeof scalars, sizeof(double) * snapshot_doubles(inst));
    return STATUS_OK;
}

const char *model_mode_name(Mode mode)
{
    switch (mode) {
    case MODE_INSTANTIATED: return "Instantiated";
    case MODE_INITIALIZATION: return "Initialization Mode";
    case MODE_EVENT: return "Event Mode";
    case MODE_CONTINUOUS: return "Continuous-Time Mode";
    case MODE_STEP: return "Step Mode";
    case MODE_TERMINATED: return "Terminated";
    case MODE_ERROR: return "Error";
    default: return "Configuration Mode";
    }
}
