# SPDX-License-Identifier: GPL-2.0-only
"""The stability guard of pair_style tbbm (docs/pair_tbbm.md, "Time-step check"): the walls of
fix tbbm/wall in the estimate 2/omega_max, the estimate re-made during a run from the bonds and
contacts of the moment, its warning at 80 % of the limit, its error above it, and the run's
smallest margin in the log.

The theory of a single contact: its element's mass-scaled stiffness has the normal row and the
two tangential rows (contact point: u_t + R theta x n) orthogonal, so omega_max^2 =
max(Sn, 3.5 St) (1/m_a + 1/m_b) with Sn = 2 E* sqrt(R* delta), St = 8 G* sqrt(R* delta) (R^2/I
= 2.5/m gives the 3.5); for a wall 1/m_b = 0.  Glass on steel and glass on glass have 3.5 St >
Sn: the rolling-sliding mode of the contact point is the stiffest.  The limits are compared at
rel 1e-5: the messages print 7 digits and Lanczos stops at a residual of 1e-6.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import scenes
import tbbm
from mpi_runner import mpi_run, needs_mpi
from test_hard_cases import BALL, STRONG
from test_timestep_guard import assembled, check_line, msg, omega_max

R = 0.75e-3                          # sphere radius (m)
MASS = 2650 * 4 / 3 * math.pi * R ** 3
GAP = 10e-6                          # between the sphere and each wall at the start
G_GLASS, NU_GLASS, G_STEEL, NU_STEEL = 26e9, 0.2, 81e9, 0.3

GUARD = re.compile(r"^pair tbbm stability guard: smallest margin (\S+)x \(limit (\S+) s, timestep (\S+) s\) at step "
                   r"(\d+) \(time (\S+) s\); checked at (the setup and )?(\d+) neighbor builds(?: and (\d+) more steps "
                   r"\(guard_every \d+\))?: Lanczos at (\d+), the element bound at least (\S+)x at all; \S+ s", re.M)
STOP = re.compile(r"pair_style tbbm: stability guard at step (\d+): timestep (\S+) s is above the stability limit "
                  r"(\S+) s of the bonds and contacts now \(2/omega_max, omega_max = (\S+) rad/s, walls included")


def moduli(g1: float, nu1: float, g2: float, nu2: float) -> tuple[float, float]:
    """(E*, G*) of two materials, as the contact law mixes them."""
    e1, e2 = 2 * g1 * (1 + nu1), 2 * g2 * (1 + nu2)
    return 1 / ((1 - nu1 ** 2) / e1 + (1 - nu2 ** 2) / e2), 1 / ((2 - nu1) / g1 + (2 - nu2) / g2)


def hertz(estar: float, gstar: float, rstar: float, delta: float) -> tuple[float, float]:
    root = math.sqrt(rstar * delta)
    return 2 * estar * root, 8 * gstar * root


def wall_limit(delta: float) -> float:
    """2/omega_max of one glass sphere pressed by delta into the steel wall."""
    sn, st = hertz(*moduli(G_GLASS, NU_GLASS, G_STEEL, NU_STEEL), R, delta)
    return 2 / math.sqrt(max(sn, 3.5 * st) / MASS)


def pair_limit(delta: float) -> float:
    """2/omega_max of two equal glass spheres overlapping by delta (R* = R/2)."""
    sn, st = hertz(*moduli(G_GLASS, NU_GLASS, G_GLASS, NU_GLASS), R / 2, delta)
    return 2 / math.sqrt(max(sn, 3.5 * st) * 2 / MASS)


def contact_element(n: np.ndarray, ra: float, rb: float, sn: float, st: float) -> np.ndarray:
    """The 12 x 12 contact element from its energy Sn (n.du)^2/2 + St |t|^2/2, t = Q du + (Ra ta +
    Rb tb) x n: rows (n, 0, -n, 0) and, per tangent e, (e, Ra n x e, -e, Rb n x e)."""
    e1 = np.cross(n, np.eye(3)[np.argmin(np.abs(n))])
    e1 /= np.linalg.norm(e1)
    rows = [np.r_[n, 0, 0, 0, -n, 0, 0, 0]]
    for e in (e1, np.cross(n, e1)):
        rows.append(np.r_[e, ra * np.cross(n, e), -e, rb * np.cross(n, e)])
    B = np.array(rows)
    return B.T @ np.diag([sn, st, st]) @ B


def guard_line(text: str) -> dict:
    found = GUARD.findall(text)
    assert found, text[-3000:]
    g = found[-1]
    return dict(margin=float(g[0]), limit=float(g[1]), timestep=float(g[2]), step=int(g[3]), time=float(g[4]),
                setup=bool(g[5]), builds=int(g[6]), more=int(g[7] or 0), lanczos=int(g[8]), floor=float(g[9]))


def bouncing(L, dt: float, options: str = "contacts no", v: float = 4.0, neighbor_every_step: bool = True) -> None:
    """A glass sphere between two steel walls, GAP from each, moving at v towards the floor: no
    contact at the setup (nothing to bound), then each bounce compresses a wall contact.  With
    `contacts no` there is no Rayleigh step, walls act all the same.  A neighbor build at every
    step puts the guard's check at every step."""
    scenes.box(L, -0.01, 0.01)
    L.command(f"create_atoms 1 single 0 0 {R + GAP:.17g} units box")
    L.command(f"set atom 1 diameter {2 * R:.17g} density 2650")
    scenes.pair(L, options)
    L.commands_string(f"""fix floor all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
fix ceiling all tbbm/wall plane 0 0 {2 * R + 2 * GAP:.17g} 0 0 -1 {scenes.STEEL_WALL}
fix integ all nve/sphere
{"neigh_modify every 1 delay 0 check no" if neighbor_every_step else ""}
velocity all set 0 0 {-v}
timestep {dt:.17g}
variable z equal z[1]
thermo_style custom step v_z
thermo_modify format float %.17g
thermo 1
""")


