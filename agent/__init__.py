"""Training, evaluation, the study, statistics and figures.

Talks to the environment only through Gymnasium (``gymnasium.make`` of the id that
``sumo_scenario`` registers).
"""
