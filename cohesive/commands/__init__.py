"""One module per `cohesive` sub-command.  Each defines ``register(subparsers)``, which adds its parser and
sets ``func`` to a handler ``(args) -> int`` (the exit status)."""
