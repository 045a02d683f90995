/* The FMI 2.0 logger callback is variadic, which stable Rust cannot define: this shim formats
 * the message with vsnprintf and hands the finished string to a Rust sink. */
#include <stdarg.h>
#include <stdio.h>

typedef void (*esaa_sink_fn)(void *ctx, int status, const char *category, const char *message);

typedef struct {
    esaa_sink_fn sink;
    void *ctx;
} esaa_log_env;

void esaa_fmi2_logger(void *env, const char *instance, int status, const char *category,
                      const char *fmt, ...) {
    char message[4096];
    va_list args;
    (void)instance;
    va_start(args, fmt);
    vsnprintf(message, sizeof message, fmt ? fmt : "", args);
    va_end(args);
    const esaa_log_env *e = (const esaa_log_env *)env;
    if (e && e->sink) {
        e->sink(e->ctx, status, category ? category : "", message);
    }
}
