"""The robot as its maker publishes it: MJCF or URDF read into one compiled MuJoCo model with the
task's names, and the checks that refuse anything that pushes or couples the base from outside."""
