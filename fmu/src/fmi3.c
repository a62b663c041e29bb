/* FMI 3.0 adapter: the fmi3 functions with their state machine and argument checks over
 * the model interface of model.h. Model Exchange and Co-Simulation in one binary; the
 * FMUs have Float64 variables only, no clocks, no event indicators. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

static void log_fmi3(Instance *inst, Status status, const char *category, const char *message)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger;
    if (logger) logger(inst->environment, (fmi3Status)status, category, message);
}

#define ANY_MODE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | \
                  MODE_STEP | MODE_TERMINATED | MODE_ERROR | MODE_CONFIGURATION)
#define AFTER_INSTANTIATION (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | MODE_STEP | \
                             MODE_TERMINATED | MODE_ERROR)
#define RUNNING (MODE_EVENT | MODE_CONTINUOUS | MODE_STEP)
#define SETTABLE (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | MODE_STEP)

static fmi3Status enter(fmi3Instance instance, const char *function, int modes, int me, int cs)
{
    Instance *inst = instance;
    if (!model_is_instance(inst)) return fmi3Error;   /* NULL or freed: nothing to log to */
    if ((inst->interface == INTERFACE_ME && !me) || (inst->interface == INTERFACE_CS && !cs)) {
        model_error(inst, "%s: %s is not available for %s", inst->instance_name, function,
                    inst->interface == INTERFACE_ME ? "Model Exchange" : "Co-Simulation");
        return fmi3Error;
    }
    if (!(inst->mode & modes)) {
        model_error(inst, "%s: %s must not be called in %s", inst->instance_name, function,
                    model_mode_name(inst->mode));
        inst->mode = MODE_ERROR;
        return fmi3Error;
    }
    model_log_call(inst, "%s", function);
    return fmi3OK;
}

static fmi3Status leave(fmi3Instance instance, Status status)
{
    if (status >= STATUS_ERROR) ((Instance *)instance)->mode = MODE_ERROR;
    return (fmi3Status)status;
}

#define ENTER(modes, me, cs)                                                 \
    do {                                                                     \
        fmi3Status entered_ = enter(instance, __func__, (modes), (me), (cs)); \
        if (entered_ != fmi3OK) return entered_;                             \
    } while (0)

#define REQUIRE(condition, ...)                                                \
    do {                                                                       \
        if (!(condition)) return leave(instance, model_error(instance, __VA_ARGS__)); \
    } while (0)

