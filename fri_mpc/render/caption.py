"""Text in the frames: a legend of the overlay colours and the time, drawn with matplotlib's Agg.

MuJoCo's offscreen renderer draws no text of its own, so a band at the top
of each frame is drawn by matplotlib (its Agg canvas directly: pyplot and the
chosen backend are never touched) and blended into the frame's pixels.
"""

from __future__ import annotations

import numpy as np

from .scene import COLOURS


class Caption:
    """A translucent band of ``height_px`` across the top of a ``width_px`` frame: legend on the left, text on the right."""

    def __init__(self, width_px: int, height_px: int = 22) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100.0
        self.height_px = int(height_px)
        self.fig = Figure(figsize=(width_px / dpi, self.height_px / dpi), dpi=dpi)
        self.fig.patch.set_facecolor((0.0, 0.0, 0.0, 0.55))
        self.canvas = FigureCanvasAgg(self.fig)
        size = 0.5 * self.height_px * 72.0 / dpi  # points: text about half the band high
        x = 0.01
        for name, rgba in COLOURS.items():
            label = self.fig.text(x, 0.5, f"\u25a0 {name}", color=rgba[:3], fontsize=size, va="center", ha="left",
                                  family="DejaVu Sans")
            self.canvas.draw()
            x = label.get_window_extent().x1 / width_px + 0.015
        self._right = self.fig.text(0.99, 0.5, "", color="white", fontsize=size, va="center", ha="right",
                                    family="DejaVu Sans Mono")

    def apply(self, frame: np.ndarray, text: str) -> np.ndarray:
        """Blend the band with ``text`` at its right into the top rows of ``frame`` (RGB uint8, in place)."""
        self._right.set_text(text)
        self.canvas.draw()
        band = np.asarray(self.canvas.buffer_rgba())
        h = min(self.height_px, band.shape[0], frame.shape[0])
        w = min(band.shape[1], frame.shape[1])
        alpha = band[:h, :w, 3:4].astype(np.float32) / 255.0
        top = frame[:h, :w].astype(np.float32)
        frame[:h, :w] = (band[:h, :w, :3] * alpha + top * (1.0 - alpha) + 0.5).astype(np.uint8)
        return frame
