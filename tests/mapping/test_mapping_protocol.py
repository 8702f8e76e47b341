"""Both pose mappings behind one protocol: the columns they read, and a prediction from just those."""

import numpy as np
import pytest

from creature_puppet.config import Parameters
from creature_puppet.features.pose import PoseFeatureSpec, pose_features
from creature_puppet.mapping.feature_mapping import CyclePair, MappingInputs, design_feature_mapping
from creature_puppet.mapping.protocol import PoseMapper
from creature_puppet.mapping.svr import design_svr_mapping


@pytest.fixture(scope="module")
def mappings(data_root):
    from creature_puppet.io.performer import read_performer

    m = read_performer(data_root / "kinect/msrc12_P1_1_1_p06.csv").slice(0, 400)
    spec = PoseFeatureSpec(markers=("l_hand", "r_elbow"))
    X = pose_features(m.positions, m.fps, spec)
    # three DOFs: two follow planted features, one stays inactive
    Y = np.stack([0.7 * X[:, spec.names.index("l_hand.root_pos.y")] + 0.1,
                  -0.4 * X[:, spec.names.index("r_elbow.root_pos.z")] + 0.3, np.full(X.shape[0], 0.2)], axis=1)
    cyc = np.arange(0, X.shape[0], 13)
    inputs = MappingInputs(
        X_range=X, y_min=Y.min(0), y_max=Y.max(0), y_mean=Y.mean(0), lower=Y.min(0), upper=Y.max(0),
        active=np.array([True, True, False]), candidates=[np.arange(X.shape[1])] * 3,
        feature_directions=spec.directions, dof_directions=np.zeros((3, 3)), cycles=(CyclePair("c", X[cyc], Y[cyc]),))
    feature = design_feature_mapping(inputs, Parameters())
    svr = design_svr_mapping(inputs, Parameters(), marker_width=spec.marker_width)
    return X, {"feature": feature, "svr": svr}


@pytest.mark.parametrize("kind", ["feature", "svr"])
def test_prediction_from_the_columns_read_is_the_full_prediction(mappings, kind):
    X, maps = mappings
    mp = maps[kind]
    assert isinstance(mp, PoseMapper)
    cols = mp.columns_read
    assert cols.dtype.kind == "i" and np.all(np.diff(cols) > 0) and 0 < cols.size < X.shape[1]
    full = mp.predict(X)
    assert np.allclose(mp.predict_columns(X[:, cols]), full, rtol=0, atol=1e-12)
    # one frame at a time, into a buffer, as the runtime calls it
    out = np.zeros(mp.n_dofs)
    for k in (0, 57, X.shape[0] - 1):
        assert mp.predict_columns(X[k, cols], out=out) is out
        assert np.allclose(out, full[k], rtol=0, atol=1e-12)
    # the columns not read do not matter
    other = X + 1e3 * np.isin(np.arange(X.shape[1]), cols, invert=True)
    assert np.allclose(mp.predict(other), full, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="columns read"):
        mp.predict_columns(X[0])
