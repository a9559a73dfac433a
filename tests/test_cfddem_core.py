"""fix wetbridge/gas (the periodic CFD-DEM gas phase) with the real LIGGGHTS at small sizes:
the drag kernel against its Python reference (tests/vectors/drag.json), a settling particle
against the force balance of the drag law, fixed homogeneous arrays against Beetstra's F, the
total momentum of gas + particles, 1 against 2 MPI ranks, and restart."""
import ctypes
import json
import math
import shutil

import numpy as np
import pytest
from scipy.optimize import brentq

from wetbridge.cfddem import drag
from wetbridge.dem import runner
from wetbridge.templating import REPO

needs_ext = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")

# Table 6.2
D_P, RHO_P, RHO_G, MU_G, G = 1.45e-4, 1600.0, 2.28, 2.5e-5, 9.81
V_P = math.pi / 6.0 * D_P**3
NVEC = 21

CONTACT = """fix m1 all property/global kn peratomtypepair 1 2.05
fix m2 all property/global kt peratomtypepair 1 0.586
fix m3 all property/global gamman_abs peratomtypepair 1 3.43e-6
fix m4 all property/global gammat_abs peratomtypepair 1 1.7e-6
fix m5 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hooke/stiffness tangential history absolute_damping on
pair_coeff * *
"""


def _script(box, atoms, gas, steps, dt, skin, thermo=100, integrate=True, gravity=True, extra="", head=None):
    thermo_cols = " ".join(f"f_gas[{i}]" for i in range(1, NVEC + 1))
    lines = head or [
        "atom_style granular", "atom_modify map array sort 0 0.0", "boundary p p p", "newton off",
        "communicate single vel yes", "units si",
        f"region box block 0 {box[0]!r} 0 {box[1]!r} 0 {box[2]!r} units box", "create_box 1 box",
        f"neighbor {skin!r} bin", "neigh_modify delay 0", CONTACT, atoms,
        f"set group all diameter {D_P!r} density {RHO_P!r}",
    ]
    lines = list(lines)
    if gravity:
        lines.append(f"fix grav all gravity {G!r} vector 0 0 -1")
    lines.append(f"fix gas all wetbridge/gas {gas}")
    if integrate:
        lines.append("fix integr all nve/sphere")
    lines += [f"timestep {dt!r}", f"thermo_style custom step {thermo_cols}",
              "thermo_modify format float %.17g", f"thermo {thermo}", extra, f"run {steps}"]
    return "\n".join(lines) + "\n"


def _thermo(stdout):
    """all thermo rows (step + the 21 entries of the fix vector) of every run in the log"""
    return np.array(runner.thermo_rows(stdout, NVEC + 1))


def _run(tmp_path, name, text, nprocs=1):
    d = tmp_path / name
    d.mkdir()
    (d / "in.case").write_text(text)
    return _thermo(runner.run_driver("in.case", cwd=d, nprocs=nprocs, log="log.liggghts", timeout=600))


# ---------------------------------------------------------------- drag kernel
def test_drag_stokes_limit_and_normalisation():
    # Stokes drag of an isolated sphere: F(0, 0) = 1, i.e. f = 3 pi mu d |u - v|
    assert drag.beetstra_F(0.0, 0.0) == pytest.approx(1.0, rel=1e-15)
    assert drag.drag_force(0.0, 0.1, D_P, RHO_G, MU_G) == pytest.approx(
        3 * math.pi * MU_G * D_P * 0.1 * drag.beetstra_F(0.0, RHO_G * D_P * 0.1 / MU_G), rel=1e-14)
    # the dense-limit terms: Re -> 0 is continuous (no 0*inf) and F grows with phi and Re
    assert drag.beetstra_F(0.3, 1e-12) == pytest.approx(drag.beetstra_F(0.3, 0.0), rel=1e-9)
    F = drag.beetstra_F(np.array(drag.VECTOR_PHI)[:, None], np.array(drag.VECTOR_RE)[None, :])
    assert np.all(np.diff(F, axis=0) > 0) and np.all(np.diff(F, axis=1) >= 0)


