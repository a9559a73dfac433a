"""CFD-DEM: wet fluidized beds in a fully periodic box (thesis chapter 6); the gas phase is the
LIGGGHTS fix ``wetbridge/gas`` (src/liggghts), its drag law's Python reference :mod:`.drag`."""
