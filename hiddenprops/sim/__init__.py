"""PyBullet simulation of stacking (extra ``[sim]``): scenes, all stacking orders, the fine-tuning
dataset and synthetic sensor recordings.  Importing this package does not import pybullet."""
