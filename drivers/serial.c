/* libpa10 `serial:` transport (see <pa10/serial.h>). Skeleton. */
#include <pa10/serial.h>

#include "internal.h"

int pa10_serial_open(pa10_t *arm, void *storage, size_t size, const char *rest,
                     const pa10_transport_ops_t **ops)
{
    (void)storage;
    (void)size;
    (void)rest;
    (void)ops;
    pa10_uri_error(arm, "not implemented yet", NULL, "serial");
    return PA10_ENOTSUP;
}
