"""``smc run`` as a user meets it: the table, JSON, pictures, few-shot, and every bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.envs import make_env, model_of, solve
from smc.pipeline import read_compile_input, skill_machine_for_env
from smc.runtime import execute
from smc.skills import default_bundle, load_bundle, save_bundle, value_iteration
from smc.skills.bundle import manifest_digest
from tests.bench.reference import zero_shot_ratio

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"
COFFEE = str(TASKS / "office" / "coffee.ltl")
LAKE = str(TASKS / "frozen-lake" / "goal.ltl")
LABELLER = "smc.envs.frozenlake:frozenlake_labeller"


def run(*args: str):
    return CliRunner().invoke(cli, ["run", *args], catch_exceptions=False)


def summary_of(result) -> dict:
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["schema"] == "smc.run/1"
    return report["summary"]


def test_main_job_prints_the_table():
    result = run(COFFEE, "--env", "office", "--episodes", "20")
    assert result.exit_code == 0, result.stderr
    for row in ("success rate", "failure rate", "timeout rate", "mean steps", "mean discounted return",
                "optimal return (same starts)", "return / optimal"):
        assert row in result.stdout


def test_env_defaults_to_the_task_header():
    assert summary_of(run(COFFEE, "--episodes", "5", "--json"))["success_rate"] == 1.0


# The greedy references: office tasks 1 and 3 are the bench's experiments "1" and "3" (0.873 and 0.604,
# the README's figures); on patrol and mail-then-office the greedy machine is optimal from every start.
@pytest.mark.parametrize(("task", "experiment"), [("coffee", "1"), ("patrol", None), ("coffee-mail", "3"), ("mail", None)])
def test_office_tasks_from_every_start(task, experiment):
    """The shipped bundle has state goals, so the default plan is global: the optimum from every start."""
    path = str(TASKS / "office" / f"{task}.ltl")
    result = run(path, "--all-starts", "--json")
    summary = summary_of(result)
    assert json.loads(result.stdout)["planner"] == "global"
    assert summary["episodes"] == 94
    assert summary["success_rate"] == 1.0
    assert summary["return_ratio"] == pytest.approx(1.0)
    assert summary["mean_steps"] == pytest.approx(summary["optimal_steps"])
    greedy = summary_of(run(path, "--all-starts", "--planner", "greedy", "--json"))
    reference = 1.0 if experiment is None else zero_shot_ratio("office", experiment)
    assert greedy["success_rate"] == 1.0 and greedy["return_ratio"] == pytest.approx(reference, abs=1e-9)
    if experiment is not None:
        assert greedy["return_ratio"] < summary["return_ratio"]  # the global plan above does better here


def test_long_task_on_office_long():
    summary = summary_of(run(str(TASKS / "office-long" / "long.ltl"), "--episodes", "40", "--seed", "3", "--json"))
    # The README's claim: the shipped bundle's machine succeeds zero-shot in every episode (deterministic env),
    # and the global plan is the optimum from each start it is given.
    assert summary["success_rate"] == 1.0 and summary["return_ratio"] == pytest.approx(1.0)


def test_robustness_task_needs_the_alphabet():
    task = str(TASKS / "office-sink" / "office-until-coffee.ltl")
    aware = summary_of(run(task, "--all-starts", "--planner", "greedy", "--json"))
    blind = summary_of(run(task, "--all-starts", "--planner", "greedy", "--no-alphabet", "--max-steps", "100", "--json"))
    assert blind["success_rate"] == 0.0
    # Deterministic, every start once: the README's 54%, 51 of the 94 starts (which ones fail is checked below).
    assert aware["success_rate"] == pytest.approx(51 / 94)
    # What still fails is the sink: the starts whose nearest coffee is the one at (8, 2), which ends the episode;
    # besides, a start that can only meet the office before any coffee fails the task's "!office U coffee".
    env = make_env("office-sink")
    primitives = load_bundle(default_bundle("office-sink"), env)
    sm, _ = skill_machine_for_env(read_compile_input(task), env, bundle_constraints=primitives.constraints)
    starts = list(model_of(env).start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner="greedy", record=True)
    failed = [e for e in episodes if not e.success]
    assert all(e.outcome == "failure" for e in failed)
    at_sink = [e for e in failed if e.cells[-1] == env.unwrapped.sink]
    assert len(at_sink) > len(failed) / 2 and all("office" in e.labels[-1] for e in failed if e not in at_sink)
    assert aware["failure_rate"] == pytest.approx(len(failed) / len(starts)) and aware["timeout_rate"] == 0.0


def test_record_draws_the_path(tmp_path):
    picture = tmp_path / "coffee.png"
    result = run(COFFEE, "--start", "classic", "--episodes", "1", "--record", str(picture))
    assert result.exit_code == 0, result.stderr
    assert picture.read_bytes()[:4] == b"\x89PNG"
    svg = tmp_path / "coffee.svg"
    run(COFFEE, "--start", "classic", "--episodes", "1", "--record", str(svg))
    assert svg.read_text().startswith("<svg") and "polyline" in svg.read_text()


def test_render_ansi_animates_on_stderr():
    result = run(COFFEE, "--start", "classic", "--episodes", "1", "--render", "ansi", "--delay", "0")
    assert result.exit_code == 0
    assert result.stderr.count("action ") == 15  # the global plan's 15 steps (the greedy machine takes 31)
    assert "labels: coffee" in result.stderr


def test_few_shot_learning_writes_the_curve_and_q(tmp_path):
    curve, q = tmp_path / "curve.csv", tmp_path / "q.npy"
    result = run(COFFEE, "--episodes", "5", "--learn", "4000", "--compare-ql", "--eval-every", "2000",
                 "--curve", str(curve), "--save-q", str(q), "--json")
    learning = json.loads(result.stdout)["learning"]
    assert set(learning) == {"ql-sm", "ql"}
    assert learning["ql-sm"]["initial_return"] > learning["ql"]["initial_return"] == 0.0
    lines = curve.read_text().splitlines()
    assert lines[0] == "method,steps,mean_return,success_rate" and len(lines) == 1 + 2 * 3
    assert np.load(q, allow_pickle=False).shape == (108, 4, 4)


def test_bring_your_own_env_end_to_end(tmp_path):
    bundle = tmp_path / "lake.wvf"
    trained = CliRunner().invoke(cli, ["train", "--env", "FrozenLake-v1", "--labeller", LABELLER,
                                       "--method", "value-iteration", "-o", str(bundle)])
    assert trained.exit_code == 0, trained.stderr
    machine = tmp_path / "lake.sm.json"
    compiled = CliRunner().invoke(cli, ["compile", LAKE, "--env", "frozen-lake", "-o", str(machine)])
    assert compiled.exit_code == 0, compiled.stderr
    summary = summary_of(run(str(machine), "--env", "FrozenLake-v1", "--labeller", LABELLER,
                             "--bundle", str(bundle), "--episodes", "100", "--json"))
    # Measured 0.63-0.80 over --seed 0-4 (mean 0.72, about a tenth timing out at the step limit): 0.5 is that
    # mean less five binomial standard errors of 100 episodes (0.045 each).
    assert summary["success_rate"] > 0.5 and summary["optimal_return"] is not None
    # No policy reaches the goal more often than the product optimum's success probability (by value
    # iteration on the lake's own model), allowing three binomial standard errors for 100 sampled episodes;
    # and below 1 every policy falls in now and then (all 100 succeeding: about 0.82 ** 100 ~ 2e-9).
    lake = make_env("FrozenLake-v1", labeller=LABELLER)
    sm, _ = skill_machine_for_env(read_compile_input(LAKE), lake)
    best = float(solve(model_of(lake), sm, sm.gamma).success[0])
    assert best < 1.0
    assert summary["success_rate"] <= best + 3 * np.sqrt(best * (1 - best) / 100)
    assert summary["failure_rate"] > 0.0


def one_line_error(result, status: int = 2) -> str:
    assert result.exit_code == status, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    first = result.stderr.splitlines()[0]
    assert first.startswith("smc: error: ")
    return first


def test_bundle_of_another_env(tmp_path):
    line = one_line_error(run(COFFEE, "--bundle", str(ROOT / "smc" / "bundles" / "four-rooms.wvf")))
    assert "env" in line


def test_bundle_with_other_constraints(tmp_path):
    env = make_env("office")
    bundle = save_bundle(value_iteration(env, ()), tmp_path / "plain.wvf")
    line = one_line_error(run(COFFEE, "--bundle", str(bundle)))
    assert "constraint 'decoration'" in line


def test_task_proposition_the_env_lacks(tmp_path):
    task = tmp_path / "tea.ltl"
    task.write_text("F tea\n")
    line = one_line_error(run(str(task), "--env", "office"))
    assert "'tea' does not exist in env" in line


def test_skill_machine_of_an_unknown_schema(tmp_path):
    machine = tmp_path / "future.sm.json"
    CliRunner().invoke(cli, ["compile", COFFEE, "-o", str(machine)])
    document = json.loads(machine.read_text())
    document["schema"] = "smc.skill-machine/9"
    machine.write_text(json.dumps(document))
    line = one_line_error(run(str(machine), "--env", "office"))
    assert "schema" in line and "newer" in line


def test_zero_episodes():
    one_line_error(run(COFFEE, "--episodes", "0"))


def test_env_is_needed_for_a_machine_file(tmp_path):
    machine = tmp_path / "coffee.sm.json"
    CliRunner().invoke(cli, ["compile", COFFEE, "-o", str(machine)])
    assert "--env" in one_line_error(run(str(machine)))


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("def label(obs, info):\n    raise RuntimeError('boom')\nlabel.propositions = ('goal', 'hole')\n", "boom"),
        ("def label(obs, info):\n    return {'lava'}\nlabel.propositions = ('goal', 'hole')\n", "lava"),
    ],
)
def test_bad_labellers(tmp_path, body, message):
    module = tmp_path / "badlabels.py"
    module.write_text(body)
    curve = tmp_path / "curve.csv"
    result = run(LAKE, "--env", "FrozenLake-v1", "--labeller", f"{module}:label",
                 "--bundle", str(ROOT / "smc" / "bundles" / "frozen-lake.wvf"), "--learn", "100", "--curve", str(curve))
    assert message in one_line_error(result)
    assert not curve.exists()


def test_learning_options_need_learn():
    assert "--learn" in one_line_error(run(COFFEE, "--curve", "x.csv"))


def test_real_process_has_no_traceback(tmp_path):
    done = subprocess.run([sys.executable, "-m", "smc", "run", COFFEE, "--episodes", "0"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_negative_delay_is_a_usage_error():
    # Regression: time.sleep(-1) raised ValueError with a traceback.
    assert "--delay" in one_line_error(run(COFFEE, "--episodes", "1", "--render", "ansi", "--delay", "-1"))


def test_a_bad_output_path_leaves_no_other_output(tmp_path):
    # Regression: the picture was written, then the curve's missing directory failed.
    picture = tmp_path / "path.svg"
    result = run(COFFEE, "--episodes", "1", "--record", str(picture), "--learn", "100",
                 "--curve", str(tmp_path / "missing" / "curve.csv"))
    assert "does not exist" in one_line_error(result)
    assert not picture.exists()
    assert "ending in .svg, .png" in one_line_error(run(COFFEE, "--episodes", "1", "--record", str(tmp_path / "path.jpg")))


def test_steps_to_95_percent_uses_the_optimum_the_curve_is_measured_on():
    # Regression: the target was 95% of the optimum from the episodes' starts
    # (here one start), but the curve is the mean over every start state, so
    # the target could be out of reach (None) or too easy.
    from smc.envs import model_of
    from smc.envs.solve import solve
    from smc.pipeline import skill_machine_for_env
    from smc.runtime.fewshot import LearningCurve
    from smc.skills import default_bundle, load_bundle

    result = run(COFFEE, "--episodes", "1", "--seed", "3", "--learn", "30000", "--json")
    report = json.loads(result.stdout)
    env = make_env("office")
    sm, _ = skill_machine_for_env(COFFEE, env, bundle_constraints=load_bundle(default_bundle("office"), env).constraints)
    optimum = float(solve(model_of(env), sm, sm.gamma).values.mean())
    assert report["summary"]["optimal_return"] > optimum  # one lucky start: an easier-looking task
    learned = report["learning"]["ql-sm"]
    curve = LearningCurve(tuple(learned["steps"]), tuple(learned["mean_return"]), tuple(learned["success_rate"]))
    assert learned["steps_to_95_percent_of_optimal"] == curve.steps_to_reach(0.95 * optimum)
    assert learned["steps_to_95_percent_of_optimal"] is not None


def test_compile_options_are_refused_for_a_compiled_machine(tmp_path):
    machine = tmp_path / "coffee.sm.json"
    CliRunner().invoke(cli, ["compile", COFFEE, "-o", str(machine)])
    for option in (["--gamma", "0.5"], ["--no-alphabet"], ["--repeat"], ["--constraints", ""]):
        line = one_line_error(run(str(machine), "--env", "office", *option))
        assert option[0] in line and "compiled skill machine" in line
    assert run(str(machine), "--env", "office", "--episodes", "3").exit_code == 0


@pytest.mark.parametrize("task", sorted((TASKS / "four-rooms").glob("*.ltl")), ids=lambda p: p.stem)
def test_four_rooms_compositions_are_optimal(task):
    summary = summary_of(run(str(task), "--all-starts", "--json"))
    # Deterministic, and the global plan follows every route through the values: the optimum from every start
    # (README: four-rooms 1.000), to rounding.
    assert summary["success_rate"] == 1.0 and summary["return_ratio"] == pytest.approx(1.0)


def test_the_global_plan_succeeds_where_the_greedy_machine_sinks():
    """office-sink: heading for the nearest coffee can end in the sink; the plan goes round it."""
    for name in ("coffee", "office-until-coffee"):
        result = run(str(TASKS / "office-sink" / f"{name}.ltl"), "--all-starts", "--json")
        report = json.loads(result.stdout)
        assert result.exit_code == 0 and report["planner"] == "global" and report["summary"]["surprised_episodes"] == 0
        assert report["summary"]["success_rate"] == 1.0 and report["summary"]["return_ratio"] == pytest.approx(1.0)


def test_explain_prints_the_planned_targets_and_record_numbers_them(tmp_path):
    picture = tmp_path / "plan.svg"
    result = run(COFFEE, "--start", "classic", "--episodes", "1", "--explain", "--record", str(picture), "--json")
    assert result.exit_code == 0, result.stderr
    assert "global plan from (2, 1) in machine state 0: 15 steps" in result.stderr
    assert "(3, 6)" in result.stderr and "(4, 4)" in result.stderr
    route = json.loads(result.stdout)["route"]
    moving = [leg for leg in route["legs"] if leg["next_machine_state"] != leg["machine_state"]]
    assert [leg["labels"] for leg in moving] == [["coffee"], ["office"]] and route["steps"] == 15
    assert all(leg["followed"] for leg in route["legs"])
    svg = picture.read_text()
    assert ">1<" in svg and ">2<" in svg and ">3<" not in svg  # the two targets, numbered
    greedy = run(COFFEE, "--start", "classic", "--episodes", "1", "--planner", "greedy", "--explain")
    assert greedy.exit_code == 2 and "greedy planner" in greedy.stderr


def test_a_label_goal_bundle_cannot_plan_globally(tmp_path):
    """Old bundles load and run greedily by default; asking for the global plan is one line and exit 2."""
    old = tmp_path / "old.wvf"
    save_bundle(value_iteration(make_env("office"), ("decoration",)), old)
    manifest = json.loads((old / "manifest.json").read_text())
    manifest["schema"] = "smc.wvf-bundle/1"  # as smc wrote it before state goals
    del manifest["goal_kind"]
    manifest["sha256"] = manifest_digest(manifest)
    (old / "manifest.json").write_text(json.dumps(manifest))
    default = run(COFFEE, "--bundle", str(old), "--episodes", "3", "--json")
    assert default.exit_code == 0 and json.loads(default.stdout)["planner"] == "greedy"
    refused = run(COFFEE, "--bundle", str(old), "--planner", "global")
    assert refused.exit_code == 2 and refused.stdout == ""
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"smc: error: {old}: --planner global needs a bundle with state goals")


def test_assumed_routes_warn_with_the_proposition():
    """FrozenLake is stochastic: the plan cannot follow its routes, so it names what it may cross unseen."""
    result = run(LAKE, "--episodes", "200", "--json")
    assert result.exit_code == 0
    assert "smc: warning: the global plan may cross what it cannot see: crossing a state showing hole" in result.stderr
    assert "--constraints hole --goals states" in result.stderr
    report = json.loads(result.stdout)
    assert report["planner"] == "global" and report["summary"]["surprised_episodes"] >= 1


def test_the_readme_shows_what_smc_run_prints() -> None:
    # Regression: the README's sample table had drifted from the real output.
    root = Path(__file__).resolve().parents[2]
    readme = (root / "README.md").read_text(encoding="utf-8")
    block = readme.split("```console\n$ smc run --env office tasks/office/coffee.ltl\n", 1)[1].split("```", 1)[0]
    smc = Path(sys.executable).with_name("smc")
    done = subprocess.run([str(smc), "run", "--env", "office", "tasks/office/coffee.ltl"], cwd=root,
                          capture_output=True, text=True, check=False, env={**os.environ, "COLUMNS": "80"})
    assert done.returncode == 0, done.stderr
    shown = [line.rstrip() for line in done.stdout.splitlines()]
    assert shown == block.splitlines()


def _smc_json(*args: str, cwd: Path | None = None) -> dict:
    done = subprocess.run([str(Path(sys.executable).with_name("smc")), *args, "--json"], cwd=cwd,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_all_starts_runs_episodes_per_start_on_a_stochastic_env() -> None:
    # Regression: --all-starts ran one episode per start and ignored --episodes, even on slippery ice.
    lake = summary_of(run(LAKE, "--all-starts", "--episodes", "40", "--json"))
    assert lake["episodes"] == 40  # FrozenLake has one start state
    office = summary_of(run(COFFEE, "--all-starts", "--episodes", "40", "--json"))
    assert office["episodes"] == 94  # deterministic: one episode per start says it all


def test_until_avoids_what_it_fails_on(tmp_path: Path) -> None:
    # Regression: `!decoration U coffee` planned plain `coffee` and failed 40% of episodes from all starts.
    task = tmp_path / "until.ltl"
    task.write_text("# constraints: decoration\n!decoration U coffee\n")
    assert summary_of(run(str(task), "--env", "office", "--all-starts", "--json"))["success_rate"] == 1.0


def test_every_command_taking_env_plans_the_same_machine(tmp_path: Path) -> None:
    # A task without a constraints header: with --env, every command plans with the env's constraints.
    task = tmp_path / "t.ltl"
    task.write_text("F (coffee & X F office) & G !decoration\n")
    compiled = tmp_path / "t.sm.json"

    def smc(*args: str) -> str:  # in-process: what is checked is the machine each command plans, not the process
        result = CliRunner().invoke(cli, list(args), catch_exceptions=False)
        assert result.exit_code == 0, result.stderr
        return result.stdout

    smc("compile", str(task), "--env", "office", "-o", str(compiled))
    assert json.loads(compiled.read_text())["constraints"] == ["decoration"]
    assert smc("viz", str(task), "--emit", "sm", "--env", "office") == smc("viz", str(compiled))
    assert smc("viz", str(task), "--emit", "sm") != smc("viz", str(compiled))  # without --env: no constraints
    from_task = summary_of(run(str(task), "--env", "office", "--episodes", "20", "--json"))
    from_machine = summary_of(run(str(compiled), "--env", "office", "--episodes", "20", "--json"))
    assert from_task == from_machine


def test_a_labeller_in_the_current_folder_is_found(tmp_path: Path) -> None:
    # Regression: --labeller mylabels:cliff did not find ./mylabels.py, as the README promises.
    (tmp_path / "mylabels.py").write_text(
        "def cliff(obs, info):\n    return {'goal'} if obs == 47 else ()\ncliff.propositions = ('goal',)\n"
    )
    (tmp_path / "cliff.ltl").write_text("F goal\n")
    smc = str(Path(sys.executable).with_name("smc"))
    trained = subprocess.run([smc, "train", "--env", "CliffWalking-v1", "--labeller", "mylabels:cliff",
                              "--method", "value-iteration", "-o", "cliff.wvf"], cwd=tmp_path, capture_output=True,
                             text=True, check=False)
    assert trained.returncode == 0, trained.stderr
    report = _smc_json("run", "cliff.ltl", "--env", "CliffWalking-v1", "--labeller", "mylabels:cliff",
                       "--bundle", "cliff.wvf", "--episodes", "5", cwd=tmp_path)
    assert report["summary"]["success_rate"] == 1.0


def test_frozen_lake_8x8_runs_labelled_from_its_own_map(tmp_path: Path) -> None:
    # Regression: FrozenLake's labeller read the 4 x 4 map: an IndexError on FrozenLake8x8.
    bundle = str(tmp_path / "l.wvf")
    trained = CliRunner().invoke(cli, ["train", "--env", "FrozenLake8x8-v1", "--method", "value-iteration", "-o", bundle],
                                 catch_exceptions=False)
    assert trained.exit_code == 0, trained.stderr
    for labeller in ([], ["--labeller", "smc.envs.frozenlake:frozenlake_labeller"]):
        summary = summary_of(run(LAKE, "--env", "FrozenLake8x8-v1", *labeller, "--bundle", bundle,
                                 "--episodes", "30", "--json"))
        # Measured 0.76 over 300 episodes (a fifth fall in a hole, as the discounted optimum risks them);
        # for 30 episodes 0.3 is six binomial standard errors (0.078) below that; a labeller reading the
        # wrong map never finds the goal.
        assert summary["success_rate"] > 0.3


def test_the_seed_reaches_few_shot_learning_through_a_real_process(tmp_path):
    """Two seeds explore differently, so their learning curves differ; one seed is the same in-process."""
    args = [COFFEE, "--episodes", "1", "--learn", "3000", "--eval-every", "1000", "--json"]
    curves = {}
    for seed in ("0", "1"):
        done = subprocess.run([sys.executable, "-m", "smc", "run", *args, "--seed", seed],
                              capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert done.returncode == 0, done.stderr
        curves[seed] = json.loads(done.stdout)["learning"]["ql-sm"]["mean_return"]
    assert curves["0"] != curves["1"]
    again = json.loads(run(*args, "--seed", "1").stdout)["learning"]["ql-sm"]["mean_return"]
    assert again == curves["1"]  # the difference is the seed's, not noise


WALK = '''
import gymnasium


class Walk(gymnasium.Env):
    """A corridor of five cells, walked left (0) or right (1): no model, no list of labels."""

    observation_space = gymnasium.spaces.Discrete(5)
    action_space = gymnasium.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.cell = 0
        return self.cell, {}

    def step(self, action):
        bumped = self.cell == 0 and action == 0  # into the left wall: only the reward shows it
        self.cell = max(0, min(4, self.cell + (1 if action == 1 else -1)))
        return self.cell, -1.0 if bumped else 0.0, self.cell == 4, False, {}


gymnasium.register("Walk-v0", entry_point=Walk, max_episode_steps=50)


def far(obs, info):
    return {"far"} if obs == 4 else ()


far.propositions = ("far",)


def bump(obs, info):
    return {"bump"} if info.get("reward", 0) < 0 else ()


bump.propositions = ("bump",)
'''


def test_an_env_that_cannot_list_its_labels_is_run_and_compiled_as_it_is_trained(tmp_path: Path) -> None:
    # Regression: smc run and smc compile --env refused an env smc train accepted, because it could not
    # list its possible labels; and smc compile had no --labeller.
    (tmp_path / "walk.py").write_text(WALK)
    (tmp_path / "far.ltl").write_text("F far\n")
    smc = str(Path(sys.executable).with_name("smc"))
    env = ["--env", "walk:Walk-v0", "--labeller", "walk:far"]
    trained = subprocess.run([smc, "train", *env, "--steps", "1000", "-o", "walk.wvf"], cwd=tmp_path,
                             capture_output=True, text=True, check=False)
    assert trained.returncode == 0, trained.stderr
    done = subprocess.run([smc, "run", "far.ltl", *env, "--bundle", "walk.wvf", "--episodes", "3", "--json"],
                          cwd=tmp_path, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("cannot list its possible labels, so the task is planned over every label set") == 1
    report = json.loads(done.stdout)
    assert report["alphabet"] is False and report["summary"]["success_rate"] == 1.0
    (tmp_path / "letters.json").write_text('[[], ["far"]]')
    listed = subprocess.run([smc, "run", "far.ltl", *env, "--bundle", "walk.wvf", "--episodes", "3", "--json",
                             "--alphabet", "letters.json"], cwd=tmp_path, capture_output=True, text=True, check=False)
    assert listed.returncode == 0 and "cannot list" not in listed.stderr, listed.stderr
    assert json.loads(listed.stdout)["alphabet"] is True
    compiled = subprocess.run([smc, "compile", "far.ltl", *env, "--alphabet", "letters.json"], cwd=tmp_path,
                              capture_output=True, text=True, check=False)
    assert compiled.returncode == 0, compiled.stderr
    assert json.loads(compiled.stdout)["alphabet"] == [[], ["far"]]


def test_all_starts_starts_taxi_in_each_of_its_start_states(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Regression: --all-starts asked reset(options={"start_state": s}), which Gymnasium's toy-text envs
    # ignore, so Taxi (whose model smc derives) was refused: "the env did not start in state ...".
    # In-process (the labeller module in the current folder is found by a real process in the test above), its
    # module named for this test alone: an imported module stays imported.
    (tmp_path / "taxi_aboard.py").write_text(
        "def aboard(obs, info):\n    return {'aboard'} if (obs // 4) % 5 == 4 else ()\n"
        "aboard.propositions = ('aboard',)\n"
    )
    (tmp_path / "aboard.ltl").write_text("F aboard\n")
    monkeypatch.chdir(tmp_path)
    env = ["--env", "Taxi-v4", "--labeller", "taxi_aboard:aboard"]
    trained = CliRunner().invoke(cli, ["train", *env, "--method", "value-iteration", "-o", "taxi.wvf"],
                                 catch_exceptions=False)
    assert trained.exit_code == 0, trained.stderr
    summary = summary_of(run("aboard.ltl", *env, "--bundle", "taxi.wvf", "--all-starts", "--json"))
    assert summary["episodes"] == 300  # 25 cells x 4 passenger places x 3 other destinations
    assert summary["success_rate"] == 1.0 and summary["return_ratio"] == pytest.approx(1.0)
    # The starts really differ: the mean number of steps to the passenger is neither 1 nor a single start's.
    assert 3 < summary["mean_steps"] < 10


TAXI_AT_B = """\
def labels(obs, info):
    row, col, passenger = obs // 100, obs // 20 % 5, obs // 4 % 5
    return {name for name, shown in (("at_b", (row, col) == (4, 3)), ("aboard", passenger == 4)) if shown}
