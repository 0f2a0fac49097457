/* The model of NoInitialUnknowns and EmptyInitialUnknowns (the two differ only in their
 * modelDescription.xml: no <InitialUnknowns> element at all, or an empty one, where FMI 2.0
 * section 2.2.8 requires y to be listed; their Outputs carry no dependencies attributes).
 *
 *   Real vr 0  u  input, start 0
 *   Real vr 1  b  parameter, start 1
 *   Real vr 2  y  output, calculated: y = 3 u + b (so its initial value depends on the input)
 *   Real vr 3  s  output, exact, start 0: s' = u, advanced exactly with u held over a step */
#include "../shell.h"

enum { U, B, Y, S }; /* Real */

static void start(State *s) {
    s->r[U] = 0.0;
    s->r[B] = 1.0;
    s->r[S] = 0.0;
}

static void initialize(State *s) { (void)s; }

static void calculate(State *s) { s->r[Y] = 3.0 * s->r[U] + s->r[B]; }

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    (void)inst;
    (void)no_set_prior;
    (void)reached;
    s->r[S] += h * s->r[U];
    return fmi2OK;
}

const Model MODEL = {
    .real = {[U] = VAR | SET_INIT | SET_STEP, [B] = VAR | SET_INIT, [Y] = VAR,
             [S] = VAR | SET_INIT},
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
