"""Study: where the model's unstable cycles end at R = 3, lam = 0.1 (issue 13, item 2).

Two branches of unstable cycles, each continued by collocation until the
computation stops (multiplier ~1e9):

- **big**: the symmetric cycle from the symmetric Hopf point, past the fold of
  cycles (where it turns unstable), going back up in ``A``;
- **small**: the cycle around one asymmetric state, from that state's subcritical
  Hopf point, going down in ``A``.

For each cycle: the closest distance ``delta`` to the symmetric saddle and the
number of passages per period (:func:`granular_clock.model.model_cycles.closest_approach`).
Near an orbit homoclinic to that saddle (eigenvalues ``lambda_u > 0 > -lambda_s``
leading) a passage takes ``(1/lambda_u + 1/lambda_s) ln(1/delta) + O(1)``; and
with ``nu = lambda_s/lambda_u < 1`` the cycle sits at ``|A - A*| ~ delta^(1 + nu)``
from the homoclinic parameter (Dulac map ``epsilon -> epsilon^nu``, closest
approach ``delta ~ epsilon^(nu/(1+nu))``).  Writes
``docs/figures/study_model_gluing.png`` and ``.json`` (about 10 s).

    .venv/bin/python studies/model_gluing.py
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from _common import FIGURES, write_json  # noqa: E402
from _figures import gluing_figure  # noqa: E402

from granular_clock.model.continuation import (  # noqa: E402
    asymmetric_bifurcations,
    continue_asymmetric,
    symmetric_bifurcations,
)
from granular_clock.model.equations import SYMMETRIC_STATE, jacobian_array  # noqa: E402
from granular_clock.model.model_cycles import branch_from_hopf, closest_approach  # noqa: E402

R, LAM = 3.0, 0.1


def branches():
    """The big (symmetric, past the fold) and small (asymmetric Hopf) branches."""
    hopf = [p for p in symmetric_bifurcations(R, LAM, 1.0, 3.0) if p.kind == "hopf"][0]
    big = branch_from_hopf(R, LAM, hopf.A, SYMMETRIC_STATE, A_min=1.5, A_max=2.0,
                           period_max=5000.0, max_steps=600)
    asym = continue_asymmetric(R, LAM, 1.5, 1.5, 2.0)
    h = min((p for p in asymmetric_bifurcations(asym, R, LAM) if p.kind == "hopf"),
            key=lambda p: p.A)
    small = branch_from_hopf(R, LAM, h.A, h.state, A_min=1.5, A_max=2.0, n_intervals=40,
                             period_max=5000.0, max_steps=600)
    return big, small, hopf, h


def saddle_rates(A: float) -> tuple[float, float]:
    """``lambda_u`` and the leading stable rate ``lambda_s`` of the symmetric saddle."""
    w = np.sort(np.linalg.eigvals(jacobian_array(SYMMETRIC_STATE, A, R, LAM)).real)
    return float(w[-1]), float(-w[-2])


def analyse(branch, unstable_only: bool):
    pts = [i for i, c in enumerate(branch.points) if not (unstable_only and c.stable)]
    delta, passages = closest_approach(branch, SYMMETRIC_STATE)
    A, T = branch.p[pts], branch.T[pts]
    delta, passages = delta[pts], passages[pts]
    keep = np.concatenate([[True], np.abs(np.diff(T)) > 0.05])  # stalled last steps
    return A[keep], T[keep], delta[keep], passages[keep]


def fits(A, T, delta, lu, ls, delta_max=0.06):
    """T against ln(1/delta) (slope), A against delta^(1 + nu) (A*), over delta < delta_max."""
    s = delta < delta_max
    slope = float(np.polyfit(np.log(1.0 / delta[s]), T[s], 1)[0])
    X = np.column_stack([np.ones(s.sum()), delta[s] ** (1.0 + ls / lu)])
    coef, *_ = np.linalg.lstsq(X, A[s], rcond=None)
    return {"slope": slope, "A_star": float(coef[0]), "K": float(coef[1]),
            "points": int(s.sum()), "delta_max": delta_max}


def main() -> None:
    big, small, hopf, h = branches()
    fold = [s for s in big.special if s.kind == "LPC"][0].point
    b = analyse(big, True)
    s = analyse(small, False)
    lu, ls = saddle_rates(0.5 * (b[0][-1] + s[0][-1]))
    per = 1.0 / lu + 1.0 / ls
    fb, fs = fits(*b[:3], lu, ls), fits(*s[:3], lu, ls)
    summary = {
        "R": R, "lam": LAM, "lambda_u": lu, "lambda_s": ls, "nu": ls / lu,
        "passage_slope_predicted": per,
        "symmetric_hopf": hopf.A, "asymmetric_hopf": h.A, "fold": {"A": fold.p, "T": fold.T},
        "big": {"end": big.end, "A_last": float(b[0][-1]), "T_last": float(b[1][-1]),
                "delta_last": float(b[2][-1]), "passages": sorted(set(b[3].tolist())),
                "max_multiplier": float(np.abs(big.points[-1].multipliers[1])), **fb,
                "slope_predicted": 2 * per},
        "small": {"end": small.end, "A_last": float(s[0][-1]), "T_last": float(s[1][-1]),
                  "delta_last": float(s[2][-1]), "passages": sorted(set(s[3].tolist())),
                  "max_multiplier": float(np.abs(small.points[-1].multipliers[1])), **fs,
                  "slope_predicted": per},
    }
    fig = gluing_figure(b, s, fb, fs, per=per, nu=ls / lu, fold_A=fold.p, R=R, lam=LAM)
    fig.savefig(FIGURES / "study_model_gluing.png", dpi=110)
    write_json(FIGURES / "study_model_gluing.json", summary)
    print(summary)


if __name__ == "__main__":
    main()
