"""The ``robots`` section: which robot descriptions under ``conf/robots/`` are the source and target."""

from __future__ import annotations

from pydantic import Field

from tiangou.config import Section


class RobotsConfig(Section):
    """Which robots the transfer runs between (names of ``conf/robots/<name>.yaml``)."""

    source: str = Field("go1", description="Source robot (the one the motion was recorded on).")
    target: str = Field("tiangou", description="Target robot (the one the policy is trained for).")
    cards: list[str] = Field(default_factory=lambda: ["go1", "tiangou"], description="Robots `tiangou robots` describes.")
