/* SPDX-License-Identifier: BSD-2-Clause */
/* libpa10: error strings and version. */
#include <pa10/error.h>
#include <pa10/version.h>

#include <stddef.h>

struct err_entry {
    int code;
    const char *name;
    const char *text;
};

static const struct err_entry errors[] = {
    {PA10_OK, "PA10_OK", "success"},
    {PA10_EINVAL, "PA10_EINVAL", "invalid argument"},
    {PA10_ESTATE, "PA10_ESTATE", "call not allowed in the current state"},
    {PA10_ESHORT, "PA10_ESHORT", "message too short"},
    {PA10_ELONG, "PA10_ELONG", "message too long"},
    {PA10_ECMD, "PA10_ECMD", "wrong or unknown command character"},
    {PA10_ESEQ, "PA10_ESEQ", "sequence number not echoed"},
    {PA10_ECOUNT, "PA10_ECOUNT", "ARCNET page COUNT inconsistent"},
    {PA10_ENOSPC, "PA10_ENOSPC", "output buffer too small"},
    {PA10_ERANGE, "PA10_ERANGE", "value out of range"},
    {PA10_ENONFINITE, "PA10_ENONFINITE", "value is NaN or infinite"},
    {PA10_ETIMEDOUT, "PA10_ETIMEDOUT", "no reply before the deadline"},
    {PA10_ELINK, "PA10_ELINK", "link to the servo driver lost"},
    {PA10_EFAULT, "PA10_EFAULT", "arm is in FAULT (reset to recover)"},
    {PA10_EIO, "PA10_EIO", "operating-system I/O error"},
    {PA10_ENOTSUP, "PA10_ENOTSUP", "not supported by this transport"},
    {PA10_EURI, "PA10_EURI", "malformed URI, unknown scheme or option"},
    {PA10_EBUSY, "PA10_EBUSY", "device already in use"},
    {PA10_EPROTO, "PA10_EPROTO", "malformed frame"},
    {PA10_ERATE, "PA10_ERATE", "cycle rate not possible on this link"},
    {PA10_ECONFIRM, "PA10_ECONFIRM", "dangerous operation needs explicit confirmation"},
    {PA10_ECLOSED, "PA10_ECLOSED", "link closed by the peer"},
    {PA10_ECANCELED, "PA10_ECANCELED", "stopped by the callback"},
    {PA10_ECONFIG, "PA10_ECONFIG", "configuration error"},
    {PA10_ELENGTH, "PA10_ELENGTH", "payload length invalid for its command"},
    {PA10_EABI, "PA10_EABI",
     "program built against another libpa10 (handle size or major version): rebuild it"},
};

static const struct err_entry *find(int err)
{
    for (size_t i = 0; i < sizeof errors / sizeof errors[0]; i++)
        if (errors[i].code == err)
            return &errors[i];
    return NULL;
}

const char *pa10_strerror(int err)
{
    const struct err_entry *e = find(err);
    return e ? e->text : "unknown error";
}

const char *pa10_errname(int err)
{
    const struct err_entry *e = find(err);
    return e ? e->name : "PA10_E?";
}

unsigned pa10_version(void)
{
    return PA10_VERSION_NUMBER;
}

const char *pa10_version_string(void)
{
    return PA10_VERSION_STRING;
}
