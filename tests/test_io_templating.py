"""Atomic result files and stdlib templating."""
import pandas as pd
import pytest

from wetbridge import io
from wetbridge.templating import TemplateError, render_text, render_tree


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.csv"
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash mid-write")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_replaces_whole_file(tmp_path):
    target = tmp_path / "sub" / "t.csv"
    io.write_csv(target, pd.DataFrame({"a": [1, 2]}))
    io.write_csv(target, pd.DataFrame({"b": [3]}))
    assert target.read_text().splitlines() == ["b", "3"]


def test_render_full_precision_and_missing_key(tmp_path):
    assert render_text("x ${v}; $$var", {"v": 0.1 + 0.2}) == "x 0.30000000000000004; $var"
    with pytest.raises(TemplateError, match=r"\$\{missing\}"):
        render_text("a ${missing}", {}, "T")
    src = tmp_path / "src"
    (src / "system").mkdir(parents=True)
    (src / "system" / "controlDict.tmpl").write_text("endTime ${t};\n")
    (src / "constant.txt").write_text("plain $x\n")
    written = render_tree(src, tmp_path / "dst", {"t": 5})
    assert (tmp_path / "dst" / "system" / "controlDict").read_text() == "endTime 5;\n"
    assert (tmp_path / "dst" / "constant.txt").read_text() == "plain $x\n"
    assert len(written) == 2


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_respect_the_umask(tmp_path, umask, mode):
    """Results and case files get 0666 less the umask, as open() gives (mkstemp alone gives 0600):
    under umask 022 group and world can read them."""
    import os
    import stat

    from wetbridge.templating import render_file

    src = tmp_path / "src"
    src.mkdir()
    (src / "d.tmpl").write_text("a ${x}\n")
    (src / "plain").write_text("b\n")
    (src / "poly").mkdir()
    (src / "poly" / "owner").write_text("c\n")
    old = os.umask(umask)
    try:
        out = tmp_path / "out"
        io.write_text(out / "t.txt", "x")
        io.write_json(out / "t.json", {"a": 1})
        io.write_csv(out / "t.csv", pd.DataFrame({"a": [1]}))
        plt = io.pyplot()
        io.save_figure(plt.figure(), out / "f.png")
        render_tree(src, out / "case", {"x": 1})
        render_file(src / "d.tmpl", out / "single", {"x": 2})
        io.copy_tree(src / "poly", out / "case" / "constant" / "polyMesh")
        io.copy_tree(src / "poly", out / "case" / "constant" / "polyMesh")  # onto an existing copy
    finally:
        os.umask(old)
    files = [p for p in out.rglob("*") if p.is_file()]
    assert len(files) == 9
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == mode, p
    assert stat.S_IMODE((out / "case" / "constant" / "polyMesh").stat().st_mode) == 0o777 & ~umask
    assert (out / "case" / "constant" / "polyMesh" / "owner").read_text() == "c\n"
    assert not [p for p in out.rglob(".*")]  # no temporary file or folder left
