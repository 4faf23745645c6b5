"""What the tests share: a CI-sized scenario, a bit-for-bit comparison of checkpoint states, and the
scripts of ``tools/`` as modules."""

import importlib.util
import sys
from pathlib import Path

import torch

from torchrl_suas.io.checkpoint import load_checkpoint

# A CI-sized scenario: dense traffic from the first steps (short headway, high rate), 8 slots,
# 40-step episodes, 2 airspaces, 20 steps per iteration (2 iterations per episode).
TINY = [
    "num_envs=2", "rollout_steps=20", "env.horizon=40", "env.n_slots=8", "env.min_headway=2",
    "env.arrival_rate=0.3", "epochs=2", "minibatch_size=64", "model.hidden=16", "model.heads=2",
    "progress=false", "threads=1",
]


def model_state(path):
    return load_checkpoint(path)["state"]


def assert_state_equal(a, b):
    if isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and a.dtype == b.dtype and torch.equal(a, b)
    elif isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_state_equal(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_state_equal(x, y)
    else:
        assert a == b


TOOLS = Path(__file__).parents[1] / "tools"


def load_tool(name):
    """``tools/<name>.py`` as a module (a script, not part of the package; ``tools/`` on the path, as
    when it runs, so that a script can import its sibling)."""
    if str(TOOLS) not in sys.path:
        sys.path.append(str(TOOLS))
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
