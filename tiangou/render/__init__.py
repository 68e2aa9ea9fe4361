"""Headless videos of robots: tracks of poses filmed in PyBullet's TinyRenderer or MuJoCo's EGL renderer.

:mod:`~tiangou.render.track` (what is shown), :mod:`~tiangou.render.camera` (the tracking camera),
:mod:`~tiangou.render.bullet_scene` / :mod:`~tiangou.render.mujoco_scene` (the two renderers),
:mod:`~tiangou.render.overlay` (contacts, command, caption), :mod:`~tiangou.render.video` (encoders),
:mod:`~tiangou.render.film` (all of it into a file), :mod:`~tiangou.render.settings` (the settings).
"""
