/* Counter3: a small FMI 3.0 Co-Simulation FMU of our own, for drape's import tests (built by
 * orchestrator/tests/fmi3_import.rs with cc; not packaged by xtask).
 *
 *   y     (Float64 output) += k * u * h each step (u a Float64 input, k a parameter)
 *   y32   (Float32 output)  = (float) y
 *   count (Int32 output)    = steps done;  big (Int64 output) = 3000000 * count + offset
 *   configured (Int32 output) = how many times fmi3EnterConfigurationMode was called
 *   offset (Int64 input), tiny (UInt8 input), wide (UInt64 input): kept, read back as set
 *   small (UInt8 output)    = count % 256; odd (Boolean output) = count is odd
 *   label (String output)   = the String parameter name;  mode_out = the Enumeration input mode
 *   stop_at (Float64 parameter): the step that would pass it ends at stop_at with
 *   terminateSimulation = true and lastSuccessfulTime = stop_at (status fmi3OK).
 *   Getters are refused before fmi3EnterInitializationMode (FMI 3.0 allows none there).
 *   n (UInt64 structural parameter, 1 … MAXN, settable in Configuration Mode only) sizes
 *   w[n] (Float64 array parameter, start 1 2 … n) and yv[n] (Float64 array output) = w[i] * y.
 *   fail_at, fail_kind (discard / error / fatal), fail_h: the step that passes fail_at returns
 *   fmi3Error or fmi3Fatal; as discard, only a step longer than fail_h does (fmi3Discard,
 *   nothing changed), so a master that rolls back (fmi3Get/SetFMUState) and halves passes.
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

#define MAXN 64
enum { FAIL_DISCARD = 1, FAIL_ERROR, FAIL_FATAL };

typedef struct {
    double k, stop_at, u, y, time;
    int32_t count, mode, configured;
    uint64_t n;
    double w[MAXN];
    double fail_at, fail_h;
    int64_t fail_kind, offset;
    uint8_t tiny;
    uint64_t wide;
    bool configuring, initialized;
    char label[64];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Counter;

enum { VR_TIME, VR_K, VR_STOP, VR_U, VR_Y, VR_Y32, VR_COUNT, VR_BIG, VR_SMALL, VR_ODD, VR_NAME, VR_LABEL, VR_MODE, VR_MODE_OUT,
       VR_N, VR_W, VR_YV, VR_FAIL_AT, VR_FAIL_KIND, VR_FAIL_H, VR_OFFSET, VR_TINY, VR_WIDE, VR_CONFIGURED };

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
    c->n = 3; for (int e = 0; e < MAXN; e++) c->w[e] = e + 1;
    c->fail_at = 1e300; c->fail_h = 0.05; c->fail_kind = FAIL_DISCARD;
    c->env = env; c->log = log;
    if (log) log(env, fmi3OK, "logEvents", "instantiated: 100% plain text");
    return c;
}
EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }
EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDef, double tol, double start,
        fmi3Boolean stopDef, double stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Counter *)i)->time = start;
    ((Counter *)i)->initialized = true;
    return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) { (void)i; return fmi3OK; }
EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance i) { ((Counter *)i)->configuring = true; ((Counter *)i)->configured++; return fmi3OK; }
EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance i) { ((Counter *)i)->configuring = false; return fmi3OK; }

typedef void *fmi3FMUState;
EXPORT fmi3Status fmi3GetFMUState(fmi3Instance i, fmi3FMUState *s) {
    if (!*s) *s = malloc(sizeof(Counter));
    if (!*s) return fmi3Error;
    memcpy(*s, i, sizeof(Counter));
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance i, fmi3FMUState s) { memcpy(i, s, sizeof(Counter)); return fmi3OK; }
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance i, fmi3FMUState *s) { (void)i; free(*s); *s = NULL; return fmi3OK; }
EXPORT fmi3Status fmi3Terminate(fmi3Instance i) { (void)i; return fmi3OK; }

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
        fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early, double *last) {
    Counter *c = i;
    (void)noSetPrior;
    *event = false; *early = false; *terminate = false;
    if (t <= c->fail_at && t + h > c->fail_at) {
        if (c->fail_kind == FAIL_ERROR) return bad(c, "fail_at passed (fail_kind = error)");
        if (c->fail_kind == FAIL_FATAL) {
            if (c->log) c->log(c->env, fmi3Fatal, "logStatusFatal", "fail_at passed (fail_kind = fatal)");
            return fmi3Fatal;
        }
        if (h > c->fail_h) {
            if (c->log) c->log(c->env, fmi3Discard, "logStatusDiscard", "a step this long cannot pass fail_at");
            *last = t;
            return fmi3Discard;
        }
    }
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

/* Values are consumed in order: one per scalar, n per array (p counts them). */
#define ACCESSOR(NAME, T, CONST, PRE, BODY) \
EXPORT fmi3Status NAME(fmi3Instance i, const fmi3ValueReference *vr, size_t n, CONST T *v, size_t nv) { \
    Counter *c = i; size_t p = 0; PRE \
    for (size_t j = 0; j < n; j++) { \
        if (p >= nv) return bad(c, "nValues"); \
        switch (vr[j]) { BODY default: return bad(c, "bad value reference for " #NAME); } } \
    return p == nv ? fmi3OK : bad(c, "nValues"); }
/* FMI 3.0 allows no getter in the Instantiated state. */
#define GETTER(NAME, T, BODY) \
    ACCESSOR(NAME, T, , if (!c->initialized) return bad(c, #NAME " before fmi3EnterInitializationMode");, BODY)
#define SETTER(NAME, T, BODY) ACCESSOR(NAME, T, const, , BODY)
#define ARRAY(P) if (p + c->n > nv) return bad(c, "nValues of an array"); for (size_t e = 0; e < c->n; e++, p++) P

GETTER(fmi3GetFloat64, double,
    case VR_TIME: v[p++] = c->time; break; case VR_K: v[p++] = c->k; break; case VR_STOP: v[p++] = c->stop_at; break;
    case VR_U: v[p++] = c->u; break; case VR_Y: v[p++] = c->y; break;
    case VR_FAIL_AT: v[p++] = c->fail_at; break; case VR_FAIL_H: v[p++] = c->fail_h; break;
    case VR_W: ARRAY(v[p] = c->w[e];) break; case VR_YV: ARRAY(v[p] = c->w[e] * c->y;) break;)
SETTER(fmi3SetFloat64, double,
    case VR_K: c->k = v[p++]; break; case VR_STOP: c->stop_at = v[p++]; break; case VR_U: c->u = v[p++]; break;
    case VR_FAIL_AT: c->fail_at = v[p++]; break; case VR_FAIL_H: c->fail_h = v[p++]; break;
    case VR_W: ARRAY(c->w[e] = v[p];) break;)
GETTER(fmi3GetFloat32, float, case VR_Y32: v[p++] = (float)c->y; break;)
GETTER(fmi3GetInt32, int32_t, case VR_COUNT: v[p++] = c->count; break; case VR_CONFIGURED: v[p++] = c->configured; break;)
GETTER(fmi3GetInt64, int64_t,
    case VR_BIG: v[p++] = 3000000LL * c->count + c->offset; break; case VR_OFFSET: v[p++] = c->offset; break; case VR_MODE: v[p++] = c->mode; break; case VR_MODE_OUT: v[p++] = c->mode; break;
    case VR_FAIL_KIND: v[p++] = c->fail_kind; break;)
SETTER(fmi3SetInt64, int64_t, case VR_MODE: c->mode = (int32_t)v[p++]; break; case VR_FAIL_KIND: c->fail_kind = v[p++]; break;
    case VR_OFFSET: c->offset = v[p++]; break;)
GETTER(fmi3GetUInt64, uint64_t, case VR_N: v[p++] = c->n; break; case VR_WIDE: v[p++] = c->wide; break;)
/* n is structural: only Configuration Mode may change it. */
SETTER(fmi3SetUInt64, uint64_t,
    case VR_N: if (!c->configuring) return bad(c, "n set outside Configuration Mode");
        if (v[p] < 1 || v[p] > MAXN) return bad(c, "n out of range"); c->n = v[p++]; break;
    case VR_WIDE: c->wide = v[p++]; break;)
GETTER(fmi3GetUInt8, uint8_t, case VR_SMALL: v[p++] = (uint8_t)(c->count % 256); break; case VR_TINY: v[p++] = c->tiny; break;)
SETTER(fmi3SetUInt8, uint8_t, case VR_TINY: c->tiny = v[p++]; break;)
GETTER(fmi3GetBoolean, fmi3Boolean, case VR_ODD: v[p++] = (c->count % 2) == 1; break;)
SETTER(fmi3SetBoolean, fmi3Boolean, )
GETTER(fmi3GetString, fmi3String, case VR_NAME: v[p++] = c->label; break; case VR_LABEL: v[p++] = c->label; break;)
SETTER(fmi3SetString, fmi3String,
    case VR_NAME: strncpy(c->label, v[p++], sizeof c->label - 1); c->label[sizeof c->label - 1] = 0; break;)
