"""Parameter files read as rcl reads them.

Expected values come from ``get_value()`` / ``parse_value()`` / ``parse_file_events()`` in
``rcl_yaml_param_parser/src/parse.c`` of ros2/rcl 9.2.0 (the line numbers below; the 9.2.8
library installed here reports its errors at the same lines). Two independent oracles back
the table: the C library's own ``strtoll``/``strtod``, which parse.c calls, through ctypes,
and a real rclpy process reading the same file with ``--params-file``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rz_model.config import build_group, load_parameters, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams
from rz_model.parameters.param_yaml import dump_parameter_yaml, load_parameter_yaml, ros_scalar

pytestmark = pytest.mark.offline

HERE = Path(__file__).parent
INF, NAN = float("inf"), float("nan")

# (YAML value text, the value rcl gives it, where in parse.c)
CASES = [
    ("5e-05", 5e-05, "198: strtod"),  # PyYAML (YAML 1.1) reads a string here
    ("1e3", 1000.0, "198: strtod"),
    (".5", 0.5, "198: strtod"),
    ("-.5", -0.5, "198: strtod"),
    ("1.", 1.0, "198: strtod"),
    ("+1", 1, "154: strtoll"),
    ("-7", -7, "154: strtoll"),
    ("0", 0, "154: strtoll"),
    ("0x10", 16, "154: strtoll base 0, hexadecimal"),
    ("010", 8, "154: strtoll base 0, a leading 0 is octal"),
    ("08", 8.0, "154: strtoll stops at 8; 198: strtod takes it"),
    ("9223372036854775807", 2**63 - 1, "154: strtoll, INT64_MAX"),
    ("9223372036854775808", 9.223372036854776e18, "154: strtoll ERANGE; 198: strtod"),
    ("1_000", "1_000", "154/198: neither consumes '_'; 217: a string"),
    ("1e400", "1e400", "198: strtod ERANGE (overflow); 217: a string"),
    ("1e-400", "1e-400", "198: strtod ERANGE (underflow); 217: a string"),
    ("0x1.8p1", 3.0, "198: strtod, hexadecimal floating constant"),
    (".inf", INF, "177-193: special form"),
    ("+.inf", INF, "177-193: special form"),
    ("-.inf", -INF, "177-196: special form, negated"),
    (".NaN", NAN, "177-193: special form"),
    ("inf", INF, "198: strtod reads INF"),
    ("Infinity", INF, "198: strtod reads INFINITY"),
    ("nan", NAN, "198: strtod reads NAN"),
    (".Nan", ".Nan", "not a listed form, strtod stops at '.'; 217: a string"),
    ("true", True, "106-125"), ("True", True, "106-125"), ("TRUE", True, "106-125"),
    ("yes", True, "106-125"), ("on", True, "106-125"), ("y", True, "106-125"), ("Y", True, "106-125"),
    ("false", False, "127-146"), ("False", False, "127-146"), ("no", False, "127-146"),
    ("off", False, "127-146"), ("n", False, "127-146"), ("N", False, "127-146"),
    ("tRUE", "tRUE", "not a listed word; 217: a string"),
    ("'5e-05'", "5e-05", "150-151, 171-172: quoted scalars skip the number checks"),
    ('"1"', "1", "150-151: quoted"),
    ("'true'", "true", "103-104: quoted skips the bool check"),
    ("''", "", "254-256: an empty quoted value is allowed"),
    ("!!str 5", "5", "97: the !!str tag"),
    ("!!float 5", 5, "other tags are not looked at: 154 strtoll"),
    ("~", "~", "no null in rcl; 217: a string"),
    ("null", "null", "217: a string"),
    ("norfolk_sandy_loam", "norfolk_sandy_loam", "217: a string"),
    (">-\n      5", 5, "a folded block scalar is not quoted: 154 strtoll"),
    ("|\n      5", "5\n", "a literal block keeps its newline, which strtoll/strtod leave: 217"),
]
ARRAYS = [
    ("[1, 2]", [1, 2], "325-360: integer array"),
    ("[1.5, 2e-3]", [1.5, 0.002], "366-401: double array"),
    ("[yes, off, True]", [True, False, True], "284-319: bool array"),
    ("['5e-05', x]", ["5e-05", "x"], "407-442: string array"),
    ("[.inf, -.inf, 5e-05]", [INF, -INF, 5e-05], "366-401"),
]
ERRORS = [
    ("[1, 2.5]", "Sequence should be of same type", "389-393"),
    ("[true, 1]", "Sequence should be of same type", "348-352"),
    ("[[1], [2]]", "scalars only", "833-838 (a nested sequence breaks the key/value toggle)"),
    ("", "No value", "254-259"),
    ("&a 5\n    b: *a", "aliases", "892-896: Will not support aliasing"),
]


def same(a: object, b: object) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b


def document(entries: list[tuple[str, str]]) -> str:
    return "/**:\n  ros__parameters:\n" + "".join(f"    {name}: {text}\n" for name, text in entries)


@pytest.mark.parametrize(("text", "expected", "where"), CASES + ARRAYS, ids=[c[0] for c in CASES + ARRAYS])
def test_value_typed_as_rcl_types_it(text: str, expected: object, where: str) -> None:
    value = load_parameter_yaml(document([("v", text)]))["/**"]["ros__parameters"]["v"]
    assert same(value, expected), (text, value, where)


@pytest.mark.parametrize(("text", "message", "where"), ERRORS, ids=[c[0] or "empty" for c in ERRORS])
def test_what_rcl_refuses_is_refused(text: str, message: str, where: str) -> None:
    with pytest.raises(ParameterError, match=message):
        load_parameter_yaml(document([("v", text)]), "p.yaml")


def test_keys_are_their_text() -> None:
    doc = load_parameter_yaml("/**:\n  ros__parameters:\n    1: a\n    true: b\n    0x10: c\n")
    assert doc == {"/**": {"ros__parameters": {"1": "a", "true": "b", "0x10": "c"}}}


def test_noise_std_in_exponent_form_is_accepted(tmp_path: Path) -> None:
    """The case that started this: PyYAML's string '5e-05' was refused as 'must be a number'."""
    path = tmp_path / "params.yaml"
    path.write_text(document([("estimator", "\n      noise_std: 5e-05"), ("speed", "1e1")]))
    values = load_parameters(path)
    assert build_group(EstimatorParams, "estimator", values).noise_std == 5e-05
    assert scenario_from_parameters(values).speed == 10.0


