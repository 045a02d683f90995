"""A co-simulation master in Python, written from docs/protocol.md: fmpy steps the plant FMU,
eclipse-zenoh carries measurement(k) -> command(k) to the Rust controller peer. It writes the
same trace.csv columns as `esaa run`. Needs the `cosim` extra (fmpy, eclipse-zenoh,
cryptography); `esaa.cosim(...)` is its face in the package.

Usage: python -m esaa.master SCENARIO.toml FMU --connect tcp/127.0.0.1:7447 [--out DIR]
"""

import argparse
import base64
import json
import os
import queue
import secrets
import struct
import sys
import threading
import time

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

import zenoh
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.asymmetric.x25519 import X25519PrivateKey, X25519PublicKey
from cryptography.hazmat.primitives.ciphers.aead import ChaCha20Poly1305
from cryptography.hazmat.primitives.kdf.hkdf import HKDF

from .slave import Slave

VERSION = 4
TO_CONTROLLER, TO_MASTER = 0, 1
FRAME = 0xE4  # the first byte of a sealed frame
BUSY_RETRY = 0.2  # s before a busy controller is asked again (its place in line lasts 1 s)


def header(run, n, flags):
    """A sealed frame's header, as it travels and as its seal authenticates it."""
    return struct.pack(">BBQB", FRAME, flags, n, len(run)) + run.encode()


def frame_encode(run, n, sealed, more=False):
    """A sealed frame without hello (docs/protocol.md, "Sealing")."""
    return header(run, n, 1 if more else 0) + sealed


def frame_decode(payload):
    """(run, n, more, hello or None, ciphertext) of a sealed frame, or None."""
    if len(payload) < 11 or payload[0] != FRAME or payload[1] & ~3:
        return None
    flags, n, length = payload[1], int.from_bytes(payload[2:10], "big"), payload[10]
    run, rest = payload[11:11 + length], payload[11 + length:]
    if len(run) != length:
        return None
    hello = None
    if flags & 2:
        if len(rest) < 2:
            return None
        h = int.from_bytes(rest[:2], "big")
        if len(rest) < 2 + h:
            return None
        try:
            hello = json.loads(rest[2:2 + h])
        except ValueError:
            return None
        rest = rest[2 + h:]
    return run.decode("ascii", "replace"), n, bool(flags & 1), hello, rest


class ControllerGone(Exception):
    pass


def open_session(connect, listen=(), tls=None):
    """A zenoh peer session on explicit endpoints; `tls` (ca, cert, key) PEM paths make tls/
    endpoints mutual TLS (docs/protocol.md, "Securing a deployment")."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    if tls is not None:
        ca, cert, key = (os.fspath(p) for p in tls)
        for name, value in [("root_ca_certificate", ca), ("connect_certificate", cert),
                            ("connect_private_key", key), ("listen_certificate", cert),
                            ("listen_private_key", key)]:
            config.insert_json5(f"transport/link/tls/{name}", json.dumps(value))
        config.insert_json5("transport/link/tls/enable_mtls", "true")
        config.insert_json5("transport/link/tls/verify_name_on_connect", "true")
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    return zenoh.open(config)


def controller_of(key):
    """The controller id of an esaa/<ns>/controller/<cid>/alive key."""
    parts = str(key).split("/")
    return parts[3] if len(parts) == 5 and parts[2] == "controller" and parts[4] == "alive" else None


def transcript(run, cid, master_key, controller_key):
    """What the run key is bound to: the protocol, run, controller and both public keys, each
    preceded by its length in one byte."""
    out = b"esaa/4"
    for part in (run.encode(), cid.encode(), master_key, controller_key):
        out += bytes([len(part)]) + part
    return out


class RunKey:
    """A run's key at the master's end: seals what it sends, opens what the controller sends,
    each message under its counter and direction (docs/protocol.md, "Sealing")."""

    def __init__(self, secret, master_key, controller_key, run, cid):
        shared = secret.exchange(X25519PublicKey.from_public_bytes(controller_key))
        t = transcript(run, cid, master_key, controller_key)
        key = HKDF(algorithm=hashes.SHA256(), length=32, salt=b"esaa/4 run key", info=t).derive(shared)
        self.aead, self.run, self.sent, self.seen, self.partial = ChaCha20Poly1305(key), run, 0, None, b""

    def _nonce_ad(self, direction, n, flags):
        """The nonce, and the associated data: the frame's header as it travels, then the direction."""
        return bytes([direction, 0, 0, 0]) + n.to_bytes(8, "big"), header(self.run, n, flags) + bytes([direction])

    def seal(self, plaintext):
        nonce, ad = self._nonce_ad(TO_CONTROLLER, self.sent, 0)
        frame = frame_encode(self.run, self.sent, self.aead.encrypt(nonce, plaintext, ad))
        self.sent += 1
        return frame

    def open(self, n, more, hello, sealed):
        """The whole message once its last fragment is in; None for what does not open (not the
        controller's, or re-marked), a replay, or a fragment with more to come."""
        if self.seen is not None and n <= self.seen:
            return None
        nonce, ad = self._nonce_ad(TO_MASTER, n, (1 if more else 0) | (2 if hello is not None else 0))
        try:
            plain = self.aead.decrypt(nonce, sealed, ad)
        except Exception:
            return None
        follows = n == (0 if self.seen is None else self.seen + 1)
        self.seen = n
        if self.partial and not follows:
            self.partial = b""
            return None
        self.partial += plain
        if more:
            return None
        whole, self.partial = self.partial, b""
        return whole


