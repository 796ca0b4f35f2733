"""The command line and verification harness of cohesive-rheology: the only code importing all three packages."""
