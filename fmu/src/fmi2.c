/* FMI 2.0 adapter: the fmi2 functions with their state machine and argument checks over
 * the model interface of model.h. Model Exchange and Co-Simulation in one binary. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

static void log_fmi2(Instance *inst, Status status, const char *category, const char *message)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    if (logger) logger(inst->environment, inst->instance_name, (fmi2Status)status, category, message);
}

/* Modes in which each group of calls is allowed (FMI 2.0.4 state machines). */
#define ANY_MODE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | \
                  MODE_STEP | MODE_TERMINATED | MODE_ERROR)
#define AFTER_INSTANTIATION (ANY_MODE & ~MODE_INSTANTIATED)
#define RUNNING (MODE_EVENT | MODE_CONTINUOUS | MODE_STEP)
#define SETTABLE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | MODE_STEP)

/* Validate the instance, interface and mode; on failure log and return fmi2Error. */
static fmi2Status enter(fmi2Component c, const char *function, int modes, int me, int cs)
{
    Instance *inst = c;
    if (!model_is_instance(inst)) return fmi2Error;   /* NULL or freed: nothing to log to */
    if ((inst->interface == INTERFACE_ME && !me) || (inst->interface == INTERFACE_CS && !cs)) {
        model_error(inst, "%s: %s is not available for %s", inst->instance_name, function,
                    inst->interface == INTERFACE_ME ? "Model Exchange" : "Co-Simulation");
        return fmi2Error;
    }
    if (!(inst->mode & modes)) {
        model_error(inst, "%s: %s must not be called in %s", inst->instance_name, function,
                    model_mode_name(inst->mode));
        if (inst->mode != MODE_ERROR) inst->mode = MODE_ERROR;
        return fmi2Error;
    }
    model_log_call(inst, "%s", function);
    return fmi2OK;
}

/* Map a model status to fmi2Status; an error puts the instance into the error state. */
static fmi2Status leave(fmi2Component c, Status status)
{
    Instance *inst = c;
    if (status >= STATUS_ERROR) inst->mode = MODE_ERROR;
    return (fmi2Status)status;
}

#define ENTER(modes, me, cs)                                          \
    do {                                                              \
        fmi2Status entered_ = enter(c, __func__, (modes), (me), (cs)); \
        if (entered_ != fmi2OK) return entered_;                      \
    } while (0)

#define REQUIRE(condition, ...)                                       \
    do {                                                              \
        if (!(condition)) return leave(c, model_error(c, __VA_ARGS__)); \
    } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    ENTER(ANY_MODE, 1, 1);
    Instance *inst = c;
    REQUIRE(nCategories == 0 || categories, "%s: categories is NULL", inst->instance_name);
    for (size_t i = 0; i < nCategories; i++)
        REQUIRE(categories[i] && (!strcmp(categories[i], "logStatusError") ||
                                  !strcmp(categories[i], "logAll")),
                "%s: unknown log category %s", inst->instance_name,
                categories[i] ? categories[i] : "(null)");
    inst->logging_on = loggingOn;
    return fmi2OK;
}

static void *default_calloc(size_t count, size_t size) { return calloc(count, size); }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    void *(*alloc)(size_t, size_t) = functions->allocateMemory ? functions->allocateMemory : default_calloc;
    void (*dealloc)(void *) = functions->freeMemory ? functions->freeMemory : free;
    const char *name = instanceName ? instanceName : "";
    if (!instanceName || !*instanceName) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, pamarm_model_info.token)) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: the GUID does not match this FMU");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: unknown fmuType");
        return NULL;
    }
    return model_instantiate(name, fmuType == fmi2ModelExchange ? INTERFACE_ME : INTERFACE_CS,
                             "Real", alloc, dealloc, log_fmi2, functions->componentEnvironment,
                             (void *)functions->logger, loggingOn);
}

