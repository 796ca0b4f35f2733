"""DEM campaigns (`cohesive sweep`, `cohesive reanalyse`): a TOML spec's grid of run points, the sweep that
runs them one folder each, and the re-analysis of a campaign's folders into its table."""
