/* Aliases: a gain with the alias variables Dymola and OpenModelica export (several variables
 * on one value reference; modelDescription.xml lists them, the binary only sees the vr).
 *
 *   Real vr 0  k   parameter, fixed, exact, start 2    alias gain.k  (local, calculated)
 *   Real vr 1  u   input, start 0                      alias gain.u  (local)
 *   Real vr 2  y   output, calculated: y = k u         alias gain.y  (local)
 *   Real vr 3  c   local constant 5                    alias c_alias (local constant 5)
 *   Real vr 4  k2  calculatedParameter: k2 = 2 k       alias gain.k2 (local, calculated)
 *   Integer vr 0  n  output, exact, start 0: the number of steps taken
 * Integer vr 0 is not an alias of Real vr 0: value references are per type. */
#include "../shell.h"

enum { K, U, Y, C, K2 }; /* Real */
enum { N };              /* Integer */

static void start(State *s) {
    s->r[K] = 2.0;
    s->r[U] = 0.0;
    s->r[C] = 5.0;
    s->i[N] = 0;
}

static void initialize(State *s) { (void)s; }

static void calculate(State *s) {
    s->r[Y] = s->r[K] * s->r[U];
    s->r[K2] = 2.0 * s->r[K];
}

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    (void)inst;
    (void)h;
    (void)no_set_prior;
    (void)reached;
    s->i[N] += 1;
    return fmi2OK;
}

const Model MODEL = {
    .real = {[K] = VAR | SET_INIT, [U] = VAR | SET_INIT | SET_STEP, [Y] = VAR, [C] = VAR,
             [K2] = VAR},
    .integer = {[N] = VAR | SET_INIT},
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
