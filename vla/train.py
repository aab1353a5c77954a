"""Trains the fleet's driving policy (a small vision-language-action model)
by behaviour cloning on the scripted expert's demonstrations, exports it to
ONNX for the agents (tract-onnx), and checks the export against PyTorch and
onnxruntime. docs/policy.md is the I/O contract, vla/README.md the commands.

    python vla/train.py --data DIR [DIR ...] --out models/vla-v2 [--minutes 20]

Writes OUT.onnx, OUT.json (the sidecar: vocabulary, normalisation, the
ONNX file's sha256, the training figures) and OUT.testvec.json (stored
inputs and the outputs they must give, for the Rust tests).
"""

import argparse
import hashlib
import json
import math
import os
import random
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import flotilla_demos as demos  # noqa: E402

# The contract (policy/src/contract.rs).
IMAGE_C, IMAGE_H, IMAGE_W = 4, 32, 48
SCAN_RAYS, STATE_DIM, TOKENS = 64, 12, 12
CHUNK, ACTION_DIM, PRIMITIVES = 4, 3, 5
INPUTS = ["image", "scan", "state", "tokens"]
OUTPUTS = ["action", "primitive", "uncertainty"]
CAMERA_RANGE = 8.0
SCAN_RANGE = 8.0
# Final-approach frames (finding the object, the grasp) are few: each is
# seen this many times an epoch.
FINAL_APPROACH_REPEAT = 4

# The steps the policy drives, and the navigation phase of every other step
# (the same behaviour: follow the plan's waypoint).
COVERED = ("navigate", "look_for", "pick_up")

# Paraphrases of the instruction's verb (augmentation; their words join the
# vocabulary so that a person's wording reaches the model).
PARAPHRASES = {
    "go to": ["drive to", "head to", "move to", "travel to", "navigate to"],
    "pick up": ["grab", "take", "fetch", "grasp", "collect"],
    "look for": ["find", "search for", "locate"],
    "place": ["put", "set", "drop"],
    "inspect": ["check", "examine"],
}


def words(text):
    """The model's words: lower case, split at every non-alphanumeric
    character (policy/src/vocab.rs does the same)."""
    out, cur = [], []
    for ch in text.lower():
        if ch.isalnum():
            cur.append(ch)
        elif cur:
            out.append("".join(cur))
            cur = []
    if cur:
        out.append("".join(cur))
    return out


def encode(vocab_index, text):
    ids = [vocab_index.get(w, 1) for w in words(text)][:TOKENS]
    return ids + [0] * (TOKENS - len(ids))


_CACHE = {}


def _encoded(vocab_index, text):
    ids = _CACHE.get(text)
    if ids is None:
        ids = _CACHE[text] = encode(vocab_index, text)
    return ids


def paraphrase(text, rng):
    for verb, alts in PARAPHRASES.items():
        if text.startswith(verb + " ") and rng.random() < 0.5:
            return rng.choice(alts) + text[len(verb):]
    return text


def primitive_of(gripper, door):
    """action.gripper (-1 none, 0 open, 1 close) and action.door (-1 none,
    0 close, 1 open) as the contract's primitive class."""
    if gripper == 0:
        return 1
    if gripper == 1:
        return 2
    if door == 1:
        return 3
    if door == 0:
        return 4
    return 0


