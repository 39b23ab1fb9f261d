"""Commands about a model itself: ``models``, ``modes`` and ``derive``."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from flexmodel.analysis import modal_coupling, resolved, sigma
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.loading import load_model, shipped_models
from flexmodel.core.model import Model
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]


# ---------------------------------------------------------------------------
# models
# ---------------------------------------------------------------------------


def _add_models(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "models",
        help="the shipped models: subsystems, coordinates, parameters",
        description="List the shipped models (or the one given by --model).",
    )
    p.add_argument("--model", default=None, metavar="NAME|PATH", help="only this model")
    C.add_flexible(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_models)


def _model_json(model: Model) -> dict[str, Any]:
    meta = model.metadata
    raw = meta.raw  # the coordinates' and parameters' entries exactly as generated
    return {
        "name": model.name,
        "title": model.title,
        "origin": model.origin,
        "joints": list(model.joints),
        "configuration": list(model.configuration),
        "coordinates": [dict(c) for c in raw["coordinates"]],
        "subsystems": {
            name: {
                "coordinates": list(s.coordinates),
                "joints": list(s.joints),
                "configuration": list(s.configuration),
                "configuration_dimension": len(s.configuration),
                "moments": list(s.moments),
            }
            for name, s in meta.subsystems.items()
        },
        "uncoupled": list(model.uncoupled),
        "parameters": [dict(p) for p in raw["parameters"]],
    }


def _cmd_models(args: argparse.Namespace, model: Model | None) -> int:
    names = [args.model] if args.model else list(shipped_models())
    if args.flexible is not None and not args.model:
        raise ConfigurationError("--flexible is the annotation file of a --model URDF")
    models = [load_model(n, flexible=args.flexible) for n in names]
    out = {"models": [_model_json(m) for m in models]}

    def text() -> Iterator[str]:
        for m, js in zip(models, out["models"]):
            yield f"{m.name}: {m.title}"
            yield f"  joints: {', '.join(m.joints)}; coordinates: {len(m.coordinates)}"
            for name, s in js["subsystems"].items():
                conf = ", ".join(s["configuration"]) or "none"
                yield (
                    f"  subsystem {name}: {', '.join(s['coordinates'])} (depends on {conf}: "
                    f"d = {s['configuration_dimension']})"
                )
            if m.uncoupled:
                yield f"  uncoupled: {', '.join(m.uncoupled)}"
            flexible = sorted(
                {c.link for c in m.metadata.coordinates if c.kind == "elastic" and c.link},
                key=[k.name for k in m.metadata.links].index,
            )
            if flexible:
                yield f"  flexible links: {', '.join(flexible)}"
            elastic = [j.name for j in m.metadata.joints if j.stiffness is not None]
            if elastic:
                yield f"  elastic joints: {', '.join(elastic)}"
            yield "  parameters: " + ", ".join(
                f"{p['name']}={p['default']:g} {p['unit']}" for p in js["parameters"]
            )

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# modes
# ---------------------------------------------------------------------------


def _add_modes(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "modes",
        help="free and clamped vibration frequencies at a configuration",
        description="Free frequencies sqrt(eig((M^-1)_22 K_22)) and clamped frequencies "
        "(joints locked) of a subsystem, ascending, in rad/s.",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_modes)


def _cmd_modes(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    config = C.config(args, model, sub)
    modes = sub.modes(config, params)
    sv = sigma(sub, config, params)
    coupling = modal_coupling(sub, config, params)
    out = {
        "model": model.name,
        "subsystem": sub.name,
        **C.angles_json(model, config),
        "params": params.to_dict(),
        "free_rad_s": modes.free_rad_s,
        "clamped_rad_s": modes.clamped_rad_s,
        "free_hz": modes.free_rad_s / (2 * math.pi),
        "clamped_hz": modes.clamped_rad_s / (2 * math.pi),
        "sigma": sv["sigma"],
        # a ratio known to within less than a factor of 2 is given as null (relative_sv)
        "sigma_ratio": sv["ratio"] if resolved(sv["ratio_error"]) else None,
        "sigma_scaled": sv["sigma_scaled"],
        "sigma_ratio_scaled": sv["ratio_scaled"] if resolved(sv["ratio_scaled_error"]) else None,
        "sigma_error": sv["sigma_error"],
        "sigma_scaled_error": sv["sigma_scaled_error"],
        "sigma_ratio_error": sv["ratio_error"],
        "sigma_ratio_scaled_error": sv["ratio_scaled_error"],
        "det_C2": sv["det_C2"],
        "coupling": coupling["participation"],
        "coupling_reaction": coupling["reaction"],
    }

    def text() -> Iterator[str]:
        yield f"{model.name}: {sub.name} subsystem {C.where(model, config)}"
        nominal = model.Params()
        changed = {k: v for k, v in params.to_dict().items() if v != getattr(nominal, k)}
        if changed:
            yield "parameters changed: " + ", ".join(f"{k}={v:g}" for k, v in changed.items())
        yield (
            f"{'mode':>4}  {'clamped [rad/s]':>16}  {'free [rad/s]':>14}  "
            f"{'clamped [Hz]':>13}  {'free [Hz]':>10}"
        )
        for i, (c, f) in enumerate(zip(modes.clamped_rad_s, modes.free_rad_s), start=1):
            yield (
                f"{i:>4}  {c:>16.6f}  {f:>14.6f}  {c / (2 * math.pi):>13.6f}  "
                f"{f / (2 * math.pi):>10.6f}"
            )
        yield "singular values of Gc: " + ", ".join(f"{x:.6g}" for x in np.atleast_1d(sv["sigma"]))
        lost = int(np.sum(np.asarray(sv["sigma_error"]) >= 1.0))
        if lost:
            yield (
                f"  (the last {lost} of them have no correct digit: the Krylov matrix of "
                f"{sub.n_elastic} modes is graded beyond double precision)"
            )

        def ratio(key: str) -> str:
            if resolved(sv[key + "_error"]):
                return f"{sv[key]:.3e}"
            return f"not resolved (computed {sv[key]:.1e}, error bound {sv[key + '_error']:.0e})"

        yield f"sigma_min/sigma_max = {ratio('ratio')} (scaled: {ratio('ratio_scaled')})"
        yield "modal participation (0 = uncontrollable): " + ", ".join(
            f"mode {i + 1}: {x:.3e}" for i, x in enumerate(coupling["participation"])
        )

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# derive
# ---------------------------------------------------------------------------


def _add_derive(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "derive",
        help="derive a robot description into a CasADi module (needs the derive extra)",
        description="Derive the description PATH.toml (docs/robots.md) and write "
        "DIR/<name>.py; prints that path.",
    )
    p.add_argument("description", metavar="PATH.toml")
    p.add_argument("--out", default=".", metavar="DIR", help="output folder (default: .)")
    p.add_argument("--verbose", action="store_true", help="derivation timings on stderr")
    p.set_defaults(func=_cmd_derive)


def _cmd_derive(args: argparse.Namespace, model: Model | None) -> int:
    try:
        from flexmodel.derive.robots import derive_file
    except ImportError as exc:
        raise ConfigurationError(
            "deriving a description needs SymPy, in the 'derive' extra: "
            f"pip install 'flexmodel[derive]' ({exc})"
        ) from None
    from flexmodel.derive.description import DescriptionError

    C.check_out(args.out)
    try:
        path = derive_file(
            Path(args.description), Path(args.out), say=_stderr if args.verbose else _quiet
        )
    except DescriptionError as exc:
        raise ConfigurationError(str(exc)) from None
    print(path)
    return 0


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr)


def _quiet(msg: str) -> None:
    pass


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "models": _add_models,
    "modes": _add_modes,
    "derive": _add_derive,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