def wall_overlap(z: float) -> float:
    """The overlap of the sphere at height z with the floor or the ceiling (0 if none)."""
    return max(R - z, z + R - (2 * R + 2 * GAP), 0.0)


def thermo_z(text: str) -> dict[int, float]:
    return {int(s): float(z) for s, z in re.findall(r"^\s+(\d+)\s+(\S+)\s*$", text, re.M)}


# --------------------------------------------------------------------------- walls at setup


def test_a_wall_contact_enters_the_setup_limit(lmp):
    """A sphere pressed 3 um into the wall at the setup: the stability limit is the contact's
    2/sqrt(max(Sn, 3.5 St)/m), the tangential (rolling-sliding) mode, 1.75x the normal one in
    omega^2 here.  Without the wall there is nothing to bound."""
    delta = 3e-6
    scenes.box(lmp, -0.01, 0.01)
    lmp.command(f"create_atoms 1 single 0 0 {R - delta:.17g} units box")
    lmp.command(f"set atom 1 diameter {2 * R:.17g} density 2650")
    scenes.pair(lmp, "contacts no")
    lmp.commands_string(f"""compute ts all tbbm/timestep
fix integ all nve/sphere
timestep 1e-9
run 0
""")
    assert lmp.numpy.extract_compute("ts", 0, 1)[3] == 0.0
    lmp.command(f"fix wall all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}")
    lmp.command("run 0")
    v = lmp.numpy.extract_compute("ts", 0, 1)
    sn, st = hertz(*moduli(G_GLASS, NU_GLASS, G_STEEL, NU_STEEL), R, delta)
    assert 3.5 * st / sn == pytest.approx(3.06, abs=0.01)
    assert v[3] == pytest.approx(wall_limit(delta), rel=1e-6)
    assert v[6] == pytest.approx(math.sqrt(3.5 * st / MASS), rel=1e-6)


