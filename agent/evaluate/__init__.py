"""Stage 2, evaluation: episodes of a policy or a classical driver (:mod:`agent.evaluate.episodes`,
:mod:`agent.evaluate.drivers`), their metrics, the test protocol on paired episodes
(:mod:`agent.evaluate.testing`), the redundancy diagnostic and watching an episode."""
