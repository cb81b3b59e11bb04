"""Graph-level settings: frame range, frame rate and the default output node."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

from nodegraph_morph.params import Param

__all__ = ["SETTING_PARAMS", "Settings"]

#: Declarations used to validate settings from Python and from files.
SETTING_PARAMS: dict[str, Param] = {
    "frame_start": Param("frame_start", "float", 1.0, "first frame of the animation"),
    "frame_end": Param("frame_end", "float", 48.0, "last frame of the animation"),
    "fps": Param("fps", "float", 24.0, "frames per second", minimum=1e-3, maximum=1000.0),
    "output": Param(
        "output", "string", None, "id of the node evaluated by default", optional=True
    ),
}


@dataclass(frozen=True)
class Settings:
    """Immutable graph settings. Frames are floats; ``frame_end >= frame_start``."""

    frame_start: float = 1.0
    frame_end: float = 48.0
    fps: float = 24.0
    output: str | None = None

    @classmethod
    def validated(cls, values: dict[str, Any], base: Settings | None = None) -> Settings:
        """Settings from ``values`` (a partial dict) over ``base``; ``ValueError`` names the key."""
        merged = asdict(base or cls())
        for key, value in values.items():
            if key not in SETTING_PARAMS:
                raise ValueError(f"unknown setting '{key}' (known: {', '.join(SETTING_PARAMS)})")
            try:
                merged[key] = SETTING_PARAMS[key].validate(value)
            except ValueError as exc:
                raise ValueError(f"setting '{key}': {exc}") from None
        if merged["frame_end"] < merged["frame_start"]:
            raise ValueError(
                f"setting 'frame_end' ({merged['frame_end']:g}) is before "
                f"'frame_start' ({merged['frame_start']:g})"
            )
        return cls(**merged)

    def with_values(self, **values: Any) -> Settings:
        return Settings.validated(values, base=self)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def replace(self, **values: Any) -> Settings:
        return replace(self, **values)
