"""Fits the microfiber sheen's LTC table (core/src/microfiber_sheen_table.inc), which Blender 4+'s sheen
(Principled's Sheen layer, the Sheen BSDF's Microfiber) renders with.

The model is Zeltner, Burley and Chiang's (2022, "Practical Multiple-Scattering Sheen Using Linearly
Transformed Cosines"), the reference their published fit (and so Cycles) approximates: a layer of unit
thickness and density filled with white specular microflakes whose SGGX distribution is fibre-like along
the normal, S = diag(1, 1, s^2) with s = alpha^2 (alpha: the sheen roughness). Light enters from the top
and random-walks: free flights with the direction's extinction sqrt(w^T S w), reflection off a visible
microflake normal, at most 16 scatterings. A walk counts as reflected when it leaves through the top, or
when its 16th scattering sends it upwards (the reference's own convention).

What a renderer evaluates is a linearly transformed cosine: for a view at cosine mu and roughness alpha,
f cos_i = R (1/pi) z_i (A / |M^-1 w_i|^2)^2 with M^-1 = [[A, 0, B], [0, A, 0], [0, 0, 1]] in the frame
whose x axis is the view's tangent direction; its density is the same expression without R, so it is
sampled exactly and R is its directional albedo. Each table cell (32 view cosines x 32 roughnesses, both
at i / 31 but no lower than 0.01) holds R, the reflected fraction of 100 000 walks, and an (A, B) found
by a small Nelder-Mead search warm-started from the rougher neighbour. Where the layer reflects at
least 40% of the walks, (A, B) minimise the cubed difference between R x the LTC and the walks' exits
binned over 32 x 32 outgoing directions (uniform in theta and phi), a fit of the lobe's values; where it
reflects less, those bins hold a few exits each and that loss is biased by their noise (measured: A
0.76 for 0.58 head-on at roughness 0.5, a sheen 12% too dark at grazing light), so (A, B) maximise the
exits' likelihood under the LTC's density instead. Cells that reflect less than 3e-6 keep A = B = 0 (no
lobe). All of it written here from the
paper's description; each cell has its own seeded random stream, so the tool reproduces the table.

    .venv/bin/python tools/fit_microfiber_sheen.py            # rewrites the table (a few minutes)
"""
from __future__ import annotations

import argparse
import multiprocessing
import sys
from pathlib import Path

import numpy as np

TABLE = Path(__file__).resolve().parent.parent / "core" / "src" / "microfiber_sheen_table.inc"
SIZE = 32
WALKS = 100_000
MAX_SCATTERINGS = 16
SEED = 2022
# The binned fit needs well-filled bins (about 40 exits each on average); sparser cells are fit by likelihood.
BINNED_FIT_MIN_ALBEDO = 0.4


def grid():
    """The table's axes (view cosine, roughness): 32 nodes at i / 31, floored at 0.01 as the model needs."""
    axis = np.maximum(0.01, np.linspace(0.0, 1.0, SIZE))
    return axis, axis


def outgoing_directions():
    """The centres of the 32 x 32 exit bins, theta in (0, pi/2) and phi in (0, pi) (the layer is symmetric
    about the plane of incidence), as unit vectors (32, 32, 3)."""
    theta = (np.arange(SIZE) + 0.5) / SIZE * 0.5 * np.pi
    phi = (np.arange(SIZE) + 0.5) / SIZE * np.pi
    p, t = np.meshgrid(phi, theta)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


