"""The SUMO scenario, the perturbed bird's-eye mask and the Gymnasium environment.

Importing the package registers ``UncertainPerception-v0``. This package never imports
``agent``.
"""

from gymnasium.envs.registration import register, registry

ENV_ID = "UncertainPerception-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="sumo_scenario.env:UncertainPerceptionEnv")

__all__ = ["ENV_ID"]
