"""live_thread_settings: the GIL switch interval and, when asked and granted, real-time
scheduling for the loop's threads, both restored on exit."""

from __future__ import annotations

import os
import sys
import threading

from creature_puppet.runtime.live import LIVE_SWITCH_INTERVAL_S, live_thread_settings


def test_settings_apply_inside_and_are_restored():
    switch, policy = sys.getswitchinterval(), os.sched_getscheduler(0)
    seen = {}
    with live_thread_settings(realtime=True) as granted:
        assert sys.getswitchinterval() == min(switch, LIVE_SWITCH_INTERVAL_S)
        t = threading.Thread(target=lambda: seen.update(policy=os.sched_getscheduler(0)))
        t.start()
        t.join()
        # a thread started inside (the loop's, the UDP reader) gets the real-time policy when granted
        want = os.SCHED_FIFO if granted else policy
        assert os.sched_getscheduler(0) == seen["policy"] == want
        if os.geteuid() == 0:
            assert granted  # root may always have it
    assert sys.getswitchinterval() == switch and os.sched_getscheduler(0) == policy
    with live_thread_settings() as granted:
        assert granted is False and os.sched_getscheduler(0) == policy
