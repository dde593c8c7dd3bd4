/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * What the link drivers find and the library never prints, as text for the
 * tools (pa10ctl and pa10-sim) to print their own way. Header only: each
 * program has its own copy.
 */
#ifndef PA10_TOOLS_LINK_WARNINGS_H
#define PA10_TOOLS_LINK_WARNINGS_H

#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include <pa10/arcnet.h>
#include <pa10/pa10.h>

static inline void pa10_tool_arc_cap_text(char *buf, size_t cap)
{
    snprintf(buf, cap,
             "arc_cap is loaded (/proc/modules): the kernel hands it the ARCNET frames whose first "
             "byte is 1..8, so PA10 sequence numbers 1..8 never arrive; unload it (modprobe -r "
             "arc-cap; docs/hardware.md)");
}

/** The open handle's link warns (arcnet: with arc_cap loaded): true and the text in buf. */
static inline bool pa10_tool_link_warning(pa10_t *arm, char *buf, size_t cap)
{
    pa10_arcnet_info_t in;
    if (pa10_arcnet_get_info(arm, &in) != PA10_OK || !in.arc_cap_loaded)
        return false;
    pa10_tool_arc_cap_text(buf, cap);
    return true;
}

/** The same for a device URI not opened (an arcnet: layer in it): true and the text in buf. */
static inline bool pa10_tool_uri_warning(const char *uri, char *buf, size_t cap)
{
    if (!uri || !strstr(uri, "arcnet:") || !pa10_arcnet_arc_cap_loaded())
        return false;
    pa10_tool_arc_cap_text(buf, cap);
    return true;
}

#endif
