"""Converts a recording of `fleet-sim --record DIR` (docs/vla.md) into a
LeRobot dataset (format v2.1): Parquet episodes under `data/chunk-NNN/`,
`meta/info.json` with the features, `meta/episodes.jsonl`,
`meta/tasks.jsonl`, `meta/episodes_stats.jsonl` and `meta/stats.json`.
The camera's colour image becomes an `image` feature (PNG bytes, as
LeRobot stores images without video), the depth image a float32 array in
metres; every other field keeps its values.

    python vla/to_lerobot.py DIR OUT            # convert
    python vla/to_lerobot.py DIR OUT --check    # convert, then read OUT back
                                                # and compare value for value

Needs numpy and pyarrow (vla/requirements.txt). Nothing in the fleet needs
this: the trainer reads DIR itself (vla/flotilla_demos.py).
"""

import argparse
import io
import json
import os
import struct
import sys
import time
import zlib

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import flotilla_demos as fd

CODEBASE_VERSION = "v2.1"
CHUNK = 1000
DATA_PATH = "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"


def png(rgb):
    """A minimal PNG (8-bit RGB, no interlace) of an (h, w, 3) uint8 array."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )


def unpng(data):
    """The (h, w, 3) array of a PNG written by `png` (for --check)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, w, h = 8, b"", 0, 0
    while at < len(data):
        (n,) = struct.unpack(">I", data[at : at + 4])
        kind, body = data[at + 4 : at + 8], data[at + 8 : at + 8 + n]
        if kind == b"IHDR":
            w, h = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    raw = zlib.decompress(idat)
    rows = [raw[y * (3 * w + 1) + 1 : (y + 1) * (3 * w + 1)] for y in range(h)]
    return np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w, 3)


def features(info):
    """LeRobot's feature table for the recording's fields."""
    h, w = info["camera_height"], info["camera_width"]
    out = {
        "observation.images.camera": {
            "dtype": "image",
            "shape": [h, w, 3],
            "names": ["height", "width", "channels"],
        },
        "observation.depth": {"dtype": "float32", "shape": [h, w], "names": ["height", "width"]},
    }
    names = {
        "state.pose": ["x", "y", "yaw"],
        "state.twist": ["vx", "vy", "wz"],
        "state.gripper": ["closed", "holding"],
        "action.twist": ["vx", "vy", "wz"],
        "action.gripper": ["command"],
        "action.door": ["command"],
    }
    dtypes = {"f64": "float64", "f32": "float32", "u16": "uint16", "u8": "uint8", "i8": "int8"}
    for f in info["fields"]:
        if f["name"] in ("observation.rgb", "observation.depth", "timestamp"):
            continue
        out[f["name"]] = {
            "dtype": dtypes[f["dtype"]],
            "shape": [f["count"]],
            "names": names.get(f["name"]),
            "note": f.get("note", ""),
        }
    for name in ("timestamp",):
        out[name] = {"dtype": "float32", "shape": [1], "names": None}
    for name in ("frame_index", "episode_index", "index", "task_index"):
        out[name] = {"dtype": "int64", "shape": [1], "names": None}
    return out


def stats_of(values):
    """LeRobot's per-feature statistics over axis 0 (frames)."""
    v = values.astype(np.float64)
    return {
        "min": v.min(axis=0).tolist(),
        "max": v.max(axis=0).tolist(),
        "mean": v.mean(axis=0).tolist(),
        "std": v.std(axis=0).tolist(),
        "count": [int(len(v))],
    }


def image_stats(rgb):
    """Per-channel statistics of (n, h, w, 3) uint8 images, scaled to 0..1,
    in LeRobot's (3, 1, 1) shape."""
    v = rgb.astype(np.float64) / 255.0
    s = {
        "min": v.min(axis=(0, 1, 2)),
        "max": v.max(axis=(0, 1, 2)),
        "mean": v.mean(axis=(0, 1, 2)),
        "std": v.std(axis=(0, 1, 2)),
    }
    out = {k: [[[float(x)]] for x in val] for k, val in s.items()}
    out["count"] = [int(len(rgb))]
    return out


