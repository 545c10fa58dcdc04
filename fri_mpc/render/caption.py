"""Text in the frames: a legend of the overlay colours and the time, drawn with matplotlib's Agg.

MuJoCo's offscreen renderer draws no text of its own, so a band at the top
of each frame is drawn by matplotlib (its Agg canvas directly: pyplot and the
chosen backend are never touched) and blended into the frame's pixels. The
legend is drawn once; only the short text at the right is drawn per frame,
on a canvas of its own.
"""

from __future__ import annotations

import numpy as np

from .scene import COLOURS

_DPI = 100.0
_BAND_RGBA = (0.0, 0.0, 0.0, 0.55)


def _canvas(width_px: int, height_px: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_px / _DPI, height_px / _DPI), dpi=_DPI)
    fig.patch.set_facecolor(_BAND_RGBA)
    return fig, FigureCanvasAgg(fig)


def _rgba(canvas) -> np.ndarray:
    canvas.draw()
    return np.array(canvas.buffer_rgba())


def _blend(frame: np.ndarray, rgba: np.ndarray, x0: int) -> None:
    h = min(rgba.shape[0], frame.shape[0])
    w = min(rgba.shape[1], frame.shape[1] - x0)
    alpha = rgba[:h, :w, 3:4].astype(np.float32) / 255.0
    under = frame[:h, x0 : x0 + w].astype(np.float32)
    frame[:h, x0 : x0 + w] = (rgba[:h, :w, :3] * alpha + under * (1.0 - alpha) + 0.5).astype(np.uint8)


class Caption:
    """A translucent band of ``height_px`` across the top of a ``width_px`` frame: legend left, a text right."""

    def __init__(self, width_px: int, height_px: int = 22, text_width_px: int = 220) -> None:
        self.width_px, self.height_px = int(width_px), int(height_px)
        self.text_width_px = min(int(text_width_px), self.width_px)
        size = 0.5 * self.height_px * 72.0 / _DPI  # points: text about half the band high
        fig, canvas = _canvas(self.width_px - self.text_width_px, self.height_px)
        x_px = 0.01 * self.width_px
        for name, rgba in COLOURS.items():
            label = fig.text(x_px / fig.bbox.width, 0.5, f"\u25a0 {name}", color=rgba[:3], fontsize=size, va="center",
                             ha="left", family="DejaVu Sans")
            canvas.draw()
            x_px = label.get_window_extent().x1 + 0.015 * self.width_px
        self._legend = _rgba(canvas)
        self._fig, self._canvas = _canvas(self.text_width_px, self.height_px)
        self._text = self._fig.text(0.97, 0.5, "", color="white", fontsize=size, va="center", ha="right",
                                    family="DejaVu Sans Mono")

    def apply(self, frame: np.ndarray, text: str) -> np.ndarray:
        """Blend the band, with ``text`` at its right, into the top rows of ``frame`` (RGB uint8, in place)."""
        _blend(frame, self._legend, 0)
        self._text.set_text(text)
        _blend(frame, _rgba(self._canvas), self.width_px - self.text_width_px)
        return frame
