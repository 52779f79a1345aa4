#!/usr/bin/python3
"""An independent Python reference of MapTR's Chamfer-AP protocol.

Written from the protocol description in ../shared/spec/eval.md (not from
MapTR's code), with numpy + shapely for the buffer gate, to produce golden
values for tests/eval/reference_parity_test.cpp:

    dtcl eval --synthetic 300 --gt /tmp/gt.json --results /tmp/res.json
    /usr/bin/python3 tools/maptr_eval_reference.py /tmp/gt.json /tmp/res.json

Prints {"AP": {class: [ap per threshold]}, "mAP": m} as JSON with repr floats.
Score ties are broken in input order (stable sorts), as in our evaluator.
"""
import json
import sys

import numpy as np
from shapely.geometry import CAP_STYLE, JOIN_STYLE, LineString

CLASSES = ["divider", "ped_crossing", "boundary"]
THRESHOLDS = [0.5, 1.0, 1.5]
NUM_PTS = 100


def resample(pts):
    line = LineString(pts)
    dists = np.linspace(0, line.length, NUM_PTS)
    return np.array([list(line.interpolate(d).coords)[0] for d in dists])


def pair_cd(p, g):
    diff = p[:, None, :] - g[None, :, :]
    d = np.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1])
    return (d.min(0).mean() + d.min(1).mean()) / 2.0


def buffers(lines):
    return [LineString(x).buffer(2.0, cap_style=CAP_STYLE.flat,
                                 join_style=JOIN_STYLE.mitre) for x in lines]


def best_matches(preds, gts):
    """Per prediction: its nearest gated-in GT and that distance (100 if none)."""
    if len(gts) == 0 or len(preds) == 0:
        return np.zeros(len(preds), dtype=int), np.full(len(preds), 100.0)
    pb, gb = buffers(preds), buffers(gts)
    dist = np.full((len(preds), len(gts)), 100.0)
    for i in range(len(preds)):
        for j in range(len(gts)):
            if pb[i].intersects(gb[j]):
                dist[i, j] = pair_cd(preds[i], gts[j])
    return dist.argmin(1), dist.min(1)


def tp_flags(scores, num_gts, best, best_d, thr):
    """TP (1) / FP (0) per prediction of one sample and class."""
    tp = np.zeros(len(scores), dtype=np.float32)
    taken = np.zeros(num_gts, dtype=bool)
    for i in np.argsort(-np.asarray(scores), kind="stable"):
        if best_d[i] <= thr and not taken[best[i]]:
            taken[best[i]] = True
            tp[i] = 1
    return tp


def voc_area_ap(rec, prec):
    mrec = np.concatenate([np.zeros(1, np.float32), rec, np.ones(1, np.float32)])
    mpre = np.concatenate([np.zeros(1, np.float32), prec, np.zeros(1, np.float32)])
    for i in range(len(mpre) - 1, 0, -1):
        mpre[i - 1] = max(mpre[i - 1], mpre[i])
    idx = np.where(mrec[1:] != mrec[:-1])[0]
    return np.float32(np.sum((mrec[idx + 1] - mrec[idx]) * mpre[idx + 1]))


def main(gt_path, res_path):
    gts = {s["sample_token"]: s["vectors"] for s in json.load(open(gt_path))["GTs"]}
    res = json.load(open(res_path))["results"]
    if isinstance(res, list):
        res = {s["sample_token"]: s["vectors"] for s in res}
    tokens = list(gts.keys())
    out = {"AP": {}, "mAP": 0.0}
    eps = np.finfo(np.float32).eps
    all_aps = np.zeros((len(THRESHOLDS), len(CLASSES)))
    for c, name in enumerate(CLASSES):
        per_sample = []
        num_gts = 0
        for tok in tokens:
            g = [resample(v["pts"]) for v in gts[tok] if v["type"] == c]
            pv = [v for v in res[tok] if v["type"] == c and len(v["pts"]) >= 2]
            p = [resample(v["pts"]) for v in pv]
            s = [v["confidence_level"] for v in pv]
            num_gts += len(g)
            per_sample.append((s, len(g)) + best_matches(p, g))
        scores = np.array([x for s, _, _, _ in per_sample for x in s])
        order = np.argsort(-scores, kind="stable")
        for t, thr in enumerate(THRESHOLDS):
            tp = np.concatenate([tp_flags(*x, thr) for x in per_sample] +
                                [np.zeros(0, np.float32)])[order]
            fp = (1 - tp).astype(np.float32)
            tp, fp = np.cumsum(tp), np.cumsum(fp)
            rec = tp / np.maximum(num_gts, eps)
            prec = tp / np.maximum(tp + fp, eps)
            all_aps[t, c] = voc_area_ap(rec.astype(np.float32), prec.astype(np.float32))
        out["AP"][name] = [float(x) for x in all_aps[:, c]]
    out["mAP"] = float(all_aps.mean(0).mean())
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
