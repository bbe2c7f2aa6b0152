"""Every bad input we know of, one line each, run through a real ``smc`` process.

The rule every row is held to: exit status 2 for bad input or usage (1 for a
failure while running), one ``smc: error:`` line naming what is wrong (plus,
at most, the offending line, a caret and a hint), never a traceback, and
nothing written: the folder the command ran in holds exactly the files and
folders it held before (an empty folder left behind counts). Rows with
status 0 are inputs smc accepts but must warn about; the ``says`` text is
then looked for among the warnings.

To add a case, add a line to ``CASES``: the arguments (after ``smc``), the
expected status, a piece of the message, and the files the command needs
(``files``: name -> text, bytes or a function of the case folder returning
either). In the arguments, ``{tasks}`` is the repository's ``tasks/``
folder and ``{ro}`` a folder nothing can be written in.
"""

from __future__ import annotations

import atexit
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"
SMC = [str(Path(sys.executable).with_name("smc"))]
TIMEOUT = 120  # a case that started real work (training 10**9 steps) instead of refusing it fails here

FileMaker = Callable[[Path], "str | bytes"]


@dataclass(frozen=True)
class Case:
    """One bad input: ``smc ARGS`` must exit with ``status`` and say ``says``."""

    name: str
    args: tuple[str, ...]
    status: int
    says: str
    files: Mapping[str, str | bytes | FileMaker] = field(default_factory=dict)
    stdin: bytes = b""
    writes: tuple[str, ...] = ()  # what a status-0 case may write


def case(name: str, args: str, status: int, says: str, **extra: object) -> Case:
    """A row: ``args`` is split on spaces (use ``files`` for names with spaces)."""
    return Case(name, tuple(args.split()), status, says, **extra)  # type: ignore[arg-type]


# -- file makers (each builds a valid file, then breaks one thing) -------------------


@cache
def _coffee_sm() -> dict:
    done = subprocess.run([*SMC, "compile", str(TASKS / "office" / "coffee.ltl")], capture_output=True, check=True)
    return json.loads(done.stdout)


def sm_with(**changes: object) -> FileMaker:
    def make(_: Path) -> str:
        document = dict(_coffee_sm())
        document.update(changes)
        return json.dumps(document)

    return make


def bundle_copy(edit: Callable[[dict], None] | None = None, *, reseal: bool = False, partial: bool = False) -> FileMaker:
    """A copy of the shipped office bundle as ``office.wvf`` (the maker writes the directory itself)."""

    def make(folder: Path) -> str:
        from smc.skills import default_bundle
        from smc.skills.bundle import manifest_digest

        target = folder / "office.wvf"
        shutil.copytree(default_bundle("office"), target)
        manifest = json.loads((target / "manifest.json").read_text())
        if partial:
            manifest["partial"] = True
            reseal_now = True
        else:
            reseal_now = reseal
        if edit is not None:
            edit(manifest)
        if reseal_now:
            manifest["sha256"] = manifest_digest(manifest)
        (target / "manifest.json").write_text(json.dumps(manifest))
        return ""  # nothing more to write: the directory is made

    return make


def shipped_copy(name: str, edit: Callable[[dict], None]) -> FileMaker:
    """A copy of the shipped bundle ``name`` as ``NAME.wvf``, its manifest edited and resealed (a crafted file)."""

    def make(folder: Path) -> str:
        from smc.skills.bundle import manifest_digest

        target = folder / f"{name}.wvf"
        _shipped(name, target)
        manifest = json.loads((target / "manifest.json").read_text())
        edit(manifest)
        manifest["sha256"] = manifest_digest(manifest)
        (target / "manifest.json").write_text(json.dumps(manifest))
        return ""

    return make


PENDULUM = "--env Pendulum-v1 --labeller smc.envs.pendulum:pendulum_labeller"
HAS_MINIGRID = importlib.util.find_spec("minigrid") is not None
HAS_DEEP = importlib.util.find_spec("torch") is not None and importlib.util.find_spec("safetensors") is not None


def actor_critic_bundle(actions: int = 1, edit: Callable[[dict], None] | None = None) -> FileMaker:
    """A TD3 bundle (zero weights) for the labelled Pendulum as ``p.wvf``, its action Box ``actions`` wide, its
    manifest edited by ``edit`` and resealed (a crafted file)."""

    def make(folder: Path) -> str:
        import numpy as np

        from smc.envs import make_env
        from smc.envs.pendulum import pendulum_labeller
        from smc.skills.goals import ConstraintSpace
        from smc.skills.protocol import EnvFingerprint, fingerprint_of
        from smc.skills.td3 import ActorCriticPrimitives, ActorCriticSpec
        from smc.skills.td3_bundle import save_actor_critic_bundle

        real = fingerprint_of(make_env("Pendulum-v1", labeller=pendulum_labeller))
        box = real.action_space.replace("(1,)", f"({actions},)")
        spec = ActorCriticSpec(3, 0, 2, (4,), (-2.0,) * actions, (2.0,) * actions)
        weights = {name: np.zeros(shape, np.float32) for name, shape in spec.parameter_shapes().items()}
        primitives = ActorCriticPrimitives(
            spec, weights, goals=ConstraintSpace(()).goals_of([frozenset(), frozenset({"up"})]), constraints=(),
            gamma=0.99, env=EnvFingerprint(real.env_id, real.observation_space, box, real.propositions))
        save_actor_critic_bundle(primitives, folder / "p.wvf")
        if edit is not None:
            from smc.skills.bundle import manifest_digest

            manifest = json.loads((folder / "p.wvf" / "manifest.json").read_text())
            edit(manifest)
            manifest["sha256"] = manifest_digest(manifest)
            (folder / "p.wvf" / "manifest.json").write_text(json.dumps(manifest))
        return ""

    return make


