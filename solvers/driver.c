/*
 * Test driver of a generated controller library.
 *
 *   driver INPUT OUTPUT
 *
 * INPUT is text, one step per line: PF_NX state values, then PF_NREF reference values (the
 * layouts of pf_<name>.h), separated by white space. A line holding only the word "reset"
 * calls pf_<name>_reset(). OUTPUT gets one line per step: PF_NU commands, then the status,
 * fallback, iterations, cost, primal and dual residual and SQP iterations of pf_<name>_info,
 * numbers printed with 17 significant digits (they read back bit for bit).
 *
 * The driver counts calls to malloc, calloc, realloc and free after pf_<name>_init() returned
 * (see malloc_count.c) and exits with code 3 when there was any; it prints the counts as one
 * line of JSON on standard error.
 */
#include <stdio.h>
#include <string.h>

#include "malloc_count.h"
#include "pf_controller.h"

/* Read one line of numbers into v[0 .. n-1]; 1: read, 0: end of file, -1: "reset", -2: bad */
static int read_row(FILE *in, double *v, int n)
{
    char word[64];
    int i;
    if (fscanf(in, " %63s", word) != 1) {
        return 0;
    }
    if (strcmp(word, "reset") == 0) {
        return -1;
    }
    if (sscanf(word, "%lf", &v[0]) != 1) {
        return -2;
    }
    for (i = 1; i < n; i++) {
        if (fscanf(in, "%lf", &v[i]) != 1) {
            return -2;
        }
    }
    return 1;
}

int main(int argc, char **argv)
{
    static double row[PF_NX + PF_NREF];
    double u[PF_NU];
    PF_INFO info;
    FILE *in;
    FILE *out;
    long steps = 0;
    int i;
    int rc;

    if (argc != 3) {
        fprintf(stderr, "usage: %s INPUT OUTPUT\n", argv[0]);
        return 2;
    }
    in = fopen(argv[1], "r");
    if (in == NULL) {
        fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[1]);
        return 2;
    }
    out = fopen(argv[2], "w");
    if (out == NULL) {
        fprintf(stderr, "%s: cannot write %s\n", argv[0], argv[2]);
        fclose(in);
        return 2;
    }
    if (PF_INIT() != 0) {
        fprintf(stderr, "%s: init failed\n", argv[0]);
        return 4;
    }
    pf_alloc_armed = 1;
    while ((rc = read_row(in, row, PF_NX + PF_NREF)) != 0) {
        if (rc == -2) {
            fprintf(stderr, "%s: line %ld: expected %d numbers\n", argv[0], steps + 1,
                    PF_NX + PF_NREF);
            return 2;
        }
        if (rc == -1) {
            PF_RESET();
            continue;
        }
        PF_STEP(row, row + PF_NX, u, &info);
        for (i = 0; i < PF_NU; i++) {
            fprintf(out, "%.17g ", u[i]);
        }
        fprintf(out, "%d %d %d %.17g %.17g %.17g %d\n", info.status, info.fallback,
                info.iterations, info.cost, info.primal_residual, info.dual_residual,
                info.sqp_iterations);
        steps++;
    }
    pf_alloc_armed = 0;
    fclose(in);
    fclose(out);
    fprintf(stderr, "{\"steps\": %ld, \"alloc_calls_total\": %ld, "
            "\"alloc_calls_after_init\": %ld}\n", steps, pf_alloc_calls, pf_alloc_calls_armed);
    return pf_alloc_calls_armed == 0 ? 0 : 3;
}
