/* The co-simulation master's stepping loop, compiled: one Jacobi or Gauss-Seidel sweep per
 * communication step, the feedthrough re-evaluation after it, and the recording of output
 * points, over units described by pamarm/cosim/loop.py.
 *
 * Co-Simulation FMUs (FMI 2 and 3) are called through the function pointers of the library
 * fmpy loaded; constants, time tables and sums run here; any other unit (a Python block, a
 * Model Exchange FMU integrated in Python) is called back into Python. The semantics are those
 * documented in pamarm/cosim/master.py; a failing call stops the loop and is reported in
 * `Loop.failure` for Python to raise with the unit's own message.
 */

#include <stdbool.h>
#include <stddef.h>

enum UnitKind { UNIT_FMI2 = 0, UNIT_FMI3 = 1, UNIT_CONSTANT = 2, UNIT_TABLE = 3, UNIT_SUM = 4, UNIT_PYTHON = 5 };
enum Call { CALL_PUSH = 0, CALL_STEP = 1, CALL_UPDATE = 2 };

/* status of a failed call when an FMI 3 FMU asks to terminate */
#define STATUS_TERMINATE (-1)
/* status of a failed call when a Python unit raised (the exception waits in Python) */
#define STATUS_PYTHON (-2)

typedef int (*Fmi2SetReal)(void *, const unsigned *, size_t, const double *);
typedef int (*Fmi2GetReal)(void *, const unsigned *, size_t, double *);
typedef int (*Fmi2DoStep)(void *, double, double, int);
typedef int (*Fmi3SetFloat64)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*Fmi3GetFloat64)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*Fmi3DoStep)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*PythonCall)(int unit, int call, double time, double step_size);

typedef struct {
    int kind;
    int step_multiple;
    /* inputs: u[positions[j]] = scale[j] * source[sources[j]] + offset[j] */
    int n_inputs;
    double *u;
    int n_connected;
    const long *positions;
    const long *sources;
    const double *scale;
    const double *offset;
    int converts;
    /* outputs: a slice of the signal vector */
    int n_outputs;
    double *y;
    /* FMUs */
    void *component;
    void *set_real;
    void *get_real;
    void *do_step;
    const unsigned *vr_in;
    const unsigned *vr_out;
    /* constants (values) and tables (times, values row-major n_times x n_outputs) */
    int n_times;
    const double *times;
    const double *values;
    int hold;
    /* sums */
    const double *weights;
} Unit;

typedef struct {
    int unit;
    int call;
    int status;
    double time;
} Failure;

typedef struct {
    int n_units;
    Unit *units;
    int n_order;
    const int *order;
    int n_feedthrough;
    const int *feedthrough_order;
    int jacobi;
    int multirate;
    double start_time;
    double step_size;
    double *signals;
    int *fresh;
    PythonCall python;
    /* recording */
    int n_selected;
    const long *selected;
    double *rows;
    long capacity;
    long count;
    long every;
    long n_steps;
    Failure failure;
} Loop;

static int failed(Loop *loop, int unit, int call, int status, double time) {
    loop->failure.unit = unit;
    loop->failure.call = call;
    loop->failure.status = status;
    loop->failure.time = time;
    return 1;
}

static void gather(const Unit *unit, const double *source) {
    for (int j = 0; j < unit->n_connected; j++) {
        double value = source[unit->sources[j]];
        if (unit->converts) value = unit->scale[j] * value + unit->offset[j];
        unit->u[unit->positions[j]] = value;
    }
}

static void table_outputs(const Unit *unit, double time) {
    const double *times = unit->times;
    int n = unit->n_times, m = unit->n_outputs;
    const double *row = unit->values;
    if (time <= times[0]) {
        row = unit->values;
    } else if (time >= times[n - 1]) {
        row = unit->values + (long)(n - 1) * m;
    } else {
        int lo = 0, hi = n - 1; /* times[lo] <= time < times[hi] */
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (times[mid] <= time) lo = mid; else hi = mid;
        }
        row = unit->values + (long)lo * m;
        if (!unit->hold && times[hi] != times[lo]) {
            double w = (time - times[lo]) / (times[hi] - times[lo]);
            const double *next = unit->values + (long)hi * m;
            for (int k = 0; k < m; k++) unit->y[k] = (1.0 - w) * row[k] + w * next[k];
            return;
        }
    }
    for (int k = 0; k < m; k++) unit->y[k] = row[k];
}

static int push(Loop *loop, int i, double time) {
    Unit *unit = &loop->units[i];
    int status = 0;
    switch (unit->kind) {
    case UNIT_FMI2:
        if (unit->n_inputs) status = ((Fmi2SetReal)unit->set_real)(unit->component, unit->vr_in, unit->n_inputs, unit->u);
        break;
    case UNIT_FMI3:
        if (unit->n_inputs)
            status = ((Fmi3SetFloat64)unit->set_real)(unit->component, unit->vr_in, unit->n_inputs, unit->u, unit->n_inputs);
        break;
    case UNIT_PYTHON:
        if (loop->python(i, CALL_PUSH, time, 0.0)) status = STATUS_PYTHON;
        break;
    default:
        break;
    }
    return status > 1 || status < 0 ? failed(loop, i, CALL_PUSH, status, time) : 0;
}

