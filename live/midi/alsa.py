"""Whether ALSA MIDI can work here: its sequencer device."""
from __future__ import annotations

import os

ALSA_SEQ_DEVICE = "/dev/snd/seq"


def alsa_unavailable_reason() -> str | None:
    if os.name == "posix" and os.uname().sysname == "Linux" and not os.path.exists(ALSA_SEQ_DEVICE):
        return f"ALSA MIDI is unavailable: {ALSA_SEQ_DEVICE} does not exist (no sound card or snd-seq not loaded)"
    return None
