#!/usr/bin/env python3
"""Turns StreamMapNet's Argoverse 2 log lists into a dtcl splits file.

StreamMapNet's location-disjoint Argoverse 2 split is two text files of log
ids, one per line (tools/data_converter/av2_train_split.txt and
av2_val_split.txt in its repository). This writes them as the "geographic"
object of a splits file, which `data.split_scheme: geographic` with
`data.splits_file: FILE` reads for `dataset: av2` (data/splits/README.md):

  python3 tools/av2_split_lists.py av2_train_split.txt av2_val_split.txt \
      --out data/splits/av2_geographic.json

The log ids are checked (the 8-4-4-4-12 hex form of Argoverse 2's, no id
twice, no id in both lists); the file is written atomically.
"""
import argparse
import json
import os
import re
import sys
import tempfile

LOG_ID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")


def read_ids(path):
    ids = []
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            text = line.strip()
            if not text:
                continue
            if not LOG_ID.match(text):
                sys.exit(f"{path}:{number}: expected an Argoverse 2 log id "
                         f"(8-4-4-4-12 lowercase hex), got '{text}'")
            ids.append(text)
    seen = set()
    for i in ids:
        if i in seen:
            sys.exit(f"{path}: log '{i}' is listed twice")
        seen.add(i)
    if not ids:
        sys.exit(f"{path}: no log ids")
    return ids


def self_test():
    """The conversion and its refusals on small lists (ctest av2_split_lists)."""
    import subprocess
    a = "0a1b2c3d-0000-4000-8000-00000000000%d"
    with tempfile.TemporaryDirectory() as d:
        def write(name, lines):
            path = os.path.join(d, name)
            with open(path, "w", encoding="utf-8") as f:
                f.write("\n".join(lines) + "\n")
            return path

        def run(train, val):
            out = os.path.join(d, "splits.json")
            r = subprocess.run([sys.executable, __file__, train, val, "--out", out],
                               capture_output=True, text=True)
            return r.returncode, r.stderr.strip(), out

        train = write("t.txt", [a % 1, "", a % 2])
        val = write("v.txt", [a % 3])
        rc, err, out = run(train, val)
        assert rc == 0, err
        doc = json.load(open(out, encoding="utf-8"))
        assert doc["geographic"] == {"train": [a % 1, a % 2], "val": [a % 3]}, doc
        rc, err, _ = run(train, write("bad.txt", ["scene-0001"]))
        assert rc == 1 and "bad.txt:1: expected an Argoverse 2 log id" in err, err
        rc, err, _ = run(train, write("dup.txt", [a % 3, a % 3]))
        assert rc == 1 and "is listed twice" in err, err
        rc, err, _ = run(train, write("shared.txt", [a % 2]))
        assert rc == 1 and "the split must be disjoint" in err, err
    print("av2_split_lists self-test: ok")


def main():
    if sys.argv[1:] == ["--self-test"]:
        self_test()
        return
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("train", help="av2_train_split.txt")
    parser.add_argument("val", help="av2_val_split.txt")
    parser.add_argument("--out", required=True, help="the splits file to write")
    args = parser.parse_args()
    train, val = read_ids(args.train), read_ids(args.val)
    both = sorted(set(train) & set(val))
    if both:
        sys.exit(f"{args.val}: log '{both[0]}' is also in {args.train} "
                 f"({len(both)} shared); the split must be disjoint")
    doc = {
        "source": "StreamMapNet's location-disjoint Argoverse 2 split: "
                  f"{os.path.basename(args.train)} ({len(train)} logs), "
                  f"{os.path.basename(args.val)} ({len(val)} logs)",
        "geographic": {"train": train, "val": val},
    }
    out_dir = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".av2_split_lists.")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, args.out)
    print(f"{args.out}: geographic train {len(train)} logs, val {len(val)} logs")


if __name__ == "__main__":
    main()
