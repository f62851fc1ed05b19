"""Stage 1, training: one experiment's learner trained with periodic validation, top-k
checkpoints and selection (:mod:`agent.train.training`), side by side with others taking
turns on the cores (:mod:`agent.train.turns`)."""
