"""Study: the test of a model (docs/rates.md, "The test of a model").

Each run given is fitted on its own crossings (`fluxes --compare`): the candidate
rate laws compared by held-out likelihood, each run as the Markov process of the
run's disc numbers, the paper's law also deterministically, all analysed as the
run is.  Writes ``docs/figures/model_test.json`` (every row), ``model_test.csv``,
``model_test.md`` (the table of docs/rates.md, with the held-out likelihoods),
``model_test_periods.png`` and ``model_test_spectra.png``.

    granular-clock sweep --values 0.3,0.4,0.48,0.58,0.7,0.85,0.95,1.1 --seeds 1 \\
        --duration 20000 --workers 1 --out runs/model
    for f in runs/model/gamma=*.h5; do granular-clock simulate --resume $f \\
        --duration 100000 --out runs/long/$(basename $f) --quiet; done
    .venv/bin/python studies/model_test.py runs/long/*.h5 [--realisations 3]
"""

from __future__ import annotations

import argparse
import json

import matplotlib

matplotlib.use("Agg")
from _common import FIGURES  # noqa: E402

from granular_clock.analysis.bridge import (  # noqa: E402
    _candidates,
    compare_run,
    comparison_table,
    plot_comparison,
    plot_spectra,
    write_comparison,
)


def table(rows: list[dict]) -> str:
    """The markdown table of docs/rates.md: per run the simulation, every candidate's
    regime and period, and the held-out log-likelihood per escape of each law
    against the shared law's."""
    rows = sorted(rows, key=lambda r: r["gamma"])
    kinds = ["ode-paper", "markov-paper", "markov-shared", "markov-species", "markov-surface"]

    def cell(entry: dict) -> str:
        regime = entry.get("regime") or "-"
        if regime == "periodic" and entry.get("period") is not None:
            regime = f"periodic {entry['period']:.0f}"
        counts = entry.get("regimes")
        if counts and len(counts) > 1:
            regime += " (" + ", ".join(f"{k[:5]} {v}" for k, v in sorted(counts.items())) + ")"
        return regime

    head = ("| gamma | simulation | " + " | ".join(kinds)
            + " | held-out (nats/escape vs shared: species, surface) | selected | agrees "
            "| sparse fit: growth, period (simulation; selected model) |")
    lines = [head, "|" + "---|" * (len(kinds) + 6)]

    def sparse(entry: dict) -> str:
        fit = entry.get("sparse") or {}
        if fit.get("growth_rate") is None:
            return "-"
        period = fit.get("linear_period")
        growth = f"{fit['growth_rate']:+.2g}"
        return f"{growth}, {period:.0f}" if period else growth
    for r in rows:
        c = _candidates(r)
        sim = r["simulation"]
        per = r["selection"]["heldout"]["per_escape"]
        dev = r["selection"]["deficit_error"]
        gain = (f"{per['species'] - per['shared']:+.4f}, {per['surface'] - per['shared']:+.4f}"
                f" (SE {dev['shared'] / r['selection']['heldout']['escapes']:.4f})")
        sim_cell = cell(sim)
        lines.append(f"| {r['gamma']:g} | {sim_cell} | "
                     + " | ".join(cell(c.get(k, {})) for k in kinds)
                     + f" | {gain} | {r['model']['kind']} | "
                     + ("yes" if r["model"].get("agrees") else "no")
                     + f" | {sparse(sim)}; {sparse(r['model'])} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--realisations", type=int, default=3)
    parser.add_argument("--bootstrap", type=int, default=10)
    args = parser.parse_args()
    rows = []
    for k, path in enumerate(args.runs, 1):
        print(f"[{k}/{len(args.runs)}] {path}", flush=True)
        rows.append(compare_run(path, bootstrap=args.bootstrap, spectra=True,
                                realisations=args.realisations))
    FIGURES.mkdir(parents=True, exist_ok=True)
    plot_comparison(rows, FIGURES / "model_test_periods.png")
    plot_spectra(rows, FIGURES / "model_test_spectra.png")
    clean = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    write_comparison(clean, FIGURES)
    for suffix in ("json", "csv"):
        (FIGURES / f"model_from_rates.{suffix}").rename(FIGURES / f"model_test.{suffix}")
    (FIGURES / "model_test.md").write_text(table(clean))
    print(comparison_table(clean))
    print(table(clean))
    print(json.dumps({"agrees": sum(bool(r["model"].get("agrees")) for r in clean),
                      "runs": len(clean)}))


if __name__ == "__main__":
    main()
