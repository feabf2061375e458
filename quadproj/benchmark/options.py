"""The suite's options: one ``Options`` (checked) from the command line of ``quadproj bench`` and
``python -m bench`` (add_arguments, options_from_args), and back to the command that repeats a run
(command_line, for the reports).
"""
import math
from dataclasses import dataclass

from .cases import CAMERAS, MIRRORS
from .methods import METHODS

DEFAULT_SIZES = (1_000, 10_000, 100_000)
QUICK = dict(sizes=(1000,), repeats=1, peer_points=60, cold_compile=False)
MAX_SIZE = 10 ** 10

PEER_POINTS = 2000
"""Default subset size of the one-point-at-a-time methods (about 1000x slower than quadproj)."""


def parse_count(text, option, low=1, high=MAX_SIZE):
    """A whole number written as '1000', '1e5' or '1_000' in [low, high]; ValueError naming ``option``."""
    try:
        value = float(str(text).replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value == int(value) and low <= value <= high):
        raise ValueError(f"{option} takes whole numbers from {low:g} to {high:g} (like 1000 or 1e5); got {text!r}")
    return int(value)


@dataclass
class Options:
    """What one suite run does (the CLI options, checked)."""

    sizes: tuple = DEFAULT_SIZES
    mirrors: tuple = ("hyperboloid", "sphere", "paraboloid")
    cameras: tuple = CAMERAS
    methods: tuple = None  # None: every registered method
    device: str = "auto"
    repeats: int = 3
    chunk: int = 1_000_000
    peer_points: int = PEER_POINTS
    numpy_max: int = 1_000_000
    max_seconds: float = 10.0
    seed: int = 0
    cold_compile: bool = True

    def __post_init__(self):
        if isinstance(self.sizes, (str, int, float)):
            self.sizes = (self.sizes,)
        self.sizes = tuple(sorted({parse_count(s, "--sizes") for s in self.sizes}))
        if self.methods is None:
            self.methods = tuple(METHODS)
        self.mirrors, self.cameras, self.methods = (tuple(dict.fromkeys([names] if isinstance(names, str) else names))
                                                    for names in (self.mirrors, self.cameras, self.methods))
        if not self.sizes:
            raise ValueError("--sizes needs at least one size")
        for name, known, option in ((self.mirrors, MIRRORS, "--mirrors"), (self.cameras, CAMERAS, "--cameras"),
                                    (self.methods, METHODS, "--methods")):
            unknown = [n for n in name if n not in known]
            if unknown or not name:
                raise ValueError(f"{option}: unknown {unknown[0]!r}; expected some of {', '.join(known)}"
                                 if unknown else f"{option} needs at least one name")
        if not isinstance(self.device, str) or not (self.device in ("auto", "cpu", "cuda")
                                                    or self.device.startswith("cuda:")):
            raise ValueError(f"--device must be 'auto', 'cpu', 'cuda' or 'cuda:N'; got {self.device!r}")
        self.repeats = parse_count(self.repeats, "--repeats", high=1000)
        self.chunk = parse_count(self.chunk, "--chunk", low=1000)
        self.peer_points = parse_count(self.peer_points, "--peer-points", low=10)
        self.numpy_max = parse_count(self.numpy_max, "--numpy-max")
        self.seed = parse_count(self.seed, "--seed", low=0)
        try:
            self.max_seconds = float(self.max_seconds)
        except (TypeError, ValueError):
            self.max_seconds = math.nan
        if not self.max_seconds > 0:
            raise ValueError(f"--max-seconds must be a positive number of seconds; got {self.max_seconds!r}")


def add_arguments(parser):
    """The suite's options on an argparse parser (shared by ``quadproj bench`` and ``python -m bench``)."""
    parser.add_argument("--sizes", nargs="+", metavar="N", help=f"numbers of points N (default {' '.join(map(str, DEFAULT_SIZES))}; "
                                                   "1e6 and more run in chunks of --chunk points)")
    parser.add_argument("--mirrors", nargs="+", metavar="MIRROR", help=f"of {', '.join(MIRRORS)} (default hyperboloid sphere paraboloid)")
    parser.add_argument("--cameras", nargs="+", metavar="CAMERA", help="off-axis and/or axial (COP on the mirror axis); default both")
    parser.add_argument("--methods", nargs="+", metavar="METHOD", help=f"of {', '.join(METHODS)} (default all)")
    parser.add_argument("--device", default="auto",
                        help="Warp methods to run: 'auto' (CPU, and CUDA when present), 'cpu', 'cuda' or 'cuda:N'")
    parser.add_argument("--repeats", help="warm runs per measurement, median reported (default 3)")
    parser.add_argument("--max-seconds", help="no further warm runs once a measurement has taken this long (default 10)")
    parser.add_argument("--chunk", help="points per batch; bounds memory for large N (default 1e6)")
    parser.add_argument("--peer-points", help=f"points for the one-at-a-time methods (default {PEER_POINTS})")
    parser.add_argument("--numpy-max", help="largest N run through the numpy baseline (default 1e6)")
    parser.add_argument("--seed", help="seed of the ground-truth points (default 0)")
    parser.add_argument("--no-cold-compile", action="store_true",
                        help="skip timing a kernel compile in a fresh process with an empty cache")
    parser.add_argument("--quick", action="store_true", help="a seconds-long smoke run (N = 1000, 1 run, 60 peer points)")
    parser.add_argument("--out", default="bench-results",
                        help="folder for bench.json, bench.md and plots (default ./bench-results)")
    return parser


def options_from_args(args):
    """Options from parsed arguments: --quick sets small defaults; options given explicitly still win."""
    given = {name: getattr(args, name) for name in ("sizes", "mirrors", "cameras", "methods", "repeats", "chunk",
                                                    "peer_points", "numpy_max", "max_seconds", "seed")}
    values = dict(QUICK) if args.quick else {}
    values.update({name: value for name, value in given.items() if value is not None})
    if args.no_cold_compile:
        values["cold_compile"] = False
    return Options(device=args.device, **values)


def command_line(options, out, prog="quadproj bench"):
    """The command that repeats a run with these options: the options that differ from the defaults (for the
    reports)."""
    import shlex

    defaults = Options()
    words = prog.split()
    for name, value in vars(options).items():
        if name == "cold_compile":
            words += [] if value else ["--no-cold-compile"]
        elif value != getattr(defaults, name):
            values = value if isinstance(value, tuple) else (value,)
            words += ["--" + name.replace("_", "-"), *(f"{v:g}" if isinstance(v, float) else str(v) for v in values)]
    return shlex.join(words + ["--out", str(out)])
