"""``biped-teleop sweep SPEC``: many replays on a Dask cluster, cached by run key."""
