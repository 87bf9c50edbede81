"""The wire format of the variable bus: key expressions and JSON payloads.

Keys (``<c>`` is the community name)::

    auv/<c>/var/<NAME>          one MOOS variable (NAV_DEPTH, DESIRED_HEADING, ...)
    auv/<c>/alive/<app>         liveliness token of a running app
    auv/<c>/clock/tick          lockstep clock ticks with every frame (master -> observers)
    auv/<c>/clock/tick/p<n>     lockstep ticks of the apps of period n ticks (master -> apps)
    auv/<c>/clock/done/<app>    lockstep end-of-tick marker (app -> everyone)
    auv/<c>/clock/ready/<app>   lockstep "configured and registered" (app -> master)

The payload of a variable is one UTF-8 JSON object ``{"v", "k", "t", "src", "aux", "seq"}``
(value, kind ``D``/``S``/``B``, community time in s, posting app, MOOS aux source, the poster's
counter), described with a client example in docs/bus.md ("The wire format"). Outside tools may
post a bare JSON number or string, or an object with only ``v``; the receiver fills in the rest
(time of receipt, source ``?``).
"""

from __future__ import annotations

import base64
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass

PREFIX = "auv"
KINDS = ("D", "S", "B")
KIND_NAMES = {"D": "double", "S": "string", "B": "binary"}
#: Largest accepted string or binary value, in bytes of its text (bigger is rejected).
MAX_VALUE_BYTES = 65536
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_PATTERN_RE = re.compile(r"^[A-Za-z0-9_.\-*]+$")
_COMMUNITY_RE = re.compile(r"^[A-Za-z0-9_\-]+$")
#: A JSON number as Python's ``repr`` of a finite float or an int writes it.
_NUM = rb"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?"