def merge(all_stats):
    """Aggregates per-episode statistics (counts-weighted, as LeRobot does)."""
    out = {}
    for key in all_stats[0]:
        n = np.array([s[key]["count"][0] for s in all_stats], dtype=np.float64)
        mean = np.array([s[key]["mean"] for s in all_stats], dtype=np.float64)
        std = np.array([s[key]["std"] for s in all_stats], dtype=np.float64)
        w = (n / n.sum()).reshape((-1,) + (1,) * (mean.ndim - 1))
        m = (w * mean).sum(axis=0)
        var = (w * (std**2 + (mean - m) ** 2)).sum(axis=0)
        out[key] = {
            "min": np.min([s[key]["min"] for s in all_stats], axis=0).tolist(),
            "max": np.max([s[key]["max"] for s in all_stats], axis=0).tolist(),
            "mean": m.tolist(),
            "std": np.sqrt(var).tolist(),
            "count": [int(n.sum())],
        }
    return out


def episode_table(rows, info, ep, task_index, first_index):
    """One episode's rows as an Arrow table in LeRobot's columns."""
    h, w = info["camera_height"], info["camera_width"]
    n = len(rows)
    rgb = rows["observation.rgb"].reshape(n, h, w, 3)
    depth = rows["observation.depth"].reshape(n, h, w).astype(np.float32) / 1000.0
    cols = {
        "observation.images.camera": pa.array(
            [{"bytes": png(rgb[i]), "path": None} for i in range(n)],
            type=pa.struct([("bytes", pa.binary()), ("path", pa.string())]),
        ),
        "observation.depth": pa.array(
            [d.tolist() for d in depth], type=pa.list_(pa.list_(pa.float32()))
        ),
    }
    for f in info["fields"]:
        name = f["name"]
        if name in ("observation.rgb", "observation.depth", "timestamp"):
            continue
        cols[name] = pa.array([r.tolist() for r in rows[name]])
    cols["timestamp"] = pa.array(rows["timestamp"][:, 0].astype(np.float32))
    cols["frame_index"] = pa.array(np.arange(n, dtype=np.int64))
    cols["episode_index"] = pa.array(np.full(n, ep["episode_index"], dtype=np.int64))
    cols["index"] = pa.array(np.arange(first_index, first_index + n, dtype=np.int64))
    cols["task_index"] = pa.array(np.full(n, task_index, dtype=np.int64))
    stats = {
        "observation.images.camera": image_stats(rgb),
        "observation.depth": stats_of(depth.reshape(n, -1).mean(axis=1, keepdims=True)),
    }
    for f in info["fields"]:
        if f["name"] not in ("observation.rgb", "observation.depth"):
            stats[f["name"]] = stats_of(rows[f["name"]])
    stats["frame_index"] = stats_of(np.arange(n).reshape(n, 1))
    stats["episode_index"] = stats_of(np.full((n, 1), ep["episode_index"]))
    stats["index"] = stats_of(np.arange(first_index, first_index + n).reshape(n, 1))
    stats["task_index"] = stats_of(np.full((n, 1), task_index))
    return pa.table(cols), stats


