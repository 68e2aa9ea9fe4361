"""Deployment over LCM: the wire types, the policy push, the robot-side agent and a simulated robot.

- :mod:`~tiangou.deploy.wire`: channels, joint order and signs, message ↔ array conversions;
- :mod:`~tiangou.deploy.bundle`: what is pushed (policy, reference clips, layout);
- :mod:`~tiangou.deploy.signing`: the shared key and manifest signatures;
- :mod:`~tiangou.deploy.push`: the push protocol, both ends;
- :mod:`~tiangou.deploy.agent`: the robot-side agent (control loop, reference, safety);
- :mod:`~tiangou.deploy.sim_robot`: PyBullet Tiangou behind the same wire;
- :mod:`~tiangou.deploy.joystick`: ``rc_command`` from scripts or the keyboard.

No Prefect or MLflow here: ``tasks/deploy.py`` fetches from the registry and records deployments.
"""
