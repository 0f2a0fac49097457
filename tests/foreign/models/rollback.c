/* Rollback: a first-order lag x' = u - x whose answer depends on the master's
 * noSetFMUStatePriorToCurrentPoint, as in FMUs that must stay able to roll back.
 *
 *   Real    u    vr 0  input, start 1
 *   Real    x    vr 1  output, initial exact, start 0
 *   Integer kept vr 0  output: how many states it keeps for a rollback
 *
 * fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint):
 *   fmi2True:  the master promises never to set a state before t + h: the history is dropped
 *              (kept = 0) and x is advanced exactly, x = u + (x - u) exp(-h) (u held);
 *   fmi2False: the master may roll back: one more history entry (kept += 1), and x is advanced
 *              by one explicit Euler step, x += h (u - x), the cheap update such FMUs keep
 *              while they must be able to restore earlier states.
 * So a master that passes fmi2False gets other numbers without any error or warning: the
 * results are only those of fmpy's simulate_fmu (which passes fmi2True) when it passes fmi2True.
 */
#include <math.h>

#include "../shell.h"

enum { U, X };  /* Real */
enum { KEPT };  /* Integer */

static void start(State *s) {
    s->r[U] = 1.0;
    s->r[X] = 0.0;
    s->i[KEPT] = 0;
}

static void initialize(State *s) { (void)s; }

static void calculate(State *s) { (void)s; }

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    double u = s->r[U], x = s->r[X];
    (void)reached;
    if (no_set_prior) {
        s->i[KEPT] = 0;
        s->r[X] = u + (x - u) * exp(-h);
    } else {
        s->i[KEPT] += 1;
        s->r[X] = x + h * (u - x);
        shell_log(inst, fmi2OK, "logEvents", "noSetFMUStatePriorToCurrentPoint = false: "
                  "explicit Euler, %d states kept", s->i[KEPT]);
    }
    return fmi2OK;
}

const Model MODEL = {
    .real = {[U] = VAR | SET_INIT | SET_STEP, [X] = VAR | SET_INIT},
    .integer = {[KEPT] = VAR | SET_INIT},
    .can_get_and_set_state = 1,
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
