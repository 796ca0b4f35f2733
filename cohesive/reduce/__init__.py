"""Other codes' time series -> table rows (`cohesive reduce`): the readers of LAMMPS logs and CSV/Parquet
series, the spec that names their variables and conditions, and the reduction with dem.stationarity's
analysis."""
