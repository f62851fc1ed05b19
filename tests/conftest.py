"""Shared fixtures: small real SUMO scenarios written into a temporary folder."""

from __future__ import annotations

import pytest


@pytest.fixture
def make_env():
    """Build ``UncertainPerceptionEnv``s and close them after the test."""
    from sumo_scenario.env import UncertainPerceptionEnv

    made = []

    def factory(config: dict | None = None, **kwargs):
        env = UncertainPerceptionEnv(config, **kwargs)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()


#: What in a test's source (or its fixtures') means it runs the real CLI as a process.
WHOLE_PROGRAM = ("pudrive(", '"agent.cli"', "tiny_study(", "tiny_sweep(", "_run(",
                 "kill_when(")


def pytest_collection_modifyitems(config, items) -> None:
    """Mark the whole-program tests (``-m "not whole_program"``: the quick loop)."""
    import inspect

    for item in items:
        function = getattr(item, "function", None)
        sources = [function, *(item._fixtureinfo.name2fixturedefs.get(name, [None])[-1].func
                               for name in getattr(item, "fixturenames", ())
                               if item._fixtureinfo.name2fixturedefs.get(name))]
        text = ""
        for source in sources:
            try:
                text += inspect.getsource(source)
            except (OSError, TypeError):
                continue
        if any(sign in text for sign in WHOLE_PROGRAM):
            item.add_marker(pytest.mark.whole_program)
