/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Helpers shared by the CMocka tests that drive an arm on sim: (test_arm.c,
 * test_supervision.c). Include after <cmocka.h> and <pa10/sim_link.h>.
 * Every helper fails the running test when a call it makes fails.
 */
#ifndef PA10_TESTS_ARM_HELPERS_H
#define PA10_TESTS_ARM_HELPERS_H

/* The simulated cabinet behind an arm opened on sim: (or fault:sim:). */
static inline pa10_sim_t *model(pa10_t *a)
{
    pa10_sim_t *m = pa10_sim_link_model(a);
    assert_non_null(m);
    return m;
}

static inline pa10_link_stats_t link_stats(const pa10_t *a)
{
    pa10_link_stats_t st;
    assert_int_equal(pa10_get_link_stats(a, &st), 0);
    return st;
}

/* n cycles, each of which must succeed. */
static inline void cycles(pa10_t *a, int n)
{
    for (int i = 0; i < n; i++)
        assert_int_equal(pa10_cycle(a), 0);
}

/* n cycles, writing `v` before each one (a streaming source). */
static inline void stream(pa10_t *a, const double v[7], int n)
{
    for (int i = 0; i < n; i++) {
        assert_int_equal(pa10_set_velocity(a, v), 0);
        assert_int_equal(pa10_cycle(a), 0);
    }
}

#endif
