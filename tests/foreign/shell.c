/* The shared FMI 2.0 Co-Simulation shell of the foreign test FMUs: every function of the FMI
 * 2.0 CS interface, over one model (shell.h). Built once per FMU with
 *
 *   cc -shared -fPIC -O2 -std=c99 -Wall -Werror -fvisibility=hidden
 *      -DMODEL_IDENTIFIER="<Name>" -DMODEL_GUID="<guid of its modelDescription.xml>"
 *      shell.c models/<model>.c -lm
 *
 * (`cargo xtask fmus` does, taking the guid from the FMU's modelDescription.xml). What it
 * checks, like the FMUs other tools export: the guid at instantiation, the state machine of
 * FMI 2.0 section 4.2.4 (a call out of place is fmi2Error with a log message), every value
 * reference, the communication point of fmi2DoStep. Errors, discards and warnings are always
 * logged, the rest only after fmi2SetDebugLogging(fmi2True). Messages are formatted here and
 * passed with every '%' doubled, so a master that formats them as printf strings prints them
 * unchanged. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shell.h"

#ifndef MODEL_GUID
#error "compile with -DMODEL_GUID=\"...\", the guid of the FMU's modelDescription.xml"
#endif
#ifndef MODEL_IDENTIFIER
#error "compile with -DMODEL_IDENTIFIER=\"...\", the FMU's modelIdentifier"
#endif

typedef struct Instance {
    State s;
    fmi2CallbackFunctions cb;
    char *name;
    int logging_on;
} Instance;

static const char *const CATEGORIES[] = {"logStatusError", "logStatusDiscard", "logEvents"};
#define N_CATEGORIES (sizeof CATEGORIES / sizeof CATEGORIES[0])

/* ---- memory and logging -------------------------------------------------------------- */

static void *alloc(const fmi2CallbackFunctions *cb, size_t size) {
    return cb->allocateMemory ? cb->allocateMemory(1, size) : calloc(1, size);
}

static void release(const fmi2CallbackFunctions *cb, void *p) {
    if (cb->freeMemory)
        cb->freeMemory(p);
    else
        free(p);
}

static void vlog(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status,
                 const char *category, const char *fmt, va_list ap) {
    char text[512], escaped[1024];
    size_t j = 0;
    if (!cb || !cb->logger)
        return;
    vsnprintf(text, sizeof text, fmt, ap);
    for (size_t k = 0; text[k] && j + 2 < sizeof escaped; k++) {
        escaped[j++] = text[k];
        if (text[k] == '%')
            escaped[j++] = '%';
    }
    escaped[j] = '\0';
    cb->logger(cb->componentEnvironment, name ? name : "", status, category, escaped);
}

void shell_log(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    va_list ap;
    if (status == fmi2OK && !inst->logging_on)
        return;
    va_start(ap, fmt);
    vlog(&inst->cb, inst->name, status, category, fmt, ap);
    va_end(ap);
}

