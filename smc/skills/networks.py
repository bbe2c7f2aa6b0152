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
========================  ===================================================

The violated set enters as ``|C|`` bits next to the features. Images are
scaled from ``[0, 255]`` to ``[0, 1]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from smc.errors import FormatError, InputError

__all__ = ["KINDS", "NATURE_CONV", "NetworkSpec", "build_network", "build_pair", "choose_network", "encode_observations"]

#: The torso kinds.
KINDS = ("onehot", "mlp", "cnn")

#: Mnih et al. (2015)'s convolutions: (channels, kernel, stride).
NATURE_CONV: tuple[tuple[int, int, int], ...] = ((32, 8, 4), (64, 4, 2), (64, 3, 1))


@dataclass(frozen=True)
class NetworkSpec:
    """One WVF network as plain data.

    Attributes:
        kind: ``onehot``, ``mlp`` or ``cnn`` (the torso).
        observation_shape: the observation's shape (``()`` for ``Discrete``).
        observation_size: ``n`` of a ``Discrete`` observation, else 0.
        conv: the CNN's ``(channels, kernel, stride)`` layers (``cnn`` only).
        hidden: the widths of the MLP's hidden layers.
        constraints: how many violated-constraint bits are inputs.
        goals: ``G``, the output heads.
        actions: ``A``, the env actions per head.
        scale: what image pixels are multiplied by (1/255 for uint8).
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

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"network kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.goals < 1 or self.actions < 1 or self.constraints < 0 or any(h < 1 for h in self.hidden):
            raise InputError("a network needs at least one goal and action, and positive hidden widths")
        if self.kind == "cnn" and (len(self.observation_shape) != 3 or not self.conv):
            raise InputError("a CNN needs an H x W x C observation and at least one convolution")

    def to_json(self) -> dict[str, Any]:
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
        }

    @classmethod
    def from_json(cls, data: Any, where: str) -> NetworkSpec:
        """Read :meth:`to_json` output; anything else is a FormatError naming ``where``."""
        keys = {"kind", "observation_shape", "observation_size", "conv", "hidden", "constraints", "goals", "actions", "scale"}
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
        try:
            return cls(
                kind=data["kind"], observation_shape=ints(data["observation_shape"], "observation_shape"),
                observation_size=data["observation_size"], conv=layers, hidden=ints(data["hidden"], "hidden"),
                constraints=data["constraints"], goals=data["goals"], actions=data["actions"], scale=float(data["scale"]),
            )
        except InputError as error:
            raise FormatError(f"manifest field 'network': {error.message}", file=where) from None

    def features(self) -> int:
        """Width of the torso's output (before the violated bits are appended)."""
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
        }[self.kind]
        hidden = "x".join(map(str, self.hidden)) or "linear"
        return f"{torso} + mlp {hidden} -> {self.goals} goals x {self.actions} actions"


def choose_network(
    observation_space: spaces.Space,
    *,
    constraints: int,
    goals: int,
    actions: int,
    hidden: Sequence[int] | None = None,
    conv: Sequence[Sequence[int]] | None = None,
) -> NetworkSpec:
    """The default network for an observation space (see the module docstring's table).

    Raises:
        InputError: an observation space no network here reads (``Dict``,
            ``Tuple``, images of rank other than 3...).
    """
    widths = tuple(hidden) if hidden is not None else None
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
    if spec.kind == "cnn":
        tensor = tensor.permute(0, 3, 1, 2)
        if spec.scale != 1.0:
            tensor = tensor * spec.scale
    return tensor


def build_network(spec: NetworkSpec, torch: Any) -> Any:
    """One network of ``spec`` with fresh weights: observations and violated bits -> ``(B, G, A)`` values.

    Each WVF is one (:func:`build_pair`); few-shot learning's ``Q_T`` is
    another, with machine states for goals and no violated bits.
    """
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


def build_pair(spec: NetworkSpec, torch: Any) -> Any:
    """A module holding the two networks, ``q_max`` and ``q_min``, with fresh weights."""
    nn = torch.nn

    class WorldValuePair(nn.Module):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()
            self.q_max = build_network(spec, torch)
            self.q_min = build_network(spec, torch)

    return WorldValuePair()
