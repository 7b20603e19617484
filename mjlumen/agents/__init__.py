"""Agents: tabular Q-learning (numpy only). Deep agents live in the training scripts (SB3)."""

from mjlumen.agents.tabular import Discretiser, QLearningAgent, QLearningConfig

__all__ = ["Discretiser", "QLearningAgent", "QLearningConfig"]
