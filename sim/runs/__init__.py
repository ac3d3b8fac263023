"""A run of one task: plan, simulate in MuJoCo, judge, record and report; one module per pipeline
(rsplan.pipeline), chosen in sim.pipelines."""
