/* The FMI 2.0 logger callback the drape master gives every FMU.
 *
 * fmi2CallbackLogger is C-variadic: the message is a printf format and the FMU may pass
 * arguments. Stable Rust cannot define a variadic function, so this file formats the message
 * with vsnprintf and hands the finished text to a Rust sink.
 * There is no global state: the sink and its data travel in componentEnvironment, which
 * points to a drape_log_env owned by the instance for its whole life. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*drape_log_sink)(void *data, const char *instance, int status,
                               const char *category, const char *message);

typedef struct {
    drape_log_sink sink;
    void *data;
} drape_log_env;

void drape_fmi2_logger(void *env, const char *instance, int status, const char *category,
                       const char *format, ...) {
    drape_log_env *e = (drape_log_env *)env;
    char small[1024];
    va_list ap;
    int n;
    if (e == NULL || e->sink == NULL) return;
    if (format == NULL) {
        e->sink(e->data, instance, status, category, "<NULL message>");
        return;
    }
    va_start(ap, format);
    n = vsnprintf(small, sizeof small, format, ap);
    va_end(ap);
    if (n < 0) {
        /* Not a valid format: pass the raw text rather than nothing. */
        e->sink(e->data, instance, status, category, format);
        return;
    }
    if ((size_t)n < sizeof small) {
        e->sink(e->data, instance, status, category, small);
        return;
    }
    {
        size_t len = (size_t)n + 1;
        char *big = (char *)malloc(len);
        if (big == NULL) {
            e->sink(e->data, instance, status, category, small); /* truncated */
            return;
        }
        va_start(ap, format);
        vsnprintf(big, len, format, ap);
        va_end(ap);
        e->sink(e->data, instance, status, category, big);
        free(big);
    }
}

/* Test hook: calls the logger exactly as an FMU would, with printf arguments. */
void drape_test_call_logger(void *env, const char *fmt_with_d_and_s, int d, const char *s) {
    drape_fmi2_logger(env, "test", 3, "logStatusError", fmt_with_d_and_s, d, s);
}
