/* Source: y = amplitude sin(t), no inputs; y is calculated, also at t_0 (amplitude sin(t_0)),
 * so a downstream FMU initialized from it sees a value that is not a start value.
 *
 *   Real vr 0  amplitude  parameter, start 2
 *   Real vr 1  y          output, calculated */
#include <math.h>

#include "../shell.h"

enum { AMPLITUDE, Y }; /* Real */

static void start(State *s) { s->r[AMPLITUDE] = 2.0; }

static void initialize(State *s) { (void)s; }

static void calculate(State *s) { s->r[Y] = s->r[AMPLITUDE] * sin(s->time); }

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    (void)inst;
    (void)s;
    (void)h;
    (void)no_set_prior;
    (void)reached;
    return fmi2OK; /* the shell moves the time to *reached; y follows from it */
}

const Model MODEL = {
    .real = {[AMPLITUDE] = VAR | SET_INIT, [Y] = VAR},
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
