/*
 * Timing driver of a generated controller library.
 *
 *   timing INPUT REPEATS
 *
 * INPUT as for the test driver (one step per line: PF_NX state values, PF_NREF reference
 * values). The whole sequence is run REPEATS times, each time from pf_<name>_reset(), and every
 * pf_<name>_step() call is timed twice: wall time (CLOCK_MONOTONIC) and the CPU time of the
 * calling thread (CLOCK_THREAD_CPUTIME_ID, which leaves out the time the thread was preempted:
 * the number that carries over to a dedicated flight computer when the host is shared). Prints
 * one line of JSON: the number of timed steps and the median, 99th percentile and largest step
 * time in microseconds, wall and CPU. This host tool allocates its buffers with malloc; the
 * library does not.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "pf_controller.h"

static double us(const struct timespec *t0, const struct timespec *t1)
{
    return 1e6 * (double)(t1->tv_sec - t0->tv_sec) + 1e-3 * (double)(t1->tv_nsec - t0->tv_nsec);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a;
    double y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    const int n = PF_NX + PF_NREF;
    double *rows = NULL;
    double *times;
    double *cpu;
    double u[PF_NU];
    PF_INFO info;
    long count = 0;
    long cap = 0;
    long reps;
    long r;
    long k;
    long total;
    double v;
    FILE *in;
    struct timespec t0;
    struct timespec t1;
    struct timespec c0;
    struct timespec c1;
    long i99;

    if (argc != 3 || (reps = strtol(argv[2], NULL, 10)) < 1) {
        fprintf(stderr, "usage: %s INPUT REPEATS\n", argv[0]);
        return 2;
    }
    in = fopen(argv[1], "r");
    if (in == NULL) {
        fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[1]);
        return 2;
    }
    while (fscanf(in, "%lf", &v) == 1) {
        if (count == cap) {
            cap = cap ? 2 * cap : 1024;
            rows = realloc(rows, (size_t)cap * sizeof(double));
            if (rows == NULL) {
                return 5;
            }
        }
        rows[count++] = v;
    }
    fclose(in);
    if (count == 0 || count % n != 0) {
        fprintf(stderr, "%s: expected rows of %d numbers, got %ld numbers\n", argv[0], n, count);
        return 2;
    }
    count /= n;
    total = count * reps;
    times = malloc((size_t)total * sizeof(double));
    cpu = malloc((size_t)total * sizeof(double));
    if (times == NULL || cpu == NULL || PF_INIT() != 0) {
        return 4;
    }
    for (r = 0; r < reps; r++) {
        PF_RESET();
        for (k = 0; k < count; k++) {
            clock_gettime(CLOCK_MONOTONIC, &t0);
            clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
            PF_STEP(rows + k * n, rows + k * n + PF_NX, u, &info);
            clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
            clock_gettime(CLOCK_MONOTONIC, &t1);
            times[r * count + k] = us(&t0, &t1);
            cpu[r * count + k] = us(&c0, &c1);
        }
    }
    qsort(times, (size_t)total, sizeof(double), cmp_double);
    qsort(cpu, (size_t)total, sizeof(double), cmp_double);
    i99 = (long)(0.99 * (double)(total - 1));
    printf("{\"steps\": %ld, \"median_us\": %.3f, \"p99_us\": %.3f, \"max_us\": %.3f, "
           "\"cpu_median_us\": %.3f, \"cpu_p99_us\": %.3f, \"cpu_max_us\": %.3f}\n", total,
           times[total / 2], times[i99], times[total - 1], cpu[total / 2], cpu[i99],
           cpu[total - 1]);
    free(times);
    free(cpu);
    free(rows);
    return 0;
}
