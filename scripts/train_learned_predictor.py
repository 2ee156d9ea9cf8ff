#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Trains the weights of coconav::LearnedPredictor on ETH/UCY (CPU, python3-torch).

The model (identical to include/coconav/predict/learned.hpp), with K = NET_OBS (3):
  * a pedestrian's last K positions on the 0.4 s grid, p_{-K+1} .. p_0; n of them available
    (1..K; the planner may keep a shorter history);
  * displacements d_m = p_{-m+1} - p_{-m}, m = 1..K-1 (d_1 the newest); missing ones (m >= n)
    repeat the oldest available one, and a mask bit says which were missing;
  * a canonical frame: rotation R that maps d_1 onto +x (identity when |d_1| < 1e-4 m);
  * speed normalisation: sc = max(|d_1|, SPEED_NORM_M); input x = [R d_1 .. R d_{K-1}] / sc
    followed by the K-1 mask bits (SPEED_NORM_M = 0: x = [R d_1 ..] * feature_scale, sc = 1);
  * an MLP (ReLU hidden layers) outputs residuals r_t (t = 1..12, canonical frame, in units of
    sc) over constant velocity: p_t = p_0 + t d_1 + sc R^T r_t;
  * n == 1: no velocity is known and the pedestrian is predicted to stand still (no network).
The loss is the mean displacement error plus half the final one plus RESIDUAL_PENALTY times the
mean residual norm: the network leaves constant velocity only where that pays on the training
scenes; its terms are in metres (the residual error times sc). Choices (NET_OBS, the speed
normalisation, the penalty, the augmentations) and the leave-one-scene-out table
that led to them are in docs/prediction.md.

Usage (each writes nothing outside its arguments):
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py baselines
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py loo [--json FILE]
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py loo --neighbours 3  # experiment
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py loo --ensemble 5    # experiment
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py loo --weights-dir DIR  # folds
  nice -n 10 /usr/bin/python3 scripts/train_learned_predictor.py train \
      --out data/predictors/learned_mlp.txt --reference tests/data/learned/reference.txt
