#!/usr/bin/env python3
"""Manual comparison: the 13-pose fk-loop identification solved with scipy.

NOT run by CI or by `cargo bench` (Cargo only runs the `.rs` benches declared in
Cargo.toml). It backs the README's speed comparison against
`cargo bench --bench identification` (`identify_demo_13_poses/fk-loop`) and checks that
scipy reaches the same answer as

    cargo run --release -- identify --robot assets/robots/sspm.toml \
        --measurements assets/datasets/sspm-demo/measurements.csv

(after: max position error 7.00 µm on the demo data).

Requirements: Python >= 3.11 (tomllib), numpy and scipy (`pip install numpy scipy`).

    python3 benches/scipy_compare.py [--robot R.toml] [--measurements M.csv]
        [--runs 5] [--method trf|lm|both] [--rust-json OUT.json] [--rust-ms 0.97]

The model is the one of src/calib/identify.rs (fk-loop, covariance weighting):
- 42 parameters ΔS = [δl_1..δl_6, b_1..b_6 (xyz), a_1..a_6 (xyz)], started at the nominal
  robot file's values;
- per measured row, forward kinematics (Newton on the leg lengths, rotation updated
  multiplicatively R <- exp([δω]x) R, pose X = [x y z α β γ], R = Rz(γ) Ry(β) Rx(α)) started
  at the measured pose, real legs = commanded l1..l6 + δl;
- residual [p_meas − p_model; log(R_meas R_model^T)] times L^-1, Σ = L L^T,
  Σ = J^-1 J^-T σ_l² + diag(σ_p² I, σ_θ² I), J the nominal robot's 6x6 Jacobian at the
  measured pose (rows [u_i^T, (R a_i × u_i)^T]), σ_l = 0.0091/√12 mm, σ_p = 0.0006 mm,
  σ_θ = 0.0006/40 rad. The weights are fixed (computed once from the nominal robot).

scipy.optimize.least_squares is used as a user would: default finite-difference Jacobian
('2-point'), default tolerances. The forward kinematics is vectorised over the poses with
numpy (one batched Newton iteration for all poses), which is the fast way to write it in
Python, so the comparison is against a reasonable scipy implementation, not a naive loop.
The Newton iteration is run to 1e-12 mm (tighter than hexcal's 1e-9 mm) so the
finite-difference steps (~1e-8 relative) are not swamped by the iteration's own error.

Reported: wall time of the whole least_squares call (median over --runs), scipy's nfev /
njev and the total number of residual-function calls including those spent on the
finite-difference Jacobian, and the error measures of docs/FORMATS.md for the identified model
(forward kinematics from the model's home, commanded legs + δl).
"""

import argparse
import csv
import json
import math
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parent.parent
SIGMA_LEG = 0.0091 / math.sqrt(12.0)  # mm
SIGMA_POS = 0.0006  # mm
SIGMA_ANG = 0.0006 / 40.0  # rad
FK_TOL = 1e-12  # mm, max leg residual
FK_MAX_IT = 60


# ---------------------------------------------------------------- rotations

def rot_euler(a):
    """R = Rz(γ) Ry(β) Rx(α) for angles a[..., 3] = [α, β, γ]; returns [..., 3, 3]."""
    a = np.asarray(a, dtype=float)
    sa, ca = np.sin(a[..., 0]), np.cos(a[..., 0])
    sb, cb = np.sin(a[..., 1]), np.cos(a[..., 1])
    sg, cg = np.sin(a[..., 2]), np.cos(a[..., 2])
    r = np.empty(a.shape[:-1] + (3, 3))
    r[..., 0, 0] = cg * cb
    r[..., 0, 1] = cg * sb * sa - sg * ca
    r[..., 0, 2] = cg * sb * ca + sg * sa
    r[..., 1, 0] = sg * cb
    r[..., 1, 1] = sg * sb * sa + cg * ca
    r[..., 1, 2] = sg * sb * ca - cg * sa
    r[..., 2, 0] = -sb
    r[..., 2, 1] = cb * sa
    r[..., 2, 2] = cb * ca
    return r


def euler_from_rot(r):
    """β = −asin(r31), α = atan2(r32, r33), γ = atan2(r21, r11) (docs/MODEL.md)."""
    beta = -np.arcsin(np.clip(r[..., 2, 0], -1.0, 1.0))
    alpha = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    gamma = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([alpha, beta, gamma], axis=-1)


