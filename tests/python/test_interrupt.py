"""Ctrl-C from Python (SIGINT to an interpreter running esaa, as a terminal or a notebook's
interrupt sends it): a run stops at its next step and raises KeyboardInterrupt, its folder whole
with the trace so far; the interpreter runs on; a sweep stops taking runs and keeps the finished
ones, so the same sweep again resumes."""

import json
import re
import signal
import subprocess
import sys
import threading

RUN = r"""
import sys, esaa
try:
    esaa.run(esaa.Scenario("paper-case4", duration=600.0), in_process=True, out=sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
again = esaa.run(esaa.Scenario("paper-case4", duration=0.5), in_process=True, progress=False)
print("after", again.plan["kstar"], flush=True)
"""

SWEEP = r"""
import sys, esaa
plan = {"base": "paper-case4", "seeds": 10, "axes": {"duration": [100.0]}, "run": {"in_flight": 1}}
try:
    esaa.sweep(plan, sys.argv[1], in_process=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def interrupted(script, out, past):
    """Runs `script` with `out`, sends SIGINT once its progress bar shows more than `past` steps
    done (read from its stderr, no clock involved), and returns its stdout and return code."""
    child = subprocess.Popen([sys.executable, "-c", script, str(out)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    seen = threading.Event()

    def watch():
        text = b""
        while chunk := child.stderr.read1(4096):
            text = (text + chunk)[-4096:]
            done = [int(m) for m in re.findall(rb"\| *(\d+)/\d+ ", text)]
            if done and max(done) > past and not seen.is_set():
                seen.set()
                child.send_signal(signal.SIGINT)

    reader = threading.Thread(target=watch, daemon=True)
    reader.start()
    stdout, _ = child.communicate(timeout=600)
    reader.join(10)
    assert seen.is_set(), "the child's progress never passed the mark"
    return stdout.decode(), child.returncode


def test_ctrl_c_stops_a_run_keeps_its_folder_whole_and_the_interpreter_lives(tmp_path):
    out = tmp_path / "out"
    stdout, code = interrupted(RUN, out, 1000)
    assert code == 0, stdout
    lines = stdout.splitlines()
    assert lines[0] == "interrupted" and lines[1].startswith("after "), stdout
    rows = (out / "trace.csv").read_text().splitlines()
    assert 1000 < len(rows) - 1 < 600_000
    metrics = json.loads((out / "metrics.json").read_text())
    assert "interrupted" in metrics["error"], metrics
    assert (out / "done.json").exists()


def test_ctrl_c_stops_a_sweep_which_then_resumes(tmp_path):
    import esaa

    out = tmp_path / "out"
    stdout, code = interrupted(SWEEP, out, 100_000)  # past the first run's 100 000 steps
    assert code == 0 and "interrupted" in stdout, stdout
    finished = [r for r in (out / "runs").iterdir() if (r / "done.json").exists()]
    assert 1 <= len(finished) < 10
    again = esaa.sweep({"base": "paper-case4", "seeds": 10, "axes": {"duration": [100.0]}}, out,
                       in_process=True, progress=False)
    assert (again.skipped, again.ran, again.failed) == (len(finished), 10 - len(finished), [])
