"""torchrl_suas.recipes."""
