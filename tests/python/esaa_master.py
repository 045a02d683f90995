"""A co-simulation master in Python, written from docs/protocol.md: fmpy steps the plant FMU,
eclipse-zenoh carries measurement(k) -> command(k) to the Rust controller peer. It writes the
same trace.csv columns as `esaa run`.

Usage: python esaa_master.py SCENARIO.toml FMU --connect tcp/127.0.0.1:7447 [--out DIR]
"""

import argparse
import json
import os
import queue
import sys
import time
import tomllib

import fmpy
import zenoh
from fmpy.fmi2 import FMU2Slave

VERSION = 1
# The scenario's [plant] keys the esaa FMU has as parameters of the same name.
INTEGER_PARAMETERS = {"seed"}
BOOLEAN_PARAMETERS = {"noise"}


class ControllerGone(Exception):
    pass


def open_session(connect, listen=()):
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    return zenoh.open(config)


class Link:
    """The master's end: one queue fed by the message subscriber and the liveliness watch."""

    def __init__(self, session, namespace, run):
        self.run = run
        self.events = queue.Queue()
        self.pub = session.declare_publisher(f"esaa/{namespace}/to_controller")
        self.sub = session.declare_subscriber(
            f"esaa/{namespace}/to_master", lambda s: self.events.put(("message", s.payload.to_bytes())))
        self.watch = session.liveliness().declare_subscriber(
            f"esaa/{namespace}/alive/controller", lambda s: self.events.put(
                ("alive" if s.kind == zenoh.SampleKind.PUT else "gone", None)), history=True)
        self.token = session.liveliness().declare_token(f"esaa/{namespace}/alive/master/{run}")

    def send(self, message):
        self.pub.put(json.dumps({"v": VERSION, "run": self.run, **message}).encode())

    def _event(self, deadline, silence):
        """The next (kind, payload) event before the deadline; ControllerGone(silence) after it."""
        try:
            return self.events.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            raise ControllerGone(silence) from None

    def wait_for_controller(self, timeout):
        deadline = time.monotonic() + timeout
        while self._event(deadline, f"no controller after {timeout} s")[0] != "alive":
            pass

    def receive(self, timeout, what):
        """The next message of this run, decoded and checked."""
        deadline = time.monotonic() + timeout
        while True:
            kind, payload = self._event(deadline, f"no {what} from the controller within {timeout} s")
            if kind == "gone":
                raise ControllerGone("the controller went away")
            if kind != "message":
                continue
            m = json.loads(payload)
            if m.get("v") != VERSION:
                raise ValueError(f"protocol version {m.get('v')} received, this master speaks {VERSION}")
            if m.get("run") != self.run:
                continue
            if m["type"] == "error":
                raise RuntimeError(f"the controller stopped the run: {m['message']}")
            return m


def run(scenario_path, fmu_path, connect, out_dir, namespace="default", command_timeout=1.0):
    with open(scenario_path, "rb") as f:
        scenario = tomllib.load(f)
    plant = scenario.setdefault("plant", {})
    n = plant.get("actuators", 10)
    dt = scenario.get("dt", 1e-3)
    steps = max(1, round(scenario.get("duration", 30.0) / dt))
    scenario.setdefault("name", os.path.splitext(os.path.basename(scenario_path))[0])

    md = fmpy.read_model_description(fmu_path)
    vr = {v.name: v for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu_path),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, stopTime=steps * dt)
    slave.enterInitializationMode()
    for name, value in plant.items():
        v = vr.get(name)
        if v is None or v.causality != "parameter":
            continue
        if name in BOOLEAN_PARAMETERS:
            slave.setBoolean([v.valueReference], [bool(value)])
        elif name in INTEGER_PARAMETERS:
            slave.setInteger([v.valueReference], [int(value)])
        else:
            slave.setReal([v.valueReference], [float(value)])
    slave.exitInitializationMode()
    u_refs = [vr[f"u[{i}]"].valueReference for i in range(1, n + 1)]
    out_refs = [vr["y"].valueReference, vr["y_true"].valueReference] + [vr[f"T[{i}]"].valueReference for i in range(1, n + 1)]

    session = open_session(connect)
    run_id = f"py-{os.getpid()}-{time.time_ns():x}"
    link = Link(session, namespace, run_id)
    rows, error = [], None
    try:
        link.wait_for_controller(20.0)
        link.send({"type": "start", "plant": {"actuators": n, "dt": dt, "steps": steps, "model": md.modelName},
                   "scenario": scenario})
        link.receive(300.0, "plan")
        for k in range(steps):
            t = k * dt
            y, y_true, *temps = slave.getReal(out_refs)
            link.send({"type": "measurement", "step": k, "t": t, "y": y})
            c = link.receive(command_timeout, "command")
            if c["type"] != "command" or c["step"] != k or len(c["u"]) != n:
                raise ValueError(f"expected the command of step {k}, got {c}")
            rows.append([t, y, c["y_ref"], y_true, c["y_hat"], *c["u"], *[int(g) for g in c["active"]], *temps])
            slave.setReal(u_refs, c["u"])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        link.send({"type": "stop"})
    except Exception as e:  # the trace so far is written below either way
        error = e
    finally:
        slave.terminate()
        slave.freeInstance()
        session.close()
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "trace.csv"), "w") as f:
        f.write(",".join(["t", "y", "y_ref", "y_true", "y_hat"] + [f"u{i}" for i in range(1, n + 1)]
                         + [f"g{i}" for i in range(1, n + 1)] + [f"T{i}" for i in range(1, n + 1)]) + "\n")
        for r in rows:
            f.write(",".join(repr(v) for v in r) + "\n")
    if error is not None:
        raise error
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("fmu")
    p.add_argument("--connect", action="append", required=True)
    p.add_argument("--namespace", default="default")
    p.add_argument("--out", default="results/python-master")
    a = p.parse_args()
    try:
        rows = run(a.scenario, a.fmu, a.connect, a.out, a.namespace)
    except Exception as e:
        print(f"esaa_master: error: {e} (trace so far in {a.out})", file=sys.stderr)
        return 1
    print(f"esaa_master: {len(rows)} steps, trace in {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
