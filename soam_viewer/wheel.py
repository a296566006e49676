"""The mouse wheel changes a value only on a focused control.

Scrolling a panel with the wheel used to change whatever slider, spin box or
combo box passed under the mouse (the triangle opacity dropped while scrolling
the Display tab).  :func:`guard_wheel` installs a filter on such controls: an
unfocused one hands the wheel to the scroll area around it instead, and the
controls take focus by click or Tab only (not by the wheel).
"""

from __future__ import annotations

from qtpy import QtCore, QtWidgets

__all__ = ["guard_wheel", "WheelGuard"]

_CONTROLS = (QtWidgets.QAbstractSlider, QtWidgets.QAbstractSpinBox, QtWidgets.QComboBox)


class WheelGuard(QtCore.QObject):
    def eventFilter(self, obj, ev):  # noqa: N802 - Qt API
        if ev.type() == QtCore.QEvent.Wheel and isinstance(obj, _CONTROLS) \
                and not obj.hasFocus():
            area = obj.parent()
            while area is not None and not isinstance(area, QtWidgets.QAbstractScrollArea):
                area = area.parent()
            if area is not None:
                bar = (area.verticalScrollBar() if abs(ev.angleDelta().y()) >=
                       abs(ev.angleDelta().x()) else area.horizontalScrollBar())
                QtWidgets.QApplication.sendEvent(bar, ev)
            return True  # the unfocused control keeps its value
        return False


def guard_wheel(root: QtWidgets.QWidget, guard: WheelGuard) -> None:
    """Guard every slider, spin box and combo box under ``root``."""
    for w in root.findChildren(QtWidgets.QWidget):
        if isinstance(w, _CONTROLS) and not isinstance(w, QtWidgets.QScrollBar):
            w.setFocusPolicy(QtCore.Qt.StrongFocus)
            w.installEventFilter(guard)
