"""The paper's method on planar chains: the Virtual Manipulator (Eq. 1), kinematics and the generalized
Jacobian (Eq. 27-28, 49-55), the representation spaces (Eq. 16-34), the A* search, the attitude-
aware search, joint limits, redundancy, the timing laws and the integrated trajectory."""
