"""The package's face: scenarios, runs, plans, the controller and its numerics, FMUs. Every
number comes from the Rust crates (esaa._native); this module shapes Python values for them,
checks arrays, shows progress and turns Ctrl-C into a clean stop."""

import json
import os
import threading
from collections import namedtuple
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _native
from ._command import binary
from ._native import BadInput, RunFailed

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None


def _flatten(values, prefix=""):
    """{"plant": {"seed": 3}} -> {"plant.seed": 3}: overrides by their dotted paths."""
    flat = {}
    for key, value in values.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, path + "."))
        else:
            flat[path] = value
    return flat


class Scenario:
    """One run's scenario: plant, reference, controller, selection, duration and step.

    ``Scenario("paper-case4")`` (an embedded paper case), ``Scenario("my.toml")`` (a file),
    ``Scenario(toml_text)``, ``Scenario({"plant": {...}, ...})`` or ``Scenario(name=...,
    plant={...}, ...)``; keywords given with a source change its fields (``Scenario("paper-case4",
    duration=5.0, **{"controller.R": 0.1})``). Validated as ``esaa run`` validates a file: a bad
    value raises :class:`BadInput` naming the field.
    """

    def __init__(self, source=None, /, **fields):
        if isinstance(source, _native.Scenario):
            native = source
        elif isinstance(source, Scenario):
            native = source._native
        elif isinstance(source, dict):
            native = _native.Scenario.from_dict(source)
        elif isinstance(source, os.PathLike):
            native = _native.Scenario.load(os.fspath(source))
        elif isinstance(source, str):
            text = source
            if text in _native.Scenario.paper_cases():
                native = _native.Scenario.paper(text)
            elif "\n" in text or "=" in text:
                native = _native.Scenario.parse(text)
            else:
                native = _native.Scenario.load(text)
        elif source is None:
            native = _native.Scenario.from_dict(fields, "<keywords>")
            fields = {}
        else:
            raise BadInput(f"scenario: a {type(source).__name__} is not a scenario "
                           "(a paper case's name, a file, TOML text or a dict)")
        if fields:
            native = native.replace(_flatten(fields))
        self._native = native

    @classmethod
    def paper(cls, name):
        """An embedded paper case: ``paper-case1`` .. ``paper-case5``."""
        return cls(_native.Scenario.paper(name))

    @classmethod
    def load(cls, path):
        return cls(_native.Scenario.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text, origin="<text>"):
        return cls(_native.Scenario.parse(text, origin))

    @staticmethod
    def paper_cases():
        return list(_native.Scenario.paper_cases())

    def replace(self, **fields):
        """A copy with fields changed (dotted paths, or sections as dicts), validated again."""
        return Scenario(self._native.replace(_flatten(fields)))

    def to_toml(self):
        return self._native.to_toml()

    def to_dict(self):
        if tomllib is None:
            raise RuntimeError("to_dict needs Python 3.11 (tomllib)")
        return tomllib.loads(self.to_toml())

    @property
    def name(self):
        return self._native.name

    @property
    def actuators(self):
        return self._native.actuators

    @property
    def steps(self):
        return self._native.steps

    def __eq__(self, other):
        return isinstance(other, Scenario) and self._native == other._native

    def __repr__(self):
        return repr(self._native)


def _scenario(s):
    return s if isinstance(s, Scenario) else Scenario(s)


def _progress_bar(total, label, enabled):
    try:  # a notebook's widget needs ipywidgets; without it, the terminal's bar, unwarned
        import ipywidgets  # noqa: F401
        from tqdm.auto import tqdm
    except ImportError:
        from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="step", disable=not enabled, leave=False,
                mininterval=0.25)


