"""What a dataset shows (`cohesive dataset`, `cohesive adhesion`): the flow curve, collapse, banding map,
replicas and finite size of a table, and which cohesion-energy number collapses each contact family."""
