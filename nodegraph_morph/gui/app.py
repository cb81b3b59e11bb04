"""``nodegraph-morph edit [GRAPH]``: start the editor."""

from __future__ import annotations

import contextlib
import os
import sys
import traceback
from pathlib import Path

from PySide6 import QtCore, QtGui, QtWidgets

__all__ = ["create_application", "run_editor"]


def _palette() -> QtGui.QPalette:
    p = QtGui.QPalette()
    base = QtGui.QColor(35, 37, 41)
    window = QtGui.QColor(46, 49, 54)
    text = QtGui.QColor(220, 222, 226)
    for role, color in (
        (QtGui.QPalette.Window, window), (QtGui.QPalette.WindowText, text),
        (QtGui.QPalette.Base, base), (QtGui.QPalette.AlternateBase, window),
        (QtGui.QPalette.Text, text), (QtGui.QPalette.Button, window),
        (QtGui.QPalette.ButtonText, text), (QtGui.QPalette.ToolTipBase, base),
        (QtGui.QPalette.ToolTipText, text), (QtGui.QPalette.Highlight, QtGui.QColor(60, 120, 200)),
        (QtGui.QPalette.HighlightedText, QtGui.QColor(255, 255, 255)),
    ):
        p.setColor(role, color)
    p.setColor(QtGui.QPalette.Disabled, QtGui.QPalette.Text, QtGui.QColor(120, 120, 120))
    p.setColor(QtGui.QPalette.Disabled, QtGui.QPalette.ButtonText, QtGui.QColor(120, 120, 120))
    return p


def create_application(argv: list[str] | None = None) -> QtWidgets.QApplication:
    """The QApplication (created once), styled for the editor."""
    app = QtWidgets.QApplication.instance()
    if app is None:
        QtCore.QCoreApplication.setAttribute(QtCore.Qt.AA_ShareOpenGLContexts)
        app = QtWidgets.QApplication(argv if argv is not None else [sys.argv[0]])
        app.setApplicationName("nodegraph-morph")
        app.setOrganizationName("nodegraph-morph")
        app.setStyle("Fusion")
        app.setPalette(_palette())
    return app


def _report_uncaught_errors(window) -> None:
    """An exception escaping a Qt slot (a bug) is printed and shown; the editor goes on."""

    def hook(kind, value, tb) -> None:
        traceback.print_exception(kind, value, tb)
        if issubclass(kind, KeyboardInterrupt):
            QtWidgets.QApplication.quit()
            return
        with contextlib.suppress(RuntimeError):  # the window may be gone
            window.show_refusal(f"internal error: {kind.__name__}: {value} (see the console)")

    sys.excepthook = hook


def run_editor(path: str | os.PathLike[str] | None = None) -> int:
    """Open the editor window (on ``path`` if given) and run until it closes; the exit code."""
    app = create_application()
    from nodegraph_morph.gui.main_window import MainWindow

    window = MainWindow()
    _report_uncaught_errors(window)
    if path is not None:
        if not Path(path).is_file():
            window.show_refusal(f"no such file: {path}")
        window.open_graph(path)
    else:
        window.offer_untitled_recovery()
    window.show()
    return int(app.exec())
