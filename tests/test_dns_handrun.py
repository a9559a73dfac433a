"""Every rendered DNS case can be opened in ParaView (<case>.foam) and rerun by hand (Allrun) with
the solver the pipeline chooses for its mesh layout and the OpenFOAM environment."""
from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess

import pytest

from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
from wetbridge.dns.run import time_dirs
from wetbridge.dns.solver import FOAM_ENV, interfoam_binary, make_mesh
from wetbridge.dns.scene import Scene

TINY = dict(mesh_type="cartesian", h1=0.1, h2=0.1, S=0.01, dx_over_h=0.5, domain=2.0, t_end=0.02,
            sample_interval=0.01)


def _solver_line(text):
    m = re.search(r"^SOLVER=(.+)$", text, flags=re.M)
    assert m, "Allrun sets no SOLVER"
    return m.group(1).strip("'\"")


@pytest.mark.parametrize("mesh_type", ["cartesian", "bodyfitted"])
def test_rendered_case_has_foam_file_and_valid_allrun(tmp_path, mesh_type):
    s = Scene(name="hand", **{**TINY, "mesh_type": mesh_type})
    case = render_case(s, tmp_path / "hand")
    assert (case / "hand.foam").is_file()
    allrun = case / "Allrun"
    mode = allrun.stat().st_mode
    assert mode & stat.S_IXUSR, oct(mode)
    text = allrun.read_text()
    assert text.startswith("#!/bin/bash\n")
    subprocess.run(["bash", "-n", str(allrun)], check=True)
    # the same executable the pipeline's run_case chooses (and case.json records)
    assert _solver_line(text) == str(interfoam_binary(mesh_type))
    assert json.loads((case / "case.json").read_text())["solver"]["binary"] == _solver_line(text)
    for k, v in FOAM_ENV.items():
        assert f'export {k}="${{{k}:-{v}}}"' in text


@pytest.mark.openfoam
@pytest.mark.skipif(shutil.which("interFoam") is None, reason="OpenFOAM not installed")
def test_allrun_runs_the_case(tmp_path):
    """Allrun in a clean environment (no WM_PROJECT_DIR) runs the rendered case to t_end."""
    s = Scene(name="hand", **TINY)
    mesh = tmp_path / "mesh"
    render_mesh_case(s, mesh)
    make_mesh(mesh)
    case = render_case(s, tmp_path / "hand")
    initialise_case(s, case, mesh)
    env = {k: v for k, v in os.environ.items() if k not in FOAM_ENV}
    subprocess.run([str(case / "Allrun")], check=True, env=env, cwd=tmp_path, timeout=300)
    t_end = json.loads((case / "case.json").read_text())["solver"]["endTime"]
    # the last written time is t_end (relative 1e-6: OpenFOAM names time directories with 6
    # significant digits of a time accumulated from deltaT steps)
    assert max(time_dirs(case)) == pytest.approx(t_end, rel=1e-6)
    assert "\nEnd\n" in (case / "log.interFoam").read_text()