class Link:
    """The master's end of one run: one queue fed by the run's subscriber and the watch of the
    controllers' tokens."""

    def __init__(self, session, namespace, run):
        self.session, self.ns, self.run = session, namespace, run
        self.cid = None
        self.secret = self.key = None
        self.events = queue.Queue()
        self.sub = session.declare_subscriber(
            f"esaa/{namespace}/run/{run}/to_master", lambda s: self.events.put(("message", s.payload.to_bytes())))
        self.watch = session.liveliness().declare_subscriber(
            f"esaa/{namespace}/controller/*/alive", lambda s: self.events.put(
                ("alive" if s.kind == zenoh.SampleKind.PUT else "gone", controller_of(s.key_expr))), history=True)
        self.token = session.liveliness().declare_token(f"esaa/{namespace}/run/{run}/master")
        self.pub = session.declare_publisher(f"esaa/{namespace}/run/{run}/to_controller")

    def message(self, **fields):
        return json.dumps({"v": VERSION, "run": self.run, **fields}).encode()

    def send(self, **fields):
        self.pub.put(self.key.seal(self.message(**fields)))

    def _event(self, deadline, silence):
        """The next (kind, payload) event before the deadline; ControllerGone(silence) after it."""
        try:
            return self.events.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            raise ControllerGone(silence) from None

    def claim(self, start, timeout, plan_timeout):
        """Offers the run to controllers as they appear until one answers `ready`; a busy one
        is asked again every BUSY_RETRY s, which keeps this run's turn for its next free place."""
        deadline = time.monotonic() + timeout
        while True:
            kind, cid = self._event(deadline, f"no free controller after {timeout} s")
            if kind != "alive" or cid is None:
                continue
            # A fresh key for each offer; the controller's comes in its first answer.
            self.secret, self.key = X25519PrivateKey.generate(), None
            ours = self.secret.public_key().public_bytes_raw()
            self.session.put(f"esaa/{self.ns}/controller/{cid}/start",
                             self.message(type="start", key=base64.b64encode(ours).decode(), **start))
            try:
                ready = self._answer(cid, ours, plan_timeout)
            except ControllerGone:
                continue
            if ready is not None:
                self.cid = cid
                return ready
            threading.Timer(BUSY_RETRY, self.events.put, args=(("alive", cid),)).start()

    def _answer(self, cid, ours, timeout):
        deadline = time.monotonic() + timeout
        while True:
            kind, payload = self._event(deadline, f"no plan from {cid} within {timeout} s")
            if kind == "gone" and payload == cid:
                raise ControllerGone(f"controller {cid} went away")
            if kind != "message":
                continue
            m = self._decode(payload, cid, ours)
            if m is None:
                continue
            if m["type"] == "ready" and m.get("controller") == cid:
                return m
            if m["type"] == "error":
                if m.get("code") == "busy":
                    return None
                raise RuntimeError(f"the controller refused the run: {m['message'][:200]}")

    def _decode(self, payload, cid=None, ours=None):
        """A message of this run and version that opens under the run's key (agreed from the
        hello of `cid`'s first answer if not yet), or None (ignored, as the protocol says). This
        master holds no CA: it takes an unsigned hello (docs/protocol.md, "Threat model")."""
        if len(payload) > 64 * 1024:
            return None
        frame = frame_decode(payload)
        if frame is None or frame[0] != self.run:
            return None
        _, n, more, hello, sealed = frame
        if self.key is None:
            if cid is None or not isinstance(hello, dict) or hello.get("controller") != cid:
                return None
            try:
                theirs = base64.b64decode(hello.get("key", ""), validate=True)
                key = RunKey(self.secret, ours, theirs, self.run, cid)
            except Exception:
                return None
            plain = key.open(n, more, hello, sealed)
            if plain is None and key.seen is None:
                return None  # did not open: not the controller's; the key is not kept
            self.key = key
        else:
            plain = self.key.open(n, more, hello, sealed)
        if plain is None:
            return None
        try:
            inner = json.loads(plain)
        except ValueError:
            return None
        if not isinstance(inner, dict) or inner.get("v") != VERSION or inner.get("run") != self.run:
            return None
        return inner

    def command(self, step, t, y, timeout):
        """Sends measurement `step` and returns its command; a (sealed) error ends the run."""
        self.send(type="measurement", step=step, t=t, y=y)
        deadline = time.monotonic() + timeout
        while True:
            kind, payload = self._event(deadline, f"no command from the controller within {timeout} s")
            if kind == "gone" and payload == self.cid:
                raise ControllerGone("the controller went away")
            if kind != "message":
                continue
            m = self._decode(payload)
            if m is None:
                continue
            if m["type"] == "error":
                raise RuntimeError(f"the controller stopped the run: {str(m.get('message', ''))[:200]}")
            if m["type"] == "command" and m.get("step") == step:
                return m

    def stop(self):
        self.send(type="stop")


