#!/usr/bin/env python3
"""Replays a `dtcl train --dump-step DIR` record with MapTR's rules for the
detection terms, written from MapTR's source (maptr_head.py loss_single,
maptr_assigner.py, map_loss.py, mmdet FocalLoss / FocalLossCost):

  assignment   cost = 2 * focal cost at the GT class (alpha 0.25, gamma 2,
               eps 1e-12) + 5 * min over orderings of the L1 distance between
               the flattened normalised points (OrderedPtsL1Cost); an exact
               min-cost assignment (scipy's linear_sum_assignment there)
  loss_cls     sigmoid focal loss summed over queries x classes / N   (x 2)
  loss_pts     L1 of the matched points, normalised, in the matched ordering / N  (x 5)
  loss_dir     1 - cos between consecutive segments in metres, matched / N  (x 0.005)
  N            max(matched GT of the record, 1) (one process: reduce_mean = itself)

and compares each term (relative 1e-4) and each layer's assignment with the
record. Prints one line per term and `N passed, M failed`; exits 1 on any
difference. Needs python3 with torch (Debian's python3-torch).

  /usr/bin/python3 tools/replay_step.py DIR --pc-range -15 -30 15 30
"""
import argparse
import json
import math
import os
import sys

import numpy as np
import torch


def hungarian(cost):
    """Min-cost assignment of min(n, m) pairs of cost [n, m] (Kuhn-Munkres
    with potentials, as scipy's linear_sum_assignment for a rectangular
    matrix). Returns col[row], -1 for a row left out."""
    n, m = cost.shape
    if n > m:
        row_of_col = hungarian(cost.T)
        col = [-1] * n
        for j, i in enumerate(row_of_col):
            col[i] = j
        return col
    inf = float("inf")
    u = [0.0] * (n + 1)
    v = [0.0] * (m + 1)
    p = [0] * (m + 1)
    way = [0] * (m + 1)
    a = cost.tolist()
    for i in range(1, n + 1):
        p[0] = i
        j0 = 0
        minv = [inf] * (m + 1)
        used = [False] * (m + 1)
        while True:
            used[j0] = True
            i0 = p[j0]
            delta = inf
            j1 = 0
            for j in range(1, m + 1):
                if not used[j]:
                    cur = a[i0 - 1][j - 1] - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j] = cur
                        way[j] = j0
                    if minv[j] < delta:
                        delta = minv[j]
                        j1 = j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while True:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
            if j0 == 0:
                break
    col = [-1] * n
    for j in range(1, m + 1):
        if p[j] != 0:
            col[p[j] - 1] = j - 1
    return col


def normalise(pts, r):
    x = (pts[..., 0] - r[0]) / (r[2] - r[0])
    y = (pts[..., 1] - r[1]) / (r[3] - r[1])
    return torch.stack([x, y], -1)


def denormalise(pts, r):
    x = pts[..., 0] * (r[2] - r[0]) + r[0]
    y = pts[..., 1] * (r[3] - r[1]) + r[1]
    return torch.stack([x, y], -1)


def focal_cost(logits, labels, alpha=0.25, gamma=2.0, eps=1e-12):
    p = logits.sigmoid()
    neg = -(1 - p + eps).log() * (1 - alpha) * p.pow(gamma)
    pos = -(p + eps).log() * alpha * (1 - p).pow(gamma)
    return pos[:, labels] - neg[:, labels]


def focal_loss_sum(logits, target, alpha=0.25, gamma=2.0):
    p = logits.sigmoid()
    pt = (1 - p) * target + p * (1 - target)
    w = (alpha * target + (1 - alpha) * (1 - target)) * pt.pow(gamma)
    ce = torch.nn.functional.binary_cross_entropy_with_logits(logits, target, reduction="none")
    return (ce * w).sum()