def watched(work, total_steps, label, progress=True):
    """Runs `work()` on a thread while this one shows the steps done (a notebook's bar or a
    terminal's) and waits; Ctrl-C asks every run to stop, waits for them to end (what they have
    written stays) and raises KeyboardInterrupt."""
    box = {}
    done = threading.Event()

    def target():
        try:
            box["value"] = work()
        except BaseException as e:  # handed to the caller below
            box["error"] = e
        finally:
            done.set()

    # Waits on an Event, not Thread.join: a join that Ctrl-C interrupts can return early ever
    # after (CPython's thread lock), and the run would be abandoned half-written.
    thread = threading.Thread(target=target, name=f"esaa {label}", daemon=True)
    start = _native.steps()
    bar = _progress_bar(total_steps, label, progress)
    thread.start()
    try:
        while not done.wait(0.2):
            bar.n = min(total_steps, _native.steps() - start)
            bar.refresh()
    except KeyboardInterrupt:
        _native.interrupt()
        done.wait()
        _native.resume()
        error = box.get("error")
        if error is not None and not isinstance(error, (RunFailed, KeyboardInterrupt)):
            raise error  # not the interrupt's doing: a defect to see, not to hide
        raise
    finally:
        bar.close()
    if "error" in box:
        raise box["error"]
    return box["value"]


def coupling(in_process=False, connect=None, listen=None, zenoh_config=None, namespace=None,
             tls=None, user=None, password_file=None, controller=None, input_delay=0,
             multicast=False, controller_timeout=None, command_timeout=None):
    """How plant and controller are coupled, as the CLI's options say it: in process, or the
    plant FMU against a controller service (the package's own child without `connect`,
    `listen` or `zenoh_config`; `tls` = (ca, cert, key) PEM paths)."""
    ca = cert = key = None
    if tls is not None:
        try:
            ca, cert, key = (os.fspath(p) for p in tls)
        except (TypeError, ValueError):
            raise BadInput("tls: (ca, cert, key), three PEM paths") from None
    as_list = lambda v: [v] if isinstance(v, str) else list(v or [])  # noqa: E731
    return _native.Coupling(
        str(binary("esaa")), in_process=in_process, input_delay=input_delay,
        connect=as_list(connect), listen=as_list(listen),
        zenoh_config=None if zenoh_config is None else os.fspath(zenoh_config),
        namespace=namespace, multicast=multicast, tls_ca=ca, tls_cert=cert, tls_key=key,
        user=user, password_file=None if password_file is None else os.fspath(password_file),
        controller=controller, controller_timeout=controller_timeout,
        command_timeout=command_timeout)


TRACE_HEAD = ["t", "y", "y_ref", "y_true", "y_hat"]


@dataclass
class Result:
    """A run: its trace (numpy columns t, y, y_ref, y_true, y_hat; u, g, T as steps x n), its
    metrics (metrics.json), its plan (K*, Phase 1's steps, the windows) and, for a run that
    failed partway, the error (the trace then ends there)."""

    scenario: str
    trace: dict
    metrics: dict
    plan: dict
    error: str = None
    out: Path = None
    report: dict = field(default=None, repr=False)

    def frame(self):
        """The trace as a pandas DataFrame with trace.csv's columns."""
        import pandas as pd

        columns = {k: self.trace[k] for k in TRACE_HEAD}
        for prefix, name in [("u", "u"), ("g", "g"), ("T", "T")]:
            block = self.trace[name]
            for i in range(block.shape[1]):
                columns[f"{prefix}{i + 1}"] = block[:, i].astype(np.uint8) if name == "g" else block[:, i]
        return pd.DataFrame(columns)


PLAN_KEYS = ("kstar", "kstar_pinned", "phase1", "sets", "plan_time_s")


def _result(report_json, trace, error, out):
    report = json.loads(report_json)
    plan = {k: report.get(k) for k in PLAN_KEYS}
    metrics = {k: v for k, v in report.items() if k not in PLAN_KEYS and k != "scenario"}
    return Result(report["scenario"], trace, metrics, plan, error,
                  None if out is None else Path(out), report)


def run(scenario, *, out=None, progress=True, **link):
    """Runs a scenario and returns its :class:`Result`.

    Co-simulated by default, as ``esaa run``: the plant FMU stepped here against the package's
    own controller child over Zenoh, or against a controller service given by ``connect=...``
    (and ``tls=(ca, cert, key)``, ``zenoh_config=...``, ...); ``in_process=True`` runs plant and
    controller in this process. With ``out``, the results folder ``esaa run --out`` writes.
    A run that fails partway raises :class:`RunFailed` with the partial result as ``.result``.
    """
    s = _scenario(scenario)
    c = coupling(**link)
    out = None if out is None else os.fspath(out)
    report, trace, error = watched(lambda: _native.run(s._native, c, out), s.steps, s.name,
                                   progress)
    result = _result(report, trace, error, out)
    if error is not None:
        e = RunFailed(f"{s.name}: {error}")
        e.result = result
        raise e
    return result


