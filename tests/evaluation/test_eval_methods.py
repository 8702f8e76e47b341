"""The three methods on the Fox model and real clips in none of its specs."""

import numpy as np

from creature_puppet.evaluation import neutral_pose, run_method
from creature_puppet.evaluation.footfall import body_size
from creature_puppet.evaluation.methods import designed_frames
from creature_puppet.io.performer import read_performer
from creature_puppet.runtime import NON_CYCLIC, run_performance


def clip(data_root, name):
    return read_performer(data_root / "human" / f"{name}.bvh")


def test_hybrid_is_the_runtime(fox_model, data_root):
    m = clip(data_root, "cmu/cmu_02_01_walk")
    a = run_method(fox_model, m, "hybrid")
    b = run_performance(fox_model, m)
    assert np.array_equal(a.dofs, b.dofs) and a.labels == b.labels and np.array_equal(a.root_position, b.root_position)


def test_pose_only_never_uses_the_graph_and_travels_with_the_performer(fox_model, data_root):
    m = clip(data_root, "cmu/cmu_02_01_walk")
    p = run_method(fox_model, m, "pose_only")
    assert set(p.labels) == {NON_CYCLIC} and np.all(p.from_graph == 0) and np.all(p.vertices == -1)
    torso = p.performer[:, 2]
    expected = (torso[-1] - torso[0]) * body_size(fox_model.character) / m.upright_height()
    assert np.allclose(p.root_position[-1, [0, 2]], expected[[0, 2]]) and np.all(p.root_position[:, 1] == 0)


def test_designed_only_holds_a_designed_pose_when_not_cyclic(fox_model, data_root):
    neutral = neutral_pose(fox_model)
    frames, _ = designed_frames(fox_model)
    assert np.min(np.abs(frames - neutral).max(axis=1)) == 0.0  # the neutral pose is a designed frame
    p = run_method(fox_model, clip(data_root, "bandai/dataset-2_wave-both-hands_active_001"), "designed_only")
    still = np.array([lab == NON_CYCLIC for lab in p.labels])
    assert still.mean() > 0.9
    assert np.allclose(p.dofs[still][5:], neutral)  # after the first ticks, nothing but the neutral pose
    # and while walking every active DOF comes from the graph
    w = run_method(fox_model, clip(data_root, "cmu/cmu_06_01_walk"), "designed_only")
    assert np.all(w.from_graph[-1][fox_model.table.active] == 1.0)


def test_pose_only_is_the_pose_mapping_alone(fox_model, data_root):
    from creature_puppet.features.pose import PoseFeatureSpec
    from creature_puppet.mapping.design import performer_features

    m = clip(data_root, "bandai/dataset-2_wave-both-hands_active_001").resample(fox_model.parameters.fps)
    p = run_method(fox_model, m, "pose_only", max_step_factor=1e9)
    offline = fox_model.mapping.predict(performer_features(m, PoseFeatureSpec(), m.fps))
    tab = fox_model.table
    span = np.where(tab.active, tab.upper - tab.lower, 1.0)
    # from the third frame on (the velocities need two earlier ones) the runtime's columns are the offline ones
    assert np.abs((p.dofs[2:] - offline[2:]) / span).max() < 1e-6  # rounding only (exp features amplify it)


def test_the_baselines_change_the_pose_source_and_masks_not_the_recognition(fox_model, data_root):
    from creature_puppet.evaluation import make_puppeteer
    from creature_puppet.runtime import ConstantPose, PoseStage

    m = clip(data_root, "cmu/cmu_06_01_walk")
    h = m.upright_height()
    hybrid, pose_only, designed = (make_puppeteer(fox_model, k, performer_height_m=h)
                                   for k in ("hybrid", "pose_only", "designed_only"))
    assert pose_only.recogniser is None and pose_only.player is None and isinstance(pose_only.pose, PoseStage)
    assert isinstance(designed.pose, ConstantPose) and designed.player is not None
    assert np.array_equal(designed.compositor.masks, np.broadcast_to(fox_model.table.active, designed.compositor.masks.shape))
    assert np.array_equal(hybrid.compositor.masks, fox_model.facts.dof_masks)
    a, d = run_method(fox_model, m, "hybrid"), run_method(fox_model, m, "designed_only")
    assert a.labels == d.labels and "walk" in a.labels  # the same recogniser in both
    # until the first cyclic unit, the hybrid is pose-only
    p = run_method(fox_model, m, "pose_only")
    first = a.labels.index("walk")
    assert np.array_equal(a.dofs[:first], p.dofs[:first])
