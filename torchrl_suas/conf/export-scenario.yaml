# torchrl-suas export-scenario: one episode's traffic and routes as a BlueSky .scn scenario file
# The defaults of the recipe's schema (torchrl_suas.recipes.export_scenario.ExportScenarioConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas export-scenario --config-dir <dir> --config-name <file>
seed: 0
episode: 0
batch: 1
out: ''
overwrite: false
env: {}