def paper(*, out=None, progress=True, **link):
    """The paper's five cases, one run each (``esaa paper``): a list of :class:`Result`; with
    ``out``, each case's folder in it and summary.json beside them."""
    results = []
    for name in Scenario.paper_cases():
        folder = None if out is None else Path(out) / name
        results.append(run(name, out=folder, progress=progress, **link))
    if out is not None:
        text = json.dumps([r.report for r in results], indent=2) + "\n"
        partial = Path(out) / ".summary.json.partial"
        partial.write_text(text)
        os.replace(partial, Path(out) / "summary.json")
    return results


def table(results):
    """The paper's table of runs (case, K*, MSEs, temperatures, effort) as text."""
    head = (f"{'case':<12} {'K*':>3} {'MSE est cm2':>12} {'MSE true cm2':>12} {'peak T':>9} "
            f"{'mean T':>9} {'u rms':>8}")
    lines = [head]
    for r in results:
        m = r.metrics
        lines.append(f"{r.scenario:<12} {r.plan['kstar']:>3} {m['mse_est_cm2']:>12.5f} "
                     f"{m['mse_true_cm2']:>12.5f} {m['peak_temperature']:>9.4f} "
                     f"{m['mean_temperature']:>9.4f} {m['u_rms']:>8.4f}")
    return "\n".join(lines)


def plan(scenario):
    """The certified plan a run of `scenario` makes: K*, Phase 1's steps (``phase1``) and the
    windows of Phase 2 (``sets``), made within the planning budget."""
    return json.loads(_native.plan(_scenario(scenario)._native))


def phase1(scenario):
    """Phase 1 as ``esaa phase1 --json`` gives it: K* and the greedy steps."""
    return json.loads(_native.phase1(_scenario(scenario)._native))


def phase2(scenario):
    """Phase 2's windows: which actuators act when (the plan's ``sets``)."""
    return plan(scenario)["sets"]


Command = namedtuple("Command", "u active y_hat y_ref")


class Controller:
    """The controller of a scenario for a loop of your own: planned as a run plans it, then
    ``tick(y)`` for each measurement gives the :class:`Command` (u, active, y_hat, y_ref).
    ``state()`` and ``restore(state)`` save and restore it exactly."""

    def __init__(self, scenario):
        self._native = _native.Controller(_scenario(scenario)._native)
        self.plan = json.loads(self._native.plan)

    def tick(self, y):
        try:
            y = float(y)
        except (TypeError, ValueError):
            raise BadInput(f"y: {y!r} is not a number") from None
        return Command(*self._native.tick(y))

    @property
    def step(self):
        return self._native.step

    def state(self):
        return self._native.state()

    def restore(self, state):
        if not isinstance(state, str):
            raise BadInput(f"state: a {type(state).__name__}, not a state from state()")
        self._native.restore(state)


def _matrix(name, x, rows=None, cols=None):
    """`x` as a C-contiguous float64 matrix, or BadInput naming `name`."""
    try:
        m = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise BadInput(f"{name}: not a matrix of numbers ({e})") from None
    if m.ndim != 2:
        raise BadInput(f"{name}: {m.ndim} dimensions, a matrix has 2")
    if rows is not None and m.shape[0] != rows or cols is not None and m.shape[1] != cols:
        want = f"{rows if rows is not None else '?'} x {cols if cols is not None else '?'}"
        raise BadInput(f"{name}: {m.shape[0]} x {m.shape[1]}, must be {want}")
    if m.size and not np.isfinite(m).all():
        raise BadInput(f"{name}: holds a value that is not finite")
    return np.ascontiguousarray(m)


Care = namedtuple("Care", "X K residual iterations")