_DQN_LOCK = threading.Lock()


@cache
def _dqn_bundle() -> Path:
    """A small resumable deep q-learning bundle of the office (past ``learning_starts``, so Adam has moments)."""
    folder = Path(tempfile.mkdtemp(prefix="smc-dqn-"))
    atexit.register(shutil.rmtree, folder, True)
    out = folder / "o.wvf"
    subprocess.run([*SMC, "train", "--env", "office", "--learner", "dqn", "--steps", "1100", "-o", str(out)],
                   capture_output=True, check=True, cwd=folder)
    return out


def dqn_copy(
    *,
    scalars: Callable[[dict], None] | None = None,
    tensors: Callable[[dict], None] | None = None,
    manifest: Callable[[dict], None] | None = None,
) -> FileMaker:
    """That bundle as ``o.wvf``, its learner state (and manifest) edited with every hash remade: crafted, not damaged."""

    def make(folder: Path) -> str:
        from safetensors.numpy import load, save

        from smc.skills.bundle import file_entry, manifest_digest

        with _DQN_LOCK:
            source = _dqn_bundle()
        target = folder / "o.wvf"
        shutil.copytree(source, target)
        if scalars is not None:
            state = json.loads((target / "learner.json").read_text())
            scalars(state)
            (target / "learner.json").write_text(json.dumps(state, sort_keys=True) + "\n")
        if tensors is not None:
            arrays = dict(load((target / "learner.safetensors").read_bytes()))
            tensors(arrays)
            (target / "learner.safetensors").write_bytes(save(arrays))
        document = json.loads((target / "manifest.json").read_text())
        if manifest is not None:
            manifest(document)
        document["files"] = {name: file_entry((target / name).read_bytes()) for name in document["files"]}
        document["sha256"] = manifest_digest(document)
        (target / "manifest.json").write_text(json.dumps(document))
        return ""

    return make


def _poison(arrays: dict) -> None:
    arrays["target.q_max.head.0.weight"] = arrays["target.q_max.head.0.weight"].copy()
    arrays["target.q_max.head.0.weight"][0, 0] = float("nan")


def _huge_buffer(document: dict) -> None:
    for config in (document.get("config"), document.get("hyperparameters")):
        if config is not None:
            config["buffer_capacity"] = 10**13


def _vast_view(manifest: dict) -> None:
    """Cells of the same pixels: no parameter's shape changes, only how much there is to plan over."""
    manifest["network"]["geometry"].update(cells=[1000, 1000], centre=[500, 500])
    manifest["network"]["observation_shape"] = [3000, 3000, 3]


def _larger_view(manifest: dict) -> None:
    manifest["network"]["geometry"].update(cells=[20, 20], centre=[10, 10])
    manifest["network"]["observation_shape"] = [60, 60, 3]


def _unsealed(name: str, folder: Path) -> str:
    """The shipped label-goal bundle ``name`` as smc wrote version 1 before the seal, then edited where it meant most."""
    target = folder / f"{name}.wvf"
    _shipped(name, target)
    manifest = json.loads((target / "manifest.json").read_text())
    manifest.update(schema="smc.wvf-bundle/1", gamma=0.5, method="q-learning", steps=10, partial=False)
    del manifest["goal_kind"], manifest["sha256"]
    (target / "manifest.json").write_text(json.dumps(manifest))
    return ""


RM_TXT = "0 # initial state\n[1] # terminal states\n(0,1,'coffee',ConstantRewardFunction(1))\n(0,0,'!coffee',ConstantRewardFunction(0))\n"
EXITING_LABELLER = "import sys\nsys.exit(0)\ndef cliff(obs, info):\n    return ()\ncliff.propositions = ('cliff',)\n"
LABELLER = "def cliff(obs, info):\n    return {'cliff'} if 37 <= obs <= 46 else ()\ncliff.propositions = ('cliff',)\n"
COFFEE = "{tasks}/office/coffee.ltl"
DQN_RESUME = "train --env office --learner dqn --steps 1200 --resume -o o.wvf"


def _deep(depth: int) -> str:
    return "[" * depth + "]" * depth


BENCH = "bench office --tasks 1 --methods sm --seeds 1 --no-plot -o d"
BENCH_RUN = "d/runs/1/sm/seed-0.json"  # the run file of BENCH with --steps 10 --eval-every 5


def bench_run(raw: Callable[[str], str] = lambda text: text, **changes: object) -> FileMaker:
    """A valid run file of ``BENCH --steps 10 --eval-every 5``, with ``changes``, its text then edited by ``raw``."""

    def make(_: Path) -> str:
        from dataclasses import asdict

        from smc.baselines import LearningConfig

        document = {"schema": "smc.bench-run/1", "suite": "office", "experiment": "1", "method": "sm", "seed": 0,
                    "learning": asdict(LearningConfig(steps=10, eval_every=5)), "tasks": ["task1"],
                    "steps": [0, 5, 10], "returns": [[0.25]] * 3, "success": [[1.0]] * 3, "optimum": [0.5],
                    "seconds": 0.1, "cpu_seconds": 0.1, "bundle": "office.wvf", **changes}
        return raw(json.dumps(document))

    return make


def fifo(folder: Path, name: str) -> str:
    """Make ``name`` a FIFO (the maker writes nothing more)."""
    os.mkfifo(folder / name)
    return ""


def _stages(count: int) -> str:
    """An office task of ``count`` stages: coffee and mail by turns, then the office."""
    formula = "F office"
    for item in reversed((["coffee", "mail"] * count)[: count - 1]):
        formula = f"F ({item} & X {formula})"
    return formula + "\n"


def _rm_chain(states: int) -> str:
    """An rm-txt chain of ``states`` stages on ``a``; every state lacks an edge for ``!a``, a warning each."""
    edges = "".join(f"({i},{i + 1},'a',ConstantRewardFunction({int(i == states - 1)}))\n" for i in range(states))
    return f"0 # initial state\n[{states}] # terminal states\n{edges}"


