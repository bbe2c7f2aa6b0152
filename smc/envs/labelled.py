"""Make any Gymnasium env speak smc's labelling protocol.

The protocol: an smc-ready env has an ordered ``propositions`` tuple and puts
the true ones, as a ``frozenset[str]``, in ``info["labels"]`` after ``reset``
and after every ``step``. The labels from ``reset`` are those of the start
state, which reward machines do not read (docs/THEORY.md section 1); they are
there so that a runtime can show them and track constraints from the start.

:class:`Labelled` adds the protocol to an env that lacks it, given a
*labeller* ``labeller(obs, info) -> Iterable[str]``; after a step, ``info``
also holds the step's ``"reward"``, for envs whose events only the reward or
info show (on an env with a tabular model the labels must follow from the
observation alone, as the model labels states). A labeller may carry a
``propositions`` attribute so that callers need not repeat them, and a
``for_env(env) -> labeller`` attribute when it must read the env it labels
(FrozenLake's labeller reads the env's own map, so it labels FrozenLake8x8
and custom maps too).
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import os
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from smc.envs.model import (
    START_OPTION,
    LabellingWrapper,
    TabularModel,
    model_of,
    reachable_labels,
    toy_text_model,
)
from smc.errors import InputError

__all__ = ["Labeller", "Labelled", "check_propositions", "import_user_module", "labeller_name", "load_labeller"]

#: ``labeller(obs, info)`` returns the names of the propositions true in ``obs``.
Labeller = Callable[[Any, dict[str, Any]], Iterable[str]]

_NAME = re.compile(r"[a-z_][a-z0-9_]*\Z")


def labeller_name(labeller: Callable[..., Any]) -> str:
    """``module:qualified.name`` of a labeller, as used in error messages and ``--labeller``."""
    module = getattr(labeller, "__module__", None)
    name = getattr(labeller, "__qualname__", None) or type(labeller).__qualname__
    return f"{module}:{name}" if module else name


def check_propositions(propositions: Iterable[str], *, source: str) -> tuple[str, ...]:
    """Validate an ordered list of proposition names and return it as a tuple.

    Names are lowercase identifiers (docs/TASKS.md), so they can never be read as
    an LTL operator (``X``, ``F``, ``G``, ``U`` ...); ``true`` and ``false``
    are constants, not propositions.
    """
    if isinstance(propositions, str):
        raise InputError(f"propositions of {source} must be a sequence of names, not the string {propositions!r}")
    names = tuple(propositions)
    if not names:
        raise InputError(f"{source} declares no propositions")
    for name in names:
        if not isinstance(name, str) or not _NAME.match(name) or name in ("true", "false"):
            raise InputError(
                f"bad proposition name {name!r} in {source}: use lowercase letters, digits and _ "
                "(not starting with a digit, not true/false)"
            )
    duplicate = next((n for i, n in enumerate(names) if n in names[:i]), None)
    if duplicate is not None:
        raise InputError(f"proposition {duplicate!r} is declared twice in {source}")
    return names


class Labelled(LabellingWrapper):
    """Add ``propositions`` and ``info["labels"]`` to any env, from a labeller.

    Args:
        env: the env to label.
        labeller: ``labeller(obs, info) -> Iterable[str]``, called after
            ``reset`` and after every ``step`` with that call's observation
            and info (after a step, with the step's ``"reward"`` added).
        propositions: the ordered propositions; defaults to
            ``labeller.propositions``.

    Raises:
        InputError: when no propositions are known, when they are malformed,
            and (from ``reset``/``step``) when the labeller raises, returns
            a name that is not one of the propositions, or labels a state
            otherwise than the model does.

    If the wrapped env has a tabular model (an smc env, or a toy-text env
    such as FrozenLake with its ``P`` table), :meth:`model` relabels it by
    calling the labeller once per state with ``info={}``: the labeller of
    such an env must depend on the observation alone, and a step it labels
    otherwise is refused.

    Example:
        >>> import gymnasium
        >>> from smc.envs import Labelled
        >>> def goal(obs, info):
        ...     return {"goal"} if obs == 47 else ()
        >>> env = Labelled(gymnasium.make("CliffWalking-v1"), goal, ["goal"])
        >>> env.reset(seed=0)[1]["labels"]
        frozenset()
    """

    def __init__(
        self,
        env: gymnasium.Env,
        labeller: Labeller,
        propositions: Sequence[str] | None = None,
    ) -> None:
        super().__init__(env)
        if not callable(labeller):
            raise InputError(f"labeller {labeller!r} is not callable")
        bind = getattr(labeller, "for_env", None)
        if callable(bind):  # a labeller that reads the env itself (FrozenLake's map)
            labeller = bind(env)
        self.labeller = labeller
        self.labeller_name = labeller_name(labeller)
        if propositions is None:
            propositions = getattr(labeller, "propositions", None)
            if propositions is None:
                raise InputError(
                    f"labeller {self.labeller_name} has no propositions attribute; give the propositions explicitly"
                )
        self.propositions: tuple[str, ...] = check_propositions(propositions, source=f"labeller {self.labeller_name}")
        self._known = frozenset(self.propositions)
        self._model: TabularModel | None = None
        self._model_known = False  # whether _model is derived (None there: the env has no model)

    def label(self, obs: Any, info: dict[str, Any]) -> frozenset[str]:
        """Run the labeller and check what it returns."""
        try:
            result = self.labeller(obs, info)
        except (Exception, SystemExit) as error:  # a user's function: any failure, even sys.exit, is bad input
            raise InputError(
                f"labeller {self.labeller_name} failed on observation {obs!r}: {type(error).__name__}: {error}"
            ) from error
        if isinstance(result, str):
            raise InputError(
                f"labeller {self.labeller_name} returned the string {result!r}; "
                f"return a set of names, e.g. {{{result!r}}}"
            )
        try:
            labels = frozenset(result)
        except TypeError:
            raise InputError(
                f"labeller {self.labeller_name} returned {result!r}, not an iterable of proposition names"
            ) from None
        unknown = labels - self._known
        if unknown:
            bad = sorted(unknown, key=repr)[0]
            raise InputError(
                f"labeller {self.labeller_name} returned {bad!r}, which is not one of its propositions "
                f"({', '.join(self.propositions)})"
            )
        return labels

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset the env; ``info["labels"]`` are the start state's (not read by reward machines).

        ``options={"start_state": s}`` starts a toy-text env in ``s`` even
        though its own ``reset`` ignores the option (:meth:`_start_in`).
        """
        obs, info = self.env.reset(seed=seed, options=options)
        start = None if options is None else options.get(START_OPTION)
        if start is not None and obs != start:
            obs, info = self._start_in(start, obs, info)
        info = dict(info)
        info["labels"] = self._state_labels(obs, self.label(obs, info))
        return obs, info

    def _start_in(self, start: Any, obs: Any, info: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        """Move a just-reset toy-text env to state ``start``, as its ``P`` table (the model smc derives) knows it.

        FrozenLake, CliffWalking and Taxi ignore ``reset``'s options, yet smc
        offers their start states as a model's (``--all-starts``). Their
        whole state is ``unwrapped.s`` (what ``step`` reads) and their
        observation is ``int(s)``, so setting it is a true start there; the
        observation is read back from the env, so a start it did not take is
        still seen (and refused) by the caller. Other envs are left as they
        started.
        """
        unwrapped = self.env.unwrapped
        if model_of(self.env) is not None or toy_text_model(unwrapped) is None or not hasattr(unwrapped, "s"):
            return obs, info
        model = self.model()
        assert model is not None  # a toy-text env has one
        if start not in model.start_states:
            return obs, info
        unwrapped.s = int(start)
        info = dict(info)
        mask = getattr(unwrapped, "action_mask", None)
        if callable(mask) and "action_mask" in info:  # Taxi's info describes the state it started in
            info["action_mask"] = mask(unwrapped.s)
        return int(unwrapped.s), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env and label the state it entered."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        info["labels"] = self._state_labels(obs, self.label(obs, {**info, "reward": reward}))
        return obs, reward, terminated, truncated, info

    def _state_labels(self, obs: Any, labels: frozenset[str]) -> frozenset[str]:
        """``labels``, after checking they are the ones the derived model gives the state ``obs``.

        The model labels each state by calling the labeller with ``info={}``;
        a labeller that reads the step's reward or info labels an event
        instead (CliffWalking's fall returns the agent to the start, seen only
        in the reward), which no per-state model can carry: solvers, value
        iteration and the optimal yardstick would all be wrong, so it is
        refused at the first step that shows the difference.
        """
        model = self.model()
        if model is None or not isinstance(obs, (int, np.integer)) or labels == model.labels[obs]:
            return labels
        shown = "{" + ", ".join(sorted(labels)) + "}"
        derived = "{" + ", ".join(sorted(model.labels[obs])) + "}"
        raise InputError(
            f"labeller {self.labeller_name} labelled a step into state {obs!r} with {shown}, but the state "
            f"itself with {derived}: this env has a tabular model, whose states are labelled from the "
            "observation alone, so the labeller must not read the step's reward or info",
            hint="label what the observation shows (man 7 smc-envs)",
        )

    def model(self) -> TabularModel | None:
        """The wrapped env's tabular model with this labeller's labels, or None."""
        if not self._model_known:
            base = model_of(self.env) or toy_text_model(self.env.unwrapped)
            if base is not None:
                labels = tuple(self.label(state, {}) for state in range(base.n_states))
                self._model = base.relabelled(labels, self.propositions)
            self._model_known = True
        return self._model

    def possible_labels(self) -> frozenset[frozenset[str]] | None:
        """Every label set a step can enter: from the wrapped env's model, or the labeller's own list.

        A labeller for an env without a model may carry a ``possible_labels``
        attribute (an iterable of label sets) saying what it can return.
        """
        declared = getattr(self.labeller, "possible_labels", None)
        model = self.model()
        if model is None:
            return None if declared is None else frozenset(frozenset(labels) for labels in declared)
        return reachable_labels(model.successors, model.start_states, model.labels)


def _failure(error: BaseException) -> str:
    if isinstance(error, SystemExit):
        return f"it called sys.exit({error.code!r}) while being imported"
    return f"{type(error).__name__}: {error}"


def import_user_module(name: str, purpose: str) -> Any:
    """Import a module the user named (a labeller's, an env's), from the installed ones or the current folder.

    The current folder is searched last, as ``python -m`` would find
    ``mylabels.py`` there, without letting it shadow an installed module.

    Raises:
        InputError: the module cannot be found, or importing it failed in any
            way (an exception, or ``sys.exit()``), naming ``purpose``.
    """
    added = os.getcwd() not in sys.path
    if added:
        sys.path.append(os.getcwd())
    try:
        return importlib.import_module(name)
    except (Exception, SystemExit) as error:  # user code: even sys.exit() on import is bad input
        raise InputError(f"cannot import module {name!r} for {purpose}: {_failure(error)}") from error
    finally:
        if added:
            with contextlib.suppress(ValueError):
                sys.path.remove(os.getcwd())


def load_labeller(spec: str) -> Labeller:
    """Import a labeller from ``"module:function"`` or ``"path/to/file.py:function"``.

    A module is looked for among the installed ones, then in the current
    folder (``--labeller mylabels:goal`` finds ``./mylabels.py``).

    The function part may be dotted (``module:Class.method``). Every failure
    is an :class:`InputError` naming the spec, because the spec comes from
    the user (``--labeller``).
    """
    module_name, sep, attribute = spec.rpartition(":")
    if not sep or not module_name or not attribute:
        raise InputError(f"labeller must be given as module:function, got {spec!r}")
    if module_name.endswith(".py"):
        path = Path(module_name)
        if not path.is_file():
            raise InputError(f"labeller file {module_name} does not exist (from {spec!r})")
        module_spec = importlib.util.spec_from_file_location(f"smc_labeller_{path.stem}", path)
        if module_spec is None or module_spec.loader is None:
            raise InputError(f"cannot load labeller file {module_name}")
        module = importlib.util.module_from_spec(module_spec)
        try:
            module_spec.loader.exec_module(module)
        except (Exception, SystemExit) as error:  # user code: even sys.exit() on import is bad input
            raise InputError(f"cannot load labeller file {module_name}: {_failure(error)}") from error
    else:
        module = import_user_module(module_name, f"labeller {spec!r}")
    labeller: Any = module
    for part in attribute.split("."):
        try:
            labeller = getattr(labeller, part)
        except AttributeError:
            raise InputError(f"module {module_name!r} has no {attribute!r} (from labeller {spec!r})") from None
    if not callable(labeller):
        raise InputError(f"labeller {spec!r} is not a function (it is a {type(labeller).__name__})")
    return labeller
