#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-2-Clause
"""Benchmark analysis for bench/run.sh: reads traces and logs, prints key=value.

  analyze.py lateness TRACE RATE [FROM_S TO_S]
      The C commands ('>' frames, command character 0x43) of a pa10ctl
      trace between the wall-clock times FROM_S and TO_S. pa10_cycle keeps
      one cycle grid while it streams (an overrun skips to a later slot of
      the same grid, without a catch-up burst), so a send's lateness is its
      phase on that grid: the send time minus the latest grid slot before it,
      modulo one period (a send more than a period late shows as the rest;
      such delays are what the stall count and the longest gap report). The
      grid's phase is taken where the sends begin (the earliest 0.1 % of
      phases count as on time); the maximum is the larger of the largest
      phase and the longest gap minus one period. The figures leave out the
      constant part of the wake-up latency that cyclictest's minimum shows.
      Also: the mean
      rate drift (the mean send interval against the period, ppm), stalls
      (gaps between consecutive sends longer than 1.5 periods) and the
      longest gap.
  analyze.py cyclictest FILE RATE
      The same figures from `cyclictest -v` (one latency per loop, in us):
      lateness is the latency as cyclictest measures it (against the
      intended wake-up); wake-up k happens at k*T + latency(k), which gives
      the gaps and the drift.
  analyze.py latency TRACE WRITER_LOG
      Stream latency: each record of bench/stream_writer is matched to the
      first C command sent at or after its write time whose E2 and W2 speed
      counts are the record's code (unique within a period of the writer's
      pattern); latency = that command's trace time minus the write time
      (both on the wall-clock scale: the trace maps CLOCK_MONOTONIC to the
      wall clock when it is opened, the writer logs the same offset).
      Records that no command carries (superseded in live mode, or skipped)
      are counted as unmatched.
  analyze.py cpu TICKS0 TICKS1 SECONDS
      CPU share from two utime+stime samples of /proc/PID/stat.
"""
import sys


def pct(sorted_vals, p):
    if not sorted_vals:
        return float("nan")
    i = min(len(sorted_vals) - 1, max(0, int(round(p / 100.0 * (len(sorted_vals) - 1)))))
    return sorted_vals[i]


def c_sends(path, t_from=None, t_to=None):
    """(time_s, payload bytes) of every C command in a trace."""
    out = []
    with open(path, errors="replace") as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or parts[1] != ">" or len(parts[2]) < 92:
                continue
            if parts[2][2:4] != "43":
                continue
            try:
                t = float(parts[0].strip("()"))
                data = bytes.fromhex(parts[2])
            except ValueError:
                continue
            if (t_from is not None and t < t_from) or (t_to is not None and t > t_to):
                continue
            out.append((t, data))
    return out


def speed_counts(data, axis):
    off = 6 + 6 * axis
    v = (data[off] << 8) | data[off + 1]
    return v - 65536 if v >= 32768 else v


def summary(late_us, times_s, period_s, prefix, max_from_gap=False):
    late = sorted(late_us)
    n = len(times_s)
    gaps = [b - a for a, b in zip(times_s, times_s[1:])]
    stalls = sum(1 for g in gaps if g > 1.5 * period_s)
    drift = ((times_s[-1] - times_s[0]) / (n - 1) - period_s) / period_s * 1e6 if n > 1 else 0.0
    print(f"{prefix}samples={n}")
    for name, p in (("p50", 50), ("p99", 99), ("p999", 99.9)):
        print(f"{prefix}{name}_us={pct(late, p):.1f}")
    mx = late[-1] if late else float("nan")
    if max_from_gap and gaps:  # a send after the longest gap is at least this late
        mx = max(mx, (max(gaps) - period_s) * 1e6)
    print(f"{prefix}max_us={mx:.1f}")
    print(f"{prefix}min_us={late[0] if late else float('nan'):.1f}")
    print(f"{prefix}drift_ppm={drift:.1f}")
    print(f"{prefix}stalls={stalls}")
    print(f"{prefix}longest_gap_ms={max(gaps) * 1e3 if gaps else 0.0:.3f}")