def exp_so3(w):
    """Rodrigues: exp([w]x) for w[..., 3]."""
    th = np.linalg.norm(w, axis=-1)
    small = th < 1e-12
    ths = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th**2 / 6.0, np.sin(ths) / ths)
    b = np.where(small, 0.5 - th**2 / 24.0, (1.0 - np.cos(ths)) / ths**2)
    k = np.zeros(w.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2] = -w[..., 2], w[..., 1]
    k[..., 1, 0], k[..., 1, 2] = w[..., 2], -w[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -w[..., 1], w[..., 0]
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + a[..., None, None] * k + b[..., None, None] * (k @ k)


def log_so3(r):
    """Rotation vector w with r = exp([w]x), accurate for small angles."""
    v = 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0)
    th = np.arctan2(s, c)
    f = np.where(s < 1e-15, 1.0, th / np.where(s < 1e-15, 1.0, s))
    return v * f[..., None]


# ---------------------------------------------------------------- model

def unpack(x):
    """ΔS layout of src/calib/params.rs -> (δl[6], b[6,3], a[6,3])."""
    return x[0:6], x[6:24].reshape(6, 3), x[24:42].reshape(6, 3)


def jacobian(b, a, p, r):
    """Kinematic Jacobians [n, 6, 6], rows [u_i^T, (R a_i × u_i)^T], and leg lengths."""
    ra = np.einsum("nij,kj->nki", r, a)  # [n, 6, 3]
    c = p[:, None, :] + ra - b[None, :, :]
    lengths = np.linalg.norm(c, axis=-1)
    u = c / lengths[..., None]
    return np.concatenate([u, np.cross(ra, u)], axis=-1), lengths


def forward_kinematics(b, a, legs, p0, r0):
    """Batched Newton from (p0, r0) for target legs [n, 6].

    Returns (p, r, converged[n], iterations). A backtracking halving of the step keeps the
    residual decreasing, as in src/model/kinematics.rs.
    """
    p, r = p0.copy(), r0.copy()
    j, lengths = jacobian(b, a, p, r)
    f = lengths - legs
    norm2 = np.sum(f * f, axis=-1)
    converged = np.max(np.abs(f), axis=-1) < FK_TOL
    failed = np.zeros_like(converged)
    it = 0
    while not (converged | failed).all() and it < FK_MAX_IT:
        it += 1
        idx = np.flatnonzero(~(converged | failed))
        step = np.linalg.solve(j[idx], -f[idx][..., None])[..., 0]
        t = np.ones(len(idx))
        for _ in range(30):
            p_new = p[idx] + t[:, None] * step[:, :3]
            r_new = exp_so3(t[:, None] * step[:, 3:]) @ r[idx]
            j_new, l_new = jacobian(b, a, p_new, r_new)
            f_new = l_new - legs[idx]
            n_new = np.sum(f_new * f_new, axis=-1)
            ok = n_new < norm2[idx]
            if ok.all():
                break
            t = np.where(ok, t, 0.5 * t)
        failed[idx[~ok]] = True  # no descent: not reachable from the start pose
        k = idx[ok]
        p[k], r[k], j[k], f[k], norm2[k] = p_new[ok], r_new[ok], j_new[ok], f_new[ok], n_new[ok]
        converged = np.max(np.abs(f), axis=-1) < FK_TOL
    return p, r, converged, it


class Problem:
    def __init__(self, robot, rows):
        self.x0 = np.concatenate(
            [robot["leg_offsets"], robot["base_joints"].ravel(), robot["platform_joints"].ravel()]
        )
        self.home = robot["home"]
        self.cmd = np.array([m["legs"] for m in rows])
        self.p_meas = np.array([m["p"] for m in rows])
        # As hexcal stores a measured frame: Euler angles extracted from the matrix.
        self.a_meas = euler_from_rot(np.array([m["r"] for m in rows]))
        self.r_meas = rot_euler(self.a_meas)
        self.weights = self._weights()
        self.calls = 0

    def _weights(self):
        _, b, a = unpack(self.x0)
        j, _ = jacobian(b, a, self.p_meas, self.r_meas)
        ji = np.linalg.inv(j)
        cmm = np.diag([SIGMA_POS**2] * 3 + [SIGMA_ANG**2] * 3)
        cov = ji @ np.swapaxes(ji, -1, -2) * SIGMA_LEG**2 + cmm
        return np.linalg.inv(np.linalg.cholesky(cov))

    def residual(self, x):
        self.calls += 1
        dl, b, a = unpack(x)
        p, r, ok, _ = forward_kinematics(b, a, self.cmd + dl, self.p_meas, self.r_meas)
        if not ok.all():
            # A step too far: make least_squares back off rather than crash.
            return np.full(6 * len(p), 1e10)
        dw = log_so3(self.r_meas @ np.swapaxes(r, -1, -2))
        res = np.concatenate([self.p_meas - p, dw], axis=-1)
        return np.einsum("nij,nj->ni", self.weights, res).ravel()

    def errors(self, x):
        """docs/FORMATS.md error measures: FK from the model's home, commanded legs + δl."""
        dl, b, a = unpack(x)
        n = len(self.cmd)
        p0 = np.tile(self.home[:3], (n, 1))
        r0 = np.tile(rot_euler(self.home[3:]), (n, 1, 1))
        p, r, ok, _ = forward_kinematics(b, a, self.cmd + dl, p0, r0)
        if not ok.all():
            raise RuntimeError("forward kinematics from home did not converge")
        pos = np.linalg.norm(self.p_meas - p, axis=-1)
        ang = np.linalg.norm(log_so3(np.swapaxes(r, -1, -2) @ self.r_meas), axis=-1)
        return pos, ang


