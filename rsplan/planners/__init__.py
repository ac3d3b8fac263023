"""The planners: the planar and the spatial pipeline of named stages, from a task to a verdict (Eq. 23)
and a timed path, and the stages a task's planners share."""