CASES: list[Case] = [
    # -- outputs: checked before any work, never harming anything -------------------
    case("compile -o into a missing folder", f"compile {COFFEE} -o missing/x.json", 2, "directory missing does not exist"),
    case("compile -o an existing folder", f"compile {COFFEE} -o folder", 2, "it is a directory", files={"folder/keep": "x"}),
    case("compile -o into an unwritable folder", f"compile {COFFEE} -o {{ro}}/x.json", 2, "is not writable"),
    case("viz -o into an unwritable folder", f"viz {COFFEE} -o {{ro}}/x.svg", 2, "is not writable"),
    case("train -o into an unwritable folder (before training)",
         "train --env office --steps 1000000000 -o {ro}/x.wvf", 2, "is not writable"),
    case("train -o an existing folder that is no bundle (before training)",
         "train --env office --steps 1000000000 -o folder", 2, "is not a WVF bundle", files={"folder/keep": "x"}),
    case("run --record into an unwritable folder", f"run {COFFEE} --record {{ro}}/p.png", 2, "is not writable"),
    case("run --curve into a missing folder", f"run {COFFEE} --learn 100 --curve missing/c.csv", 2, "does not exist"),
    case("run --save-q onto a folder", f"run {COFFEE} --learn 100 --save-q folder.npy", 2, "it is a directory",
         files={"folder.npy/keep": "x"}),
    case("bench -o into an unwritable folder", "bench office --steps 100 -o {ro}/bench", 2, "is not writable"),
    case("compile -o /dev/full", f"compile {COFFEE} -o /dev/full", 1, "No space left on device"),
    case("compile > /dev/full", f"compile {COFFEE} -o /dev/full --emit dfa", 1, "No space left on device"),
    case("compile a machine file onto itself", "compile sm.json -o sm.json", 2, "is the same file as TASK",
         files={"sm.json": sm_with()}),
    case("compile an rm-txt file onto itself", "compile rm.txt --emit rm -o ./rm.txt", 2, "is the same file as TASK",
         files={"rm.txt": RM_TXT}),
    case("compile -o the alphabet it reads", f"compile {COFFEE} --alphabet a.json -o a.json", 2,
         "is the same file as --alphabet", files={"a.json": '[["coffee"], ["office"], []]'}),
    case("run --curve onto the machine file it runs", "run sm.json --env office --learn 100 --curve sm.json", 2,
         "is the same file as TASK", files={"sm.json": sm_with()}),
    case("viz -o out.jpg", f"viz {COFFEE} -o out.jpg", 2, "does not write .jpg files"),
    case("compile -o x.foo", f"compile {COFFEE} -o x.foo", 2, "does not write .foo files"),
    case("compile -o x.svg", f"compile {COFFEE} -o x.svg", 2, "does not write .svg files"),
    case("run --record x.jpg", f"run {COFFEE} --record x.jpg", 2, "does not write .jpg files"),
    case("run --curve x.txt", f"run {COFFEE} --learn 100 --curve x.txt", 2, "does not write .txt files"),
    case("run --save-q x.csv", f"run {COFFEE} --learn 100 --save-q x.csv", 2, "does not write .csv files"),
    case("--emit sm as HOA", f"compile {COFFEE} --format hoa", 2, "--emit sm cannot be written as hoa"),
    # -- numbers: every size bounded, the bound said --------------------------------
    case("run --seed -1", f"run {COFFEE} --seed -1", 2, "--seed"),
    case("run --seed 2**32", f"run {COFFEE} --seed 4294967296", 2, "4294967295"),
    case("train --seed -1", "train --env office --seed -1", 2, "--seed"),
    case("train --replay 10**9", "train --env office --replay 1000000000 --steps 100", 2, "--replay"),
    case("train tables too large", "train --env office --method value-iteration -o x.wvf "
         "--constraints a,b,c,d,coffee,mail,office,decoration", 2, "GiB"),
    case("run --max-steps 10**7", f"run {COFFEE} --max-steps 10000000", 2, "--max-steps"),
    case("run --learn 10**12 with evaluations every 1000", f"run {COFFEE} --learn 1000000000000", 2,
         "a learning curve holds at most 100,000"),
    case("run --delay 100", f"run {COFFEE} --render ansi --delay 100", 2, "--delay"),
    case("compile --max-states 10**7", f"compile {COFFEE} --max-states 10000000", 2, "--max-states"),
    case("compile --gamma 1.5", f"compile {COFFEE} --gamma 1.5", 2, "--gamma"),
    case("bench --seeds 10**5", "bench office --seeds 100000", 2, "--seeds"),
    case("skill machine with 10**12 states", "run sm.json --env office", 2, "states: 1,000,000,000,000 states",
         files={"sm.json": sm_with(states=10**12)}),
    case("skill machine with 1e12 states", "run sm.json --env office", 2, "states: expected an integer",
         files={"sm.json": sm_with(states=1e12)}),
    case("task file read from /dev/zero", "check /dev/zero", 2, "the most smc reads from an input file"),
    case("machine file read from /dev/zero", "compile /dev/zero", 2, "the most smc reads from an input file"),
    # -- files that are not what they claim -----------------------------------------
    case("JSON nested 100,000 deep", "compile deep.json", 2, "deep.json: invalid JSON: nested too deeply",
         files={"deep.json": _deep(100_000)}),
    case("YAML nested 100,000 deep", "run deep.yaml --env office", 2, "deep.yaml: invalid YAML: nested too deeply",
         files={"deep.yaml": _deep(100_000)}),
    case("invalid JSON", "compile bad.json", 2, "bad.json:1:", files={"bad.json": '{"schema": '}),
    case("a run report given as a machine", "compile report.json", 2, "this is a run report",
         files={"report.json": '{"schema": "smc.run/1"}'}),
    case("skill machine alphabet with an unknown proposition", "run sm.json --env office", 2,
         "alphabet: entry 0 names 'tea'", files={"sm.json": sm_with(alphabet=[["coffee", "tea"]])}),
    case("skill machine source edited", "run sm.json --env office", 2, "source.sha256: does not match",
         files={"sm.json": sm_with(source={**_coffee_sm()["source"], "text": "F coffee\n"})}),
    case("skill machine whose initial state has failed", "run sm.json --env office", 2,
         "the initial state 3 is a failure state", files={"sm.json": sm_with(initial=3)}),
    case("rm-txt whose initial state has failed", "compile rm.txt", 2, "the initial state 0 is a failure state",
         files={"rm.txt": "0 # initial state\n[0] # terminal states\n(0,1,'coffee',ConstantRewardFunction(1))\n"
                          "(1,1,'True',ConstantRewardFunction(0))\n"}),
    case("rm-txt label 'a&&|b'", "compile rm.txt", 2, "found '&'",
         files={"rm.txt": "0\n[1]\n(0,1,'coffee&&|office',ConstantRewardFunction(1))\n"}),
    case("rm-txt label ending in '|'", "compile rm.txt", 2, "found the end of the label",
         files={"rm.txt": "0\n[1]\n(0,1,'coffee|',ConstantRewardFunction(1))\n"}),
    case("binary task file", "check t.ltl", 2, "binary file", files={"t.ltl": bytes(range(256)) * 4}),
    case("Latin-1 task file", "check t.ltl", 2, "not UTF-8", files={"t.ltl": "F caf\u00e9\n".encode("latin-1")}),
    case("missing task", "check nope.ltl", 2, "nope.ltl: no such file"),
    case("both a task and a formula", "check t.ltl -e a", 2, "give exactly one of TASK or --formula",
         files={"t.ltl": "F a\n"}),
    case("two formulas in one file", "check t.ltl", 2, "after a complete formula", files={"t.ltl": "F a\nG b\n"}),
    case("formula nested 1,001 deep", "check t.ltl", 2, "nested more than 1000 operators deep",
         files={"t.ltl": "a & " + "!" * 1001 + "b\n"}),
    case("unachievable task", "compile -e F(a)&G(!a)", 2, "the task can never be achieved"),
    case("unachievable in the env", "run co.ltl --env office", 2, "co.ltl: task cannot be achieved",
         files={"co.ltl": "F (coffee & office)\n"}),
    # -- bundles ----------------------------------------------------------------------
    case("bundle manifest gamma edited", f"run {COFFEE} --bundle office.wvf", 2, "does not match its sha256",
         files={"office.wvf": bundle_copy(lambda m: m.update(gamma=0.5))}),
    case("bundle manifest steps edited", f"run {COFFEE} --bundle office.wvf", 2, "does not match its sha256",
         files={"office.wvf": bundle_copy(lambda m: m.update(steps=10))}),
    case("bundle manifest shape wrong but sealed", f"run {COFFEE} --bundle office.wvf", 2,
         "arrays.q_max: shape [1, 2, 3, 4] differs from",
         files={"office.wvf": bundle_copy(lambda m: m["arrays"]["q_max"].update(shape=[1, 2, 3, 4]), reseal=True)}),
    case("bundle of another env", f"run {COFFEE} --bundle fr.wvf", 2, "bundle was trained on another env",
         files={"fr.wvf": lambda folder: _shipped("four-rooms", folder / "fr.wvf")}),
    case("a bundle that does not exist", f"run {COFFEE} --bundle nope.wvf", 2, "does not exist"),
    # -- envs and labellers -------------------------------------------------------------
    case("--start on FrozenLake", "run {tasks}/frozen-lake/goal.ltl --start classic", 2, "has no option 'start'"),
    case("unknown env", f"run {COFFEE} --env offfice", 2, "unknown environment 'offfice'"),
    case("the task env as an env", f"run {COFFEE} --env smc/Task-v0", 2, "smc/Task-v0 is a task made an env"),
    case("an env with no shipped bundle", "run {tasks}/minigrid/doorkey-goal.ltl", 2,
         "no shipped bundle for env 'doorkey'"),
    case("moving-targets task (an env that may be missing)", "run t.ltl", 2,
         "header names an environment this smc does not have",
         files={"t.ltl": "# env: moving-targets-of-the-future\nF circle\n"}),
    case("proposition the env lacks", "compile -e F(tea) --env office", 2, "proposition 'tea' does not exist in env office"),
    case("labeller calling sys.exit on import", "train --env CliffWalking-v1 --labeller exits:cliff --steps 100 -o c.wvf",
         2, "it called sys.exit(0) while being imported", files={"exits.py": EXITING_LABELLER}),
    case("labeller calling sys.exit while labelling", "train --env CliffWalking-v1 --labeller quits:cliff --steps 100",
         2, "SystemExit", files={"quits.py": "import sys\ndef cliff(o, i):\n    sys.exit(0)\ncliff.propositions = ('c',)\n"}),
    case("labeller module that does not exist", "train --env CliffWalking-v1 --labeller nolabels:cliff", 2,
         "cannot import module 'nolabels'"),
    case("--propositions goal,goal (train)", "train --env CliffWalking-v1 --labeller mylabels:cliff "
         "--propositions goal,goal", 2, "--propositions", files={"mylabels.py": LABELLER}),
    case("--propositions goal,goal (run)", f"run {COFFEE} --env CliffWalking-v1 --labeller mylabels:cliff "
         "--propositions goal,goal", 2, "--propositions", files={"mylabels.py": LABELLER}),
    # -- usage ----------------------------------------------------------------------------
    case("--compare-ql without --learn", f"run {COFFEE} --compare-ql", 2, "--compare-ql needs --learn"),
    case("no --env and no header", "run t.ltl", 2, "give --env NAME", files={"t.ltl": "F coffee\n"}),
    case("--explain with --emit dfa", f"compile {COFFEE} --emit dfa --explain", 2, "--explain describes skill machines"),
    case("value iteration with --steps", "train --env office --method value-iteration --steps 10 -o v.wvf", 2,
         "apply to q-learning only"),
    case("--resume without a bundle", "train --env office --resume -o fresh.wvf", 2, "is not a bundle to resume"),
    case("viz with nothing to draw", "viz", 2, "give a TASK, FILE or BUNDLE"),
    case("huge graph to PNG without --force", "viz big.json -o big.png", 2, "refusing to render a graph",
         files={"big.json": lambda folder: _compiled("F p1 & F p2 & F p3 & F p4 & F p5 & F p6 & F p7", "dfa")}),
    # -- accepted, with a warning: safety the bundle cannot enforce, said out loud ------
    case("a proposition the bundle cannot avoid (run)", "run t.ltl --env office --episodes 3", 0,
         "must avoid coffee, which no constraint of the skill machine sees",
         files={"t.ltl": "F (mail & X F office) & G !coffee & G !decoration\n"}),
    case("a proposition the bundle cannot avoid (compile --env)", "compile t.ltl --env office -o t.json", 0,
         "must avoid coffee", files={"t.ltl": "F (mail & X F office) & G !coffee & G !decoration\n"},
         writes=("t.json",)),
    case("a pure safety task", "run t.ltl --env office --episodes 3", 0, "the task is decided by the first step",
         files={"t.ltl": "G !decoration\n"}),
    case("a machine achieved before any step", "run sm.json --env office --episodes 3", 0,
         "the initial state 2 is accepting", files={"sm.json": sm_with(initial=2)}),
    case("an rm-txt machine achieved before any step", "compile rm.txt -o rm.json", 0,
         "the initial state 1 is accepting", writes=("rm.json",),
         files={"rm.txt": "1 # initial state\n[1] # terminal states\n(0,1,'coffee',ConstantRewardFunction(1))\n"
                          "(0,0,'!coffee',ConstantRewardFunction(0))\n(1,1,'True',ConstantRewardFunction(0))\n"}),
    case("a partial bundle", f"run {COFFEE} --bundle office.wvf --episodes 3", 0, "the bundle is partial",
         files={"office.wvf": bundle_copy(partial=True)}),
    case("primitives far from converged", "train --env frozen-lake --steps 1000 -o lake.wvf", 0,
         "primitives far from converged", writes=("lake.wvf",)),
    case("a learning rate of 1 on a stochastic env", "train --env frozen-lake --steps 1000 --learning-rate 1 -o lake.wvf",
         0, "use --learning-rate 0.1", writes=("lake.wvf",)),
    case("a UTF-8 byte-order mark (accepted)", "check bom.ltl", 0, "", files={"bom.ltl": b"\xef\xbb\xbfF coffee\n"}),
    case("a UTF-8 byte-order mark, then an error", "check bom.ltl", 2, "bom.ltl:1:3: ",
         files={"bom.ltl": b"\xef\xbb\xbfF & coffee\n"}),
    # -- smc bench: folders, run files, workers, Ray addresses
    case("bench -o a folder holding the user's results.csv", f"{BENCH} --steps 0", 2, "is not a benchmark's folder",
         files={"d/results.csv": "mine\n"}),
    case("bench -o a folder with runs and a file of the user's", f"{BENCH} --steps 0", 2,
         "is not a benchmark's folder", files={"d/runs/keep": "", "d/notes.txt": "mine\n"}),
    case("bench -o a summary.json that is not a benchmark's", f"{BENCH} --steps 0", 2, "is not a benchmark's folder",
         files={"d/summary.json": '{"schema": "smc.run/1"}'}),
    case("bench -o a folder nothing can be written in", "bench office --steps 100 -o {ro}", 2, "is not writable"),
    case("bench -o a folder whose runs is a file", f"{BENCH} --steps 0", 2, "d/runs is not a directory",
         files={"d/runs": "mine\n"}),
    case("bench -o a folder whose results.csv is a folder", f"{BENCH} --steps 0", 2,
         "cannot write d/results.csv: it is a directory", files={"d/runs/keep": "", "d/results.csv/keep": "mine"}),
    case("bench: a run file that is a folder", f"{BENCH} --steps 0", 2, "seed-0.json: is a directory",
         files={"d/runs/1/sm/seed-0.json/keep": "mine"}),
    case("bench --force: a run file that is a folder (before training)",
         "bench office --tasks 1 --methods ql --seeds 1 --steps 1000000000 --eval-every 1000000 --force -o d", 2,
         "cannot write d/runs/1/ql/seed-0.json: it is a directory", files={"d/runs/1/ql/seed-0.json/keep": "mine"}),
    case("bench: a run file shorter than its steps", f"{BENCH} --steps 10 --eval-every 5", 2,
         "returns: expected one row per evaluated step (3), got 2", files={BENCH_RUN: bench_run(returns=[[0.25]] * 2)}),
    case("bench: a run file whose steps were changed", f"{BENCH} --steps 10 --eval-every 5", 2,
         "steps: not the evaluations of its settings", files={BENCH_RUN: bench_run(steps=[0, 4, 10])}),
    case("bench: a run file with an extra task", f"{BENCH} --steps 10 --eval-every 5", 2,
         "tasks: task1, task9 are not experiment 1's tasks",
         files={BENCH_RUN: bench_run(tasks=["task1", "task9"], returns=[[0.25, 0.5]] * 3, success=[[1.0, 1.0]] * 3,
                                     optimum=[0.5, 0.5])}),
    case("bench: a run file with NaN", f"{BENCH} --steps 10 --eval-every 5", 2,
         "returns: row 1: task 0: expected a finite number, got nan",
         files={BENCH_RUN: bench_run(returns=[[0.25], [float("nan")], [0.25]])}),
    case("bench: a run file with 1e999", f"{BENCH} --steps 10 --eval-every 5", 2,
         "optimum: task 0: expected a finite number, got inf",
         files={BENCH_RUN: bench_run(lambda text: text.replace('"optimum": [0.5]', '"optimum": [1e999]'))}),
    case("bench: a run file that is a FIFO", f"{BENCH} --steps 10 --eval-every 5", 2,
         "seed-0.json: is not a regular file", files={BENCH_RUN: lambda folder: fifo(folder, BENCH_RUN)}),
    case("bench --jobs 10**5", f"{BENCH} --steps 0 --jobs 100000", 2, "1<=x<=256"),
    case("bench --address with a port that is not a number", f"{BENCH} --steps 0 --backend ray --address 127.0.0.1:abc",
         2, "the port must be a number from 1 to 65535, got 'abc'"),
    case("bench --address ray:// with a port that is not a number",
         f"{BENCH} --steps 0 --backend ray --address ray://127.0.0.1:abc", 2, "the port must be a number"),
    case("bench --address that is not HOST:PORT", f"{BENCH} --steps 0 --backend ray --address head", 2,
         "is not auto, local, HOST:PORT or ray://HOST:PORT"),
    case("bench --address where nothing listens", f"{BENCH} --steps 0 --backend ray --address 127.0.0.1:1", 2,
         "cannot reach the Ray cluster at 127.0.0.1:1"),
    case("bench --address ray:// where nothing listens", f"{BENCH} --steps 0 --backend ray --address ray://127.0.0.1:1",
         2, "cannot reach the Ray cluster at ray://127.0.0.1:1"),
    # -- bundles and learner state: resumed DQN state, manifest bounds, goal labels, sealing
    case("resumed DQN state with a replay buffer of 10**13", DQN_RESUME, 2,
         "buffer capacity must be an integer from 1 to 10,000,000",
         files={"o.wvf": dqn_copy(scalars=_huge_buffer, manifest=_huge_buffer)}),
    case("resumed DQN state with a NaN target weight", DQN_RESUME, 2,
         "tensor target.q_max.head.0.weight has non-finite values", files={"o.wvf": dqn_copy(tensors=_poison)}),
    case("resumed DQN state with a negative Adam moment", DQN_RESUME, 2, "tensor adam.0.exp_avg_sq must be non-negative",
         files={"o.wvf": dqn_copy(tensors=lambda t: t.update({"adam.0.exp_avg_sq": -t["adam.0.exp_avg_sq"] - 1}))}),
    case("resumed DQN state at steps -5", DQN_RESUME, 2, "steps: a count must be an integer from 0",
         files={"o.wvf": dqn_copy(scalars=lambda s: s.update(steps=-5))}),
    case("resumed DQN state whose steps are not its bundle's", DQN_RESUME, 2,
         "steps: is 600, the bundle's manifest records 1100",
         files={"o.wvf": dqn_copy(scalars=lambda s: s.update(steps=600))}),
    case("bundle manifest at steps -5, resealed", DQN_RESUME, 2, "steps: must be non-negative",
         files={"o.wvf": dqn_copy(scalars=lambda s: s.update(steps=-5), manifest=lambda m: m.update(steps=-5))}),
    case("network manifest with 10**9 VIN sweeps", "run {tasks}/moving-targets/any.ltl --bundle moving-targets.wvf", 2,
         "iterations must be an integer from 0 to 256",
         files={"moving-targets.wvf": shipped_copy("moving-targets", lambda m: m["network"].update(iterations=10**9))}),
    case("network manifest with a view of 1,000 x 1,000 cells (the weights still fit)", "run "
         "{tasks}/moving-targets/any.ltl --bundle moving-targets.wvf", 2, "a view's cells must be an integer from 1 to 64",
         files={"moving-targets.wvf": shipped_copy("moving-targets", _vast_view)}),
    case("network manifest for a larger view of the same cells (the weights still fit)", "run "
         "{tasks}/moving-targets/any.ltl --bundle moving-targets.wvf", 2,
         "network: reads observations of shape (60, 60, 3), not those of the env's Box(0, 255, (30, 30, 3), uint8)",
         files={"moving-targets.wvf": shipped_copy("moving-targets", _larger_view)}),
    case("network manifest with a hidden layer 10**9 wide", "run {tasks}/moving-targets/any.ltl "
         "--bundle moving-targets.wvf", 2, "hidden widths must be an integer from 1 to 65,536",
         files={"moving-targets.wvf": shipped_copy("moving-targets", lambda m: m["network"].update(hidden=[10**9]))}),
    case("state goal labelled otherwise than the env labels it", f"run {COFFEE} --bundle office.wvf", 2,
         "goal state 13 is labelled ['coffee'] in the bundle, but the env labels it ['a']",
         files={"office.wvf": bundle_copy(lambda m: m["goal_states"][13].update(labels=["coffee"]), reseal=True)}),
    case("unsealed version 1 manifest with gamma, method, steps and partial edited",
         "run {tasks}/office-long/long.ltl --bundle office-long.wvf", 2, "has no sha256: an unsealed manifest",
         files={"office-long.wvf": lambda folder: _unsealed("office-long", folder)}),
    # -- planning, headers, formats, rm-txt numbers, warning caps
    case("a discount that underflows over the task (compile)", f"compile {COFFEE} --gamma 1e-300", 2,
         "coffee.ltl: gamma 1e-300 is too small for this machine: a reward is 2 stages away"),
    case("a discount that underflows over the task (run)", f"run {COFFEE} --gamma 1e-300 --episodes 1", 2,
         "use a gamma of at least 1.49e-154"),
    case("a 300-stage office task (achievable)", "compile t.ltl --env office -o /dev/null", 0, "",
         files={"t.ltl": _stages(300)}),
    case("two # syntax: headers", "check t.ltl", 2, "t.ltl:2:3: a second '# syntax:' header (the first is on line 1)",
         files={"t.ltl": "# syntax: smc\n# syntax: spot\nX a\n"}),
    case("two # constraints: headers", "compile t.ltl", 2, "t.ltl:3:4: a second '# constraints:' header",
         files={"t.ltl": "# constraints: a\n# name: t\n#  CONSTRAINTS: b\nF a & G !b\n"}),
    case("two # env: headers", "run t.ltl --episodes 1", 2, "t.ltl:2:3: a second '# env:' header",
         files={"t.ltl": "# env: office\n# env: frozen-lake\nF coffee\n"}),
    case("--format yaml into a .json name", f"compile {COFFEE} --format yaml -o out.json", 2,
         "--format yaml disagrees with the output name out.json, which smc would read as json"),
    case("--format json into a .yml name", f"compile {COFFEE} --format json -o out.yml", 2, "which smc would read as yaml"),
    case("--format hoa into a .dot name", f"compile {COFFEE} --emit dfa --format hoa -o out.dot", 2, "--format hoa disagrees"),
    case("--format yaml into /dev/null (accepted)", f"compile {COFFEE} --format yaml -o /dev/null", 0, ""),
    case("an rm-txt initial state of 5,000 digits", "compile rm.txt --emit rm", 2,
         "rm.txt:1:1: the initial state is a number of 5,000 characters; smc reads numbers of at most 100",
         files={"rm.txt": "7" * 5000 + "\n[1]\n"}),
    case("an rm-txt state number of 5,000 digits", "compile rm.txt --emit rm", 2,
         "rm.txt:3:2: the source state is a number of 5,000 characters",
         files={"rm.txt": "0\n[1]\n(" + "7" * 5000 + ",1,'a',ConstantRewardFunction(1))\n"}),
    case("an rm-txt reward of 20,000 digits", "compile rm.txt --emit rm", 2,
         "rm.txt:3:33: the reward is a number of 20,000 characters",
         files={"rm.txt": "0\n[1]\n(0,1,'a',ConstantRewardFunction(" + "1" * 20_000 + "))\n"}),
    case("an rm-txt 100 KB line of digits", "compile rm.txt --emit rm", 2, "rm.txt:3:1: expected an edge",
         files={"rm.txt": "0\n[1]\n(0,1,'a',ConstantRewardFunction(" + "1" * 100_000 + "x))\n"}),
    case("an rm-txt chain of 20,000 states (warnings counted)", "compile rm.txt --emit rm -o /dev/null", 0,
         "smc: warning: ... and 19,994 more warnings like \"rm.txt: state 5 has no edge for '!a'",
         files={"rm.txt": _rm_chain(20_000)}),
    case("a task's '# steps:' header that is not a number", "compile t.ltl", 2,
         "t.ltl:1: '# steps:' must be a whole number of steps from 1 to 1,000,000, got 'many'",
         files={"t.ltl": "# steps: many\nF a\n"}),
    # -- continuous actions: bundles, learners, shapes
    case("train --learner dqn on a Box of actions", f"train {PENDULUM} --learner dqn --steps 10", 2,
         "--learner dqn needs a Discrete action space, and this env's is Box(-2.0, 2.0, (1,), float32); use --learner td3"),
    case("train --learner table on a Box of actions", f"train {PENDULUM} --learner table --steps 10", 2,
         "--learner table needs a Discrete action space"),
    case("train --learner td3 on Discrete actions", "train --env office --learner td3 --steps 10", 2,
         "--learner td3 needs a Box action space, and this env's is Discrete(4); use --learner dqn or table"),
    case("train --network for TD3", f"train {PENDULUM} --network cnn --steps 10", 2,
         "--network applies to deep q-learning only (--learner dqn)"),
    case("run: a discrete bundle on a Box of actions", f"run up.ltl {PENDULUM} --bundle office.wvf", 2,
         "action space Discrete(4) (bundle) != Box(-2.0, 2.0, (1,), float32) (env)",
         files={"up.ltl": "F up\n", "office.wvf": bundle_copy()}),
    *([
        case("run: a continuous bundle on a discrete env", "run {tasks}/office/coffee.ltl --env office --bundle p.wvf", 2,
             "action space Box(-2.0, 2.0, (1,), float32) (bundle) != Discrete(4) (env)",
             files={"p.wvf": actor_critic_bundle()}),
        case("run: a bundle whose action Box has another shape", f"run up.ltl {PENDULUM} --bundle p.wvf", 2,
             "action space Box(-2.0, 2.0, (2,), float32) (bundle) != Box(-2.0, 2.0, (1,), float32) (env)",
             files={"up.ltl": "F up\n", "p.wvf": actor_critic_bundle(actions=2)}),
        case("run: a task naming a proposition the continuous env lacks", f"run down.ltl {PENDULUM} --bundle p.wvf", 2,
             "proposition 'down' does not exist in env Pendulum-v1", files={"down.ltl": "F down\n", "p.wvf": actor_critic_bundle()}),
        case("run --learn over continuous actions", f"run up.ltl {PENDULUM} --bundle p.wvf --learn 100", 2,
             "--learn is not supported for continuous actions", files={"up.ltl": "F up\n", "p.wvf": actor_critic_bundle()}),
        case("actor-critic manifest with a hidden layer 10**9 wide", f"run up.ltl {PENDULUM} --bundle p.wvf", 2,
             "hidden widths must be an integer from 1 to 65,536, got 1000000000",
             files={"up.ltl": "F up\n", "p.wvf": actor_critic_bundle(edit=lambda m: m["network"].update(hidden=[10**9]))}),
    ] if HAS_DEEP else []),
    # -- bring your own env: alphabets, starts, labellers
    case("a deep learner's setting with tables", "train --env office --batch-size 8 -o o.wvf", 2,
         "--batch-size applies to --learner dqn and td3 only, not tables (--learner table)"),
    case("the tables' epsilon with deep q-learning", "train --env moving-targets --epsilon 0.3 -o m.wvf", 2,
         "--epsilon applies to --learner table only, not deep q-learning (--learner dqn)"),
    *([
        case("a misspelt MiniGrid id", "train --env MiniGrid-Empty-8x8-v9 -o e.wvf", 2,
             "unknown environment 'MiniGrid-Empty-8x8-v9'; known short names"),
        case("a MiniGrid id in the wrong case", "train --env minigrid-empty-8x8-v0 -o e.wvf", 2,
             "did you mean 'MiniGrid-Empty-8x8-v0'?"),
    ] if HAS_MINIGRID else []),
    case("compile --labeller without --env", f"compile {COFFEE} --labeller smc.envs.frozenlake:frozenlake_labeller", 2,
         "--labeller goes with --env (it labels the env the task is planned for)"),
    case("compile --propositions without --env", f"compile {COFFEE} --propositions coffee", 2,
         "--propositions goes with --env"),
    case("run --alphabet with --no-alphabet", f"run {COFFEE} --alphabet a.json --no-alphabet", 2,
         "give --alphabet or --no-alphabet, not both", files={"a.json": '[["coffee"]]'}),
    case("run --alphabet that is not a list", f"run {COFFEE} --alphabet a.json", 2,
         "an alphabet is a non-empty JSON list of label sets", files={"a.json": "{}"}),
    case("run --alphabet for a compiled skill machine", "run c.sm.json --env office --alphabet a.json", 2,
         "--alphabet applies when a task is compiled", files={"a.json": '[["coffee"]]', "c.sm.json": sm_with()}),
    case("a labeller reading the reward of an env with a tabular model",
         "train --env CliffWalking-v1 --labeller fell:fell --steps 200 -o c.wvf", 2,
         "labeller fell:fell labelled a step into state 36 with {fell}, but the state itself with {}",
         files={"fell.py": "def fell(obs, info):\n    return {'fell'} if info.get('reward') == -100 else ()\n"
                           "fell.propositions = ('fell',)\n"}),
]


