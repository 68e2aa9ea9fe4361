"""The ``pick`` stage's task: the final training's checkpoints walked through the robot agent, the best one kept.

:func:`pick_task` (cached by the checkpoints' SHA-256 and the sections it reads) calls
:func:`tiangou.evaluate.pick.pick_checkpoint` in one MLflow run (``pick``): the table of every walked checkpoint
(``pick/checkpoints.csv``, and per iteration the metrics ``pick.survival``, ``pick.tracking_error`` and each
cross-check simulator's), the pick as the tags ``pick.iteration``, ``pick.rule`` and ``pick.checkpoint``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from tasks.stage_store import stage_task
from tasks.tracking import tracked_run
from tiangou.config import section_of
from tiangou.deploy.config import DeployConfig
from tiangou.evaluate.config import EvaluateConfig
from tiangou.evaluate.pick import PickConfig
from tiangou.go1.config import GaitsConfig
from tiangou.learn import PPOConfig
from tiangou.sim.config import EnvConfig


@stage_task("pick-checkpoint")
def pick_task(checkpoints: list[Path], iterations: list[int], ppo: PPOConfig, env: EnvConfig, clip_paths: list[Path],
              pick: PickConfig, evaluate: EvaluateConfig, deploy: DeployConfig, gaits: GaitsConfig,
              _experiment: str = "tiangou-train", _parent_run_id: str | None = None) -> dict[str, Any]:
    """Walk ``checkpoints`` (of training iterations ``iterations``) on the joystick sequence and pick one by
    ``pick.rule``; returns the pick (``checkpoint``, ``iteration``, ``best`` row), every row and the run id."""
    import pandas as pd

    from tiangou.evaluate.pick import describe, pick_checkpoint, sequence_only, walk_checkpoint
    from tiangou.evaluate.suite import EvaluationSections

    p, e, pc = section_of(PPOConfig, ppo), section_of(EnvConfig, env), section_of(PickConfig, pick)
    sections = EvaluationSections(evaluate=sequence_only(section_of(EvaluateConfig, evaluate), pc.cross_check, pc.switches),
                                  deploy=section_of(DeployConfig, deploy), gaits=section_of(GaitsConfig, gaits))
    with tracked_run(_experiment, "pick", parent_run_id=_parent_run_id,
                     tags={"stage": "pick", "pick.rule": pc.rule, "pick.walked": len(checkpoints)}) as run:
        def on_row(row: dict[str, Any]) -> None:
            if "error" in row:
                return
            run.log_metrics({f"pick.{k}": float(v) for k, v in row.items()
                             if k in ("tracked", "switches_held") or k.endswith(("survival", "tracking_error"))}, step=int(row["iteration"]))

        with tempfile.TemporaryDirectory(prefix="pick_") as work:
            out = pick_checkpoint(list(zip(iterations, [Path(c) for c in checkpoints], strict=True)),
                                  lambda it, path, d: walk_checkpoint(path, p, e, clip_paths, sections, d),
                                  work, pc.rule, on_row=on_row)
        run.log_text(pd.DataFrame(out.rows).to_csv(index=False), "pick/checkpoints.csv")
        run.set_tags({"pick.iteration": out.iteration, "pick.checkpoint": str(out.checkpoint),
                      "pick.best": describe(out.best)})
        run.log_metrics({"pick.seconds": out.seconds})
        return {"checkpoint": str(out.checkpoint), "iteration": out.iteration, "rule": pc.rule,
                "best": out.best, "rows": out.rows, "seconds": out.seconds, "mlflow_run_id": run.run_id}
