"""examples/python/ensemble_plot.py runs headless and writes a PNG."""

import os
import subprocess
import sys

import pytest

from conftest import ROOT, bin_dir


def test_ensemble_plot_example(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "density.png"
    env = dict(os.environ, GRANULAR_BIN=str(bin_dir()), MPLBACKEND="Agg")
    subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "ensemble_plot.py"),
                    str(out)], check=True, env=env, timeout=120, cwd=tmp_path)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
