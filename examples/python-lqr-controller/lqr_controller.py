#!/usr/bin/env python3
"""A controller of your own in Python, on iceoryx2's Python binding alone: the LQR tracking law
U = sat(u_h + Kg r - K1 x) of sections 4.1-4.2, its gains read from the JSON that
`controller design --json` prints, answering the plant over the services of docs/protocol.md.
It does what examples/rust-lqr-controller does. Copy it, replace `command` with your law.

    python3 -m pip install iceoryx2==0.10.0
    controller design --json > design.json
    python3 lqr_controller.py --design design.json --domain quad --priority 200

It opens every service with the settings of wire/protocol.json (generated from the Rust
table, quad_wire::ipc::settings), so it may start before or after the plant; the file's
constants and message layouts are checked against the ctypes structures below at start-up.
A copy elsewhere takes `--protocol PATH/wire/protocol.json`.

Per tick: wait for the state-ready event, take the next state, compute, publish a CommandV1
that answers that tick, notify command-ready. It claims its priority first, and leaves after
the plant's final state or on SIGINT / SIGTERM, saying how many states it answered and how many
were overwritten in its queue before it read them (it fell behind the plant). `--print-layout`
prints the message layouts as JSON (no iceoryx2 needed).
"""

import argparse, ctypes, json, os, re, signal, sys, time

NAME = "python-lqr-controller"
PROTOCOL = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                        "../../wire/protocol.json"))
u8, u64, f64 = ctypes.c_uint8, ctypes.c_uint64, ctypes.c_double


# The messages: the #[repr(C)] structs of wire/src/messages.rs, field for field, `_pad`
# included. At open iceoryx2 compares the payload's type name (`type_name()`, the Rust
# `#[type_name]`), size and alignment (ctypes.sizeof / ctypes.alignment) with the Rust side's.
class Message(ctypes.Structure):
    @classmethod
    def type_name(cls):
        return "quad::" + cls.__name__


class StateV1(Message):
    _fields_ = [("tick", u64), ("sim_time_ns", u64), ("publish_ns", u64), ("plant_id", u64),
                ("x", f64 * 12), ("u_applied", f64 * 4), ("delta", f64 * 4),
                ("applied_command_tick", u64), ("applied_controller_id", u64), ("misses", u64),
                ("events_applied", u64), ("last_event_source", u64), ("last_event_seq", u64),
                ("reference_seq", u64), ("duration_ticks", u64), ("applied_algorithm", u8),
                ("clock", u8), ("flags", u8), ("_pad", u8 * 5)]


class ReferenceV1(Message):
    _fields_ = [("seq", u64), ("tick", u64), ("r", f64 * 4), ("plant_id", u64)]


class CommandV1(Message):
    _fields_ = [("tick", u64), ("u", f64 * 4), ("controller_id", u64),
                ("state_publish_ns", u64), ("receive_ns", u64), ("publish_ns", u64),
                ("compute_ns", u64), ("algorithm", u8), ("priority", u8), ("flags", u8),
                ("_pad", u8 * 5)]


# The priority claim's payload is Rust's u64: iceoryx2 names primitives by
# core::any::type_name ("u64"), and its Python binding names ctypes.c_uint64 "u64" too.
Claim = ctypes.c_uint64


def rust_type(t):
    """The Rust spelling of a ctypes field type: u8, u64, f64, [f64; 12]."""
    if hasattr(t, "_length_"):
        return f"[{rust_type(t._type_)}; {t._length_}]"
    return {u8: "u8", u64: "u64", f64: "f64"}[t]


def layout():
    """{type: {size, align, fields: [[name, type, offset, size], ...]}}, as wire/protocol.json
    writes the Rust layouts."""
    return {t.__name__: {"size": ctypes.sizeof(t), "align": ctypes.alignment(t),
                         "fields": [[n, rust_type(ft), getattr(t, n).offset, getattr(t, n).size]
                                    for n, ft in t._fields_]}
            for t in (StateV1, ReferenceV1, CommandV1)}


def read_protocol(path):
    """wire/protocol.json, checked against the ctypes messages above: every field's name, type,
    offset and size, and each message's size and alignment."""
    try:
        with open(path) as f:
            p = json.load(f)
        messages, services = p["messages"], p["services"]
        p["constants"]["STATE_FINAL"], p["algorithms"]["own"], p["open"]["attempts"]
    except KeyError as e:
        raise SystemExit(f"{NAME}: the protocol file {path} has no {e}")
    except (OSError, ValueError) as e:
        raise SystemExit(f"{NAME}: cannot read the protocol file {path} ({e}); pass "
                         "--protocol with the wire/protocol.json of the plant's sources")
    for name, mine in layout().items():
        if messages.get(name) != mine:
            raise SystemExit(f"{NAME}: {name} in {path} is {messages.get(name)}, the ctypes "
                             f"structure here is {mine}: update the structure")
    return p


