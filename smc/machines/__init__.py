"""Machines built from a task's automaton: reward machines and their file formats."""

from __future__ import annotations

from smc.machines.reward import RewardMachine, RMEdge, reward_machine

__all__ = ["RMEdge", "RewardMachine", "reward_machine"]
