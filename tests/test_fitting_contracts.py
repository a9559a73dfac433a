"""The contracts the closures stage reads, each written once: the bridge.csv columns and the run
status (wetbridge.contracts) as the DNS rules write them, and the defaults of a config section as
its schema gives them (wetbridge.schema_defaults)."""
import json
import subprocess
import sys

import pandas as pd
import pytest
import yaml

from wetbridge import config, contracts, fitting
from wetbridge.schema_defaults import stage_defaults
from fitting_helpers import meta, synthetic_frame, write_case


def test_run_status_vocabulary_and_legacy_strings():
    """The four statuses read as themselves (case and blanks ignored); the strings older results
    may carry map to ok / failed / running; anything else is not a status."""
    for s in contracts.RUN_STATUSES:
        assert contracts.run_status(f" {s.upper()} ") == s
    assert {k for k, v in contracts.LEGACY_RUN_STATUS.items() if v == "ok"} == {
        "done", "complete", "completed", "finished", "success", "converged", "ruptured"}
    assert contracts.run_status("diverged") == "failed" and contracts.run_status("pending") == "running"
    assert contracts.run_status("stable") is None and contracts.run_status("") is None
    assert contracts.OK_STRINGS == tuple(sorted({"ok"} | {k for k, v in contracts.LEGACY_RUN_STATUS.items() if v == "ok"}))


@pytest.mark.parametrize("status, usable", [("ok", True), ("Completed", True), ("ruptured", True), ("running", False),
                                            ("interrupted", False), ("failed", False), ("crashed", False), ("what", False)])
def test_fitting_reads_only_finished_runs(tmp_path, status, usable):
    d = write_case(tmp_path, "c", synthetic_frame(0.07, 0.1, 0.25, 0.49, 0.38, 0.025, t_end=20.0), meta(0.07, 0.1, 0.0, status=status))
    if usable:
        assert fitting.read_case(d).name == "c"
    else:
        with pytest.raises(fitting.CaseSkipped, match=f"status {status!r}"):
            fitting.read_case(d)


def test_failed_dns_case_files_meet_the_fitting_contract(repo, tmp_path):
    """scripts/dns_finish.py on a case without run_status.json writes the failed form (empty
    bridge.csv with the contract's columns, status.json failed); the fitting skips it with the reason."""
    case, out = tmp_path / "run" / "x", tmp_path / "dns" / "x"
    case.mkdir(parents=True)
    r = subprocess.run([sys.executable, str(repo / "scripts" / "dns_finish.py"), str(case), str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert list(pd.read_csv(out / "bridge.csv").columns) == list(fitting.REQUIRED_COLUMNS) + ["rupture"] == contracts.BRIDGE_FILE_COLUMNS
    assert json.loads((out / "status.json").read_text())["status"] == contracts.RUN_FAILED
    with pytest.raises(fitting.CaseSkipped, match="run_status.json unreadable"):
        fitting.read_case(out)


@pytest.mark.parametrize("section, path, drop", [
    ("closures", (), ("enabled", "cases", "dns_dir")), ("stability", (), ("enabled", "dns_dirs")), ("convergence", (), ()),
    ("analysis", ("geometry",), ()), ("analysis", ("rupture_work",), ()), ("analysis", ("collisions",), ()),
    ("analysis", ("capillary_check",), ()), ("dem", ("binary",), ()), ("dem", ("bed",), ())])
def test_stage_defaults_are_what_config_validation_fills(section, path, drop):
    """An empty study validated (the workflow's path) carries the same defaults as stage_defaults."""
    filled = config.validate({}, stage_checks=False)[section]
    for key in path:
        filled = filled[key]
    assert stage_defaults(section, *path, drop=drop) == {k: v for k, v in filled.items() if k not in drop}


def test_stage_defaults_follow_a_ref_and_name_a_missing_key(repo):
    """cfddem.defaults is a $ref to $defs/cfddem_run: its steady block has a default for every key
    (read here from the schema file directly); an unknown key names the path."""
    raw = yaml.safe_load((repo / "workflow" / "schemas" / "cfddem.schema.yaml").read_text())
    steady = raw["$defs"]["cfddem_run"]["properties"]["steady"]["properties"]
    got = stage_defaults("cfddem", "defaults", "steady")
    assert got == {k: v["default"] for k, v in steady.items()}
    got["tol"] = -1.0  # a copy: the next caller gets the schema's value
    assert stage_defaults("cfddem", "defaults", "steady")["tol"] == steady["tol"]["default"]
    with pytest.raises(KeyError, match="cfddem.defaults.nope"):
        stage_defaults("cfddem", "defaults", "nope")