def read_design(path):
    """K1 (4x12), Kg (4x4), u_hover and u_max = v_max^2 from `controller design --json`."""
    try:
        with open(path) as f:
            j = json.load(f)
        k1, kg = ([[float(v) for v in row] for row in j[key]] for key in ("K1", "Kg"))
        u_hover, v_max = float(j["u_hover"]), float(j["vehicle"]["v_max"])
    except KeyError as e:
        raise SystemExit(f"{NAME}: the design {path} has no {e}")
    except (OSError, ValueError, TypeError) as e:
        raise SystemExit(f"{NAME}: cannot read the design {path}: {e}")
    if [len(row) for row in k1] != [12] * 4 or [len(row) for row in kg] != [4] * 4:
        raise SystemExit(f"{NAME}: the design {path}: K1 must be 4x12 and Kg 4x4")
    return k1, kg, u_hover, v_max * v_max


def command(design, x, r):
    """U = sat(u_h + Kg r - K1 x), each rotor in [0, v_max^2] (V^2). Sums term by term in index
    order, as nalgebra does (Python 3.12's sum() of floats rounds differently)."""
    k1, kg, u_hover, u_max = design
    u = []
    for i in range(4):
        a = 0.0
        for j in range(4):
            a += kg[i][j] * r[j]
        b = 0.0
        for j in range(12):
            b += k1[i][j] * x[j]
        u.append(min(max(u_hover + (a - b), 0.0), u_max))
    return u


def options():
    class Parser(argparse.ArgumentParser):
        def error(self, message):  # one line and exit 1, not argparse's usage and exit 2
            raise SystemExit(f"{NAME}: {message}")
    def priority(v):
        if not v.isdigit() or not 1 <= int(v) <= 255:
            raise argparse.ArgumentTypeError(f"expected 1-255, got '{v}'")
        return int(v)
    def domain(v):
        if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", v):
            raise argparse.ArgumentTypeError(f"expected 1-64 of A-Z a-z 0-9 _ -, got '{v}'")
        return v
    p = Parser(prog=NAME, description="An LQR controller for the quadrotor co-simulation.")
    p.add_argument("--design", help="the JSON of `controller design --json`")
    p.add_argument("--protocol", default=PROTOCOL,
                   help="the services' settings and the layouts (default: %(default)s)")
    p.add_argument("--domain", type=domain, default="quad")
    p.add_argument("--priority", type=priority, default=1, help="1-255, higher wins")
    p.add_argument("--print-layout", action="store_true", help="print the layouts as JSON")
    o = p.parse_args()
    if not o.print_layout and not o.design:
        p.error("--design FILE is required (write it with `controller design --json`)")
    return o


def open_service(iox2, node, protocol, o, name, payload=None):
    """Opens quad/<domain>/<name> with the pattern and every setting of the protocol file (the
    builder methods are named as the file's settings), retrying races with a peer that creates
    it as the Rust side does; a service that exists with another type or fewer ports, nodes,
    history or buffer fails at once, naming each setting with both values."""
    from iceoryx2.type_name import get_type_name
    spec = protocol["services"][re.sub(r"/\d+$", "/<P>", name)]
    if payload is not None and spec["payload"] != get_type_name(payload):
        raise SystemExit(f"{NAME}: {name} carries {spec['payload']} in {o.protocol}, "
                         f"this client {get_type_name(payload)}: update the client")
    full, retry = f"quad/{o.domain}/{name}", protocol["open"]
    def builder():
        b = node.service_builder(iox2.ServiceName.new(full))
        return getattr(b, spec["pattern"])(*([payload] if payload is not None else []))
    for attempt in range(retry["attempts"]):
        b = builder()
        for setting, value in spec["settings"].items():
            b = getattr(b, setting)(value)
        try:
            return b.open_or_create()
        except (iox2.PublishSubscribeOpenOrCreateError, iox2.EventOpenOrCreateError) as e:
            if "Incompatible" in str(e) or "DoesNotSupport" in str(e):
                raise SystemExit(mismatch(builder, spec, full, o, e))
            if attempt + 1 == retry["attempts"]:
                raise SystemExit(f"{NAME}: cannot open service '{full}': {e}")
            time.sleep(retry["retry_delay_ms"] / 1000)


def mismatch(builder, spec, full, o, e):
    """The error for a service that exists with other settings or types: each setting the
    existing one (opened without stating any, its static configuration read back) offers less
    of, with both values, and what to do; iceoryx2's error where none is found."""
    try:
        have = builder().open().static_config
        short = [f"{k} {getattr(have, k)} (this client needs at least {v})"
                 for k, v in spec["settings"].items() if getattr(have, k) < v]
    except Exception:  # another type, or gone meanwhile: iceoryx2's error says which
        short = []
    if not short:
        return (f"{NAME}: service '{full}' exists with other types or settings than "
                f"{o.protocol} gives ({e}): stop every process on domain {o.domain} and start "
                "again, all built from the sources of that file")
    return (f"{NAME}: service '{full}' exists with other settings than {o.protocol} gives: "
            f"{', '.join(short)}; it was created by a process with other settings (an old build "
            f"or client): stop every process on domain {o.domain} and start again")


