"""TOML text of a camera file (camera/files.py) laid out for people: a matrix one row a line, a vector on one line,
floats as repr so that tomllib reads every one back bit for bit.

tomli-w has no option for this (it writes every array one element a line), and the schema is fixed: top-level
keys with strings, numbers, vectors and matrices, then tables ([camera]) and arrays of tables ([[mirrors]]) of
the same. tomllib reads the text; tests/test_camera_files.py checks that it gives back exactly what was written.
"""
import json
import math
import numbers
import re

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def dumps(document):
    """The TOML text of ``document``: {key: value | {key: value} | [{key: value}, ...]}, value a str, bool, int,
    float, a list of numbers or a list of such lists. NaN is refused (TOML's nan keeps neither sign nor payload)."""
    lines = [_assignment(key, value, key) for key, value in document.items()
             if not (isinstance(value, dict) or _is_tables(value))]
    for key, value in document.items():
        if isinstance(value, dict):
            lines += ["", f"[{_key(key)}]", *(_assignment(k, v, f"{key}.{k}") for k, v in value.items())]
        elif _is_tables(value):
            for index, table in enumerate(value):
                lines += ["", f"[[{_key(key)}]]",
                          *(_assignment(k, v, f"{key}[{index}].{k}") for k, v in table.items())]
    return "\n".join(lines) + "\n"


def _is_tables(value):
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _assignment(key, value, where):
    return f"{_key(key)} = {_value(value, where)}"


def _key(key):
    if not isinstance(key, str) or not _BARE_KEY.fullmatch(key):
        raise ValueError(f"camera file keys are bare TOML keys (letters, digits, _ and -); got {key!r}")
    return key


def _value(value, where):
    if isinstance(value, str):
        # a JSON string is a TOML basic string but for DEL, which TOML wants escaped
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return _float(float(value), where)
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(row, (list, tuple)) for row in value):
            return "[\n" + "".join(f"    {_value(row, where)},\n" for row in value) + "]"
        return "[" + ", ".join(_value(v, where) for v in value) + "]"
    raise TypeError(f"{where}: a camera file holds strings, numbers and arrays of numbers; got {type(value).__name__}")


def _float(x, where):
    if math.isnan(x):
        raise ValueError(f"{where} is NaN, which a camera file cannot hold")
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)  # shortest round-trip digits; always has '.' or 'e', so TOML reads a float
