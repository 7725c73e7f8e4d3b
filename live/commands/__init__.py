"""The CLI commands, one module each (live/cli.py imports only the one named)."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.commands.checks import (
        Bounded,
        CorpusInput,
        MidiFile,
        Name,
        Numbers,
        OutputFile,
        OutputFolder,
        RigArg,
        Setting,
        Size,
    )
    from live.commands.outputs import save
    from live.commands.render import FPS

__all__ = ["Bounded", "CorpusInput", "FPS", "MidiFile", "Name", "Numbers", "OutputFile",
           "OutputFolder", "RigArg", "Setting", "Size", "save"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
