// Allocation trap for unit tests: lib/ must never allocate (STYLE.md). Linked with
// -Wl,--wrap=malloc etc., so any call from statically linked code lands here.
#include <stdio.h>
#include <stdlib.h>

void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);
void __wrap_free(void *p);

static void trap(const char *what)
{
    (void)fprintf(stderr, "heap trap: %s called from statically linked code\n", what);
    abort();
}

void *__wrap_malloc(size_t n)
{
    (void)n;
    trap("malloc");
    return NULL;
}

void *__wrap_calloc(size_t n, size_t m)
{
    (void)n;
    (void)m;
    trap("calloc");
    return NULL;
}

void *__wrap_realloc(void *p, size_t n)
{
    (void)p;
    (void)n;
    trap("realloc");
    return NULL;
}

void __wrap_free(void *p)
{
    // free(NULL) is harmless and some libc paths do it.
    if (p != NULL) {
        trap("free");
    }
}
