"""``granular-clock model run | stability | bifurcation | cycles | curves | phase-diagram | noise``.

Each sub-command writes its figure (PNG) and data (JSON, CSV or NPZ) into
``--out DIR`` (default ``runs/model``) and, with ``--json``, prints a
machine-readable summary on stdout.  Heavy imports happen inside the handlers.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

DEFAULT_OUT = "runs/model"


#: Formats of the figures the commands write (``--format``).
FIGURE_FORMATS = ("png", "pdf", "svg")


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, complex | np.complexfloating):
        return [float(obj.real), float(obj.imag)]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return None if not math.isfinite(float(obj)) else float(obj)
    return obj


def _emit(args: argparse.Namespace, summary: dict[str, Any], out: Path, name: str) -> None:
    text = json.dumps(_jsonable(summary), indent=1)
    (out / f"{name}.json").write_text(text + "\n")
    if args.json:
        print(text)
    else:
        print(f"wrote {out / name}.json and {out / name}.{args.format}")


def _prepare(args: argparse.Namespace) -> Path:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _params(args: argparse.Namespace, A: float | None = None):  # noqa: ANN202
    from granular_clock.model.equations import ModelParams

    return ModelParams(args.A if A is None else A, args.R, args.lam, args.variant)


def _save(fig: Any, path: Path, fmt: str = "png") -> None:
    """Write ``fig`` to ``path`` with the suffix of ``--format`` (png, pdf or svg)."""
    fig.tight_layout()
    fig.savefig(path.with_suffix(f".{fmt}"), dpi=120)


def cmd_run(args: argparse.Namespace) -> int:
    """Integrate once (deterministic or noisy) and plot ``n(t)``, ``m(t)``."""
    import matplotlib.pyplot as plt
    import numpy as np

    from granular_clock.model.cycles import measure_cycle
    from granular_clock.model.integrate import simulate_model
    from granular_clock.plots.model import plot_time_series

    params = _params(args)
    run = simulate_model(params, args.t_end, dt_sample=args.dt_sample, D=args.D, seed=args.seed,
                         n_realisations=args.realisations)
    out = _prepare(args)
    np.savez(out / "run.npz", t=run.t, y=run.y, **{k: v for k, v in params.to_dict().items()
                                                   if k != "variant"}, D=run.D)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    plot_time_series(run, ax)
    _save(fig, out / "run", args.format)
    summary: dict[str, Any] = {"params": params.to_dict(), "D": run.D, "seed": args.seed,
                               "t_end": float(run.t[-1]),
                               "final_state": (run.y[-1] if run.y.ndim == 2 else run.y[:, -1])}
    if args.D == 0:
        summary["attractor"] = measure_cycle(params).to_dict()
    _emit(args, summary, out, "run")
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    """Fixed points and eigenvalues at one parameter point."""
    import matplotlib.pyplot as plt

    from granular_clock.model.fixed_points import find_fixed_points

    params = _params(args)
    fps = find_fixed_points(params)
    out = _prepare(args)
    fig, ax = plt.subplots(figsize=(5, 4))
    for i, f in enumerate(fps):
        ax.plot(f.eigenvalues.real, f.eigenvalues.imag, "o", color=f"C{i}",
                label=f"{f.kind} n={f.state[0]:.3f} ({f.stability})")
    ax.axvline(0, color="k", lw=0.6)
    ax.set_xlabel("Re eigenvalue")
    ax.set_ylabel("Im eigenvalue")
    ax.legend(fontsize=7)
    ax.set_title(f"A={params.A:g}, R={params.R:g}, lam={params.lam:g}")
    _save(fig, out / "stability", args.format)
    _emit(args, {"params": params.to_dict(), "fixed_points": [f.to_dict() for f in fps]},
          out, "stability")
    return 0


def cmd_bifurcation(args: argparse.Namespace) -> int:
    """Bifurcation diagram in ``A`` (Fig. 3a)."""
    import csv

    import matplotlib.pyplot as plt

    from granular_clock.model.bifurcation import bifurcation_diagram
    from granular_clock.plots.model import plot_bifurcation_diagram, plot_cycle_periods

    diagram = bifurcation_diagram(args.R, args.lam, A_min=args.A_min, A_max=args.A_max,
                                  n_A=args.n_A, variant=args.variant,
                                  locate_transition=not args.no_transition,
                                  period_max=args.period_max)
    out = _prepare(args)
    rows = diagram.rows()
    with open(out / "bifurcation.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    if diagram.cycle_branches:
        table = [{"branch": name, **row} for name, b in diagram.cycle_branches.items()
                 for row in b.rows()]
        with open(out / "bifurcation_cycles.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(table[0]))
            writer.writeheader()
            writer.writerows(table)
        fig, axes = plt.subplots(1, 3, figsize=(17, 4.8))
        plot_bifurcation_diagram(diagram, axes[0])
        plot_bifurcation_diagram(diagram, axes[1])
        lt = diagram.lower_transition
        centre = lt.A if lt is not None else 0.5 * (diagram.A[0] + diagram.A[-1])
        hopf_asym = [p.A for p in diagram.points if p.branch == "asymmetric" and p.kind == "hopf"]
        right = max(hopf_asym + [centre + 0.005]) + 0.005
        axes[1].set_xlim(centre - 0.005, right)
        axes[1].set_title("zoom: where the cycle ends", fontsize=9)
        axes[1].get_legend().remove()
        plot_cycle_periods(diagram, axes[2])
        axes[2].set_xlim(centre - 0.005, right)
    else:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        plot_bifurcation_diagram(diagram, ax)
    _save(fig, out / "bifurcation", args.format)
    _emit(args, diagram.to_dict(), out, "bifurcation")
    return 0


def cmd_cycles(args: argparse.Namespace) -> int:
    """One branch of limit cycles by continuation in ``A``."""
    import csv

    import matplotlib.pyplot as plt

    from granular_clock.errors import UserInputError
    from granular_clock.model.continuation import (
        all_symmetric_bifurcations,
        asymmetric_bifurcations,
        check_range,
        continue_asymmetric,
        range_containing,
        symmetric_bifurcations,
    )
    from granular_clock.model.equations import SYMMETRIC_STATE, ModelParams
    from granular_clock.model.model_cycles import (
        branch_from_hopf,
        branch_from_integration,
        lower_end,
        nearest_fixed_point,
    )
    from granular_clock.plots.model import plot_cycle_branch

    if args.A_min is None or args.A_max is None:  # the range model bifurcation takes
        ModelParams(1.0, args.R, args.lam, args.variant)
        lo, hi = range_containing(all_symmetric_bifurcations(args.R, args.lam,
                                                             variant=args.variant))
        args.A_min = lo if args.A_min is None else args.A_min
        args.A_max = hi if args.A_max is None else args.A_max
    ModelParams(args.A_min, args.R, args.lam, args.variant)
    check_range("A", args.A_min, args.A_max)
    if args.intervals < 4:
        raise UserInputError(f"--intervals must be >= 4, got {args.intervals!r}")
    common = {"A_min": args.A_min, "A_max": args.A_max, "variant": args.variant,
              "period_max": args.period_max}
    if args.start == "hopf":
        hopf = [p for p in symmetric_bifurcations(args.R, args.lam, args.A_min, args.A_max,
                                                  variant=args.variant) if p.kind == "hopf"]
        if not hopf:
            raise UserInputError(f"--start hopf: the symmetric state has no Hopf point in "
                                 f"[{args.A_min!r}, {args.A_max!r}]")
        h = max(hopf, key=lambda p: p.A)
        branch = branch_from_hopf(args.R, args.lam, h.A, SYMMETRIC_STATE,
                                  n_intervals=max(args.intervals // 2, 4), **common)
    elif args.start == "asymmetric-hopf":
        b = continue_asymmetric(args.R, args.lam, args.A_min, args.A_min, args.A_max,
                                variant=args.variant)
        hopf = [] if b is None else [p for p in asymmetric_bifurcations(b, args.R, args.lam,
                                                                        variant=args.variant)
                                     if p.kind == "hopf"]
        if not hopf:
            raise UserInputError(f"--start asymmetric-hopf: no Hopf point of the asymmetric "
                                 f"states in [{args.A_min!r}, {args.A_max!r}]")
        h = min(hopf, key=lambda p: p.A)
        branch = branch_from_hopf(args.R, args.lam, h.A, h.state,
                                  n_intervals=max(args.intervals // 2, 4), **common)
    else:
        try:
            A0 = float(args.start)
        except ValueError:
            raise UserInputError(f"--start must be 'hopf', 'asymmetric-hopf' or a number, got "
                                 f"{args.start!r}") from None
        branch = branch_from_integration(args.R, args.lam, A0, direction=args.direction,
                                         n_intervals=args.intervals, **common)
    if branch.end == "failed" and len(branch.points) < 2:
        raise UserInputError("the cycle branch failed to converge after its first point")
    out = _prepare(args)
    rows = branch.rows()
    with open(out / "cycles.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    plot_cycle_branch(branch, axes)
    _save(fig, out / "cycles", args.format)
    end = lower_end(branch)
    summary = {"params": {"R": args.R, "lam": args.lam, "variant": args.variant},
               "A_range": [args.A_min, args.A_max], "start": args.start, "branch": branch.to_dict(),
               "stable_end": None if end is None else end.to_dict(),
               "nearest_fixed_point": nearest_fixed_point(branch, args.R, args.lam,
                                                          args.variant)}
    _emit(args, summary, out, "cycles")
    return 0


def cmd_curves(args: argparse.Namespace) -> int:
    """Two-parameter curves (Hopf, pitchfork, fold of cycles) over the raster phase diagram."""
    import matplotlib.pyplot as plt
    import numpy as np

    from granular_clock.model.continuation import check_range
    from granular_clock.model.equations import ModelParams
    from granular_clock.model.two_parameter import two_parameter_diagram
    from granular_clock.plots.model import plot_two_parameter

    ModelParams(args.A_min, args.R, args.lam, args.variant)
    check_range("A", args.A_min, args.A_max)
    if args.variant != "relaxation":
        from granular_clock.errors import UserInputError

        raise UserInputError("model curves needs --variant relaxation (the printed sign has no "
                             "stable symmetric state)")
    if args.parameter == "R":
        lo, hi, fixed, base = args.R_min, args.R_max, {"lam": args.lam}, args.R
    else:
        lo, hi, fixed, base = args.lam_min, args.lam_max, {"R": args.R}, args.lam
    check_range(args.parameter, lo, hi)
    ModelParams(1.0, lo if args.parameter == "R" else args.R,
                lo if args.parameter == "lam" else args.lam)
    if not lo <= base <= hi:
        from granular_clock.errors import UserInputError

        raise UserInputError(f"--{args.parameter} (where the fold is first found) must lie in "
                             f"[{lo!r}, {hi!r}], got {base!r}")
    # lam sets the slow time scale (periods ~ 1/lam): sample it geometrically
    spaced = np.geomspace if args.parameter == "lam" else np.linspace
    values = np.unique(np.concatenate([spaced(lo, hi, args.n), [base]]))
    raster_values = spaced(lo, hi, args.n_raster) if args.n_raster else None
    diagram = two_parameter_diagram(args.parameter, values, fixed, (args.A_min, args.A_max),
                                    base=base, raster_n_A=args.n_raster,
                                    raster_values=raster_values)
    out = _prepare(args)
    name = f"curves_{args.parameter}"
    fig, ax = plt.subplots(figsize=(7, 5))
    plot_two_parameter(diagram, ax)
    _save(fig, out / name, args.format)
    _emit(args, diagram.to_dict(), out, name)
    return 0


def cmd_phase_diagram(args: argparse.Namespace) -> int:
    """Regimes in the ``(R, A)`` plane (Fig. 3b)."""
    import matplotlib.pyplot as plt
    import numpy as np

    from granular_clock.model.phase_diagram import phase_diagram
    from granular_clock.plots.model import plot_phase_diagram

    diagram = phase_diagram(lam=args.lam, R_range=(args.R_min, args.R_max),
                            A_range=(args.A_min, args.A_max), n_R=args.n_R, n_A=args.n_A,
                            variant=args.variant)
    out = _prepare(args)
    np.savez(out / "phase_diagram.npz", R=diagram.R, A=diagram.A, regime=diagram.regime,
             swing_n=diagram.swing_n, mean_n=diagram.mean_n, hopf_A=diagram.hopf_A)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    plot_phase_diagram(diagram, ax)
    _save(fig, out / "phase_diagram", args.format)
    summary = diagram.to_dict()
    if not args.full:
        summary.pop("regime")
    _emit(args, summary, out, "phase_diagram")
    return 0


def cmd_noise(args: argparse.Namespace) -> int:
    """Noisy model: power spectrum with satellites, and intermittent switching."""
    import matplotlib.pyplot as plt
    import numpy as np

    from granular_clock.model.cycles import measure_cycle
    from granular_clock.model.integrate import simulate_model
    from granular_clock.model.noise import power_spectrum, spectral_peaks
    from granular_clock.plots.model import plot_spectrum, plot_time_series

    params = _params(args)
    det = measure_cycle(params)
    omega_det = 2 * np.pi / det.period if det.periodic else None
    run = simulate_model(params, args.t_end, D=args.D, seed=args.seed,
                         n_realisations=args.realisations, dt_sample=args.dt_sample)
    n = run.y[..., 0]
    skip = int(len(run.t) * 0.1)  # discard the transient from the Fig. 1a start
    omega, power = power_spectrum(n[..., skip:], args.dt_sample)
    peaks = spectral_peaks(omega, power)
    near = _params(args, args.A_switch)
    switch = simulate_model(near, args.t_switch, D=args.D_switch, seed=args.seed,
                            dt_sample=args.dt_sample)
    out = _prepare(args)
    np.savez(out / "noise.npz", omega=omega, power=power, t=run.t, n=n, t_switch=switch.t,
             y_switch=switch.y)
    fig, axes = plt.subplots(2, 1, figsize=(7, 6))
    plot_spectrum(omega, power, axes[0], omega_deterministic=omega_det)
    axes[0].set_title(f"power spectrum of n, A={params.A:g}, D={args.D:g}")
    plot_time_series(switch, axes[1])
    _save(fig, out / "noise", args.format)
    m_sw = switch.y[:, 0]
    side = np.sign(m_sw - 0.5)
    summary = {
        "params": params.to_dict(), "D": args.D, "seed": args.seed,
        "omega_deterministic": omega_det, "peaks": peaks,
        "peak_omega": peaks[0]["omega"] if peaks else None,
        "switching": {"A": args.A_switch, "D": args.D_switch,
                      "sign_changes_of_n_minus_half": int(np.sum(side[1:] != side[:-1]))},
    }
    _emit(args, summary, out, "noise")
    return 0


def _common(p: argparse.ArgumentParser, *, A: float | None = 1.67) -> None:
    if A is not None:
        p.add_argument("--A", type=float, default=A, help=f"energy parameter A > 0 (default {A})")
    p.add_argument("--R", type=float, default=3.0, help="cross-section ratio R >= 0 (default 3)")
    p.add_argument("--lam", type=float, default=0.1, help="relaxation rate lam > 0 (default 0.1)")
    p.add_argument("--variant", default="relaxation", choices=("relaxation", "printed"),
                   help="relaxation (corrected sign, default) or printed (paper's sign)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.add_argument("--format", choices=FIGURE_FORMATS, default="png",
                   help="figure format: png (default), or pdf or svg (vector)")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``model`` command and its sub-commands."""
    model = subparsers.add_parser("model", help="the four-variable empirical model",
                                  description=__doc__)
    sub = model.add_subparsers(dest="model_command", metavar="SUBCOMMAND")
    sub.required = True

    p = sub.add_parser("run", help="integrate and plot n(t), m(t) (Fig. 2b right)")
    _common(p)
    p.add_argument("--t-end", type=float, default=1000.0)
    p.add_argument("--dt-sample", type=float, default=0.5)
    p.add_argument("--D", type=float, default=0.0, help="noise strength D >= 0")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--realisations", type=int, default=1)
    p.set_defaults(handler=cmd_run)

    p = sub.add_parser("stability", help="fixed points and their eigenvalues")
    _common(p)
    p.set_defaults(handler=cmd_stability)

    p = sub.add_parser("bifurcation", help="bifurcation diagram in A (Fig. 3a)")
    _common(p, A=None)
    p.add_argument("--A-min", type=float, default=None,
                   help="lower A limit (default: 0.85 x the lowest bifurcation of the "
                        "symmetric state, all of them found first)")
    p.add_argument("--A-max", type=float, default=None,
                   help="upper A limit (default: 1.15 x the highest one)")
    p.add_argument("--n-A", type=int, default=41)
    p.add_argument("--no-transition", action="store_true",
                   help="skip the cycle continuation and the lower transition")
    p.add_argument("--period-max", type=float, default=None,
                   help="cycle branches stop above this period (default 50 x the Hopf period)")
    p.set_defaults(handler=cmd_bifurcation)

    p = sub.add_parser("cycles", help="continue limit cycles in A (stable and unstable)")
    _common(p, A=None)
    p.add_argument("--start", default="hopf",
                   help="'hopf' (the symmetric state's Hopf point, default), "
                        "'asymmetric-hopf', or a number: the A of a cycle found by integration "
                        "from the Fig. 1a start")
    p.add_argument("--direction", type=float, default=-1.0, choices=(-1.0, 1.0),
                   help="from an integrated cycle: -1 towards lower A (default), +1 higher")
    p.add_argument("--A-min", type=float, default=None,
                   help="lower A limit (default: as model bifurcation, 0.85 x the lowest "
                        "bifurcation of the symmetric state)")
    p.add_argument("--A-max", type=float, default=None,
                   help="upper A limit (default: 1.15 x the highest one)")
    p.add_argument("--intervals", type=int, default=80,
                   help="collocation mesh intervals of the first cycle (>= 4, default 80)")
    p.add_argument("--period-max", type=float, default=3000.0,
                   help="stop as a homoclinic approach once the period exceeds this")
    p.set_defaults(handler=cmd_cycles)

    p = sub.add_parser("curves", help="two-parameter bifurcation curves over the phase diagram")
    _common(p, A=None)
    p.add_argument("--parameter", choices=("R", "lam"), default="R",
                   help="the second parameter besides A (default R, at fixed --lam)")
    p.add_argument("--R-min", type=float, default=0.5)
    p.add_argument("--R-max", type=float, default=6.0)
    p.add_argument("--lam-min", type=float, default=0.02)
    p.add_argument("--lam-max", type=float, default=0.5)
    p.add_argument("--A-min", type=float, default=0.8)
    p.add_argument("--A-max", type=float, default=3.0)
    p.add_argument("--n", type=int, default=23, help="values of the parameter on the curves")
    p.add_argument("--n-raster", type=int, default=60,
                   help="raster phase diagram n x n under the curves (0: none)")
    p.set_defaults(handler=cmd_curves)

    p = sub.add_parser("phase-diagram", help="regimes in the (R, A) plane (Fig. 3b)")
    _common(p, A=None)
    p.add_argument("--R-min", type=float, default=0.5)
    p.add_argument("--R-max", type=float, default=6.0)
    p.add_argument("--A-min", type=float, default=0.8)
    p.add_argument("--A-max", type=float, default=3.0)
    p.add_argument("--n-R", type=int, default=100)
    p.add_argument("--n-A", type=int, default=100)
    p.add_argument("--full", action="store_true", help="include the regime grid in the JSON")
    p.set_defaults(handler=cmd_phase_diagram)

    p = sub.add_parser("noise", help="noisy model: spectrum and intermittent switching")
    _common(p)
    p.add_argument("--D", type=float, default=1e-5, help="noise strength D >= 0")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--t-end", type=float, default=20000.0)
    p.add_argument("--dt-sample", type=float, default=1.0)
    p.add_argument("--realisations", type=int, default=4)
    p.add_argument("--A-switch", type=float, default=1.605,
                   help="A of the switching run (just below the lower transition)")
    p.add_argument("--D-switch", type=float, default=1e-4)
    p.add_argument("--t-switch", type=float, default=20000.0)
    p.set_defaults(handler=cmd_noise)