def test_a_bonded_pair_on_the_wall_matches_the_assembled_system(lmp):
    """A bonded pair standing on the wall (the lower sphere 2 um in, the bond tilted): Lanczos on
    the bond's Timoshenko element plus the wall contact equals numpy eigvalsh of the assembled
    12 x 12 system (the contact element written out here from its energy) to 1e-6."""
    delta = 2e-6
    d = np.array([0.6, 0.0, 0.8]) * 2 * R
    scenes.box(lmp, -0.01, 0.01)
    scenes.spheres(lmp, [(0.0, 0.0, R - delta), tuple(np.array([0.0, 0.0, R - delta]) + d)], 2 * R)
    scenes.pair(lmp, "contacts no", STRONG)
    lmp.commands_string(f"""create_tbbm_bonds all multiplier 1.2
fix wall all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
compute ts all tbbm/timestep
fix integ all nve/sphere
timestep 1e-9
run 0
""")
    v = lmp.numpy.extract_compute("ts", 0, 1)
    K, M = assembled(lmp)
    bond_only = omega_max(K, M)
    sn, st = hertz(*moduli(G_GLASS, NU_GLASS, G_STEEL, NU_STEEL), R, delta)
    K[:6, :6] += contact_element(np.array([0.0, 0.0, -1.0]), R, 0.0, sn, st)[:6, :6]
    assert v[6] == pytest.approx(omega_max(K, M), rel=1e-6)
    assert v[6] > 1.05 * bond_only        # the wall does change it


# --------------------------------------------------------------------------- the guard in a run


def test_the_guard_stops_a_run_whose_wall_contact_stiffens(tmp_path):
    """The bouncing sphere at 1.5e-6 s: the setup has nothing to bound, the first wall contact
    puts the limit below the step; the guard stops the run at that step, with the limit of the
    contact at its overlap then (the sphere's height after the error).  Without the guard the
    run goes on to the blow-up that the overlap check stops 20 steps later
    (test_warn_warns_once_and_the_overlap_check_stops_later)."""
    dt = 1.5e-6
    L = tbbm.new_lammps(["-log", str(tmp_path / "log.lammps")])
    try:
        bouncing(L, dt)
        with pytest.raises(Exception, match=msg("pair_style tbbm: stability guard at step ", f": timestep {dt:.7g} s "
                                                "is above the stability limit ", " s of the bonds and contacts now "
                                                "(2/omega_max, omega_max = ", " rad/s, walls included; contacts "
                                                "stiffen as they compress", "Reduce the timestep below ",
                                                " s, or use pair_style tbbm dt_check warn to go on")) as err:
            L.command("run 400")
        z = float(scenes.by_id(L, "x")[0, 2])
        step = L.extract_global("ntimestep")
    finally:
        L.close()
    s, _, limit, omega = STOP.search(str(err.value)).groups()
    assert int(s) == step and step < 10
    assert float(limit) == pytest.approx(wall_limit(wall_overlap(z)), rel=1e-5)
    assert float(limit) == pytest.approx(2 / float(omega), rel=1e-6) and float(limit) < dt
    assert f"Reduce the timestep below {limit} s" in str(err.value)


def test_warn_warns_once_and_the_overlap_check_stops_later(tmp_path):
    """dt_check warn: the guard's warning at the step where the error would be, once, and the run
    goes on until the overlap check stops the blow-up; dt_check no: no word from the guard, the
    same blow-up at the same step (the guard changes no force)."""
    dt = 1.5e-6
    steps, texts = {}, {}
    for mode in ("warn", "no"):
        log = tmp_path / f"log.{mode}"
        L = tbbm.new_lammps(["-log", str(log)])
        try:
            bouncing(L, dt, f"contacts no dt_check {mode}")
            with pytest.raises(Exception, match=r"fix tbbm/wall: atom 1 is \S+ of its radius inside the wall at step "
                                                r"(\d+): the run is blowing up") as err:
                L.command("run 400")
        finally:
            L.close()
        steps[mode] = int(re.search(r"at step (\d+): the run is blowing up", str(err.value)).group(1))
        texts[mode] = log.read_text()
    assert steps["warn"] == steps["no"]
    warned = re.findall(r"^WARNING: pair_style tbbm: stability guard at step (\d+): timestep 1.5e-06 s is above the "
                        r"stability limit \S+ s of the bonds and contacts now .*\(dt_check warn: going on; once per "
                        r"run\)", texts["warn"], re.M)
    assert len(warned) == 1 and int(warned[0]) < steps["warn"] - 10, (warned, steps)
    assert "WARNING: pair_style tbbm: stability guard" not in texts["no"]


