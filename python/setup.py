# SPDX-License-Identifier: BSD-2-Clause
"""Build of the pa10 package: the cffi extension comes from pa10_build.py."""
from setuptools import setup

setup(cffi_modules=["pa10_build.py:ffibuilder"])
