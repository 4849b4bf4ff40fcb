#!/usr/bin/env python3
"""How well 64 film samples per pixel estimate the coverage of an edge (docs/benchmarks.md,
"The path tracer against Mitsuba 3", the light's silhouette).

For each point set, thousands of random straight edges and disc edges (radius 6 pixels) are
laid through a unit pixel; the error is the fraction of points inside against the exact
coverage (a 512x512 grid). The sets, all of 64 points, freshly randomized per trial:
  jitter      8x8 stratified jitter;
  cmj         Kensler's correlated multi-jittered sampling (Pixar TM 13-01, 2013), what
              Mitsuba's `multijitter` sampler draws;
  owen        the Sobol (0,2)-sequence's first two dimensions under full nested uniform (Owen)
              scrambling, with a random tree per trial;
  metarender  the construction of metarender's `Sampler` (src/render/sampler.rs, [Burley20]):
              the index shuffled and each coordinate scrambled with the Laine-Karras hash.

    .bench/venv/bin/python bench/film_edges.py [TRIALS]      (numpy; default 4000 trials)
"""
import sys

import numpy as np

N = 64
M32 = 0xFFFFFFFF
rng = np.random.default_rng(1)


def rev32(x):
    return int(f"{x:032b}"[::-1], 2)


# Sobol's second dimension: direction numbers v0 = 2^31, v(k+1) = vk ^ (vk >> 1).
DIRS = [1 << 31]
for _ in range(31):
    DIRS.append(DIRS[-1] ^ (DIRS[-1] >> 1))


def sobol1(i):
    r = 0
    for b in range(32):
        if (i >> b) & 1:
            r ^= DIRS[b]
    return r


def jitter():
    g = np.stack(np.meshgrid(np.arange(8), np.arange(8)), -1).reshape(-1, 2)
    return (g + rng.random((N, 2))) / 8


def _permute(i, n, p):
    # Kensler (2013), listing 3
    w = n - 1
    w |= w >> 1
    w |= w >> 2
    w |= w >> 4
    w |= w >> 8
    w |= w >> 16
    while True:
        i ^= p
        i = (i * 0xE170893D) & M32
        i ^= p >> 16
        i ^= (i & w) >> 4
        i ^= p >> 8
        i = (i * 0x0929EB3F) & M32
        i ^= p >> 23
        i ^= (i & w) >> 1
        i = (i * (1 | p >> 27)) & M32
        i = (i * 0x6935FA69) & M32
        i ^= (i & w) >> 11
        i = (i * 0x74DCB303) & M32
        i ^= (i & w) >> 2
        i = (i * 0x9E501CC3) & M32
        i ^= (i & w) >> 2
        i = (i * 0xC860A3DF) & M32
        i &= w
        i ^= i >> 5
        if i < n:
            return (i + p) % n


def cmj():
    # Kensler (2013), listing 5, m = n = 8; the jitter from numpy (the paper hashes it)
    p = int(rng.integers(2**32))
    out = []
    for s in range(N):
        sx = _permute(s % 8, 8, (p * 0xA511E9B3) & M32)
        sy = _permute(s // 8, 8, (p * 0x63D83595) & M32)
        jx, jy = rng.random(2)
        out.append(((s % 8 + (sy + jx) / 8) / 8, (s // 8 + (sx + jy) / 8) / 8))
    return np.array(out)


def _owen(xs):
    # nested uniform scrambling: one random flip per node of the binary tree of prefixes
    flips = {}
    out = []
    for x in xs:
        y, prefix = 0, ()
        for b in range(32):
            bit = (x >> (31 - b)) & 1
            y |= (bit ^ flips.setdefault(prefix, int(rng.integers(2)))) << (31 - b)
            prefix += (bit,)
        out.append(y)
    return np.array(out, dtype=np.float64)


def owen():
    xs = [rev32(i) for i in range(N)]
    ys = [sobol1(i) for i in range(N)]
    return np.stack([_owen(xs), _owen(ys)], 1) / 2**32


def _lk(x, seed):
    # [Burley20, listing 2]
    x = (x + seed) & M32
    x ^= (x * 0x6C50B47C) & M32
    x ^= (x * 0xB82F1E52) & M32
    x ^= (x * 0xC7AFE638) & M32
    x ^= (x * 0x8D22F6E6) & M32
    return x


def metarender():
    # Sampler::next_2d of one dimension pair, with random seeds for (pixel, dimension)
    s0, s1 = (int(v) for v in rng.integers(2**32, size=2))
    out = []
    for idx in range(N):
        i = rev32(_lk(rev32(idx), s0))
        x = rev32(_lk(i, s1))
        y = rev32(_lk(rev32(sobol1(i)), s1 ^ 0x5BD1E995))
        out.append((x / 2**32, y / 2**32))
    return np.array(out)


G = (np.arange(512) + 0.5) / 512
GX, GY = np.meshgrid(G, G)


def edge():
    th = rng.random() * 2 * np.pi
    nx, ny = np.cos(th), np.sin(th)
    c = (rng.random() - 0.5) * 0.8 + 0.5 * (nx + ny)
    return lambda x, y: x * nx + y * ny < c


def disc(r=6.0):
    th, off = rng.random() * 2 * np.pi, rng.random() - 0.5
    cx, cy = 0.5 + (r + off) * np.cos(th), 0.5 + (r + off) * np.sin(th)
    return lambda x, y: (x - cx) ** 2 + (y - cy) ** 2 < r * r


def mse(points, shape, trials):
    se = []
    for _ in range(trials):
        p, f = points(), shape()
        se.append((f(p[:, 0], p[:, 1]).mean() - f(GX, GY).mean()) ** 2)
    return np.mean(se), np.std(se) / np.sqrt(trials)


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
    sets = [("jitter", jitter), ("cmj", cmj), ("owen", owen), ("metarender", metarender)]
    print(f"mean squared coverage error of 64 points, {trials} trials (± standard error)")
    print("| points | straight edges | disc edges (r = 6 px) |")
    print("|---|---|---|")
    for name, points in sets:
        e, de = mse(points, edge, trials)
        d, dd = mse(points, disc, trials)
        print(f"| {name} | {e:.3e} ± {de:.1e} | {d:.3e} ± {dd:.1e} |")


if __name__ == "__main__":
    main()
