"""The examples for Python users run and say what they claim: the custom loop
recovers from its disturbances, the parameter study prints its table, and the
notebook executes headless (nbclient, a real ipykernel) with both figures."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def _run(script: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=300,
                          cwd=REPO / "tests")  # not the repository root: the scripts find their files themselves


@pytest.mark.parametrize("controller", ["fixed", "adaptive-exact"])
def test_custom_loop_recovers_from_the_shove(controller):
    r = _run(EXAMPLES / "python" / "custom_loop.py", "--controller", controller)
    assert r.returncode == 0, r.stdout + r.stderr
    errors = {m[0]: float(m[1]) for m in re.findall(r"position error (.+?): ([0-9.]+) cm", r.stdout)}
    assert set(errors) == {"before the shove", "after the shove", "at the end"}, r.stdout
    # The shove moves the robot 20 cm; the controller brings it back below 5 cm.
    assert errors["after the shove"] > 10, r.stdout
    assert errors["at the end"] < 5, r.stdout


def test_parameter_study_prints_one_row_per_gain():
    script = EXAMPLES / "python" / "parameter_study.py"
    assert len(script.read_text(encoding="utf-8").splitlines()) <= 10
    r = _run(script)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = re.findall(r"K_y +([0-9.]+) +K_theta +([0-9.]+) +position IAE ([0-9.]+) m s", r.stdout)
    assert [float(k) for k, _, _ in rows] == [5, 15, 55, 150, 400], r.stdout
    iae = [float(x) for _, _, x in rows]
    # Stiffer, critically damped lateral gains track the sinusoid better.
    assert iae[0] > iae[2], r.stdout


def test_notebook_runs_headless_and_shows_both_figures():
    os.environ.setdefault("JUPYTER_PLATFORM_DIRS", "1")  # jupyter_core's own paths, without its migration warning
    import nbformat
    from nbclient import NotebookClient

    path = EXAMPLES / "notebooks" / "paper.ipynb"
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        "paper.ipynb is stored with outputs: clear them before committing"
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.get("data", {})]
    assert len(images) == 2, f"expected the path figure and the summary figure, got {len(images)} images"
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "adaptive-nn" in text and "detuned" in text, text
