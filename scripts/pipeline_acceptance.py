#!/usr/bin/env python3
"""Helpers of scripts/pipeline-acceptance.sh (issue 6's accuracy lines). Scoring side: it reads
ground truth (masks) and the run folders; the pipeline never sees any of it.

  pipeline_acceptance.py mask SEQ ID OUT.png   8-bit mask (255 = instance ID) of SEQ's frame 0
  pipeline_acceptance.py table OUT SCENE...    the acceptance table of OUT/run/<SCENE>
"""
import csv
import json
import os
import struct
import sys
import zlib


def read_png(path):
    """Grey 8/16-bit or RGB(A) 8-bit PNG -> (w, h, rows of ints of channel 0)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit(f"{path}: not a PNG")
    i, idat, w = 8, b"", None
    while i < len(data):
        n = struct.unpack(">I", data[i:i + 4])[0]
        kind, chunk = data[i + 4:i + 8], data[i + 8:i + 8 + n]
        i += 12 + n
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", chunk)
            if interlace:
                raise SystemExit(f"{path}: interlaced PNG not supported")
        elif kind == b"IDAT":
            idat += chunk
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = channels * depth // 8
    stride = w * bpp
    raw = zlib.decompress(idat)
    rows, prev, p = [], bytearray(stride), 0
    for _ in range(h):
        filt = raw[p]
        line = bytearray(raw[p + 1:p + 1 + stride])
        p += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if filt == 1:
                line[x] = (line[x] + a) & 255
            elif filt == 2:
                line[x] = (line[x] + b) & 255
            elif filt == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif filt == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = line
        if depth == 16:
            rows.append([line[2 * u * channels] << 8 | line[2 * u * channels + 1] for u in range(w)])
        else:
            rows.append([line[u * channels] for u in range(w)])
    return w, h, rows


def write_grey_png(path, w, h, rows):
    raw = b"".join(b"\x00" + bytes(r) for r in rows)
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(png)
    os.replace(tmp, path)


def mask_files(seq):
    files = []
    for line in open(os.path.join(seq, "mask.txt")):
        if line.strip() and not line.startswith("#"):
            files.append(os.path.join(seq, line.split()[1]))
    return files


def cmd_mask(seq, instance, out):
    w, h, rows = read_png(mask_files(seq)[0])
    inst = int(instance)
    write_grey_png(out, w, h, [[255 if v == inst else 0 for v in r] for r in rows])


def fmt(v, nd=3):
    return "null" if v is None else (f"{v:.{nd}f}" if isinstance(v, float) else str(v))


def check(rows, scene, line, value, ok):
    rows.append({"scene": scene, "criterion": line, "measured": value, "met": bool(ok)})


def object_rows(rows, scene, m, f1_min, pose):
    for o in m["objects"]:
        name = o["name"]
        check(rows, scene, f"{name}: own map", fmt(o["map_id"]), o["map_id"] is not None)
        if o["map_id"] is None:
            continue
        f1 = o["f1"] or 0.0
        check(rows, scene, f"{name}: F1 >= {f1_min}", fmt(f1), f1 >= f1_min)
        if not pose:
            continue
        lat = o["detection_latency_frames"]
        check(rows, scene, f"{name}: detection latency <= 2 frames", fmt(lat),
              lat is not None and lat <= 2)
        t, r = o["ate_rmse_m"], o["rot_rmse_deg"]
        check(rows, scene, f"{name}: translation RMSE <= 2 cm", fmt(t and t * 100, 2) + " cm",
              t is not None and t <= 0.02)
        check(rows, scene, f"{name}: rotation RMSE <= 2 deg", fmt(r, 2) + " deg",
              r is not None and r <= 2.0)
        cov = o["coverage"]
        check(rows, scene, f"{name}: object coverage >= 0.9 (online poses)",
              f"{fmt(cov)} (after onset {fmt(o.get('coverage_after_onset'))})",
              cov is not None and cov >= 0.9)
        hist = o.get("coverage_with_history")
        check(rows, scene, f"{name}: object coverage >= 0.9 with objects_history (before detection)",
              f"{fmt(hist)} (t RMSE {fmt(o.get('ate_rmse_with_history_m') and o['ate_rmse_with_history_m'] * 100, 2)} cm, "
              f"rot RMSE {fmt(o.get('rot_rmse_with_history_deg'), 2)} deg)",
              hist is not None and hist >= 0.9)


def scene3_rows(rows, scene, run, seq, m):
    """Relocalisation: growth while out of view, static never lost, found again on instance 2."""
    masks = mask_files(seq)
    pixels = []  # per frame: {instance: mask pixels}
    for path in masks:
        _, _, r = read_png(path)
        count = {}
        for line in r:
            for v in line:
                if v:
                    count[v] = count.get(v, 0) + 1
        pixels.append(count)
    maps = {o["map_id"] for o in m["objects"] if o["map_id"] is not None}
    check(rows, scene, "object map exists (mask init)", ",".join(map(str, sorted(maps))) or "none",
          bool(maps))
    frames = list(csv.DictReader(open(os.path.join(run, "frames.csv"))))
    lost = [r["frame"] for r in frames if r["status"] != "ok"]
    check(rows, scene, "static map never loses track", f"{len(lost)} lost frames", not lost)
    if not maps:
        return
    mid = min(maps)
    stats = {}
    for r in csv.DictReader(open(os.path.join(run, "map_stats.csv"))):
        if int(r["map"]) == mid:
            stats[int(r["frame"])] = (int(r["keyframes"]), int(r["point_landmarks"]))
    grew = []
    for k in range(1, len(pixels)):
        if sum(pixels[k].values()) == 0 and k in stats and k - 1 in stats and stats[k] > stats[k - 1]:
            grew.append(k)
    unseen = sum(1 for p in pixels if sum(p.values()) == 0)
    check(rows, scene, "object map stops growing while the box is out of view",
          f"grew in {len(grew)} of {unseen} frames without the box", not grew)
    second = next((k for k, p in enumerate(pixels) if p.get(2, 0) >= 2000), None)
    localised = []
    for r in csv.DictReader(open(os.path.join(run, "metrics.objects.csv"))):
        if int(r["gt_id"]) == 2 and int(r["map_id"]) == mid:
            localised.append(int(r["frame"]))
    after = [k for k in localised if second is not None and k >= second]
    lat = (min(after) - second) if after else None
    check(rows, scene, "relocalises within 3 frames of instance 2 (>= 2000 px)",
          f"{fmt(lat)} frames (instance 2 from frame {fmt(second)})", lat is not None and lat <= 3)


def cmd_table(out, scenes):
    rows = []
    for s in scenes:
        run = os.path.join(out, "run", s)
        seq = os.path.join(out, "seq", s)
        m = json.load(open(os.path.join(run, "metrics.json")))
        cam = m["camera"]
        contamination = [mp["contamination"] for mp in m["maps"] if mp["contamination"] is not None]
        if s in ("paper_scene1_desk_discrete", "paper_scene2_robot_toy"):
            object_rows(rows, s, m, 0.95, True)
            check(rows, s, "camera ATE <= 1.5 cm", fmt(cam["ate_rmse_m"] * 100, 2) + " cm",
                  cam["ate_rmse_m"] <= 0.015)
            check(rows, s, "camera coverage >= 0.98", fmt(cam["coverage"]), cam["coverage"] >= 0.98)
            worst = max(contamination) if contamination else None
            check(rows, s, "contamination <= 2% in every map",
                  " / ".join(fmt(c * 100, 1) for c in contamination) + " %",
                  worst is not None and worst <= 0.02)
        elif s == "paper_scene3_office_two_instances":
            scene3_rows(rows, s, run, seq, m)
        elif s == "two_objects_simultaneous":
            ids = [o["map_id"] for o in m["objects"]]
            check(rows, s, "two object maps, each on a different object", fmt(ids),
                  len(ids) == 2 and None not in ids and ids[0] != ids[1])
            object_rows(rows, s, m, 0.9, False)
        elif s == "static_only":
            n_obj = sum(1 for mp in m["maps"] if mp["map_id"] != cam["map_id"])
            check(rows, s, "no object map", f"{n_obj} object maps", n_obj == 0)
            check(rows, s, "camera ATE <= 1 cm", fmt(cam["ate_rmse_m"] * 100, 2) + " cm",
                  cam["ate_rmse_m"] <= 0.01)
        elif s == "object_dominant_view":
            n = len(m["maps"])
            check(rows, s, "two motions in two maps", f"{n} maps", n == 2)
            object_rows(rows, s, m, 0.9, False)
    lines = ["| scene | criterion | measured | met |", "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['criterion']} | {r['measured']} | {'yes' if r['met'] else 'NO'} |")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    with open(os.path.join(out, "acceptance.md"), "w") as f:
        f.write(text)
    with open(os.path.join(out, "acceptance.json"), "w") as f:
        json.dump(rows, f, indent=1)
    met = sum(r["met"] for r in rows)
    print(f"{met} of {len(rows)} criteria met")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "mask":
        cmd_mask(*sys.argv[2:])
    elif len(sys.argv) >= 4 and sys.argv[1] == "table":
        cmd_table(sys.argv[2], sys.argv[3:])
    else:
        sys.exit(__doc__)
