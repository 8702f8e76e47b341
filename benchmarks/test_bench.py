"""Speed targets of the issues, measured with pytest-benchmark on the real Fox spec.

Targets: the pose-mapping design under 10 s; classifier + motion graph design under 20 s;
a runtime tick (everything but drawing) median under 0.5 ms and p99 under 2 ms; model under 5 MB;
the largest shared BVH clip (CMU, 4.1 MB) read in under 2 s.
"""

from pathlib import Path

import numpy as np
import pytest

from creature_puppet.assets import load_design_data
from creature_puppet.classify.training import design_classifier
from creature_puppet.graph import build_motion_graph
from creature_puppet.io.bvh import read_bvh
from creature_puppet.io.performer import read_performer
from creature_puppet.io.spec import load_spec
from creature_puppet.mapping.design import design_pose_mapping
from creature_puppet.model import save_model
from creature_puppet.runtime import Puppeteer
from creature_puppet.train import train

FOX = Path(__file__).resolve().parents[1] / "examples" / "fox.toml"


@pytest.fixture(scope="module")
def design(data_root):
    return load_design_data(load_spec(FOX), data_root)


@pytest.fixture(scope="module")
def model(data_root):
    return train(FOX, data_root=data_root)


def test_pose_mapping_design(benchmark, design):
    benchmark.pedantic(design_pose_mapping, args=(design,), rounds=3, iterations=1)
    assert benchmark.stats.stats.max < 10.0


def test_classifier_and_graph_design(benchmark, design):
    def both():
        design_classifier(design)
        build_motion_graph(design)

    benchmark.pedantic(both, rounds=2, iterations=1)
    assert benchmark.stats.stats.max < 20.0


def test_runtime_tick(benchmark, model, data_root):
    m = read_performer(data_root / "human/cmu/cmu_06_01_walk.bvh", fps=30.0)
    pup = Puppeteer(model, performer_height_m=m.upright_height())
    state = {"k": 0}

    def tick():
        k = state["k"]
        pup.step(m.positions[k % m.n_frames], k / 30.0)
        state["k"] = k + 1

    benchmark.pedantic(tick, rounds=3000, iterations=1, warmup_rounds=30)
    s = benchmark.stats.stats
    assert s.median < 0.5e-3
    assert np.percentile(np.array(s.data), 99) < 2e-3


def test_model_size(tmp_path, model):
    path = tmp_path / "fox.puppet"
    save_model(path, model)
    assert path.stat().st_size < 5e6


def test_read_largest_bvh(benchmark, data_root):
    big = benchmark.pedantic(read_bvh, args=(data_root / "human/cmu/cmu_01_01_forward_jumps_turn_around.bvh",), rounds=5, iterations=1)
    assert big.values.shape == (1376, 303)
    assert benchmark.stats.stats.max < 2.0