/* A second free of the same instance is ignored (model_free): undefined by FMI 2.0. */
void fmi2FreeInstance(fmi2Component c) { model_free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(MODE_INSTANTIATED, 1, 1);
    Instance *inst = c;
    REQUIRE(isfinite(startTime), "%s: startTime %g is not finite", inst->instance_name, startTime);
    REQUIRE(!stopTimeDefined || (isfinite(stopTime) && stopTime >= startTime),
            "%s: stopTime %g must be finite and >= startTime %g", inst->instance_name, stopTime, startTime);
    if (toleranceDefined && inst->interface == INTERFACE_CS) {
        REQUIRE(tolerance > 0.0 && tolerance < 1.0, "%s: tolerance %g must be in (0, 1)",
                inst->instance_name, tolerance);
        inst->tolerance = fmin(inst->tolerance, tolerance);   /* the tighter of both */
    }
    inst->time = startTime;
    inst->stop_time_defined = stopTimeDefined;
    inst->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(MODE_INSTANTIATED, 1, 1);
    ((Instance *)c)->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ENTER(MODE_INITIALIZATION, 1, 1);
    Instance *inst = c;
    Status status = model_update(inst);
    if (status) return leave(c, status);
    inst->mode = inst->interface == INTERFACE_ME ? MODE_EVENT : MODE_STEP;
    solver_restart(inst->solver);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(RUNNING, 1, 1);
    ((Instance *)c)->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER(ANY_MODE, 1, 1);
    model_reset(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    REQUIRE(nvr == 0 || (vr && value), "%s: NULL array in fmi2GetReal", ((Instance *)c)->instance_name);
    for (size_t i = 0; i < nvr; i++) {
        Status status = model_get_float64(c, vr[i], &value[i]);
        if (status) return leave(c, status);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    ENTER(SETTABLE, 1, 1);
    REQUIRE(nvr == 0 || (vr && value), "%s: NULL array in fmi2SetReal", ((Instance *)c)->instance_name);
    for (size_t i = 0; i < nvr; i++) {
        Status status = model_set_float64(c, vr[i], value[i]);
        if (status) return leave(c, status);
    }
    return fmi2OK;
}

/* The FMUs have Real variables only: for the other types only empty calls succeed. */
#define NO_VARIABLES(function, type, type_name, kind)                                        \
    fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[]) \
    {                                                                                       \
        ENTER(kind, 1, 1);                                                                  \
        (void)vr;                                                                           \
        (void)value;                                                                        \
        REQUIRE(nvr == 0, "%s: %s: the FMU has no " type_name " variables, only Real",        \
                ((Instance *)c)->instance_name, #function);                                 \
        return fmi2OK;                                                                      \
    }

NO_VARIABLES(fmi2GetInteger, fmi2Integer, "Integer", AFTER_INSTANTIATION)
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean, "Boolean", AFTER_INSTANTIATION)
NO_VARIABLES(fmi2GetString, fmi2String, "String", AFTER_INSTANTIATION)
NO_VARIABLES(fmi2SetInteger, const fmi2Integer, "Integer", SETTABLE)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean, "Boolean", SETTABLE)
NO_VARIABLES(fmi2SetString, const fmi2String, "String", SETTABLE)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(ANY_MODE, 1, 1);
    Instance *inst = c;
    REQUIRE(FMUstate, "%s: FMUstate is NULL", inst->instance_name);
    if (!*FMUstate) {
        *FMUstate = model_snapshot_new(inst);
        REQUIRE(*FMUstate, "%s: out of memory", inst->instance_name);
    }
    model_snapshot_take(inst, *FMUstate);
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUstate, "%s: FMUstate is NULL", ((Instance *)c)->instance_name);
    model_snapshot_restore(c, FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ENTER(ANY_MODE, 1, 1);
    if (FMUstate) {
        model_snapshot_free(c, *FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUstate && size, "%s: NULL argument", ((Instance *)c)->instance_name);
    *size = model_snapshot_size(c);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    ENTER(ANY_MODE, 1, 1);
    Instance *inst = c;
    REQUIRE(FMUstate && serializedState, "%s: NULL argument", inst->instance_name);
    REQUIRE(size >= model_snapshot_size(inst), "%s: buffer of %zu bytes, %zu needed",
            inst->instance_name, size, model_snapshot_size(inst));
    model_snapshot_serialize(inst, FMUstate, (unsigned char *)serializedState);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ENTER(ANY_MODE, 1, 1);
    Instance *inst = c;
    REQUIRE(FMUstate, "%s: FMUstate is NULL", inst->instance_name);
    Snapshot *s = *FMUstate ? *FMUstate : model_snapshot_new(inst);
    REQUIRE(s, "%s: out of memory", inst->instance_name);
    Status status = model_snapshot_deserialize(inst, (const unsigned char *)serializedState, size, s);
    if (status) {
        if (!*FMUstate) model_snapshot_free(inst, s);
        return leave(c, status);
    }
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    REQUIRE((nKnown == 0 || dvKnown) && (nUnknown == 0 || dvUnknown), "%s: NULL array",
            ((Instance *)c)->instance_name);
    return leave(c, model_directional_derivative(c, vUnknown_ref, nUnknown, vKnown_ref, nKnown,
                                                 dvKnown, dvUnknown));
}

/* Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    ENTER(MODE_EVENT | MODE_CONTINUOUS, 1, 0);
    ((Instance *)c)->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    ENTER(MODE_EVENT, 1, 0);
    REQUIRE(eventInfo, "%s: eventInfo is NULL", ((Instance *)c)->instance_name);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    ENTER(MODE_EVENT, 1, 0);
    ((Instance *)c)->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    ENTER(MODE_CONTINUOUS, 1, 0);
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(enterEventMode && terminateSimulation, "%s: NULL argument", ((Instance *)c)->instance_name);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    ENTER(MODE_EVENT | MODE_CONTINUOUS, 1, 0);
    return leave(c, model_set_time(c, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    ENTER(MODE_CONTINUOUS, 1, 0);
    REQUIRE(nx == 0 || x, "%s: x is NULL", ((Instance *)c)->instance_name);
    return leave(c, model_set_states(c, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    REQUIRE(nx == 0 || derivatives, "%s: derivatives is NULL", ((Instance *)c)->instance_name);
    return leave(c, model_get_derivatives(c, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    (void)eventIndicators;
    REQUIRE(ni == 0, "%s: the FMU has no event indicators", ((Instance *)c)->instance_name);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    REQUIRE(nx == 0 || x, "%s: x is NULL", ((Instance *)c)->instance_name);
    return leave(c, model_get_states(c, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    ENTER(ANY_MODE, 1, 0);
    REQUIRE(nx == 0 || x_nominal, "%s: x_nominal is NULL", ((Instance *)c)->instance_name);
    return leave(c, model_get_nominals(c, x_nominal, nx));
}

/* Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    ENTER(MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP, 0, 1);
    REQUIRE(nvr == 0 || (vr && order && value), "%s: NULL array in fmi2SetRealInputDerivatives",
            ((Instance *)c)->instance_name);
    for (size_t i = 0; i < nvr; i++) {
        Status status = model_set_input_derivative(c, vr[i], order[i], value[i]);
        if (status) return leave(c, status);
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    (void)vr, (void)order, (void)value;
    REQUIRE(nvr == 0, "%s: output derivatives are not supported (maxOutputDerivativeOrder=0)",
            ((Instance *)c)->instance_name);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint)
{
    ENTER(MODE_STEP, 0, 1);
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    return leave(c, model_do_step(c, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(MODE_STEP, 0, 1);
    return leave(c, model_error(c, "%s: fmi2CancelStep: steps are synchronous, nothing to cancel",
                                ((Instance *)c)->instance_name));
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = ((Instance *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    (void)s, (void)value;
    return fmi2Discard;
}
