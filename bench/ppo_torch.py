#!/usr/bin/python3
"""PyTorch peer of `foos bench ppo`: the Stable-Baselines3 2.x PPO update (separate actor
and critic MLPs with tanh, multi-discrete [11, 11] head, advantage normalisation, clipped
surrogate, value clipping, entropy bonus, global grad-norm clipping, Adam eps 1e-5) on
random data of the same shapes. Prints one JSON line: torch version, the BLAS that is
really loaded (from /proc/self/maps), threads and samples/s = buffer * epochs / time.

Run with Debian's python3-torch and libopenblas0-openmp installed (without OpenBLAS torch
falls back to the reference BLAS and is 10 to 20 times slower: not a fair peer).
"""
import argparse
import json
import time

import torch
from torch import nn


def mlp(sizes, out, gain_out):
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        lin = nn.Linear(a, b)
        nn.init.orthogonal_(lin.weight, gain=2 ** 0.5)
        nn.init.zeros_(lin.bias)
        layers += [lin, nn.Tanh()]
    head = nn.Linear(sizes[-1], out)
    nn.init.orthogonal_(head.weight, gain=gain_out)
    nn.init.zeros_(head.bias)
    layers.append(head)
    return nn.Sequential(*layers)


def loaded_blas():
    try:
        with open("/proc/self/maps") as f:
            maps = f.read()
    except OSError:
        return "unknown"
    for name in ("openblas", "libmkl", "blis", "libblas.so"):
        if name in maps:
            for line in maps.splitlines():
                if name in line:
                    return line.split()[-1]
    return "unknown"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--obs-dim", type=int, default=14)
    p.add_argument("--layers", default="128,128")
    p.add_argument("--minibatch", type=int, default=64)
    p.add_argument("--buffer", type=int, default=2048)
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    hidden = [int(x) for x in a.layers.split(",")]
    nvec = [11, 11]
    actor = mlp([a.obs_dim] + hidden, sum(nvec), 0.01)
    critic = mlp([a.obs_dim] + hidden, 1, 1.0)
    params = list(actor.parameters()) + list(critic.parameters())
    opt = torch.optim.Adam(params, lr=3e-4, eps=1e-5)
    N = a.buffer
    obs = torch.randn(N, a.obs_dim)
    with torch.no_grad():
        logits = actor(obs).split(nvec, dim=1)
        acts = torch.stack([torch.distributions.Categorical(logits=l).sample() for l in logits], dim=1)
        old_logp = sum(torch.distributions.Categorical(logits=l).log_prob(acts[:, i]) for i, l in enumerate(logits))
        old_v = critic(obs).flatten()
    adv_all = torch.randn(N)
    ret_all = old_v + adv_all
    clip, clip_vf, ent_coef, vf_coef, max_norm = 0.2, 0.2, 0.01, 0.5, 0.5

    def update():
        for _ in range(a.epochs):
            perm = torch.randperm(N)
            for s in range(0, N, a.minibatch):
                idx = perm[s:s + a.minibatch]
                o, ac, lp_old, v_old = obs[idx], acts[idx], old_logp[idx], old_v[idx]
                adv, ret = adv_all[idx], ret_all[idx]
                dists = [torch.distributions.Categorical(logits=l) for l in actor(o).split(nvec, dim=1)]
                logp = sum(d.log_prob(ac[:, i]) for i, d in enumerate(dists))
                ent = sum(d.entropy() for d in dists)
                v = critic(o).flatten()
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                ratio = torch.exp(logp - lp_old)
                pg = -torch.min(adv * ratio, adv * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
                v_pred = v_old + torch.clamp(v - v_old, -clip_vf, clip_vf)
                vl = ((ret - v_pred) ** 2).mean()
                loss = pg + ent_coef * (-ent.mean()) + vf_coef * vl
                with torch.no_grad():
                    log_ratio = logp - lp_old
                    _ = torch.mean((torch.exp(log_ratio) - 1) - log_ratio).item()
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(params, max_norm)
                opt.step()

    update()  # warm-up
    times = []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        update()
        times.append(time.perf_counter() - t0)
    times.sort()
    t = times[len(times) // 2]
    print(json.dumps({"torch": torch.__version__, "blas": loaded_blas(), "threads": a.threads,
                      "layers": hidden, "minibatch": a.minibatch, "buffer": N, "epochs": a.epochs,
                      "samples_per_s": N * a.epochs / t}))


if __name__ == "__main__":
    main()
