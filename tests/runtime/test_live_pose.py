"""The live loop's preallocated local pose (:class:`~creature_puppet.runtime.live.LivePose`) gives
the runtime's own :meth:`Puppeteer.local_pose` on every tick of a real walk, the facing and travel
of the root included."""

from __future__ import annotations

import numpy as np

from creature_puppet.io.performer import read_performer
from creature_puppet.model import load_model
from creature_puppet.runtime import Puppeteer
from creature_puppet.runtime.live import LivePose

WALK = "human/bandai/dataset-2_walk_active_002.bvh"


def test_live_pose_is_the_runtime_local_pose(fox_model_path, data_root):
    model = load_model(fox_model_path)
    m = read_performer(data_root / WALK)
    pp = Puppeteer(model)
    pose = LivePose(pp)
    yaws, travel, n = [], [], 0
    for k in range(m.n_frames):
        st = pp.step(m.positions[k], k / m.fps)
        if st is None:
            continue
        want_r, want_t = pp.local_pose(st)
        got_r, got_t = pose(st)
        np.testing.assert_allclose(got_r, want_r, atol=1e-12)
        np.testing.assert_allclose(got_t, want_t, atol=1e-12)
        yaws.append(float(st.root_yaw))
        travel.append(np.array(st.root_position))
        n += 1
    assert n == m.n_frames  # the clip's 30 fps is the model's: one tick per frame
    assert np.ptp(yaws) > 0.05 and np.linalg.norm(travel[-1] - travel[0]) > 0.1  # the root turned and travelled
