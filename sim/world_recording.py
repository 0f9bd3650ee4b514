"""The static scene of a run recording: ``world/<name>`` boxes (floor, obstacles, table,
the object's initial pose) and a box drawn in a posed entity's frame (the object)."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from sim.recording_layout import entity_name, rgb_u8

Scene = tuple[np.ndarray, np.ndarray]  # the floor's centre and full size


def log_world(rec: rr.RecordingStream, boxes: list[tuple[str, Any, Any, Any]],
              scene: Scene | None) -> Scene | None:
    """Static boxes `(name, center_xyz, full_size_xyz, rgb)` under `world/<name>`; returns
    the scene's extent for the blueprint: the box named floor, else the first box seen."""
    for name, center, size, rgb in boxes:
        if name == "floor" or scene is None:
            scene = (np.asarray(center, dtype=np.float64), np.asarray(size, dtype=np.float64))
        rec.log(
            f"world/{entity_name(name)}",
            rr.Boxes3D(
                centers=[np.asarray(center, dtype=np.float64)],
                sizes=[np.asarray(size, dtype=np.float64)],
                colors=[rgb_u8(rgb)],
                fill_mode="solid",
            ),
            static=True,
        )
    return scene


def log_attached_box(rec: rr.RecordingStream, entity: str, full_size: Any, rgb: Any) -> None:
    """A static box in the local frame of `entity`, so it moves with that entity's poses."""
    rec.log(
        entity.strip("/"),
        rr.Boxes3D(
            half_sizes=[0.5 * np.asarray(full_size, dtype=np.float64)],
            colors=[rgb_u8(rgb)],
            fill_mode="solid",
        ),
        static=True,
    )
