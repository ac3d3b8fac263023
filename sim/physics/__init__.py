"""MuJoCo executes a plan with the base floating freely: the plant, the controller, the run, what it
measured and the verdict."""
