"""``copper bench``: Copper's renderer against brute force and the original's generated-shader method.

Scenes (``scenes``), the original's method as a baseline (``seed``, ``seed_code``, the ``seed_*.wgsl``
templates), frame timing (``timing``), edit latency (``edits``), the run (``runner``), its table and JSON
(``report``) and the plot (``plot``). The seed modes live here only as baselines, never in the user renderer.
"""

from .runner import Config, run

__all__ = ["Config", "run"]
