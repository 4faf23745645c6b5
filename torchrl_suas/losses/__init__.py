"""torchrl_suas.losses."""
