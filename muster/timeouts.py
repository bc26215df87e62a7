"""The run timeout, one name everywhere: `--timeout S` bounds a run in its own clock.

`muster up` (and the benchmarks that start it) count wall seconds: the operator's time, and
what a hung process would otherwise take for ever. `muster sim` counts sim seconds: its clock
is simulated, and a wall-clock bound would make a deterministic run depend on the machine.
"""

from __future__ import annotations

DEFAULT_TIMEOUT = 3600.0  # wall s for `muster up`; the demo takes 10, 100 robots 11 min
DEFAULT_SIM_TIMEOUT = 1e5  # sim s for `muster sim`
