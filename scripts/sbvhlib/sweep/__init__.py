"""The measurement engine (scripts/sweep.py is its command, and its docstring the engine's
rules): presets (sbvhlib/presets.py) become cells, cells are visited in shuffled rounds, and
each sample is one process whose record is stored atomically and resumed."""

from .cells import BASE, KINDS, Cell, SweepConfig, make_cells
from .config import configure
from .rounds import run_sweep
from .sample import sample_timeout
from .start import run

__all__ = ["BASE", "KINDS", "Cell", "SweepConfig", "configure", "make_cells", "run", "run_sweep", "sample_timeout"]
