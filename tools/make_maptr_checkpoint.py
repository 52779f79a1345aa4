#!/usr/bin/python3
"""Writes an mmdet3d-style checkpoint with MapTR's exact parameter names and
shapes filled with seeded random tensors, or lists those names and shapes.

The names and shapes are derived here, independently of our converter's
table, from MapTR's source (hustvl/MapTR):
  projects/configs/maptr/maptr_tiny_r50_24e.py (MapTR-tiny R50 GKT 24e),
  mmdet ResNet (torchvision names) and FPN (ConvModule -> `.conv`),
  maptr/dense_heads/maptr_head.py (bev_embedding, positional_encoding,
    instance_embedding, pts_embedding, cls_branches, reg_branches,
    code_weights),
  maptr/modules/transformer.py (level_embeds [4, C], cams_embeds,
    reference_points, can_bus_mlp.{0,2,norm}),
  bevformer/modules/encoder.py + temporal_self_attention.py (BEVFormerLayer,
    TemporalSelfAttention with num_bev_queue = 2: Linear(2C, ...)),
  maptr/modules/geometry_kernel_attention.py (GeometrySptialCrossAttention
    .output_proj, .attention.{attention_weights, value_proj}),
  bevformer/modules/decoder.py (CustomMSDeformableAttention) and mmcv 1.x
    MultiheadAttention (.attn.in_proj_weight [3C, C]), FFN
    (.layers.0.0, .layers.1) and BaseTransformerLayer (.attentions, .ffns,
    .norms in operation order).

Usage:
  /usr/bin/python3 tools/make_maptr_checkpoint.py --list > names.txt
  /usr/bin/python3 tools/make_maptr_checkpoint.py --format maptrv2 --list > v2.txt
  /usr/bin/python3 tools/make_maptr_checkpoint.py --out maptr_tiny_random.pth
  /usr/bin/python3 tools/make_maptr_checkpoint.py --out small.pth --embed 32 \
      --ffn 64 --bev-h 20 --bev-w 10 --num-vec 5 --num-pts 4 --depth 18 --width 8

--list prints one "name<TAB>d0,d1,..." line per tensor (the committed
tests/train/data/maptr_tiny_r50_gkt_names.txt and maptrv2_nusc_r50_names.txt
are this output with the defaults of each --format); --out writes torch.save({"meta": {...}, "state_dict": {...}})
in the zip format, as mmcv's save_checkpoint does. The defaults are
MapTR-tiny R50 GKT (about 150 MB as float32).
"""
import argparse
import collections
import sys


def resnet(depth, width):
    """mmdet ResNet (style='pytorch') names, identical to torchvision's."""
    blocks = {18: [2, 2, 2, 2], 34: [3, 4, 6, 3], 50: [3, 4, 6, 3]}[depth]
    bottleneck = depth >= 50
    expansion = 4 if bottleneck else 1
    out = []

    def conv(name, cout, cin, k):
        out.append((name + ".weight", [cout, cin, k, k]))

    def bn(name, c):
        out.extend([(name + ".weight", [c]), (name + ".bias", [c]),
                    (name + ".running_mean", [c]), (name + ".running_var", [c]),
                    (name + ".num_batches_tracked", [])])

    conv("conv1", width, 3, 7)
    bn("bn1", width)
    cin = width
    for s, n in enumerate(blocks):
        planes = width * 2 ** s
        for b in range(n):
            p = "layer%d.%d." % (s + 1, b)
            stride = 2 if (b == 0 and s > 0) else 1
            if bottleneck:
                conv(p + "conv1", planes, cin, 1)
                bn(p + "bn1", planes)
                conv(p + "conv2", planes, planes, 3)
                bn(p + "bn2", planes)
                conv(p + "conv3", planes * expansion, planes, 1)
                bn(p + "bn3", planes * expansion)
            else:
                conv(p + "conv1", planes, cin, 3)
                bn(p + "bn1", planes)
                conv(p + "conv2", planes, planes, 3)
                bn(p + "bn2", planes)
            if b == 0 and (stride != 1 or cin != planes * expansion):
                conv(p + "downsample.0", planes * expansion, cin, 1)
                bn(p + "downsample.1", planes * expansion)
            cin = planes * expansion
    return [("img_backbone." + k, s) for k, s in out], cin


def linear(name, cout, cin):
    return [(name + ".weight", [cout, cin]), (name + ".bias", [cout])]


def layer_norm(name, c):
    return [(name + ".weight", [c]), (name + ".bias", [c])]


def ffn(name, c, hidden):
    return linear(name + ".layers.0.0", hidden, c) + linear(name + ".layers.1", c, hidden)


