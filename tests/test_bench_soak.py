"""The soak of the live path (issue 16, long sessions): a 120 Hz performance looped through UDP,
the One Euro filter, the runtime and the OSC sink, with a peer process sending and counting.

`make test` runs 60 s of stream at a 6x accelerated clock (the sender paces at 720 datagrams/s,
the timestamps stay 120 Hz and the loop runs on them): 1800 output ticks in about 10 s of wall
time. The full-length soaks are `creature-puppet bench --soak 30` (figures in the closing note).

Asserted: no valid frame lost, one bundle received per tick, resident memory growth after warm-up
under 5 MB, and the p99 of the per-tick CPU time (the tick's own work, :func:`time.thread_time`)
of the second half after the warm-up within 20 % of the first. The p99 of the wall latency is reported beside it but
not asserted: on this shared 2-core machine it measures the other processes (the tick thread's
run-queue waits reach 7-24 ms at the p99 under a load of 6-8: docs/live_latency.md), not the code.
"""

from __future__ import annotations

import json

import pytest

from creature_puppet.bench import SOAK_MAX_DRIFT, SOAK_MAX_GROWTH_MB, format_soak, run_soak
from creature_puppet.cli import main


@pytest.fixture(scope="module")
def soak(fox_model, data_root):
    # windows of half the stream after the warm-up each (810 ticks), not the command's fifths (324):
    # a p99 over 324 ticks is their 4th-largest, and on this shared VM the CPU time of a tick is
    # inflated now and then by the host (measured: one run in five drifted by +31 % with fifths)
    return run_soak(1.0, model=fox_model, data_root=data_root, pace=6.0, window_s=27.0)


def test_a_minute_of_120_hz_stream_loses_nothing_and_does_not_grow(soak):
    r = soak
    print("\n" + format_soak(r))
    f = r["frames"]
    assert f["sent"] == 60 * 120 and f["used"] == f["sent"] and f["lost"] == 0
    assert f["dropped_oldest"] == f["malformed"] == f["oversized"] == f["kernel_dropped"] == 0
    assert r["dropped_by_loop"] == {"duplicate": 0, "out_of_order": 0, "late": 0, "incomplete": 0}
    # one output tick per internal tick of the stream (30 fps), every one received as a bundle
    assert r["ticks"] == (f["sent"] - 1) // 4 + 1
    assert r["bundles"]["received"] == r["bundles"]["sent"] == r["ticks"]
    assert r["bundles"]["other"] == 0 and r["held_ticks"] == 0 and r["restarts"] == 0
    m = r["memory_mb"]
    assert m["warm"] > 50  # a real resident size was read (numpy, the model, the runtime)
    assert m["growth"] < SOAK_MAX_GROWTH_MB and m["max_after_warmup"] - m["warm"] < SOAK_MAX_GROWTH_MB
    assert r["checks"]["no_valid_frame_lost"] and r["checks"]["memory_growth_below_5mb"]


def test_the_tick_costs_the_same_at_the_end_as_at_the_start(soak):
    w = soak["windows"]
    first, last = w["first"], w["last"]
    # the 6 s warm-up, then two windows of 27 s, every tick with a latency sample
    assert first["ticks"] == [180, 990] and last["ticks"] == [990, soak["ticks"]] and soak["ticks"] == 1800
    assert first["n"] == last["n"] == 810
    assert 0 < first["cpu_median_ms"] <= first["cpu_p99_ms"] <= first["latency_p99_ms"] * 1.05 + 0.05
    assert w["cpu_p99_drift"] <= SOAK_MAX_DRIFT
    assert soak["latency"]["latency"]["n"] == soak["latency"]["cpu"]["n"] == soak["ticks"]


def test_bench_soak_command_prints_the_checks(fox_model_path, data_root, capsys):
    code = main(["bench", "--soak", "0.1", "--pace", "4", "--model", str(fox_model_path),
                 "--data-root", str(data_root), "--json"])
    r = json.loads(capsys.readouterr().out)
    assert code == (0 if r["passed"] else 1)
    assert r["frames"]["sent"] == 720 and r["frames"]["lost"] == 0
    assert set(r["checks"]) == {"no_valid_frame_lost", "every_tick_received", "memory_growth_below_5mb",
                                "latency_p99_drift_within_20pct", "cpu_p99_drift_within_20pct"}
    with pytest.raises(SystemExit) as bad:
        main(["bench", "--soak", "-1"])
    assert bad.value.code == 2 and "minutes must be in" in capsys.readouterr().err
