"""FLEBOT II calibrated to "measured" frequencies: the nonlinear free decay of a perturbed arm.

The measurements are not the linear model's: the full nonlinear model (CVODES) of a
perturbed parameter set rings down freely from a small deflection at six
configurations, and a matrix pencil reads the frequencies off the tip deflections.
"""

import math
import time

import numpy as np
from matplotlib.figure import Figure

import flexmodel
from flexmodel.analysis.sensitivity import line_sensitivity
from flexmodel.dynamics import matrix_pencil, simulate_nonlinear
from flexmodel.face import paper
from flexmodel.studies import Measurement, Prior, design, identify, parse_candidates

model = flexmodel.load_model("flebot2")
nominal = model.params(g=0.0)  # the arm rings down in the horizontal plane of the bench
vary = ("EI2", "EI3", "GJ2", "m2", "m3")
truth = nominal.with_values(
    {"EI2": 45.3, "EI3": 12.1, "GJ2": 35.0, "m2": 1.62, "m3": 0.27}  # the "real" arm
)
rng = np.random.default_rng(2026)
DT = 4e-3  # 750 samples of the tip deflections: a small Hankel matrix for the pencil
configs = [tuple(rng.uniform(-170, 170, 2).round(1)) for _ in range(6)]


def free_decay(params, deg):
    """Free frequencies of both subsystems from one nonlinear free decay (matrix pencil)."""
    th = {"theta2": math.radians(deg[0]), "theta3": math.radians(deg[1])}
    small = {"w2": 1e-6, "w3": -2e-6, "v2": 1e-6, "v3": -1e-6}
    r = simulate_nonlinear(
        model, 3.0, DT, params=params, initial={**th, **small},
        modes={j: "free" for j in model.joints}, rtol=1e-12, atol=1e-18, progress=False,
    )  # fmt: skip
    out = []
    for sub, coord in (("horizontal", "w3"), ("vertical", "v3")):
        w, _ = matrix_pencil(r.coordinate(coord), DT, 2)
        cfg = {j: th[j] for j in model.subsystem(sub).configuration}
        out += [(sub, cfg, k + 1, float(x)) for k, x in enumerate(w)]
    return out


t0 = time.perf_counter()
decays = [row for deg in configs for row in free_decay(truth, deg)]
print(f"{len(decays)} frequencies from {len(configs)} nonlinear free decays "
      f"({time.perf_counter() - t0:.1f} s)")  # fmt: skip
lin = np.array([model.subsystem(s).modes(c, truth).free_rad_s[k - 1] for s, c, k, _ in decays])
pencil_err = np.max(np.abs(np.array([w for *_, w in decays]) / lin - 1))
print(f"matrix pencil of the nonlinear decay vs the linear model: {pencil_err:.1e} relative")


def rows(noise):
    return [
        Measurement(s, c, "free", k, w * (1 + noise * rng.standard_normal()), 0.005 * w)
        for s, c, k, w in decays
    ]


print("\n1. noise-free measurements (sigma 0.5 % each)")
t0 = time.perf_counter()
exact = identify(model, rows(0.0), vary, params=nominal)
print(f"   one fit: {time.perf_counter() - t0:.2f} s, {exact.iterations} iterations")
print(f"   {'':5} {'nominal':>9} {'truth':>9} {'estimate':>11} {'rel. error':>11}")
for n in vary:
    e = exact.estimates[n]
    print(f"   {n:5} {getattr(nominal, n):9.4g} {getattr(truth, n):9.4g} {e:11.6g} "
          f"{e / getattr(truth, n) - 1:11.1e}")  # fmt: skip

print("\n2. the same with 0.5 % noise")
noisy = identify(model, rows(0.005), vary, params=nominal)
print(f"   {'':5} {'truth':>9} {'estimate':>9} {'sigma':>8} {'(est-truth)/sigma':>18}")
for n in vary:
    e, s = noisy.estimates[n], noisy.std[n]
    print(
        f"   {n:5} {getattr(truth, n):9.4g} {e:9.4g} {s:8.2g} {(e - getattr(truth, n)) / s:18.2f}"
    )
