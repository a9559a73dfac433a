"""Malformed configurations stop before any job, with a message naming the key and the allowed range."""
import copy
import subprocess
import sys

import pytest
import yaml

from wetbridge.config import ConfigError, load, validate

from conftest import REPO


@pytest.fixture(scope="module")
def default():
    return yaml.safe_load((REPO / "config.yaml").read_text())


def test_default_config_is_valid_and_defaults_are_filled(default):
    cfg = validate(default)
    assert cfg["study"]["results"] == "results"
    assert cfg["analysis"]["geometry"]["n_points"] == default["analysis"]["geometry"]["n_points"]
    minimal = validate({})
    assert minimal["analysis"]["enabled"] is True
    assert minimal["analysis"]["capillary_check"]["n_V"] >= 2


def _set(cfg, dotted, value):
    keys = dotted.split(".")
    node = cfg
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    if value is _DELETE:
        node.pop(keys[-1], None)
    else:
        node[keys[-1]] = value
    return cfg


_DELETE = object()

# (what to change, value, text that must appear in the message)
MALFORMED = [
    ("analysis.geometry.n_points", 1, ["analysis.geometry.n_points", "5 <= value <= 2000"]),
    ("analysis.geometry.n_points", 10.5, ["analysis.geometry.n_points", "integer"]),
    ("analysis.geometry.h0_plus_max", 0.5, ["analysis.geometry.h0_plus_max", "0 < value <= 0.2"]),
    ("analysis.geometry.h0_plus_max", "0.1", ["analysis.geometry.h0_plus_max", "type str", "number"]),
    ("analysis.geometry.R_r", [0.5, 1.5], ["analysis.geometry.R_r[1]", "0 < value <= 1"]),
    ("analysis.geometry.R_r", [], ["analysis.geometry.R_r", "minItems"]),
    ("analysis.products", ["timescales", "lunch"], ["analysis.products[1]", "one of"]),
    ("analysis.capillary_check.V_plus_min", 0.5, ["analysis.capillary_check.V_plus_min", "below V_plus_max"]),
    ("analysis.rupture_work.h0_plus_min", 0.1, ["analysis.rupture_work.h0_plus_min", "below h0_plus_max"]),
    ("analysis.capillary_check.contact_angle_deg", 90, ["contact_angle_deg", "0 <= value <= 60"]),
    ("analysis.enabled", "yes", ["analysis.enabled", "boolean"]),
    ("dem.binary.contact_angle_deg", 90, ["dem.binary.contact_angle_deg", "0 <= value < 90"]),
    ("dem.bed.contact_angle_deg", -5, ["dem.bed.contact_angle_deg", "0 <= value < 90"]),
    ("analysis.geometry.n_pionts", 10, ["analysis.geometry", "unknown key(s) ['n_pionts']", "allowed keys"]),
    ("studdy", {"name": "x"}, ["<top level>", "unknown key(s) ['studdy']"]),
    ("study.name", "my study!", ["study.name", "pattern"]),
    ("study.results", "", ["study.results"]),
    # NaN and infinities pass a JSON-schema range (every comparison with NaN is false): refused first
    ("analysis.geometry.h0_plus_max", float("nan"), ["analysis.geometry.h0_plus_max", "nan is not a finite number"]),
    ("closures.t_start", float("nan"), ["closures.t_start", "not a finite number"]),
    ("dem.bed.dt", float("nan"), ["dem.bed.dt", "not a finite number"]),
    ("dns.run.wall_limit", float("nan"), ["dns.run.wall_limit", "not a finite number"]),
    ("dns.run.wall_limit", float("inf"), ["dns.run.wall_limit", "inf is not a finite number"]),
    ("dem.binary.h0_plus", float("-inf"), ["dem.binary.h0_plus", "not a finite number"]),
    ("analysis.geometry.R_r", [0.5, float("nan")], ["analysis.geometry.R_r[1]", "not a finite number"]),
    # names that become paths or enter an OpenFOAM / LIGGGHTS file: one pattern
    ("dns.cases", [{"name": 'inj */ #include "/etc/passwd" /*'}], ["dns.cases[0].name", "allowed: a name"]),
    ("dns.cases", [{"name": ".."}], ["dns.cases[0].name", "allowed: a name"]),
    ("dns.cases", [{"name": "a..b"}], ["dns.cases[0].name", "no '..'"]),
    ("dns.sweeps", [{"name": "../x", "S": [0.0, 0.01]}], ["dns.sweeps[0].name", "allowed: a name"]),
    ("closures.cases", ["ok", "../dns"], ["closures.cases[1]", "allowed: a name"]),
    ("closures.dns_dir", "../elsewhere", ["closures.dns_dir", "relative folder"]),
    ("stability.dns_dirs", ["dns", "/etc"], ["stability.dns_dirs[1]", "relative folder"]),
    ("convergence.levels", ["dx0.2", "x;y"], ["convergence.levels[1]", "allowed: a name"]),
    ("study.name", "..", ["study.name", "allowed: a name"]),
    # the output folder stays under the working directory
    ("study.results", "../x", ["study.results", "relative folder"]),
    ("study.results", "/tmp/x", ["study.results", "relative folder"]),
    ("study.results", "results/../..", ["study.results", "relative folder"]),
]


