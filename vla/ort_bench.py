"""One policy inference's time under onnxruntime, one thread, on the stored
inputs of a model's testvec file; prints `figure:` lines. policy-bench runs
it beside tract (vla/README.md, step 5)."""

import argparse
import json
import time

import numpy as np
import onnxruntime as ort

ap = argparse.ArgumentParser()
ap.add_argument("--model", required=True)
ap.add_argument("--testvec", required=True)
ap.add_argument("--runs", type=int, default=5000)
a = ap.parse_args()
opts = ort.SessionOptions()
opts.intra_op_num_threads = 1
opts.inter_op_num_threads = 1
opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
sess = ort.InferenceSession(a.model, opts, providers=["CPUExecutionProvider"])
vec = json.load(open(a.testvec))["vectors"][0]["inputs"]
shapes = {"image": (1, 4, 32, 48), "scan": (1, 64), "state": (1, 12), "tokens": (1, 12)}
feed = {k: np.asarray(vec[k], dtype=np.int64 if k == "tokens" else np.float32).reshape(s) for k, s in shapes.items()}
for _ in range(200):
    sess.run(None, feed)
us = []
for _ in range(a.runs):
    t = time.perf_counter()
    sess.run(None, feed)
    us.append((time.perf_counter() - t) * 1e6)
us.sort()
p50, p99 = us[len(us) // 2], us[int((len(us) - 1) * 0.99)]
print(f"onnxruntime {ort.__version__}, one thread, {a.runs} runs: p50 {p50:.1f} µs, p99 {p99:.1f} µs")
print(f"figure: ort_infer_p50 {p50:.1f} us")
print(f"figure: ort_infer_p99 {p99:.1f} us")