class WireError(ValueError):
    """A payload or name that cannot be accepted; ``reason`` is a short tag for counters."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


@dataclass(slots=True, eq=True)
class Message:
    """One posted variable value.

    Attributes
    ----------
    name: variable name. value: float, str or bytes. kind: ``"D"``, ``"S"`` or ``"B"``.
    time: community time of posting (s). source: posting app. aux: auxiliary source text.
    seq: the poster's message counter (0 for outside tools).
    """

    name: str
    value: float | str | bytes
    kind: str
    time: float
    source: str
    aux: str = ""
    seq: int = 0


def check_name(name: str) -> str:
    """Return ``name`` if it is a valid variable name, else raise :class:`WireError`."""
    if not isinstance(name, str) or not _NAME_RE.match(name) or len(name) > 128:
        raise WireError("name", f"bad variable name {name!r} (letters, digits, _ . -)")
    return name


def check_community(community: str) -> str:
    """Return ``community`` if valid (letters, digits, ``_``, ``-``), else raise ValueError."""
    if not isinstance(community, str) or not _COMMUNITY_RE.match(community):
        raise ValueError(f"bad community name {community!r} (letters, digits, _ and - only)")
    return community


def var_key(community: str, name: str) -> str:
    """Zenoh key of variable ``name`` in ``community``."""
    return f"{PREFIX}/{community}/var/{name}"


def pattern_key(community: str, pattern: str) -> str:
    """Zenoh key expression for a MOOS-style wildcard pattern (``NAV_*``, ``*``).

    ``*`` inside a name becomes Zenoh's ``$*``; a lone ``*`` matches every variable.
    """
    if not isinstance(pattern, str) or not _PATTERN_RE.match(pattern):
        raise WireError("name", f"bad variable pattern {pattern!r}")
    if pattern == "*":
        return f"{PREFIX}/{community}/var/*"
    chunk = re.sub(r"\*+", "$*", pattern)
    return f"{PREFIX}/{community}/var/{chunk}"


def name_from_key(key: str) -> str:
    """The variable name at the end of a ``auv/<c>/var/<NAME>`` key."""
    return key.rsplit("/", 1)[-1]


def kind_of(value: object) -> str:
    """Kind letter of a Python value: float/int -> ``D``, str -> ``S``, bytes -> ``B``."""
    if isinstance(value, bool):
        raise WireError("type", "booleans are not a variable type; post 0/1 or 'true'/'false'")
    if isinstance(value, (int, float)):
        return "D"
    if isinstance(value, str):
        return "S"
    if isinstance(value, (bytes, bytearray, memoryview)):
        return "B"
    raise WireError("type", f"unsupported value type {type(value).__name__}")


_json_str = json.encoder.encode_basestring_ascii


def json_text(text: str) -> str:
    """``text`` as a JSON string literal (quoted, escaped)."""
    return _json_str(text)


def encode_double(v: float, t: float, src_json: str, seq: int) -> bytes:
    """The canonical payload of a finite double without aux (what :func:`encode` gives).

    ``v`` and ``t`` must be finite floats; ``src_json`` is the source as a JSON literal
    (:func:`json_text`).
    """
    return f'{{"v":{v!r},"k":"D","t":{t!r},"src":{src_json},"seq":{seq}}}'.encode()


def encode(msg: Message) -> bytes:
    """Encode ``msg`` as JSON payload bytes (NaN/inf are written as ``NaN``/``Infinity``)."""
    if msg.kind == "D":
        v = float(msg.value)
        if math.isfinite(v) and math.isfinite(msg.time):  # fast path: the common case
            body = encode_double(v, float(msg.time), json_text(msg.source), msg.seq)
            # with aux (a relayed post): the same bytes json.dumps gives, without its cost
            return body[:-1] + b',"aux":%s}' % json_text(msg.aux).encode() if msg.aux else body
    if msg.kind == "B":
        v: object = base64.b64encode(bytes(msg.value)).decode("ascii")
    elif msg.kind == "D":
        v = float(msg.value)
    else:
        v = msg.value
    obj = {"v": v, "k": msg.kind, "t": msg.time, "src": msg.source, "seq": msg.seq}
    if msg.aux:
        obj["aux"] = msg.aux
    return json.dumps(obj, separators=(",", ":")).encode("utf-8")


def decode(name: str, payload: bytes, now: float | Callable[[], float]) -> Message:
    """Decode a payload received on variable ``name``.

    Parameters
    ----------
    name:
        The variable name (from the key).
    payload:
        The raw bytes.
    now:
        Community time (s), or a function returning it, used when the payload has no time.

    Raises
    ------
    WireError
        ``undecodable`` for bad JSON/UTF-8/fields, ``type`` for a value that does not match its
        declared kind, ``size`` for an oversized value.
    """
    if len(payload) > 4 * MAX_VALUE_BYTES:
        raise WireError("size", f"{name}: payload of {len(payload)} bytes")
    try:
        obj = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise WireError("undecodable", f"{name}: {exc}") from None
    return from_obj(name, obj, now)


def from_obj(name: str, obj: object, now: float | Callable[[], float]) -> Message:
    """A :class:`Message` from a decoded JSON value (see :func:`decode`)."""
    if not isinstance(obj, dict):
        obj = {"v": obj}
    if "v" not in obj:
        raise WireError("undecodable", f"{name}: no 'v' field")
    v = obj["v"]
    k = obj.get("k")
    try:
        if k is None:
            k = "S" if isinstance(v, str) else "D"
        if k not in KINDS:
            raise WireError("undecodable", f"{name}: unknown kind {k!r}")
        if k == "D":
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise WireError("type", f"{name}: kind D with a {type(v).__name__} value")
            value: float | str | bytes = float(v)
        elif k == "S":
            if not isinstance(v, str):
                raise WireError("type", f"{name}: kind S with a {type(v).__name__} value")
            value = v
        else:
            if not isinstance(v, str):
                raise WireError("type", f"{name}: kind B needs base64 text")
            value = base64.b64decode(v, validate=True)
        _check_size(name, k, value)
        t = float(obj["t"]) if "t" in obj else float(now() if callable(now) else now)
        if not math.isfinite(t):
            raise WireError("undecodable", f"{name}: non-finite time")
        src = obj.get("src", "?")
        aux = obj.get("aux", "")
        seq = int(obj.get("seq", 0))
        if not isinstance(src, str) or not isinstance(aux, str):
            raise WireError("undecodable", f"{name}: src/aux must be strings")
    except WireError:
        raise
    except (TypeError, ValueError, OverflowError) as exc:
        raise WireError("undecodable", f"{name}: {exc}") from None
    return Message(name, value, k, t, src, aux, seq)


def _check_size(name: str, kind: str, value: float | str | bytes) -> None:
    """Raise the ``size`` error of a string or binary value longer than MAX_VALUE_BYTES."""
    if kind == "S" and len(value) > MAX_VALUE_BYTES:
        raise WireError("size", f"{name}: string of {len(value)} characters")
    if kind == "B" and len(value) > MAX_VALUE_BYTES:
        raise WireError("size", f"{name}: binary of {len(value)} bytes")


def check_carried(msg: Message) -> None:
    """Raise the :class:`WireError` that :func:`decode` raises on the payload :func:`encode`
    makes of ``msg`` (an oversized value, a non-finite time): the check of a carrier that
    passes messages on without encoding them (:mod:`bus.local`). Finite or not, a double's
    value is the receiver's to judge (:meth:`bus.mailbox.Mailbox._admit`)."""
    if msg.kind != "D":
        if 6 * len(msg.value) + 200 > 4 * MAX_VALUE_BYTES:  # the payload may be too long
            n = len(encode(msg))
            if n > 4 * MAX_VALUE_BYTES:
                raise WireError("size", f"{msg.name}: payload of {n} bytes")
        _check_size(msg.name, msg.kind, msg.value)
    if not math.isfinite(msg.time):
        raise WireError("undecodable", f"{msg.name}: non-finite time")


