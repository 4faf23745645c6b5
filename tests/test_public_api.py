"""The public API shown in README.md keeps working: its imports run and the names it cites exist.

README.md is parsed at test time: every ``from torchrl_suas... import ...`` / ``import torchrl_suas...``
statement of its ```python blocks is executed, and every dotted ``torchrl_suas.x.y`` name in its
inline code (the "paper concept -> module" table and the prose) is resolved with importlib + getattr.
"""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
TEXT = README.read_text(encoding="utf-8")

FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```", re.M | re.S)
PYTHON_BLOCKS = [body for lang, body in FENCE.findall(TEXT) if lang.strip().lower() in ("python", "py", "python3")]
IMPORT = re.compile(
    r"^[ \t]*(from[ \t]+torchrl_suas(?:\.\w+)*[ \t]+import[ \t]+(?:\([^)]*\)|[^\n#;]+)"
    r"|import[ \t]+torchrl_suas(?:\.\w+)*(?:[ \t]+as[ \t]+\w+)?(?:[ \t]*,[ \t]*[\w.]+(?:[ \t]+as[ \t]+\w+)?)*)",
    re.M,
)
IMPORTS = [m.strip() for block in PYTHON_BLOCKS for m in IMPORT.findall(block)]

# inline code spans outside the fenced blocks; a span may wrap onto the next line
INLINE = re.findall(r"`([^`]+)`", FENCE.sub("", TEXT))
DOTTED = re.compile(r"(?<![\w./])torchrl_suas(?:\.[A-Za-z_]\w*)+")
NAMES = sorted({name for span in INLINE for name in DOTTED.findall(span)})


def resolve(dotted: str):
    """The object named ``dotted``: submodules imported as needed, then attributes. Fails if missing."""
    parts = dotted.split(".")
    obj = importlib.import_module(parts[0])
    path = parts[0]
    for part in parts[1:]:
        path = f"{path}.{part}"
        if hasattr(obj, part):
            obj = getattr(obj, part)
        elif hasattr(obj, "__path__") and importlib.util.find_spec(path) is not None:
            obj = importlib.import_module(path)
        else:
            pytest.fail(f"README.md names {dotted}, but {path} does not exist")
    return obj


def test_readme_public_api_was_parsed():
    assert IMPORTS, "no torchrl_suas import statement parsed from README.md's python blocks"
    assert NAMES, "no torchrl_suas.* name parsed from README.md's inline code"
    # every line of a python block that starts an import of the package was captured
    starts = [line for block in PYTHON_BLOCKS for line in block.splitlines()
              if re.match(r"\s*(from|import)\s+torchrl_suas\b", line)]
    assert len(starts) == len(IMPORTS), (starts, IMPORTS)


CASES = [("import", s) for s in IMPORTS] + [("name", n) for n in NAMES]


@pytest.mark.parametrize("kind, text", CASES, ids=[f"{k}:{t}" for k, t in CASES])
def test_readme_public_api_works(kind, text):
    if kind == "import":
        namespace: dict = {}
        exec(compile(text, str(README), "exec"), namespace)  # an ImportError fails the test
        assert [k for k in namespace if k != "__builtins__"], text
    else:
        assert resolve(text) is not None
