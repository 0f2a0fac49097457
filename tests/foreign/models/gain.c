/* Gain: y = k u + b, direct feedthrough, for loops and unit tests; and y_km = u_km in km.
 *
 *   Real vr 0  u     input, start 0, unit m
 *   Real vr 1  k     parameter, start 0.5
 *   Real vr 2  b     parameter, start 1, unit m
 *   Real vr 3  y     output, calculated: y = k u + b, unit m
 *   Real vr 4  u_km  input, start 0, unit km
 *   Real vr 5  y_km  output, calculated: y_km = u_km, unit km */
#include "../shell.h"

enum { U, K, B, Y, U_KM, Y_KM }; /* Real */

static void start(State *s) {
    s->r[U] = 0.0;
    s->r[K] = 0.5;
    s->r[B] = 1.0;
    s->r[U_KM] = 0.0;
}

static void initialize(State *s) { (void)s; }

static void calculate(State *s) {
    s->r[Y] = s->r[K] * s->r[U] + s->r[B];
    s->r[Y_KM] = s->r[U_KM];
}

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    (void)inst;
    (void)s;
    (void)h;
    (void)no_set_prior;
    (void)reached;
    return fmi2OK;
}

const Model MODEL = {
    .real = {[U] = VAR | SET_INIT | SET_STEP, [K] = VAR | SET_INIT, [B] = VAR | SET_INIT,
             [Y] = VAR, [U_KM] = VAR | SET_INIT | SET_STEP, [Y_KM] = VAR},
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
