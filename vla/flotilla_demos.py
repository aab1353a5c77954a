"""Reads the scripted expert's demonstrations that `fleet-sim --record DIR`
writes (docs/vla.md): `meta/info.json` (the row layout), `meta/episodes.jsonl`
(one line per episode) and `data/episode_NNNNNN.bin` (fixed-size
little-endian rows).

Standard library only, so it runs wherever Python 3.8+ does; with numpy
installed, `as_numpy=True` gives arrays instead of lists.

    python3 vla/flotilla_demos.py DIR      # a summary of the recording
"""

import json
import os
import struct
import sys

FORMAT = "flotilla-demonstrations"
VERSION = 2
_CODES = {"f64": "d", "f32": "f", "u16": "H", "u8": "B", "i8": "b"}


class DemoError(Exception):
    """The folder is not a recording this loader reads."""


def read_info(root):
    path = os.path.join(root, "meta", "info.json")
    with open(path) as f:
        info = json.load(f)
    if info.get("format") != FORMAT or info.get("version") != VERSION:
        raise DemoError(
            f"{path}: format {info.get('format')!r} version {info.get('version')!r}, "
            f"this loader reads {FORMAT!r} version {VERSION}"
        )
    return info


def row_struct(info):
    """A `struct.Struct` for one row and the (name, count) of its fields."""
    fmt = "<" + "".join(f"{f['count']}{_CODES[f['dtype']]}" for f in info["fields"])
    s = struct.Struct(fmt)
    if s.size != info["row_bytes"]:
        raise DemoError(f"row layout gives {s.size} bytes, info.json says {info['row_bytes']}")
    return s, [(f["name"], f["count"]) for f in info["fields"]]


def episodes(root):
    """The lines of meta/episodes.jsonl."""
    with open(os.path.join(root, "meta", "episodes.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def load_episode(root, meta, info=None, as_numpy=False):
    """One episode's frames as {field name: list of per-frame values}."""
    info = info or read_info(root)
    s, fields = row_struct(info)
    path = os.path.join(root, "data", f"episode_{meta['episode_index']:06d}.bin")
    with open(path, "rb") as f:
        data = f.read()
    if len(data) != meta["length"] * s.size:
        raise DemoError(f"{path}: {len(data)} bytes for {meta['length']} rows of {s.size}")
    out = {name: [] for name, _ in fields}
    for values in s.iter_unpack(data):
        at = 0
        for name, count in fields:
            v = values[at : at + count]
            out[name].append(v[0] if count == 1 else list(v))
            at += count
    if as_numpy:
        import numpy as np

        out = {k: np.asarray(v) for k, v in out.items()}
    return out


def numpy_dtype(info):
    """A numpy structured dtype for one row (fields as in info.json)."""
    import numpy as np

    codes = {"f64": "<f8", "f32": "<f4", "u16": "<u2", "u8": "u1", "i8": "i1"}
    dt = np.dtype(
        [(f["name"], codes[f["dtype"]], (f["count"],)) for f in info["fields"]]
    )
    if dt.itemsize != info["row_bytes"]:
        raise DemoError(f"row layout gives {dt.itemsize} bytes, info.json says {info['row_bytes']}")
    return dt


def load_numpy(root, meta, info):
    """One episode as a numpy structured array (one record per frame)."""
    import numpy as np

    path = os.path.join(root, "data", f"episode_{meta['episode_index']:06d}.bin")
    rows = np.fromfile(path, dtype=numpy_dtype(info))
    if len(rows) != meta["length"]:
        raise DemoError(f"{path}: {len(rows)} rows, episodes.jsonl says {meta['length']}")
    return rows


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = argv[1]
    try:
        info = read_info(root)
        eps = episodes(root)
        by = {}
        for e in eps:
            n, ok = by.get(e["action"], (0, 0))
            by[e["action"]] = (n + 1, ok + int(e["success"]))
        print(
            f"{root}: {len(eps)} episodes, {info['frames']} frames at {info['fps']} fps, "
            f"camera {info['camera_width']}x{info['camera_height']}, {info['scan_rays']} rays"
        )
        for action, (n, ok) in sorted(by.items()):
            print(f"  {action:<10} {n:5d} episodes, {ok:5d} succeeded")
        if eps:
            first = load_episode(root, eps[0], info)
            print(f"  episode 0: {eps[0]['instruction']!r}, {len(first['timestamp'])} frames")
    except (OSError, ValueError, KeyError, DemoError) as e:
        print(f"flotilla_demos: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
