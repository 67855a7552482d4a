"""``python -m graspless.simulate PLAN.json [--html out.html] [--csv out.csv]``: execute a saved
plan in MuJoCo (see :func:`graspless.simulate`). Exit code 0 when the plan succeeds in
simulation, 1 when it fails, 2 for unreadable input."""

import sys

from graspless.simulation import main

if __name__ == "__main__":
    sys.exit(main())
