"""The examples run: the notebook (executed with nbclient) and the
closed loop around a python-control `nlsys` plant."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import ROOT


def test_the_notebook_runs() -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    path = ROOT / "examples" / "python" / "figure7_and_sweep.ipynb"
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    assert "ESO-based PIDSMC: mean |e| =" in text


@pytest.mark.parametrize("flags", [[], ["--f32"]])
def test_the_nlsys_loop_tracks(flags) -> None:
    pytest.importorskip("control")
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/closed_loop_nlsys.py"), "--duration", "4", *flags],
        capture_output=True, text=True, cwd=ROOT, check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "mean |e| =" in out.stdout
