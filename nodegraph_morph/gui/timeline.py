"""The timeline: frame slider, play and pause, frame range and fps, timing readout.

The range and fps come from the graph settings and edits to them go back as
undoable settings edits (:attr:`Timeline.range_edited`). Playback runs in real
time from the graph's fps: each tick shows the frame the clock has reached, so
when evaluation plus drawing is slower than the fps, frames are skipped rather
than the animation slowing down (the evaluation worker's latest-wins queue drops
the ones it could not start). Successive frames evaluate incrementally in the
engine.
"""

from __future__ import annotations

import math
import time

from PySide6 import QtCore, QtWidgets
from PySide6.QtCore import Signal

__all__ = ["Timeline"]

#: The timing readout changes at most this often.
READOUT_SECONDS = 0.25


class Timeline(QtWidgets.QWidget):
    """Signals:
        frame_changed(float): the user scrubbed or playback advanced.
        range_edited(dict): new ``frame_start`` / ``frame_end`` / ``fps`` values.
        playing_changed(bool).
    """

    frame_changed = Signal(float)
    range_edited = Signal(dict)
    playing_changed = Signal(bool)

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.start, self.end, self.fps = 1.0, 48.0, 24.0
        self._frame = 1.0
        self._play_t0 = 0.0
        self._play_f0 = 1.0
        self._shown_times: list[float] = []
        self.timer = QtCore.QTimer(self)
        self.timer.setTimerType(QtCore.Qt.PreciseTimer)
        self.timer.timeout.connect(self._tick)

        layout = QtWidgets.QHBoxLayout(self)
        layout.setContentsMargins(6, 3, 6, 3)
        self.rewind_button = QtWidgets.QToolButton()
        self.rewind_button.setText("|<")
        self.rewind_button.setToolTip("go to the first frame (Home)")
        self.rewind_button.clicked.connect(lambda: self.set_frame(self.start, emit=True))
        self.play_button = QtWidgets.QToolButton()
        self.play_button.setText("Play")
        self.play_button.setCheckable(True)
        self.play_button.setToolTip("play / pause (Space)")
        self.play_button.toggled.connect(self._on_play_toggled)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.slider.setToolTip("current frame: drag to scrub")
        self.slider.valueChanged.connect(lambda v: self.set_frame(float(v), emit=True))
        self.frame_spin = self._spin("frame", -1e6, 1e6, 2)
        self.frame_spin.valueChanged.connect(lambda v: self.set_frame(float(v), emit=True))
        self.start_spin = self._spin("first frame", -1e6, 1e6, 1)
        self.end_spin = self._spin("last frame", -1e6, 1e6, 1)
        self.fps_spin = self._spin("frames per second", 0.001, 1000, 2)
        for spin, key in ((self.start_spin, "frame_start"), (self.end_spin, "frame_end"),
                          (self.fps_spin, "fps")):
            spin.editingFinished.connect(lambda s=spin, k=key: self._range_edit(k, s.value()))
        self.readout = QtWidgets.QLabel("eval - ms   draw - ms")
        self.readout.setMinimumWidth(250)
        self.readout.setStyleSheet("color: #aab2bb; font-family: monospace")
        layout.addWidget(self.rewind_button)
        layout.addWidget(self.play_button)
        layout.addWidget(self.slider, 1)
        layout.addWidget(QtWidgets.QLabel("frame"))
        layout.addWidget(self.frame_spin)
        layout.addWidget(QtWidgets.QLabel("range"))
        layout.addWidget(self.start_spin)
        layout.addWidget(self.end_spin)
        layout.addWidget(QtWidgets.QLabel("fps"))
        layout.addWidget(self.fps_spin)
        layout.addWidget(self.readout)
        self.set_settings(self.start, self.end, self.fps)

    def _spin(self, tip: str, lo: float, hi: float, decimals: int) -> QtWidgets.QDoubleSpinBox:
        spin = QtWidgets.QDoubleSpinBox()
        spin.setRange(lo, hi)
        spin.setDecimals(decimals)
        spin.setKeyboardTracking(False)
        spin.setToolTip(tip)
        spin.setMaximumWidth(90)
        return spin

    # -- state -----------------------------------------------------------------------------
    @property
    def frame(self) -> float:
        return self._frame

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def set_settings(self, start: float, end: float, fps: float) -> None:
        """Show the graph's frame range and fps (no signal)."""
        self.start, self.end, self.fps = float(start), float(end), float(fps)
        widgets = (self.slider, self.start_spin, self.end_spin, self.fps_spin, self.frame_spin)
        for w in widgets:
            w.blockSignals(True)
        first = math.ceil(self.start)
        self.slider.setRange(first, max(math.floor(self.end), first))
        self.start_spin.setValue(self.start)
        self.end_spin.setValue(self.end)
        self.fps_spin.setValue(self.fps)
        self.frame_spin.setRange(self.start, self.end)
        for w in widgets:
            w.blockSignals(False)
        if self.timer.isActive():
            self.timer.setInterval(max(int(1000 / self.fps / 2), 1))
        if not self.start <= self._frame <= self.end:
            self.set_frame(min(max(self._frame, self.start), self.end), emit=True)
        else:
            self.set_frame(self._frame)

    def set_frame(self, frame: float, emit: bool = False) -> None:
        """Show ``frame`` (clamped to the range); with ``emit``, announce it."""
        frame = float(min(max(frame, self.start), self.end))
        changed = frame != self._frame
        self._frame = frame
        for w in (self.slider, self.frame_spin):
            w.blockSignals(True)
        self.slider.setValue(round(frame))
        self.frame_spin.setValue(frame)
        for w in (self.slider, self.frame_spin):
            w.blockSignals(False)
        if emit and changed:
            self.frame_changed.emit(frame)

    def step(self, frames: float) -> None:
        """Move by ``frames`` (wrapping inside the range)."""
        span = self.end - self.start + 1.0
        frame = self.start + (self._frame - self.start + frames) % span if span > 0 else self.start
        self.set_frame(frame, emit=True)

    def _range_edit(self, key: str, value: float) -> None:
        current = {"frame_start": self.start, "frame_end": self.end, "fps": self.fps}
        if current[key] != value:
            self.range_edited.emit({key: float(value)})

    # -- playback --------------------------------------------------------------------------
    def play(self) -> None:
        self.play_button.setChecked(True)

    def pause(self) -> None:
        self.play_button.setChecked(False)

    def toggle(self) -> None:
        self.play_button.setChecked(not self.play_button.isChecked())

    def _on_play_toggled(self, on: bool) -> None:
        if on:
            self._play_t0 = time.perf_counter()
            self._play_f0 = self._frame if self._frame < self.end else self.start
            self._shown_times.clear()
            self.timer.start(max(int(1000 / self.fps / 2), 1))
            self.play_button.setText("Pause")
        else:
            self.timer.stop()
            self.play_button.setText("Play")
        self.playing_changed.emit(on)

    def _tick(self) -> None:
        elapsed = time.perf_counter() - self._play_t0
        span = self.end - self.start + 1.0
        offset = math.floor(elapsed * self.fps)
        frame = self.start
        if span > 0:
            frame = self.start + (self._play_f0 - self.start + offset) % span
        self.set_frame(float(math.floor(frame)), emit=True)

    # -- readout ---------------------------------------------------------------------------
    def set_timing(self, eval_ms: float | None = None, draw_ms: float | None = None) -> None:
        """Show evaluation and draw times; while playing, also the frame rate reached."""
        now = time.perf_counter()
        if eval_ms is not None:
            self._eval_ms = eval_ms
        if draw_ms is not None:
            self._draw_ms = draw_ms
            self._shown_times.append(now)
            self._shown_times = [t for t in self._shown_times if now - t < 1.0]
        if now - getattr(self, "_readout_time", 0.0) < READOUT_SECONDS:
            return  # readable, and no text repaint on every frame
        self._readout_time = now
        eval_ms, draw_ms = getattr(self, "_eval_ms", 0.0), getattr(self, "_draw_ms", 0.0)
        text = f"eval {eval_ms:6.1f} ms  draw {draw_ms:5.1f} ms"
        if self.playing and len(self._shown_times) > 1:
            text += f"  {len(self._shown_times):3d} fps"
        self.readout.setText(text)