def run(scenario_path, fmu_path, connect, out_dir, namespace="default", command_timeout=1.0,
        tls=None, progress=None):
    """Runs a scenario file's co-simulation of the plant FMU `fmu_path` against a controller
    service reached at `connect`; writes out_dir/trace.csv (the trace so far on a failure, which
    is then raised) and returns the rows. `progress(k)` is called after each step."""
    with open(scenario_path, "rb") as f:
        scenario = tomllib.load(f)
    return run_scenario(scenario, os.path.splitext(os.path.basename(scenario_path))[0], fmu_path,
                        connect, out_dir, namespace, command_timeout, tls, progress)


def run_scenario(scenario, name, fmu_path, connect, out_dir, namespace="default",
                 command_timeout=1.0, tls=None, progress=None):
    """`run` of a scenario given as the dict its TOML file holds (`name` if it has none)."""
    plant = scenario.setdefault("plant", {})
    n = plant.get("actuators", 10)
    dt = scenario.get("dt", 1e-3)
    steps = max(1, round(scenario.get("duration", 30.0) / dt))
    scenario.setdefault("name", name)
    scenario.pop("fmu", None)  # the master's own paths stay here

    slave = Slave(fmu_path, "plant")
    try:
        causality = {name: slave.variables[name].causality for name in plant
                     if name in slave.variables}
        # FMI 3.0's structural parameters of [plant] names (actuators): in configuration mode.
        slave.configure({name: plant[name] for name, c in causality.items()
                         if c == "structuralParameter"})
        slave.initialize(0.0, steps * dt, {name: plant[name] for name, c in causality.items()
                                            if c == "parameter"})
        inputs, outputs = slave.names("u"), ["y", "y_true"] + slave.names("T")
    except BaseException:
        slave.free()
        raise

    selection = scenario.get("selection", {})
    if selection.get("mode") == "thermal":
        # A thermal controller may hold a period's last command for up to one period of real
        # time while its re-solve finishes (docs/thermal.md; Selection::hold in Rust).
        command_timeout += max(1, round(selection.get("reweight_period", 0.1) / dt)) * dt
    session = open_session(connect, tls=tls)
    link = Link(session, namespace, secrets.token_hex(16))
    rows, error = [], None
    try:
        link.claim({"plant": {"actuators": n, "dt": dt, "steps": steps, "model": slave.model},
                    "scenario": scenario}, 20.0, 300.0)
        for k in range(steps):
            t = k * dt
            y, y_true, *temps = slave.get(outputs)
            c = link.command(k, t, y, command_timeout)
            if len(c["u"]) != n or len(c["active"]) != n:
                raise ValueError(f"the command of step {k} has {len(c['u'])} forces for {n} actuators")
            rows.append([t, y, c["y_ref"], y_true, c["y_hat"], *c["u"], *[int(g) for g in c["active"]], *temps])
            slave.set(inputs, c["u"])
            slave.step(t, dt)
            if progress is not None:
                progress(k + 1)
        link.stop()
    except Exception as e:  # the trace so far is written below either way
        error = e
    finally:
        slave.terminate()
        slave.free()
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
        print(f"esaa.master: error: {e} (trace so far in {a.out})", file=sys.stderr)
        return 1
    print(f"esaa.master: {len(rows)} steps, trace in {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
