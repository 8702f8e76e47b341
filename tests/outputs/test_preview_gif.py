"""The animated GIF preview: one figure whose artists move from frame to frame (none left over
from an earlier frame), performer on the left, creature on the right, the frame counter on top."""

from dataclasses import replace

import numpy as np
from PIL import Image

from creature_puppet.demo import demo_performer
from creature_puppet.outputs.export import write_preview
from creature_puppet.runtime import run_performance


def gif_frames(path):
    with Image.open(path) as im:
        out = []
        for i in range(im.n_frames):
            im.seek(i)
            out.append(np.asarray(im.convert("RGB")).astype(int))
    return out


def ticks(perf, idx):
    """The performance's ticks ``idx`` (in that order) as a performance."""
    idx = np.asarray(idx)
    return replace(perf, dofs=perf.dofs[idx], root_position=perf.root_position[idx], root_yaw=perf.root_yaw[idx],
                   labels=tuple(perf.labels[i] for i in idx), vertices=perf.vertices[idx],
                   from_graph=perf.from_graph[idx], step_s=perf.step_s[idx], performer=perf.performer[idx],
                   stage_s=None if perf.stage_s is None else perf.stage_s[idx])


def test_gif_preview_frames_do_not_depend_on_the_frames_drawn_before(demo_model, tmp_path):
    # 1 s of walk at 30 Hz, drawn at 15 fps (every 2nd tick) and at 30 fps
    perf = run_performance(demo_model, demo_performer([("walk", 1.0)], fps=30.0))
    assert write_preview(tmp_path / "p15.gif", demo_model, perf, fps=15.0) == (perf.n_ticks + 1) // 2
    n = write_preview(tmp_path / "a.gif", demo_model, perf, fps=30.0)
    a = gif_frames(tmp_path / "a.gif")
    assert n == len(a) == perf.n_ticks and a[0].shape == (360, 720, 3)
    # the same ticks with tick k drawn second, straight after tick 0: the framing (from all the
    # ticks and the first) is the same, so below the header tick k must look the same both times
    k = perf.n_ticks - 5
    b = gif_frames(write_preview(tmp_path / "b.gif", demo_model, ticks(perf, [0, k, *range(1, perf.n_ticks)]),
                                 fps=30.0) and tmp_path / "b.gif")
    body = slice(40, None)
    assert np.mean(np.abs(a[k][body] - b[1][body]) > 24) < 0.002
    # and it differs from tick 0 in both halves: both figures move; the header counts frames
    for part in (slice(0, 360), slice(360, None)):
        assert np.mean(np.abs(a[k][body, part] - a[0][body, part]) > 24) > 0.002
    assert all(np.abs(x[:30, :360] - y[:30, :360]).sum() > 0 for x, y in zip(a[:-1], a[1:], strict=True))
