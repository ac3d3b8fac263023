"""Synthetic planar chains for scaling benchmarks: an MJCF string with n hinge links.

Proportions follow the paper model: a heavy base and light links of similar length.
"""
from __future__ import annotations


def chain_mjcf(n: int, *, base_mass=600.0, link_mass=10.0, link_length=2.0) -> str:
    bodies_open, bodies_close = [], []
    for i in range(1, n + 1):
        pos = "1.5 0 0" if i == 1 else f"{link_length} 0 0"
        izz = link_mass * link_length ** 2 / 12
        bodies_open.append(
            f'<body name="link{i}" pos="{pos}"><joint name="joint{i}" type="hinge" axis="0 0 1"/>'
            f'<inertial pos="{link_length / 2} 0 0" mass="{link_mass}" diaginertia="0.01 {izz} {izz}"/>'
            f'<geom type="capsule" fromto="0 0 0 {link_length} 0 0" size="0.05"/>')
        bodies_close.append("</body>")
    site = f'<site name="end_effector" pos="{link_length} 0 0"/>'
    return (
        '<mujoco><compiler inertiafromgeom="false"/><option gravity="0 0 0" integrator="RK4">'
        '<flag contact="disable"/></option><default><geom contype="0" conaffinity="0"/></default>'
        '<worldbody><body name="base"><freejoint/>'
        f'<inertial pos="0 0 0" mass="{base_mass}" diaginertia="900 900 900"/>'
        + "".join(bodies_open) + site + "".join(bodies_close) + "</body></worldbody></mujoco>")
