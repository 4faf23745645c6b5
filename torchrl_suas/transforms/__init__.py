"""torchrl_suas.transforms."""
