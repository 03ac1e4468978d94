/**
 * @file starcal_port.h
 * @brief The only platform interface lib/ depends on.
 *
 * A port provides `starcal_port_assert_fail()`. The trace hook is compiled out unless
 * `STARCAL_ENABLE_TRACE` is defined, in which case the port also provides
 * `starcal_port_trace()`. Nothing else is needed by the library.
 */
#ifndef STARCAL_PORT_H
#define STARCAL_PORT_H

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Called when an internal invariant of the library is violated (a bug, never bad
 * input: bad input gets a status code). The port decides: log and reset, trap, or in
 * tests record the call. If it returns, the library returns from the failing function
 * with STARCAL_ERR_STATE where it can.
 * @param file source file name (static string), @param line line number,
 * @param expr the failed expression as text (static string).
 */
void starcal_port_assert_fail(const char *file, int line, const char *expr);

#ifdef STARCAL_ENABLE_TRACE
/** @brief Optional trace of an event id and a value; only with STARCAL_ENABLE_TRACE. */
void starcal_port_trace(int event, double value);
#define STARCAL_TRACE(ev, val) starcal_port_trace((ev), (val))
#else
#define STARCAL_TRACE(ev, val) ((void)0)
#endif

/** Internal-invariant check routed through the port hook. */
#define STARCAL_ASSERT(expr) \
    ((expr) ? (void)0 : starcal_port_assert_fail(__FILE__, __LINE__, #expr))

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_PORT_H */
