"""The UDP source's arrival times are the kernel's receive times, and its thread-free mode reads
a burst in one go (the order and the counts kept)."""

from __future__ import annotations

import socket
import time

import numpy as np

from creature_puppet.io.performer import read_performer
from creature_puppet.io.sources import UdpSource, frame_to_json

WALK = "human/bandai/dataset-2_walk_active_002.bvh"


def test_arrival_is_when_the_kernel_received_the_datagram_not_when_it_was_read(data_root):
    pos = read_performer(data_root / WALK).positions
    src = UdpSource("127.0.0.1", 0, reader_thread=False)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        src.start()
        # Linux turns receive timestamping on a moment after the first socket asks for it (a
        # deferred static-key switch; under load, tens of milliseconds): until then a datagram is
        # stamped when it is read. Wait for that with probes before the measured burst.
        deadline = time.perf_counter() + 5.0
        while time.perf_counter() < deadline:
            tx.sendto(frame_to_json(0.0, pos[0]), src.address)
            time.sleep(0.05)
            read_probe = time.perf_counter()
            probe = src.get(1.0)
            if probe is not None and probe.arrival_s < read_probe - 0.02:
                break
        src.counters.update(frames=0, datagrams=0)
        sent_at = []
        for k in range(5):
            sent_at.append(time.perf_counter())
            tx.sendto(frame_to_json(k / 30.0, pos[k]), src.address)
        time.sleep(0.2)  # the datagrams wait in the kernel's buffer, unread
        read_at = time.perf_counter()
        first = src.get(1.0)
        rest = [src.get(0.0) for _ in range(4)]  # the burst was drained with the first: no waiting
        assert src.get(0.0) is None
    finally:
        tx.close()
        src.close()
    frames = [first, *rest]
    assert [f.t for f in frames] == [k / 30.0 for k in range(5)]
    np.testing.assert_allclose(frames[-1].joints, pos[4], atol=1e-6)
    arrival = np.array([f.arrival_s for f in frames])
    # stamped at the send (loopback delivers inside sendto), a fifth of a second before the read
    assert np.all(arrival >= np.array(sent_at)) and np.all(arrival < read_at - 0.15)
    assert np.all(np.diff(arrival) >= 0)
    assert src.counters["frames"] == src.counters["datagrams"] == 5
    assert src.counters["kernel_dropped"] == src.counters["dropped_oldest"] == 0


def test_the_reader_thread_stamps_the_kernel_time_too(data_root):
    pos = read_performer(data_root / WALK).positions
    src = UdpSource("127.0.0.1", 0)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        src.start()
        t0 = time.perf_counter()
        tx.sendto(frame_to_json(0.0, pos[0]), src.address)
        f = src.get(2.0)
    finally:
        tx.close()
        src.close()
    assert f is not None and t0 <= f.arrival_s <= time.perf_counter()
