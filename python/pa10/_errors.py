# SPDX-License-Identifier: BSD-2-Clause
"""The one exception class of the package, carrying libpa10's error."""
from ._pa10 import ffi, lib


class Error(Exception):
    """A libpa10 call (or a pa10ctl session) failed.

    Attributes: ``code`` (the negative ``pa10_err`` value), ``name`` (its
    enum name, e.g. ``"PA10_ESTATE"``), ``detail`` (``pa10_error_detail`` of
    the handle, or the session's text; may be ``""``), ``call`` (what failed).
    """

    def __init__(self, code, call="", detail=""):
        self.code = int(code)
        self.name = errname(self.code)
        self.call = call
        self.detail = detail
        msg = "%s: %s (%s)" % (call or "pa10", strerror(self.code), self.name)
        if detail:
            msg += ": " + detail
        super().__init__(msg)


def errname(code):
    """The enum name of a pa10_err code ("PA10_E?" when unknown)."""
    return ffi.string(lib.pa10_errname(int(code))).decode()


def strerror(code):
    """libpa10's sentence for an error code."""
    return ffi.string(lib.pa10_strerror(int(code))).decode()


def check(rc, call, handle=None):
    """Return rc when it is not negative; raise Error otherwise."""
    if rc >= 0:
        return rc
    detail = ""
    if handle is not None:
        detail = ffi.string(lib.pa10_error_detail(handle)).decode(errors="replace")
    raise Error(rc, call, detail)