@pytest.mark.parametrize("key,value,expected", MALFORMED, ids=[f"{k}={v!r}" for k, v, _ in MALFORMED])
def test_malformed_config_names_key_and_range(default, key, value, expected):
    cfg = _set(copy.deepcopy(default), key, value)
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    msg = str(info.value)
    for text in expected:
        assert text in msg, f"{text!r} not in {msg!r}"


def test_all_problems_are_reported_together(default):
    cfg = _set(copy.deepcopy(default), "analysis.geometry.n_points", 0)
    _set(cfg, "analysis.collisions.Bo", -1.0)
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    assert len(info.value.problems) == 2
    assert "analysis.collisions.Bo" in str(info.value)


def test_yaml_syntax_error_is_reported(tmp_path):
    bad = tmp_path / "c.yaml"
    bad.write_text("analysis: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load(bad)


def test_yaml_syntax_error_names_file_and_line(tmp_path):
    bad = tmp_path / "study.yaml"
    bad.write_text("study:\n  name: x\ndns:\n  enabled: true\n\tcases: []\n")  # a tab on line 5
    with pytest.raises(ConfigError) as info:
        load(bad)
    assert f"{bad}:5:" in str(info.value) and "line 5" in str(info.value)


def test_every_physical_key_of_a_case_is_required(default):
    """A row that leaves h1 out (and dns.defaults without it) is refused, not silently h1 = 0.1."""
    cfg = copy.deepcopy(default)
    del cfg["dns"]["defaults"]["R1"]
    cfg["dns"]["cases"] = [{"name": "no_h1", "R1": 1.0, "h2": 0.1, "S": 0.0},
                           {"name": "full", "R1": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.0}]
    cfg["dns"]["sweeps"] = [{"name": "g", "h1": [0.08, 0.1], "h2": 0.1, "S": 0.0}]  # R1 from nowhere
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    msg = str(info.value)
    assert "dns.cases[0] (no_h1): missing h1;" in msg
    assert "dns.sweeps[0] (g): missing R1;" in msg
    assert "cases[1]" not in msg


# in-schema values whose mesh cannot be built: films far thinner than the cells allow, spheres
# far larger than the unit of length (the grading search once overflowed for them)
HUGE_MESHES = [({"h1": 1e-9, "h2": 1e-9, "S": 0.0}, ["h1", "dx_over_h"]),
               ({"R1": 1e9, "R2": 1e9}, ["R1 = 1e+09", "R2 = 1e+09"])]


@pytest.mark.parametrize("over,keys", HUGE_MESHES, ids=["h1=1e-9", "R=1e9"])
def test_a_mesh_too_large_to_build_is_a_config_problem_naming_the_keys(default, over, keys):
    cfg = copy.deepcopy(default)
    cfg["dns"].pop("sweeps", None)
    cfg["dns"]["cases"] = [{"name": "big", "h1": 0.1, "h2": 0.1, "S": 0.01, **over}]
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    msg = str(info.value)
    assert "dns: case 'big': the mesh would have" in msg and "more than 2,000,000" in msg, msg
    for text in keys:
        assert text in msg, f"{text!r} not in {msg!r}"


def test_first_cell_grading_of_many_cells_sums_to_the_length():
    """2000 cells (2**2000 overflows a float): the geometric series of the returned ratio spans
    the edge; 1e-9 relative: the bisection ends at double round-off of the ratio, amplified
    by n in q**n."""
    from wetbridge.dns.mesh import first_cell_grading

    n, d1, length = 2000, 1e-4, 3.0
    q = first_cell_grading(length, n, d1) ** (1.0 / (n - 1))
    assert d1 * (q**n - 1) / (q - 1) == pytest.approx(length, rel=1e-9)


# bad studies given to snakemake: each stops before any job with a message naming the key
SNAKEMAKE_BAD = [
    ("dns:\n  enabled: true\n  run: {wall_limit: .nan}\n", "dns.run.wall_limit: nan is not a finite number"),
    ("dns:\n  cases: [{name: 'inj */ #include \"/etc/passwd\" /*'}]\n", "dns.cases[0].name: 'inj */"),
    ("study: {name: x, results: ../x}\n", "study.results: '../x' does not match the pattern; allowed: a relative"),
    ("study:\n  name: x\n results: r\n", "study.yaml:3:"),  # a YAML syntax error: file and line
]


@pytest.mark.parametrize("text,expected", SNAKEMAKE_BAD, ids=["nan", "name", "results", "yaml"])
def test_snakemake_stops_bad_study_before_any_job(tmp_path, text, expected):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--config", f"study={path}", "-d", str(tmp_path / "wd"),
         "-s", str(REPO / "Snakefile")], cwd=REPO, capture_output=True, text=True, timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert expected in out, out[-2000:]
    assert "Job stats" not in out and "not valid JSON or YAML" not in out