c = np.asarray(noisy.correlation)
i, j = np.unravel_index(np.argmax(np.abs(c - np.eye(len(vary)))), c.shape)
print(
    f"   largest correlation: {vary[i]}-{vary[j]} {c[i, j]:+.2f}; identifiable: {noisy.identifiable}"
)

print(
    "\n3. how far the singular lines move: A's mode-1 line and B's mode-2 line (theta3* at theta2)"
)
h = model.subsystem("horizontal")
for point, mode in (("A", 1), ("B", 2)):  # A is near a mode-1 line, B near a mode-2 line
    a, b = paper.POINTS[point]
    at = (math.radians(a), math.radians(b))
    b0, bt, bi = (line_sensitivity(h, at, mode, p)["b"] for p in (nominal, truth, noisy.params))
    print(f"   {point} ({a:g}, {b:g}), mode {mode}: nominal {math.degrees(b0):7.3f} deg, truth "
          f"{math.degrees(bt):7.3f}, identified {math.degrees(bi):7.3f} (moved "
          f"{math.degrees(bi - b0):+.3f} deg; off the truth by {math.degrees(bi - bt):+.3f})")  # fmt: skip

print("\n4. every mass and every stiffness scaled by 1.2: frequencies alone cannot tell")
scale = ("EI2", "EI3", "GJ2", "m2", "m3", "Ia1", "Ia2", "Ia3")
scaled = nominal.with_values({n: 1.2 * getattr(nominal, n) for n in scale})
decays = [row for deg in configs[:3] for row in free_decay(scaled, deg)]
res = identify(model, rows(0.0), scale, params=nominal)
print(f"   identifiable: {res.identifiable}")
for note in res.notes:
    print("   " + note)
res = identify(model, rows(0.0), scale, params=nominal,
               priors={"m2": Prior(1.2 * nominal.m2, 0.01 * nominal.m2)})  # fmt: skip
print(
    f"   with a prior m2 = {1.2 * nominal.m2:g} +- 1 %: identifiable {res.identifiable}, "
    "estimates / nominal = "
    + ", ".join(f"{n} {res.estimates[n] / getattr(nominal, n):.4f}" for n in scale)
)

print("\n5. experiment design: 8 free modes among a 30-degree grid, predicted vs achieved sigma")
cands = parse_candidates("theta2=-180:150:30,theta3=-180:150:30,kind=free", model)
plan = design(model, cands, vary, 8, params=truth)
for r in plan.rows:
    print(f"   {r.subsystem:10} "
          + ", ".join(f"{j} {math.degrees(v):6.1f}" for j, v in r.config.items())
          + f"  mode {r.mode}")  # fmt: skip
est = []
for _ in range(100):
    meas = [
        Measurement(r.subsystem, r.config, r.kind, r.mode,
                    r.omega + r.sigma * rng.standard_normal(), r.sigma)
        for r in plan.rows
    ]  # fmt: skip
    est.append([identify(model, meas, vary, params=truth).estimates[n] for n in vary])
achieved = np.std(est, axis=0, ddof=1)
print(f"   {'':5} {'predicted':>10} {'achieved (100 fits)':>20}")
for n, a in zip(vary, achieved):
    print(f"   {n:5} {plan.std[n]:10.3g} {a:20.3g}")

fig = Figure(figsize=(6, 3), layout="constrained")
ax = fig.subplots()
x = np.arange(len(noisy.residuals))
ax.errorbar(x, [r["omega_rad_s"] for r in noisy.residuals],
            yerr=[r["sigma_rad_s"] for r in noisy.residuals], fmt="o", ms=3, label="measured")  # fmt: skip
ax.plot(x, [r["model_rad_s"] for r in noisy.residuals], "kx", label="identified model")
ax.set(xlabel="measured mode (6 configurations x 2 subsystems x 2 modes)",
       ylabel="free frequency [rad/s]")  # fmt: skip
ax.legend()