def test_a_misspelt_key_of_a_group_is_refused_with_its_name_and_the_keys_allowed() -> None:
    """build_group is strict: ``estimator.noise_sdt`` would otherwise leave noise_std at its default, unseen."""
    with pytest.raises(ParameterError) as err:
        build_group(EstimatorParams, "estimator", {"estimator.noise_sdt": 1e-4, "estimator.noise_std": 5e-05})
    assert err.value.name == "estimator.noise_sdt" and "noise_std" in err.value.allowed
    values = {"estimator.noise_std": 5e-05, "estimatorx.y": 1, "corner.sprung_mass": 300.0, "rate_hz": 1000.0}
    assert build_group(EstimatorParams, "estimator", values).noise_std == 5e-05  # other groups are not its business
    assert build_group(EstimatorParams, "estimator", {"estimator.extra": 1}, others=("extra",)).noise_std > 0


_LIBC = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
_LIBC.strtoll.restype, _LIBC.strtod.restype = ctypes.c_longlong, ctypes.c_double
_LIBC.strtoll.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p), ctypes.c_int]
_LIBC.strtod.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p)]


def c_number(text: str) -> int | float | str:
    """parse.c lines 149-218 for an unquoted scalar, with this machine's strtoll and strtod."""
    raw = ctypes.create_string_buffer(text.encode())
    end = ctypes.c_char_p()
    for convert in (lambda: int(_LIBC.strtoll(raw, ctypes.byref(end), 0)),
                    lambda: float(_LIBC.strtod(raw, ctypes.byref(end)))):
        ctypes.set_errno(0)
        value = convert()
        used = (ctypes.cast(end, ctypes.c_void_p).value or 0) - ctypes.addressof(raw)
        if ctypes.get_errno() == 0 and 0 < used == len(raw.value):
            return value
    return text


