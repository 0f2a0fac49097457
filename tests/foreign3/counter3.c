/* Counter3: a small FMI 3.0 Co-Simulation FMU of our own, for drape's import tests (built by
 * orchestrator/tests/fmi3_import.rs with cc; not packaged by xtask).
 *
 *   y     (Float64 output) += k * u * h each step (u a Float64 input, k a parameter)
 *   y32   (Float32 output)  = (float) y
 *   count (Int32 output)    = steps done;  big (Int64 output) = 3000000 * count
 *   small (UInt8 output)    = count % 256; odd (Boolean output) = count is odd
 *   label (String output)   = the String parameter name;  mode_out = the Enumeration input mode
 *   stop_at (Float64 parameter): the step that would pass it ends at stop_at with
 *   terminateSimulation = true and lastSuccessfulTime = stop_at (status fmi3OK).
 * fmi3InstantiateCoSimulation refuses another instantiationToken, eventModeUsed or
 * earlyReturnAllowed; its log message holds a '%' to show FMI 3.0 messages are not formats. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef uint32_t fmi3ValueReference;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef int fmi3Status;
enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal };
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

#define EXPORT __attribute__((visibility("default")))

typedef struct {
    double k, stop_at, u, y, time;
    int32_t count, mode;
    char label[64];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Counter;

enum { VR_TIME, VR_K, VR_STOP, VR_U, VR_Y, VR_Y32, VR_COUNT, VR_BIG, VR_SMALL, VR_ODD, VR_NAME, VR_LABEL, VR_MODE, VR_MODE_OUT };

static fmi3Status bad(Counter *c, const char *what) {
    if (c->log) c->log(c->env, fmi3Error, "logStatusError", what);
    return fmi3Error;
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
        fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean earlyReturn,
        const fmi3ValueReference *required, size_t nRequired, fmi3InstanceEnvironment env,
        fmi3LogMessageCallback log, void *intermediate) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)required; (void)nRequired; (void)intermediate;
    if (strcmp(token, MODEL_TOKEN) != 0 || eventMode || earlyReturn) {
        if (log) log(env, fmi3Error, "logStatusError", "wrong instantiationToken, or event mode / early return asked");
        return NULL;
    }
    Counter *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->k = 1; c->stop_at = 1e300; c->mode = 1; strcpy(c->label, "none");
    c->env = env; c->log = log;
    if (log) log(env, fmi3OK, "logEvents", "instantiated: 100% plain text");
    return c;
}
EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }
EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDef, double tol, double start,
        fmi3Boolean stopDef, double stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Counter *)i)->time = start;
    return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) { (void)i; return fmi3OK; }
EXPORT fmi3Status fmi3Terminate(fmi3Instance i) { (void)i; return fmi3OK; }

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
        fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early, double *last) {
    Counter *c = i;
    (void)noSetPrior;
    *event = false; *early = false; *terminate = false;
    if (t + h > c->stop_at) {
        c->y += c->k * c->u * (c->stop_at - t);
        c->count += 1;
        c->time = c->stop_at;
        *terminate = true;
    } else {
        c->y += c->k * c->u * h;
        c->count += 1;
        c->time = t + h;
    }
    *last = c->time;
    return fmi3OK;
}

#define GETTER(NAME, T, BODY) \
EXPORT fmi3Status NAME(fmi3Instance i, const fmi3ValueReference *vr, size_t n, T *v, size_t nv) { \
    Counter *c = i; if (n != nv) return bad(c, "nValues"); \
    for (size_t j = 0; j < n; j++) { switch (vr[j]) { BODY default: return bad(c, "bad value reference for " #NAME); } } \
    return fmi3OK; }
#define SETTER(NAME, T, BODY) \
EXPORT fmi3Status NAME(fmi3Instance i, const fmi3ValueReference *vr, size_t n, const T *v, size_t nv) { \
    Counter *c = i; if (n != nv) return bad(c, "nValues"); \
    for (size_t j = 0; j < n; j++) { switch (vr[j]) { BODY default: return bad(c, "bad value reference for " #NAME); } } \
    return fmi3OK; }

GETTER(fmi3GetFloat64, double,
    case VR_TIME: v[j] = c->time; break; case VR_K: v[j] = c->k; break; case VR_STOP: v[j] = c->stop_at; break;
    case VR_U: v[j] = c->u; break; case VR_Y: v[j] = c->y; break;)
SETTER(fmi3SetFloat64, double,
    case VR_K: c->k = v[j]; break; case VR_STOP: c->stop_at = v[j]; break; case VR_U: c->u = v[j]; break;)
GETTER(fmi3GetFloat32, float, case VR_Y32: v[j] = (float)c->y; break;)
GETTER(fmi3GetInt32, int32_t, case VR_COUNT: v[j] = c->count; break;)
GETTER(fmi3GetInt64, int64_t,
    case VR_BIG: v[j] = 3000000LL * c->count; break; case VR_MODE: v[j] = c->mode; break; case VR_MODE_OUT: v[j] = c->mode; break;)
SETTER(fmi3SetInt64, int64_t, case VR_MODE: c->mode = (int32_t)v[j]; break;)
GETTER(fmi3GetUInt8, uint8_t, case VR_SMALL: v[j] = (uint8_t)(c->count % 256); break;)
GETTER(fmi3GetBoolean, fmi3Boolean, case VR_ODD: v[j] = (c->count % 2) == 1; break;)
SETTER(fmi3SetBoolean, fmi3Boolean, )
GETTER(fmi3GetString, fmi3String, case VR_NAME: v[j] = c->label; break; case VR_LABEL: v[j] = c->label; break;)
SETTER(fmi3SetString, fmi3String,
    case VR_NAME: strncpy(c->label, v[j], sizeof c->label - 1); c->label[sizeof c->label - 1] = 0; break;)