def _shipped(name: str, target: Path) -> str:
    from smc.skills import default_bundle

    shutil.copytree(default_bundle(name), target)
    return ""


def _compiled(formula: str, emit: str) -> str:
    done = subprocess.run([*SMC, "compile", "-e", formula, "--emit", emit], capture_output=True, text=True, check=True)
    return done.stdout


@pytest.fixture(scope="module")
def unwritable(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A folder nothing can be created in: read-only for a user, /sys for root (whom permissions do not stop)."""
    if os.geteuid() != 0:
        folder = tmp_path_factory.mktemp("ro")
        folder.chmod(0o555)
        return str(folder)
    return "/sys"


def _snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file's bytes, and every folder (None), so an empty folder left behind shows too."""
    return {str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
            for p in sorted(folder.rglob("*")) if p.is_file() or p.is_dir()}


@dataclass(frozen=True)
class Outcome:
    """What one case did: its process, and its folder before and after."""

    done: subprocess.CompletedProcess
    before: dict[str, bytes | None]
    after: dict[str, bytes | None]


def _run(bad: Case, folder: Path, unwritable: str) -> Outcome:
    folder.mkdir(parents=True)
    for name, content in bad.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        made = content(folder) if callable(content) else content
        if made:
            path.write_bytes(made if isinstance(made, bytes) else made.encode("utf-8"))
    args = [a.format(tasks=TASKS, ro=unwritable) for a in bad.args]
    before = _snapshot(folder)
    done = subprocess.run([*SMC, *args], cwd=folder, input=bad.stdin, capture_output=True, timeout=TIMEOUT, check=False)
    return Outcome(done, before, _snapshot(folder))


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory, unwritable: str) -> dict[str, Outcome]:
    """Every case, run side by side (each process spends most of its time importing, one core each)."""
    root = tmp_path_factory.mktemp("cases")
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 1)) as pool:
        futures = {c.name: pool.submit(_run, c, root / f"case-{i}", unwritable) for i, c in enumerate(CASES)}
        return {name: future.result() for name, future in futures.items()}


@pytest.mark.parametrize("bad", CASES, ids=[c.name for c in CASES])
def test_bad_input(bad: Case, outcomes: dict[str, Outcome]) -> None:
    outcome = outcomes[bad.name]
    done = outcome.done
    stderr = done.stderr.decode("utf-8", "replace")
    assert "Traceback" not in stderr, stderr
    assert done.returncode == bad.status, stderr
    if bad.status == 0:
        assert bad.says in stderr, stderr
        kept = {k: v for k, v in outcome.after.items() if k.split("/")[0] not in bad.writes}
        assert kept == outcome.before
        return
    lines = stderr.splitlines()
    assert lines and lines[0].startswith("smc: error: "), stderr
    assert any(bad.says in line for line in lines), stderr
    assert len(lines) <= 4, stderr  # the error, the offending line and a caret, a hint
    assert done.stdout == b""
    assert outcome.after == outcome.before, "a failed command wrote something"


def test_the_suite_counts_its_cases() -> None:
    # Every row is a distinct case, and the table only grows: a row dropped by mistake fails here.
    assert len(CASES) == len({c.name for c in CASES}) >= 80