def care(A, B, Q, R):
    """The stabilising X of A'X + XA - XBR^-1B'X + Q = 0 (python-control's ``care``), with
    K = R^-1 B'X, the relative residual and the iterations: esaa's verified solver
    (doubling, then the sign function; Newton-Kleinman refinement)."""
    a = _matrix("A", A)
    n = a.shape[0]
    if a.shape[1] != n:
        raise BadInput(f"A: {a.shape[0]} x {a.shape[1]}, must be square")
    b = _matrix("B", B, rows=n)
    q = _matrix("Q", Q, n, n)
    r = _matrix("R", R, b.shape[1], b.shape[1])
    return Care(*_native.care(a, b, q, r))


def tracker(scenario, actuators):
    """The discounted LQ tracker of a scenario's design for a set of actuators (1-based): a
    dict of ``gain`` (u = -K Z), ``p`` (the augmented P), ``cost`` (J*(G)), ``tracking``, the
    CARE's ``residual``, and that CARE as plain matrices ``a``, ``b``, ``q``, ``r`` (what
    :func:`care` or another solver takes; esaa solves it by its structure, faster)."""
    try:
        actuators = [int(i) for i in actuators]
    except (TypeError, ValueError):
        raise BadInput(f"actuators: {actuators!r} is not a list of actuator numbers") from None
    return _native.tracker(_scenario(scenario)._native, actuators)


def kalman(scenario):
    """The Kalman gains of a scenario's estimator at its dt, one row a step until they converge:
    (gains, converged)."""
    return _native.kalman(_scenario(scenario)._native)


def fmu(path, *, actuators=None, controller=False, scenario=None, set=None, identifier=None,
        fmi=2):
    """Writes a Co-Simulation FMU to `path` (as ``esaa fmu``) and returns its GUID: the
    plant's of `actuators` actuators (default 10), or with ``controller=True`` the
    controller's of `scenario` (default paper-case4; ``actuators`` resizes its array), with
    ``set`` the start values of its String parameters; ``fmi=3`` for FMI 3.0 (its arrays as
    arrays), else FMI 2.0."""
    path = os.fspath(path)
    if fmi not in (2, 3) or isinstance(fmi, bool):
        raise BadInput(f"fmi: {fmi!r}; 2 (FMI 2.0) or 3 (FMI 3.0)")
    suffix = "3" if fmi == 3 else ""
    if not controller:
        if scenario is not None or set or identifier is not None:
            raise BadInput("scenario, set and identifier: for controller=True only")
        n = 10 if actuators is None else actuators
        if isinstance(n, bool) or not isinstance(n, int):
            raise BadInput(f"actuators: {n!r} is not a whole number")
        return _native.fmu_plant(path, n, str(binary(f"libesaa_plant{suffix}.so")), fmi)
    s = _scenario("paper-case4" if scenario is None else scenario)
    if actuators is not None:
        s = s.replace(**{"plant.actuators": actuators})
    values = {str(k): str(v) for k, v in (set or {}).items()}
    return _native.fmu_controller(path, s._native, str(binary(f"libesaa_control{suffix}.so")),
                                  values, identifier, fmi)


def cosim(scenario, *, fmu, connect, out, tls=None, namespace="default", command_timeout=1.0,
          progress=True):
    """The Python protocol master (esaa.master, fmpy + eclipse-zenoh): `scenario` stepped on the
    plant FMU `fmu` against a controller service at `connect`; writes out/trace.csv and returns
    the trace as a dict of numpy columns. Needs the ``cosim`` extra."""
    from . import master

    s = _scenario(scenario)
    values = s.to_dict()
    connect = [connect] if isinstance(connect, str) else list(connect)
    bar = _progress_bar(s.steps, s.name, progress)

    def stepped(k):
        if k % 100 == 0 or k == s.steps:
            bar.update(k - bar.n)

    try:
        rows = master.run_scenario(values, s.name, os.fspath(fmu), connect, os.fspath(out),
                                   namespace, command_timeout, tls, stepped)
    finally:
        bar.close()
    table = np.array(rows, dtype=np.float64).reshape(len(rows), -1)
    n = s.actuators
    trace = {k: table[:, i] for i, k in enumerate(TRACE_HEAD)}
    trace["u"] = table[:, 5:5 + n]
    trace["g"] = table[:, 5 + n:5 + 2 * n].astype(bool)
    trace["T"] = table[:, 5 + 2 * n:]
    return trace

