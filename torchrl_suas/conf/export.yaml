# torchrl-suas export: the actor as ONNX (onnxruntime-checked) or torch.export, for onboard inference
# The defaults of the recipe's schema (torchrl_suas.recipes.export.ExportConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas export --config-dir <dir> --config-name <file>
policy: robust
format: onnx
out: ''
overwrite: false
check: true
atol: 1.0e-05
env: {}
