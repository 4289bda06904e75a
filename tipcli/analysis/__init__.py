"""Analysis of runs and of measured cells.

- ``anisotropy``: the paper's Fig. 11, stress anisotropy S against strain-rate anisotropy A,
  and which wall model can reach a point of that plane.
- ``outlines``: measured (reference) outlines and the distance between two outlines.
- ``infer``: the flow coupling and extensibility that a measured steady outline implies.
- ``micrographs``: meridian outlines and tip speeds from a time series of micrographs
  (``tipcli outline``; scikit-image and tifffile, imported on first use).
"""
