/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * The original component's set_flg sequence on the built-in simulator:
 * reset, init, on, then stream a slow S1 velocity while the sequence
 *   set_flg(1); 1 ms; off; init; on; 1 ms; set_flg(0)
 * runs, printing the `th` port (the seven joint angles, rad) as it goes.
 *
 * Build: cc set_flg.c $(pkg-config --cflags --libs libpa10)
 */
#include <stdio.h>

#include <pa10/pa10.h>

static int check(const char *what, int rc, pa10_t *arm)
{
    if (rc)
        fprintf(stderr, "set_flg: %s: %s %s\n", what, pa10_strerror(rc), pa10_error_detail(arm));
    return rc;
}

static void print_th(const char *label, pa10_t *arm)
{
    double th[7];
    pa10_feedback_t fb;
    pa10_get_angles(arm, th);
    pa10_get_feedback(arm, &fb);
    printf("%-12s t=%7.3f s  th =", label, (double)fb.time_ns * 1e-9);
    for (int i = 0; i < 7; i++)
        printf(" %8.4f", th[i]);
    printf("\n");
}

/* Stream `v` on S1 for `ms` cycles (1 kHz: one cycle per millisecond). */
static int stream(pa10_t *arm, double v, int ms)
{
    double vel[7] = {v, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < ms; i++) {
        int rc = pa10_set_velocity(arm, vel);
        if (!rc)
            rc = pa10_cycle(arm);
        if (rc)
            return rc;
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *uri = argc > 1 ? argv[1] : "sim:";
    pa10_t arm;
    if (check("open", pa10_open(&arm, uri), &arm))
        return 1;
    int rc = check("init", pa10_init(&arm), &arm);
    print_th("init", &arm);
    if (!rc)
        rc = check("on", pa10_on(&arm), &arm);
    if (!rc)
        rc = check("stream", stream(&arm, 0.2, 500), &arm);
    print_th("streaming", &arm);

    /* The specification's sequence, exactly as written. */
    if (!rc)
        rc = check("set_flg(1)", pa10_set_flg(&arm, 1), &arm);
    if (!rc)
        rc = check("1 ms", stream(&arm, 0.2, 1), &arm);
    if (!rc)
        rc = check("off", pa10_off(&arm), &arm);
    print_th("off", &arm);
    if (!rc)
        rc = check("init", pa10_init(&arm), &arm);
    print_th("init", &arm);
    if (!rc)
        rc = check("on", pa10_on(&arm), &arm);
    if (!rc)
        rc = check("1 ms", stream(&arm, 0.2, 1), &arm);
    if (!rc)
        rc = check("set_flg(0)", pa10_set_flg(&arm, 0), &arm);

    if (!rc)
        rc = check("stream", stream(&arm, 0.2, 500), &arm);
    print_th("resumed", &arm);
    int erc = check("end", pa10_end(&arm), &arm);
    pa10_close(&arm);
    return rc || erc ? 1 : 0;
}