#define NAME (((Instance *)instance)->instance_name)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(nCategories == 0 || categories, "%s: categories is NULL", NAME);
    for (size_t i = 0; i < nCategories; i++)
        REQUIRE(categories[i] && (!strcmp(categories[i], "logStatusError") ||
                                  !strcmp(categories[i], "logAll")),
                "%s: unknown log category %s", NAME, categories[i] ? categories[i] : "(null)");
    ((Instance *)instance)->logging_on = loggingOn;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String instanceName, fmi3String instantiationToken,
                                Interface interface, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment environment, fmi3LogMessageCallback logMessage)
{
    if (!instanceName || !*instanceName) {
        if (logMessage) logMessage(environment, fmi3Error, "logStatusError",
                                   "fmi3Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, pamarm_model_info.token)) {
        if (logMessage) logMessage(environment, fmi3Error, "logStatusError",
                                   "fmi3Instantiate: the instantiationToken does not match this FMU");
        return NULL;
    }
    return model_instantiate(instanceName, interface, "Float64", calloc, free, log_fmi3, environment,
                             (void *)logMessage, loggingOn);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath, (void)visible;
    return instantiate(instanceName, instantiationToken, INTERFACE_ME, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath, (void)visible, (void)eventModeUsed, (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables, (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    return instantiate(instanceName, instantiationToken, INTERFACE_CS, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateScheduledExecution: not supported by this FMU");
    return NULL;
}

/* A second free of the same instance is ignored (model_free): undefined by FMI 3.0. */
void fmi3FreeInstance(fmi3Instance instance) { model_free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    ENTER(MODE_INSTANTIATED, 1, 1);
    Instance *inst = instance;
    REQUIRE(isfinite(startTime), "%s: startTime %g is not finite", NAME, startTime);
    REQUIRE(!stopTimeDefined || (isfinite(stopTime) && stopTime >= startTime),
            "%s: stopTime %g must be finite and >= startTime %g", NAME, stopTime, startTime);
    if (toleranceDefined && inst->interface == INTERFACE_CS) {
        REQUIRE(tolerance > 0.0 && tolerance < 1.0, "%s: tolerance %g must be in (0, 1)", NAME, tolerance);
        inst->tolerance = fmin(inst->tolerance, tolerance);   /* the tighter of both */
    }
    inst->time = startTime;
    inst->stop_time_defined = stopTimeDefined;
    inst->stop_time = stopTime;
    inst->mode = MODE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    ENTER(MODE_INITIALIZATION, 1, 1);
    Instance *inst = instance;
    Status status = model_update(inst);
    if (status) return leave(instance, status);
    inst->mode = inst->interface == INTERFACE_ME ? MODE_EVENT : MODE_STEP;
    solver_restart(inst->solver);
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    ENTER(MODE_EVENT | MODE_CONTINUOUS, 1, 0);
    ((Instance *)instance)->mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ENTER(RUNNING, 1, 1);
    ((Instance *)instance)->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    ENTER(ANY_MODE, 1, 1);
    model_reset(instance);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    REQUIRE(nValueReferences == nValues, "%s: %zu value references but %zu values", NAME,
            nValueReferences, nValues);
    REQUIRE(nValues == 0 || (valueReferences && values), "%s: NULL array in fmi3GetFloat64", NAME);
    for (size_t i = 0; i < nValues; i++) {
        Status status = model_get_float64(instance, valueReferences[i], &values[i]);
        if (status) return leave(instance, status);
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    ENTER(SETTABLE, 1, 1);
    REQUIRE(nValueReferences == nValues, "%s: %zu value references but %zu values", NAME,
            nValueReferences, nValues);
    REQUIRE(nValues == 0 || (valueReferences && values), "%s: NULL array in fmi3SetFloat64", NAME);
    for (size_t i = 0; i < nValues; i++) {
        Status status = model_set_float64(instance, valueReferences[i], values[i]);
        if (status) return leave(instance, status);
    }
    return fmi3OK;
}

/* Variable types the FMUs do not have (they have Float64 only): only empty calls succeed. */
#define NO_VARIABLES(function, type, type_name, modes)                                        \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference valueReferences[],      \
                        size_t nValueReferences, type values[], size_t nValues)                 \
    {                                                                                         \
        ENTER(modes, 1, 1);                                                                   \
        (void)valueReferences, (void)values, (void)nValues;                                   \
        REQUIRE(nValueReferences == 0, "%s: %s: the FMU has no " type_name " variables, only Float64", \
                NAME, #function);                                                             \
        return fmi3OK;                                                                        \
    }

NO_VARIABLES(fmi3GetFloat32, fmi3Float32, "Float32", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, "Int8", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, "UInt8", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, "Int16", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, "UInt16", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetInt32, fmi3Int32, "Int32", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, "UInt32", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, "Int64", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, "UInt64", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean, "Boolean", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3GetString, fmi3String, "String", AFTER_INSTANTIATION)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32, "Float32", SETTABLE)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8, "Int8", SETTABLE)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8, "UInt8", SETTABLE)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16, "Int16", SETTABLE)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16, "UInt16", SETTABLE)
NO_VARIABLES(fmi3SetInt32, const fmi3Int32, "Int32", SETTABLE)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32, "UInt32", SETTABLE)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64, "Int64", SETTABLE)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64, "UInt64", SETTABLE)
NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean, "Boolean", SETTABLE)
NO_VARIABLES(fmi3SetString, const fmi3String, "String", SETTABLE)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    (void)valueReferences, (void)valueSizes, (void)values, (void)nValues;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no Binary variables", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[],
                         size_t nValues)
{
    ENTER(SETTABLE, 1, 1);
    (void)valueReferences, (void)valueSizes, (void)values, (void)nValues;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no Binary variables", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    (void)valueReferences, (void)values;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    ENTER(SETTABLE, 1, 1);
    (void)valueReferences, (void)values;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReference, (void)nDependencies;
    return leave(instance, model_error(instance, "%s: variable dependencies are in the modelDescription only", NAME));
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    ENTER(ANY_MODE, 1, 1);
    (void)dependent, (void)elementIndicesOfDependent, (void)independents;
    (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    return leave(instance, model_error(instance, "%s: variable dependencies are in the modelDescription only", NAME));
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUState, "%s: FMUState is NULL", NAME);
    if (!*FMUState) {
        *FMUState = model_snapshot_new(instance);
        REQUIRE(*FMUState, "%s: out of memory", NAME);
    }
    model_snapshot_take(instance, *FMUState);
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUState, "%s: FMUState is NULL", NAME);
    model_snapshot_restore(instance, FMUState);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER(ANY_MODE, 1, 1);
    if (FMUState) {
        model_snapshot_free(instance, *FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUState && size, "%s: NULL argument", NAME);
    *size = model_snapshot_size(instance);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUState && serializedState, "%s: NULL argument", NAME);
    REQUIRE(size >= model_snapshot_size(instance), "%s: buffer of %zu bytes, %zu needed", NAME, size,
            model_snapshot_size(instance));
    model_snapshot_serialize(instance, FMUState, (unsigned char *)serializedState);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(FMUState, "%s: FMUState is NULL", NAME);
    Snapshot *s = *FMUState ? *FMUState : model_snapshot_new(instance);
    REQUIRE(s, "%s: out of memory", NAME);
    Status status = model_snapshot_deserialize(instance, (const unsigned char *)serializedState, size, s);
    if (status) {
        if (!*FMUState) model_snapshot_free(instance, s);
        return leave(instance, status);
    }
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    REQUIRE(nSeed == nKnowns && nSensitivity == nUnknowns, "%s: seed/sensitivity sizes do not match", NAME);
    REQUIRE((nKnowns == 0 || seed) && (nUnknowns == 0 || sensitivity), "%s: NULL array", NAME);
    return leave(instance, model_directional_derivative(instance, unknowns, nUnknowns, knowns, nKnowns,
                                                        seed, sensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,
                                    const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    ENTER(AFTER_INSTANTIATION, 1, 1);
    REQUIRE(nSeed == nUnknowns && nSensitivity == nKnowns, "%s: seed/sensitivity sizes do not match", NAME);
    REQUIRE((nUnknowns == 0 || seed) && (nKnowns == 0 || sensitivity), "%s: NULL array", NAME);
    return leave(instance, model_adjoint_derivative(instance, unknowns, nUnknowns, knowns, nKnowns,
                                                    seed, sensitivity));
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    ENTER(MODE_INSTANTIATED | MODE_STEP | MODE_EVENT, 1, 1);
    return leave(instance, model_error(instance, "%s: the FMU has no structural parameters", NAME));
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    ENTER(MODE_CONFIGURATION, 1, 1);
    return fmi3OK;
}

/* Clock intervals and shifts: the FMUs have no clocks, only empty calls succeed. */
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)intervals, (void)qualifiers;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Float64 shifts[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)shifts;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)counters, (void)resolutions;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Float64 intervals[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)intervals;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)counters, (void)resolutions;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Float64 shifts[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)shifts;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    ENTER(ANY_MODE, 1, 1);
    (void)valueReferences, (void)counters, (void)resolutions;
    REQUIRE(nValueReferences == 0, "%s: the FMU has no clocks", NAME);
    return fmi3OK;
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    ENTER(MODE_EVENT | MODE_STEP, 1, 1);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    ENTER(MODE_EVENT, 1, 1);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return fmi3OK;
}

/* Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    ENTER(MODE_EVENT, 1, 0);
    ((Instance *)instance)->mode = MODE_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    ENTER(MODE_CONTINUOUS, 1, 0);
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(enterEventMode && terminateSimulation, "%s: NULL argument", NAME);
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    ENTER(MODE_EVENT | MODE_CONTINUOUS, 1, 0);
    return leave(instance, model_set_time(instance, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER(MODE_CONTINUOUS, 1, 0);
    REQUIRE(nContinuousStates == 0 || continuousStates, "%s: continuousStates is NULL", NAME);
    return leave(instance, model_set_states(instance, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    REQUIRE(nContinuousStates == 0 || derivatives, "%s: derivatives is NULL", NAME);
    return leave(instance, model_get_derivatives(instance, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    (void)eventIndicators;
    REQUIRE(nEventIndicators == 0, "%s: the FMU has no event indicators", NAME);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER(AFTER_INSTANTIATION, 1, 0);
    REQUIRE(nContinuousStates == 0 || continuousStates, "%s: continuousStates is NULL", NAME);
    return leave(instance, model_get_states(instance, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    ENTER(ANY_MODE, 1, 0);
    REQUIRE(nContinuousStates == 0 || nominals, "%s: nominals is NULL", NAME);
    return leave(instance, model_get_nominals(instance, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(nEventIndicators, "%s: nEventIndicators is NULL", NAME);
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    ENTER(ANY_MODE, 1, 1);
    REQUIRE(nContinuousStates, "%s: nContinuousStates is NULL", NAME);
    *nContinuousStates = (size_t)((Instance *)instance)->info->nx;
    return fmi3OK;
}

/* Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    ENTER(MODE_EVENT, 0, 1);
    ((Instance *)instance)->mode = MODE_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    ENTER(MODE_STEP | MODE_TERMINATED | MODE_ERROR, 0, 1);
    (void)valueReferences, (void)orders, (void)values, (void)nValues;
    REQUIRE(nValueReferences == 0, "%s: output derivatives are not supported", NAME);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    ENTER(MODE_STEP, 0, 1);
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(eventHandlingNeeded && terminateSimulation && earlyReturn && lastSuccessfulTime,
            "%s: NULL argument in fmi3DoStep", NAME);
    Status status = model_do_step(instance, currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = ((Instance *)instance)->time;
    return leave(instance, status);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    ENTER(ANY_MODE, 1, 1);
    (void)clockReference, (void)activationTime;
    return leave(instance, model_error(instance, "%s: Scheduled Execution is not supported", NAME));
}