def run(o):
    design = read_design(o.design)
    protocol = read_protocol(o.protocol)
    try:
        import iceoryx2 as iox2
    except ImportError:
        raise SystemExit(f"{NAME}: no iceoryx2 module: python3 -m pip install iceoryx2==0.10.0")
    stop = []  # SIGINT / SIGTERM: leave the loop at the next wake-up
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda n, _: stop.append(signal.Signals(n).name))

    # The node quad/<domain>/controller with iceoryx2's built-in defaults (no config file, as
    # the Rust processes); iceoryx2's own signal handling off, ours above. Clean up dead nodes
    # first, so a killed controller's priority claim is free again.
    retry = protocol["open"]
    node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(f"quad/{o.domain}/controller"))
            .config(iox2.config.default()).signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc))
    node.blocking_cleanup_dead_nodes(iox2.Duration.from_millis(retry["dead_node_wait_ms"]))

    def service(name, payload=None):
        return open_service(iox2, node, protocol, o, name, payload)

    # Holding the only publisher of controller/priority/P is the claim; nothing is sent on it.
    try:
        _claim = service(f"controller/priority/{o.priority}", Claim).publisher_builder().create()
    except iox2.PublisherCreateError:
        raise SystemExit(f"{NAME}: priority {o.priority} is taken on domain {o.domain}")
    state = service("state", StateV1).subscriber_builder().create()
    reference = service("reference", ReferenceV1).subscriber_builder().create()
    commands = service("command", CommandV1).publisher_builder().create()
    state_ready = service("state/ready").listener_builder().create()
    command_ready = service("command/ready").notifier_builder().create()
    state_final = protocol["constants"]["STATE_FINAL"]  # the last state: do not answer it
    own = protocol["algorithms"]["own"]  # CommandV1.algorithm: a law of this client's own

    def take(sample, t):
        """A copy of the sample's payload; the sample goes back to the publisher."""
        return t.from_buffer_copy(sample.payload().contents)

    # The references seen, by sequence number (a state names the one in force); seq 0 is the
    # initial zero reference. The 16 newest are kept.
    refs = {0: [0.0] * 4}
    def take_references():
        while (s := reference.receive()) is not None:
            r = take(s, ReferenceV1)
            refs[r.seq] = list(r.r)
            while len(refs) > 16:
                del refs[min(refs)]

    pid = os.getpid()
    print(f"{NAME}: priority {o.priority} on domain {o.domain}, waiting for the plant",
          flush=True)
    # The first state it read, and the states that never reached it after that: a gap in the
    # ticks of the states it read (its queue of states overflowed while it was slower than the
    # plant, e.g. before it first caught up). The states before the first one it read were
    # published before it subscribed, or, with the example started first, overwritten before
    # its first read; it cannot tell which, so it names the first tick and counts only gaps.
    answered, unread, last_unread, first_tick, next_tick = 0, 0, None, None, None
    def ended_with():
        if first_tick is None:
            return "answered 0 states, read none"
        gap = "" if not unread else (f"; {unread} states overwritten before it read them, "
                                     f"the last of tick {last_unread}")
        return f"answered {answered} states from tick {first_tick}{gap}"
    wait = iox2.Duration.from_millis(20)
    while not stop:
        take_references()
        sample = state.receive()
        if sample is None:
            try:
                state_ready.timed_wait(wait)
            except iox2.ListenerWaitError:  # e.g. interrupted by a signal: check `stop`
                pass
            continue
        receive_ns = time.monotonic_ns()
        s = take(sample, StateV1)
        del sample
        if next_tick is not None and s.tick > next_tick:
            unread, last_unread = unread + s.tick - next_tick, s.tick - 1
        first_tick = s.tick if first_tick is None else first_tick
        next_tick = s.tick + 1
        if s.flags & state_final:
            print(f"{NAME}: the run ended at tick {s.tick}; {ended_with()}", flush=True)
            return
        # The reference the state names may still be on its way: wait for it a little, then
        # keep the newest one.
        for _ in range(1000):
            if s.reference_seq in refs:
                break
            time.sleep(50e-6)
            take_references()
        r = refs.get(s.reference_seq, refs[max(refs)])
        u = command(design, list(s.x), r)
        c = CommandV1(tick=s.tick, u=(f64 * 4)(*u), controller_id=pid,
                      state_publish_ns=s.publish_ns, receive_ns=receive_ns,
                      algorithm=own, priority=o.priority, flags=0)
        c.publish_ns = time.monotonic_ns()
        c.compute_ns = time.monotonic_ns() - receive_ns
        commands.send_copy(c)
        try:
            command_ready.notify()  # a wake-up only: the command is out already
        except iox2.NotifierNotifyError:
            pass
        answered += 1
    print(f"{NAME}: {stop[0]}; {ended_with()}", flush=True)


if __name__ == "__main__":
    o = options()
    if o.print_layout:
        print(json.dumps(layout()))
        sys.exit(0)
    try:
        run(o)
    except Exception as e:  # iceoryx2's errors in one line; anything else is a bug: traceback
        if "iceoryx2" not in type(e).__module__:
            raise
        sys.exit(f"{NAME}: {type(e).__name__}: {e}")
