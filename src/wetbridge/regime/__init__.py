"""The regime map of wet fluidized beds (thesis 6.4, Fig. 6.17, App. C).

* :mod:`.steady` -- end of the transient (MSER-5), steady mean with batch-means interval,
  the online :class:`~.steady.StopRule` and its replay :func:`~.steady.stop_time`;
* :mod:`.agglomerates` -- agglomerates from bridged pairs or contacts in a periodic box,
  size distribution, percolation (false fluidization);
* :mod:`.verdict` -- the verdict rule per (Bo, BoCa) cell, regime_map.csv;
* :mod:`.plots` -- Figs. 6.5-6.17-like figures;
* :mod:`.impacts` -- impact statistics at contact onset (fix wetbridge/impacts, App. C).
"""
