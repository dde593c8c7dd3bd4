/*
 * Tests of the handle's build check (src/arm.c, drivers/registry.c): a
 * caller compiled with another sizeof(pa10_t) (another
 * PA10_TRANSPORT_STORAGE) or another major version is refused at open and
 * attach with PA10_EABI, and nothing of its handle is written but the
 * magic; pa10_handle_size()/pa10_handle_align() give what the headers say.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include <pa10/pa10.h>

/* A handle as big as the library's, filled with a pattern, with room after it. */
typedef struct guarded {
    _Alignas(max_align_t) unsigned char bytes[sizeof(pa10_t) + 64];
} guarded_t;

static void fill(guarded_t *g)
{
    memset(g->bytes, 0xA5, sizeof g->bytes);
}

/* How many bytes of g from `from` on differ from the pattern. */
static size_t changed(const guarded_t *g, size_t from)
{
    size_t n = 0;
    for (size_t i = from; i < sizeof g->bytes; i++)
        n += g->bytes[i] != 0xA5;
    return n;
}

/* The sizeof(pa10_t) of a caller compiled with -DPA10_TRANSPORT_STORAGE=bytes. */
static size_t size_with_storage(size_t bytes)
{
    size_t al = _Alignof(pa10_t);
    return (offsetof(pa10_t, transport) + bytes + al - 1) / al * al;
}

static void test_size_and_align_match_the_headers(void **state)
{
    (void)state;
    assert_int_equal(pa10_handle_size(), sizeof(pa10_t));
    assert_int_equal(pa10_handle_align(), _Alignof(pa10_t));
    assert_true(pa10_handle_align() >= _Alignof(max_align_t));
    assert_int_equal(offsetof(pa10_t, transport) % _Alignof(max_align_t), 0);
    size_t size = 0;
    pa10_t arm;
    memset(&arm, 0, sizeof arm);
    unsigned char *st = pa10_transport_storage(&arm, &size);
    assert_int_equal(size, PA10_TRANSPORT_STORAGE);
    assert_int_equal((uintptr_t)st % _Alignof(max_align_t), 0);
    assert_int_equal(pa10_abi_check(PA10_VERSION_NUMBER, sizeof(pa10_t)), PA10_OK);
    assert_int_equal(pa10_version(), PA10_VERSION_NUMBER);
}

/* A caller built with the smallest storage against this library is refused. */
static void test_other_storage_refused_at_open(void **state)
{
    (void)state;
    const size_t small = size_with_storage(16);
    assert_true(small < sizeof(pa10_t));
    guarded_t g;
    fill(&g);
    pa10_t *arm = (pa10_t *)(void *)g.bytes;
    assert_int_equal(pa10_open_checked(arm, "sim:", NULL, PA10_VERSION_NUMBER, small),
                     PA10_EABI);
    /* only the magic was written (cleared); nothing beyond it */
    assert_int_equal(arm->magic, 0);
    assert_int_equal(changed(&g, sizeof arm->magic), 0);
    /* the handle reads as never opened, and closing it writes nothing */
    assert_int_equal(pa10_get_state(arm), PA10_STATE_CLOSED);
    assert_int_equal(pa10_cycle(arm), PA10_EINVAL);
    assert_int_equal(pa10_close(arm), 0);
    assert_int_equal(changed(&g, sizeof arm->magic), 0);

    /* a bigger handle (a build with more storage) is refused just the same */
    fill(&g);
    assert_int_equal(pa10_open_checked(arm, "sim:", NULL, PA10_VERSION_NUMBER,
                                       size_with_storage(PA10_TRANSPORT_STORAGE + 4096)),
                     PA10_EABI);
    assert_int_equal(changed(&g, sizeof arm->magic), 0);
}

