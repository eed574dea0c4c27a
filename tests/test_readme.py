"""Every Python block of the README runs, as a reader would run them: in order, in one session.

The blocks build on each other (the quick start's ``robot``, ``q`` and
``controller`` serve the later ones), so they share one namespace. They run
in a scratch directory where the README's relative paths resolve: ``urdf/``
is the repository's, and the files a block only names as an example (the
reader's own ``my_rov.urdf.xacro`` and its package under ``~/src``) are
made there, from the bundled work-class ROV.
"""

from __future__ import annotations

import importlib.util
import re
import sys

import pytest
from conftest import REPO, WORKCLASS_URDF

pytest.importorskip("xacro")
BLOCKS = re.findall(r"^```python\n(.*?)^```", (REPO / "README.md").read_text(), flags=re.DOTALL | re.MULTILINE)

#: The reader's own vehicle of "Bring your own vehicle": a xacro file that finds its package and takes an argument.
MY_ROV = """<?xml version="1.0"?>
<robot name="$(arg namespace)" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="namespace" default="rov"/>
  <xacro:include filename="$(find my_rov_description)/urdf/hull.xacro"/>
</robot>
"""


@pytest.fixture
def reader_home(tmp_path, monkeypatch):
    """A scratch directory, as the working directory and as ``~``, holding what the README's blocks read."""
    (tmp_path / "urdf").symlink_to(REPO / "urdf", target_is_directory=True)
    (tmp_path / "my_rov.urdf.xacro").write_text(MY_ROV)
    package = tmp_path / "src" / "my_rov_description" / "urdf"
    package.mkdir(parents=True)
    (package / "hull.xacro").write_text(WORKCLASS_URDF.read_text())
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HOME", str(tmp_path))
    return tmp_path


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 3  # the quick start, the custom controller, a vehicle of one's own


@pytest.mark.filterwarnings("ignore:.*default hydrodynamics from collision geometry:UserWarning")  # as the README says
def test_every_python_block_of_the_readme_runs_in_order(reader_home):
    namespace: dict = {}
    for number, block in enumerate(BLOCKS, start=1):
        try:
            exec(compile(block, f"README.md python block {number}", "exec"), namespace)  # noqa: S102 - as a reader would
        except Exception as exc:
            raise AssertionError(f"README.md python block {number} fails:\n{block}") from exc


def _benchmark(name: str):
    """A script of benchmarks/ as a module (they are scripts, not a package: they import each other, as when run)."""
    if str(REPO / "benchmarks") not in sys.path:
        sys.path.append(str(REPO / "benchmarks"))
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = sys.modules[name] = importlib.util.module_from_spec(spec)  # a dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


def test_the_performance_table_is_the_one_the_script_writes():
    """Its form, not its timings: the block reads back into a record that renders to the same text, with one
    row per figure of bench_figures.py, in its order."""
    table, figures = _benchmark("readme_table"), _benchmark("bench_figures")
    written = table.block((REPO / "README.md").read_text())
    record = table.parse(written)
    assert table.render(record) == written
    assert tuple(f["name"] for f in record["figures"]) == figures.NAMES


def test_a_table_edited_by_hand_out_of_form_is_refused():
    table = _benchmark("readme_table")
    record = {"date": "2026-12-18", "source": "a test", "figures": []}
    row = {"name": "f", "engine": "native", "median": 2.0, "ratio": 1.5, "low": 1.4, "high": 1.6, "note": ""}
    written = table.render({**record, "figures": [row]})
    assert table.parse(written)["figures"] == [row]
    for edited in (written.replace("1.50 |", "1.5 |"), written.replace("native", "fast"), written[:-5]):
        with pytest.raises(ValueError):
            table.parse(edited)
