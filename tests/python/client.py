"""A Flotilla mission sent by a client nobody here wrote: the eclipse-zenoh
Python package from PyPI. Sends a mission with `get`, checks the reply,
follows the mission's events until it is completed.

usage: client.py ENDPOINT FLEET "mission text"
Exit 0 when the mission completed; prints what it saw.
"""
import json
import sys
import threading
import time

import zenoh


def main() -> int:
    endpoint, fleet, text = sys.argv[1], sys.argv[2], sys.argv[3]
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("peer"))
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(conf) as session:
        reply_view = None
        deadline = time.time() + 30
        while reply_view is None and time.time() < deadline:
            for reply in session.get(f"flotilla/{fleet}/mission", payload=text.encode(), timeout=5.0):
                if reply.ok is not None:
                    reply_view = json.loads(reply.ok.payload.to_bytes())
                else:
                    print("error reply:", reply.err.payload.to_bytes().decode(errors="replace"))
                    return 2
            if reply_view is None:
                time.sleep(0.2)
        if reply_view is None:
            print("no reply from the gateway")
            return 3
        mission = reply_view["id"]
        print(f"reply: mission {mission}, state {reply_view['state']}, {len(reply_view['tasks'])} tasks")
        for t in reply_view["tasks"]:
            print(f"  task {t['spec']['action']} {t['spec'].get('target')} needs {t['spec']['capability']}")
        assert reply_view["v"] == 1
        assert reply_view["text"] == text
        assert len(reply_view["tasks"]) >= 1

        done = threading.Event()
        events = []

        def on_event(sample):
            ev = json.loads(sample.payload.to_bytes())
            events.append(ev)
            print(f"event {ev['seq']}: {ev['kind']} {ev['state']} {ev['done']}/{ev['total']} {ev['message']}")
            if ev["state"] == "completed":
                done.set()

        session.declare_subscriber(f"flotilla/{fleet}/missions/{mission}/events", on_event)
        # Events are pub/sub: also poll the status in case one was missed.
        deadline = time.time() + 180
        while not done.is_set() and time.time() < deadline:
            done.wait(2.0)
            for reply in session.get(f"flotilla/{fleet}/missions/{mission}", timeout=5.0):
                if reply.ok is not None:
                    view = json.loads(reply.ok.payload.to_bytes())
                    if view["state"] in ("failed", "cancelled"):
                        print("mission ended:", view["state"], view.get("reason"))
                        return 4
                    if view["state"] == "completed" and not done.is_set():
                        print("status says completed")
                        done.set()
        if not done.is_set():
            print("mission not completed in time")
            return 5
        print(f"completed; {len(events)} events seen")
        return 0


if __name__ == "__main__":
    sys.exit(main())