# ---------------------------------------------------------------- input

def read_robot(path):
    with open(path, "rb") as f:
        t = tomllib.load(f)
    if t.get("units", "mm") != "mm":
        sys.exit(f"{path}: units: only \"mm\" is accepted")
    return {
        "base_joints": np.array(t["base_joints"], dtype=float),
        "platform_joints": np.array(t["platform_joints"], dtype=float),
        "leg_offsets": np.array(t.get("leg_offsets", [0.0] * 6), dtype=float),
        "home": np.array(t["home"], dtype=float),
    }


def read_measurements(path):
    """Measurement CSV with l1..l6, x, y, z, r11..r33 (the demo dataset's columns)."""
    with open(path, newline="") as f:
        lines = [ln for ln in f if not ln.lstrip().startswith("#") and ln.strip()]
    rows = []
    for rec in csv.DictReader(lines):

        def g(key, rec=rec):
            return float(rec[key])

        rows.append(
            {
                "pose": rec["pose"],
                "legs": [g(f"l{i}") for i in range(1, 7)],
                "p": [g("x"), g("y"), g("z")],
                "r": [[g(f"r{i}{j}") for j in range(1, 4)] for i in range(1, 4)],
            }
        )
    return rows


# ---------------------------------------------------------------- main

def solve(problem, method):
    problem.calls = 0
    t0 = time.perf_counter()
    sol = least_squares(problem.residual, problem.x0, method=method)
    return time.perf_counter() - t0, sol, problem.calls


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default=ROOT / "assets/robots/sspm.toml", type=Path)
    ap.add_argument(
        "--measurements", default=ROOT / "assets/datasets/sspm-demo/measurements.csv", type=Path
    )
    ap.add_argument("--runs", type=int, default=5, help="timed runs per method (median)")
    ap.add_argument("--method", choices=["trf", "lm", "both"], default="both")
    ap.add_argument(
        "--rust-json", type=Path, help="`hexcal identify --json` output to compare parameters with"
    )
    ap.add_argument(
        "--rust-ms", type=float, help="hexcal's time for the same problem (ms), to print the ratio"
    )
    args = ap.parse_args()

    robot = read_robot(args.robot)
    rows = read_measurements(args.measurements)
    problem = Problem(robot, rows)
    pos0, ang0 = problem.errors(problem.x0)
    print(f"numpy {np.__version__}, scipy {__import__('scipy').__version__}, "
          f"python {sys.version.split()[0]}")
    print(f"{len(rows)} poses, 42 parameters, {6 * len(rows)} residuals")
    print(f"before: max position error {pos0.max() * 1e3:.2f} µm, "
          f"max angle error {ang0.max():.6f} rad")

    rust = None
    if args.rust_json:
        with open(args.rust_json) as f:
            pj = json.load(f)["parameters"]
        rust = np.concatenate(
            [pj["leg_offsets"], np.ravel(pj["base_joints"]), np.ravel(pj["platform_joints"])]
        )

    for method in ["trf", "lm"] if args.method == "both" else [args.method]:
        times = []
        for _ in range(max(1, args.runs)):
            dt, sol, calls = solve(problem, method)
            times.append(dt)
        med = statistics.median(times)
        pos, ang = problem.errors(sol.x)
        print(f"\nleast_squares(method='{method}', jac='2-point'): {sol.message}")
        print(f"  wall time: median {med * 1e3:.1f} ms over {len(times)} runs "
              f"(min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f} ms)")
        njev = "n/a" if sol.njev is None else sol.njev
        print(f"  evaluations: nfev {sol.nfev}, njev {njev}, "
              f"residual-function calls in total {calls} (including finite differences)")
        print(f"  cost ½‖Wr‖²: {sol.cost:.6g}")
        print(f"  after: max position error {pos.max() * 1e3:.2f} µm, "
              f"rms {math.sqrt(np.mean(pos**2)) * 1e3:.2f} µm, "
              f"max angle error {ang.max():.6f} rad")
        if rust is not None:
            print(f"  max |parameter − hexcal's| {np.max(np.abs(sol.x - rust)) * 1e3:.3f} µm")
        if args.rust_ms:
            print(f"  hexcal {args.rust_ms:.3f} ms: scipy/hexcal = {med * 1e3 / args.rust_ms:.0f}×")


if __name__ == "__main__":
    main()
