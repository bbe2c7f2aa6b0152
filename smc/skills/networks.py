"""The networks of deep world value functions, chosen from the observation space.

A deep WVF maps an observation and the violated-constraint set ``c`` to the
values of every env action for every goal at once: one forward pass gives a
``(G, A)`` table, the same layout as a row of a tabular bundle (without the
terminate column, whose value is known exactly from the labels and is never
learned). Per-goal heads are what lets one batched update train every goal
on every stored transition (all-goal relabelling) at the cost of one pass.

:class:`NetworkSpec` is the architecture as plain data (it goes into the
bundle manifest, so a bundle rebuilds its networks without pickle); the
torch modules are built from it by :func:`build_pair`. The choice
(:func:`choose_network`):

========================  ===================================================
``Discrete(n)``           one-hot of the observation, then the MLP
``Box`` of rank 1         the vector as floats, then the MLP
``Box`` ``H x W x C``     a CNN, then the MLP: Mnih et al.'s (32 8x8/4,
                          64 4x4/2, 64 3x3/1) for sides of 36 pixels and
                          more, a compact one (16 3x3, 32 3x3/2; the first
                          with stride 3 from 24 pixels) for small images
an image whose env        a value-iteration network (below)
declares its view
geometry
========================  ===================================================

The violated set enters as ``|C|`` bits next to the features. Images are
scaled from ``[0, 255]`` to ``[0, 1]``.

**The value-iteration network** (``vin``; Tamar et al., NIPS 2016) is for
egocentric grid pictures whose env says where the cells and moves are
(:class:`~smc.envs.model.ViewGeometry`). Measured on Moving Targets
(benchmarks/deep.py fit), a CNN with an MLP head cannot fit world values
closely enough for a greedy skill machine (mean errors 0.07 where 0.02 is
needed): it must learn shortest paths from scratch for every placement of
the objects. The VIN is told the structure instead and learns only what is
local:

- a cell encoder (a convolution whose kernel and stride are the cell size,
  so each cell is read whole, then 1 x 1 convolutions) gives per cell
  ``wall(x)`` and ``pass(x)`` in ``[0, 1]`` (``pass`` is 0 where entering
  the cell changes the board, e.g. picks an object up), and, with the
  violated bits broadcast to every cell, the exit values ``A(x, g)`` in
  ``[0, 1]`` of every goal: what arriving in ``x`` is worth besides moving
  on (terminating there, or what a pickup leads to);
- ``K = iterations`` sweeps of value iteration, ``E(x) = (1 - wall(x)) *
  max(A(x), pass(x) * gamma * max over x's neighbours y of E(y))``, give
  ``Q(s, a) = gamma * (wall(n_a) * E(centre) + E(n_a))`` at the agent's
  neighbour ``n_a`` (a wall move stays put). Neighbours are taken
  cyclically on a wrapped view.

The recursion is computed from its five readout cells outwards rather than
for every goal: ``E(x) = max_y D(x, y) * A(y)`` where ``D(x, y)`` is the best
product of ``(1 - wall) * pass * gamma`` along a path of at most ``K``
steps (times ``1 - wall(y)``), which is goal-independent, so the sweeps run
on 5 maps instead of ``G``. With the true walls, passable cells and exit
values it is exact value iteration (tests/skills/test_vin.py checks it
against breadth-first search). Its ``Q_MIN`` has no weights: in an env that
never ends episodes itself (what declaring a view geometry promises),
never terminating is worth 0 and only terminating at the goal pays, so
``Q_MIN = (R_MIN / R_MAX) * Q_MAX`` exactly (0 with smc's rewards).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from smc.envs.model import ViewGeometry
from smc.errors import FormatError, InputError, LimitError
from smc.limits import (
    MAX_ACTIONS,
    MAX_CONSTRAINTS,
    MAX_GOALS,
    MAX_IMAGE_SIDE,
    MAX_LAYERS,
    MAX_OBSERVATIONS,
    MAX_VIN_ITERATIONS,
    MAX_WIDTH,
    check_range,
)
from smc.skills.goals import R_MAX, R_MIN

__all__ = [
    "KINDS",
    "NATURE_CONV",
    "VIN_ENCODER",
    "VIN_HIDDEN",
    "VIN_ITERATIONS",
    "NetworkSpec",
    "build_network",
    "build_pair",
    "choose_network",
    "encode_observations",
]

#: The torso kinds.
KINDS = ("onehot", "mlp", "cnn", "vin")

#: Value-iteration sweeps of the default VIN: paths of up to this many steps are planned (Moving Targets'
#: longest shortest path is 14 steps; objects in the way make detours).
VIN_ITERATIONS = 24
#: Channels of the VIN's cell encoder (one layer reading each cell whole, one 1 x 1).
VIN_ENCODER = (32, 32)
#: Hidden widths of the VIN's exit-value head (1 x 1 convolutions).
VIN_HIDDEN = (128,)

#: Mnih et al. (2015)'s convolutions: (channels, kernel, stride).
NATURE_CONV: tuple[tuple[int, int, int], ...] = ((32, 8, 4), (64, 4, 2), (64, 3, 1))


@dataclass(frozen=True)
class NetworkSpec:
    """One WVF network as plain data.

    Attributes:
        kind: ``onehot``, ``mlp``, ``cnn`` or ``vin`` (the torso).
        observation_shape: the observation's shape (``()`` for ``Discrete``).
        observation_size: ``n`` of a ``Discrete`` observation, else 0.
        conv: the CNN's ``(channels, kernel, stride)`` layers (``cnn``; for
            ``vin`` the cell encoder: the first with kernel and stride the
            cell size, the others 1 x 1).
        hidden: the widths of the MLP's hidden layers (``vin``: of the
            exit-value head).
        constraints: how many violated-constraint bits are inputs.
        goals: ``G``, the output heads.
        actions: ``A``, the env actions per head.
        scale: what image pixels are multiplied by (1/255 for uint8).
        geometry: the view's cells and moves (``vin`` only).
        iterations: value-iteration sweeps (``vin`` only).
        gamma: the discount the sweeps apply per step (``vin`` only, else 0).
    """

    kind: str
    observation_shape: tuple[int, ...]
    observation_size: int
    conv: tuple[tuple[int, int, int], ...]
    hidden: tuple[int, ...]
    constraints: int
    goals: int
    actions: int
    scale: float = 1.0
    geometry: ViewGeometry | None = None
    iterations: int = 0
    gamma: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"network kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        self._check_bounds()
        if self.kind in ("cnn", "vin") and (len(self.observation_shape) != 3 or not self.conv):
            raise InputError(f"a {self.kind.upper()} needs an H x W x C observation and at least one convolution")
        vin = self.kind == "vin"
        if vin != (self.geometry is not None) or vin != (self.iterations > 0) or vin != (0.0 < self.gamma < 1.0):
            raise InputError("a view geometry, value-iteration sweeps and a discount in (0, 1) go with a VIN, and only with one")
        if self.geometry is not None:
            _check_vin(self.geometry, self.observation_shape, self.conv, self.actions)

    def _check_bounds(self) -> None:
        """Every field within :mod:`smc.limits`: a manifest is a file anyone can write, and a network of it is
        allocated and run (a VIN's sweeps are one uninterruptible loop per forward pass)."""
        if len(self.observation_shape) > 3 or len(self.conv) > MAX_LAYERS or len(self.hidden) > MAX_LAYERS:
            raise LimitError(f"a network reads observations of rank at most 3 and has at most {MAX_LAYERS} layers")
        for size in self.observation_shape:
            check_range("observation_shape entries", size, 1, MAX_OBSERVATIONS)
        if self.kind in ("cnn", "vin"):
            for side in self.observation_shape[:2]:
                check_range("image sides", side, 1, MAX_IMAGE_SIDE)
        check_range("observation_size", self.observation_size, 0, MAX_OBSERVATIONS)
        for channels, kernel, stride in self.conv:
            check_range("conv channels", channels, 1, MAX_WIDTH)
            check_range("conv kernel", kernel, 1, MAX_IMAGE_SIDE)
            check_range("conv stride", stride, 1, MAX_IMAGE_SIDE)
        for width in self.hidden:
            check_range("hidden widths", width, 1, MAX_WIDTH)
        check_range("constraints", self.constraints, 0, MAX_CONSTRAINTS)
        check_range("goals", self.goals, 1, MAX_GOALS)
        check_range("actions", self.actions, 1, MAX_ACTIONS)
        check_range("iterations", self.iterations, 0, MAX_VIN_ITERATIONS)
        if not math.isfinite(self.scale) or self.scale <= 0:
            raise LimitError(f"scale must be a positive number, got {self.scale!r}")

    def to_json(self) -> dict[str, Any]:
        geometry = self.geometry
        return {
            "kind": self.kind,
            "observation_shape": list(self.observation_shape),
            "observation_size": self.observation_size,
            "conv": [list(layer) for layer in self.conv],
            "hidden": list(self.hidden),
            "constraints": self.constraints,
            "goals": self.goals,
            "actions": self.actions,
            "scale": self.scale,
            "geometry": None if geometry is None else {
                "cells": list(geometry.cells), "pixels": geometry.pixels, "centre": list(geometry.centre),
                "moves": [list(move) for move in geometry.moves], "wrap": geometry.wrap,
            },
            "iterations": self.iterations,
            "gamma": self.gamma,
        }

    @classmethod
    def from_json(cls, data: Any, where: str, version: int = 2) -> NetworkSpec:
        """Read :meth:`to_json` output; anything else is a FormatError naming ``where``.

        ``version`` is the manifest's: version 1 (before the VIN) has no
        ``geometry``, ``iterations`` and ``gamma``.
        """
        keys = {"kind", "observation_shape", "observation_size", "conv", "hidden", "constraints", "goals", "actions", "scale"}
        if version >= 2:
            keys |= {"geometry", "iterations", "gamma"}
        if not isinstance(data, dict) or set(data) != keys:
            raise FormatError(f"manifest field 'network' must have exactly {', '.join(sorted(keys))}", file=where)

        def ints(value: Any, name: str) -> tuple[int, ...]:
            if not isinstance(value, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
                raise FormatError(f"manifest field 'network.{name}' must be a list of integers", file=where)
            return tuple(value)

        conv = data["conv"]
        if not isinstance(conv, list) or not all(isinstance(layer, list) and len(layer) == 3 for layer in conv):
            raise FormatError("manifest field 'network.conv' must list [channels, kernel, stride] layers", file=where)
        layers = tuple((c, k, st) for c, k, st in (ints(layer, "conv") for layer in conv))
        for name in ("observation_size", "constraints", "goals", "actions"):
            if not isinstance(data[name], int) or isinstance(data[name], bool):
                raise FormatError(f"manifest field 'network.{name}' must be an integer", file=where)
        if not isinstance(data["scale"], (int, float)) or isinstance(data["scale"], bool) or not isinstance(data["kind"], str):
            raise FormatError("manifest fields 'network.kind' and 'network.scale' must be a name and a number", file=where)
        iterations, gamma = data.get("iterations", 0), data.get("gamma", 0.0)
        if not isinstance(iterations, int) or isinstance(iterations, bool):
            raise FormatError("manifest field 'network.iterations' must be an integer", file=where)
        if not isinstance(gamma, (int, float)) or isinstance(gamma, bool):
            raise FormatError("manifest field 'network.gamma' must be a number", file=where)
        geometry = data.get("geometry")
        if geometry is not None:
            fields = {"cells", "pixels", "centre", "moves", "wrap"}
            if not isinstance(geometry, dict) or set(geometry) != fields:
                raise FormatError(f"manifest field 'network.geometry' must have exactly {', '.join(sorted(fields))}", file=where)
            moves = geometry["moves"]
            if not isinstance(moves, list) or not all(isinstance(m, list) and len(m) == 2 for m in moves):
                raise FormatError("manifest field 'network.geometry.moves' must list [row step, column step] pairs", file=where)
            cells, centre = ints(geometry["cells"], "geometry.cells"), ints(geometry["centre"], "geometry.centre")
            pixels, wrap = geometry["pixels"], geometry["wrap"]
            if len(cells) != 2 or len(centre) != 2 or not isinstance(wrap, bool) or not isinstance(pixels, int) or isinstance(pixels, bool):
                raise FormatError("manifest field 'network.geometry' needs two cells, two centre coordinates, "
                                  "integer pixels and a true/false wrap", file=where)
        try:
            if geometry is not None:
                geometry = ViewGeometry(
                    (cells[0], cells[1]), pixels, (centre[0], centre[1]),
                    tuple((dr, dc) for dr, dc in (ints(m, "geometry.moves") for m in moves)), wrap,
                )
            return cls(
                kind=data["kind"], observation_shape=ints(data["observation_shape"], "observation_shape"),
                observation_size=data["observation_size"], conv=layers, hidden=ints(data["hidden"], "hidden"),
                constraints=data["constraints"], goals=data["goals"], actions=data["actions"], scale=float(data["scale"]),
                geometry=geometry, iterations=iterations, gamma=float(gamma),
            )
        except InputError as error:
            raise FormatError(f"manifest field 'network': {error.message}", file=where) from None

    def features(self) -> int:
        """Width of the torso's output (before the violated bits are appended; ``vin``: per cell)."""
        if self.kind == "vin":
            return self.conv[-1][0]
        if self.kind == "onehot":
            return self.observation_size
        if self.kind == "mlp":
            return int(np.prod(self.observation_shape))
        height, width, channels = self.observation_shape
        for out, kernel, stride in self.conv:
            height, width, channels = (height - kernel) // stride + 1, (width - kernel) // stride + 1, out
            if height < 1 or width < 1:
                raise InputError(f"the convolutions {list(self.conv)} do not fit a {self.observation_shape} image")
        return height * width * channels

    def parameter_shapes(self) -> dict[str, tuple[int, ...]]:
        """The shape of every parameter of :func:`build_pair`'s state dict, by name."""
        shapes: dict[str, tuple[int, ...]] = {}
        layers: list[tuple[str, tuple[int, ...], int]] = []  # (module path, weight shape, bias width)
        if self.kind == "vin":
            width = self.observation_shape[2] * self.conv[0][1] ** 2  # a cell's pixels, every channel
            for i, (out, _kernel, _stride) in enumerate(self.conv):
                layers.append((f"torso.{2 * i}", (out, width), out))
                width = out
            layers.append(("cells", (2, width), 2))
            width += self.constraints
            for i, size in enumerate((*self.hidden, self.goals)):
                layers.append((f"head.{2 * i}", (size, width), size))
                width = size
            # Q_MIN is derived from Q_MAX (module docstring): no weights of its own.
            for path, weight, bias in layers:
                shapes[f"q_max.{path}.weight"] = weight
                shapes[f"q_max.{path}.bias"] = (bias,)
            return shapes
        if self.kind == "cnn":
            channels = self.observation_shape[2]
            for i, (out, kernel, _stride) in enumerate(self.conv):
                layers.append((f"torso.{2 * i}", (out, channels, kernel, kernel), out))
                channels = out
        width = self.features() + self.constraints
        for i, size in enumerate((*self.hidden, self.goals * self.actions)):
            layers.append((f"head.{2 * i}", (size, width), size))
            width = size
        for network in ("q_max", "q_min"):
            for path, weight, bias in layers:
                shapes[f"{network}.{path}.weight"] = weight
                shapes[f"{network}.{path}.bias"] = (bias,)
        return shapes

    def describe(self) -> str:
        """One line, e.g. ``cnn 32x3/3-64x3/1 + mlp 256 -> 224 goals x 4 actions``."""
        torso = {
            "onehot": f"one-hot {self.observation_size}",
            "mlp": f"vector {'x'.join(map(str, self.observation_shape))}",
            "cnn": "cnn " + "-".join(f"{c}x{k}/{s}" for c, k, s in self.conv),
            "vin": "cells " + "-".join(f"{c}x{k}/{s}" for c, k, s in self.conv),
        }[self.kind]
        hidden = "x".join(map(str, self.hidden)) or "linear"
        if self.kind == "vin":
            return f"vin: {torso}, exits {hidden}, {self.iterations} sweeps -> {self.goals} goals x {self.actions} actions"
        return f"{torso} + mlp {hidden} -> {self.goals} goals x {self.actions} actions"


def _check_vin(geometry: ViewGeometry, shape: tuple[int, ...], conv: tuple[tuple[int, int, int], ...], actions: int) -> None:
    """A VIN's view must be whole cells, its encoder must read one cell per output, one move per action."""
    rows, columns = geometry.cells
    if shape[:2] != (rows * geometry.pixels, columns * geometry.pixels):
        raise InputError(f"a {rows} x {columns}-cell view of {geometry.pixels} pixels per cell is not a {shape} image")
    first, *rest = conv
    if first[1:] != (geometry.pixels, geometry.pixels) or any(layer[1:] != (1, 1) for layer in rest):
        raise InputError("a VIN's first convolution has kernel and stride the cell size, the others are 1 x 1")
    if len(geometry.moves) != actions:
        raise InputError(f"the view geometry has {len(geometry.moves)} moves for {actions} actions")


def choose_network(
    observation_space: spaces.Space,
    *,
    constraints: int,
    goals: int,
    actions: int,
    hidden: Sequence[int] | None = None,
    conv: Sequence[Sequence[int]] | None = None,
    geometry: ViewGeometry | None = None,
    kind: str | None = None,
    gamma: float = 0.9,
) -> NetworkSpec:
    """The default network for an observation space (see the module docstring's table).

    ``geometry`` is the env's view geometry, if it declares one; ``kind``
    asks for ``cnn`` or ``vin`` instead of the default choice for images;
    ``gamma`` is the discount a VIN plans with (the learner's).

    Raises:
        InputError: an observation space no network here reads (``Dict``,
            ``Tuple``, images of rank other than 3...), or a ``kind`` it
            cannot have.
    """
    if kind not in (None, "cnn", "vin"):
        raise InputError(f"network must be cnn or vin, got {kind!r}")
    image = isinstance(observation_space, spaces.Box) and len(observation_space.shape) == 3
    if kind is not None and not image:
        raise InputError(f"--network {kind} needs image observations, not {observation_space}")
    if kind == "vin" and geometry is None:
        raise InputError("a VIN needs an env that declares its view geometry (cells, pixels per cell, the agent's cell, "
                         "the moves)", hint="Moving Targets declares one for its default observations")
    widths = tuple(hidden) if hidden is not None else None
    if image and geometry is not None and kind != "cnn":
        assert isinstance(observation_space, spaces.Box)
        encoder = tuple(conv) if conv is not None else (
            (VIN_ENCODER[0], geometry.pixels, geometry.pixels), *((c, 1, 1) for c in VIN_ENCODER[1:])
        )
        layers = tuple((int(c), int(k), int(s)) for c, k, s in encoder)
        scale = 1.0 / 255.0 if observation_space.dtype == np.uint8 and float(np.max(observation_space.high)) > 1 else 1.0
        shape = tuple(int(n) for n in observation_space.shape)
        return NetworkSpec("vin", shape, 0, layers, widths or VIN_HIDDEN, constraints, goals, actions, scale,
                           geometry=geometry, iterations=VIN_ITERATIONS, gamma=gamma)
    if isinstance(observation_space, spaces.Discrete):
        return NetworkSpec("onehot", (), int(observation_space.n), (), widths or (256,), constraints, goals, actions)
    if isinstance(observation_space, spaces.Box):
        shape = tuple(int(n) for n in observation_space.shape)
        if len(shape) == 1:
            return NetworkSpec("mlp", shape, 0, (), widths or (256, 256), constraints, goals, actions)
        if len(shape) == 3:
            height, width, _channels = shape
            side = min(height, width)
            if conv is not None:
                layers = tuple((int(c), int(k), int(s)) for c, k, s in conv)
            elif side >= 36:
                layers = NATURE_CONV
            else:
                layers = ((16, 3, 3 if side >= 24 else 1), (32, 3, 2))
            scale = 1.0 / 255.0 if observation_space.dtype == np.uint8 and float(np.max(observation_space.high)) > 1 else 1.0
            default_hidden = (512,) if side >= 36 else (256,)
            return NetworkSpec("cnn", shape, 0, layers, widths or default_hidden, constraints, goals, actions, scale)
    raise InputError(
        f"no network reads observations of {observation_space}: deep primitives take Discrete, "
        "vector Box or H x W x C image Box observations",
        hint="wrap the env in a Gymnasium ObservationWrapper that flattens or renders it",
    )


def encode_observations(spec: NetworkSpec, observations: Any, torch: Any, device: Any) -> Any:
    """A batch of raw observations as the network's input tensor (on ``device``)."""
    array = np.asarray(observations)
    if spec.kind == "onehot":
        index = torch.as_tensor(array.astype(np.int64).reshape(-1), device=device)
        return torch.nn.functional.one_hot(index, spec.observation_size).float()
    tensor = torch.as_tensor(array, device=device).float()
    if spec.kind in ("cnn", "vin"):
        tensor = tensor.permute(0, 3, 1, 2)
        if spec.scale != 1.0:
            tensor = tensor * spec.scale
    return tensor


def build_network(spec: NetworkSpec, torch: Any) -> Any:
    """One network of ``spec`` with fresh weights: observations and violated bits -> ``(B, G, A)`` values.

    Each WVF is one (:func:`build_pair`); few-shot learning's ``Q_T`` is
    another, with machine states for goals and no violated bits.
    """
    if spec.kind == "vin":
        return _value_iteration_network(spec, torch)
    nn = torch.nn

    class WorldValueNetwork(nn.Module):  # type: ignore[name-defined]
        """Observation and violated bits -> ``(B, G, A)`` values."""

        def __init__(self) -> None:
            super().__init__()
            layers: list[Any] = []
            if spec.kind == "cnn":
                channels = spec.observation_shape[2]
                for out, kernel, stride in spec.conv:
                    layers += [nn.Conv2d(channels, out, kernel, stride), nn.ReLU()]
                    channels = out
                layers.append(nn.Flatten())
                self.torso = nn.Sequential(*layers)
            else:
                self.torso = nn.Flatten()
            head: list[Any] = []
            width = spec.features() + spec.constraints
            for size in spec.hidden:
                head += [nn.Linear(width, size), nn.ReLU()]
                width = size
            head.append(nn.Linear(width, spec.goals * spec.actions))
            self.head = nn.Sequential(*head)

        def forward(self, observations: Any, violated_bits: Any) -> Any:
            features = self.torso(observations)
            if spec.constraints:
                features = torch.cat([features, violated_bits], dim=1)
            return self.head(features).view(-1, spec.goals, spec.actions)

    return WorldValueNetwork()


def _value_iteration_network(spec: NetworkSpec, torch: Any) -> Any:
    """The VIN of the module docstring: observations and violated bits -> ``(B, G, A)`` values."""
    nn = torch.nn
    geometry = spec.geometry
    assert geometry is not None
    rows, columns = geometry.cells
    centre = geometry.centre
    inside = [0 <= centre[0] + dr < rows and 0 <= centre[1] + dc < columns for dr, dc in geometry.moves]
    if not geometry.wrap and not all(inside):
        raise InputError("on a view that does not wrap, every move from the agent's cell must stay in the view")
    # The readout cells: the agent's, then where each action leads.
    sources = [centre] + [((centre[0] + dr) % rows, (centre[1] + dc) % columns) for dr, dc in geometry.moves]
    flat = [r * columns + c for r, c in sources]
    gamma = spec.gamma
    cells = rows * columns

    pixels, depth = geometry.pixels, spec.observation_shape[2]
    sweep = _path_sweeps(geometry, spec.iterations, torch)

    class ValueIterationNetwork(nn.Module):  # type: ignore[name-defined]
        """Cells -> walls, passable cells and exit values -> K sweeps of value iteration -> ``(B, G, A)``.

        Every layer reads one cell (its first its ``pixels x pixels``
        patch), so they are linear layers over a channels-last
        ``(B, rows, columns, features)`` layout: the same as convolutions
        with kernel and stride the cell size and then 1 x 1, and faster.
        """

        def __init__(self) -> None:
            super().__init__()
            layers: list[Any] = []
            width = pixels * pixels * depth
            for out, _kernel, _stride in spec.conv:
                layers += [nn.Linear(width, out), nn.ReLU()]
                width = out
            self.torso = nn.Sequential(*layers)
            self.cells = nn.Linear(width, 2)
            head: list[Any] = []
            width += spec.constraints
            for size in spec.hidden:
                head += [nn.Linear(width, size), nn.ReLU()]
                width = size
            head.append(nn.Linear(width, spec.goals))
            self.head = nn.Sequential(*head)
            with torch.no_grad():
                # Start with open floor that passes (walls and pickups are what the data teaches),
                # so values reach far from the first update instead of vanishing after a few cells.
                self.cells.bias.copy_(torch.tensor([-3.0, 3.0]))
                head[-1].bias.fill_(-3.0)
            source = torch.zeros(1, len(flat), cells)
            source[0, torch.arange(len(flat)), torch.tensor(flat)] = 1.0
            self.register_buffer("source", source, persistent=False)

        def forward(self, observations: Any, violated_bits: Any) -> Any:
            batch = observations.shape[0]
            # (B, C, H, W) -> one row of pixels * pixels * C values per cell, channels last.
            patches = observations.reshape(batch, depth, rows, pixels, columns, pixels)
            patches = patches.permute(0, 2, 4, 3, 5, 1).reshape(batch, cells, pixels * pixels * depth)
            kinds, which = _distinct_rows(patches.reshape(batch * cells, -1), torch)
            if len(kinds) > cells:  # cells rarely repeat: read each one
                kinds, which = patches, None
            features = self.torso(kinds)  # (K, F) for K distinct cells, or (B, cells, F)
            wall, passable = torch.sigmoid(self.cells(features)).unbind(-1)
            if which is not None:
                which = which.view(batch, cells)
                wall, passable = wall[which], passable[which]
                features = features[None].expand(batch, -1, -1)
            if spec.constraints:
                features = torch.cat([features, violated_bits[:, None, :].expand(-1, features.shape[1], -1)], dim=2)
            exits = torch.sigmoid(self.head(features))  # (B, K or cells, G)
            return self.plan(wall, passable, exits, which)

        def plan(self, wall: Any, passable: Any, exits: Any, which: Any = None) -> Any:
            """``Q`` from per-cell walls and passable cells ``(B, cells)`` and exit values ``(B, K, G)``.

            ``which`` ``(B, cells)`` says which of the ``K`` exit values each
            cell has (``None``: ``K`` is the cells, in order). Cells that look
            alike have alike values (every layer reads one cell), so the
            best exit of a kind is its best-reached cell: exit values are
            computed once per kind of cell (Moving Targets shows 9), not
            once per cell.

            The sweeps are differentiated by :func:`_path_sweeps`, not by
            autograd: several times cheaper, and the same gradient.
            """
            batch = wall.shape[0]
            # The agent's own cell is open floor whatever it shows (the agent), and no exit: what standing
            # there is worth is what can be reached from it (its exit value would be a free number per
            # goal that the fit learns to put every value into, with the walls around it closed).
            elsewhere = self.source[0, 0] == 0
            wall = wall * elsewhere
            passable = torch.where(elsewhere, passable, 1.0)
            onward = ((1.0 - wall) * passable * gamma).view(batch, 1, cells)  # what a step from the cell keeps
            reach = sweep.apply(onward, self.source.expand(batch, -1, -1))  # (B, S, cells): best path weight from each readout
            paths = reach * ((1.0 - wall) * elsewhere)[:, None]  # (B, S, cells)
            if which is not None:  # the best-reached cell of each kind
                index = which[:, None].expand(-1, len(flat), -1)
                paths = paths.new_zeros(batch, len(flat), exits.shape[1]).scatter_reduce(2, index, paths, "amax")
            best = (paths[:, :, :, None] * exits[:, None]).amax(dim=2)  # (B, S, G): E at the readout cells
            bumps = wall[:, flat[1:]]  # (B, A): the move's cell is a wall, the agent stays
            here, there = best[:, :1], best[:, 1:]  # E at the agent's cell and at each move's
            return (gamma * (bumps[:, :, None] * here + there)).transpose(1, 2)

    return ValueIterationNetwork()


def _distinct_rows(rows: Any, torch: Any) -> tuple[Any, Any]:
    """The distinct rows of a float matrix and, for each row, which of them it is.

    Rows are grouped by a hash of their bits, then checked equal to their
    group's representative; any collision gives every row its own group,
    so the answer is always exact.
    """
    bits = rows.contiguous().view(torch.int32).long()
    weights = torch.arange(1, bits.shape[1] + 1, dtype=torch.int64, device=rows.device) * 0x9E3779B97F4A7C15 % (1 << 61) | 1
    keys = (bits * weights).sum(dim=1)
    _, which = torch.unique(keys, return_inverse=True)
    first = torch.empty(int(which.max()) + 1, dtype=torch.int64, device=rows.device)
    first.scatter_(0, which, torch.arange(len(which), device=rows.device))
    kinds = rows[first]
    if not torch.equal(kinds[which], rows):
        return rows, torch.arange(len(rows), device=rows.device)
    return kinds, which


def _path_sweeps(geometry: ViewGeometry, iterations: int, torch: Any) -> Any:
    """The sweeps of a VIN as an autograd function: ``(onward (B, 1, cells), start (B, S, cells)) -> reach``.

    ``reach[b, s, y]`` is the largest product of ``onward`` over the cells a
    path of at most ``iterations`` steps from the readout cell ``s`` leaves
    before arriving in ``y`` (1 at ``s`` itself): ``iterations`` rounds of
    ``reach = max(reach, max over neighbours z of reach(z) * onward(z))``,
    neighbours taken cyclically where the view wraps, nothing beyond its
    edges where it does not.

    Its gradient is computed on the best paths rather than by autograd
    through every round: ``reach(y)`` is the product of ``onward`` along
    the path that won it, so ``d reach(y) / d onward(z) = reach(y) /
    onward(z)`` for each cell ``z`` that path leaves, and the gradient of
    ``onward(z)`` sums ``grad(y) * reach(y)`` over the cells ``y`` whose path
    goes through ``z`` (its descendants in the tree of best
    predecessors), divided by ``onward(z)``. Summing over a tree of depth
    at most ``iterations`` is ``iterations`` scatter-adds, where autograd
    would replay every round's maxima; the result is the same (ties aside,
    where it picks one best path and autograd splits between them).
    """
    rows, columns = geometry.cells
    cells = rows * columns
    steps = ((-1, 0), (0, 1), (1, 0), (0, -1))
    # neighbour[y, d]: the cell one step in direction d from y; off a view that does not wrap, the extra cell `cells`.
    neighbour = torch.tensor([
        [
            ((r + dr) % rows) * columns + (c + dc) % columns
            if geometry.wrap or (0 <= r + dr < rows and 0 <= c + dc < columns) else cells
            for dr, dc in steps
        ]
        for r in range(rows) for c in range(columns)
    ])

    # The view with a border of one cell: the opposite edge's cells where it wraps, nothing (cell ``cells``) where not.
    bordered = torch.tensor([
        ((r - 1) % rows) * columns + (c - 1) % columns
        if geometry.wrap or (0 < r <= rows and 0 < c <= columns) else cells
        for r in range(rows + 2) for c in range(columns + 2)
    ])

    def neighbours(values: Any) -> Any:
        """``(B, S, cells)`` -> ``(B, S, cells, 4)``: each cell's four neighbours' values (0 beyond the edges)."""
        return torch.nn.functional.pad(values, (0, 1))[:, :, neighbour.to(values.device)]

    def best_neighbour(values: Any) -> Any:
        """``(B, S, cells)`` -> the largest of each cell's four neighbours' values (the sweeps' inner step)."""
        framed = torch.nn.functional.pad(values, (0, 1)).index_select(2, bordered.to(values.device))
        framed = framed.view(*values.shape[:2], rows + 2, columns + 2)
        north, south = framed[:, :, :-2, 1:-1], framed[:, :, 2:, 1:-1]
        west, east = framed[:, :, 1:-1, :-2], framed[:, :, 1:-1, 2:]
        return torch.maximum(torch.maximum(north, south), torch.maximum(west, east)).flatten(2)

    class PathSweeps(torch.autograd.Function):
        @staticmethod
        def forward(ctx: Any, onward: Any, start: Any) -> Any:
            reach = start.clone()
            for _ in range(iterations):
                torch.maximum(reach, best_neighbour(reach * onward), out=reach)
            best, direction = neighbours(reach * onward).max(dim=3)  # each cell's best predecessor at the fixed point
            # Readout cells and cells no path reaches have no predecessor: their parent is the extra cell.
            root = (start > 0) | (best < reach) | (reach <= 0)
            parent = torch.where(root, cells, neighbour.to(reach.device)[torch.arange(cells, device=reach.device), direction])
            ctx.save_for_backward(onward, reach, parent)
            return reach

        @staticmethod
        def backward(ctx: Any, grad: Any) -> Any:
            onward, reach, parent = ctx.saved_tensors
            own = grad * reach  # d L / d log reach(y)
            below = torch.zeros(*own.shape[:2], cells + 1, dtype=own.dtype, device=own.device)
            for _ in range(iterations):  # the sum over each cell's strict descendants, one tree level per round
                below = torch.zeros_like(below).scatter_add_(2, parent, own + below[:, :, :cells])
            return below[:, :, :cells].sum(dim=1, keepdim=True) / onward.clamp(min=1e-12), None

    return PathSweeps


def build_pair(spec: NetworkSpec, torch: Any) -> Any:
    """A module holding the two networks, ``q_max`` and ``q_min``, with fresh weights.

    ``pair.both(inputs, bits)`` gives both outputs; ``pair.derived`` names
    the networks computed from the other rather than learned (a VIN's
    ``q_min``), which learners skip.
    """
    nn = torch.nn
    ratio = R_MIN / R_MAX

    class WorldValuePair(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.q_max = build_network(spec, torch)
            if spec.kind == "vin":
                self.derived: tuple[str, ...] = ("q_min",)
            else:
                self.q_min = build_network(spec, torch)
                self.derived = ()

        def __getattr__(self, name: str) -> Any:
            if name == "q_min" and spec.kind == "vin":
                return lambda inputs, bits: self.q_max(inputs, bits) * ratio
            return super().__getattr__(name)

        def both(self, inputs: Any, bits: Any) -> tuple[Any, Any]:
            q_max = self.q_max(inputs, bits)
            return q_max, (q_max * ratio if self.derived else self.q_min(inputs, bits))

    return WorldValuePair()
