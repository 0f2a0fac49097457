/* The contract between the shared FMI 2.0 Co-Simulation shell (shell.c) and one model
 * (models/<model>.c). The shell implements every FMI 2.0 CS function, the state machine, the
 * value-reference checks and logging; the model gives its variables (one flag byte per value
 * reference and type), its start values, its calculated variables and its step.
 *
 * Everything an instance changes lives in its own `State` (no mutable globals), so instances
 * are independent and an FMU state is a plain copy of it. */
#ifndef DRAPE_FOREIGN_SHELL_H
#define DRAPE_FOREIGN_SHELL_H

#include "fmi2.h"

#define MAX_VARS 8 /* value references 0 .. MAX_VARS-1 per type */

/* Flags of one value reference (0: no such variable). */
#define VAR 1u      /* the value reference exists */
#define SET_INIT 2u /* settable before and in initialization mode (inputs, initial exact/approx) */
#define SET_STEP 4u /* settable while stepping (inputs, tunable parameters) */

typedef enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED } Phase;

typedef struct {
    Phase phase;
    fmi2Real time;                 /* the time the FMU has reached */
    fmi2Real last_successful_time; /* fmi2GetRealStatus(fmi2LastSuccessfulTime) */
    fmi2Boolean terminated;        /* fmi2GetBooleanStatus(fmi2Terminated) */
    fmi2Real r[MAX_VARS];          /* Real values by value reference */
    fmi2Integer i[MAX_VARS];       /* Integer values by value reference */
    fmi2Boolean b[MAX_VARS];       /* Boolean values by value reference */
    fmi2Real aux[MAX_VARS];        /* the model's own bookkeeping, not visible to the master */
} State;

struct Instance;

typedef struct {
    unsigned char real[MAX_VARS], integer[MAX_VARS], boolean[MAX_VARS]; /* flags per vr */
    int can_get_and_set_state; /* must match canGetAndSetFMUstate in modelDescription.xml */
    /* start values; called by fmi2Instantiate and fmi2Reset (time is 0 then) */
    void (*start)(State *);
    /* called by fmi2ExitInitializationMode, after the master's last values are set */
    void (*initialize)(State *);
    /* recompute the calculated variables from the others (before every get) */
    void (*calculate)(State *);
    /* one communication step from s->time = t over h with the inputs in s; *reached is t + h
     * on entry and may be moved back (it becomes s->time and the last successful time) */
    fmi2Status (*step)(struct Instance *, State *, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached);
} Model;

extern const Model MODEL;

/* Log through the master's logger (errors and warnings always, the rest only with debug
 * logging on); printf-style format. */
void shell_log(struct Instance *, fmi2Status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

#endif
