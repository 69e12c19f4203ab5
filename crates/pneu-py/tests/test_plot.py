"""pneu.plot and `python -m pneu reproduce --plots DIR`."""

from __future__ import annotations

import struct
import subprocess
import sys

import pytest

import pneu

EXPECTED = {
    "fig04_sine-0.25_errors.png",
    "fig05_sine-0.25_estimates.png",
    "fig06_sine-0.5_errors.png",
    "fig07_sine-0.5_estimates.png",
    "fig08_smooth-step_step.png",
    "fig09_multisine_errors.png",
    "fig10_multisine_estimates.png",
    "fig11_disturbance_sigma.png",
}


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def test_reproduce_command_writes_every_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = subprocess.run(
        [sys.executable, "-m", "pneu", "reproduce", "--plots", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "sine-0.25" in out.stdout and "paper (exp.)" in out.stdout
    files = {p.name for p in tmp_path.iterdir()}
    assert files == EXPECTED
    for name in EXPECTED:
        path = tmp_path / name
        size = path.stat().st_size
        w, h = png_size(path)
        assert 20_000 < size < 2_000_000, (name, size)
        assert 600 <= w <= 2000 and 400 <= h <= 2000, (name, w, h)


def test_plot_functions(tmp_path):
    pytest.importorskip("matplotlib")
    from pneu import plot

    r = pneu.simulate("smooth-step", duration=6.0)
    for fig in (plot.tracking_errors(r), plot.parameter_estimates(r), plot.step_response(r),
                plot.synchronization_error(r), plot.paper_figure(8, r)):
        fig.savefig(tmp_path / "x.png")
        assert (tmp_path / "x.png").stat().st_size > 10_000
    pid = pneu.simulate("smooth-step", controller="pid", duration=6.0)
    plot.compare([r, pid]).savefig(tmp_path / "c.png")
    with pytest.raises(ValueError, match="no parameter estimates"):
        plot.parameter_estimates(pid)
    with pytest.raises(ValueError, match="Fig. 4 shows scenario 'sine-0.25'"):
        plot.paper_figure(4, r)
    with pytest.raises(ValueError, match="no such figure"):
        plot.paper_figure(3)
    written = plot.reproduce(tmp_path / "cmp", compare_controllers=["diarc", "pid"], dpi=60)
    assert "compare_sine-0.25.png" in written and len(written) == 8 + 5


def test_clear_error_without_matplotlib(monkeypatch):
    import importlib

    for mod in list(sys.modules):
        if mod == "matplotlib" or mod.startswith("matplotlib.") or mod == "pneu.plot":
            monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    plot = importlib.import_module("pneu.plot")  # importing needs no matplotlib
    r = pneu.simulate("sine-0.25", duration=0.2, settle=0.0)
    with pytest.raises(ImportError, match=r"pip install 'pneu\[plot\]'"):
        plot.tracking_errors(r)
