#!/usr/bin/env python3
"""Writes tress's two sample environments as Radiance .hdr lat-long maps (pure Python, no
downloads): assets/environments/studio.hdr (a neutral photo studio: dim grey walls, a large
softbox key, a strip fill, a rim strip, a floor) and sky.hdr (a clear sky: zenith-to-horizon
gradient, a sun of 0.53° diameter 35° above the horizon, a grey-brown ground).

Usage: python3 scripts/assets/make_environments.py [OUTDIR]   (default assets/environments)
The lat-long convention is tress's (docs: crates/tress-render/src/envmap.rs): texel (col, row)
of a W×H map looks toward (sin φ sin θ, cos θ, −cos φ sin θ) with θ = π(row + 0.5)/H and
φ = 2π((col + 0.5)/W − 0.5); the image center is −z, the top row +y.
"""
import math
import os
import sys

W, H = 512, 256


def direction(col, row):
    theta = math.pi * (row + 0.5) / H
    phi = 2.0 * math.pi * ((col + 0.5) / W - 0.5)
    return (math.sin(phi) * math.sin(theta), math.cos(theta), -math.cos(phi) * math.sin(theta))


def normalize(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def smooth(e0, e1, x):
    t = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def studio(d):
    """Neutral grey: walls 0.06, floor 0.09; a 40° softbox key up front-left (radiance 6), a
    tall strip fill to the right (1.2), a rim strip behind (4)."""
    base = 0.09 if d[1] < -0.05 else 0.06
    rgb = [base, base, base]
    lights = [((-0.55, 0.55, 0.63), 20.0, 6.0, (1.0, 0.98, 0.95)),   # key: dir, radius°, L, tint
              ((0.9, 0.15, 0.4), 14.0, 1.2, (0.95, 0.97, 1.0)),      # fill
              ((0.1, 0.45, -0.89), 9.0, 4.0, (1.0, 1.0, 1.0))]       # rim
    for axis, radius, radiance, tint in lights:
        c = dot(d, normalize(axis))
        k = smooth(math.cos(math.radians(radius * 1.1)), math.cos(math.radians(radius * 0.9)), c)
        for i in range(3):
            rgb[i] += k * radiance * tint[i]
    return rgb


SUN = normalize((0.5, math.sin(math.radians(35.0)), 0.7))


def sky(d):
    """Clear sky (linear Rec.709): blue zenith 0.25/0.45/0.9 to a paler horizon 0.8/0.9/1.0,
    ×1.5; a sun disc of radiance 2e4 (0.53° across) with a soft aureole; ground 0.12/0.1/0.08."""
    if d[1] < 0.0:
        g = 0.12 + 0.03 * smooth(-0.2, 0.0, d[1])
        return [g, g * 0.85, g * 0.65]
    t = 1.0 - math.pow(1.0 - d[1], 3.0)
    zen, hor = (0.25, 0.45, 0.9), (0.8, 0.9, 1.0)
    rgb = [1.5 * (h + (z - h) * t) for z, h in zip(zen, hor)]
    c = dot(d, SUN)
    aureole = 3.0 * math.exp(-(1.0 - c) * 60.0)
    return [x + aureole for x in rgb]


# The sun: radiance 2e4 over a disc 0.53° across, far smaller than a texel, so its irradiance
# (L · 2π(1 − cos 0.265°)) goes into the one texel holding its direction, spread over that
# texel's solid angle: the map keeps the sun's energy exactly.
SUN_IRRADIANCE = 2.0e4 * 2.0 * math.pi * (1.0 - math.cos(math.radians(0.265)))
SUN_TINT = (1.0, 0.95, 0.88)


def sun_texel():
    theta = math.acos(SUN[1])
    phi = math.atan2(SUN[0], -SUN[2])
    col = int((phi / (2.0 * math.pi) + 0.5) * W) % W
    row = min(int(theta / math.pi * H), H - 1)
    t0, t1 = math.pi * row / H, math.pi * (row + 1) / H
    solid = 2.0 * math.pi / W * (math.cos(t0) - math.cos(t1))
    return col, row, SUN_IRRADIANCE / solid


def rgbe(rgb):
    m = max(rgb)
    if m < 1e-32:
        return bytes((0, 0, 0, 0))
    e = math.frexp(m)[1]
    scale = math.ldexp(1.0, -e) * 256.0
    return bytes([min(255, int(c * scale)) for c in rgb] + [e + 128])


def write_hdr(path, shade, point=None):
    """Each texel the mean of 2x2 samples of `shade`; `point` = (col, row, radiance) adds a
    source smaller than a texel."""
    out = bytearray(b"#?RADIANCE\n# tress sample environment (scripts/assets/make_environments.py)\n"
                    b"FORMAT=32-bit_rle_rgbe\n\n")
    out += f"-Y {H} +X {W}\n".encode()
    n = 2
    for row in range(H):
        for col in range(W):
            acc = [0.0, 0.0, 0.0]
            for j in range(n):
                for i in range(n):
                    d = direction(col - 0.5 + (i + 0.5) / n, row - 0.5 + (j + 0.5) / n)
                    for k, v in enumerate(shade(d)):
                        acc[k] += v
            rgb = [a / (n * n) for a in acc]
            if point and (col, row) == point[:2]:
                rgb = [c + point[2] * t for c, t in zip(rgb, SUN_TINT)]
            out += rgbe(rgb)
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(out)
    os.replace(tmp, path)


def main():
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..", "assets", "environments")
    os.makedirs(outdir, exist_ok=True)
    write_hdr(os.path.join(outdir, "studio.hdr"), studio)
    write_hdr(os.path.join(outdir, "sky.hdr"), sky, sun_texel())


if __name__ == "__main__":
    main()
