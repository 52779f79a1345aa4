#!/usr/bin/env python3
"""Writes src/data/nuscenes/geographic_splits.cpp from data/splits/nuscenes_geographic.json.

Run from the repository root:  /usr/bin/python3 tools/gen_geographic_splits.py
"""
import json
import pathlib

root = pathlib.Path(__file__).resolve().parent.parent
src = json.loads((root / "data/splits/nuscenes_geographic.json").read_text())


def numbers(names):
    out = []
    for n in names:
        assert n.startswith("scene-") and len(n) == 10, n
        out.append(int(n[6:]))
    return out


def rows(nums):
    lines, line = [], "     "
    for n in nums:
        item = " %d," % n
        if len(line) + len(item) > 98:
            lines.append(line)
            line = "     "
        line += item
    lines.append(line)
    return "\n".join(lines)


body = []
for split in ("train", "val"):
    body.append('    {"%s",\n     {\n%s\n     }},' % (split, rows(numbers(src[split]))))
text = """// StreamMapNet's geographic nuScenes split, built in (data.split_scheme:
// geographic): split name -> scene numbers (scene-%%04d). Generated from
// data/splits/nuscenes_geographic.json by tools/gen_geographic_splits.py;
// data/splits/README.md names the source. Do not edit by hand.
#include "data/nuscenes/geographic_splits.h"

namespace dtcl::data::nusc {

const std::map<std::string, std::vector<int>>& geographic_split_numbers() {
  static const std::map<std::string, std::vector<int>> splits = {
%s
  };
  return splits;
}

}  // namespace dtcl::data::nusc
""" % "\n".join(body)
(root / "src/data/nuscenes/geographic_splits.cpp").write_text(text)