The data folder is ../shared/data/eth_ucy (override with --data or COCONAV_ETH_UCY_DIR).
Seeded (--seed, default 12): the same command gives the same weights on the same torch build.
"""

import argparse
import hashlib
import json
import math
import os
import sys
import time

import numpy as np
import torch

SCENES = ["eth.txt", "hotel.txt", "zara1.txt"]
OBS = 8  # observed points of the benchmark protocol
NET_OBS = 3  # observed points the network reads (the newest NET_OBS of the OBS; see docs)
PRED = 12
STEP_S = 0.4
FEATURE_SCALE = 2.0  # displacements of ~0.5 m per 0.4 s step become ~1
MIN_HEADING_M = 1e-4
# Speed normalisation floor, metres per 0.4 s step (0.25 m/s): the network reads a track's
# displacements divided by max(|d_1|, SPEED_NORM_M) and its residuals are scaled back by the
# same factor, so that a scene whose walkers are faster or slower than the training scenes'
# (ETH's benchmark file runs 5/3 faster than real time) is the same input shape. 0 turns it off.
SPEED_NORM_M = 0.1
HIDDEN = [32, 32]
SYNTHETIC = 0  # synthetic walker windows added to the training set (see synthetic_windows)
SYNTHETIC_TURN_RADPS = 0.1  # standard deviation of the synthetic walkers' turn rate
NOISE_MAX_M = 0.04  # observation noise augmentation, largest standard deviation (m)
SCALE_RANGE = (0.6, 1.7)  # speed augmentation, log-uniform factor range
NOISY_FRACTION = 0.5
RESIDUAL_PENALTY = 0.5  # weight of the mean residual norm (m) in the loss
SMOOTH_SIGMA_STEPS = 0.0  # > 0: add copies of the windows smoothed in time (Gaussian, steps)
# Neighbour features (`loo --neighbours M`, an experiment the C++ predictor does not read): for the
# M nearest other pedestrians within NEIGHBOUR_RADIUS_M at the last observed frame, in the
# canonical frame, their relative position and distance (x NEIGHBOUR_POS_SCALE), their velocity
# relative to the pedestrian's newest displacement (x FEATURE_SCALE) and a presence bit.
NEIGHBOURS = 0
NEIGHBOUR_RADIUS_M = 4.0
NEIGHBOUR_POS_SCALE = 0.5


def load_windows(path, frame_step=10.0, with_neighbours=False):
    """Every window of OBS + PRED consecutive frames (frame_step apart) of one pedestrian. With
    with_neighbours, also (N, NEIGHBOURS, 5) world-frame rows per window: relative position and
    displacement (over the last observed step) of the nearest others seen at both of the last
    two observed frames, then a presence bit (rows of zeros when fewer are in range)."""
    rows = np.loadtxt(path)
    tracks = {}
    frames = {}
    for f, p, x, y in rows:
        tracks.setdefault(int(round(p)), []).append((f, x, y))
        frames.setdefault(int(round(f)), {})[int(round(p))] = (x, y)
    out = []
    near = []
    length = OBS + PRED
    for pid, t in sorted(tracks.items()):
        t = np.asarray(t)
        for s in range(len(t) - length + 1):
            if np.all(np.abs(np.diff(t[s:s + length, 0]) - frame_step) < 1e-6):
                out.append(t[s:s + length, 1:])
                if with_neighbours:
                    near.append(neighbour_rows(frames, pid, t[s + OBS - 2], t[s + OBS - 1]))
    windows = np.asarray(out, dtype=np.float64).reshape(-1, length, 2)
    if not with_neighbours:
        return windows
    return windows, np.asarray(near, dtype=np.float64).reshape(len(windows), NEIGHBOURS, 5)


def neighbour_rows(frames, pid, prev, last):
    """The NEIGHBOURS rows of load_windows for pedestrian pid, whose last two observed
    annotations are prev and last (frame, x, y)."""
    now = frames[int(round(last[0]))]
    before = frames.get(int(round(prev[0])), {})
    found = []
    for q, (x, y) in now.items():
        if q == pid or q not in before:
            continue
        rel = np.array([x, y]) - last[1:]
        dist = float(np.linalg.norm(rel))
        if dist <= NEIGHBOUR_RADIUS_M:
            found.append((dist, rel[0], rel[1], x - before[q][0], y - before[q][1]))
    found.sort()
    rows = np.zeros((NEIGHBOURS, 5))
    for k, (_, rx, ry, vx, vy) in enumerate(found[:NEIGHBOURS]):
        rows[k] = (rx, ry, vx, vy, 1.0)
    return rows


def features(obs, n_valid, near=None):
    """obs: (N, 8, 2) positions p_{-7}..p_0 (only the last n_valid meaningful); near: the
    neighbour rows of load_windows, or None. Returns x (N, input_size()), rotation R (N, 2, 2),
    p0 (N, 2), d1 (N, 2), the residual scale sc (N,). float64 numpy."""
    obs = obs[:, -NET_OBS:, :]
    n_valid = np.minimum(n_valid, NET_OBS)
    N = obs.shape[0]
    d = obs[:, 1:, :] - obs[:, :-1, :]  # d[:, i] = p_{i-K+2} - p_{i-K+1}, K = NET_OBS
    d = d[:, ::-1, :].copy()  # d[:, m-1] = d_m
    mask = np.zeros((N, NET_OBS - 1))
    for i in range(N):
        n = int(n_valid[i])
        if n < NET_OBS:
            oldest = d[i, n - 2].copy() if n >= 2 else np.zeros(2)
            d[i, max(n - 1, 0):] = oldest
            mask[i, max(n - 1, 0):] = 1.0
    d1 = d[:, 0, :].copy()
    norm = np.linalg.norm(d1, axis=1)
    c = np.where(norm >= MIN_HEADING_M, d1[:, 0] / np.maximum(norm, 1e-300), 1.0)
    s = np.where(norm >= MIN_HEADING_M, d1[:, 1] / np.maximum(norm, 1e-300), 0.0)
    R = np.stack([np.stack([c, s], 1), np.stack([-s, c], 1)], 1)  # rows: R = [[c, s], [-s, c]]
    dr = np.einsum("nij,nmj->nmi", R, d)
    if SPEED_NORM_M > 0.0:
        sc = np.maximum(norm, SPEED_NORM_M)
        x = np.concatenate([(dr / sc[:, None, None]).reshape(N, -1), mask], 1)
    else:
        sc = np.ones(N)
        x = np.concatenate([dr.reshape(N, -1) * FEATURE_SCALE, mask], 1)
    if NEIGHBOURS > 0:
        present = near[:, :, 4:5]
        rel = np.einsum("nij,nmj->nmi", R, near[:, :, 0:2]) * present
        vel = (np.einsum("nij,nmj->nmi", R, near[:, :, 2:4]) -
               np.einsum("nij,nj->ni", R, d1)[:, None, :]) * present
        dist = np.linalg.norm(rel, axis=2, keepdims=True)
        nb = np.concatenate([rel * NEIGHBOUR_POS_SCALE, vel * FEATURE_SCALE, present,
                             dist * NEIGHBOUR_POS_SCALE], 2)
        x = np.concatenate([x, nb.reshape(N, -1)], 1)
    return x, R, obs[:, -1, :].copy(), d1, sc


def input_size():
    return 3 * (NET_OBS - 1) + 6 * NEIGHBOURS


def predict_positions(model, obs, n_valid, near=None):
    """World-frame predictions (N, 12, 2) float64, the same arithmetic as the C++ header."""
    x, R, p0, d1, sc = features(obs, n_valid, near)
    with torch.no_grad():
        r = model(torch.tensor(x, dtype=torch.float32)).double().numpy().reshape(-1, PRED, 2)
    t = np.arange(1, PRED + 1)[None, :, None]
    out = (p0[:, None, :] + t * d1[:, None, :] +
           sc[:, None, None] * np.einsum("nji,ntj->nti", R, r))
    still = n_valid <= 1
    out[still] = p0[still][:, None, :]
    return out


class Mlp(torch.nn.Module):
    def __init__(self):
        super().__init__()
        sizes = [input_size()] + HIDDEN + [2 * PRED]
        self.layers = torch.nn.ModuleList(
            torch.nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))

    def forward(self, x):
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i + 1 < len(self.layers):
                x = torch.relu(x)
        return x


def synthetic_windows(rng, count):
    """Trajectories of a small random walker model (no recorded data): walkers at a constant
    speed and turn rate, walkers that start or stop, and people standing with a small sway. They teach the two cases the three recorded scenes cover
    least: clean, smooth tracks (where the newest displacement is the best velocity) and
    standing people (whose displacements are noise)."""
    length = OBS + PRED
    sub = 4  # integration sub-steps per 0.4 s
    dt = STEP_S / sub
    out = np.zeros((count, length, 2))
    for i in range(count):
        kind = rng.uniform()
        pos = np.zeros(2)
        heading = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(0.5, 1.9)
        turn = rng.normal(0.0, SYNTHETIC_TURN_RADPS)  # rad/s, constant per walker
        target = speed
        if kind < 0.2:  # standing
            speed = target = 0.0
        elif kind < 0.3:  # starts or stops at a random time
            t_switch = rng.uniform(0.0, length * STEP_S)
            start_moving = rng.uniform() < 0.5
        for k in range(length * sub):
            t = k * dt
            if 0.2 <= kind < 0.3:
                moving = (t >= t_switch) if start_moving else (t < t_switch)
                goal = target if moving else 0.0
                speed += np.clip(goal - speed, -1.0 * dt, 1.0 * dt)
            if kind >= 0.2:
                heading += turn * dt
            pos = pos + speed * dt * np.array([math.cos(heading), math.sin(heading)])
            if k % sub == sub - 1:
                out[i, k // sub] = pos
        if kind < 0.2:
            out[i] += np.cumsum(rng.normal(0.0, 0.01, size=(length, 2)), 0)
    return out


def smooth(windows, sigma):
    """Windows low-pass filtered along time (Gaussian kernel of `sigma` steps, edges
    renormalised): clean tracks whose velocity changes are real, not tracker noise."""
    L = windows.shape[1]
    t = np.arange(L)
    k = np.exp(-0.5 * ((t[:, None] - t[None, :]) / sigma) ** 2)
    k /= k.sum(1, keepdims=True)
    return np.einsum("ij,njc->nic", k, windows)


def augment(windows, rng, copies, near=None):
    """Mirror and speed-scale whole windows about their last observed point (rotations are
    removed by the canonical frame), and add observation noise to the observed part. Speed
    scales are log-uniform in [0.6, 1.7]: ETH's benchmark file runs 5/3 faster than real time
    (data README, quirk 1), hotel and zara1 do not. Half the copies get Gaussian noise with a
    standard deviation uniform in [0, 0.04] m on the observed positions, so that the jitter of
    a history tells the network how far to trust its newest displacement. Neighbour rows (near,
    or None) are mirrored with their window and their displacements speed-scaled; their
    positions are not scaled (a faster walker does not keep others farther away). Returns the
    windows, and with near also the rows."""
    out = [windows]
    out_near = [near]
    base = windows
    if SMOOTH_SIGMA_STEPS > 0.0 and near is not None:
        raise SystemExit("smoothed copies and neighbour features do not combine")
    if SMOOTH_SIGMA_STEPS > 0.0:
        base = np.concatenate([windows, smooth(windows, SMOOTH_SIGMA_STEPS)], 0)
        out.append(base[len(windows):])
    for _ in range(copies):
        w = base - base[:, OBS - 1:OBS, :]
        scale = np.exp(rng.uniform(math.log(SCALE_RANGE[0]), math.log(SCALE_RANGE[1]),
                                    size=(len(w), 1, 1)))
        flip = np.where(rng.uniform(size=(len(w), 1, 1)) < 0.5, -1.0, 1.0)
        w = w * scale
        w[:, :, 0] *= flip[:, :, 0]
        sigma = np.where(rng.uniform(size=(len(w), 1, 1)) >= NOISY_FRACTION, 0.0,
                         rng.uniform(0.0, NOISE_MAX_M, size=(len(w), 1, 1)))
        w[:, :OBS] += sigma * rng.normal(size=(len(w), OBS, 2))
        out.append(w)
        if near is not None:
            n = near.copy()
            n[:, :, 2:4] *= scale
            n[:, :, 0] *= flip[:, :, 0]
            n[:, :, 2] *= flip[:, :, 0]
            out_near.append(n)
    if near is None:
        return np.concatenate(out, 0)
    return np.concatenate(out, 0), np.concatenate(out_near, 0)


def train(windows, seed, epochs, log=None, near=None):
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    synthetic = synthetic_windows(rng, SYNTHETIC) if SYNTHETIC > 0 else np.zeros((0, 20, 2))
    if near is not None and SYNTHETIC > 0:
        raise SystemExit("synthetic walkers and neighbour features do not combine")
    if near is None:
        data = augment(np.concatenate([windows, synthetic], 0), rng, copies=3)
    else:
        data, data_near = augment(windows, rng, 3, near)
    model = Mlp()
    opt = torch.optim.Adam(model.parameters(), lr=2e-3, weight_decay=1e-5)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs)
    batch = 256
    t = torch.arange(1, PRED + 1, dtype=torch.float32)[None, :, None]
    for epoch in range(epochs):
        perm = rng.permutation(len(data))
        total = 0.0
        for b in range(0, len(perm), batch):
            w = data[perm[b:b + batch]]
            n_valid = np.full(len(w), OBS)
            short = rng.uniform(size=len(w)) < 0.3
            n_valid[short] = rng.integers(2, OBS, size=int(short.sum()))
            x, R, p0, d1, sc = features(w[:, :OBS], n_valid,
                                    None if near is None else data_near[perm[b:b + batch]])
            fut = w[:, OBS:]
            # target residual in the canonical frame
            cv = p0[:, None, :] + np.arange(1, PRED + 1)[None, :, None] * d1[:, None, :]
            target = np.einsum("nij,ntj->nti", R, fut - cv) / sc[:, None, None]
            xt = torch.tensor(x, dtype=torch.float32)
            yt = torch.tensor(target, dtype=torch.float32)
            st = torch.tensor(sc, dtype=torch.float32)[:, None]  # back to metres
            r = model(xt).reshape(-1, PRED, 2)
            err = torch.linalg.norm(r - yt, dim=2) * st
            loss = err.mean() + 0.5 * err[:, -1].mean()
            if RESIDUAL_PENALTY > 0.0:  # deviate from constant velocity only when it pays
                loss = loss + RESIDUAL_PENALTY * (torch.linalg.norm(r, dim=2) * st).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(w)
        sched.step()
        if log and (epoch % 10 == 0 or epoch + 1 == epochs):
            log("  epoch %3d loss %.4f" % (epoch, total / len(data)))
    model.eval()
    return model


def ade_fde(pred, fut):
    e = np.linalg.norm(pred - fut, axis=2)
    return float(e.mean()), float(e[:, -1].mean())


def cv_pred(obs):
    d1 = obs[:, -1] - obs[:, -2]
    return obs[:, -1:, :] + np.arange(1, PRED + 1)[None, :, None] * d1[:, None, :]


def write_weights(model, path, meta):
    layers = list(model.layers)
    with open(path, "w") as f:
        f.write("coconav-learned-predictor 1\n")
        for k, v in meta.items():
            f.write("# %s: %s\n" % (k, v))
        f.write("obs_steps %d\npred_steps %d\nstep_s %.17g\nfeature_scale %.17g\n"
                "min_heading_m %.17g\n" % (NET_OBS, PRED, STEP_S, FEATURE_SCALE, MIN_HEADING_M))
        if SPEED_NORM_M > 0.0:
            f.write("speed_norm_m %.17g\n" % SPEED_NORM_M)
        f.write("layers %d\n" % len(layers))
        for i, layer in enumerate(layers):
            w = layer.weight.detach().numpy().astype(np.float32)
            b = layer.bias.detach().numpy().astype(np.float32)
            act = "relu" if i + 1 < len(layers) else "linear"
            f.write("layer %d %d %s\n" % (w.shape[1], w.shape[0], act))
            for row in w:
                f.write(" ".join("%.9g" % v for v in row) + "\n")
            f.write(" ".join("%.9g" % v for v in b) + "\n")
        f.write("end\n")


def reference_cases(seed):
    """Synthetic histories (no recorded data in the repository): curved, accelerating, standing,
    noisy and short ones, in metres on the 0.4 s grid."""
    rng = np.random.default_rng(seed + 1000)
    cases = []
    for i in range(24):
        speed = rng.uniform(0.0, 2.0) * STEP_S
        heading = rng.uniform(-math.pi, math.pi)
        turn = rng.uniform(-0.3, 0.3)
        start = rng.uniform(-10, 10, size=2)
        pts = [start]
        for _ in range(OBS - 1):
            heading += turn
            pts.append(pts[-1] + speed * np.array([math.cos(heading), math.sin(heading)]))
        pts = np.asarray(pts) + rng.normal(0, 0.02, size=(OBS, 2))
        n = OBS if i < 16 else int(rng.integers(1, OBS))
        cases.append((pts, n))
    cases.append((np.tile(np.array([[1.5, -2.0]]), (OBS, 1)), OBS))  # standing still
    return cases


def main():
    global NEIGHBOURS, NEIGHBOUR_RADIUS_M
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["baselines", "loo", "train"])
    ap.add_argument("--data", default=os.environ.get(
        "COCONAV_ETH_UCY_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "shared",
                                            "data", "eth_ucy")))
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--out")
    ap.add_argument("--reference")
    ap.add_argument("--json")
    ap.add_argument("--neighbours", type=int, default=0,
                    help="loo only: add the features of the M nearest neighbours (experiment; "
                         "the C++ predictor reads none)")
    ap.add_argument("--ensemble", type=int, default=1,
                    help="loo only: evaluate the mean forecast of K models trained with seeds "
                         "seed .. seed + K - 1 (experiment; the C++ predictor runs one model)")
    ap.add_argument("--weights-dir",
                    help="loo only: also write each fold's weights to "
                         "DIR/loo_<scene>_seed<S>.txt (for coconav_predict_eval --weights)")
    ap.add_argument("--neighbour-radius", type=float, default=NEIGHBOUR_RADIUS_M,
                    help="loo only: neighbours farther than this many metres are absent")
    args = ap.parse_args()
    if args.neighbours < 0 or not args.neighbour_radius > 0.0:
        ap.error("--neighbours must be >= 0 and --neighbour-radius > 0")
    if args.ensemble < 1:
        ap.error("--ensemble must be >= 1")
    if args.ensemble > 1 and args.mode != "loo":
        ap.error("--ensemble is an experiment of 'loo': the C++ predictor runs one model")
    if args.weights_dir and (args.mode != "loo" or args.ensemble > 1 or args.neighbours > 0):
        ap.error("--weights-dir is an option of 'loo' with one model and no neighbour features")
    if args.neighbours > 0 and args.mode != "loo":
        ap.error("--neighbours is an experiment of 'loo': the C++ predictor reads no neighbour "
                 "features, so 'train' cannot write them")
    NEIGHBOURS = args.neighbours
    NEIGHBOUR_RADIUS_M = args.neighbour_radius
    torch.set_num_threads(1)
    log = lambda s: print(s, flush=True)  # noqa: E731
    near = {}
    scenes = {}
    for s in SCENES:
        if NEIGHBOURS > 0:
            scenes[s], near[s] = load_windows(os.path.join(args.data, s), with_neighbours=True)
        else:
            scenes[s] = load_windows(os.path.join(args.data, s))
    start = time.time()

    if args.mode == "baselines":
        for s, w in scenes.items():
            a, f = ade_fde(cv_pred(w[:, :OBS]), w[:, OBS:])
            log("%-10s windows %5d  cv ADE %.3f FDE %.3f" % (s, len(w), a, f))
        return

    if args.mode == "loo":
        rows = []
        for held in SCENES:
            train_w = np.concatenate([scenes[s] for s in SCENES if s != held], 0)
            train_near = (np.concatenate([near[s] for s in SCENES if s != held], 0)
                          if NEIGHBOURS > 0 else None)
            log("train without %s (%d windows)" % (held, len(train_w)))
            w = scenes[held]
            forecasts = []
            for member in range(args.ensemble):
                model = train(train_w, args.seed + member, args.epochs, log, train_near)
                if args.weights_dir:
                    os.makedirs(args.weights_dir, exist_ok=True)
                    write_weights(model, os.path.join(
                        args.weights_dir, "loo_%s_seed%d.txt" % (held.split(".")[0], args.seed)),
                        {"trained_by": "scripts/train_learned_predictor.py loo --seed %d "
                                       "--epochs %d (fold without %s)" %
                                       (args.seed, args.epochs, held)})
                forecasts.append(predict_positions(model, w[:, :OBS], np.full(len(w), OBS),
                                                   near.get(held)))
            a, f = ade_fde(np.mean(forecasts, 0), w[:, OBS:])
            ca, cf = ade_fde(cv_pred(w[:, :OBS]), w[:, OBS:])
            rows.append({"scene": held, "windows": len(w), "cv_ade_m": ca, "cv_fde_m": cf,
                         "learned_ade_m": a, "learned_fde_m": f,
                         "fde_change": f / cf - 1.0})
            log("%-10s cv %.3f/%.3f learned %.3f/%.3f (FDE %+.1f%%)" %
                (held, ca, cf, a, f, 100 * (f / cf - 1)))
        log("elapsed %.0f s" % (time.time() - start))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"seed": args.seed, "epochs": args.epochs, "neighbours": NEIGHBOURS,
                           "ensemble": args.ensemble,
                           "rows": rows}, fh, indent=1)
        return

    train_w = np.concatenate([scenes[s] for s in SCENES], 0)
    model = train(train_w, args.seed, args.epochs, log)
    digests = {s: hashlib.sha256(open(os.path.join(args.data, s), "rb").read()).hexdigest()
               for s in SCENES}
    meta = {
        "trained_by": "scripts/train_learned_predictor.py train --seed %d --epochs %d" %
                      (args.seed, args.epochs),
        "data": ", ".join("%s sha256 %s" % (s, d) for s, d in digests.items()),
        "windows": "%d (8 observed + 12 predicted steps of 0.4 s, stride 1)" % len(train_w),
        "torch": torch.__version__,
    }
    if args.out:
        write_weights(model, args.out, meta)
        log("wrote %s" % args.out)
    if args.reference:
        cases = reference_cases(args.seed)
        obs = np.stack([c[0] for c in cases])
        n_valid = np.array([c[1] for c in cases])
        pred = predict_positions(model, obs, n_valid)
        with open(args.reference, "w") as f:
            f.write("# coconav::LearnedPredictor reference outputs, written by "
                    "scripts/train_learned_predictor.py train (torch %s)\n" % torch.__version__)
            f.write("# per case: 'case n' then n lines of observed x y (oldest first, the newest "
                    "last), then 12 lines of predicted x y at 0.4 s steps\n")
            f.write("cases %d\n" % len(cases))
            for k in range(len(cases)):
                n = int(n_valid[k])
                f.write("case %d\n" % n)
                for p in obs[k, OBS - n:]:
                    f.write("%.17g %.17g\n" % (p[0], p[1]))
                for p in pred[k]:
                    f.write("%.17g %.17g\n" % (p[0], p[1]))
        log("wrote %s" % args.reference)
    for s, w in scenes.items():
        a, f = ade_fde(predict_positions(model, w[:, :OBS], np.full(len(w), OBS)), w[:, OBS:])
        log("%-10s (in training set) learned ADE %.3f FDE %.3f" % (s, a, f))
    log("elapsed %.0f s" % (time.time() - start))


if __name__ == "__main__":
    sys.exit(main())
