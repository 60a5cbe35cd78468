"""Controllers that act in the warehouse: the paper's baseline and RL adapters."""