def maptr_names(a):
    C, F = a.embed, a.ffn
    names, c_out = resnet(a.depth, a.width)
    # FPN(in_channels=[2048], out_channels=C, num_outs=1): one lateral 1x1
    # and one 3x3 output conv, both ConvModule with bias (no norm).
    names += [("img_neck.lateral_convs.0.conv.weight", [C, c_out, 1, 1]),
              ("img_neck.lateral_convs.0.conv.bias", [C]),
              ("img_neck.fpn_convs.0.conv.weight", [C, C, 3, 3]),
              ("img_neck.fpn_convs.0.conv.bias", [C])]
    h = "pts_bbox_head."
    for i in range(a.dec_layers):
        names += [(h + "cls_branches.%d.%s" % (i, k), s) for k, s in
                  linear("0", C, C) + layer_norm("1", C) + linear("3", C, C) +
                  layer_norm("4", C) + linear("6", a.num_classes, C)]
    for i in range(a.dec_layers):
        names += [(h + "reg_branches.%d.%s" % (i, k), s) for k, s in
                  linear("0", C, C) + linear("2", C, C) + linear("4", 2, C)]
    names += [(h + "code_weights", [4]),
              (h + "bev_embedding.weight", [a.bev_h * a.bev_w, C]),
              (h + "instance_embedding.weight", [a.num_vec, 2 * C]),
              (h + "pts_embedding.weight", [a.num_pts, 2 * C]),
              (h + "positional_encoding.row_embed.weight", [a.bev_h, C // 2]),
              (h + "positional_encoding.col_embed.weight", [a.bev_w, C // 2])]
    t = h + "transformer."
    names += [(t + "level_embeds", [4, C]), (t + "cams_embeds", [a.num_cams, C])]
    names += linear(t + "reference_points", 2, C)
    names += linear(t + "can_bus_mlp.0", C // 2, 18) + linear(t + "can_bus_mlp.2", C, C // 2)
    names += layer_norm(t + "can_bus_mlp.norm", C)
    tsa_heads, tsa_points, queue = 8, 4, 2
    gkt_heads, kernel = 4, 3 * 5
    for i in range(a.enc_layers):
        e = t + "encoder.layers.%d." % i
        names += linear(e + "attentions.0.sampling_offsets", queue * tsa_heads * tsa_points * 2,
                        2 * C)
        names += linear(e + "attentions.0.attention_weights", queue * tsa_heads * tsa_points,
                        2 * C)
        names += linear(e + "attentions.0.value_proj", C, C)
        names += linear(e + "attentions.0.output_proj", C, C)
        names += linear(e + "attentions.1.output_proj", C, C)
        names += linear(e + "attentions.1.attention.attention_weights", gkt_heads * kernel, C)
        names += linear(e + "attentions.1.attention.value_proj", C, C)
        names += ffn(e + "ffns.0", C, F)
        for n in range(3):
            names += layer_norm(e + "norms.%d" % n, C)
    heads, points = 8, 4
    for i in range(a.dec_layers):
        d = t + "decoder.layers.%d." % i
        names += [(d + "attentions.0.attn.in_proj_weight", [3 * C, C]),
                  (d + "attentions.0.attn.in_proj_bias", [3 * C])]
        names += linear(d + "attentions.0.attn.out_proj", C, C)
        names += linear(d + "attentions.1.sampling_offsets", heads * points * 2, C)
        names += linear(d + "attentions.1.attention_weights", heads * points, C)
        names += linear(d + "attentions.1.value_proj", C, C)
        names += linear(d + "attentions.1.output_proj", C, C)
        names += ffn(d + "ffns.0", C, F)
        for n in range(3):
            names += layer_norm(d + "norms.%d" % n, C)
    return names


def conv2d(name, cout, cin, k, bias):
    out = [(name + ".weight", [cout, cin, k, k])]
    return out + ([(name + ".bias", [cout])] if bias else [])


def batch_norm(name, c):
    return [(name + ".weight", [c]), (name + ".bias", [c]), (name + ".running_mean", [c]),
            (name + ".running_var", [c]), (name + ".num_batches_tracked", [])]


def maptrv2_names(a):
    """MapTRv2 R50 nuScenes (branch maptrv2, projects/configs/maptrv2/
    maptrv2_nusc_r50_24ep.py): MapTR's backbone, neck, head and transformer
    tensors, MapTRv2Head's aux segmentation heads and 50 + 300 instance
    queries, the LSSTransform encoder (maptr/modules/encoder.py: BEVDepth
    DepthNet with ASPP, no DCN; grid constants dx / bx / nx; a 3-conv
    downsample block) and DecoupledDetrTransformerDecoderLayer decoders
    (two MultiheadAttention, then CustomMSDeformableAttention; 4 norms)."""
    C, F, M = a.embed, a.ffn, a.aspp_mid
    D = int(round((35.0 - 1.0) / 0.5))
    names = [(k, s) for k, s in maptr_names(a)
             if ".encoder." not in k and ".decoder." not in k and "bev_embedding" not in k]
    names = [(k, [a.num_vec + a.num_o2m, 2 * C] if k.endswith("instance_embedding.weight") else s)
             for k, s in names]
    h = "pts_bbox_head."
    for head in ("seg_head", "pv_seg_head"):
        names += conv2d(h + head + ".0", C, C, 3, False) + conv2d(h + head + ".2", 1, C, 1, True)
    # SimpleLoss wraps nn.BCEWithLogitsLoss(pos_weight=Tensor([w])): its
    # pos_weight buffer is saved with the model (weight=None is not).
    for loss in ("loss_seg", "loss_pv_seg"):
        names += [(h + loss + ".loss_fn.pos_weight", [1])]
    e = h + "transformer.encoder."
    names += [(e + "dx", [3]), (e + "bx", [3]), (e + "nx", [3])]
    d = e + "depth_net."
    names += conv2d(d + "reduce_conv.0", C, C, 3, True) + batch_norm(d + "reduce_conv.1", C)
    names += conv2d(d + "context_conv", C, C, 1, True)
    names += batch_norm(d + "bn", 22)
    for mlp in ("depth_mlp", "context_mlp"):
        names += linear(d + mlp + ".fc1", C, 22) + linear(d + mlp + ".fc2", C, C)
    for se in ("depth_se", "context_se"):
        names += conv2d(d + se + ".conv_reduce", C, C, 1, True)
        names += conv2d(d + se + ".conv_expand", C, C, 1, True)
    for b in range(3):
        p = d + "depth_conv.%d." % b
        names += conv2d(p + "conv1", C, C, 3, False) + batch_norm(p + "bn1", C)
        names += conv2d(p + "conv2", C, C, 3, False) + batch_norm(p + "bn2", C)
    p = d + "depth_conv.3."
    for i, k in enumerate([1, 3, 3, 3]):
        names += conv2d(p + "aspp%d.atrous_conv" % (i + 1), M, C, k, False)
        names += batch_norm(p + "aspp%d.bn" % (i + 1), M)
    names += conv2d(p + "global_avg_pool.1", M, C, 1, False) + batch_norm(p + "global_avg_pool.2", M)
    names += conv2d(p + "conv1", C, 5 * M, 1, False) + batch_norm(p + "bn1", C)
    names += conv2d(d + "depth_conv.4", D, C, 1, True)
    for i in (0, 3, 6):
        names += conv2d(e + "downsample.%d" % i, C, C, 3, False)
        names += batch_norm(e + "downsample.%d" % (i + 1), C)
    heads, points = 8, 4
    t = h + "transformer."
    for i in range(a.dec_layers):
        q = t + "decoder.layers.%d." % i
        for j in range(2):
            names += [(q + "attentions.%d.attn.in_proj_weight" % j, [3 * C, C]),
                      (q + "attentions.%d.attn.in_proj_bias" % j, [3 * C])]
            names += linear(q + "attentions.%d.attn.out_proj" % j, C, C)
        names += linear(q + "attentions.2.sampling_offsets", heads * points * 2, C)
        names += linear(q + "attentions.2.attention_weights", heads * points, C)
        names += linear(q + "attentions.2.value_proj", C, C)
        names += linear(q + "attentions.2.output_proj", C, C)
        names += ffn(q + "ffns.0", C, F)
        for n in range(4):
            names += layer_norm(q + "norms.%d" % n, C)
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--list", action="store_true", help="print names and shapes")
    ap.add_argument("--out", help="checkpoint to write")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--embed", type=int, default=256)
    ap.add_argument("--ffn", type=int, default=512)
    ap.add_argument("--bev-h", type=int, default=200)
    ap.add_argument("--bev-w", type=int, default=100)
    ap.add_argument("--num-vec", type=int, default=50)
    ap.add_argument("--num-pts", type=int, default=20)
    ap.add_argument("--num-classes", type=int, default=3)
    ap.add_argument("--num-cams", type=int, default=6)
    ap.add_argument("--enc-layers", type=int, default=1)
    ap.add_argument("--dec-layers", type=int, default=6)
    ap.add_argument("--depth", type=int, default=50)
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--format", choices=["maptr", "maptrv2"], default="maptr")
    ap.add_argument("--num-o2m", type=int, default=300, help="maptrv2 one-to-many queries")
    ap.add_argument("--aspp-mid", type=int, default=96, help="maptrv2 DepthNet ASPP width")
    a = ap.parse_args()
    names = maptr_names(a) if a.format == "maptr" else maptrv2_names(a)
    if a.list:
        for k, s in names:
            sys.stdout.write("%s\t%s\n" % (k, ",".join(str(d) for d in s)))
    if a.out:
        import torch
        g = torch.Generator().manual_seed(a.seed)
        sd = collections.OrderedDict()
        for k, s in names:
            if k.endswith("num_batches_tracked"):
                sd[k] = torch.tensor(int(torch.randint(0, 1000, [1], generator=g)))
            elif k.endswith("running_var"):
                sd[k] = torch.rand(s, generator=g) + 0.5
            else:
                sd[k] = torch.randn(s, generator=g) * 0.1
        meta = {"mmcv_version": "1.4.0", "config": "maptr_tiny_r50_24e.py (random weights)",
                "epoch": 24, "iter": 0, "CLASSES": ("divider", "ped_crossing", "boundary")}
        torch.save({"meta": meta, "state_dict": sd}, a.out)
    if not a.list and not a.out:
        ap.error("give --list or --out")


if __name__ == "__main__":
    main()
