# SPDX-License-Identifier: BSD-2-Clause
"""The binding follows the installed headers: nothing declared by hand can drift."""
import os
import re
import subprocess

import pa10


def installed_functions():
    inc = subprocess.check_output(["pkg-config", "--variable=includedir", "libpa10"],
                                  text=True).strip()
    names = set()
    for h in ("pa10.h", "sim.h", "sim_link.h", "error.h", "joints.h", "limits.h", "proto.h"):
        with open(os.path.join(inc, "pa10", h)) as f:
            names |= set(re.findall(r"PA10_API[^;(]*?\b(pa10_\w+)\s*\(", f.read()))
    return names


def test_every_public_function_is_bound():
    names = installed_functions()
    assert len(names) > 40
    missing = [n for n in sorted(names) if not hasattr(pa10.lib, n)]
    assert not missing


def test_handle_size_is_the_headers():
    # the handle is allocated by cffi from the compiled headers' sizeof
    assert pa10.ffi.sizeof("pa10_t") > pa10.ffi.sizeof("pa10_sim_t")
    assert pa10.lib.PA10_AXES == 7
