"""Pictures: DOT for machines, images for grids and values.

Submodules are imported on demand (``smc.viz.grid`` needs Pillow), so
importing this package costs nothing.
"""

from __future__ import annotations

__all__: list[str] = []
