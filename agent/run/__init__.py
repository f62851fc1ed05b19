"""Running the stages: a study (:mod:`agent.run.study`), a sweep of studies on this machine
or a Ray cluster (:mod:`agent.run.sweep`, :mod:`agent.run.ray_executor`), and exporting a
run folder for readers."""
