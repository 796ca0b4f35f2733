"""The verification harness (`cohesive verify`): the laws fitted and ranked by held-out prediction, the
seed's claims decided with their intervals and sensitivity, the DEM's banding against the continuum's, and
the report that shows it all."""
