"""The heads-up display: status lines, the parameter list, the key help.

pyglet ``Label``s in one batch, drawn over the 3D scene with the window's 2D
projection. A label is re-laid-out only when its text changes (layout is the
costly part), so a steady HUD costs one batch draw per frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import pyglet
from pyglet import gl

from live.view.state import Param, ViewState
from live.view.theme import Theme

FONTS = ("DejaVu Sans Mono", "Menlo", "Consolas", "Liberation Mono", "monospace")
HELP = ("drag orbit  right-drag pan  scroll zoom  R reset  C close-up  "
        "F fullscreen  S screenshot  H hide HUD  Esc quit")
PARAM_HELP = "Tab/Up/Down: pick   Left/Right: change"


@dataclass
class HudInfo:
    """What the view itself knows, beside the state: its own rate, the
    selection, values sent but not yet confirmed by a snapshot."""

    fps: float = 0.0
    selected: int = 0
    sent: dict[str, float] = field(default_factory=dict)
    visible: bool = True
    note: str = ""            # the view's own last message (screenshot saved ...)


def format_value(value: float) -> str:
    return f"{value:.3f}" if abs(value) < 10 else f"{value:.1f}"


def status_lines(state: ViewState, info: HudInfo) -> list[str]:
    lines = ["live-motion" + (f"   preset {state.preset}" if state.preset else "")]
    lines.append("tempo " + (f"{state.tempo_bpm:.1f} bpm" if state.tempo_bpm else "-"))
    lines.append("segment " + (str(state.segment) if state.segment is not None else "-"))
    if info.fps > 0:    # a live window; offscreen frames show their time instead
        lines.append(f"view {info.fps:.0f} fps   late frames {state.late_frames}")
    else:
        lines.append(f"time {state.time_s:.2f} s")
    lines += [f"{k} {v}" for k, v in state.hud.items()]
    if state.message:
        lines.append(state.message)
    if info.note:
        lines.append(info.note)
    return lines


def param_lines(state: ViewState, info: HudInfo) -> list[tuple[str, bool]]:
    """(text, selected) per row of the parameter block."""
    if not state.params:
        return []
    width = max(len(p.title) for p in state.params)
    rows = []
    for i, p in enumerate(state.params):
        rows.append((_param_row(p, width, info.sent.get(p.name), i == info.selected),
                     i == info.selected))
    if state.presets:
        rows.append(("presets " + "  ".join(f"{i + 1}:{n}" for i, n in
                                             enumerate(state.presets[:9])), False))
    return rows


def _param_row(p: Param, width: int, sent: float | None, selected: bool) -> str:
    mark = ">" if selected else " "
    text = f"{mark} {p.title:<{width}}  {format_value(p.value):>7}"
    if sent is not None and abs(sent - p.value) > 1e-9:
        text += f" -> {format_value(sent)}"
    elif p.pending:
        text += "  (next segment)"
    if selected:
        text += f"   [{format_value(p.lo)}, {format_value(p.hi)}]"
    return text


class Hud:
    def __init__(self, theme: Theme, width: int, height: int) -> None:
        self.theme = theme
        self.batch = pyglet.graphics.Batch()
        self._status: list[pyglet.text.Label] = []
        self._params: list[pyglet.text.Label] = []
        self._size = (0, 0)
        self.font_size = 12
        self._column = 0
        self._help = self._label(HELP, theme.hud_dim)
        self._param_help = self._label(PARAM_HELP, theme.hud_dim)
        self.resize(width, height)

    def _label(self, text: str, colour: tuple[int, int, int, int]) -> pyglet.text.Label:
        return pyglet.text.Label(text, font_name=list(FONTS), font_size=self.font_size, color=colour,
                                 anchor_y="top", batch=self.batch)

    def resize(self, width: int, height: int) -> None:
        if (width, height) == self._size:
            return
        self._size = (width, height)
        self.font_size = max(9, round(12 * height / 720))
        for label in [*self._status, *self._params, self._help, self._param_help]:
            label.font_size = self.font_size
        self._place()

    @property
    def line_height(self) -> int:
        return round(self.font_size * 1.65)

    def _place(self) -> None:
        width, height = self._size
        margin = round(self.font_size * 1.2)
        for i, label in enumerate(self._status):
            label.position = (margin, height - margin - i * self.line_height, 0)
        texts = [lab for lab in (*self._params, self._param_help) if lab.text]
        widest = max((lab.content_width for lab in texts), default=0)
        column = max(margin, width - widest - margin)
        self._column = column
        self._param_help.position = (column, height - margin, 0)
        for i, label in enumerate(self._params):
            label.position = (column, height - margin - (i + 1) * self.line_height, 0)
        self._help.position = (margin, margin + self.line_height, 0)

    def update(self, state: ViewState, info: HudInfo) -> None:
        t = self.theme
        self._fill(self._status, [(s, t.hud_text) for s in status_lines(state, info)])
        rows = param_lines(state, info)
        changed = self._fill(self._params,
                             [(s, t.hud_selected if sel else t.hud_text) for s, sel in rows])
        help_text = PARAM_HELP if rows else ""
        if self._param_help.text != help_text:
            self._param_help.text = help_text
            changed = True
        if changed:     # the column follows the widest row, so nothing runs off the edge
            self._place()

    def _fill(self, pool: list[pyglet.text.Label],
              rows: list[tuple[str, tuple[int, int, int, int]]]) -> bool:
        """Put ``rows`` into the labels of ``pool``; True if any text changed."""
        changed = len(rows) > len(pool)
        while len(pool) < len(rows):
            pool.append(self._label("", self.theme.hud_text))
        if changed:
            self._place()
        for i, label in enumerate(pool):
            text, colour = rows[i] if i < len(rows) else ("", self.theme.hud_text)
            if label.text != text:
                label.text = text
                changed = True
            if tuple(label.color) != colour:
                label.color = colour
        return changed

    def draw(self) -> None:
        gl.glDisable(gl.GL_DEPTH_TEST)
        self.batch.draw()
