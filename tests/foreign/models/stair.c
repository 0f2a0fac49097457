/* Stair: like the Modelica Reference-FMU Stair, a counter that counts the whole seconds and
 * ends the simulation itself when it reaches 10.
 *
 *   Integer vr 0  counter  output, exact, start 1
 *
 * fmi2DoStep(t, h) handles the events at the whole seconds in (t, t + h] in order (an event
 * within 1e-9 of t + h, relative, counts as inside: masters compute t + h in floating point):
 * counter += 1 at each. When counter reaches 10 (the event at t = 9 for a start at 0) the FMU
 * requests termination: it stops at that event time, which becomes the time it reached and
 * its fmi2LastSuccessfulTime, answers fmi2GetBooleanStatus(fmi2Terminated) with fmi2True, and
 * fmi2DoStep returns fmi2Discard (also when the event is the step's end). Getting values stays
 * allowed afterwards (state stepFailed); another fmi2DoStep is an error.
 * canHandleVariableCommunicationStepSize is true. */
#include <math.h>

#include "../shell.h"

enum { COUNTER };    /* Integer */
enum { NEXT_EVENT }; /* aux: the next whole second to handle */

#define LAST 10

static void start(State *s) { s->i[COUNTER] = 1; }

static void initialize(State *s) { s->aux[NEXT_EVENT] = floor(s->time) + 1.0; }

static void calculate(State *s) { (void)s; }

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    double end = *reached;
    (void)h;
    (void)no_set_prior;
    while (s->aux[NEXT_EVENT] <= end + 1e-9 * fmax(1.0, fabs(end))) {
        double te = s->aux[NEXT_EVENT];
        s->aux[NEXT_EVENT] += 1.0;
        s->i[COUNTER] += 1;
        shell_log(inst, fmi2OK, "logEvents", "event at t = %.17g: counter = %d", te,
                  s->i[COUNTER]);
        if (s->i[COUNTER] >= LAST) {
            s->terminated = fmi2True;
            *reached = te;
            shell_log(inst, fmi2Discard, "logStatusDiscard",
                      "counter reached %d at t = %.17g: terminating the simulation", LAST, te);
            return fmi2Discard;
        }
    }
    return fmi2OK;
}

const Model MODEL = {
    .integer = {[COUNTER] = VAR | SET_INIT},
    .can_get_and_set_state = 1,
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