def _normalized(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def walk_layer(mu: float, alpha: float, walks: int, rng) -> np.ndarray:
    """The directions in which the fibre layer reflects `walks` rays arriving at cosine mu (from +x, in
    the x-z plane); those it absorbs or lets through are not returned."""
    s = alpha * alpha
    d = np.tile([-np.sqrt(max(0.0, 1.0 - mu * mu)), 0.0, -mu], (walks, 1))  # propagation directions
    depth = np.zeros(walks)  # below the top; 1 is the bottom
    alive = np.arange(walks)
    exits = []
    for _ in range(MAX_SCATTERINGS):
        dd = d[alive]
        extinction = np.sqrt(dd[:, 0] ** 2 + dd[:, 1] ** 2 + (s * dd[:, 2]) ** 2)
        depth_after = depth[alive] - dd[:, 2] * (-np.log1p(-rng.random(len(alive))) / extinction)
        top = depth_after < 0.0
        exits.append(dd[top])
        inside = ~top & (depth_after <= 1.0)
        alive, dd = alive[inside], dd[inside]
        depth[alive] = depth_after[inside]
        # A microflake normal visible from v = -d: the flakes are the normals of the ellipsoid S^-1/2 (unit
        # sphere); S^1/2 maps it onto the sphere, where visible points are uniform on the disc facing the
        # mapped view, and maps their normals back.
        view = -dd
        view[:, 2] *= s
        view = _normalized(view)
        helper = np.where(np.abs(view[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
        e1 = _normalized(np.cross(helper, view))
        e2 = np.cross(view, e1)
        r, phi = np.sqrt(rng.random(len(alive))), 2.0 * np.pi * rng.random(len(alive))
        m = ((r * np.cos(phi))[:, None] * e1 + (r * np.sin(phi))[:, None] * e2 +
             np.sqrt(np.maximum(0.0, 1.0 - r * r))[:, None] * view)
        m[:, 2] *= s
        m = _normalized(m)
        d[alive] = dd - 2.0 * np.sum(dd * m, axis=1, keepdims=True) * m
    last = d[alive]
    exits.append(last[last[:, 2] >= 0.0])
    return np.concatenate(exits)


def exit_density(exits: np.ndarray, walks: int) -> np.ndarray:
    """f cos_o averaged over each exit bin: the share of walks leaving through it per steradian."""
    theta = np.arccos(np.clip(exits[:, 2], 0.0, 1.0))
    phi = np.abs(np.arctan2(exits[:, 1], exits[:, 0]))
    counts, _, _ = np.histogram2d(theta, phi, bins=SIZE, range=[[0.0, 0.5 * np.pi], [0.0, np.pi]])
    edges = np.linspace(0.0, 0.5 * np.pi, SIZE + 1)
    solid_angle = 2.0 * (np.cos(edges[:-1]) - np.cos(edges[1:]))[:, None] * (np.pi / SIZE)  # both phi signs
    return counts / (walks * solid_angle)


def ltc_shape(a: float, b: float, wo: np.ndarray) -> np.ndarray:
    """The LTC's density (1/pi) z (a / |M^-1 w|^2)^2: its value for R = 1."""
    x, y, z = wo[..., 0], wo[..., 1], wo[..., 2]
    length2 = (a * x + b * z) ** 2 + (a * y) ** 2 + z * z
    return np.maximum(z, 0.0) * (a / length2) ** 2 / np.pi


def _nelder_mead(f, x0, step=0.05, tolerance=1e-10, iterations=2000):
    """Minimises f over R^2 from x0 (an initial simplex of x0 and x0 + step along each axis)."""
    simplex = np.array([x0, x0 + [step, 0.0], x0 + [0.0, step]], float)
    values = np.array([f(p) for p in simplex])
    for _ in range(iterations):
        order = np.argsort(values)
        simplex, values = simplex[order], values[order]
        if abs(values[-1] - values[0]) <= tolerance * (abs(values[0]) + 1e-30) and \
                np.abs(simplex[1:] - simplex[0]).max() < 1e-7:
            break
        centre = simplex[:-1].mean(axis=0)
        reflected = centre + (centre - simplex[-1])
        fr = f(reflected)
        if fr < values[0]:
            expanded = centre + 2.0 * (centre - simplex[-1])
            fe = f(expanded)
            simplex[-1], values[-1] = (expanded, fe) if fe < fr else (reflected, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = reflected, fr
        else:  # contract: outside the simplex towards the reflection, or inside towards the worst
            outside = fr < values[-1]
            contracted = centre + 0.5 * ((reflected if outside else simplex[-1]) - centre)
            fc = f(contracted)
            if fc < (fr if outside else values[-1]):
                simplex[-1], values[-1] = contracted, fc
            else:  # shrink towards the best vertex
                simplex[1:] = simplex[0] + 0.5 * (simplex[1:] - simplex[0])
                values[1:] = [f(p) for p in simplex[1:]]
    best = int(np.argmin(values))
    return simplex[best]


def fit_cell(mu_index: int, alpha_index: int, start=(1.0, 0.0)):
    """(A, B, R) of one table cell."""
    mus, alphas = grid()
    rng = np.random.default_rng([SEED, mu_index, alpha_index])
    exits = walk_layer(mus[mu_index], alphas[alpha_index], WALKS, rng)
    r = len(exits) / WALKS
    if r < 3e-6:
        return 0.0, 0.0, r
    if r >= BINNED_FIT_MIN_ALBEDO:
        target, wo = exit_density(exits, WALKS), outgoing_directions()

        def loss(x):  # (A, B) and (-A, -B) are the same lobe
            return float((np.abs(r * ltc_shape(abs(x[0]), x[1], wo) - target) ** 3).sum())
    else:
        def loss(x):  # the exits' negative log-likelihood under the LTC's density
            return float(-np.log(np.maximum(ltc_shape(abs(x[0]), x[1], exits), 1e-300)).sum())

    x = _nelder_mead(loss, np.asarray(start, float))
    return abs(float(x[0])), float(x[1]) * (1.0 if x[0] >= 0 else -1.0), r


def fit_row(mu_index: int):
    """One view cosine's cells, rough to smooth, each search starting from its rougher neighbour's result."""
    row = np.zeros((3, SIZE))
    start = (1.0, 0.0)
    for j in reversed(range(SIZE)):
        row[:, j] = fit_cell(mu_index, j, start)
        if row[0, j] > 0.0:
            start = (row[0, j], row[1, j])
    return row


def fit_table(processes: int | None = None):
    """table[k][j][i]: parameter k (A, B, R) at roughness node j and view-cosine node i."""
    table = np.zeros((3, SIZE, SIZE))
    with multiprocessing.Pool(processes) as pool:
        for i, row in enumerate(pool.imap(fit_row, range(SIZE))):
            table[:, :, i] = row
            print(f"view cosine {i + 1}/{SIZE}", file=sys.stderr)
    return table


def _literal(v: float) -> str:
    """A C++ float literal's digits (six significant), with the point a suffix f needs."""
    text = f"{v:.6g}"
    return text if any(c in text for c in ".e") else text + ".0"


def format_table(table) -> str:
    lines = ["// Generated by tools/fit_microfiber_sheen.py (the microfiber sheen's LTC fit): do not edit.",
             "// Three 32 x 32 blocks (A, B, R), each row one roughness (j / 31), each column a view cosine (i / 31)."]
    for k in range(3):
        for j in range(SIZE):
            lines.append(" ".join(f"{_literal(v)}f," for v in table[k, j]))
    return "\n".join(lines) + "\n"


def read_table(path: Path = TABLE) -> np.ndarray:
    text = "\n".join(line for line in path.read_text().splitlines() if not line.startswith("//"))
    values = [float(v.strip().rstrip("f")) for v in text.replace("\n", " ").split(",") if v.strip()]
    return np.array(values).reshape(3, SIZE, SIZE)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--processes", type=int, help="worker processes (default: one per core)")
    args = parser.parse_args(argv)
    TABLE.write_text(format_table(fit_table(args.processes)))
    print(f"wrote {TABLE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
