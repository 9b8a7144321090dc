"""A rogue that is not ours: Eclipse Zenoh's own Python API against a running imss room.

Run against `imss node all` (see README.md). With `--certs DIR` (the room's certificates, as
`imss node all --secure --viewer python` writes them) it first opens the room's `python`
viewer, with the room's own certificate, and waits until that viewer receives tracks: the
room is up and serving. Then, while the viewer keeps receiving, two strangers try to read the
tracks: one with no certificate, and, with `--other DIR`, one with camera 0's certificate of
another CA (`imss node certs --out DIR`). Without `--certs` only the stranger with no
certificate tries, over the endpoint as given (plain TCP for an insecure room: the control).

Prints JSON: for each session whether it opened and how many track messages it received.

    python zenoh_rogue.py --endpoint quic/127.0.0.1:17557 --room ward \
        --certs target/peer/certs --other target/peer/other-ca
"""

import argparse
import importlib.metadata
import json
import sys
import time

import zenoh


def config(endpoint, ca=None, cert=None, key=None):
    c = zenoh.Config()
    c.insert_json5("mode", '"client"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("connect/endpoints", json.dumps([endpoint]))
    if ca is not None:
        c.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(ca))
    if cert is not None:
        c.insert_json5("transport/link/tls/connect_certificate", json.dumps(cert))
        c.insert_json5("transport/link/tls/connect_private_key", json.dumps(key))
        c.insert_json5("transport/link/tls/enable_mtls", "true")
    return c


def try_open(c):
    try:
        return zenoh.open(c), None
    except Exception as e:  # zenoh.ZError: refused, or nothing listening
        return None, str(e)


class Listener:
    """A session (or a refused one) subscribed to the room's tracks."""

    def __init__(self, name, session, error, key):
        self.name, self.session, self.error, self.tracks = name, session, error, 0
        self.sub = session.declare_subscriber(key) if session is not None else None

    def poll(self):
        while self.sub is not None:
            sample = self.sub.try_recv()
            if sample is None:
                return
            self.tracks += 1

    def report(self):
        out = {"opened": self.session is not None, "tracks": self.tracks}
        if self.error is not None:
            out["error"] = self.error.splitlines()[0][:200]
        return out

    def close(self):
        if self.session is not None:
            self.session.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--endpoint", required=True)
    ap.add_argument("--room", required=True)
    ap.add_argument("--certs", help="the room's certificates (a secured room)")
    ap.add_argument("--other", help="another CA's certificates")
    ap.add_argument("--viewer", default="python", help="the room's viewer to open first")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the room")
    ap.add_argument("--listen", type=float, default=2.0, help="seconds the strangers listen")
    a = ap.parse_args()
    key = f"imss/{a.room}/tracks"
    deadline = time.monotonic() + a.timeout
    out = {"zenoh": importlib.metadata.version("eclipse-zenoh"), "endpoint": a.endpoint}
    viewer = None
    if a.certs:
        ca = f"{a.certs}/ca.pem"
        name = f"imss.{a.room}.viewer.{a.viewer}"
        c = config(a.endpoint, ca, f"{a.certs}/{name}.pem", f"{a.certs}/{name}.key")
        session, error = None, None
        while session is None and time.monotonic() < deadline:
            session, error = try_open(c)
            if session is None:
                time.sleep(0.2)
        viewer = Listener("viewer", session, error, key)
        while viewer.tracks == 0 and viewer.session is not None and time.monotonic() < deadline:
            viewer.poll()
            time.sleep(0.01)
        strangers = [Listener("no_certificate", *try_open(config(a.endpoint, ca)), key)]
        if a.other:
            cam = f"{a.other}/imss.{a.room}.camera.0"
            c = config(a.endpoint, ca, f"{cam}.pem", f"{cam}.key")
            strangers.append(Listener("other_ca", *try_open(c), key))
    else:
        # The control: the stranger with no certificate tries until the room is up.
        session, error = None, None
        while session is None and time.monotonic() < deadline:
            session, error = try_open(config(a.endpoint))
            if session is None:
                time.sleep(0.2)
        strangers = [Listener("no_certificate", session, error, key)]
        # The room may open its port before it publishes: wait for its first tracks.
        while strangers[0].tracks == 0 and session is not None and time.monotonic() < deadline:
            strangers[0].poll()
            time.sleep(0.01)
    end = time.monotonic() + a.listen
    while time.monotonic() < end:
        for s in strangers + ([viewer] if viewer else []):
            s.poll()
        time.sleep(0.01)
    for s in strangers + ([viewer] if viewer else []):
        out[s.name] = s.report()
        s.close()
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