_SPECIAL_FORMS = {".nan", ".NaN", ".NAN"} | {f"{s}.{w}" for s in ("", "+", "-") for w in ("inf", "Inf", "INF")}
_BOOL_WORDS = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON",
               "N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}


@settings(max_examples=3000, deadline=None)
@given(st.one_of(st.text("0123456789+-.eExXpPabcdfinINFAty_ ()\n", min_size=1, max_size=12),
                 st.floats(allow_nan=False).map(repr), st.integers(-(2**70), 2**70).map(hex),
                 st.integers(-(2**70), 2**70).map(str)))
def test_numbers_match_the_c_library(text: str) -> None:
    if text in _SPECIAL_FORMS or text in _BOOL_WORDS:
        return
    assert same(ros_scalar(text), c_number(text)), text


def test_dump_reads_back_as_written_and_quotes_what_rcl_would_retype() -> None:
    values = {"a": 5e-05, "b": "5e-05", "c": "y", "d": 1, "e": True, "f": INF, "g": [1.0, 2.5], "h": "",
              "i": "0x10", "j": ["1e3", "x"], "k": "E", "l": "~"}
    text = dump_parameter_yaml({"/**": {"ros__parameters": values}})
    assert "b: '5e-05'" in text and "c: 'y'" in text and "a: 5.0e-05" in text
    assert same(list(load_parameter_yaml(text)["/**"]["ros__parameters"].values()), list(values.values()))
    for bad in (None, [1, 2.5], 2**63, {1: 2}):
        with pytest.raises(ParameterError):
            dump_parameter_yaml({"/**": {"ros__parameters": {"v": bad}}})


def test_one_object_in_two_sections_is_written_twice_not_aliased() -> None:
    shared = {"lockstep": {"upstream": ["/clock", "/fl/observer/progress"]}}
    text = dump_parameter_yaml({"/recorder": {"ros__parameters": shared}, "/bridge": {"ros__parameters": shared}})
    assert "&" not in text and "*" not in text  # rcl: "Will not support aliasing"
    loaded = load_parameter_yaml(text)
    assert loaded["/recorder"] == loaded["/bridge"] == {"ros__parameters": shared}


def test_a_real_rclpy_node_reads_the_same_values(tmp_path: Path) -> None:
    """rclpy's --params-file goes through rcl_yaml_param_parser itself: the same file, the same values."""
    entries = [(f"p{i}", text) for i, (text, _, _) in enumerate(CASES + ARRAYS)]
    dumped = {"q_str": "5e-05", "q_bool_word": "on", "q_double": 5e-05, "q_int": 3, "q_list": ["1", "y"]}
    path = tmp_path / "params.yaml"
    body = dump_parameter_yaml({"/**": {"ros__parameters": dumped}}).split("ros__parameters:\n", 1)[1]
    path.write_text(document(entries) + body)
    done = subprocess.run([sys.executable, str(HERE / "param_echo.py"), "--ros-args", "--params-file", str(path)],
                          env=dict(os.environ), capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    rcl = json.loads(done.stdout.strip().splitlines()[-1])
    ours = load_parameters(path)
    assert set(rcl) == set(ours)
    kinds = {bool: "BOOL", int: "INTEGER", float: "DOUBLE", str: "STRING"}
    for name, value in ours.items():
        array = isinstance(value, list)
        kind = kinds[type(value[0] if array else value)] + ("_ARRAY" if array else "")
        shown = [repr(v) if isinstance(v, float) and not math.isfinite(v) else v
                 for v in (value if isinstance(value, list) else [value])]
        assert rcl[name] == [kind, shown if isinstance(value, list) else shown[0]], name
