"""Write ``torchrl_suas/conf/<recipe>.yaml`` for every recipe: its schema's defaults, the file users copy.

    python tools/write_conf.py

``tests/test_conf.py`` checks that every file equals its schema's defaults, key for key.
"""

from torchrl_suas.recipes.registry import RECIPES
from torchrl_suas.runs.compose import CONF_DIR
from torchrl_suas.runs.config import to_yaml

HEADER = """# torchrl-suas {name}: {summary}
# The defaults of the recipe's schema ({module}.{schema}), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas {name} --config-dir <dir> --config-name <file>
"""


def main() -> None:
    for name, recipe in RECIPES.items():
        path = CONF_DIR / f"{name}.yaml"
        header = HEADER.format(name=name, summary=recipe.summary, module=recipe.module, schema=recipe.schema_name)
        path.write_text(header + to_yaml(recipe.schema))
        print(path)


if __name__ == "__main__":
    main()
