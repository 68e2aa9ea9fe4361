"""tiangou: policy transfer from Unitree Go1 to the heavy wheel-legged robot Tiangou.

The library is pure Python (numpy, PyBullet, torch): it never imports Prefect or MLflow, so every
piece can be used from a notebook alone. Orchestration lives in ``tasks/`` and ``flows/``.
"""

__version__ = "0.1.0"
