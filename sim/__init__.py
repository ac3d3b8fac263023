"""sim: executes rsplan plans in MuJoCo and measures them; the CLI glue lives here too."""
