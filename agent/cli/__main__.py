"""``python -m agent.cli``: the same as ``pudrive``."""

import sys

from agent.cli import main

sys.exit(main())
