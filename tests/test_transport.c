/* Tests of libpa10 (transport): skeleton, filled in shortly. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pa10/pa10.h>

static void test_placeholder(void **state)
{
    (void)state;
    pa10_options_t o;
    assert_int_equal(pa10_options_default(&o), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_placeholder),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
