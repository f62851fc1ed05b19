"""Stage 3, analysis: from a run folder's tables to the paper's findings, statistics over
seeds, the criteria, figures and ``report.md`` (:mod:`agent.analyse.report`), and a
sweep's comparison report (:mod:`agent.analyse.sweep_report`)."""
