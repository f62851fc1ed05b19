"""Training, evaluation, the study, statistics and figures, in the order of the pipeline:

- :mod:`agent.learners`: what trains a policy and how a trained policy acts;
- :mod:`agent.train`, :mod:`agent.evaluate`, :mod:`agent.analyse`: the study's stages;
- :mod:`agent.run`: a study or a sweep of them, locally or on Ray; :mod:`agent.cli`: ``pudrive``;
- shared by all: :mod:`agent.config`, :mod:`agent.run_folder` (the run folder's layout),
  :mod:`agent.tables`, :mod:`agent.envs`, :mod:`agent.lifetime`.

Runs episodes only through Gymnasium (``gymnasium.make`` of the id that ``sumo_scenario``
registers: the env's steps, observations and infos). Besides, it reads ``sumo_scenario``'s
descriptions of the task to validate, plan and report: the config models
(``sumo_scenario.config``), the case table (``.cases``), the observation and action
layouts (``.spaces``), the route files' roles and leader profiles (``.scenario_files``),
the user errors (``.errors``), the reward's outcomes (``.reward``), the drawing of saved
frames (``.render``, ``.bev``) and the file checks (``.checks``, ``.netbuild``).
``sumo_scenario`` never imports ``agent``.
"""
