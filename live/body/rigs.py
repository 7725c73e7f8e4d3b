"""Loading a rig, whatever it is: a bundled rig's name, a rig YAML file
(live/body/rig.py) or a VRM avatar (live/body/vrm.py), whose body volume is
then measured on its skinned mesh (live/body/volume.py). Above the modules it
dispatches to, so none of them imports another to load one."""
from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

from live.body.rig import AVATAR_SUFFIXES, Rig, load_rig_file
from live.body.skin import SkinError, load_skinned
from live.body.volume import mesh_volume
from live.body.vrm import AvatarRig, load_vrm_rig

log = logging.getLogger(__name__)


def load_rig(name_or_path: str | Path) -> Rig:
    """A bundled rig by name ('adult', 'child', 'tall'), a rig YAML file, or a
    VRM avatar (``.vrm``/``.glb``, VRM 0.x or 1.0).

    Raises RigError with a one-line message naming the file and the problem."""
    if str(name_or_path).lower().endswith(AVATAR_SUFFIXES):
        avatar = load_vrm_rig(name_or_path)
        return replace(avatar, volume_radii=_mesh_radii(Path(name_or_path), avatar) or None)
    return load_rig_file(name_or_path)


def _mesh_radii(path: Path, rig: AvatarRig) -> dict[str, float]:
    """The body volume measured on the avatar's skinned mesh; empty when the
    meshes cannot be read: the rig then derives its volume from its
    proportions (the view says why, drawing capsules)."""
    try:
        return mesh_volume(load_skinned(path), rig)
    except SkinError as err:
        log.info("%s; the body volume comes from the rig's proportions", err)
        return {}
