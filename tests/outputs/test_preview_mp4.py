"""``run --preview out.mp4``: an H.264 video, read back with ffmpeg (imageio-ffmpeg's binary)."""

from __future__ import annotations

import numpy as np

from creature_puppet.cli import main


def test_run_writes_an_mp4_preview_that_ffmpeg_reads_back(fox_model_path, data_root, tmp_path, capsys):
    import imageio_ffmpeg

    clip = data_root / "human/bandai/dataset-2_walk_active_002.bvh"  # 7.2 s at 30 fps
    out = tmp_path / "fox_walk.mp4"
    assert main(["run", str(fox_model_path), str(clip), "-o", str(tmp_path / "o.glb"), "--preview", str(out)]) == 0
    said = capsys.readouterr().out
    assert f"wrote {out}  (side-by-side preview, 107 frames)" in said  # 214 ticks at 30 Hz, every 2nd: 15 fps
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was moved into place
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = reader.__next__()
    assert meta["size"] == (720, 360) and abs(meta["fps"] - 15.0) < 0.01 and meta["codec"].startswith("h264")
    frames = np.array([np.frombuffer(f, np.uint8).reshape(360, 720, 3) for f in reader])
    assert len(frames) == 107
    # performer on the left, creature on the right: ink in both halves, and both move
    ink = frames.astype(int).sum(axis=3) < 600
    assert ink[:, :, :360].mean() > 0.005 and ink[:, :, 360:].mean() > 0.005
    diff = np.abs(frames[10].astype(int) - frames[60]).sum(axis=2) > 60
    assert diff[:, :360].sum() > 200 and diff[:, 360:].sum() > 200
