"""Colours and sizes of the view, from the ``view:`` section of the config.

A ``Theme`` is a value; ``Theme.from_config`` reads the tunables (already
checked against ``live.config.schema``) and leaves the rest at these defaults.
The tunable ones default to the ``view:`` section's defaults
(``live.config.sections.ViewSection``), so none is stated twice.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from live.config.sections import ViewSection

RGB = tuple[float, float, float]
_VIEW = ViewSection()
_SIZES = ("trail_width_px", "path_width_px", "beat_flash_s")  # taken as named
_COLOURS = tuple(f.name.removeprefix("colour_") for f in fields(ViewSection)
                 if f.name.startswith("colour_"))              # colour_NAME -> NAME


@dataclass(frozen=True, slots=True)
class Theme:
    background: RGB = _VIEW.colour_background
    body: RGB = _VIEW.colour_body
    legs: RGB = (0.42, 0.45, 0.52)
    head: RGB = (0.80, 0.72, 0.62)
    eyes: RGB = (0.17, 0.10, 0.07)       # drawn on a head without a face of its own: dark brown
    right: RGB = _VIEW.colour_right     # the right arm leads the music: warm
    left: RGB = _VIEW.colour_left
    trail: RGB = _VIEW.colour_trail
    path: RGB = _VIEW.colour_path
    boundary: RGB = (1.00, 0.25, 0.45)
    floor_a: RGB = (0.13, 0.14, 0.18)
    floor_b: RGB = (0.17, 0.18, 0.23)
    accent: RGB = (0.55, 0.45, 0.18)     # the beat flash, added to the floor
    hud_text: tuple[int, int, int, int] = (225, 230, 240, 255)
    hud_dim: tuple[int, int, int, int] = (150, 155, 170, 255)
    hud_selected: tuple[int, int, int, int] = (255, 190, 90, 255)
    trail_width_px: float = _VIEW.trail_width_px   # at 720 px high; scales with the window
    path_width_px: float = _VIEW.path_width_px
    beat_flash_s: float = _VIEW.beat_flash_s       # the flash decays to a third in this time
    floor_extent_m: float = 6.0
    floor_tile_m: float = 0.5

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None) -> Theme:
        """Colours (``colour_NAME``) and sizes from the ``view:`` section."""
        view = ViewSection.from_config(config)
        changes: dict[str, Any] = {name: getattr(view, name) for name in _SIZES}
        changes.update({name: tuple(getattr(view, f"colour_{name}")) for name in _COLOURS})
        return cls(**changes)

    def part_colours(self) -> dict[str, RGB]:
        return {"body": self.body, "legs": self.legs, "head": self.head,
                "right": self.right, "left": self.left}