def test_snakemake_stops_before_any_job(tmp_path, default):
    cfg = _set(copy.deepcopy(default), "analysis.geometry.h0_plus_fixed", 0.9)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    snakemake = [sys.executable, "-m", "snakemake"]
    proc = subprocess.run(
        snakemake + ["-n", "--configfile", str(path), "-d", str(tmp_path / "wd"), "-s", str(REPO / "Snakefile")],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "analysis.geometry.h0_plus_fixed: 0.9 is out of range; allowed: 0 < value <= 0.2" in out
    assert "Job stats" not in out and "rule " not in out.split("invalid configuration")[0][-200:]


def test_exponent_without_sign_reads_as_number_in_files_and_hint_otherwise(tmp_path, default):
    from wetbridge.config import read_yaml

    path = tmp_path / "c.yaml"
    path.write_text("analysis:\n  collisions:\n    Bo: 2e2\n")
    assert read_yaml(path)["analysis"]["collisions"]["Bo"] == 200.0
    assert load(path)["analysis"]["collisions"]["Bo"] == 200.0
    # Snakemake's own YAML 1.1 loader hands "2e2" over as text: the message says what to write
    cfg = _set(copy.deepcopy(default), "analysis.collisions.Bo", "2e2")
    with pytest.raises(ConfigError, match=r"write 1\.0e\+4"):
        validate(cfg)


def test_what_one_stage_needs_of_another_is_a_config_problem(default):
    """Cross-stage checks run with the others, before any job: the closures stage needs DNS cases;
    the convergence stage runs its levels as dns cases and needs the closures fits."""
    cfg = copy.deepcopy(default)
    cfg["dns"] = {"enabled": False}
    with pytest.raises(ConfigError, match="closures.enabled is true but there are no DNS cases"):
        validate(cfg)
    conv = yaml.safe_load((REPO / "workflow/studies/convergence.yaml").read_text())
    validate(conv)
    off = copy.deepcopy(conv)
    off["dns"]["enabled"] = False
    with pytest.raises(ConfigError, match="convergence.enabled is true but dns.enabled is false"):
        validate(off)
    off = copy.deepcopy(conv)
    off["closures"] = {"enabled": False}
    if any(q != "V_b" for q in validate(conv)["convergence"]["quantities"]):
        with pytest.raises(ConfigError, match="come from the closures fits: set closures.enabled: true"):
            validate(off)


def test_validation_needs_no_native_build_and_says_what_a_run_would(default, tmp_path, monkeypatch):
    """A missing build is no configuration problem; build_needs names what a run would need."""
    from wetbridge.config import build_needs

    monkeypatch.setenv("WETBRIDGE_PATCHED_INTERFOAM", str(tmp_path / "no-interFoam"))
    cfg = validate(default)
    needs = build_needs(cfg, build_dir=tmp_path)
    assert len(needs) == 2, needs
    assert needs[0].startswith("dns: cases mono_S0.01_sym, mono_h0.07-0.1_S0, poly_Rr0.65: mesh_type bodyfitted "
                               "needs the patched interFoam") and "no-interFoam not found" in needs[0]
    assert needs[1].startswith("dem, cfddem and sandbox: the runs need") and "libwetbridge_liggghts.so" in needs[1]
    cfg["dns"]["enabled"] = cfg["dem"]["enabled"] = cfg["cfddem"]["enabled"] = cfg["sandbox"]["enabled"] = False
    assert build_needs(cfg, build_dir=tmp_path) == []
