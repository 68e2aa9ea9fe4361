"""The agent builds exactly the training env's observation (same functions, same reference rows)."""

from __future__ import annotations

import numpy as np

from tiangou.config import load_config
from tiangou.deploy.bundle import read_bundle
from tiangou.deploy.reference import ReferencePlayer
from tiangou.deploy.wire import RobotState
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.observations import critic_size, fill_observations
from tiangou.transforms import quat_to_matrix, yaw_of


def test_agent_observation_equals_the_env_observation(tiny_bundle, tiangou_spec):
    from tiangou.learn.setup import reference_clips

    data, layout = tiny_bundle
    bundle = read_bundle(data)
    env_cfg = load_config().env
    batch = ImitationBatch(reference_clips([], "tiangou"), 1, env_cfg, tiangou_spec, seed=0)
    try:
        for frame in (0, 17, 60):
            batch.set_reference_state(0, 0, frame)
            batch.worlds.read_state()
            batch.action[:] = 0.0
            batch._observe(np.array([batch.row[0]]))
            env_obs = batch.policy_obs[0].copy()

            w = batch.worlds
            st = RobotState(q=w.q[0].copy(), dq=w.dq[0].copy(), pos=w.pos[0].copy(), quat=w.quat[0].copy(),
                            lin_vel=w.lin_vel[0].copy(), ang_vel=w.ang_vel[0].copy(),
                            contact=w.foot_contact[0].astype(float), t_joint=0.0, t_base=0.0)
            player = ReferencePlayer(bundle.clips, layout["ref_horizon"])
            player.frame = frame
            fixed, future = player.rows(st.pos, float(yaw_of(st.quat)))  # command_source=clip
            out = np.zeros((1, critic_size(len(layout["ref_horizon"]))), dtype=np.float32)
            fill_observations(out, st.as_row()[None], quat_to_matrix(st.quat)[None], st.contact[None],
                              np.zeros((1, 12)), fixed[None], future[None])
            agent_obs = out[0, :layout["obs_dim"]]
            assert agent_obs.shape == env_obs.shape
            np.testing.assert_allclose(agent_obs, env_obs, atol=2e-4, err_msg=f"frame {frame}")
    finally:
        batch.close()
