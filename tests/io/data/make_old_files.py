"""Writes the run files of the layouts before CF conventions (``old_*.h5.gz``).

Run once at commit 1b0b5ac (before the run files carried the CF conventions);
the files are kept so that the readers of today are tested on the files of then:
``tests/io/test_old_files.py``.  Not run by the tests.

    PYTHONPATH=src python tests/io/data/make_old_files.py tests/io/data
"""

import gzip
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

CONFIG = dict(W=20.0, H=20.0, gamma=0.5, duration=6.0, sample_interval=1.0,
              snapshot_interval=3.0, seed=3)

KILLED = textwrap.dedent("""
    import os, sys
    from granular_clock.config import SimulationConfig, Species
    from granular_clock.md.operations import Action
    from granular_clock.md.run import Run
    from granular_clock.md.triggers import Periodic

    config = SimulationConfig(species=(Species("small", 24, 1.0),
                                       Species("big grain", 4, 2.0, mass=2.0)), **%r)
    run = Run(config, out=sys.argv[1], handle_signals=False)

    def die(run):
        run.checkpoint()
        os._exit(9)  # no close: the file stays marked as being written

    run.add(Action(die, Periodic(4.0, phase=4.0)))
    run.run()
""") % (CONFIG,)


def main(folder: str) -> None:
    import numpy as np

    from granular_clock.config import SimulationConfig, Species
    from granular_clock.io import read_run, write_run
    from granular_clock.md.run import simulate

    out = Path(folder)
    config = SimulationConfig(species=(Species("small", 24, 1.0),
                                       Species("big grain", 4, 2.0, mass=2.0)), **CONFIG)
    paths = {}
    paths["format2"] = out / "old_format2.h5"
    simulate(config, out=paths["format2"], handle_signals=False)
    run = read_run(paths["format2"], load_checkpoint=True)
    paths["format1"] = out / "old_format1.h5"
    write_run(paths["format1"], config=config, timeseries=run.timeseries, final=run.final,
              snapshots={k: np.asarray(v) for k, v in run.snapshots.items()},
              complete=True, extra_attrs={"note": "format 1", "flag": True})
    paths["killed"] = out / "old_format2_killed.h5"
    subprocess.run([sys.executable, "-c", KILLED, str(paths["killed"])],
                   env={**os.environ}, check=False)
    for path in paths.values():
        with open(path, "rb") as src, gzip.open(f"{path}.gz", "wb", compresslevel=9) as dst:
            shutil.copyfileobj(src, dst)
        path.unlink()


if __name__ == "__main__":
    main(sys.argv[1])