static void log_early(const fmi2CallbackFunctions *cb, const char *name, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void log_early(const fmi2CallbackFunctions *cb, const char *name, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(cb, name, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

#define FAIL(inst, ...)                                                                        \
    do {                                                                                       \
        shell_log((inst), fmi2Error, "logStatusError", __VA_ARGS__);                           \
        return fmi2Error;                                                                      \
    } while (0)

/* ---- the state machine ----------------------------------------------------------------- */

#define IN(p) (1u << (p))
#define ANY (IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED))
#define AFTER_INIT (IN(INITIALIZATION) | IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED))
#define STEPPED (IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED))

static const char *phase_name(Phase p) {
    switch (p) {
    case INSTANTIATED:
        return "instantiated";
    case INITIALIZATION:
        return "initialization mode";
    case STEP_COMPLETE:
        return "step complete";
    case STEP_FAILED:
        return "step failed";
    case TERMINATED:
        return "terminated";
    }
    return "?";
}

/* The instance, or NULL when `c` is NULL or the call is not allowed in its phase (logged). */
static Instance *enter(fmi2Component c, const char *function, unsigned allowed) {
    Instance *inst = (Instance *)c;
    if (!inst)
        return NULL;
    if (!(allowed & IN(inst->s.phase))) {
        shell_log(inst, fmi2Error, "logStatusError", "%s: not allowed in state %s", function,
                  phase_name(inst->s.phase));
        return NULL;
    }
    shell_log(inst, fmi2OK, "logEvents", "%s", function);
    return inst;
}

/* ---- general functions ------------------------------------------------------------------ */

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

FMI2_EXPORT const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[]) {
    Instance *inst = enter(c, "fmi2SetDebugLogging", ANY);
    if (!inst)
        return fmi2Error;
    if (nCategories > 0 && !categories)
        FAIL(inst, "fmi2SetDebugLogging: %zu categories but categories is NULL", nCategories);
    for (size_t k = 0; k < nCategories; k++) {
        size_t j = 0;
        while (j < N_CATEGORIES && (!categories[k] || strcmp(categories[k], CATEGORIES[j]) != 0))
            j++;
        if (j == N_CATEGORIES)
            FAIL(inst, "fmi2SetDebugLogging: unknown log category \"%s\"",
                 categories[k] ? categories[k] : "(null)");
    }
    inst->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

static void to_start(State *s) {
    memset(s, 0, sizeof *s);
    s->phase = INSTANTIATED;
    MODEL.start(s);
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    size_t len;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions)
        return NULL;
    if (!instanceName || !*instanceName) {
        log_early(functions, instanceName, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_early(functions, instanceName,
                  "fmi2Instantiate: %s supports Co-Simulation only (fmuType %d)",
                  MODEL_IDENTIFIER, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        log_early(functions, instanceName,
                  "fmi2Instantiate: wrong GUID %s, this binary of %s is %s",
                  fmuGUID ? fmuGUID : "(null)", MODEL_IDENTIFIER, MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)alloc(functions, sizeof *inst);
    len = strlen(instanceName) + 1;
    if (inst)
        inst->name = (char *)alloc(functions, len);
    if (!inst || !inst->name) {
        log_early(functions, instanceName, "fmi2Instantiate: out of memory");
        if (inst)
            release(functions, inst);
        return NULL;
    }
    memcpy(inst->name, instanceName, len);
    inst->cb = *functions;
    inst->logging_on = loggingOn != fmi2False;
    to_start(&inst->s);
    shell_log(inst, fmi2OK, "logEvents", "fmi2Instantiate: %s %s", MODEL_IDENTIFIER, MODEL_GUID);
    return inst;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    fmi2CallbackFunctions cb;
    if (!inst)
        return;
    cb = inst->cb;
    release(&cb, inst->name);
    release(&cb, inst);
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = enter(c, "fmi2SetupExperiment", IN(INSTANTIATED));
    (void)toleranceDefined;
    (void)tolerance;
    if (!inst)
        return fmi2Error;
    if (!isfinite(startTime))
        FAIL(inst, "fmi2SetupExperiment: start time %g is not finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime))
        FAIL(inst, "fmi2SetupExperiment: stop time %g before start time %g", stopTime, startTime);
    inst->s.time = startTime;
    inst->s.last_successful_time = startTime;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = enter(c, "fmi2EnterInitializationMode", IN(INSTANTIATED));
    if (!inst)
        return fmi2Error;
    inst->s.phase = INITIALIZATION;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = enter(c, "fmi2ExitInitializationMode", IN(INITIALIZATION));
    if (!inst)
        return fmi2Error;
    MODEL.initialize(&inst->s);
    inst->s.phase = STEP_COMPLETE;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = enter(c, "fmi2Terminate", IN(STEP_COMPLETE) | IN(STEP_FAILED));
    if (!inst)
        return fmi2Error;
    inst->s.phase = TERMINATED;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = enter(c, "fmi2Reset", ANY);
    if (!inst)
        return fmi2Error;
    to_start(&inst->s);
    return fmi2OK;
}

/* ---- getting and setting values ------------------------------------------------------------ */

/* fmi2Error (logged) unless every vr[k] names a variable of this type with `need` flags in
 * the current phase. */
static fmi2Status check_refs(Instance *inst, const char *function, const char *type,
                             const unsigned char flags[MAX_VARS], const fmi2ValueReference vr[],
                             size_t nvr, const void *values, int set) {
    unsigned need = VAR;
    if (nvr > 0 && (!vr || !values))
        FAIL(inst, "%s: %zu value references but a NULL array", function, nvr);
    if (set)
        need |= inst->s.phase == STEP_COMPLETE ? SET_STEP : SET_INIT;
    for (size_t k = 0; k < nvr; k++) {
        unsigned f = vr[k] < MAX_VARS && flags ? flags[vr[k]] : 0u;
        if (!(f & VAR))
            FAIL(inst, "%s: unknown value reference %u (no %s variable has it)", function, vr[k],
                 type);
        if ((f & need) != need)
            FAIL(inst, "%s: the %s variable with value reference %u cannot be set in state %s",
                 function, type, vr[k], phase_name(inst->s.phase));
    }
    return fmi2OK;
}

#define SET_PHASES (IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEP_COMPLETE))

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2GetReal", AFTER_INIT);
    if (!inst || check_refs(inst, "fmi2GetReal", "Real", MODEL.real, vr, nvr, value, 0))
        return fmi2Error;
    MODEL.calculate(&inst->s);
    for (size_t k = 0; k < nvr; k++)
        value[k] = inst->s.r[vr[k]];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
    Instance *inst = enter(c, "fmi2GetInteger", AFTER_INIT);
    if (!inst || check_refs(inst, "fmi2GetInteger", "Integer", MODEL.integer, vr, nvr, value, 0))
        return fmi2Error;
    MODEL.calculate(&inst->s);
    for (size_t k = 0; k < nvr; k++)
        value[k] = inst->s.i[vr[k]];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
    Instance *inst = enter(c, "fmi2GetBoolean", AFTER_INIT);
    if (!inst || check_refs(inst, "fmi2GetBoolean", "Boolean", MODEL.boolean, vr, nvr, value, 0))
        return fmi2Error;
    MODEL.calculate(&inst->s);
    for (size_t k = 0; k < nvr; k++)
        value[k] = inst->s.b[vr[k]];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    Instance *inst = enter(c, "fmi2GetString", AFTER_INIT);
    /* none of these models has a String variable: every value reference is unknown */
    if (!inst || check_refs(inst, "fmi2GetString", "String", NULL, vr, nvr, value, 0))
        return fmi2Error;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2SetReal", SET_PHASES);
    if (!inst || check_refs(inst, "fmi2SetReal", "Real", MODEL.real, vr, nvr, value, 1))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        inst->s.r[vr[k]] = value[k];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    Instance *inst = enter(c, "fmi2SetInteger", SET_PHASES);
    if (!inst || check_refs(inst, "fmi2SetInteger", "Integer", MODEL.integer, vr, nvr, value, 1))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        inst->s.i[vr[k]] = value[k];
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    Instance *inst = enter(c, "fmi2SetBoolean", SET_PHASES);
    if (!inst || check_refs(inst, "fmi2SetBoolean", "Boolean", MODEL.boolean, vr, nvr, value, 1))
        return fmi2Error;
    for (size_t k = 0; k < nvr; k++)
        inst->s.b[vr[k]] = value[k] != fmi2False;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    Instance *inst = enter(c, "fmi2SetString", SET_PHASES);
    if (!inst || check_refs(inst, "fmi2SetString", "String", NULL, vr, nvr, value, 1))
        return fmi2Error;
    return fmi2OK;
}

/* ---- FMU state: a copy of the instance's State ------------------------------------------- */

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = enter(c, "fmi2GetFMUstate", ANY);
    State *copy;
    if (!inst)
        return fmi2Error;
    if (!MODEL.can_get_and_set_state)
        FAIL(inst, "fmi2GetFMUstate: %s cannot get and set its state", MODEL_IDENTIFIER);
    if (!FMUstate)
        FAIL(inst, "fmi2GetFMUstate: FMUstate is NULL");
    copy = (State *)*FMUstate;
    if (!copy)
        copy = (State *)alloc(&inst->cb, sizeof *copy);
    if (!copy)
        FAIL(inst, "fmi2GetFMUstate: out of memory");
    *copy = inst->s;
    *FMUstate = copy;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = enter(c, "fmi2SetFMUstate", ANY);
    if (!inst)
        return fmi2Error;
    if (!MODEL.can_get_and_set_state)
        FAIL(inst, "fmi2SetFMUstate: %s cannot get and set its state", MODEL_IDENTIFIER);
    if (!FMUstate)
        FAIL(inst, "fmi2SetFMUstate: FMUstate is NULL");
    inst->s = *(const State *)FMUstate;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = enter(c, "fmi2FreeFMUstate", ANY);
    if (!inst)
        return fmi2Error;
    if (!MODEL.can_get_and_set_state)
        FAIL(inst, "fmi2FreeFMUstate: %s cannot get and set its state", MODEL_IDENTIFIER);
    if (FMUstate && *FMUstate) {
        release(&inst->cb, *FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                  size_t *size) {
    Instance *inst = enter(c, "fmi2SerializedFMUstateSize", ANY);
    (void)FMUstate;
    (void)size;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2SerializedFMUstateSize: canSerializeFMUstate is false");
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                             fmi2Byte serializedState[], size_t size) {
    Instance *inst = enter(c, "fmi2SerializeFMUstate", ANY);
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2SerializeFMUstate: canSerializeFMUstate is false");
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *FMUstate) {
    Instance *inst = enter(c, "fmi2DeSerializeFMUstate", ANY);
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2DeSerializeFMUstate: canSerializeFMUstate is false");
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                    const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown,
                                                    const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[],
                                                    fmi2Real dvUnknown[]) {
    Instance *inst = enter(c, "fmi2GetDirectionalDerivative", ANY);
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false");
}

/* ---- Co-Simulation ------------------------------------------------------------------------- */

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c,
                                                   const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2SetRealInputDerivatives", ANY);
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2SetRealInputDerivatives: canInterpolateInputs is false");
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                    const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    Instance *inst = enter(c, "fmi2GetRealOutputDerivatives", ANY);
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = enter(c, "fmi2DoStep", IN(STEP_COMPLETE));
    State *s;
    fmi2Real t = currentCommunicationPoint, h = communicationStepSize, reached;
    fmi2Status status;
    if (!inst)
        return fmi2Error;
    s = &inst->s;
    if (s->terminated)
        FAIL(inst, "fmi2DoStep: the simulation was terminated at t = %.17g", s->time);
    if (!(h > 0) || !isfinite(h))
        FAIL(inst, "fmi2DoStep: communicationStepSize %.17g is not positive", h);
    if (!(fabs(t - s->time) <= 1e-9 * fmax(1.0, fabs(s->time))))
        FAIL(inst, "fmi2DoStep: communication point %.17g is not the FMU's time %.17g", t,
             s->time);
    s->time = t;
    reached = t + h;
    status = MODEL.step(inst, s, h, noSetFMUStatePriorToCurrentPoint, &reached);
    if (status == fmi2OK || status == fmi2Warning || status == fmi2Discard) {
        s->time = reached;
        s->last_successful_time = reached;
    }
    if (status == fmi2Discard)
        s->phase = STEP_FAILED;
    return status;
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance *inst = enter(c, "fmi2CancelStep", ANY);
    if (!inst)
        return fmi2Error;
    FAIL(inst, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending here");
}

static fmi2Status not_available(Instance *inst, const char *function, fmi2StatusKind s) {
    shell_log(inst, fmi2OK, "logEvents", "%s: status kind %d not available", function, (int)s);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s,
                                     fmi2Status *value) {
    Instance *inst = enter(c, "fmi2GetStatus", STEPPED);
    (void)value;
    if (!inst)
        return fmi2Error;
    return not_available(inst, "fmi2GetStatus", s); /* no asynchronous step ever pending */
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2Real *value) {
    Instance *inst = enter(c, "fmi2GetRealStatus", STEPPED);
    if (!inst)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return not_available(inst, "fmi2GetRealStatus", s);
    if (!value)
        FAIL(inst, "fmi2GetRealStatus: value is NULL");
    *value = inst->s.last_successful_time;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value) {
    Instance *inst = enter(c, "fmi2GetIntegerStatus", STEPPED);
    (void)value;
    if (!inst)
        return fmi2Error;
    return not_available(inst, "fmi2GetIntegerStatus", s);
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value) {
    Instance *inst = enter(c, "fmi2GetBooleanStatus", STEPPED);
    if (!inst)
        return fmi2Error;
    if (s != fmi2Terminated)
        return not_available(inst, "fmi2GetBooleanStatus", s);
    if (!value)
        FAIL(inst, "fmi2GetBooleanStatus: value is NULL");
    *value = inst->s.terminated;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value) {
    Instance *inst = enter(c, "fmi2GetStringStatus", STEPPED);
    (void)value;
    if (!inst)
        return fmi2Error;
    return not_available(inst, "fmi2GetStringStatus", s);
}
