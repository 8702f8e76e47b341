"""Draw a performer clip's 15 joints as a filled mannequin into a video file (OpenCV), for trying
the camera/video source end to end without a person: ``python render_mannequin.py CLIP.bvh OUT.mp4
[AZIMUTH_DEG]`` (needs the [video] extra; the camera stands in front of the performer, AZIMUTH_DEG
(default 20) off its heading, and follows the torso)."""

import sys

import cv2
import numpy as np

from creature_puppet.io.performer import read_performer

W, H, F, CAM_D = 640, 480, 520.0, 3.2
SKIN, SHIRT, PANTS = (140, 170, 225), (60, 60, 170), (90, 60, 40)  # BGR


def main(clip: str, out: str, azimuth_deg: float = 20.0) -> None:
    motion = read_performer(clip)
    pos = motion.positions
    side = (pos[:, 3] - pos[:, 6]).mean(axis=0)  # left shoulder - right shoulder
    fwd = np.cross(side, [0.0, 1.0, 0.0])  # the performer's forward: the camera stands in front
    yaw = np.arctan2(fwd[0], fwd[2]) - np.radians(azimuth_deg)
    rot = np.array([[np.cos(yaw), 0, -np.sin(yaw)], [0, 1, 0], [np.sin(yaw), 0, np.cos(yaw)]])
    writer = cv2.VideoWriter(out, cv2.VideoWriter_fourcc(*"mp4v"), motion.fps, (W, H))
    for k in range(pos.shape[0]):
        q = (pos[k] - [pos[k, 2, 0], 0.0, pos[k, 2, 2]]) @ rot.T
        z = CAM_D - q[:, 2]
        p2 = np.stack([W / 2 + F * q[:, 0] / z, H * 0.9 - F * q[:, 1] / z], -1)
        s = F / z.mean()

        def P(j, p2=p2):
            return tuple(int(v) for v in p2[j])

        def th(m, s=s):
            return max(2, int(m * s))

        img = np.full((H, W, 3), (200, 205, 210), np.uint8)
        cv2.rectangle(img, (0, int(H * 0.75)), (W, H), (150, 160, 150), -1)
        for hip, knee, foot in ((9, 10, 11), (12, 13, 14)):
            cv2.line(img, P(hip), P(knee), PANTS, th(0.13))
            cv2.line(img, P(knee), P(foot), PANTS, th(0.11))
            cv2.ellipse(img, P(foot), (th(0.08), th(0.04)), 0, 0, 360, (30, 30, 30), -1)
        cv2.fillPoly(img, [np.array([p2[3], p2[6], p2[12], p2[9]], np.int32)], SHIRT)
        cv2.line(img, P(1), P(2), SHIRT, th(0.2))
        for sh, el, ha in ((3, 4, 5), (6, 7, 8)):
            cv2.line(img, P(sh), P(el), SHIRT, th(0.09))
            cv2.line(img, P(el), P(ha), SKIN, th(0.07))
            cv2.circle(img, P(ha), th(0.05), SKIN, -1)
        cv2.line(img, P(1), P(0), SKIN, th(0.08))
        hc = tuple(int(v) for v in p2[0] + (p2[0] - p2[1]) * 0.9)
        cv2.ellipse(img, hc, (th(0.085), th(0.11)), 0, 0, 360, SKIN, -1)
        cv2.ellipse(img, (hc[0], hc[1] - th(0.05)), (th(0.09), th(0.07)), 0, 180, 360, (40, 40, 60), -1)
        for dx in (-1, 1):
            cv2.circle(img, (hc[0] + dx * th(0.035), hc[1] - th(0.01)), max(1, th(0.012)), (30, 30, 30), -1)
        cv2.ellipse(img, (hc[0], hc[1] + th(0.05)), (th(0.03), th(0.01)), 0, 0, 180, (60, 60, 150), -1)
        writer.write(img)
    writer.release()
    print(f"wrote {out}: {pos.shape[0]} frames at {motion.fps:g} fps")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(float(a) for a in sys.argv[3:4]))
