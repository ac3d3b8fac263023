"""The rsplan command: one module per subcommand, each a thin layer over rsplan.plan, sim.run and
sim.sweep; the console's status lines; the exit codes."""
