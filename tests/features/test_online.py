"""Per-frame evaluation of selected columns equals the offline feature matrix (from frame 2 on)."""

import numpy as np

from creature_puppet.features import PoseFeatureSpec, pose_features
from creature_puppet.features.online import FeatureEvaluator
from creature_puppet.io.performer import read_performer


def test_online_columns_equal_offline_on_a_real_clip(data_root):
    m = read_performer(data_root / "human/bandai/dataset-2_wave-both-hands_normal_001.bvh", fps=30.0).slice(0, 60)
    spec = PoseFeatureSpec()
    X = pose_features(m.positions, m.fps, spec)
    rng = np.random.default_rng(0)
    cols = np.sort(rng.choice(spec.n_features, 400, replace=False))
    # every kind of column at least once
    k = cols % spec.marker_width
    assert (k < 38).any() and ((k >= 38) & (k < 76)).any() and ((k >= 114) & (k < 159)).any() and (k >= 159).any()
    ev = FeatureEvaluator(cols, spec)
    origin = np.array([m.positions[0, 2, 0], 0.0, m.positions[0, 2, 2]])
    for t in range(2, m.n_frames):
        got = ev.frame(m.positions[t - 2 : t + 1], m.fps, origin=origin)
        assert np.allclose(got, X[t, cols], atol=1e-10), t