def test_drag_vectors_file_matches_python():
    on_disk = json.loads((REPO / "tests" / "vectors" / "drag.json").read_text())["points"]
    fresh = drag.make_test_vectors()["points"]
    assert [(p["phi"], p["Re"]) for p in on_disk] == [(p["phi"], p["Re"]) for p in fresh]
    # libm/numpy pow may differ in the last bits between machines: 1e-13 relative
    np.testing.assert_allclose([p["F"] for p in fresh], [p["F"] for p in on_disk], rtol=1e-13, atol=0)


@needs_ext
def test_drag_vectors_cxx_kernel():
    runner._libs()
    wb = ctypes.CDLL(str(runner.LIBRARY), mode=ctypes.RTLD_GLOBAL)
    wb.wetbridge_k_beetstra.argtypes = [ctypes.c_double, ctypes.c_double]
    wb.wetbridge_k_beetstra.restype = ctypes.c_double
    pts = json.loads((REPO / "tests" / "vectors" / "drag.json").read_text())["points"]
    cxx = [wb.wetbridge_k_beetstra(p["phi"], p["Re"]) for p in pts]
    # one log and two exp (glibc) against numpy's pow in the vector file: a few ulp, 1e-13 relative
    np.testing.assert_allclose(cxx, [p["F"] for p in pts], rtol=1e-13, atol=0)
    # the fix's batched path (libmvec's vector log/exp, within 4 ulp of glibc's), an odd count so
    # that the padded last lane is exercised, and each point the same in any place of the batch
    dbl = ctypes.POINTER(ctypes.c_double)
    wb.wetbridge_k_beetstra_batch.argtypes = [ctypes.c_int, dbl, dbl, dbl]
    wb.wetbridge_k_beetstra_batch.restype = None
    odd = pts[: len(pts) - 1 + len(pts) % 2]
    for order in (slice(None), slice(None, None, -1)):
        phi = np.ascontiguousarray([p["phi"] for p in odd][order])
        Re = np.ascontiguousarray([p["Re"] for p in odd][order])
        F = np.zeros_like(phi)
        wb.wetbridge_k_beetstra_batch(len(phi), phi.ctypes.data_as(dbl), Re.ctypes.data_as(dbl), F.ctypes.data_as(dbl))
        np.testing.assert_allclose(F, [p["F"] for p in odd][order], rtol=1e-13, atol=0)
        if order == slice(None):
            first = F.copy()
        else:
            np.testing.assert_array_equal(F[::-1], first)


# ---------------------------------------------------------------- settling particle
@needs_ext
def test_single_particle_terminal_velocity(tmp_path):
    """One particle in a 46 mm periodic box (cells 20 d_p, so that the particle's own smeared
    volume and its self-induced gas velocity stay < 0.1 %). In the periodic box the mean pressure
    gradient carries the mixture's weight, so the particle settles under (rho_p - rho_mix) V_p g:
    the expected terminal speed solves K(v) v = (rho_p - rho_mix) V_p g with the Python law."""
    L, n = 0.0464, 16
    phi_box = V_P / L**3
    rho_mix = phi_box * RHO_P + (1 - phi_box) * RHO_G
    v_t = brentq(lambda v: drag.drag_force(phi_box, v, D_P, RHO_G, MU_G) - (RHO_P - rho_mix) * V_P * G, 1e-6, 10.0)
    text = _script((L, L, L), f"create_atoms 1 single {L / 2!r} {L / 2!r} {L / 2!r} units box",
                   f"grid {n} {n} {n} rho_g {RHO_G!r} mu_g {MU_G!r} couple_every 10 gravity 0 0 {-G!r}",
                   steps=40000, dt=1e-5, skin=0.003, thermo=2000)
    rows = _thermo_checked(_run(tmp_path, "settle", text))
    slip = rows[-1][7]
    assert slip == pytest.approx(v_t, rel=0.02)
    # and it has levelled off (the last 0.04 s change it by < 0.2 %)
    assert abs(rows[-1][7] - rows[-3][7]) < 2e-3 * v_t
    print(f"terminal velocity: fix {slip:.6f} m/s, force balance {v_t:.6f} m/s, error {slip / v_t - 1:+.2e}")