static void test_other_major_refused_at_open(void **state)
{
    (void)state;
    guarded_t g;
    fill(&g);
    pa10_t *arm = (pa10_t *)(void *)g.bytes;
    unsigned next = (unsigned)(PA10_VERSION_MAJOR + 1) << 16;
    assert_int_equal(pa10_open_checked(arm, "sim:", NULL, next, sizeof(pa10_t)), PA10_EABI);
    assert_int_equal(changed(&g, sizeof arm->magic), 0);
    if (PA10_VERSION_MAJOR > 0) {
        unsigned prev = (unsigned)(PA10_VERSION_MAJOR - 1) << 16 | 0x0100u;
        assert_int_equal(pa10_open_checked(arm, "sim:", NULL, prev, sizeof(pa10_t)),
                         PA10_EABI);
    }
    /* another minor or patch of the same major is the same ABI */
    unsigned minor = (unsigned)PA10_VERSION_MAJOR << 16 | 0x0203u;
    assert_int_equal(pa10_abi_check(minor, sizeof(pa10_t)), PA10_OK);
    assert_int_equal(pa10_abi_check(next, sizeof(pa10_t)), PA10_EABI);
    assert_int_equal(pa10_abi_check(PA10_VERSION_NUMBER, sizeof(pa10_t) - 8), PA10_EABI);
}

static int never(void *st, const uint8_t *b, size_t n)
{
    (void)st, (void)b, (void)n;
    return PA10_EIO;
}

static int never_recv(void *st, uint8_t *b, size_t cap, uint64_t deadline)
{
    (void)st, (void)b, (void)cap, (void)deadline;
    return PA10_ETIMEDOUT;
}

static void nothing(void *st)
{
    (void)st;
}

static uint64_t clock_now(void *ctx)
{
    (void)ctx;
    return 1;
}

static int clock_sleep(void *ctx, uint64_t t)
{
    (void)ctx, (void)t;
    return 0;
}

static void test_other_size_refused_at_attach(void **state)
{
    (void)state;
    static const pa10_transport_ops_t ops = {.name = "none", .send = never,
                                             .recv = never_recv, .close = nothing};
    const pa10_clock_t clk = {clock_now, clock_sleep, NULL};
    guarded_t g;
    fill(&g);
    pa10_t *arm = (pa10_t *)(void *)g.bytes;
    assert_int_equal(pa10_attach_checked(arm, &ops, NULL, &clk, NULL, PA10_VERSION_NUMBER,
                                         size_with_storage(16)),
                     PA10_EABI);
    assert_int_equal(changed(&g, sizeof arm->magic), 0);
    /* the same call with the library's own size attaches */
    assert_int_equal(pa10_attach(arm, &ops, NULL, &clk, NULL), 0);
    assert_int_equal(pa10_get_state(arm), PA10_STATE_OPEN);
    assert_int_equal(pa10_close(arm), 0);
}

/* A foreign caller that only knows pa10_handle_size/align opens and drives an arm. */
static void test_foreign_caller_opens_with_the_runtime_size(void **state)
{
    (void)state;
    guarded_t g;
    memset(&g, 0, sizeof g);
    assert_true(pa10_handle_size() <= sizeof g.bytes);
    assert_int_equal((uintptr_t)g.bytes % pa10_handle_align(), 0);
    pa10_t *arm = (pa10_t *)(void *)g.bytes;
    assert_int_equal(pa10_open_checked(arm, "sim:", NULL, pa10_version(), pa10_handle_size()),
                     0);
    assert_int_equal(pa10_get_state(arm), PA10_STATE_OPEN);
    assert_int_equal(pa10_reset(arm), 0);
    assert_int_equal(pa10_get_state(arm), PA10_STATE_HOLD);
    assert_int_equal(pa10_end(arm), 0);
    assert_int_equal(pa10_close(arm), 0);
    /* nothing written past the handle */
    for (size_t i = pa10_handle_size(); i < sizeof g.bytes; i++)
        assert_int_equal(g.bytes[i], 0);
}

static void test_error_text(void **state)
{
    (void)state;
    assert_string_equal(pa10_errname(PA10_EABI), "PA10_EABI");
    assert_string_not_equal(pa10_strerror(PA10_EABI), "unknown error");
    assert_non_null(strstr(pa10_strerror(PA10_EABI), "libpa10"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_and_align_match_the_headers),
        cmocka_unit_test(test_other_storage_refused_at_open),
        cmocka_unit_test(test_other_major_refused_at_open),
        cmocka_unit_test(test_other_size_refused_at_attach),
        cmocka_unit_test(test_foreign_caller_opens_with_the_runtime_size),
        cmocka_unit_test(test_error_text),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
