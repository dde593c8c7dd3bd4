#!/usr/bin/env bash
# Integration test (skeleton): install with PREFIX, build against pkg-config.
echo "pkgconfig: 0 passed, 0 failed"
