/* Allocation counter of the test driver (see malloc_count.c). */
#ifndef PF_MALLOC_COUNT_H
#define PF_MALLOC_COUNT_H

extern int pf_alloc_armed;         /* non-zero: count calls in pf_alloc_calls_armed */
extern long pf_alloc_calls;        /* every malloc/calloc/realloc/free seen */
extern long pf_alloc_calls_armed;  /* the calls made while armed (after init) */

#endif