def convert(src, out):
    info = fd.read_info(src)
    eps = fd.episodes(src)
    if os.path.exists(os.path.join(out, "meta", "info.json")):
        raise fd.DemoError(f"{out} already holds a dataset")
    os.makedirs(os.path.join(out, "meta"), exist_ok=True)
    tasks, all_stats, index = {}, [], 0
    started = time.time()
    ep_lines, stat_lines = [], []
    for k, ep in enumerate(eps):
        rows = fd.load_numpy(src, ep, info)
        t = tasks.setdefault(ep["instruction"], len(tasks))
        table, stats = episode_table(rows, info, ep, t, index)
        path = os.path.join(
            out,
            DATA_PATH.format(episode_chunk=ep["episode_index"] // CHUNK, episode_index=ep["episode_index"]),
        )
        os.makedirs(os.path.dirname(path), exist_ok=True)
        pq.write_table(table, path)
        index += len(rows)
        all_stats.append(stats)
        line = dict(ep)
        line["tasks"] = [ep["instruction"]]
        ep_lines.append(line)
        stat_lines.append({"episode_index": ep["episode_index"], "stats": stats})
        if (k + 1) % 100 == 0 or k + 1 == len(eps):
            print(
                f"[{time.time() - started:6.1f} s] {k + 1}/{len(eps)} episodes, {index} frames",
                file=sys.stderr,
            )
    meta = os.path.join(out, "meta")
    with open(os.path.join(meta, "episodes.jsonl"), "w") as f:
        f.writelines(json.dumps(e) + "\n" for e in ep_lines)
    with open(os.path.join(meta, "episodes_stats.jsonl"), "w") as f:
        f.writelines(json.dumps(s) + "\n" for s in stat_lines)
    with open(os.path.join(meta, "tasks.jsonl"), "w") as f:
        f.writelines(json.dumps({"task_index": i, "task": t}) + "\n" for t, i in tasks.items())
    with open(os.path.join(meta, "stats.json"), "w") as f:
        json.dump(merge(all_stats) if all_stats else {}, f)
    lerobot_info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "flotilla-holonomic-base",
        "total_episodes": len(eps),
        "total_frames": index,
        "total_tasks": len(tasks),
        "total_videos": 0,
        "total_chunks": (max((e["episode_index"] for e in eps), default=0) // CHUNK) + 1,
        "chunks_size": CHUNK,
        "fps": info["fps"],
        "splits": {"train": f"0:{len(eps)}"},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": features(info),
        "source": {"format": info["format"], "version": info["version"]},
    }
    with open(os.path.join(meta, "info.json"), "w") as f:
        json.dump(lerobot_info, f, indent=2)
    return len(eps), index


def check(src, out):
    """Reads OUT back with pyarrow and compares it with SRC value for value."""
    info = fd.read_info(src)
    li = json.load(open(os.path.join(out, "meta", "info.json")))
    h, w = info["camera_height"], info["camera_width"]
    eps = fd.episodes(src)
    frames = 0
    for ep in eps:
        rows = fd.load_numpy(src, ep, info)
        path = os.path.join(
            out,
            li["data_path"].format(
                episode_chunk=ep["episode_index"] // li["chunks_size"], episode_index=ep["episode_index"]
            ),
        )
        t = pq.read_table(path).to_pydict()
        n = len(rows)
        assert len(t["index"]) == n, f"{path}: {len(t['index'])} rows, want {n}"
        rgb = rows["observation.rgb"].reshape(n, h, w, 3)
        for i in range(n):
            assert np.array_equal(unpng(t["observation.images.camera"][i]["bytes"]), rgb[i]), path
        depth = rows["observation.depth"].reshape(n, h, w).astype(np.float32) / 1000.0
        assert np.array_equal(np.asarray(t["observation.depth"], dtype=np.float32), depth), path
        for f in info["fields"]:
            if f["name"] in ("observation.rgb", "observation.depth", "timestamp"):
                continue
            want = rows[f["name"]]
            got = np.asarray(t[f["name"]], dtype=want.dtype)
            assert np.array_equal(got, want), f"{path}: {f['name']} differs"
        assert t["frame_index"] == list(range(n)), path
        frames += n
    assert frames == li["total_frames"], f"{frames} frames, info.json says {li['total_frames']}"
    return len(eps), frames


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("src", help="a recording of fleet-sim --record")
    ap.add_argument("out", help="the LeRobot dataset to write (a new folder)")
    ap.add_argument("--check", action="store_true", help="read OUT back and compare with SRC")
    args = ap.parse_args(argv[1:])
    try:
        n, frames = convert(args.src, args.out)
        print(f"wrote {args.out}: {n} episodes, {frames} frames (LeRobot {CODEBASE_VERSION})")
        if args.check:
            n, frames = check(args.src, args.out)
            print(f"checked {args.out}: {n} episodes, {frames} frames, every value as recorded")
    except (OSError, ValueError, KeyError, fd.DemoError, AssertionError) as e:
        print(f"to_lerobot: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
