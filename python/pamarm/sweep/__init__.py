"""Parameter studies and batches on dask.distributed: sweep files, tasks, runner.

The API below is imported on first use (pamarm.lazy_exports): importing pamarm.sweep.cli
to build the `pamarm` parser does not load numpy, pandas, matplotlib or dask.
"""

from .. import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    ".spec": ("SweepSpec", "load_sweep"),
    ".runner": ("run_sweep", "run_serial"),
})
