"""The robots stage: write a robot's URDF, compute its model card, check it stands; log both."""

from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import Any

from tasks.stage_store import stage_task
from tasks.tracking import tracked_run


@stage_task("robot-card")
def robot_card(robot_yaml: Path, _experiment: str, _parent_run_id: str | None = None, load_margin: float = 0.2,
               payload_kg: float = 40.0) -> dict[str, Any]:
    """Model card of the robot described by ``robot_yaml`` (a path), with a 2 s stand check; ``load_margin`` and
    ``payload_kg``: the load capacity's (``robots`` section)."""
    # here, not at the top: a cache hit reads the stored card and loads no simulator
    from tiangou.robots import load_robot
    from tiangou.robots.model_card import model_card
    from tiangou.robots.stand import stand

    spec = load_robot(robot_yaml)
    with tracked_run(_experiment, f"robot:{spec.name}", parent_run_id=_parent_run_id, tags={"stage": "robots"}) as run:
        card = model_card(spec, load_margin, payload_kg)
        result = stand(spec, seconds=2.0)
        card["stand_check"] = {"seconds": 2.0, "max_height_deviation_m": round(result.max_deviation, 5),
                               "peak_torque_nm": round(result.peak_torque, 3)}
        run.log_dict(card, f"model_cards/{spec.name}.json")
        run.log_artifact(spec.urdf_path, "urdf")
        run.log_artifact(spec.source, "robot_yaml")
        run.log_metrics({"mass_kg": card["mass_kg"], "body_leg_ratio": card["body_leg_ratio"],
                         "standing_height_m": card["standing_height_m"],
                         "stand_max_deviation_m": result.max_deviation,
                         **{f"load.{st['stance']}.max_torque_ratio".replace(" ", "_").replace("(", "").replace(")", "")
                            .replace("+", "_"): st["max_torque_ratio"] for st in card["load"]["stances"]},
                         "load.rear_share": card["load"]["rear_share"]})
        card["mlflow_run_id"] = run.run_id
        card["computed_by"] = {"host": socket.gethostname(), "pid": os.getpid()}
        return card
