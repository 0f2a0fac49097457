/* Types: one variable of each FMI 2.0 type in, passed through, and one of each as a source,
 * so that one instance can drive another through SSP connection transformations.
 *
 *   Real    vr 0  r_in   input, start 0, unit m
 *   Real    vr 1  r_out  output, calculated: r_out = r_in, unit m
 *   Real    vr 2  r_src  output, calculated: r_src = time, unit km
 *   Boolean vr 0  b_in   input, start false
 *   Boolean vr 1  b_out  output, calculated: b_out = b_in
 *   Boolean vr 2  b_src  output, calculated: b_src = n is odd
 *   Integer vr 0  i_in   input, start 0
 *   Integer vr 1  i_out  output, calculated: i_out = i_in
 *   Integer vr 2  i_src  output, calculated: i_src = n mod 4
 *   Enumeration Mode (slow = 1, fast = 2, stop = 3), through the Integer functions:
 *   Integer vr 3  e_in   input, start 1 (slow)
 *   Integer vr 4  e_out  output, calculated: e_out = e_in
 *   Integer vr 5  e_src  output, calculated: e_src = 1 + n mod 3 (slow, fast, stop, slow, ...)
 *
 * n is the number of communication steps taken since initialization (0 at the start time).
 * The outputs are recomputed from the inputs before every get (direct feedthrough), also in
 * initialization mode. */
#include "../shell.h"

enum { R_IN, R_OUT, R_SRC };                     /* Real */
enum { B_IN, B_OUT, B_SRC };                     /* Boolean */
enum { I_IN, I_OUT, I_SRC, E_IN, E_OUT, E_SRC }; /* Integer (and Enumeration) */
enum { STEPS };                                  /* aux: n, the steps taken */

#define IN_FLAGS (VAR | SET_INIT | SET_STEP)

static void start(State *s) {
    s->r[R_IN] = 0.0;
    s->b[B_IN] = fmi2False;
    s->i[I_IN] = 0;
    s->i[E_IN] = 1;
    s->aux[STEPS] = 0.0;
}

static void initialize(State *s) { (void)s; }

static void calculate(State *s) {
    long n = (long)s->aux[STEPS];
    s->r[R_OUT] = s->r[R_IN];
    s->r[R_SRC] = s->time;
    s->b[B_OUT] = s->b[B_IN];
    s->b[B_SRC] = n % 2 == 1 ? fmi2True : fmi2False;
    s->i[I_OUT] = s->i[I_IN];
    s->i[I_SRC] = (fmi2Integer)(n % 4);
    s->i[E_OUT] = s->i[E_IN];
    s->i[E_SRC] = (fmi2Integer)(1 + n % 3);
}

static fmi2Status step(struct Instance *inst, State *s, fmi2Real h, fmi2Boolean no_set_prior,
                       fmi2Real *reached) {
    (void)inst;
    (void)h;
    (void)no_set_prior;
    (void)reached;
    s->aux[STEPS] += 1.0;
    return fmi2OK;
}

const Model MODEL = {
    .real = {[R_IN] = IN_FLAGS, [R_OUT] = VAR, [R_SRC] = VAR},
    .boolean = {[B_IN] = IN_FLAGS, [B_OUT] = VAR, [B_SRC] = VAR},
    .integer = {[I_IN] = IN_FLAGS, [I_OUT] = VAR, [I_SRC] = VAR, [E_IN] = IN_FLAGS,
                [E_OUT] = VAR, [E_SRC] = VAR},
    .start = start,
    .initialize = initialize,
    .calculate = calculate,
    .step = step,
};