def test_the_margin_line_at_a_safe_timestep(tmp_path):
    """The bouncing sphere at 6e-7 s runs to the end; the line names the smallest margin: the
    contact's limit at the deepest overlap of the run (the first bounce, from the heights in the
    thermo output), at that step.  For one contact the element bound is exact: its floor equals
    the margin."""
    dt, n = 6e-7, 300
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        bouncing(L, dt)
        L.command(f"run {n}")
    finally:
        L.close()
    text = log.read_text()
    g = guard_line(text)
    limits = {s: wall_limit(wall_overlap(z)) for s, z in thermo_z(text).items() if wall_overlap(z) > 0}
    deepest = min(limits, key=limits.get)
    assert g["step"] == deepest and g["time"] == pytest.approx(deepest * dt, rel=1e-6)
    assert g["limit"] == pytest.approx(limits[deepest], rel=1e-5)
    assert g["timestep"] == dt and g["margin"] == pytest.approx(limits[deepest] / dt, rel=1e-3)
    assert 1.25 < g["margin"] < 2.5        # below the warning share, close enough to need Lanczos
    assert g["floor"] == g["margin"]
    assert (g["setup"], g["builds"], g["more"]) == (True, n, 0) and 0 < g["lanczos"] < 10
    assert "WARNING" not in text


def test_the_warning_above_80_percent_of_the_limit(tmp_path):
    """At 9e-7 s the first bounce takes the limit to 1.1x the step: above 80 % of the limit the
    guard warns, once, naming the step and the limit, and the run goes on."""
    dt = 9e-7
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        bouncing(L, dt)
        L.command("run 300")
    finally:
        L.close()
    text = log.read_text()
    g = guard_line(text)
    assert 1.0 < g["margin"] < 1.25
    warned = re.findall(r"^WARNING: pair_style tbbm: stability guard at step (\d+): timestep 9e-07 s is above 80% of "
                        r"the stability limit (\S+) s of the bonds and contacts now \(2/omega_max, omega_max = \S+ "
                        r"rad/s\); if contacts stiffen further the run will diverge: reduce the timestep \(once per "
                        r"run\)", text, re.M)
    assert len(warned) == 1 and text.count("WARNING") == 1
    step, limit = int(warned[0][0]), float(warned[0][1])
    z = thermo_z(text)[step]
    assert limit == pytest.approx(wall_limit(wall_overlap(z)), rel=1e-5) and 0.8 * limit < dt < limit


def test_two_spheres_pressed_together(tmp_path):
    """Two glass spheres meeting head-on at 8 m/s with a step of 1.2e-6 s, above the Rayleigh step
    (8.3e-7 s) that dt_check stability only warns about: the guard stops the run at the first
    step of the particle contact with that contact's limit (R* = R/2, 1/m_a + 1/m_b = 2/m)."""
    dt = 1.2e-6
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        scenes.two_spheres(L, [(-R - 5e-6, 0, 0), (R + 5e-6, 0, 0)], 2 * R, "dt_check stability", lo=-0.01, hi=0.01)
        L.commands_string(f"""set atom 1 vx 4
set atom 2 vx -4
fix integ all nve/sphere
neigh_modify every 1 delay 0 check no
timestep {dt}
""")
        with pytest.raises(Exception, match=msg("pair_style tbbm: stability guard at step ")) as err:
            L.command("run 100")
        x = scenes.by_id(L, "x")[:, 0]
    finally:
        L.close()
    assert "WARNING: pair_style tbbm: timestep 1.2e-06 s exceeds the critical step 8.273293e-07 s" in log.read_text()
    _, _, limit, _ = STOP.search(str(err.value)).groups()
    assert float(limit) == pytest.approx(pair_limit(2 * R - (x[1] - x[0])), rel=1e-5)