labels.propositions = ("aboard", "at_b")
"""


def test_an_episode_that_starts_on_a_constraint_may_leave_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Regression: leaving a constraint counted as violating it, so from the 9 starts with the taxi at B
    # and the passenger elsewhere (state 462 among them) every skill value was 0 and the tie bumped the
    # wall, re-entered B and failed G !at_b. Only the 75 starts with the passenger at B (picked up there,
    # so B is entered) must fail: 225 of 300 succeed, optimally (0.72 and a ratio of 0.967 before).
    (tmp_path / "taxi_at_b.py").write_text(TAXI_AT_B)  # in-process, as the Taxi test above
    (tmp_path / "safe.ltl").write_text("F aboard & G !at_b\n")
    monkeypatch.chdir(tmp_path)
    env = ["--env", "Taxi-v4", "--labeller", "taxi_at_b:labels"]
    trained = CliRunner().invoke(cli, ["train", *env, "--constraints", "at_b", "--method", "value-iteration",
                                       "-o", "taxi.wvf"], catch_exceptions=False)
    assert trained.exit_code == 0, trained.stderr
    summary = summary_of(run("safe.ltl", *env, "--bundle", "taxi.wvf", "--all-starts", "--json"))
    assert summary["episodes"] == 300 and summary["success_rate"] == pytest.approx(0.75)
    assert summary["return_ratio"] == pytest.approx(1.0)


def test_a_labeller_reads_the_step_reward_where_only_the_reward_shows_the_event(tmp_path: Path) -> None:
    # Bumping into the corridor's left wall leaves the agent where it was: only the reward says it happened.
    pytest.importorskip("torch")
    (tmp_path / "walk.py").write_text(WALK)
    (tmp_path / "bump.ltl").write_text("F bump\n")
    smc = str(Path(sys.executable).with_name("smc"))
    env = ["--env", "walk:Walk-v0", "--labeller", "walk:bump"]
    # Tables need labels that follow from the observation; a network learns from the labels each step shows.
    trained = subprocess.run([smc, "train", *env, "--learner", "dqn", "--steps", "500", "-o", "walk.wvf"],
                             cwd=tmp_path, capture_output=True, text=True, check=False)
    assert trained.returncode == 0, trained.stderr
    report = _smc_json("run", "bump.ltl", *env, "--bundle", "walk.wvf", "--episodes", "3", cwd=tmp_path)
    assert report["summary"]["success_rate"] == 1.0 and report["summary"]["mean_steps"] == 1.0


def test_a_task_files_steps_header_caps_episodes_unless_max_steps_is_given(tmp_path) -> None:
    task = tmp_path / "far.ltl"
    task.write_text("# env: office\n# steps: 3\nF mail & F office & F coffee\n")
    capped = summary_of(run(str(task), "--episodes", "4", "--json"))
    assert capped["timeout_rate"] == 1.0 and capped["mean_steps"] == 3
    longer = summary_of(run(str(task), "--episodes", "4", "--max-steps", "300", "--json"))
    assert longer["success_rate"] == 1.0 and longer["mean_steps"] > 3
