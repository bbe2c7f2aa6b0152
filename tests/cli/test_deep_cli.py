"""``smc train --learner dqn`` and ``smc run`` on network bundles, and every bad input they can meet.

Each bad input is one line on stderr, exit status 2, and nothing written.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.skills.deep_train import DEFAULT_DQN_STEPS

ROOT = Path(__file__).resolve().parents[2]
ANY = str(ROOT / "tasks" / "moving-targets" / "any.ltl")
COFFEE = str(ROOT / "tasks" / "office" / "coffee.ltl")


def smc(*args: str):
    return CliRunner().invoke(cli, list(args))


def _one_line_error(result) -> str:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if not line.startswith("  hint:")]
    assert len(lines) == 1 and lines[0].startswith("smc: error:"), result.stderr
    return result.stderr


def _without_torch(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``smc ARGS`` in a fresh interpreter where ``import torch`` fails, as on a core install."""
    script = f"import sys; sys.modules['torch'] = None\nfrom smc.cli.entry import main\nmain({args!r})\n"
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=cwd)


def test_without_torch_a_deep_command_names_the_extra(tmp_path) -> None:
    done = _without_torch(["train", "--env", "moving-targets", "--steps", "10", "-o", str(tmp_path / "x.wvf")], tmp_path)
    assert done.returncode == 2, done.stderr
    assert "pip install 'smc[deep]'" in done.stderr and "Traceback" not in done.stderr
    assert not list(tmp_path.iterdir())


