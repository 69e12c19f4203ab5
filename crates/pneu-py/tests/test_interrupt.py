"""Ctrl-C and progress reports of the long calls (pneu.tune,
pneu.robustness_map, pneu.commission): SIGINT raises KeyboardInterrupt within 0.2 s, the work
stops and the interpreter stays usable; `progress` gets (done, total) on the
calling thread."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import pytest

import pneu

# The child: announces itself, runs the long call, records the moment it
# catches KeyboardInterrupt (time.monotonic() is one clock for every process
# on Linux and macOS), then makes a second, short call.
CHILD = r"""
import sys, time
import pneu

print("ready", flush=True)
try:
    {long}
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", repr(time.monotonic()), flush=True)
r = {short}
print("second", "ok", flush=True)
"""

CALLS = {
    # SIGINT arrives during the simulated rig's identification (~4 s).
    "commission": ("pneu.commission(iterations=40)",
                   'pneu.tune(rig="harsh", scenarios=["sine-0.25"], iterations=1, params=["k_r"])'),
    "tune": ("pneu.tune(iterations=40)",
             'pneu.tune(rig="harsh", scenarios=["sine-0.25"], iterations=1, params=["k_r"])'),
    # A 20 x 4 grid: the default one (about 1 s on a fast 2-core machine)
    # can finish before the signal is sent.
    "robustness_map": ("pneu.robustness_map([60.0 + 10.0 * i for i in range(20)], [0.5, 1.0, 1.5, 2.0])",
                       'pneu.robustness_map([150.0], [1.0], ["tuned"])'),
}


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
@pytest.mark.parametrize("name", sorted(CALLS))
def test_sigint_raises_keyboard_interrupt_quickly(name):
    long, short = CALLS[name]
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(long=long, short=short)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.0)   # the long call is running (tune takes ~25 s, the map 3.5-7 s)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, f"child failed ({child.returncode}):\n{out}\n{err}"
    lines = out.splitlines()
    caught = [ln for ln in lines if ln.startswith("interrupted")]
    assert caught, f"no KeyboardInterrupt in the child:\n{out}\n{err}"
    delay = float(caught[0].split()[1]) - sent
    assert 0.0 <= delay < 0.2, f"KeyboardInterrupt {delay:.3f} s after SIGINT"
    assert "second ok" in lines, out


def test_progress_callback_on_calling_thread():
    calls = []
    me = threading.get_ident()
    rep = pneu.tune(rig="harsh", scenarios=["sine-0.25"], iterations=3, params=["k_r"],
                    progress=lambda done, total: calls.append((done, total, threading.get_ident())))
    assert calls and calls[0][:2] == (0, 3)
    assert all(t == me for _, _, t in calls)
    dones = [d for d, _, _ in calls]
    assert dones == sorted(dones) and dones[-1] == rep["iterations"]
    assert all(total == 3 for _, total, _ in calls)

    cells = []
    pneu.robustness_map([150.0], [1.0, 2.0], ["tuned"],
                        progress=lambda done, total: cells.append((done, total)))
    assert cells[0] == (0, 2) and cells[-1] == (2, 2)


def test_progress_callback_exception_stops_the_call():
    def boom(done, total):
        raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        pneu.robustness_map([100.0, 150.0], [1.0, 2.0], ["tuned"], progress=boom)
    # Still usable.
    r = pneu.robustness_map([150.0], [1.0], ["tuned"])
    assert bool(r["maps"]["tuned"]["completed"].all())


def test_progress_true_uses_tqdm(capsys):
    pytest.importorskip("tqdm")
    pneu.robustness_map([150.0], [1.0, 2.0], ["tuned"], progress=True)
    err = capsys.readouterr().err
    assert "map" in err and "2/2" in err


def test_progress_true_without_tqdm_writes_lines(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    pneu.robustness_map([150.0], [1.0, 2.0], ["tuned"], progress=True)
    err = capsys.readouterr().err
    assert "map: 2/2" in err


def test_progress_false_and_bad_values():
    pneu.robustness_map([150.0], [1.0], ["tuned"], progress=False)
    with pytest.raises(TypeError, match="progress"):
        pneu.robustness_map([150.0], [1.0], ["tuned"], progress="yes")