def load(dirs, log, nav_every=1):
    """Every frame the policy learns from, as arrays, with its episode's
    seed and instruction."""
    rgb, depth, scan, state, act, prim, text, seed, ep_of = [], [], [], [], [], [], [], [], []
    chunk = []
    n_eps = 0
    for root in dirs:
        info = demos.read_info(root)
        if info["camera_width"] != IMAGE_W or info["camera_height"] != IMAGE_H:
            raise SystemExit(f"{root}: camera {info['camera_width']}x{info['camera_height']}, the policy takes {IMAGE_W}x{IMAGE_H}")
        if info["scan_rays"] != SCAN_RAYS:
            raise SystemExit(f"{root}: {info['scan_rays']} scan rays, the policy takes {SCAN_RAYS}")
        for meta in demos.episodes(root):
            # An episode the learned policy drove (DAgger) is kept whatever
            # its outcome: its labels are the expert's corrections.
            relabelled = meta.get("relabelled_frames", 0) > 0
            if not (meta["success"] or relabelled) or meta["length"] == 0:
                continue
            rows = demos.load_numpy(root, meta, info)
            covered = meta["action"] in COVERED
            st = rows["observation.state"]
            keep = np.ones(len(rows), bool) if covered else st[:, 5] == 1.0
            # Following a waypoint changes slowly: one frame in nav_every
            # of it is kept; every final-approach and primitive frame is.
            special = (st[:, 11] == 1.0) | (rows["action.gripper"][:, 0] >= 0) | (rows["action.door"][:, 0] >= 0)
            keep &= special | (np.arange(len(rows)) % nav_every == 0)
            if not keep.any():
                continue
            tw = rows["action.twist"].astype(np.float32)
            # The next CHUNK commands of the episode (the last repeated).
            idx = np.minimum(np.arange(len(rows))[:, None] + np.arange(CHUNK)[None, :], len(rows) - 1)
            ch = tw[idx]
            p = np.array([primitive_of(int(g), int(d)) for g, d in zip(rows["action.gripper"][:, 0], rows["action.door"][:, 0])], np.int64)
            sel = np.nonzero(keep)[0]
            rgb.append(rows["observation.rgb"][sel].reshape(-1, IMAGE_H, IMAGE_W, 3))
            depth.append(rows["observation.depth"][sel].reshape(-1, IMAGE_H, IMAGE_W))
            scan.append(rows["observation.scan"][sel].astype(np.float32))
            state.append(rows["observation.state"][sel].astype(np.float32))
            act.append(tw[sel])
            chunk.append(ch[sel])
            prim.append(p[sel])
            text += [meta["instruction"]] * len(sel)
            seed += [meta["seed"]] * len(sel)
            ep_of += [n_eps] * len(sel)
            n_eps += 1
    if not rgb:
        raise SystemExit("no successful or relabelled episode to learn from in " + ", ".join(dirs))
    data = dict(
        rgb=np.concatenate(rgb), depth=np.concatenate(depth), scan=np.concatenate(scan),
        state=np.concatenate(state), act=np.concatenate(act), chunk=np.concatenate(chunk),
        prim=np.concatenate(prim), seed=np.array(seed), episode=np.array(ep_of),
    )
    data["text"] = text
    log(f"loaded {len(text)} frames from {n_eps} successful or relabelled episodes in {', '.join(dirs)}")
    return data


