# SPDX-License-Identifier: GPL-2.0-only
"""Running scenarios: one output folder per run, holding the exact input, the
parameters, the data file, the log and the dumps, so a run is reproducible from
its folder.  In-process through ``lammps.lammps`` or as ``mpirun -np N lmp``;
either way a progress bar follows the log (simulated time, steps/s, ETA).

Ctrl-C (SIGINT, or SIGTERM) during a run stops it cleanly: tbbm makes the file
``tbbm.stop`` in the run folder, which the input's ``fix halt`` checks every 100
steps; LAMMPS ends the run there, still writes ``final.bonds`` and exits.  Under
mpirun (started in its own session, so the terminal's Ctrl-C reaches tbbm only)
the ranks are killed if they have not stopped within ``GRACE_S``; in-process, the
CLI quits at that point too (``hard_exit``).  Either way ``status.json`` says
``"finished": false, "interrupted": true`` and records the last complete frame,
which ``tbbm report`` then reports up to (marked partial).
"""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import lammps_data
from .analysis import dump_frames
from .packing import Packing
from .scenarios import STOP_FILE, ImpactScenario
from .scene import SCENES, Scene, scene_from_params

STATUS = "status.json"
#: seconds a run gets to stop cleanly after Ctrl-C before it is killed
GRACE_S = 1.0
#: exit status of a run stopped by Ctrl-C (128 + SIGINT, the shell's convention)
EXIT_INTERRUPTED = 130


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C; its folder holds the finished part (`status` is status.json)."""

    def __init__(self, folder: Path, status: dict, time_after_contact: float):
        self.folder, self.status = folder, status
        super().__init__(f"interrupted at step {status['last_step']} (t = {time_after_contact * 1e3:.4f} ms "
                         f"after first contact); partial results in {folder}")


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


def _reached_step(log: Path) -> int:
    """The last step LAMMPS reached: where fix halt stopped it, else the last thermo row."""
    try:
        text = log.read_text(errors="replace")
    except FileNotFoundError:
        return 0
    if "\nread_restart" in text:    # a continuation appends to the log: only its part counts
        text = text[text.rfind("\nread_restart"):]
    halts = re.findall(r"Fix halt condition for fix-id tbbm_stop met on step (\d+)", text)
    return max([int(h) for h in halts] + [_last_step(log)])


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
        bar.update(max(0, min(total, _last_step(log)) - done))


class _StopOnSignal:
    """SIGINT/SIGTERM during a run -> make the stop file (once), note the time.

    In-process, LAMMPS holds the main thread inside C, where no Python handler runs; but the
    interpreter's C-level handler still writes the signal number to the wakeup fd at once, and a
    helper thread reading it makes the stop file.  If the run has not ended `GRACE_S` after the
    first signal, `on_stuck` is called from that thread (the CLI quits there)."""

    def __init__(self, stop_file: Path, on_stuck=None):
        self.stop_file, self.on_stuck = stop_file, on_stuck
        self.requested = threading.Event()
        self.done = threading.Event()
        self.at: float | None = None
        self._lock = threading.Lock()

    def request(self) -> None:
        with self._lock:
            if self.requested.is_set():
                return
            self.at = time.time()
            try:
                self.stop_file.touch()
            except OSError:
                pass
            self.requested.set()
        if self.on_stuck is not None:
            threading.Thread(target=self._watchdog, daemon=True).start()

    def _watchdog(self) -> None:
        if not self.done.wait(GRACE_S):
            self.on_stuck()

    def _listen(self, fd: int) -> None:
        while not self.done.is_set():
            ready, _, _ = select.select([fd], [], [], 0.2)
            if not ready:
                continue
            try:
                data = os.read(fd, 64)
            except BlockingIOError:
                continue
            except OSError:
                return
            if any(b in (signal.SIGINT, signal.SIGTERM) for b in data):
                self.request()

    @contextmanager
    def installed(self):
        """Catch SIGINT/SIGTERM while inside (only from the main thread: elsewhere Python cannot
        install handlers, and the caller's own handling stays)."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        r, w = os.pipe()
        os.set_blocking(r, False)
        os.set_blocking(w, False)
        old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        old = {sig: signal.signal(sig, lambda s, f: None) for sig in (signal.SIGINT, signal.SIGTERM)}
        listener = threading.Thread(target=self._listen, args=(r,), daemon=True)
        listener.start()
        try:
            yield self
        finally:
            self.done.set()
            signal.set_wakeup_fd(old_fd)
            for sig, handler in old.items():
                signal.signal(sig, handler)
            listener.join()
            os.close(r)
            os.close(w)


def _mpi_command(nprocs: int, infile: str, log: str = "log.lammps") -> list[str]:
    from .machine import tool  # noqa: PLC0415

    return [tool("mpirun"), "-np", str(nprocs), tool("lmp"), "-in", infile, "-log", log, "-screen", "none"]


def _run_mpi(nprocs: int, infile: Path, outdir: Path, stopper: _StopOnSignal, log: str = "log.lammps"
             ) -> tuple[int, bool, str]:
    """mpirun -np N lmp in its own session (the terminal's Ctrl-C goes to tbbm, which stops the run
    through the stop file); killed as a group if it has not stopped GRACE_S after the request.
    Returns (exit status, killed, the tail of its output)."""
    with tempfile.TemporaryFile(mode="w+") as output:
        proc = subprocess.Popen(_mpi_command(nprocs, infile.name, log), cwd=outdir, stdout=output,
                                stderr=subprocess.STDOUT, text=True, start_new_session=True)
        killed = False
        try:
            while True:
                try:
                    rc = proc.wait(timeout=0.05)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if stopper.requested.is_set() and time.time() - stopper.at > GRACE_S:
                    killed = True
                    _kill_group(proc)
                    rc = proc.wait()
                    break
        finally:
            if proc.poll() is None:    # an exception here: leave no ranks behind
                killed = True
                _kill_group(proc)
        output.seek(0)
        return rc, killed, output.read()[-2000:]


def _kill_group(proc: subprocess.Popen) -> None:
    for sig, wait in ((signal.SIGTERM, 0.5), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def last_complete_frame(outdir: Path, dt: float, t0: float) -> tuple[dict | None, dict]:
    """The last step with a complete atom frame and a complete break record (both are dumped every
    dump interval), as {"step", "time" (after first contact), "frames"}, or None if there is none;
    and, per dump file, the byte length of its complete frames up to that step."""
    frames = {name: dump_frames(outdir / name) for name in ("atoms.dump", "breaks.dump", "bonds.dump")}
    if not frames["atoms.dump"]:
        return None, {}
    step = frames["atoms.dump"][-1][0]
    if frames["breaks.dump"]:
        step = min(step, frames["breaks.dump"][-1][0])
    sizes = {name: max([end for s, end in f if s <= step], default=0) for name, f in frames.items()}
    count = sum(1 for s, _ in frames["atoms.dump"] if s <= step)
    return {"step": step, "time": step * dt - t0, "frames": count}, sizes


def write_agglomerate(scenario: Scene, packing: Packing, path: Path, atom_style: str = "sphere",
                      **extra) -> np.ndarray:
    """The agglomerate as `scenario` places it (`place`, in its `box`) in a LAMMPS data file;
    `extra` goes to lammps_data.write_data (bonds of a bpm/sphere file).  Returns the positions."""
    x = scenario.place(packing)
    lammps_data.write_data(path, positions=x, radii=packing.radii, density=scenario.density,
                           box=scenario.box(x, packing.radii), atom_style=atom_style,
                           title=f"tbbm {scenario.name} agglomerate", **extra)
    return x


def prepare(scenario: Scene, packing: Packing, outdir: Path, overrides: dict | None = None,
            render_options: dict | None = None) -> tuple[Path, float, int]:
    """Write the data file, the input and the parameters into `outdir` (which must not hold
    a run already).  Returns (input path, time step, steps).  `render_options`: more keywords
    of the scene's `render` (e.g. the impact's ``extra_thermo`` and ``probes``).

    params.json holds every value used: ``scene`` (its name), ``scenario`` (nested, as
    ``to_dict``), ``values`` (the same flat, by dotted key), the seeds, ``overrides`` (what was
    asked for, if given), the packing's parameters, summary and source file, the time step and
    the steps."""
    outdir = Path(outdir)
    if (outdir / STATUS).exists() or any((outdir / c.input_file).exists() for c in SCENES.values()):
        raise FileExistsError(f"tbbm run: {outdir} already holds a run; choose another --out folder")
    outdir.mkdir(parents=True, exist_ok=True)
    x = write_agglomerate(scenario, packing, outdir / "agglomerate.data")
    dt = scenario.timestep(packing)
    text = scenario.render("agglomerate.data", dt, **scenario.render_extra(x, packing.radii), **(render_options or {}))
    (outdir / scenario.input_file).write_text(text)
    import dataclasses  # noqa: PLC0415

    from .overrides import flat_values  # noqa: PLC0415

    # the packing used is the one given (from Python it need not be the scenario's own)
    scenario = dataclasses.replace(scenario, packing=packing.params)
    params = {"scene": scenario.name, "scenario": scenario.to_dict(), "values": flat_values(scenario),
              "packing_seed": packing.params.seed, "strength_seed": scenario.bonds.seed,
              "overrides": {k: v for k, v in (overrides or {}).items()},
              "packing": packing.params.to_dict(),
              "packing_summary": packing.summary(), "timestep": dt, "steps": scenario.steps(dt)}
    if "source" in packing.info:
        params["packing_source"] = str(packing.info["source"])
    (outdir / "params.json").write_text(json.dumps(params, indent=2, default=float))
    return outdir / scenario.input_file, dt, scenario.steps(dt)


def run_scene(scenario: Scene, packing: Packing, outdir: str | Path, nprocs: int = 1,
              progress: bool = True, hard_exit: bool = False, overrides: dict | None = None,
              keep_restarts: bool = False) -> Path:
    """Prepare and run a scene in `outdir`; returns the folder.  `status.json` is written
    last, with "finished": true only when LAMMPS completed.

    Ctrl-C (from the main thread) stops the run cleanly (see the module's notes) and raises
    `RunInterrupted` once status.json is written.  With `hard_exit` (the CLI), an in-process run
    that has not stopped `GRACE_S` after Ctrl-C (LAMMPS still setting up) ends the process there,
    exit status 130, after writing status.json."""
    shown = Path(outdir)            # as given, for messages
    outdir = shown.resolve()        # for everything else: the in-process run changes the working folder
    infile, dt, nsteps = prepare(scenario, packing, outdir, overrides)
    return _execute(scenario, shown, outdir, infile, dt, nprocs, progress, hard_exit, {}, keep_restarts=keep_restarts)


#: the name the impact's runner had first (scripts and bench/ use it)
run_impact = run_scene


def _execute(scenario: Scene, shown: Path, outdir: Path, infile: Path, dt: float, nprocs: int,
             progress: bool, hard_exit: bool, extra: dict, log_arg: str = "log.lammps",
             keep_restarts: bool = False) -> Path:
    """Run `infile` in `outdir` (in-process or under mpirun) with the progress bar, Ctrl-C
    handling and status.json (with `extra` in it) of run_scene.  The restart files of a run
    that finished are removed (they are for continuing a cut-off one) unless `keep_restarts`."""
    total = scenario.total_steps(dt)
    t0 = scenario.time_origin()
    log = outdir / "log.lammps"
    status = {"finished": False, "nprocs": nprocs, "started": time.time(), **extra}
    stop = threading.Event()
    watcher = threading.Thread(target=_follow, args=(log, total, dt, stop, progress), daemon=True)

    def finish(input_completed: bool, killed: bool, reached: int) -> None:
        status["wall_seconds"] = time.time() - status["started"]
        status["input_completed"] = input_completed
        if stopper.requested.is_set() and reached < total:
            status["interrupted"] = True
            status["killed"] = killed
        status["last_step"] = reached
        # what the run wrote, so that a folder cut or edited later is recognised (tbbm.analysis.Run)
        status["last_frame"], status["dump_bytes"] = last_complete_frame(outdir, dt, t0)
        status["log_bytes"] = log.stat().st_size if log.exists() else 0
        try:
            (outdir / STOP_FILE).unlink()
        except FileNotFoundError:
            pass
        (outdir / STATUS).write_text(json.dumps(status, indent=2))

    def stuck() -> None:    # in-process, LAMMPS did not stop in time (hard_exit only)
        stop.set()
        status["finished"] = False
        finish(False, True, _reached_step(log))
        sys.stdout.flush()
        print(f"\ntbbm {scenario.name}: {RunInterrupted(shown, status, status['last_step'] * dt - t0)} "
              "(quit before LAMMPS stopped: the dumps may end in an incomplete frame, which tbbm report skips)",
              file=sys.stderr, flush=True)
        os._exit(EXIT_INTERRUPTED)

    stopper = _StopOnSignal(outdir / STOP_FILE, on_stuck=stuck if (hard_exit and nprocs == 1) else None)
    watcher.start()
    input_completed, killed, reached = False, False, 0
    try:
        with stopper.installed():
            if nprocs == 1:
                import tbbm  # noqa: PLC0415

                with _cwd(outdir):
                    L = tbbm.new_lammps(["-log", log_arg])
                    try:
                        L.file(infile.name)
                        input_completed = True
                        reached = int(L.extract_global("ntimestep"))
                    except Exception as exc:    # a LAMMPS error: its message, without a traceback
                        if type(exc).__name__ not in ("MPIAbortException", "Exception") or "ERROR" not in str(exc):
                            raise
                        raise RuntimeError(f"LAMMPS stopped the run: {str(exc).strip()} (see {log})") from None
                    finally:
                        L.close()
            else:
                rc, killed, tail = _run_mpi(nprocs, infile, outdir, stopper, log_arg)
                reached = _reached_step(log)
                if rc != 0 and not stopper.requested.is_set():
                    raise RuntimeError(f"tbbm run: mpirun -np {nprocs} lmp failed (exit {rc}); see {log}\n{tail}")
                input_completed = rc == 0 and not killed
        # a scene that stops on its outcome is finished when its input completed on its own
        status["finished"] = input_completed and (reached >= total or (scenario.stops_on_outcome and
                                                                      not stopper.requested.is_set()))
    finally:
        stop.set()
        watcher.join()
        if not reached:
            reached = _reached_step(log)
        finish(input_completed, killed, reached)
    if status.get("finished") and not keep_restarts:
        for _, p in restart_files(outdir):
            p.unlink()
    if status.get("interrupted"):
        raise RunInterrupted(shown, status, reached * dt - t0)
    return shown


def restart_files(outdir: Path) -> list[tuple[int, Path]]:
    """(step, path) of the restart files of a run folder (``restart.<step>.tbbm``), latest first."""
    out = []
    for p in Path(outdir).glob("restart.*.tbbm"):
        try:
            out.append((int(p.name.split(".")[1]), p))
        except ValueError:
            continue
    return sorted(out, reverse=True)


def continue_impact(outdir: str | Path, nprocs: int = 1, progress: bool = True, hard_exit: bool = False,
                    keep_restarts: bool = False) -> Path:
    """Continue a run that was cut off from its last complete restart file: the dumps are cut
    back to their frames up to the restart's step and appended to, the log is appended to (the
    analysis keeps the thermo rows of the continuation where they overlap), and status.json is
    written anew (``continued_from``: the restart step).  A restart file counts as complete once
    the run went past it (a later thermo row or atom frame)."""
    from .analysis import thermo  # noqa: PLC0415
    from .errors import UserError  # noqa: PLC0415

    shown = Path(outdir)
    outdir = shown.resolve()
    try:
        params = json.loads((outdir / "params.json").read_text())
    except FileNotFoundError:
        raise UserError(f"{shown} is not a run folder of tbbm (no params.json)") from None
    try:
        status = json.loads((outdir / STATUS).read_text())
    except (FileNotFoundError, ValueError):    # killed before it could write one
        status = {"finished": False, "killed": True}
    if status.get("finished"):
        raise UserError(f"{shown} is finished; nothing to continue")
    scenario = scene_from_params(params)
    dt = float(params["timestep"])
    try:
        th_last = float(thermo(outdir / "log.lammps")["Step"].max())
    except (FileNotFoundError, ValueError):
        th_last = 0.0
    atoms = dump_frames(outdir / "atoms.dump")
    last_atom = atoms[-1][0] if atoms else -1
    usable = [(k, p) for k, p in restart_files(outdir) if k < max(th_last, last_atom) and
              any(s == k for s, _ in atoms)]
    if not usable:
        raise UserError(f"{shown} has no complete restart file to continue from (restart_every = "
                        f"{scenario.restart_every:g} s; the run has to pass one)")
    step, restart = usable[0]
    check_restart_belongs(restart, outdir / "atoms.dump", step, shown)
    # cut the dumps back to their complete frames up to the restart step
    for name in ("atoms.dump", "breaks.dump", "bonds.dump"):
        frames = dump_frames(outdir / name)
        end = max([e for s_, e in frames if s_ <= step], default=0)
        with open(outdir / name, "r+b") as fh:
            fh.truncate(end)
    infile = outdir / "in.continue"
    try:
        infile.write_text(scenario.render_continue(restart.name, dt, step))
    except ValueError as exc:
        raise UserError(f"{shown}: {exc}") from None
    return _execute(scenario, shown, outdir, infile, dt, nprocs, progress, hard_exit,
                    {"continued_from": step, "earlier": status}, log_arg="none", keep_restarts=keep_restarts)


def check_restart_belongs(restart: Path, dump: Path, step: int, shown: Path) -> None:
    """Refuse a restart file whose atoms are not where the run's own atom dump has them at its
    step (a file copied in from another run, or renamed): a continuation would join two runs."""
    import tbbm  # noqa: PLC0415

    from .analysis import read_atom_frame  # noqa: PLC0415
    from .errors import UserError  # noqa: PLC0415

    cols, rows = read_atom_frame(dump, step)
    L = tbbm.new_lammps()
    try:
        L.command(f"read_restart {restart}")
        n = L.extract_setting("nlocal")
        ids = np.array(L.numpy.extract_atom("id")[:n])
        x = np.array(L.numpy.extract_atom("x")[:n], dtype=float)
    finally:
        L.close()
    want = rows[:, [cols.index(c) for c in ("x", "y", "z")]]
    order = np.argsort(rows[:, cols.index("id")])
    got = x[np.argsort(ids)]
    # the same state: the dump writes every digit (a restart and a frame of one step agree exactly)
    if len(got) != len(want) or np.abs(got - want[order]).max() > 1e-12 * (np.ptp(want, axis=0).max() + 1e-300):
        off = np.abs(got - want[order]).max() if len(got) == len(want) else float("nan")
        raise UserError(f"{shown}/{restart.name} does not belong to this run: at step {step} its atoms differ from "
                        f"the run's atoms.dump by {off:.3g} m (copied in from another run, or renamed?); delete it to "
                        "continue from an earlier restart file, or rerun")


EXAMPLE_HEADER = {"impact": """# SPDX-License-Identifier: GPL-2.0-only
# The paper's case (Chen et al. 2022, section 3): 4104 glass spheres bonded by a binder hit a
# steel plane at 4 m/s; parameters of Tables 3-5.  Written by `tbbm example` from
# tbbm.scenarios.ImpactScenario(), the input `tbbm impact` runs (do not edit: regenerate).
# From this folder:
#   lmp -in in.impact                      (the paper's 4 ms after first contact)
#   mpirun -np 2 lmp -in in.impact
#   lmp -in in.impact -var steps 1000      (a short look)
""", "crush": """# SPDX-License-Identifier: GPL-2.0-only
# The paper's agglomerate (Chen et al. 2022, Tables 3-5) crushed between two steel platens.
# Written by `tbbm example --scene crush` from tbbm.crush.CrushScenario(), the input `tbbm crush`
# runs (do not edit: regenerate).  From this folder:
#   lmp -in in.crush                       (until the force fell by half after its peak)
#   lmp -in in.crush -var steps 20000      (at most 20000 steps)
"""}


def write_example(folder: str | Path, scenario: Scene | None = None, packing: Packing | None = None
                  ) -> tuple[Path, Path]:
    """Write `scenario`'s (default: the paper's impact) input and data file into `folder` as a
    plain LAMMPS example: its input (the run's length a `steps` index variable) and
    agglomerate.data, of `packing` (default: the scenario's, packed).  Returns their paths."""
    from .packing import pack  # noqa: PLC0415

    scenario = scenario or ImpactScenario()
    if getattr(scenario, "impacts", 1) != 1:
        raise ValueError("write_example: only a scenario of one impact (impacts = 1)")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    packing = packing or pack(scenario.packing)
    data = folder / "agglomerate.data"
    x = write_agglomerate(scenario, packing, data)
    dt = scenario.timestep(packing)
    text = scenario.render(data.name, dt, steps="${steps}", **scenario.render_extra(x, packing.radii))
    infile = folder / scenario.input_file
    infile.write_text(EXAMPLE_HEADER.get(scenario.name, f"# tbbm {scenario.name} (written by tbbm example)\n")
                      + f"variable steps index {scenario.steps(dt)}\n" + text)
    return infile, data
