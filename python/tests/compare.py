"""Comparing the Python API with the `flatsense` command: its error messages and its JSON."""

import math
from pathlib import Path

# the repository root
REPO = Path(__file__).resolve().parents[2]


def cli_message(stderr):
    """The message `flatsense` prints for an error: its last cause (`caused by: ...`, to the end,
    which may span lines), else its `error: ...`."""
    for marker in ["caused by: ", "error: "]:
        at = stderr.rfind(marker)
        if at >= 0:
            message = stderr[at + len(marker):]
            assert message.endswith("\n"), stderr
            return message[:-1]
    raise AssertionError(f"no error message in {stderr!r}")


def same(python_value, json_value):
    """Whether a value of the Python API equals the command's JSON value exactly: floats bit for
    bit (by their shortest repr, NaN where the JSON has null), arrays entry by entry."""
    if hasattr(python_value, "tolist"):
        python_value = python_value.tolist()
    if isinstance(python_value, float) and math.isnan(python_value):
        return json_value is None
    if isinstance(python_value, bool) or isinstance(json_value, bool):
        return python_value is json_value
    if isinstance(python_value, float) or isinstance(json_value, float):
        return isinstance(json_value, (int, float)) and repr(float(python_value)) == repr(float(json_value))
    if isinstance(python_value, list):
        return (
            isinstance(json_value, list)
            and len(python_value) == len(json_value)
            and all(same(a, b) for a, b in zip(python_value, json_value))
        )
    return python_value == json_value
