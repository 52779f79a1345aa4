#!/usr/bin/env python3
"""Checks the include graph of src/ against the layer table (docs/CONTRIBUTING.md).

Every `#include "x/y.h"` under src/ is one edge from the including file's
layer (its first folder) to the included header's layer. The check fails when

  1. a file includes a header of a layer ranked above its own, or of another
     layer of the same rank (eval / data, synth / vis / models,
     weights / predict / losses are siblings: neither sees the other);
  2. a quoted include names no file under src/ (or, for the CLI, under
     bench/: the `dtcl bench` command runs the kernel benchmarks);
  3. inside a layer, the graph of its rooms has a cycle: a room is a
     subfolder (src/data/nuscenes) or, for a layer's top-level files and
     for a flat layer such as src/train, one concept (x.h + x.cpp). A cycle
     means some arrow points up inside the layer.

It prints the files per folder, the edges between layers and between the
rooms of each layer, then every violation, and exits 1 if there is one.

  python3 tools/check_layers.py            # from the repository root
  python3 tools/check_layers.py --src DIR  # another tree
  python3 tools/check_layers.py --self-test

Run by ctest as `layers` and `layers_self_test` (tests/CMakeLists.txt).
"""

import argparse
import collections
import os
import re
import sys

# Bottom to top; layers of one rank are siblings.
LAYER_RANKS = [
    ["core"],
    ["ops"],
    ["writers"],
    ["eval", "data"],
    ["synth", "vis", "models"],
    ["weights", "predict", "losses"],
    ["train"],
    ["cli"],
]
RANK = {layer: r for r, layers in enumerate(LAYER_RANKS) for layer in layers}

# Folders outside src/ that a layer may include from: folder -> the layers allowed.
OUTSIDE = {"bench": {"cli"}}

# Cycles inside a layer that are known and not yet taken apart, each with why.
# A cycle not listed here fails; src/data and src/train have none.
KNOWN_CYCLES = {}
STRICT_LAYERS = {"data", "train"}

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)
SOURCE_EXT = (".h", ".hpp", ".cpp", ".cc", ".inc")


def source_files(src):
    """Paths relative to src of every C++ file below it, sorted."""
    out = []
    for root, dirs, files in os.walk(src):
        dirs.sort()
        for f in sorted(files):
            if f.endswith(SOURCE_EXT):
                out.append(os.path.relpath(os.path.join(root, f), src).replace(os.sep, "/"))
    return out


def layer_of(path):
    return path.split("/", 1)[0] if "/" in path else ""


def room_of(path):
    """The unit the in-layer cycle check works on: a subfolder, or a concept."""
    parts = path.split("/")
    if len(parts) > 2:
        return "/".join(parts[:2]) + "/"
    return os.path.splitext(path)[0]


def find_cycles(nodes, edges):
    """Strongly connected components with more than one node (Tarjan)."""
    index, low, on_stack, stack, comps = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    sys.setrecursionlimit(max(1000, 4 * len(nodes)))
    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return comps


