"""``soam-viewer [INPUT]``: start the SOAM Explorer window."""

from __future__ import annotations

import argparse
import os
import sys
import traceback

__all__ = ["main", "make_app", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    from soam_core import PRESETS, SHAPES

    p = argparse.ArgumentParser(
        prog="soam-viewer",
        description="Watch a Self-Organizing Adaptive Map reconstruct a curve or surface, "
                    "and tune it live.")
    p.add_argument("input", nargs="?", default=None,
                   help="mesh (.ply .obj .off .stl), point cloud (.xyz .txt .csv .npy) or a "
                        f"built-in shape ({', '.join(SHAPES)}); default: the bundled torus")
    p.add_argument("--dim", type=int, choices=(1, 2), default=None,
                   help="manifold dimension (default: the input's own hint)")
    p.add_argument("--preset", choices=list(PRESETS), default="default")
    p.add_argument("--params", metavar="JSON", default=None,
                   help="parameters file (as saved by the viewer or `soam`)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise", type=float, default=None, metavar="SIGMA",
                   help="Gaussian noise on the signals, standard deviation in working units "
                        "of the 256 box (the 'noise' parameter)")
    p.add_argument("--speed", type=int, default=500,
                   help="signals per drawn frame; 0 = as fast as possible (default 500)")
    p.add_argument("--budget", type=int, default=3_000_000,
                   help="stop after this many signals (0 = unlimited)")
    p.add_argument("--paused", action="store_true", help="open paused instead of playing")
    p.add_argument("--msaa", type=int, default=0,
                   help="multisample anti-aliasing (0 for software GL; 4-8 on a GPU)")
    p.add_argument("--fps", type=float, default=30.0, help="maximum frames drawn per second")
    return p


def make_app(argv=None):
    """The QApplication (created once), configured for this app."""
    os.environ.setdefault("QT_API", "pyqt5")
    from qtpy import QtWidgets

    app = QtWidgets.QApplication.instance()
    if app is None:
        app = QtWidgets.QApplication(list(argv) if argv is not None else sys.argv[:1])
    app.setApplicationName("SOAM Explorer")
    app.setOrganizationName("soam")
    return app


def _install_excepthook(window_getter):
    """Unexpected exceptions in Qt slots show a dialog instead of aborting the app."""
    def hook(etype, value, tb):
        text = "".join(traceback.format_exception(etype, value, tb))
        sys.stderr.write(text)
        w = window_getter()
        if w is not None:
            try:
                w.show_error("Unexpected error", f"{etype.__name__}: {value}", text)
            except Exception:  # pragma: no cover
                pass
    sys.excepthook = hook


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    import pyvista as pv

    import soam_core as sc

    try:
        params = sc.SOAMParams.from_json(args.params) if args.params else sc.preset(args.preset)
        if args.noise is not None:
            params = params.replace(noise=args.noise)
    except (OSError, sc.ParameterError) as e:
        print(f"soam-viewer: {e}", file=sys.stderr)
        return 2
    app = make_app()
    pv.global_theme.multi_samples = args.msaa
    from .main_window import MainWindow
    from .style import ViewSettings

    settings = ViewSettings(multi_samples=args.msaa, max_fps=args.fps)
    holder = {}
    _install_excepthook(lambda: holder.get("w"))
    w = MainWindow(args.input, params=params, seed=args.seed, speed=args.speed,
                   budget=args.budget or None, dim=args.dim, autoplay=not args.paused,
                   settings=settings)
    holder["w"] = w
    w.show()
    return int(app.exec_())


if __name__ == "__main__":
    sys.exit(main())
