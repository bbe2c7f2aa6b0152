"""Pictures of smc's own objects: DOT for machines, value maps for bundles.

Environments draw themselves (:mod:`smc.envs.grid_picture`, on the canvas of
:mod:`smc.canvas`); this package draws what smc builds on top of them.
Submodules are imported on demand, so importing this package costs nothing.
"""

from __future__ import annotations

__all__: list[str] = []