def test_without_torch_tabular_commands_still_work(tmp_path) -> None:
    done = _without_torch(["run", "--env", "office", COFFEE, "--episodes", "3", "--json"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["summary"]["success_rate"] == 1.0


torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def tiny_bundle(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("deep") / "mt.wvf"
    result = smc("train", "--env", "moving-targets", "--learner", "dqn", "--steps", "600", "--checkpoint-every", "300",
                 "-o", str(out))
    assert result.exit_code == 0, result.output
    assert "wrote" in result.stderr
    return out


def test_train_writes_a_network_bundle_and_run_reports_against_the_yardstick(tiny_bundle) -> None:
    manifest = json.loads((tiny_bundle / "manifest.json").read_text())
    assert manifest["schema"] == "smc.wvf-network/2" and manifest["steps"] == 600 and not manifest["partial"]
    assert manifest["training"]["steps_per_second"] > 0
    result = smc("run", "--env", "moving-targets", "--bundle", str(tiny_bundle), ANY, "--repeat", "--episodes", "3", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)["summary"]
    assert summary["yardstick"] == "shortest-path oracle" and summary["yardstick_total_reward"] > 5
    assert summary["episodes"] == 3 and summary["timeout_rate"] == 1.0  # a repeating task runs to the time limit
    # 600 steps teach the network next to nothing: far below the shipped network's 0.9 of the oracle (below).
    assert summary["mean_total_reward"] < 0.5 * summary["yardstick_total_reward"]


def test_resume_continues_to_a_larger_budget(tiny_bundle, tmp_path) -> None:
    import shutil

    copy = tmp_path / "mt.wvf"
    shutil.copytree(tiny_bundle, copy)
    result = smc("train", "--env", "moving-targets", "--learner", "dqn", "--steps", "700", "--resume", "-o", str(copy))
    assert result.exit_code == 0, result.output
    assert json.loads((copy / "manifest.json").read_text())["steps"] == 700
    again = smc("train", "--env", "moving-targets", "--learner", "dqn", "--steps", "700", "--resume", "-o", str(copy))
    assert "already has 700 steps" in _one_line_error(again)


def test_a_deep_bundle_on_another_env_is_one_line(tiny_bundle) -> None:
    result = smc("run", "--env", "office", "--bundle", str(tiny_bundle), COFFEE)
    assert "bundle was trained on another env" in _one_line_error(result)


def test_a_tabular_bundle_on_moving_targets_is_one_line(tmp_path) -> None:
    from smc.skills import default_bundle

    result = smc("run", "--env", "moving-targets", "--bundle", str(default_bundle("office")), ANY, "--repeat")
    assert "another env" in _one_line_error(result)


def test_a_wrong_observation_shape_is_one_line(tiny_bundle, tmp_path) -> None:
    manifest = json.loads((tiny_bundle / "manifest.json").read_text())
    assert "Box(0, 255, (30, 30, 3), uint8)" in manifest["env"]["observation_space"]
    # The same env with the paper's 84 x 84 pixels cannot use 30 x 30 networks.
    from smc.envs import make_env
    from smc.errors import FormatError
    from smc.skills.bundle import load_bundle

    with pytest.raises(FormatError, match="observation space"):
        load_bundle(tiny_bundle, make_env("moving-targets", size=84))


def test_a_tampered_weights_file_is_one_line(tiny_bundle, tmp_path) -> None:
    import shutil

    copy = tmp_path / "bad.wvf"
    shutil.copytree(tiny_bundle, copy)
    data = bytearray((copy / "weights.safetensors").read_bytes())
    data[-1] ^= 0x01
    (copy / "weights.safetensors").write_bytes(bytes(data))
    result = smc("run", "--env", "moving-targets", "--bundle", str(copy), ANY, "--repeat", "--episodes", "1")
    assert "does not match its sha256" in _one_line_error(result)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_device_cuda_without_cuda_is_one_line_and_writes_nothing(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = smc("train", "--env", "moving-targets", "--learner", "dqn", "--device", "cuda", "--steps", "10", "-o", "x.wvf")
    assert "no CUDA" in _one_line_error(result)
    assert not list(tmp_path.iterdir())


def test_tabular_options_are_refused_for_dqn(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = smc("train", "--env", "moving-targets", "--learner", "dqn", "--replay", "3", "--steps", "10")
    assert "applies to --learner table only" in _one_line_error(result)
    assert not list(tmp_path.iterdir())


def test_learn_over_a_network_bundle_runs_a_dqn_on_top_of_the_skill_machine(tiny_bundle, tmp_path) -> None:
    curve = tmp_path / "curve.csv"
    result = smc("run", "--env", "moving-targets", "--bundle", str(tiny_bundle), ANY, "--repeat", "--episodes", "1",
                 "--learn", "100", "--eval-every", "100", "--compare-ql", "--curve", str(curve), "--json")
    assert result.exit_code == 0, result.output
    learning = json.loads(result.stdout)["learning"]
    assert set(learning) == {"ql-sm", "ql"}
    assert all(r["steps"] == [0, 100] and r["steps_to_95_percent_of_optimal"] is None for r in learning.values())
    assert learning["ql-sm"]["config"]["eval_episodes"] == 10
    assert curve.read_text().splitlines()[0] == "method,steps,mean_return,success_rate"


def test_saving_q_over_a_network_bundle_is_one_line_and_writes_nothing(tiny_bundle, tmp_path) -> None:
    out = tmp_path / "q.npy"
    result = smc("run", "--env", "moving-targets", "--bundle", str(tiny_bundle), ANY, "--repeat", "--learn", "10",
                 "--save-q", str(out))
    assert "Q_T is a network" in _one_line_error(result)
    assert not out.exists()


def test_moving_targets_runs_on_its_shipped_network_bundle() -> None:
    pytest.importorskip("torch")
    from smc.skills import default_bundle

    result = smc("run", "--env", "moving-targets", ANY, "--repeat", "--episodes", "3", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["bundle"] == str(default_bundle("moving-targets"))
    summary = report["summary"]
    assert summary["yardstick"] == "shortest-path oracle"
    # The README measures the shipped network at 0.984 of the oracle's reward on this task over 100 episodes;
    # 3 seeded episodes reach about 0.95, so 0.9 leaves room for their noise while an untrained network
    # (the 600-step bundle above collects under half of it) falls far short.
    assert summary["mean_total_reward"] >= 0.9 * summary["yardstick_total_reward"]
    # Both ratios, each of its own pair of means: a repeating task's discounted return and total reward differ.
    assert summary["total_reward_ratio"] == pytest.approx(summary["mean_total_reward"] / summary["yardstick_total_reward"])
    assert summary["return_ratio"] == pytest.approx(summary["mean_return"] / summary["optimal_return"])
    text = smc("run", "--env", "moving-targets", ANY, "--repeat", "--episodes", "1")
    assert text.exit_code == 0 and "return / yardstick" in text.stdout and "total reward / yardstick" in text.stdout


def _train_office_dqn(tmp_path: Path, name: str, *flags: str) -> tuple[subprocess.CompletedProcess, dict]:
    out = tmp_path / f"{name}.wvf"
    done = subprocess.run([sys.executable, "-m", "smc", "train", "--env", "office", "--learner", "dqn", "--steps", "300",
                           *flags, "-o", str(out)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    return done, json.loads((out / "manifest.json").read_text())


@pytest.fixture(scope="module")
def office_dqn(tmp_path_factory) -> tuple[subprocess.CompletedProcess, dict]:
    """300 steps of the office's DQN with every setting at its default, in a real process: the bundle whose
    settings must be --help's defaults, and whose report warns of the goals it never reached (one process
    for both, as it is the same run)."""
    return _train_office_dqn(tmp_path_factory.mktemp("office-dqn"), "default")


def test_the_deep_learners_settings_reach_it_and_the_help_states_its_defaults(tmp_path, office_dqn) -> None:
    """Every dqn flag lands in the bundle's recorded settings; without flags, the bundle has the defaults --help states."""
    flags = {"--learning-rate": ("learning_rate", 0.002), "--batch-size": ("batch_size", 8),
             "--buffer": ("buffer_capacity", 500), "--learning-starts": ("learning_starts", 50),
             "--train-every": ("train_every", 2), "--target-update": ("target_update_every", 7),
             "--epsilon-start": ("epsilon_start", 0.9), "--epsilon-end": ("epsilon_end", 0.2),
             "--epsilon-decay": ("epsilon_fraction", 0.3), "--episode-length": ("episode_length", 20),
             "--gamma": ("gamma", 0.8)}
    _, given = _train_office_dqn(tmp_path, "given", *(str(x) for flag, (_, v) in flags.items() for x in (flag, v)))
    for flag, (field, value) in flags.items():
        assert given["hyperparameters"][field] == value, flag
    assert given["training"]["learning_rate"] == 0.002  # what Adam started from

    _, default = office_dqn
    help_text = " ".join(smc("train", "--help").output.split())
    stated = {"episode_length": r"--episode-length INTEGER RANGE Exploration steps between resets \(default \d+ for tables, (\d+) for dqn",
              "batch_size": r"--batch-size N dqn, td3: transitions per update \(default (\d+);",
              "buffer_capacity": r"--buffer N dqn, td3: transitions the replay buffer keeps \(default (\d+);",
              "target_update_every": r"--target-update N dqn: updates between copies into the target networks \(default (\d+)\)",
              "learning_starts": r"--learning-starts N dqn, td3: steps of experience before the first update \(default (\d+);"}
    for field, pattern in stated.items():
        match = re.search(pattern, help_text)
        assert match is not None, pattern
        assert default["hyperparameters"][field] == int(match.group(1)), field
    steps = re.search(r"--steps N Total env steps of q-learning \(default \d+ for tables, (\d+) for dqn", help_text)
    assert steps is not None and int(steps.group(1)) == DEFAULT_DQN_STEPS  # what start_learner falls back to
    assert default["training"]["learning_rate"] == 5e-4 and "default 0.0005, 0.003 for a VIN" in help_text


def test_a_goal_never_reached_is_warned_about_one_line_each(office_dqn) -> None:
    done, manifest = office_dqn
    reached = manifest["training"]["reached"]
    lines = done.stderr.splitlines()
    rows = [line for line in lines if line.startswith("smc:   goal ")]
    warnings = [line for line in lines if line.startswith("smc: warning: goal ")]
    assert len(rows) == len(reached) and "Traceback" not in done.stderr
    never = []
    for row, count in zip(rows, reached, strict=True):
        assert f": reached {count:,} times" in row  # the report is the learner's own count
        goal = row.removeprefix("smc:   goal ").split(": reached")[0]
        if count == 0 and "only from a start on the constraint" not in row:
            never.append(goal)
    assert never, "300 steps of the office reach every goal? pick a shorter run"
    assert [w.removeprefix("smc: warning: goal ").split(" was never reached")[0] for w in warnings] == never
    assert re.search(rf"goals reached \d+/{len(reached)}", done.stderr)
    # the office has a model, so the networks are also held to the exact primitives, as tables are
    assert re.search(r"primitives \d+/8 near optimal", done.stderr)
    assert "smc: warning: the learner's own evaluation shows" in done.stderr
