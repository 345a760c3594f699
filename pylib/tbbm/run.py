"""Running scenarios: one output folder per run, holding the exact input, the
parameters, the data file, the log and the dumps, so a run is reproducible from
its folder.  In-process through ``lammps.lammps`` or as ``mpirun -np N lmp``;
either way a progress bar follows the log (simulated time, steps/s, ETA).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import lammps_data
from .packing import Packing
from .scenarios import ImpactScenario

STATUS = "status.json"


@contextmanager
def _cwd(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def _last_step(log: Path) -> int:
    """Last thermo step printed in a LAMMPS log (0 if none yet)."""
    try:
        text = log.read_text(errors="replace")
    except FileNotFoundError:
        return 0
    steps = re.findall(r"^\s+(\d+)\s+[-+0-9.eE]+", text[-20000:], flags=re.M)
    return int(steps[-1]) if steps else 0


def _follow(log: Path, total: int, dt: float, stop: threading.Event, enabled: bool) -> None:
    """Progress bar from the log until `stop` is set."""
    if not enabled:
        stop.wait()
        return
    from tqdm import tqdm  # noqa: PLC0415

    with tqdm(total=total, unit="step", desc="tbbm", dynamic_ncols=True) as bar:
        done = 0
        while not stop.wait(0.5):
            step = _last_step(log)
            if step > done:
                bar.update(step - done)
                done = step
                bar.set_postfix_str(f"t = {step * dt * 1e3:.4f} ms")
        bar.update(max(0, _last_step(log) - done))


def prepare(scenario: ImpactScenario, packing: Packing, outdir: Path) -> tuple[Path, float, int]:
    """Write the data file, the input and the parameters into `outdir` (which must not hold
    a run already).  Returns (input path, time step, steps)."""
    outdir = Path(outdir)
    if (outdir / STATUS).exists() or (outdir / "in.impact").exists():
        raise FileExistsError(f"tbbm run: {outdir} already holds a run; choose another --out folder")
    outdir.mkdir(parents=True, exist_ok=True)
    x = scenario.place(packing)
    lo = x.min(axis=0) - packing.radii.max() - 1e-3
    hi = x.max(axis=0) + packing.radii.max() + 1e-3
    lo[2] = 0.0
    lammps_data.write_data(outdir / "agglomerate.data", positions=x, radii=packing.radii,
                           density=scenario.density, box=np.column_stack([lo, hi]),
                           title="tbbm impact agglomerate")
    dt = scenario.timestep(packing)
    text = scenario.render("agglomerate.data", dt)
    (outdir / "in.impact").write_text(text)
    params = {"scenario": scenario.to_dict(), "packing": packing.params.to_dict(),
              "packing_summary": packing.summary(), "timestep": dt, "steps": scenario.steps(dt)}
    (outdir / "params.json").write_text(json.dumps(params, indent=2, default=float))
    return outdir / "in.impact", dt, scenario.steps(dt)


def run_impact(scenario: ImpactScenario, packing: Packing, outdir: str | Path, nprocs: int = 1,
               progress: bool = True) -> Path:
    """Prepare and run an impact in `outdir`; returns the folder.  `status.json` is written
    last, with "finished": true only when LAMMPS completed."""
    outdir = Path(outdir)
    infile, dt, nsteps = prepare(scenario, packing, outdir)
    log = outdir / "log.lammps"
    status = {"finished": False, "nprocs": nprocs, "started": time.time()}
    stop = threading.Event()
    watcher = threading.Thread(target=_follow, args=(log, nsteps, dt, stop, progress), daemon=True)
    watcher.start()
    try:
        if nprocs == 1:
            import tbbm  # noqa: PLC0415

            with _cwd(outdir):
                L = tbbm.new_lammps(["-log", "log.lammps"])
                try:
                    L.file(infile.name)
                finally:
                    L.close()
        else:
            binary = Path(sys.executable).parent
            mpirun = binary / "mpirun" if (binary / "mpirun").exists() else "mpirun"
            lmp = binary / "lmp" if (binary / "lmp").exists() else "lmp"
            proc = subprocess.run([str(mpirun), "-np", str(nprocs), str(lmp), "-in", infile.name,
                                   "-log", "log.lammps", "-screen", "none"], cwd=outdir,
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"tbbm run: mpirun -np {nprocs} lmp failed (exit {proc.returncode}); "
                                   f"see {log}\n{proc.stderr[-2000:]}")
        status["finished"] = True
    finally:
        stop.set()
        watcher.join()
        status["wall_seconds"] = time.time() - status["started"]
        (outdir / STATUS).write_text(json.dumps(status, indent=2))
    return outdir
