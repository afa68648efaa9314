#!/usr/bin/python3
"""Contact sheet of a rendered sequence: rgb with mask tint, depth, every K-th frame.
Usage: scripts/preview_sequence.py SEQ OUT.png [--every K] (Debian python3 with python3-opencv)."""
import sys, os
import cv2
import numpy as np

def main():
    if len(sys.argv) < 3:
        print(__doc__); sys.exit(2)
    seq, out = sys.argv[1], sys.argv[2]
    every = int(sys.argv[sys.argv.index('--every') + 1]) if '--every' in sys.argv else 1
    rgb = [l.split()[1] for l in open(os.path.join(seq, 'rgb.txt')) if l.strip() and not l.startswith('#')]
    dep = [l.split()[1] for l in open(os.path.join(seq, 'depth.txt')) if l.strip() and not l.startswith('#')]
    msk = [l.split()[1] for l in open(os.path.join(seq, 'mask.txt')) if l.strip() and not l.startswith('#')] \
        if os.path.exists(os.path.join(seq, 'mask.txt')) else [None] * len(rgb)
    tiles = []
    colors = [(0, 0, 255), (0, 255, 0), (255, 0, 0), (0, 255, 255)]
    for i in range(0, len(rgb), every):
        r = cv2.imread(os.path.join(seq, rgb[i]))
        d = cv2.imread(os.path.join(seq, dep[i]), -1)
        if msk[i]:
            m = cv2.imread(os.path.join(seq, msk[i]), -1)
            for k in range(1, 5):
                r[m == k] = (0.5 * r[m == k] + 0.5 * np.array(colors[k - 1])).astype(np.uint8)
        dv = cv2.applyColorMap((np.clip(d / 5000.0 / 5.0, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_JET)
        dv[d == 0] = 0
        t = np.hstack([r, dv])
        cv2.putText(t, str(i), (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 1, (255, 255, 255), 2)
        tiles.append(cv2.resize(t, None, fx=0.35, fy=0.35))
    rows = [np.hstack(tiles[i:i + 3] + [np.zeros_like(tiles[0])] * (3 - len(tiles[i:i + 3]))) for i in range(0, len(tiles), 3)]
    cv2.imwrite(out, np.vstack(rows))

main()
