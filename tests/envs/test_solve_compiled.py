"""The solver on reward machines compiled by smc itself, against the published numbers.

The hand-written machines of test_solve.py test the solver alone; this file
checks that the compiler's machines and the envs agree with them end to end.
"""

from __future__ import annotations

import pytest

from smc.automata.translate import translate
from smc.envs import make_env, model_of, solve
from smc.logic import parse_formula
from smc.machines import reward_machine

# TASKS.md task 4 with its one surplus closing parenthesis removed (the
# reconstruction there has 12 "(" and 13 ")").
TASK_4 = (
    "F (mail & X F (office & X (mail_left U (!mail_left & office & X F (coffee & X F (office & X "
    "(people U (!people & office & X F (a & X F (b & X F (c & X F (d & X F a)))))))))))) & G !decoration"
)

CASES = [
    ("office", "F (coffee & X F office) & G !decoration", 15),
    ("office", "F (mail & X F office) & G !decoration", 29),
    ("office", "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration", 29),
    ("office", "F (a & X F (b & X F (c & X F d))) & G !decoration", 30),
    ("office-long", TASK_4, 115),
]


@pytest.mark.parametrize(("env", "task", "steps"), CASES)
def test_compiled_machines_reach_the_published_step_counts(env: str, task: str, steps: int) -> None:
    model = model_of(make_env(env, start="classic"))
    assert model is not None
    solution = solve(model, reward_machine(translate(parse_formula(task))), 0.9)
    assert solution.steps == (steps,)
    assert solution.values[0] == pytest.approx(0.9 ** (steps - 1))
