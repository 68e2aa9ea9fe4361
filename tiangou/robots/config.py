"""The ``robots`` section: which robot descriptions under ``conf/robots/`` are the source and target."""

from __future__ import annotations

from pydantic import Field

from tiangou.config import Section


class RobotsConfig(Section):
    """Which robots the transfer runs between (names of ``conf/robots/<name>.yaml``)."""

    source: str = Field("go1", description="Source robot (the one the motion was recorded on).")
    target: str = Field("tiangou", description="Target robot (the one the policy is trained for).")
    cards: list[str] = Field(default_factory=lambda: ["go1", "tiangou"], description="Robots `tiangou robots` describes.")
    load_margin: float = Field(0.2, ge=0, lt=1, description="Model card: the torque margin (fraction of the limit) the payload figure keeps.")
    payload_kg: float = Field(40.0, ge=0, description="Model card: the payload whose gear-ratio needs are reported (the paper's 40 kg).")
