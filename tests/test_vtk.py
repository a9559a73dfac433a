"""VTK output through meshio: the DNS interface of each sample and the DEM bed's particles as
.vtu series (.pvd), read back with meshio (names and values against independent numbers)."""
from __future__ import annotations

import math
import shutil

import meshio
import numpy as np
import pandas as pd
import pytest

from wetbridge.scaling import film_to_liquid
from wetbridge.vtkio import WET_BRIDGE_FIELDS, read_series


@pytest.mark.openfoam
@pytest.mark.skipif(shutil.which("interFoam") is None, reason="OpenFOAM not installed")
def test_dns_interface_series_reads_back(tmp_path):
    from wetbridge.dns.outputs import write_outputs
    from wetbridge.dns.run import run_scene
    from wetbridge.dns.scene import Scene

    s = Scene(name="iface", mesh_type="cartesian", h1=0.1, h2=0.1, S=0.01, dx_over_h=0.5, domain=2.0,
              t_end=0.5, sample_interval=0.25)
    case, _, st = run_scene(s, tmp_path)
    assert st["status"] == "ok", st
    out = tmp_path / "out"
    write_outputs(case, out)
    frame = pd.read_csv(out / "bridge.csv")
    series = read_series(out / "interface.pvd")
    assert len(series) == len(frame) >= 2
    dx = 0.5 * 0.1
    for (t, f), t_csv in zip(series, frame["t_plus"]):
        assert t == pytest.approx(t_csv, rel=1e-12)  # both printed with 17 digits
        m = meshio.read(f)
        assert {"region", "h_plus", "r_plus"} <= set(m.point_data)
        reg, h, p = m.point_data["region"], m.point_data["h_plus"], m.points
        assert set(np.unique(reg)) == {0, 1, 2}
        assert np.all(np.isnan(h[reg == 0])) and np.all(np.isfinite(h[reg != 0]))
        np.testing.assert_allclose(m.point_data["r_plus"], p[:, 1], rtol=0, atol=0)
        # film points lie at R + h from their sphere's centre (+-(R + S) on the axis); rounding only
        for num, c in ((1, -(1.0 + 0.01)), (2, 1.0 + 0.01)):
            k = reg == num
            np.testing.assert_allclose(np.hypot(p[k, 0] - c, p[k, 1]), 1.0 + h[k], rtol=1e-12)
            # far from the bridge the film is still the initial one (h+ 0.1) at t+ <= 0.5, to
            # a quarter cell (the interface of the cell-fraction field, interpolated)
            far = k & (np.abs(p[:, 0]) > abs(c) + 0.5)
            assert far.sum() >= 5
            assert np.all(np.abs(h[far] - 0.1) < 0.25 * dx), h[far]
        # the bridge lies between the solids and the outer film surfaces, around the mid-plane
        b = reg == 0
        assert np.all(np.abs(p[b, 0]) < 0.5)
        assert np.all(p[b, 1] > 0) and np.all(p[b, 1] < math.sqrt((1.1) ** 2 - (1.01 - 0.5) ** 2) + dx)


@pytest.mark.liggghts
def test_dem_bed_particles_series_reads_back(tmp_path):
    from wetbridge.dem import extension_available
    from wetbridge.dem.study import bed

    if not extension_available():
        pytest.skip("fix wet/bridge not built")
    h0, dt = 0.05, 1.0e-6
    bed({"n_side": 3, "steps": 200, "vtk_every": 100, "dt": dt, "h0_plus": h0, "model": "C"}, tmp_path)
    series = read_series(tmp_path / "bed_particles.pvd")
    assert [round(t / dt) for t, _ in series] == [0, 100, 200]
    totals = pd.read_csv(tmp_path / "bed_totals.csv").set_index("step")
    meshes = [meshio.read(f) for _, f in series]
    for m in meshes:
        assert set(WET_BRIDGE_FIELDS) <= set(m.point_data) and len(m.points) == 27
        assert not any(k.startswith("f_wb") for k in m.point_data)
    # step 0: every particle carries its film (6.6) and no bridge; the dump prints ~9 significant
    # digits, hence rel 1e-7
    m0 = meshes[0]
    R = m0.point_data["radius"]
    np.testing.assert_allclose(m0.point_data["surface_liquid"], film_to_liquid(h0, R), rtol=1e-7)
    assert np.all(m0.point_data["bridge_liquid"] == 0) and np.all(m0.point_data["bridges"] == 0)
    # last snapshot against the fix's global totals of the same step (thermo, 17 digits)
    m, row = meshes[-1], totals.loc[200]
    assert int(m.point_data["bridges"].sum()) == 2 * int(row["bridges"]) > 0
    assert m.point_data["bridge_liquid"].sum() == pytest.approx(row["bridge_liquid"], rel=1e-7)
    assert m.point_data["surface_liquid"].sum() == pytest.approx(row["surface_liquid"], rel=1e-7)