def encode_frame(k: int, lines: list[bytes]) -> bytes:
    """A lockstep frame: the tick number, then one line per post: ``NAME <payload>``.

    ``<payload>`` is the variable's JSON payload (module docstring); a receiver reads the name
    first and decodes only the posts it registered for. The frame is also the app's
    end-of-tick marker.
    """
    return b"\n".join([b"%d" % k, *lines])


def frame_line(msg: Message) -> bytes:
    """One post's line in a frame: its name, a space, its payload."""
    return msg.name.encode() + b" " + encode(msg)


#: Tick numbers that are not ticks: the master's last relay of frames, and its probe of an
#: app's tick subscription before the first tick (the app answers with a ``ready``).
FINAL_RELAY, PROBE = -1, -2


def encode_tick(k: int, t: float, frames: list[tuple[str, bytes]]) -> bytes:
    """A lockstep tick message: a JSON header line, then the relayed frames back to back.

    The header is ``{"k":K,"t":T,"frames":[["app",nbytes],...]}`` (compact JSON).
    """
    sizes = ",".join([f"[{_json_str(a)},{len(f)}]" for a, f in frames])
    head = f'{{"k":{int(k)},"t":{float(t)!r},"frames":[{sizes}]}}\n'.encode()
    return head + b"".join([f for _a, f in frames])


_DECODER = json.JSONDecoder()


def decode_tick(payload: bytes) -> tuple[int, float, list[tuple[str, bytes]]]:
    """(k, t, [(app, frame), ...]) of a tick message (raises :class:`WireError`)."""
    try:
        nl = payload.index(b"\n")
        text = payload[:nl].decode()
        head, end = _DECODER.raw_decode(text)  # json.loads without its per-call overhead
        if end != len(text) and text[end:].strip():
            raise ValueError(f"extra data after the header at {end}")
        k, t = int(head["k"]), float(head["t"])
        frames, pos = [], nl + 1
        for app, n in head["frames"]:
            frames.append((str(app), payload[pos:pos + int(n)]))
            pos += int(n)
    except (ValueError, KeyError, TypeError) as exc:
        raise WireError("undecodable", f"tick: {exc}") from None
    return k, t, frames


def frame_tick(payload: bytes) -> int:
    """The tick number of a frame (cheap: only the first line is read)."""
    nl = payload.find(b"\n")
    return int(payload if nl < 0 else payload[:nl])


#: The exact shape :func:`encode` gives a finite double without aux (the common message).
_CANONICAL_D = re.compile(rb'\{"v":(' + _NUM + rb'),"k":"D","t":(' + _NUM
                          + rb'),"src":"([A-Za-z0-9_.\-]*)","seq":(0|[1-9][0-9]*)\}')


_CANONICAL_BODY = (rb'\{"v":(' + _NUM + rb'),"k":"D","t":(' + _NUM
                   + rb'),"src":"([A-Za-z0-9_.\-]*)","seq":(0|[1-9][0-9]*)\}')


def frame_scanner(patterns: list[str]) -> re.Pattern[bytes]:
    """A regular expression that finds the posts of a frame whose names match ``patterns``.

    ``patterns`` are MOOS-style (``*`` matches any name characters). ``finditer`` over a
    frame yields one match per wanted post, in order, with groups (name, value, time,
    source, seq) for a canonical double (:func:`encode_double`) and the payload in group 6
    for anything else; the lines of other variables are skipped at C speed.
    """
    alts = [b"[A-Za-z0-9_.\\-]*".join(re.escape(part).encode() for part in p.split("*"))
            for p in patterns]
    names = b"|".join(alts) or b"(?!)"
    # each post line follows a newline (the frame starts with its tick number): a literal
    # first character lets the engine jump from line to line
    return re.compile(rb"\n(?=[A-Za-z_])(" + names + rb") (?:" + _CANONICAL_BODY
                      + rb"|([^\n]*))(?=\n|\Z)")


def decode_fast(name: str, payload: bytes, now: float | Callable[[], float]) -> Message:
    """:func:`decode`, with quick paths for well-formed doubles from this package.

    The canonical payload of :func:`encode` (finite double, no aux) is read with one regular
    expression (about twice as fast as ``json.loads``); anything else goes through JSON.
    """
    m = _CANONICAL_D.fullmatch(payload)
    if m is not None:
        return Message(name, float(m[1]), "D", float(m[2]), m[3].decode(), "", int(m[4]))
    if len(payload) > 4 * MAX_VALUE_BYTES:
        return decode(name, payload, now)  # raises the size error
    try:
        obj = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        return decode(name, payload, now)  # raises the undecodable error
    try:
        v = obj["v"]
        if obj["k"] == "D" and type(v) is float and len(obj) == 5:
            t = obj["t"]
            if type(t) is float and math.isfinite(t):
                return Message(name, v, "D", t, obj["src"], "", obj["seq"])
    except Exception:
        pass
    return from_obj(name, obj, now)  # decoded once: the checks of decode on the object