def check(src):
    files = source_files(src)
    known = set(files)
    outside = {}
    for folder in OUTSIDE:
        root = os.path.join(src, "..", folder)
        if os.path.isdir(root):
            for f in source_files(root):
                outside[f] = folder
    violations = []
    per_folder = collections.Counter(os.path.dirname(f) or "." for f in files)
    layer_edges = collections.Counter()
    room_edges = collections.defaultdict(lambda: collections.defaultdict(set))
    room_nodes = collections.defaultdict(set)
    witness = {}

    for f in files:
        layer = layer_of(f)
        if layer and layer not in RANK:
            violations.append(f"{f}: folder '{layer}' is in no layer of the table")
            continue
        if layer:
            room_nodes[layer].add(room_of(f))
        with open(os.path.join(src, f), encoding="utf-8", errors="replace") as fh:
            text = fh.read()
        for line_no, inc in ((text.count("\n", 0, m.start()) + 1, m.group(1))
                             for m in INCLUDE.finditer(text)):
            if inc not in known and inc in outside:
                if layer not in OUTSIDE[outside[inc]]:
                    violations.append(f"{f}:{line_no}: includes \"{inc}\" from "
                                      f"{outside[inc]}/, which only {sorted(OUTSIDE[outside[inc]])} may")
                else:
                    layer_edges[(layer, outside[inc] + "/")] += 1
                continue
            if inc not in known:
                violations.append(f"{f}:{line_no}: includes \"{inc}\", which is no file under src/")
                continue
            to = layer_of(inc)
            if not layer or not to:
                continue
            if to != layer:
                layer_edges[(layer, to)] += 1
                if RANK[to] >= RANK[layer]:
                    kind = "a layer above" if RANK[to] > RANK[layer] else "a sibling layer"
                    violations.append(f"{f}:{line_no}: layer '{layer}' includes \"{inc}\" of "
                                      f"{kind} ('{to}')")
                continue
            a, b = room_of(f), room_of(inc)
            if a != b:
                room_edges[layer][a].add(b)
                witness.setdefault((a, b), f"{f}:{line_no} -> {inc}")

    print(f"check_layers: {len(files)} files under {src}")
    print("files per folder:")
    for folder in sorted(per_folder):
        print(f"  {folder:28s} {per_folder[folder]:4d}")
    print("includes between layers (from -> to: count):")
    notes = []
    for (a, b), n in sorted(layer_edges.items(), key=lambda kv: (-RANK[kv[0][0]], kv[0])):
        print(f"  {a:8s} -> {b:8s} {n:4d}")
    for layer in sorted(room_nodes, key=lambda l: (RANK[l], l)):
        edges = room_edges[layer]
        n_edges = sum(len(v) for v in edges.values())
        folders = sorted(r for r in room_nodes[layer] if r.endswith("/"))
        print(f"layer {layer}: {len(room_nodes[layer])} rooms, {n_edges} edges between them")
        for a in folders:
            outs = sorted({b for b in edges.get(a, ()) if b != a})
            if outs:
                print(f"  {a} -> {', '.join(outs)}")
        for comp in find_cycles(room_nodes[layer], edges):
            members = set(comp)
            arrows = [witness[(a, b)] for a in comp for b in sorted(edges.get(a, ()))
                      if b in members]
            text = f"layer '{layer}': include cycle between {', '.join(comp)} (" + "; ".join(
                arrows) + ")"
            why = KNOWN_CYCLES.get(tuple(comp))
            if why and layer not in STRICT_LAYERS:
                notes.append(f"{text}; known: {why}")
            else:
                violations.append(text)

    if notes:
        print(f"check_layers: {len(notes)} known cycle(s) left (KNOWN_CYCLES):")
        for n in notes:
            print(f"  {n}")

    if violations:
        print(f"check_layers: {len(violations)} violation(s):")
        for v in violations:
            print(f"  {v}")
        return 1
    left = f" but the {len(notes)} known one(s) above" if notes else ""
    print(f"check_layers: no include points up or sideways, no cycle inside a layer{left}")
    return 0


def self_test():
    """The checker on small trees: a clean one passes, each kind of violation fails."""
    import contextlib
    import io
    import tempfile

    def run(tree):
        with tempfile.TemporaryDirectory() as d:
            for path, includes in tree.items():
                full = os.path.join(d, "src", path)
                os.makedirs(os.path.dirname(full), exist_ok=True)
                with open(full, "w", encoding="utf-8") as fh:
                    fh.write("".join(f'#include "{i}"\n' for i in includes))
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                rc = check(os.path.join(d, "src"))
            return rc, out.getvalue()

    clean = {"core/a.h": [], "models/m.h": ["core/a.h"], "data/x/r.h": ["data/d.h"],
             "data/d.h": ["core/a.h"], "train/t.cpp": ["train/t.h", "models/m.h"], "train/t.h": []}
    cases = {
        "clean": ({}, 0, "no include points up"),
        "up": ({"core/b.h": ["models/m.h"]}, 1, "of a layer above ('models')"),
        "sideways": ({"eval/e.h": ["data/d.h"]}, 1, "of a sibling layer ('data')"),
        "missing": ({"core/c.h": ["core/nope.h"]}, 1, "which is no file under src/"),
        "folder cycle": ({"data/d.h": ["data/x/r.h"]}, 1, "cycle between data/d, data/x/"),
        "concept cycle": ({"train/u.h": [], "train/u.cpp": ["train/t.h"],
                           "train/t.cpp": ["train/u.h"]}, 1, "cycle between train/t, train/u"),
    }
    failed = 0
    for name, (change, want_rc, want_text) in cases.items():
        rc, text = run({**clean, **change})
        ok = rc == want_rc and want_text in text
        failed += not ok
        print(f"self-test {name}: {'ok' if ok else 'FAILED'} (rc {rc})")
        if not ok:
            print(text)
    return 1 if failed else 0


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--src", default=os.path.join(here, "..", "src"), help="the src/ folder")
    ap.add_argument("--self-test", action="store_true", help="check the checker on small trees")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    return check(os.path.normpath(args.src))


if __name__ == "__main__":
    sys.exit(main())