def _thermo_checked(rows):
    assert len(rows) >= 3, "no thermo rows of fix wetbridge/gas"
    return rows


# ---------------------------------------------------------------- fixed homogeneous arrays
@needs_ext
@pytest.mark.parametrize("phi, slip_target", [(0.05, 0.5), (0.3, 0.2)])
def test_fixed_array_reproduces_beetstra(tmp_path, phi, slip_target):
    """Frozen particles, 8 per cell at the quarter points (every cell gets the same deposit,
    so the gas field is homogeneous); imposed mean pressure gradient along x, no gravity. In
    steady state the gas momentum balance is eps (-G) = n f_drag, so the measured
    F = eps (-G) / (n 3 pi mu d U) with U = eps <u_g> the measured superficial slip; compared with
    F(phi, Re = rho_g d U / mu_g) of the Python law."""
    n = 4
    h = D_P * (8 * math.pi / 6 / phi) ** (1 / 3)   # cell holding 8 particles at solids fraction phi
    L = n * h
    eps = 1 - phi
    nd = phi / V_P
    K = drag.drag_coefficient(phi, slip_target, D_P, RHO_G, MU_G)
    Gx = float(-nd * K * slip_target / eps)          # gradient that drives slip_target (approximately)
    atoms = f"lattice sc {h / 2!r} origin 0.5 0.5 0.5\ncreate_atoms 1 box"
    text = _script((L, L, L), atoms,
                   f"grid {n} {n} {n} rho_g {RHO_G!r} mu_g {MU_G!r} couple_every 10 pgrad fixed {Gx!r} 0 0 "
                   f"frozen yes init_gas rest", steps=3000, dt=1e-5, skin=1e-4, thermo=500,
                   integrate=False, gravity=False)
    rows = _thermo_checked(_run(tmp_path, f"array{phi}", text))
    last = rows[-1]
    assert last[19] == pytest.approx(phi, rel=1e-12)              # solids fraction on the grid
    ug = last[1]                                                   # mean gas velocity along x
    U = eps * ug
    F_meas = eps * (-Gx) / (nd * 3 * math.pi * MU_G * D_P * U)
    F_law = drag.beetstra_F(phi, RHO_G * D_P * U / MU_G)
    assert F_meas == pytest.approx(F_law, rel=0.01)
    assert abs(rows[-1][1] - rows[-2][1]) < 1e-6 * abs(ug)        # steady
    print(f"phi {phi}: F measured {F_meas:.6f}, Beetstra {F_law:.6f}, error {F_meas / F_law - 1:+.2e}")


# ---------------------------------------------------------------- small bed: momentum, MPI, restart
def _bed(steps, extra="", thermo=100, head=None, gas_extra=""):
    """6 x 24 x 6 cells of Table 6.2's size (0.444 mm), particles on a cubic lattice at phi 0.05
    with deterministic random velocities (same on any number of ranks), gravity, balanced mean
    pressure gradient; dt_p 1e-6, dt_g 1e-5."""
    n = (6, 24, 6)
    h = 0.008 / 18
    box = tuple(k * h for k in n)
    s = D_P * (math.pi / 6 / 0.05) ** (1 / 3)
    atoms = "\n".join([
        f"lattice sc {s!r}", "create_atoms 1 box",
        # pseudo-random velocities from the position (atom ids are numbered per rank by create_atoms,
        # so a function of id would give another initial state on 2 ranks)
        "variable ux atom sin((x*1.1+y*2.3+z*3.7)*1.0e5)*43758.5453",
        "variable uy atom sin((x*2.9+y*1.3+z*0.7)*1.0e5)*43758.5453",
        "variable uz atom sin((x*0.3+y*3.1+z*1.9)*1.0e5)*43758.5453",
        "variable vx0 atom 0.3*(2.0*(v_ux-floor(v_ux))-1.0)", "variable vy0 atom 0.3*(2.0*(v_uy-floor(v_uy))-1.0)",
        "variable vz0 atom 0.3*(2.0*(v_uz-floor(v_uz))-1.0)"])
    vel = "velocity all set v_vx0 v_vy0 v_vz0 units box"
    gas = f"grid {n[0]} {n[1]} {n[2]} rho_g {RHO_G!r} mu_g {MU_G!r} couple_every 10 gravity 0 0 {-G!r} {gas_extra}"
    text = _script(box, atoms, gas, steps, 1e-6, 5e-5, thermo=thermo, extra=extra, head=head)
    # velocities after 'set' (density), before the fixes
    return text.replace("fix grav all gravity", vel + "\nfix grav all gravity", 1) if head is None else text