class Block(nn.Module):
    """Pre-norm transformer block in plain ops (MatMul, Softmax,
    LayerNormalization, Erf-GELU): what tract runs."""

    def __init__(self, d, heads, ff):
        super().__init__()
        self.heads = heads
        self.ln1 = nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.ln2 = nn.LayerNorm(d)
        self.ff1 = nn.Linear(d, ff)
        self.ff2 = nn.Linear(ff, d)

    def forward(self, x, mask):
        b, n, d = x.shape
        h = self.heads
        qkv = self.qkv(self.ln1(x)).reshape(b, n, 3, h, d // h).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        att = torch.matmul(q, k.transpose(-1, -2)) * (1.0 / math.sqrt(d // h)) + mask
        y = torch.matmul(att.softmax(-1), v).transpose(1, 2).reshape(b, n, d)
        x = x + self.proj(y)
        return x + self.ff2(F.gelu(self.ff1(self.ln2(x))))


class Policy(nn.Module):
    """Camera → 24 vision tokens (conv stem), scan → 8 tokens, state → 4,
    instruction → 12, plus 4 readout tokens: 52 tokens through a small
    transformer (2 blocks, d = 64); the readouts give the action chunk,
    the primitive and the uncertainty."""

    def __init__(self, vocab, d=64, layers=2, heads=4, ff=128):
        super().__init__()
        self.d = d
        self.stem = nn.Sequential(
            nn.Conv2d(IMAGE_C, 24, 5, stride=2, padding=2), nn.GELU(),
            nn.Conv2d(24, 48, 3, stride=2, padding=1), nn.GELU(),
            nn.Conv2d(48, d, 3, stride=2, padding=1),
        )
        self.n_vis = (IMAGE_H // 8) * (IMAGE_W // 8)
        self.scan_in = nn.Linear(8, d)
        self.state_in = nn.Linear(STATE_DIM, 4 * d)
        self.embed = nn.Embedding(vocab, d)
        self.readout = nn.Parameter(torch.zeros(1, CHUNK, d))
        n = self.n_vis + 8 + 4 + TOKENS + CHUNK
        assert n % 4 == 0
        self.pos = nn.Parameter(torch.randn(1, n, d) * 0.02)
        self.blocks = nn.ModuleList(Block(d, heads, ff) for _ in range(layers))
        self.norm = nn.LayerNorm(d)
        self.act_head = nn.Linear(d, ACTION_DIM)
        self.prim_head = nn.Linear(d, PRIMITIVES)
        self.unc_head = nn.Linear(d, 1)

    def forward(self, image, scan, state, tokens):
        b = image.shape[0]
        vis = self.stem(image).flatten(2).transpose(1, 2)
        sc = self.scan_in(scan.reshape(b, 8, 8))
        st = self.state_in(state).reshape(b, 4, self.d)
        tx = self.embed(tokens)
        ro = self.readout.expand(b, -1, -1)
        x = torch.cat([vis, sc, st, tx, ro], 1) + self.pos
        # Padding words are not attended to.
        pad = (tokens == 0).to(x.dtype) * -1e4
        zeros = torch.zeros(b, self.n_vis + 12, dtype=x.dtype)
        mask = torch.cat([zeros, pad, torch.zeros(b, CHUNK, dtype=x.dtype)], 1).reshape(b, 1, 1, -1)
        for blk in self.blocks:
            x = blk(x, mask)
        r = self.norm(x[:, -CHUNK:])
        action = self.act_head(r)
        primitive = self.prim_head(r[:, 0])
        uncertainty = torch.exp(self.unc_head(r[:, 0]).clamp(-8.0, 4.0))
        return action, primitive, uncertainty


def tensors(data, idx, vocab_index, mean, std, rng=None):
    rgb = torch.from_numpy(data["rgb"][idx]).float().permute(0, 3, 1, 2) / 255.0
    dep = (torch.from_numpy(data["depth"][idx].astype(np.float32)) / 1000.0 / CAMERA_RANGE).clamp(0, 1).unsqueeze(1)
    image = torch.cat([rgb, dep], 1)
    scan = (torch.from_numpy(data["scan"][idx]) / SCAN_RANGE).clamp(0, 1)
    state = torch.from_numpy(data["state"][idx])
    texts = [data["text"][i] for i in idx]
    if rng is not None:
        texts = [paraphrase(t, rng) for t in texts]
    tokens = torch.tensor([_encoded(vocab_index, t) for t in texts], dtype=torch.int64)
    chunk = (torch.from_numpy(data["chunk"][idx]) - mean) / std
    prim = torch.from_numpy(data["prim"][idx])
    return (image, scan, state, tokens), chunk, prim


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", nargs="+", required=True, help="recordings of fleet-sim --record")
    ap.add_argument("--out", required=True, help="output path without extension (e.g. models/vla-v2)")
    ap.add_argument("--minutes", type=float, default=20.0, help="training time budget")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--val-share", type=float, default=0.1, help="share of the recording seeds held out")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--nav-every", type=int, default=3, help="keep one waypoint-following frame in this many")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--init", help="start from this checkpoint (OUT.pt of an earlier run: its weights, vocabulary "
                    "and normalisation), e.g. to fine-tune on DAgger data")
    ap.add_argument("--lr", type=float, default=2e-3, help="peak learning rate")
    args = ap.parse_args()

    started = time.time()

    def log(msg):
        print(f"[{time.time() - started:7.1f} s] {msg}", flush=True)

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = random.Random(args.seed)
    data = load(args.data, log, args.nav_every)

    # Held-out seeds: whole simulation runs never trained on.
    seeds = sorted(set(data["seed"].tolist()))
    rng_split = random.Random(args.seed + 7)
    val_seeds = set(rng_split.sample(seeds, max(1, int(len(seeds) * args.val_share))))
    is_val = np.array([s in val_seeds for s in data["seed"]])
    train_idx, val_idx = np.nonzero(~is_val)[0], np.nonzero(is_val)[0]
    log(f"{len(train_idx)} training frames, {len(val_idx)} held-out frames ({len(val_seeds)} of {len(seeds)} seeds)")

    init = torch.load(args.init, weights_only=False) if args.init else None
    if init is not None and not (isinstance(init, dict) and "vocab" in init):
        raise SystemExit(f"{args.init}: not a checkpoint of this script (it holds the weights, vocab, mean and std)")
    if init is not None:
        vocab = list(init["vocab"])
    else:
        vocab = ["<pad>", "<unk>"]
        seen = set(vocab)
        for t in sorted(set(data["text"])) + [a for alts in PARAPHRASES.values() for a in alts]:
            for w in words(t):
                if w not in seen:
                    seen.add(w)
                    vocab.append(w)
    vocab_index = {w: i for i, w in enumerate(vocab)}
    unknown = sorted({w for t in set(data["text"]) for w in words(t)} - set(vocab))
    if unknown:
        log(f"words not in the vocabulary (read as <unk>): {' '.join(unknown)}")

    acts = data["act"][train_idx]
    if init is not None:
        mean = torch.tensor(init["mean"], dtype=torch.float32)
        std = torch.tensor(init["std"], dtype=torch.float32)
    else:
        mean = torch.tensor(acts.mean(0), dtype=torch.float32)
        std = torch.tensor(np.maximum(acts.std(0), 0.05), dtype=torch.float32)
    counts = np.bincount(data["prim"][train_idx], minlength=PRIMITIVES).astype(np.float64)
    weights = torch.tensor(np.where(counts > 0, (counts.sum() / np.maximum(counts, 1)) ** 0.5, 0.0), dtype=torch.float32)
    weights = weights / weights[0].clamp(min=1e-6)
    log(f"actions mean {mean.tolist()} std {std.tolist()}; primitives {counts.astype(int).tolist()}")

    final = train_idx[data["state"][train_idx, 11] == 1.0]
    train_pool = np.concatenate([train_idx] + [final] * (FINAL_APPROACH_REPEAT - 1))
    log(f"{len(final)} final-approach training frames, each seen {FINAL_APPROACH_REPEAT} times an epoch")

    model = Policy(len(vocab))
    if init is not None:
        model.load_state_dict(init["model"])
        log(f"initialised from {args.init}")
    params = sum(p.numel() for p in model.parameters())
    log(f"policy: {params} parameters, vocabulary {len(vocab)} words")
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    steps_per_epoch = max(1, len(train_pool) // args.batch)
    total = steps_per_epoch * args.epochs
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=total, pct_start=0.1)
    chunk_w = torch.tensor([1.0, 0.5, 0.35, 0.25]).reshape(1, CHUNK, 1)
    step = 0
    budget = args.minutes * 60.0
    stopped_early = False
    for epoch in range(args.epochs):
        model.train()
        perm = np.random.default_rng(args.seed + epoch).permutation(train_pool)
        tot = 0.0
        for k in range(steps_per_epoch):
            idx = perm[k * args.batch:(k + 1) * args.batch]
            x, chunk, prim = tensors(data, idx, vocab_index, mean, std, rng)
            action, logits, unc = model(*x)
            err = (action - chunk) ** 2
            l_act = (err * chunk_w).mean() * 4.0
            e0 = err[:, 0].mean(1, keepdim=True).detach()
            s = torch.log(unc)
            l_unc = (0.5 * e0 / unc ** 2 + s).mean() * 0.1
            l_prim = F.cross_entropy(logits, prim, weight=weights)
            loss = l_act + l_prim + l_unc
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            if step < total - 1:
                sched.step()
            step += 1
            tot += loss.item()
        val = evaluate(model, data, val_idx, vocab_index, mean, std)
        log(f"epoch {epoch + 1}/{args.epochs}: loss {tot / steps_per_epoch:.4f}; held-out action mse {val['mse']:.4f} cosine {val['cosine']:.3f} primitive acc {val['prim_acc']:.3f} (gripper close recall {val['close_recall']:.3f})")
        if time.time() - started > budget:
            log(f"time budget of {args.minutes} min reached")
            stopped_early = True
            break

    model.eval()
    val = evaluate(model, data, val_idx, vocab_index, mean, std)
    # The fallback threshold: twice the 99.5th percentile of the held-out
    # frames' uncertainty (closed loop drifts a little off the recorded
    # states; at the percentile itself a policy that drives well falls
    # back in most steps).
    thr = 2.0 * float(np.quantile(val["unc"], 0.995)) if len(val["unc"]) else 1.0
    torch.save(dict(model=model.state_dict(), vocab=vocab, mean=mean.tolist(), std=std.tolist()), args.out + ".pt")
    export(model, args.out, vocab, vocab_index, mean, std, thr, val, data, val_idx, params,
           dict(epochs=epoch + 1, stopped_early=stopped_early, minutes=(time.time() - started) / 60.0,
                train_frames=int(len(train_idx)), val_frames=int(len(val_idx)),
                val_seeds=sorted(int(s) for s in val_seeds), data=args.data, init=args.init, lr=args.lr), log)


@torch.no_grad()
def evaluate(model, data, idx, vocab_index, mean, std):
    model.eval()
    se, cos, n, ok, close_hit, close_n = 0.0, 0.0, 0, 0, 0, 0
    uncs = []
    for k in range(0, len(idx), 1024):
        b = idx[k:k + 1024]
        x, chunk, prim = tensors(data, b, vocab_index, mean, std)
        action, logits, unc = model(*x)
        a0 = action[:, 0] * std + mean
        t0 = chunk[:, 0] * std + mean
        se += ((a0 - t0) ** 2).mean(1).sum().item()
        cos += F.cosine_similarity(a0, t0, dim=1, eps=1e-6).sum().item()
        pred = logits.argmax(1)
        ok += (pred == prim).sum().item()
        close = prim == 2
        close_n += close.sum().item()
        close_hit += (pred[close] == 2).sum().item()
        n += len(b)
        uncs.append(unc[:, 0].numpy())
    model.train()
    return dict(mse=se / max(n, 1), cosine=cos / max(n, 1), prim_acc=ok / max(n, 1),
                close_recall=close_hit / max(close_n, 1), unc=np.concatenate(uncs) if uncs else np.zeros(0))


def export(model, out, vocab, vocab_index, mean, std, thr, val, data, val_idx, params, trained, log):
    import onnx
    import onnxruntime as ort

    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    onnx_path = out + ".onnx"
    model.eval()
    x, _, _ = tensors(data, val_idx[:1], vocab_index, mean, std)
    torch.onnx.export(model, x, onnx_path, input_names=INPUTS, output_names=OUTPUTS,
                      opset_version=17, dynamo=False, do_constant_folding=True)
    m = onnx.load(onnx_path)
    onnx.checker.check_model(m)
    ops = sorted({n.op_type for n in m.graph.node})
    log(f"exported {onnx_path} ({os.path.getsize(onnx_path)} bytes, opset 17): {', '.join(ops)}")

    # Parity: PyTorch against onnxruntime on held-out frames.
    sess = ort.InferenceSession(onnx_path, providers=["CPUExecutionProvider"])
    worst, cos_min = 0.0, 1.0
    sample = val_idx[np.linspace(0, len(val_idx) - 1, min(200, len(val_idx))).astype(int)]
    vectors = []
    for j, i in enumerate(sample):
        xi, _, _ = tensors(data, np.array([i]), vocab_index, mean, std)
        with torch.no_grad():
            want = [t.numpy() for t in model(*xi)]
        got = sess.run(OUTPUTS, {n: t.numpy() for n, t in zip(INPUTS, xi)})
        for a, b in zip(want, got):
            worst = max(worst, float(np.abs(a - b).max()))
        a, b = np.concatenate([w.ravel() for w in want]), np.concatenate([g.ravel() for g in got])
        cos_min = min(cos_min, float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-12)))
        if j < 2:
            vectors.append(dict(inputs={n: t.numpy().ravel().tolist() for n, t in zip(INPUTS, xi)},
                                outputs={n: w.ravel().tolist() for n, w in zip(OUTPUTS, want)},
                                instruction=data["text"][i]))
    log(f"torch vs onnxruntime on {len(sample)} held-out frames: max |diff| {worst:.2e}, min cosine {cos_min:.6f}")
    with open(out + ".testvec.json", "w") as f:
        json.dump(dict(tolerance=1e-4, vectors=vectors), f)

    digest = hashlib.sha256(open(onnx_path, "rb").read()).hexdigest()
    examples = [dict(text=t, tokens=encode(vocab_index, t)) for t in
                ["pick up the red cup", "Go to the kitchen!", "grab the door-exit key", "navigate to the inspection bay"]]
    sidecar = dict(
        format="flotilla-policy", version=1, onnx=os.path.basename(onnx_path), onnx_sha256=digest,
        inputs=[dict(name="image", shape=[1, IMAGE_C, IMAGE_H, IMAGE_W], dtype="f32"),
                dict(name="scan", shape=[1, SCAN_RAYS], dtype="f32"),
                dict(name="state", shape=[1, STATE_DIM], dtype="f32"),
                dict(name="tokens", shape=[1, TOKENS], dtype="i64")],
        outputs=[dict(name="action", shape=[1, CHUNK, ACTION_DIM], dtype="f32"),
                 dict(name="primitive", shape=[1, PRIMITIVES], dtype="f32"),
                 dict(name="uncertainty", shape=[1, 1], dtype="f32")],
        covered=list(COVERED), vocab=vocab, action_mean=mean.tolist(), action_std=std.tolist(),
        uncertainty_threshold=thr, tokenizer_examples=examples, parameters=params,
        metrics=dict(val_action_mse=val["mse"], val_action_cosine=val["cosine"], val_primitive_acc=val["prim_acc"],
                     val_close_recall=val["close_recall"], parity_max_abs_diff=worst, parity_min_cosine=cos_min),
        trained=trained,
    )
    with open(out + ".json", "w") as f:
        json.dump(sidecar, f, indent=1)
    log(f"wrote {out}.json (uncertainty threshold {thr:.3f}) and {out}.testvec.json")


if __name__ == "__main__":
    main()
