"""The Python core of the harness: every script and test imports what it shares from here.

  paths     where things are: the repository, patches, scenes, builds, results
  files     atomic writes (the same temporary-name scheme as util/atomic_file.h), JSON reading
  variants  the variant registry, read from patches/series.*; preparing patched builder copies
  scenes    the scene manifest, the scene catalog, the scene sets the checks use
  runner    running an sbvh binary (or any command) with a time-out, in its own process group
  tally     pass/fail/skip bookkeeping with the summary line and exit status the checks print
  machine   what machine a result came from
  provenance  whether new measurements may join stored ones (same builder sources, scene file)
  results   reading stored sweep results
  stats     statistics for figures and the report (numpy, scipy)
  meshconv  OBJ/PLY to GLB (numpy)

paths, files, variants, scenes, runner, tally, machine, provenance and results need only the
standard library; the sweep needs numpy and scipy too, through stats (each cell's precision)."""
