"""Value types of the CLI's options (argparse ``type=``): a bad value is refused while the command line is parsed,
before anything is read or computed, and argparse reports it as "argument --width: must be ...". Limits that
depend on several options or on the machine (memory) are checked by the commands (checks.py)."""
import argparse
import math


def count(text):
    """A whole number >= 1 ("1000", "1_000")."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number; got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1; got {value}")
    return value


def number(text):
    """A finite number (no NaN or inf)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number; got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number; got {text!r}")
    return value


def positive(text):
    """A finite number > 0."""
    value = number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive; got {text!r}")
    return value
