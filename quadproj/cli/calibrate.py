"""`quadproj calibrate`: checkerboard images of a mirror camera and its nominal design -> the calibrated camera
file and a report folder (quadproj.calibration; docs/calibration.md). Everything that can be checked before the
work is (the board, the files, the outputs, matplotlib for the report); then the corners are detected image by
image (a progress bar), the camera calibrated, the file and the report written."""
import re
import sys
from pathlib import Path

from ..core.errors import InputError

CALIBRATE_EXAMPLES = """examples:
  quadproj calibrate shots/*.png --board 9x6x0.04 --initial nominal.toml --out calibrated.toml --report report/
  quadproj calibrate shots/*.png --board 9x6x0.04 --initial nominal.toml --estimate mirror_pose \\
      --estimate intrinsics --loss huber --f-scale 0.5 --out calibrated.toml --report report/
"""
LOSSES = ("linear", "huber", "soft_l1", "cauchy")
BOARD_FORMAT = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*[xX]\s*([0-9.eE+-]+)\s*$")
MIN_BOARDS = 2


def add_arguments(command, device_help):
    """The options of `quadproj calibrate`."""
    from ..calibration.parameters import GROUPS
    from .options import positive

    command.add_argument("images", nargs="+", help="the checkerboard images (any format OpenImageIO reads), each "
                                                   "the initial camera's image size, one board in each")
    command.add_argument("--board", required=True, metavar="COLSxROWSxSQUARE",
                         help="inner corners across, inner corners down and the square's side (a length in the "
                              "camera file's unit), e.g. 9x6x0.04; one count odd, one even (else a half turn of "
                              "the board looks the same)")
    command.add_argument("--initial", required=True, metavar="CAMERA",
                         help="the nominal design: a camera file with one mirror (quadproj TOML; docs/camera.md)")
    command.add_argument("--estimate", action="append", choices=GROUPS, default=None, metavar="GROUP",
                         help=f"what to refine, repeatable: {', '.join(GROUPS)} (default: mirror_pose)")
    command.add_argument("--loss", default="linear", choices=LOSSES,
                         help="least-squares loss; the robust ones lower outliers' weight (default: linear)")
    command.add_argument("--f-scale", type=positive, default=1.0, metavar="PX",
                         help="pixels: where a robust loss starts to flatten (default: 1)")
    command.add_argument("--distance", type=positive, default=None,
                         help="about how far the boards are from the mirror, a length: where the detector's "
                              "virtual views look (default: the mirror's size)")
    command.add_argument("--out", default="calibrated.toml", help="the calibrated camera file (default: "
                                                                  "calibrated.toml)")
    command.add_argument("--report", default="calibration-report", metavar="DIR",
                         help="folder for summary.txt, residuals.png, uncertainty.png (default: "
                              "./calibration-report)")
    command.add_argument("--device", default=None, help=device_help)


def parse_board(text):
    """"COLSxROWSxSQUARE" -> a Checkerboard; InputError for anything else or a board whose order cannot be told."""
    from ..calibration import Checkerboard

    match = BOARD_FORMAT.match(text)
    if match is None:
        raise InputError(f"--board must be COLSxROWSxSQUARE (inner corners across, down, square side), e.g. "
                         f"9x6x0.04; got {text!r}")
    try:
        board = Checkerboard(int(match[1]), int(match[2]), float(match[3]))
    except ValueError as exc:
        raise InputError(f"--board {text}: {exc}") from None
    if (board.columns + board.rows) % 2 == 0:
        raise InputError(f"--board {text}: columns + rows is even, so the board looks the same after a half turn "
                         "and its corners' order cannot be told; use a board with one odd and one even count")
    return board


def _initial_camera(path):
    from ..camera.catadioptric import CatadioptricCamera
    from ..camera.files import load_camera

    camera = load_camera(path)  # CameraFileError (an InputError) for a file that is not a camera file
    if not isinstance(camera, CatadioptricCamera):
        raise InputError(f"--initial {path}: a rig of {len(camera.mirrors)} mirrors; calibrate takes a camera "
                         "with one mirror (a rig calibrates in Python: quadproj.calibration.calibrate with one corner array per "
                         "mirror and view, docs/calibration.md)")
    return camera


def _check_images(paths):
    missing = [p for p in paths if not Path(p).is_file()]
    if missing:
        raise InputError(f"{missing[0]}: no such file" + (f" (and {len(missing) - 1} more missing)"
                                                          if len(missing) > 1 else ""))


def _read(path, camera):
    import numpy as np

    from ..io.images import read_image

    image = read_image(path, np.float32)
    if image.shape[:2] != (camera.camera.height, camera.camera.width):
        raise InputError(f"{path}: {image.shape[1]} x {image.shape[0]} pixels; the initial camera's image is "
                         f"{camera.camera.width} x {camera.camera.height}")
    return image[..., :3].mean(axis=2) if image.shape[2] >= 3 else image[..., 0]


def calibrate_command(args):
    """Run `quadproj calibrate`; exit code 0."""
    from tqdm import tqdm

    from ..calibration import calibrate
    from ..calibration.detect_boards import detect_boards
    from ..calibration.report import board_distance, write_report
    from ..camera.files import save_camera
    from .checks import output_file, output_folder

    board = parse_board(args.board)
    out = output_file(args.out, (".toml",))
    report = output_folder(args.report, "--report")
    try:
        import cv2  # noqa: F401
        import matplotlib  # noqa: F401
        import scipy  # noqa: F401
    except ImportError as exc:
        raise InputError(f"quadproj calibrate needs SciPy, OpenCV and matplotlib ({exc}): pip install "
                         "'quadproj[calibration,plots]'") from None
    initial = _initial_camera(args.initial)
    _check_images(args.images)
    estimate = tuple(dict.fromkeys(args.estimate or ["mirror_pose"]))
    bar = tqdm(total=len(args.images), desc="detect", unit="image", file=sys.stderr, disable=None)
    images = (_read(path, initial) for path in args.images)
    try:
        detections = detect_boards(images, board, initial, distance=args.distance, device=args.device,
                                   progress=lambda k: bar.update())
    except ValueError as exc:  # an unreadable image (InputError), a camera whose image shows no mirror
        raise InputError(str(exc)) from None
    finally:
        bar.close()
    found = detections.found
    if len(found) < MIN_BOARDS:
        raise InputError(f"the {board.columns} x {board.rows} board was found in {len(found)} of "
                         f"{len(args.images)} images; calibration needs at least {MIN_BOARDS}")
    observations = [detections.observations[k] for k in found]
    try:
        result = calibrate(initial, board, observations, estimate=estimate, loss=args.loss, f_scale=args.f_scale,
                           device=args.device)
    except ValueError as exc:  # e.g. parameters the views do not determine, boards off the nominal mirror
        raise InputError(str(exc)) from None
    save_camera(out, result.camera)
    names = [Path(p).name for p in args.images]
    paths = write_report(result, report, names=names, methods=detections.methods, observations=observations,
                         distance=board_distance(result, board), device=args.device)
    print(f"board found in {len(found)} of {len(args.images)} images; {', '.join(estimate)}: residual RMS "
          f"{result.rms_px:.3f} px (start {result.initial_rms_px:.2f} px), "
          f"{sum(int(o.sum()) for o in result.outliers)} outliers; wrote {out}, "
          f"{', '.join(str(p) for p in paths)}")
    return 0