static int step(Loop *loop, int i, double time, double step_size) {
    Unit *unit = &loop->units[i];
    int status = 0;
    bool event = false, terminate = false, early = false;
    double last = time;
    switch (unit->kind) {
    case UNIT_FMI2:
        status = ((Fmi2DoStep)unit->do_step)(unit->component, time, step_size, 1);
        break;
    case UNIT_FMI3:
        status = ((Fmi3DoStep)unit->do_step)(unit->component, time, step_size, true, &event, &terminate, &early, &last);
        if (status <= 1 && terminate) status = STATUS_TERMINATE;
        break;
    case UNIT_PYTHON:
        if (loop->python(i, CALL_STEP, time, step_size)) status = STATUS_PYTHON;
        break;
    default:
        break;
    }
    return status > 1 || status < 0 ? failed(loop, i, CALL_STEP, status, time) : 0;
}

static int update(Loop *loop, int i, double time) {
    Unit *unit = &loop->units[i];
    int status = 0;
    switch (unit->kind) {
    case UNIT_FMI2:
        if (unit->n_outputs) status = ((Fmi2GetReal)unit->get_real)(unit->component, unit->vr_out, unit->n_outputs, unit->y);
        break;
    case UNIT_FMI3:
        if (unit->n_outputs)
            status = ((Fmi3GetFloat64)unit->get_real)(unit->component, unit->vr_out, unit->n_outputs, unit->y, unit->n_outputs);
        break;
    case UNIT_CONSTANT:
        for (int k = 0; k < unit->n_outputs; k++) unit->y[k] = unit->values[k];
        break;
    case UNIT_TABLE:
        table_outputs(unit, time);
        break;
    case UNIT_SUM: {
        double sum = 0.0;
        for (int j = 0; j < unit->n_inputs; j++) sum += unit->weights[j] * unit->u[j];
        unit->y[0] = sum;
        break;
    }
    case UNIT_PYTHON:
        if (loop->python(i, CALL_UPDATE, time, 0.0)) status = STATUS_PYTHON;
        break;
    default:
        break;
    }
    return status > 1 || status < 0 ? failed(loop, i, CALL_UPDATE, status, time) : 0;
}

static bool active(const Loop *loop, const Unit *unit, long n) {
    return !loop->multirate || n % unit->step_multiple == 0;
}

/* One sweep of step n, inputs gathered from `source` (the signal vector, or a copy of it).
 * fresh (may be NULL): units whose inputs the feedthrough pass already pushed. */
__attribute__((visibility("default")))
int loop_pass(Loop *loop, long n, const double *source, int *fresh) {
    double h = loop->step_size;
    double t = loop->start_time + n * h, t_next = loop->start_time + (n + 1) * h;
    for (int r = 0; r < loop->n_order; r++) {
        int i = loop->order[r];
        Unit *unit = &loop->units[i];
        if (active(loop, unit, n)) {
            if (fresh && fresh[i]) {
                fresh[i] = 0;
            } else if (unit->n_connected) {
                gather(unit, source);
                if (push(loop, i, t)) return 1;
            }
            if (step(loop, i, t, h * unit->step_multiple)) return 1;
        }
        if (!loop->jacobi && active(loop, unit, n + 1) && update(loop, i, t_next)) return 1;
    }
    if (loop->jacobi) {
        for (int r = 0; r < loop->n_order; r++) {
            int i = loop->order[r];
            if (active(loop, &loop->units[i], n + 1) && update(loop, i, t_next)) return 1;
        }
    }
    return 0;
}

/* Re-evaluate the units with feedthrough so the signals agree at the end of step n;
 * with mark (Jacobi), their pushed inputs count for the next sweep. */
__attribute__((visibility("default")))
int loop_propagate(Loop *loop, long n, int mark) {
    double t_next = loop->start_time + (n + 1) * loop->step_size;
    for (int r = 0; r < loop->n_feedthrough; r++) {
        int i = loop->feedthrough_order[r];
        Unit *unit = &loop->units[i];
        if (!active(loop, unit, n + 1)) continue;
        if (unit->n_connected) {
            gather(unit, loop->signals);
            if (push(loop, i, t_next)) return 1;
        }
        if (update(loop, i, t_next)) return 1;
        if (mark) loop->fresh[i] = 1;
    }
    return 0;
}

static void record(Loop *loop, double time) {
    if (loop->count >= loop->capacity) return; /* Python reserves the rows of every chunk */
    double *row = loop->rows + loop->count * (1 + loop->n_selected);
    row[0] = time;
    for (int k = 0; k < loop->n_selected; k++) row[1 + k] = loop->signals[loop->selected[k]];
    loop->count++;
}

/* Steps first .. last - 1 (of n_steps in all): sweep, feedthrough, output points.
 * Returns 0, or 1 with loop->failure set and *done the steps completed. */
__attribute__((visibility("default")))
int loop_run(Loop *loop, long first, long last, long *done) {
    for (long n = first; n < last; n++) {
        *done = n;
        if (loop_pass(loop, n, loop->signals, loop->fresh)) return 1;
        if (loop->n_feedthrough && loop_propagate(loop, n, loop->jacobi)) return 1;
        if ((n + 1) % loop->every == 0 || n + 1 == loop->n_steps)
            record(loop, loop->start_time + (n + 1) * loop->step_size);
    }
    *done = last;
    return 0;
}