def lateness(args):
    rate = float(args[1])
    t_from = float(args[2]) if len(args) > 2 else None
    t_to = float(args[3]) if len(args) > 3 else None
    sends = [t for t, _ in c_sends(args[0], t_from, t_to)]
    if len(sends) < 2:
        print("error=fewer than two C commands in the window")
        return 1
    period = 1.0 / rate
    # pa10_cycle keeps one grid during streaming (an overrun realigns to the
    # next slot of the same grid), so the phase of every send on that grid is
    # its lateness modulo one period. The grid's phase is where the sends
    # begin: the densest 20 us of phases is moved to a quarter period, and the
    # earliest 0.1 % of the phases from there on count as on time.
    ph = [((t - sends[0]) % period) for t in sends]
    bins = {}
    for x in ph:
        bins[int(x / 20e-6)] = bins.get(int(x / 20e-6), 0) + 1
    dense = max(bins, key=bins.get) * 20e-6
    shift = period / 4 - dense
    rot = sorted((x + shift) % period for x in ph)
    onset = rot[int(0.001 * (len(rot) - 1))]
    raw = [((x + shift) % period - onset) % period for x in ph]
    summary([x * 1e6 for x in raw], sends, period, "", max_from_gap=True)
    return 0


def cyclictest(args):
    rate = float(args[1])
    period = 1.0 / rate
    lat = []
    with open(args[0], errors="replace") as f:
        for line in f:
            parts = line.replace(":", " ").split()
            if len(parts) == 3 and all(p.isdigit() for p in parts):
                lat.append(int(parts[2]))
    if len(lat) < 2:
        print("error=no samples in the cyclictest output")
        return 1
    times = [k * period + us * 1e-6 for k, us in enumerate(lat)]
    summary([float(x) for x in lat], times, period, "")
    return 0


def latency(args):
    sends = c_sends(args[0])
    recs = []
    offset = 0
    with open(args[1]) as f:
        for line in f:
            p = line.split()
            if p and p[0] == "offset_ns":
                offset = int(p[1])
            elif len(p) == 4:
                recs.append((int(p[0]), int(p[1]), int(p[2]), (int(p[3]) + offset) / 1e9))
    if not recs or not sends:
        print("error=no records or no commands")
        return 1
    # code -> indices of records with that code, in write order
    by_code = {}
    for i, r in enumerate(recs):
        by_code.setdefault((r[1], r[2]), []).append(i)
    seen = [None] * len(recs)
    for t, data in sends:
        code = (speed_counts(data, 4), speed_counts(data, 6))
        cands = by_code.get(code)
        if not cands:
            continue
        # the latest record with this code written at or before this command
        best = None
        for i in cands:
            if recs[i][3] <= t:
                best = i
            else:
                break
        if best is not None and seen[best] is None:
            seen[best] = t - recs[best][3]
    lat = sorted(x * 1e3 for x in seen if x is not None)
    print(f"records={len(recs)}")
    print(f"matched={len(lat)}")
    print(f"unmatched={len(recs) - len(lat)}")
    if lat:
        print(f"p50_ms={pct(lat, 50):.3f}")
        print(f"p99_ms={pct(lat, 99):.3f}")
        print(f"max_ms={lat[-1]:.3f}")
    return 0


def cpu(args):
    import os

    hz = os.sysconf("SC_CLK_TCK")
    t0, t1, secs = int(args[0]), int(args[1]), float(args[2])
    print(f"cpu_pct={(t1 - t0) / hz / secs * 100.0:.2f}")
    return 0


def main():
    cmds = {"lateness": lateness, "cyclictest": cyclictest, "latency": latency, "cpu": cpu}
    if len(sys.argv) < 2 or sys.argv[1] not in cmds:
        print(__doc__, file=sys.stderr)
        return 2
    return cmds[sys.argv[1]](sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
