"""The method on spatial chains (hinges about any axis, a base that turns about three axes):
kinematics, reach, the 3-D representation spaces, the chain kinds and the integrated path."""
