"""Training, evaluation, the study, statistics and figures, in the order of the pipeline:

- :mod:`agent.learners`: what trains a policy and how a trained policy acts;
- :mod:`agent.train`, :mod:`agent.evaluate`, :mod:`agent.analyse`: the study's stages;
- :mod:`agent.run`: a study or a sweep of them, locally or on Ray; :mod:`agent.cli`: ``pudrive``;
- shared by all: :mod:`agent.config`, :mod:`agent.run_folder` (the run folder's layout),
  :mod:`agent.tables`, :mod:`agent.envs`, :mod:`agent.lifetime`.

Talks to the environment only through Gymnasium (``gymnasium.make`` of the id that
``sumo_scenario`` registers).
"""
