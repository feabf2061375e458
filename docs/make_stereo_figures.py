"""The pictures and the error table of docs/stereo.md, written to docs/gallery/ (needs matplotlib and SciPy:
pip install -e '.[docs,test]').

    python docs/make_stereo_figures.py [--out docs/gallery]

For each test rig of tests/test_stereo.py (four mirror balls; three off-axis hyperbolic mirrors): the rig's image
of the tilted wall and ball (backward tracing), the true depth of the reference view, the exact sweep
(quadproj.stereo.plane_sweep) and the same sweep with every mirror replaced by its central approximation
(quadproj.stereo.central), their depth maps and relative error maps; the table is printed last (Markdown). A few
minutes on two cores (the central sweep's projection is host code).
"""
import argparse
from pathlib import Path

import numpy as np

from quadproj.stereo import plane_sweep, rigs, scenes
from quadproj.stereo.central import central_sweep

DEPTHS = 1.0 / np.linspace(1 / 0.5, 1 / 2.0, 64)
CAMERA = dict(width=640, height=480, focal=440.0)


def scores(result, truth):
    """(kept fraction, median relative error, fraction within 5 %) over the kept pixels."""
    errors = np.abs(result.depth - truth)[result.valid] / truth[result.valid]
    return result.valid.mean(), np.median(errors), np.mean(errors <= 0.05)


def figure(path, name, image, truth, exact, central):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = plt.get_cmap("viridis").with_extremes(bad="0.6")
    reds = plt.get_cmap("magma").with_extremes(bad="0.6")
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.4))
    axes[0, 0].imshow(np.clip(image, 0, 1))
    axes[0, 0].set_title("the rig's image (640 x 480)")
    low, high = np.nanmin(truth), np.nanmax(truth)
    for ax, depth, title in [(axes[0, 1], truth, "true depth"), (axes[0, 2], exact.depth, "exact sweep"),
                             (axes[1, 0], central.depth, "central approximation")]:
        shown = ax.imshow(np.ma.masked_invalid(depth), cmap=colours, vmin=low, vmax=high, interpolation="nearest")
        ax.set_title(f"{title} ({np.isfinite(depth).mean():.0%} determined)")
        fig.colorbar(shown, ax=ax, label="depth z (m)")
    for ax, result, title in [(axes[1, 1], exact, "exact: |error| / depth"),
                              (axes[1, 2], central, "central: |error| / depth")]:
        error = np.abs(result.depth - truth) / truth
        shown = ax.imshow(np.ma.masked_invalid(error), cmap=reds, vmin=0, vmax=0.1, interpolation="nearest")
        ax.set_title(title)
        fig.colorbar(shown, ax=ax, label="relative depth error (0..10 %)")
    for ax in axes.ravel():
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(Path(__file__).parent / "gallery"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, rig in [("four mirror balls", rigs.four_balls(**CAMERA)),
                      ("three off-axis hyperboloids", rigs.off_axis_hyperboloids(**CAMERA))]:
        view = rigs.view_behind(rig, width=64, height=48)
        scene = scenes.tilted_wall_and_ball(view.center, view.R[2])
        image = scene.render(rig, samples=2)
        truth = scene.depth(view)
        exact = plane_sweep(rig, image, view, DEPTHS)
        central, models = central_sweep(rig, image, view, DEPTHS)
        offsets = ", ".join(f"{1000 * model.rms_offset:.1f}" for model in models)
        for model_name, result in (("exact", exact), ("central", central)):
            rows.append((name, model_name, *scores(result, truth), offsets if model_name == "central" else ""))
        figure(out / f"stereo_{name.split()[-1]}.png", name, image, truth, exact, central)
    print("| rig | model | kept | median rel. error | within 5 % | rms ray offset from the viewpoint (mm) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, model, kept, median, within, offsets in rows:
        print(f"| {name} | {model} | {kept:.1%} | {median:.2%} | {within:.1%} | {offsets} |")


if __name__ == "__main__":
    main()