def cosine_embedding(a, b, eps=1e-12):
    """torch's CosineEmbeddingLoss with target 1: 1 - cos, EPSILON inside the norms."""
    prod = (a * b).sum(-1)
    return 1 - prod / ((a * a).sum(-1) + eps).mul((b * b).sum(-1) + eps).sqrt()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--pc-range", type=float, nargs=4, default=[-15.0, -30.0, 15.0, 30.0],
                    metavar=("XMIN", "YMIN", "XMAX", "YMAX"))
    ap.add_argument("--weights", type=float, nargs=3, default=[2.0, 5.0, 0.005],
                    metavar=("CLS", "PTS", "DIR"))
    ap.add_argument("--layer-weights", type=float, nargs="*", default=None)
    args = ap.parse_args()
    d = args.dir
    r = args.pc_range
    with open(os.path.join(d, "index.json")) as f:
        index = json.load(f)
    load = lambda name: torch.from_numpy(np.load(os.path.join(d, name)))
    cls = load("pred_cls.npy").double()    # [L, B, Q, C]
    pts = load("pred_pts.npy").double()    # [L, B, Q, P, 2]
    L, B, Q, C = cls.shape
    labels = [load(f"s{s}_gt_labels.npy") for s in range(B)]
    shifts = [load(f"s{s}_gt_shifts.npy").double() for s in range(B)]
    n_pos = sum(min(Q, int(l.numel())) for l in labels)
    N = max(float(n_pos), 1.0)
    lw = args.layer_weights or [1.0] * L
    passed = failed = 0

    def check(name, ours, theirs):
        nonlocal passed, failed
        ok = abs(ours - theirs) <= 1e-4 * max(abs(theirs), 1e-8) + 1e-9
        print(f"{'ok  ' if ok else 'FAIL'} {name}: record {ours:.9g}, MapTR's rule {theirs:.9g}")
        passed += ok
        failed += not ok

    check("num_pos", float(index["num_pos"]), N)
    for l in range(L):
        target = torch.zeros(B, Q, C, dtype=torch.double)
        pred_m, tgt_m = [], []
        same = True
        for b in range(B):
            g = labels[b].numel()
            if g == 0:
                continue
            # The assigner runs in float32, as MapTR's does: near-equal
            # orderings are told apart as there.
            gt_n = normalise(shifts[b].float(), r)           # [G, S, P, 2]
            S = gt_n.shape[1]
            cc = focal_cost(cls[l, b].float(), labels[b]) * 2.0   # [Q, G]
            pc = torch.cdist(pts[l, b].float().reshape(Q, -1), gt_n.reshape(g * S, -1), p=1)
            pc = pc.view(Q, g, S)
            best, order = pc.min(-1)
            cost = (cc + 5.0 * best).double()
            col = hungarian(cost.t().numpy())                 # query of each GT
            rec = load(f"assign_l{l}_s{b}.npy")
            if [int(x) for x in rec[:, 0]] != col:
                # Another assignment of the same total cost (identical GT
                # instances, say) is a tie, not a difference: either is a
                # minimum of linear_sum_assignment.
                ours = sum(float(cost[int(rec[gi, 0]), gi]) for gi in range(g) if rec[gi, 0] >= 0)
                best_total = sum(float(cost[col[gi], gi]) for gi in range(g) if col[gi] >= 0)
                if abs(ours - best_total) <= 1e-9 * max(1.0, abs(best_total)):
                    print(f"tie  layer {l} sample {b}: an equal-cost assignment ({best_total:.9g})")
                    col = [int(x) for x in rec[:, 0]]
                else:
                    same = False
            for gi in range(g):
                q = col[gi]
                if q < 0:  # more instances than queries: this one is unmatched
                    same &= int(rec[gi, 0]) == -1
                    continue
                if int(rec[gi, 0]) != q or int(rec[gi, 1]) != int(order[q, gi]):
                    same = False
                target[b, q, labels[b][gi]] = 1.0
                pred_m.append(pts[l, b, q])
                tgt_m.append(shifts[b][gi, order[q, gi]])
        passed += same
        failed += not same
        print(f"{'ok  ' if same else 'FAIL'} layer {l} assignment")
        prefix = "" if l == L - 1 else f"d{l}."
        w = args.weights
        check(prefix + "loss_cls", index["terms"][prefix + "loss_cls"],
              float(focal_loss_sum(cls[l], target)) / N * w[0] * lw[l])
        if pred_m:
            pm = torch.stack(pred_m)
            tm = torch.stack(tgt_m)
            check(prefix + "loss_pts", index["terms"][prefix + "loss_pts"],
                  float((pm - normalise(tm, r)).abs().sum()) / N * w[1] * lw[l])
            dp = denormalise(pm, r)
            ep, et = dp[:, 1:] - dp[:, :-1], tm[:, 1:] - tm[:, :-1]
            check(prefix + "loss_dir", index["terms"][prefix + "loss_dir"],
                  float(cosine_embedding(ep, et).sum()) / N * w[2] * lw[l])
    total = sum(v for k, v in index["terms"].items())
    check("total", float(index["total"]), total)
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
