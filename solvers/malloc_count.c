/*
 * Allocation counter for the test driver.
 *
 * The driver is linked with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free, so every
 * call to these functions from the objects of the static controller library (and from the
 * driver itself) lands here first. Calls made while pf_alloc_armed is non-zero, that is between
 * the end of pf_<name>_init() and the last pf_<name>_step(), are counted; the driver fails when
 * the count is not zero. Calls made inside the C library (stdio buffers) are not wrapped and
 * not counted: they are not the controller's.
 */
#include <stddef.h>

#include "malloc_count.h"

void *__real_malloc(size_t size);
void *__real_calloc(size_t count, size_t size);
void *__real_realloc(void *ptr, size_t size);
void __real_free(void *ptr);

int pf_alloc_armed = 0;
long pf_alloc_calls = 0;
long pf_alloc_calls_armed = 0;

static void pf_count(void)
{
    pf_alloc_calls++;
    if (pf_alloc_armed) {
        pf_alloc_calls_armed++;
    }
}

void *__wrap_malloc(size_t size)
{
    pf_count();
    return __real_malloc(size);
}

void *__wrap_calloc(size_t count, size_t size)
{
    pf_count();
    return __real_calloc(count, size);
}

void *__wrap_realloc(void *ptr, size_t size)
{
    pf_count();
    return __real_realloc(ptr, size);
}

void __wrap_free(void *ptr)
{
    pf_count();
    __real_free(ptr);
}