@needs_ext
def test_total_momentum_stays_zero(tmp_path):
    rows = _thermo_checked(_run(tmp_path, "mom", _bed(3000)))
    P = rows[:, 11:14]
    scale = rows[:, 14]
    assert np.all(scale > 0)
    # the particles fall (mean velocity after 3 ms well above round-off; free fall would give
    # g t = 0.029 m/s, the drag holds it back) ...
    assert rows[-1][6] < -1e-3
    # ... and the gas carries the opposite: round-off accumulated over 300 couplings of a
    # 864-cell grid is ~ n_cells * n_couplings * 1e-16 ~ 3e-11 of the scale; bound 1e-9
    rel = np.abs(P).max(axis=1) / scale
    assert rel.max() < 1e-9, rel.max()
    print(f"max |P_total| / scale over {len(rows)} rows: {rel.max():.2e}")


@needs_ext
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not found")
def test_one_and_two_ranks_agree(tmp_path):
    one = _thermo_checked(_run(tmp_path, "np1", _bed(1000), nprocs=1))
    two = _thermo_checked(_run(tmp_path, "np2", _bed(1000), nprocs=2))
    assert one.shape == two.shape
    # velocities: the deposit sums run in another order on 2 ranks (round-off), which the
    # collisions amplify only slowly over 1 ms: 1e-9 of the velocity scale (0.3 m/s)
    np.testing.assert_allclose(two[:, 1:8], one[:, 1:8], rtol=0, atol=0.3e-9)
    np.testing.assert_allclose(two[:, 8:11], one[:, 8:11], rtol=1e-12)      # mean pressure gradient
    print(f"1 vs 2 ranks: max |dv| {np.abs(two[:, 1:8] - one[:, 1:8]).max():.2e} m/s")


@needs_ext
def test_simd_and_sse2_paths_agree(tmp_path):
    """the particle passes (gather, drag law, deposit, force) 4 doubles per AVX2 operation (simd
    yes, the default where the CPU has AVX2) and 2 per SSE2 operation (simd no): the passes do the
    same per-lane arithmetic, glibc's vector log/exp variants agree within 4 ulp, so round-off
    only: 1e-9 of the velocity scale (0.3 m/s) over 500 steps, as 1 vs 2 ranks"""
    sse2 = _thermo_checked(_run(tmp_path, "sse2", _bed(500, gas_extra="simd no")))
    simd = _thermo_checked(_run(tmp_path, "simd", _bed(500, gas_extra="simd yes")))
    assert sse2.shape == simd.shape
    np.testing.assert_allclose(simd[:, 1:8], sse2[:, 1:8], rtol=0, atol=0.3e-9)
    print(f"simd vs SSE2: max |dv| {np.abs(simd[:, 1:8] - sse2[:, 1:8]).max():.2e} m/s")


