"""Study (a): the paper's mixture on a vibrating floor against the thermal floor
at matched energy input (issue 16, "Use it"; answers in docs/studies.md).

1. The thermal floor at the paper's ``gamma = 0.58``, from the Fig. 1a start.
2. Calibration: the vibrating plate at one frequency ``f`` (small amplitude, high
   frequency: ``a`` below a small disc's diameter, the limit in which a shaken
   wall acts most like a heat bath), several amplitudes, short runs; the
   temperature of the discs within ``FLOOR_LAYER`` of the floor against ``a``,
   fitted by a power law, gives the amplitude ``a*`` at which the gas near the
   floor is as hot as over the thermal floor.  That is the matching: the same
   granular temperature near the floor, where the energy enters.
3. The vibrating floor at ``a*``, same start, same length as 1.
4. Both signals through ``analyze_signal``: regime, period, amplitudes, and the
   temperatures and heights that show what else differs.

Writes ``docs/figures/study_vibrating_vs_thermal.png`` and
``docs/figures/study_vibrating_vs_thermal.json``.  About 3-6 minutes of CPU on
this machine (``--duration`` sets the two long runs' length).

    nice -n 5 .venv/bin/python studies/vibrating_vs_thermal.py
"""

from __future__ import annotations

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from _common import FIGURES, FLOOR_LAYER, record, write_json  # noqa: E402
from _figures import vibrating_figure  # noqa: E402

from granular_clock.analysis.summary import analyze_signal  # noqa: E402
from granular_clock.config import SimulationConfig  # noqa: E402
from granular_clock.md.simulation import Simulation  # noqa: E402

FREQUENCY = 3.0
AMPLITUDES = (0.3, 0.45, 0.6, 0.8)
RESTITUTION = 1.0


def vibrating(config: SimulationConfig, a: float) -> SimulationConfig:
    return config.replace(floor="vibrating", floor_amplitude=float(a),
                          floor_frequency=FREQUENCY, floor_restitution=RESTITUTION)


def summary(rec: dict, config: SimulationConfig) -> dict:
    t = rec["t"]
    n_left = rec["occupancy"][:, :, 0]
    res = analyze_signal(t, n_left, temperature=rec["temperature"],
                         species_names=[s.name for s in config.species])
    keep = t >= (res["stationary"]["t_min"] or 0.0)
    return {
        "regime": res["regime"],
        "period": res["period"],
        "asymmetry_amplitude": res["asymmetry_amplitude"],
        "oscillation_amplitude": res["oscillation_amplitude"],
        "rms_amplitude": res["rms_amplitude"],
        "period_spread": res["period_spread"],
        "t_min": res["stationary"]["t_min"],
        "floor_temperature": float(np.nanmean(rec["floor_temperature"][keep])),
        "temperature": {s.name: float(np.mean(rec["temperature"][keep, k]))
                        for k, s in enumerate(config.species)},
        "mean_height": {s.name: float(np.nanmean(rec["mean_height"][keep, k, :]))
                        for k, s in enumerate(config.species)},
        "collisions": int(rec["collisions"]),
        "cpu_seconds": float(rec["cpu_seconds"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20000.0)
    parser.add_argument("--calibration", type=float, default=1500.0,
                        help="length of each calibration run (its first third discarded)")
    args = parser.parse_args()
    base = SimulationConfig(duration=None, collisions=10**9, seed=1)
    dt = base.sample_interval

    thermal = record(Simulation(base), args.duration, dt)
    ref = summary(thermal, base)
    print("thermal:", ref, flush=True)

    cal = []
    for a in AMPLITUDES:
        rec = record(Simulation(vibrating(base, a).replace(initial="random")),
                     args.calibration, dt)
        keep = rec["t"] >= args.calibration / 3
        cal.append(float(np.nanmean(rec["floor_temperature"][keep])))
        print(f"a = {a}: floor temperature {cal[-1]:.4g}", flush=True)
    slope, icpt = np.polyfit(np.log(AMPLITUDES), np.log(cal), 1)
    a_star = float(math.exp((math.log(ref["floor_temperature"]) - icpt) / slope))
    print(f"T_floor ~ a^{slope:.3f}; matched a* = {a_star:.4g}", flush=True)

    cfg_v = vibrating(base, a_star)
    vib = record(Simulation(cfg_v), args.duration, dt)
    res_v = summary(vib, cfg_v)
    res_v["Gamma"] = cfg_v.floor_gamma
    res_v["S"] = (2 * math.pi * FREQUENCY * a_star) ** 2 / base.g
    print("vibrating:", res_v, flush=True)

    fig = vibrating_figure(thermal, vib, species=[sp.name for sp in base.species],
                           gamma=base.gamma, a_star=a_star, frequency=FREQUENCY,
                           floor_gamma=cfg_v.floor_gamma, amplitudes=AMPLITUDES,
                           calibration=cal, slope=slope, intercept=icpt,
                           thermal_floor_temperature=ref["floor_temperature"], layer=FLOOR_LAYER)
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURES / "study_vibrating_vs_thermal.png", dpi=110)
    write_json(FIGURES / "study_vibrating_vs_thermal.json", {
        "duration": args.duration, "frequency": FREQUENCY, "restitution": RESTITUTION,
        "calibration": {"amplitudes": list(AMPLITUDES), "floor_temperature": cal,
                        "slope": slope, "a_star": a_star},
        "thermal": ref, "vibrating": res_v})


if __name__ == "__main__":
    main()