def test_guard_every_checks_between_neighbor_builds(tmp_path):
    """With LAMMPS' default neighbor settings (skin 1 mm in si units) the bouncing sphere is not
    rebuilt for hundreds of steps: checks at neighbor builds only do not see its contacts, and the
    overlap check stops the blow-up; guard_every 1 checks every step and stops it first."""
    dt = 1.5e-6
    L = tbbm.new_lammps(["-log", str(tmp_path / "log.lammps")])
    try:
        bouncing(L, dt, neighbor_every_step=False)
        with pytest.raises(Exception, match=r"fix tbbm/wall: atom 1 is \S+ of its radius inside the wall"):
            L.command("run 400")
    finally:
        L.close()
    L = tbbm.new_lammps(["-log", str(tmp_path / "log.every")])
    try:
        bouncing(L, dt, "contacts no guard_every 1", neighbor_every_step=False)
        with pytest.raises(Exception, match=msg("pair_style tbbm: stability guard at step ")) as err:
            L.command("run 400")
    finally:
        L.close()
    assert int(STOP.search(str(err.value)).group(1)) < 10


def test_a_run_continued_with_pre_no_keeps_the_guard(tmp_path):
    """run N pre no has no setup check: the guard carries on from its latest estimate (each run
    logs its own line), and still stops the run when the contact comes."""
    log = tmp_path / "log.lammps"
    L = tbbm.new_lammps(["-log", str(log)])
    try:
        bouncing(L, 2e-6, v=1.0)        # the first contact at step 5
        L.command("run 1")
        L.command("run 1 pre no")
        with pytest.raises(Exception, match=msg("pair_style tbbm: stability guard at step ")):
            L.command("run 400 pre no")
    finally:
        L.close()
    assert log.read_text().count("pair tbbm stability guard: no bonds or contacts bounded the timestep") == 2


# --------------------------------------------------------------------------- ranks


@needs_mpi
def test_the_guard_is_the_same_on_one_and_two_ranks(tmp_path):
    """The bonded FCC ball (177 spheres, 804 bonds, split between the ranks) resting 2 um in the
    wall and moving into it: the setup limit with the wall contacts and the run's smallest margin
    (Lanczos from the bonds and the wall contacts of the moment, at every step) are the same on 1
    and 2 ranks; and they are those of the setup scene in Python."""
    pts = BALL - np.array([0.0, 0.0, BALL[:, 2].min() - R + 2e-6])
    restart = tmp_path / "ball.restart"
    L = tbbm.new_lammps()
    try:
        scenes.box(L, -0.01, 0.01)
        scenes.spheres(L, pts, 2 * R)
        scenes.pair(L, "contacts no", STRONG)
        L.command("create_tbbm_bonds all multiplier 1.2")
        L.command(f"write_restart {restart}")
        L.commands_string(f"""fix wall all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
compute ts all tbbm/timestep
fix integ all nve/sphere
timestep 1e-9
run 0
""")
        setup = L.numpy.extract_compute("ts", 0, 1)[3]
        K, M = assembled(L)
        x, ids = scenes.by_id(L, "x"), scenes.by_id(L, "id")
    finally:
        L.close()
    for k, z in enumerate(x[:, 2]):
        if z < R:
            sn, st = hertz(*moduli(G_GLASS, NU_GLASS, G_STEEL, NU_STEEL), R, R - z)
            K[6 * k:6 * k + 6, 6 * k:6 * k + 6] += contact_element(np.array([0.0, 0.0, -1.0]), R, 0.0, sn, st)[:6, :6]
    assert sum(z < R for z in x[:, 2]) >= 1 and len(ids) == 177
    assert setup == pytest.approx(2 / omega_max(K, M), rel=1e-5)
    lines = []
    for nproc in (1, 2):
        text = mpi_run(nproc, tmp_path / f"np{nproc}", f"""processors {nproc} 1 1
read_restart {restart}
fix wall all tbbm/wall plane 0 0 0 0 0 1 {scenes.STEEL_WALL}
fix integ all nve/sphere
neigh_modify every 1 delay 0 check no
velocity all set 0 0 -1
timestep 2e-7
run 100
""")
        assert check_line(text)["stable"] == f"{setup:#.7g}"
        lines.append(guard_line(text))
    one, two = lines
    assert one["step"] == two["step"] > 0 and one["lanczos"] == two["lanczos"] > 0
    for key in ("margin", "limit", "floor"):
        assert two[key] == pytest.approx(one[key], rel=1e-6), key
    assert one["limit"] < setup