@needs_ext
def test_restart_resumes(tmp_path):
    """write_restart at step 500 of a 1000-step run; read_restart + the same fixes + run 500
    gives the same gas and particle averages (the restart reorders nothing in the gas; the
    particles' neighbour lists are rebuilt, so round-off: 1e-9 of the velocity scale)."""
    d = tmp_path / "rs"
    d.mkdir()
    full = _bed(500, extra="").replace("run 500", "run 500\nwrite_restart state.restart\nrun 500")
    (d / "in.full").write_text(full)
    ref = _thermo(runner.run_driver("in.full", cwd=d, log="log.full"))
    head = ["atom_style granular", "atom_modify map array sort 0 0.0", "boundary p p p", "newton off",
            "communicate single vel yes", "units si", "read_restart state.restart", "neighbor 5e-05 bin",
            "neigh_modify delay 0", CONTACT]
    resumed = _bed(500, head=head)
    (d / "in.resume").write_text(resumed)
    res = _thermo(runner.run_driver("in.resume", cwd=d, log="log.resume"))
    ref_tail = ref[ref[:, 0] >= 500]
    ref_tail = ref_tail[np.unique(ref_tail[:, 0], return_index=True)[1]]
    res = res[np.unique(res[:, 0], return_index=True)[1]]
    assert len(res) == len(ref_tail) and np.all(res[:, 0] == ref_tail[:, 0])
    np.testing.assert_allclose(res[:, 1:8], ref_tail[:, 1:8], rtol=0, atol=0.3e-9)
    assert res[-1][17] == ref_tail[-1][17]                                   # couplings counted on


@needs_ext
def test_vtk_gas_field(tmp_path):
    """legacy VTK of the gas field (ParaView's reader; here meshio): one point per cell at the cell
    centres, and its fields agree with the fix's own averages of the same step"""
    meshio = pytest.importorskip("meshio")
    rows = _thermo_checked(_run(tmp_path, "vtk", _bed(100, thermo=50, gas_extra="vtk 50 gas")))
    m = meshio.read(tmp_path / "vtk" / "gas_100.vtk")
    h = 0.008 / 18
    assert m.points.shape == (6 * 24 * 6, 3)
    np.testing.assert_allclose(m.points.min(axis=0), [h / 2] * 3, rtol=1e-9)
    np.testing.assert_allclose(m.points.max(axis=0), [5.5 * h, 23.5 * h, 5.5 * h], rtol=1e-9)
    eps, U = np.ravel(m.point_data["eps"]), m.point_data["U"]
    last = rows[-1]
    # the file holds 10 significant digits: 1e-9
    assert 1 - eps.mean() == pytest.approx(last[19], rel=1e-8)
    np.testing.assert_allclose((eps[:, None] * U).sum(axis=0) / eps.sum(), last[1:4], rtol=0, atol=1e-9)


@needs_ext
def test_c_api_grid_fields(tmp_path):
    """wetbridge_gas_grid / wetbridge_gas_field give the replicated gas grid to Python (zero copy);
    its void fraction agrees with the fix's mean solids fraction (output vector entry 19)"""
    (tmp_path / "in.case").write_text(_bed(20, thermo=10))
    with runner.Liggghts() as lmp:
        lmp.file(tmp_path / "in.case")
        wb, lib = lmp._wb, lmp._lib
        dp = ctypes.POINTER(ctypes.c_double)
        wb.wetbridge_gas_grid.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), dp, dp]
        wb.wetbridge_gas_field.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p]
        wb.wetbridge_gas_field.restype = dp
        n3, lo, h = (ctypes.c_int * 3)(), (ctypes.c_double * 3)(), (ctypes.c_double * 3)()
        assert wb.wetbridge_gas_grid(lmp.ptr, b"gas", n3, lo, h) == 0
        assert wb.wetbridge_gas_grid(lmp.ptr, b"nofix", n3, lo, h) == -1
        assert list(n3) == [6, 24, 6]
        np.testing.assert_allclose(list(h), [0.008 / 18] * 3, rtol=1e-12)
        nc = 6 * 24 * 6
        eps = np.ctypeslib.as_array(wb.wetbridge_gas_field(lmp.ptr, b"gas", b"eps"), shape=(nc,))
        assert not wb.wetbridge_gas_field(lmp.ptr, b"gas", b"nofield")
        p = lib.lammps_extract_fix(lmp.ptr, b"gas", 0, 1, 18, 0)
        phi_mean = ctypes.cast(p, dp)[0]
        assert 1 - eps.mean() == pytest.approx(phi_mean, rel=1e-12)
