#!/usr/bin/python3
"""Analysis only (reads ground truth; not part of the pipeline): would a photometric check through
a keyframe tell scene 1's box's right pose after its 50 deg turn at frame 45 from its symmetric
wrong poses? docs/pipeline.md, step 3 ("Photometric verification").

Usage: photometric_turn_analysis.py SEQ [BLUR_SIGMA_PX]
SEQ: a render of paper_scene1_desk_discrete (`jointrecon render`), e.g. with --seed 7.
For frames 45, 46 and 48 and keyframe frames 30 and 40, each hypothesis of the box's pose (the
true one, the true one turned 180 deg about each object axis or 90 deg about its vertical, and the
pre-turn pose of frame 44) carries the box's pixels (ground-truth mask) of the frame, lifted with
the frame's depth, into the keyframe view (the box's true pose there), keeps those where the
keyframe's depth agrees within 1.5 cm, and prints their number and the NCC of the grey values,
smoothed with BLUR_SIGMA_PX (default 0). Then the true pose shifted by 0.5-4 cm and turned by
0.5-4 deg, at frame 46 through keyframe 40.
"""
import sys

import numpy as np
from PIL import Image
from scipy.ndimage import gaussian_filter
from scipy.spatial.transform import Rotation

FX = FY = 525.0
CX, CY = 319.5, 239.5


def load_tum(path):
    poses = []
    for line in open(path):
        if line.startswith('#') or not line.strip():
            continue
        v = [float(x) for x in line.split()]
        t = np.eye(4)
        t[:3, :3] = Rotation.from_quat(v[4:8]).as_matrix()
        t[:3, 3] = v[1:4]
        poses.append(t)
    return poses


def rot(axis, deg):
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler(axis, deg, degrees=True).as_matrix()
    return t


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    seq = sys.argv[1]
    sigma = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
    world_from_camera = load_tum(f'{seq}/groundtruth.txt')
    world_from_object = load_tum(f'{seq}/objects/1.txt')

    def image(kind, frame):
        return np.asarray(Image.open(f'{seq}/{kind}/{frame:06d}.png'))

    def grey(frame):
        g = image('rgb', frame).astype(np.float64).mean(axis=2)
        return gaussian_filter(g, sigma) if sigma > 0 else g

    def depth(frame):
        return image('depth', frame).astype(np.float64) / 5000.0

    def check(frame, keyframe, hypothesis):  # hypothesis: world_from_object at `frame`
        z = depth(frame)
        vs, us = np.nonzero((image('mask', frame) == 1) & (z > 0))
        vs, us = vs[::3], us[::3]
        zz = z[vs, us]
        p = np.stack([(us - CX) / FX * zz, (vs - CY) / FY * zz, zz, np.ones_like(zz)])
        p_object = np.linalg.inv(hypothesis) @ world_from_camera[frame] @ p
        p_key = np.linalg.inv(world_from_camera[keyframe]) @ world_from_object[keyframe] @ p_object
        ok = p_key[2] > 0.05
        u = np.round(FX * p_key[0] / p_key[2] + CX).astype(int)
        v = np.round(FY * p_key[1] / p_key[2] + CY).astype(int)
        ok &= (u >= 0) & (u < 640) & (v >= 0) & (v < 480)
        zk = depth(keyframe)
        ok[ok] = np.abs(zk[v[ok], u[ok]] - p_key[2][ok]) < 0.015
        n = int(ok.sum())
        if n < 50:
            return n, float('nan')
        a = grey(frame)[vs[ok], us[ok]]
        b = grey(keyframe)[v[ok], u[ok]]
        a, b = a - a.mean(), b - b.mean()
        return n, float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum() + 1e-12))

    hypotheses = {'true': np.eye(4), 'x180': rot('x', 180), 'y180': rot('y', 180),
                  'z180': rot('z', 180), 'z90': rot('z', 90), 'z-90': rot('z', -90),
                  'pre-turn': None}
    for frame in (45, 46, 48):
        for keyframe in (30, 40):
            cells = []
            for name, turn in hypotheses.items():
                h = world_from_object[44] if turn is None else world_from_object[frame] @ turn
                n, c = check(frame, keyframe, h)
                cells.append(f'{name} {n:5d} {c:5.2f}')
            print(f'frame {frame} keyframe {keyframe}: ' + ' | '.join(cells))
    print('the true pose, perturbed (frame 46, keyframe 40): pixels, NCC')
    for d in (0.005, 0.01, 0.02, 0.04):
        for axis in (0, 1):
            shift = np.eye(4)
            shift[axis, 3] = d
            n, c = check(46, 40, shift @ world_from_object[46])
            print(f'  shifted {d * 100:.1f} cm along world {"xy"[axis]}: {n} {c:.2f}')
    for a in (0.5, 1, 2, 4):
        n, c = check(46, 40, world_from_object[46] @ rot('z', a))
        print(f'  turned {a} deg about the box vertical: {n} {c:.2f}')


if __name__ == '__main__':
    main()
