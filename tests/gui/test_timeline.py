"""The timeline: range and fps from the graph settings, scrubbing, playback, readout."""

from __future__ import annotations

import numpy as np


def test_the_timeline_shows_the_settings_and_edits_them_undoably(window, example_path):
    window.open_graph(example_path)
    tl, doc = window.timeline, window.document
    assert (tl.start, tl.end, tl.fps) == (1.0, 24.0, 24.0)
    assert (tl.slider.minimum(), tl.slider.maximum()) == (1, 24)
    tl.end_spin.setValue(48.0)
    tl.end_spin.editingFinished.emit()
    tl.fps_spin.setValue(30.0)
    tl.fps_spin.editingFinished.emit()
    assert (doc.graph.settings.frame_end, doc.graph.settings.fps) == (48.0, 30.0)
    assert tl.slider.maximum() == 48
    doc.undo()
    doc.undo()
    assert (doc.graph.settings.frame_end, tl.end, tl.slider.maximum()) == (24.0, 24.0, 24)
    tl.start_spin.setValue(30.0)  # after the end: refused by the engine, put back
    tl.start_spin.editingFinished.emit()
    assert doc.graph.settings.frame_start == 1.0 and tl.start_spin.value() == 1.0
    assert "frame_end" in window.statusBar().currentMessage()


def test_scrubbing_evaluates_the_frame_incrementally(window, example_path):
    window.open_graph(example_path)
    tl, graph = window.timeline, window.document.graph
    first = window.last_result.vertices.copy()
    tl.slider.setValue(12)
    assert window.last_result.frame == 12.0 and tl.frame == 12.0
    middle = window.last_result.vertices
    assert not np.allclose(first, middle)
    assert graph.last_stats.computed == ["morph"]  # the mesh files are not read again
    tl.slider.setValue(24)
    np.testing.assert_allclose(window.last_result.vertices,
                               graph.evaluate("target", copy=False).vertices, atol=1e-6)
    assert "eval" in tl.readout.text() and "ms" in tl.readout.text()


def test_playback_runs_in_real_time_and_wraps(window, example_path, qtbot):
    window.open_graph(example_path)
    tl = window.timeline
    tl.set_frame(20.0, emit=True)
    frames = []
    tl.frame_changed.connect(frames.append)
    tl.play()
    assert tl.playing and tl.play_button.text() == "Pause"
    qtbot.waitUntil(lambda: len(frames) >= 8, timeout=3000)
    tl.pause()
    assert not tl.playing
    assert 1.0 in frames  # it passed the last frame and started over
    wrapped = frames.index(1.0)
    before = frames[:wrapped]
    assert before == sorted(before) and all(20.0 < f <= 24.0 for f in before)
    assert all(f == int(f) for f in frames)  # whole frames, skipped rather than slowed
    assert window.last_result.frame == tl.frame
    stopped = len(frames)
    qtbot.wait(150)
    assert len(frames) == stopped


def test_stepping_wraps_inside_the_range(window, example_path):
    window.open_graph(example_path)
    tl = window.timeline
    tl.set_frame(24.0)
    tl.step(1)
    assert tl.frame == 1.0
    tl.step(-1)
    assert tl.frame == 24.0
    window.actions["prev_frame"].trigger()
    assert tl.frame == 23.0
